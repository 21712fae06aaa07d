// The first minute on the page, as a new user meets it (issue 29, item 5): the
// default mission plans as it is; the map says it is loading and then that it is
// ready for clicks; a click off the terrain says why nothing was placed; the
// Example list holds the README's ridge mission and loads it on its terrain; at
// 390 px the map comes right after the Plan button, its title is not clipped, its
// legend clear of the axis title and the tables fit; the axes show metres in full;
// every handle's glyph is in a font.

// A fresh page at `width` x `height` with its map drawn.
async function openPage(browser, base, width, height, path = "/") {
  const page = await browser.newPage({ viewport: { width, height } });
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  await page.goto(base + path, { waitUntil: "load" });
  await page.waitForFunction(() => document.getElementById("map").dataset.ready === "1", null, { timeout: 30000 });
  return { page, errors };
}

// The pixel position on the page of planar metres (x, y) on the map.
async function mapPixel(page, x, y) {
  return page.evaluate(([x, y]) => {
    const gd = document.getElementById("map"), r = gd.querySelector(".nsewdrag").getBoundingClientRect();
    return { x: r.left + gd._fullLayout.xaxis.l2p(x), y: r.top + gd._fullLayout.yaxis.l2p(y) };
  }, [x, y]);
}

const overlaps = (a, b) => a && b && a.x < b.x + b.width && b.x < a.x + a.width && a.y < b.y + b.height && b.y < a.y + a.height;

export async function firstMinuteChecks(browser, check, base) {
  const html = await (await fetch(base + "/")).text();
  check(/id="map-status"[^>]*>Loading the map/.test(html), "the page says the map is loading until it is drawn");
  const { page, errors } = await openPage(browser, base, 1400, 1000);
  check(await page.locator("#map-status").isHidden(), "the loading line is gone once the map is drawn");
  // The default mission: one UAV; Plan plans it.
  const m = JSON.parse(await page.locator("#mission-json").inputValue());
  check(m.uavs.length === 1, `the default mission has a UAV (${m.uavs.length})`);
  await page.fill("#p-runs", "2");
  await page.locator("#p-runs").dispatchEvent("change");
  await page.click("#submit");
  await page.waitForFunction(() => document.getElementById("coordination-state").dataset.state !== "", null, { timeout: 60000 });
  check(await page.locator("#map").getAttribute("data-track-count") === "1", "the first Plan of the default mission plans its track");
  check((await page.locator("#error").textContent()) === "", "and says no error");
  // A click off the terrain (in the map's margin west of it).
  const before = await page.locator("#mission-json").inputValue();
  const off = await page.evaluate(() => {
    const box = terrainBox(state.terrain), xa = document.getElementById("map")._fullLayout.xaxis;
    return { x: (xa.range[0] + box.lo.x) / 2, y: box.centre.y };
  });
  const at = await mapPixel(page, off.x, off.y);
  await page.mouse.click(at.x, at.y);
  await page.waitForTimeout(300);
  const said = await page.locator("#map-status").textContent();
  check(/outside the terrain/.test(said) && (await page.locator("#mission-json").inputValue()) === before,
    `a click off the terrain says so and places nothing (${said})`);
  // The y axis in metres, in full.
  const ticks = await page.locator("#map .ytick text").allTextContents();
  check(ticks.length > 2 && ticks.every((t) => /^-?[\d,\u2212]+$/.test(t)), `the y axis shows whole metres (${ticks.join(" ")})`);
  // Every handle's glyph is drawn from a font (not the missing-glyph box).
  const missing = await page.evaluate(() => {
    const canvas = document.createElement("canvas"), ctx = canvas.getContext("2d");
    canvas.width = 40; canvas.height = 40;
    const font = getComputedStyle(document.querySelector("#map .annotation-text")).fontFamily;
    const ink = (ch) => {
      ctx.clearRect(0, 0, 40, 40);
      ctx.font = `26px ${font}`;
      ctx.fillText(ch, 4, 30);
      return Array.from(ctx.getImageData(0, 0, 40, 40).data).join(",");
    };
    const tofu = ink("\u{10FFFD}");
    const glyphs = new Set([...document.querySelectorAll("#map .annotation-text")].map((t) => [...t.textContent][0]));
    glyphs.add([...missionHandles({ target: { x: 0, y: 0 }, no_fly_zones: [{ center: { x: 0, y: 0 }, radius_m: 1 }] })[1].label][0]);
    return [...glyphs].filter((g) => ink(g) === tofu);
  });
  check(missing.length === 0, `every handle glyph has a font (missing: ${missing.join(" ")})`);
  // The README's ridge mission, on its own terrain, uploaded once.
  const terrains = async () => (await (await fetch(`${base}/v1/terrains`)).json()).terrains;
  const ridge = async () => {
    await page.selectOption("#example-select", "");
    await page.selectOption("#example-select", "ridge-3uav");
    await page.waitForFunction(() => document.getElementById("terrain-info").textContent.includes("73 x 51") &&
      JSON.parse(document.getElementById("mission-json").value).uavs.length === 3, null, { timeout: 20000 });
    return (await terrains()).filter((t) => t.name === "ridge-utm.tif (example)").length;
  };
  const first = await ridge(), again = await ridge();
  check(first === 1 && again === 1, `ridge-3uav loads on the ridge DEM, uploaded once (${first}, then ${again})`);
  await page.click("#submit");
  await page.waitForFunction(() => document.getElementById("map").dataset.trackCount === "3" &&
    document.getElementById("coordination-state").dataset.state !== "", null, { timeout: 60000 });
  const planned = await page.locator("#coordination-state").textContent();
  check(planned === "simultaneous", `and plans as the README says (${planned})`);
  check(errors.length === 0, `no page errors (${errors.join(" | ")})`);
  await page.close();
  await narrowChecks(browser, check, base);
}

// At 390 x 844 with a planned job open.
async function narrowChecks(browser, check, base) {
  const jobs = (await (await fetch(`${base}/v1/jobs?limit=20`)).json()).jobs;
  const job = jobs.find((j) => j.status === "succeeded");
  const { page } = await openPage(browser, base, 390, 844, `/?job=${encodeURIComponent(job.id)}`);
  await page.waitForFunction(() => document.querySelectorAll("#tables table").length > 0, null, { timeout: 30000 });
  await page.waitForTimeout(500);
  const plan = await page.locator("#submit").boundingBox(), map = await page.locator("#map").boundingBox();
  const gap = map.y - (plan.y + plan.height);
  check(gap >= 0 && gap < 844, `at 390 px the map starts ${gap.toFixed(0)} px below Plan (under one screen)`);
  const title = await page.locator("#map .gtitle").boundingBox();
  check(title && title.x >= map.x && title.x + title.width <= map.x + map.width, `the map's title fits (${JSON.stringify(title)})`);
  const legend = await page.locator("#map .legend").boundingBox(), xtitle = await page.locator("#map .xtitle").boundingBox();
  check(legend && xtitle && !overlaps(legend, xtitle), "the legend is clear of the x axis title");
  const tables = await page.evaluate(() => { const t = document.getElementById("tables"); return [t.scrollWidth, t.clientWidth]; });
  check(tables[0] <= tables[1], `the tables fit the width (${tables[0]} in ${tables[1]} px)`);
  const wide = await page.evaluate(() => document.documentElement.scrollWidth);
  check(wide <= 390, `no sideways scroll with a result (${wide} px)`);
  await page.screenshot({ path: "target/viewer-390-result.png", fullPage: true });
  await page.close();
}
