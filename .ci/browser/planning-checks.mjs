// The viewer as a planning tool, against the real server: handles
// dragged and clicks placed on the map change the mission JSON by what the mouse
// did (converted to metres here, from the axes); every export of a finished job
// downloads from its button with the right bytes; the page, the renders and the
// KML give a UAV one colour; the map shows the job's fused terrain; another
// example or a failed submit clears the old results, and a rejected field is
// named beside its control; the layout fits 390 px without horizontal scroll and
// has Plan above the fold at 1600 x 1000; Plotly's cloud button is gone.
import { readFile } from "node:fs/promises";

// Page pixels of a map point (x, y metres), from the map's axes.
async function pixelOf(page, x, y) {
  return page.evaluate(([x, y]) => {
    const gd = document.getElementById("map"), r = gd.querySelector(".nsewdrag").getBoundingClientRect();
    const xa = gd._fullLayout.xaxis, ya = gd._fullLayout.yaxis;
    return [r.left + xa.l2p(x), r.top + ya.l2p(y)];
  }, [x, y]);
}

// Metres of a page pixel, the inverse.
async function metresOf(page, px, py) {
  return page.evaluate(([px, py]) => {
    const gd = document.getElementById("map"), r = gd.querySelector(".nsewdrag").getBoundingClientRect();
    return { x: gd._fullLayout.xaxis.p2l(px - r.left), y: gd._fullLayout.yaxis.p2l(py - r.top) };
  }, [px, py]);
}

const mission = async (page) => JSON.parse(await page.locator("#mission-json").inputValue());

// Drags the annotation handle labelled `label` by (dx, dy) pixels; returns the
// metres the pointer ended at.
async function dragHandle(page, label, dx, dy) {
  const handle = page.locator("#map .annotation", { hasText: label }).first();
  const box = await handle.boundingBox();
  const [x0, y0] = [box.x + box.width / 2, box.y + box.height / 2];
  await page.mouse.move(x0, y0);
  await page.mouse.down();
  for (let k = 1; k <= 5; k++) await page.mouse.move(x0 + (dx * k) / 5, y0 + (dy * k) / 5);
  await page.mouse.up();
  const at = await metresOf(page, x0 + dx, y0 + dy);
  const start = await metresOf(page, x0, y0);
  return { dx: at.x - start.x, dy: at.y - start.y };
}

const within = (a, b, tol) => Math.abs(a - b) <= tol;

// Drag and click on the map: the JSON follows. `before` is the mission loaded.
export async function editChecks(page, check) {
  const before = await mission(page);
  const metresPerPx = await page.evaluate(() => {
    const xa = document.getElementById("map")._fullLayout.xaxis;
    return Math.abs(xa.p2l(1) - xa.p2l(0));
  });
  const tol = 3 * metresPerPx;
  const moved = await dragHandle(page, before.threats[0].id, 60, -40);
  const after = await mission(page);
  const c0 = before.threats[0].center, c1 = after.threats[0].center;
  check(within(c1.x - c0.x, moved.dx, tol) && within(c1.y - c0.y, moved.dy, tol),
    `dragging threat ${before.threats[0].id} moves its centre in the JSON by the drag ` +
    `(${(c1.x - c0.x).toFixed(0)}, ${(c1.y - c0.y).toFixed(0)} m; dragged ${moved.dx.toFixed(0)}, ${moved.dy.toFixed(0)} m)`);
  const t0 = after.target;
  const tMoved = await dragHandle(page, "target", -50, 30);
  const t1 = (await mission(page)).target;
  check(within(t1.x - t0.x, tMoved.dx, tol) && within(t1.y - t0.y, tMoved.dy, tol), "dragging the target moves it in the JSON");
  // A click in "no-fly zone" mode adds one where the click was, with a radius handle.
  await page.check("input[name=click-mode][value=zone]");
  const box = await page.locator("#map .nsewdrag").boundingBox();
  const [px, py] = [box.x + box.width * 0.3, box.y + box.height * 0.7];
  const want = await metresOf(page, px, py);
  await page.mouse.click(px, py);
  const zones = (await mission(page)).no_fly_zones || [];
  const z = zones[zones.length - 1];
  check(zones.length === (before.no_fly_zones || []).length + 1 && within(z.center.x, want.x, tol) && within(z.center.y, want.y, tol),
    `a click adds a no-fly zone where it was (${JSON.stringify(z)} vs ${want.x.toFixed(0)}, ${want.y.toFixed(0)})`);
  const r0 = z.radius_m;
  await dragHandle(page, "\u2194", 40, 0);
  const r1 = ((await mission(page)).no_fly_zones || []).slice(-1)[0].radius_m;
  check(within(r1 - r0, 40 * metresPerPx, tol), `the radius handle widens the zone by the drag (${r0} -> ${r1} m)`);
  await page.check("input[name=click-mode][value=target]");
  await cursorChecks(page, check);
  await pointsFormChecks(page, check);
  // JSON -> form: an edit of the JSON shows in the form.
  const m = await mission(page);
  m.planner.population = 37;
  await page.fill("#mission-json", JSON.stringify(m, null, 2));
  await page.locator("#mission-json").dispatchEvent("change");
  check(await page.locator("#p-population").inputValue() === "37", "an edit of the JSON shows in the form");
  await airspaceChecks(page, check, tol);
}

// A polygon zone and a wind typed into the JSON: the map draws the polygon and a
// wind arrow, the form names the polygon, and dragging its first vertex moves that
// vertex in the JSON. The mission is then put back.
async function airspaceChecks(page, check, tol) {
  const m = await mission(page);
  const centre = await page.evaluate(() => terrainBox(state.terrain).centre);
  const d = 300;
  const ring = [[-d, -d], [d, -d], [d, d], [-d, d]].map(([dx, dy]) => ({ x: Math.round(centre.x + dx), y: Math.round(centre.y + dy) }));
  const zoned = { ...m, wind: { speed_mps: 12, from_deg: 60 },
    no_fly_zones: [...(m.no_fly_zones || []), { id: "square", polygon: ring, ceiling_m: 900 }] };
  await page.fill("#mission-json", JSON.stringify(zoned, null, 2));
  await page.locator("#mission-json").dispatchEvent("change");
  await page.waitForFunction(() => (document.getElementById("map")._fullLayout.shapes || []).some((s) => s.type === "path"),
    null, { timeout: 10000 });
  const wind = await page.locator("#map .annotation", { hasText: "wind 12 m/s from 060" }).count();
  const form = await page.locator("#points fieldset.point", { hasText: "no-fly zone square" }).textContent();
  check(wind === 1 && form.includes("polygon, 4 vertices"), `the map draws the polygon and the wind arrow (${wind}), the form names it`);
  const moved = await dragHandle(page, "\u2298 square", 30, -20);
  const v = (await mission(page)).no_fly_zones.find((z) => z.id === "square").polygon[0];
  check(within(v.x - ring[0].x, moved.dx, tol) && within(v.y - ring[0].y, moved.dy, tol),
    `dragging a polygon's vertex moves it in the JSON (${v.x - ring[0].x}, ${v.y - ring[0].y} m)`);
  await page.fill("#mission-json", JSON.stringify(m, null, 2));
  await page.locator("#mission-json").dispatchEvent("change");
}

// The cursor's lat/lon under the map is the server's position of the point the
// axes put under the mouse.
async function cursorChecks(page, check) {
  const box = await page.locator("#map .nsewdrag").boundingBox();
  const [px, py] = [Math.round(box.x + box.width * 0.6), Math.round(box.y + box.height * 0.4)];
  await page.mouse.move(px, py);
  const at = await metresOf(page, px, py);
  await page.waitForFunction((x) => document.getElementById("cursor-readout").dataset.x === x, at.x.toFixed(2), { timeout: 10000 });
  const shown = await page.evaluate(() => document.getElementById("cursor-readout").dataset);
  const base = new URL(page.url()).origin;
  const want = await (await fetch(`${base}/v1/terrains/demo/position?x=${shown.x}&y=${shown.y}`)).json();
  const text = await page.locator("#cursor-readout").textContent();
  check(shown.y === at.y.toFixed(2) && Math.abs(Number(shown.lat) - want.lat_deg) < 1e-9 && Math.abs(Number(shown.lon) - want.lon_deg) < 1e-9 &&
    text.includes(want.lat_deg.toFixed(6)), `the cursor shows its lat/lon (${text})`);
}

// The points form: speeds typed with the keyboard reach the JSON (and the focus
// moves on to the next field), "+ UAV" adds one at the terrain's centre, "remove"
// removes a zone.
async function pointsFormChecks(page, check) {
  const uav = page.locator("#points fieldset.point", { hasText: "UAV uav-1" });
  await uav.getByLabel("speed min m/s").fill("25");
  await page.keyboard.press("Tab");
  const focused = await page.evaluate(() => document.activeElement.closest("label")?.textContent.trim());
  await page.keyboard.type("35");
  await page.keyboard.press("Tab");
  const speed = (await mission(page)).uavs[0].speed_mps;
  check(focused === "max" && speed.min === 25 && speed.max === 35,
    `speeds typed in the points form reach the JSON (${JSON.stringify(speed)}; focus on "${focused}")`);
  const before = await mission(page);
  await page.click("#points button[data-add=uav]");
  const added = (await mission(page)).uavs.slice(-1)[0];
  const centre = await page.evaluate(() => terrainBox(state.terrain).centre);
  check((await mission(page)).uavs.length === before.uavs.length + 1 &&
    within(added.start.x, centre.x, 1) && within(added.start.y, centre.y, 1), `"+ UAV" adds ${added.id} at the terrain's centre`);
  await page.locator("#points fieldset.point", { hasText: `UAV ${added.id}` }).getByRole("button", { name: /remove/ }).click();
  const zones = (before.no_fly_zones || []).length;
  await page.locator("#points fieldset.point", { hasText: "no-fly zone" }).last().getByRole("button", { name: /remove/ }).click();
  const after = await mission(page);
  check(after.uavs.length === before.uavs.length && (after.no_fly_zones || []).length === zones - 1,
    "the remove buttons remove the UAV and the zone");
}

// What a downloaded file must start with or hold.
const EXPECTED = {
  "render.svg": (b) => b.toString().includes("<svg"),
  "render.png": (b) => b.subarray(0, 8).equals(Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a])),
  "tracks.geojson": (b) => JSON.parse(b).type === "FeatureCollection",
  "tracks.kml": (b) => b.toString().includes("<kml"),
  "tracks.planar.json": (b) => Array.isArray(JSON.parse(b).features || JSON.parse(b).tracks),
  "fused.asc": (b) => /^ncols/i.test(b.toString()),
  "surface.asc": (b) => /^ncols/i.test(b.toString()),
  "threat.asc": (b) => /^ncols/i.test(b.toString()),
  "mission.plan": (b) => JSON.parse(b).fileType === "Plan",
  "mission.waypoints": (b) => b.toString().startsWith("QGC WPL 110"),
};

// Every download button of the finished job saves the export's bytes.
export async function downloadChecks(page, check, base, jobId, result) {
  const buttons = await page.locator("#download-buttons button").evaluateAll((bs) => bs.map((b) => b.dataset.file));
  check(buttons.length === 8 + 2 * result.tracks.length, `one button per export (${buttons.length})`);
  for (const name of buttons) {
    const kind = Object.keys(EXPECTED).find((k) => name.endsWith(k));
    const [download] = await Promise.all([
      page.waitForEvent("download", { timeout: 20000 }).catch(() => null),
      page.click(`#download-buttons button[data-file="${name}"]`),
    ]);
    let ok = false;
    if (download) {
      const bytes = await readFile(await download.path());
      ok = download.suggestedFilename() === name && EXPECTED[kind](bytes);
    }
    check(ok, `the ${name} button downloads a ${kind} file`);
  }
  await refusedPlanChecks(page, check, result);
  const palette = await page.evaluate(() => COLOURS);
  const drawn = await page.evaluate(() => document.getElementById("map").data.filter((t) => t.meta === "track").map((t) => t.line.color));
  const svg = await (await fetch(`${base}/v1/jobs/${encodeURIComponent(jobId)}/render.svg`)).text();
  const kml = await (await fetch(`${base}/v1/jobs/${encodeURIComponent(jobId)}/tracks.kml`)).text();
  const kmlColour = (hex) => `ff${hex.slice(5, 7)}${hex.slice(3, 5)}${hex.slice(1, 3)}`; // aabbggrr
  check(drawn.every((c, i) => c === palette[i] && svg.includes(`stroke="${c}"`) && kml.toLowerCase().includes(kmlColour(c))),
    `each UAV has one colour on the map, in render.svg and in the KML (${drawn.join(", ")})`);
  check(await page.locator("#map").getAttribute("data-layer") === "fused", "the map shows the job's fused terrain");
  check(await page.locator(".modebar-btn[data-title*='Cloud' i], .modebar-btn--logo").count() === 0,
    "no Plotly cloud button or logo link");
}

// A plan the server refuses (409 constraint_violation, here the real answer
// rewritten, since the example's tracks hold their constraints) is named under the
// buttons with "download anyway", which fetches it with ?force=true.
async function refusedPlanChecks(page, check, result) {
  const id = result.tracks[0].uav_id, name = `${id}.mission.plan`;
  const refused = /\/uavs\/[^/]+\/mission\.plan$/;
  await page.route(refused, (route) => route.fulfill({ status: 409, contentType: "application/problem+json",
    body: JSON.stringify({ type: "about:blank", title: "Constraint violation", status: 409, code: "constraint_violation",
      detail: "uav-1: clearance 12.0 m below 50.0 m" }) }));
  await page.click(`#download-buttons button[data-file="${name}"]`);
  const again = page.locator("#download-status button", { hasText: "download anyway" });
  const offered = await again.waitFor({ timeout: 10000 }).then(() => true, () => false);
  const said = await page.locator("#download-status").textContent();
  const [download] = offered ? await Promise.all([page.waitForEvent("download", { timeout: 20000 }).catch(() => null), again.click()]) : [null];
  await page.unroute(refused);
  const ok = download && JSON.parse(await readFile(await download.path())).fileType === "Plan";
  check(offered && said.includes("clearance 12.0 m") && ok,
    `a refused plan is named and "download anyway" fetches it with force (${said})`);
}

// Stale results are cleared and a rejected field is shown beside its control.
export async function clearingChecks(page, check, jobId) {
  // The job's result drawn, then drawn again and cleared while its fused layer
  // loads: the late draw must not bring it back.
  const raced = await page.evaluate(async (id) => {
    state.job = id;
    const { result } = await api(jobPath(id));
    await showResult(result);
    await new Promise((done) => setTimeout(done, 1500)); // Plotly's own work after a draw
    const before = document.querySelectorAll("#tables table").length;
    const drawing = showResult(result);
    clearResults();
    await drawing;
    return { before, result: state.result, hidden: document.getElementById("views").classList.contains("no-result"),
      tables: document.querySelectorAll("#tables table").length, tracks: document.getElementById("map").dataset.trackCount };
  }, jobId);
  check(raced.before > 0 && raced.result === null && raced.hidden && raced.tables === 0 && raced.tracks === "0",
    `a result cleared while its fused layer loads is not drawn (${JSON.stringify(raced)})`);
  await page.selectOption("#example-select", "paper-mission");
  // Loaded when the JSON holds its one UAV (the 3-UAV mission before it also says "uav").
  await page.waitForFunction(() => JSON.parse(document.getElementById("mission-json").value).uavs.length === 1, null,
    { timeout: 10000 });
  const cleared = await page.evaluate(() => ({
    tracks: document.getElementById("map").dataset.trackCount, tables: document.querySelectorAll("#tables table").length,
    state: document.getElementById("coordination-state").textContent, downloads: document.getElementById("downloads").hidden,
  }));
  check(cleared.tracks === "0" && cleared.tables === 0 && cleared.state === "-" && cleared.downloads,
    `loading an example clears the old results (${JSON.stringify(cleared)})`);
  await page.fill("#p-population", "1");
  await page.locator("#p-population").dispatchEvent("change");
  await page.click("#submit");
  const note = page.locator('.field-error[data-field="planner.population"]');
  const shown = await note.waitFor({ timeout: 10000 }).then(() => true, () => false);
  const beside = shown && await page.evaluate(() => {
    const n = document.querySelector(".field-error"), input = document.getElementById("p-population");
    return n.previousElementSibling === input.closest("label") && input.getAttribute("aria-invalid") === "true";
  });
  check(beside, "a rejected population is named beside its control");
  await page.fill("#p-population", "50");
  await page.locator("#p-population").dispatchEvent("change");
}

// 390 px: no horizontal scroll; 1600 x 1000: Plan above the fold; a screenshot of each.
export async function layoutChecks(browser, check, base) {
  for (const [width, height, name] of [[390, 844, "viewer-390.png"], [1600, 1000, "viewer-1600.png"]]) {
    const page = await browser.newPage({ viewport: { width, height } });
    await page.goto(base + "/", { waitUntil: "load" });
    await page.waitForSelector("#map .main-svg", { timeout: 20000 });
    const wide = await page.evaluate(() => document.documentElement.scrollWidth);
    check(wide <= width, `at ${width} px the page is ${wide} px wide (no horizontal scroll)`);
    const plan = await page.locator("#submit").boundingBox();
    if (width === 1600) check(plan && plan.y + plan.height <= height, `at ${width} x ${height} Plan is above the fold (${plan && plan.y})`);
    await page.screenshot({ path: `target/${name}`, fullPage: true });
    await page.close();
  }
}

// Plans `mission` through the API and returns the finished job.
async function planned(base, mission) {
  const post = await fetch(`${base}/v1/missions`, {
    method: "POST", headers: { "content-type": "application/json" }, body: JSON.stringify(mission),
  });
  const { id } = await post.json();
  for (let k = 0; k < 600; k++) {
    const job = await (await fetch(`${base}/v1/jobs/${encodeURIComponent(id)}`)).json();
    if (["succeeded", "failed", "canceled"].includes(job.status)) return job;
    await new Promise((r) => setTimeout(r, 200));
  }
  throw new Error(`job ${id} did not finish`);
}

// Two UAVs at 30 to 31 m/s, no holding, sequential arrivals 1 to 2 s apart: their
// arrival windows are far apart, so the coordination is infeasible. The page shows the windows as a table
// and the fixes; applying the launch fix, or the speed fix, makes it feasible.
export async function infeasibleChecks(browser, check, base) {
  const example = await (await fetch(`${base}/viewer/examples/paper-3uav-simultaneous.json`)).json();
  const mission = Object.assign(example, { terrain_id: "demo" });
  mission.uavs = mission.uavs.slice(0, 2).map((u) => Object.assign(u, { speed_mps: { min: 30, max: 31 } }));
  mission.planner = Object.assign({}, mission.planner, { runs: 2, iterations: 20 });
  mission.coordination = Object.assign({}, mission.coordination, { holding: "none", interval_s: { min: 1, max: 2 } });
  const job = await planned(base, mission);
  const page = await browser.newPage({ viewport: { width: 1400, height: 1800 } });
  await page.goto(`${base}/?job=${encodeURIComponent(job.id)}`, { waitUntil: "load" });
  await page.waitForFunction(() => document.getElementById("coordination-state").dataset.state !== "", null, { timeout: 20000 });
  const rows = await page.locator("#window-table tr").count();
  check(job.result.coordination.state === "infeasible" && rows === 3, `an infeasible job shows its windows as a table (${rows - 1} UAVs)`);
  const fixes = await page.locator("#infeasible .fixes li").allTextContents();
  check(fixes.length >= 3, `the page lists the fixes (${fixes.join(" | ")})`);
  const launch = fixes.map((f) => /^launch (\S+) [\d.]+ s later \(launch_time_s ([\d.]+)\)$/.exec(f)).find(Boolean);
  const speed = fixes.map((f) => /^lower (\S+)'s minimum speed to ([\d.]+) m\/s/.exec(f)).find(Boolean);
  for (const [name, fix, apply] of [
    ["a later launch", launch, (m, f) => { m.uavs.find((u) => u.id === f[1]).launch_time_s = Number(f[2]) + 0.1; }],
    ["a lower minimum speed", speed, (m, f) => { m.uavs.find((u) => u.id === f[1]).speed_mps.min = Number(f[2]) - 0.1; }],
  ]) {
    if (!fix) { check(false, `the fixes include ${name}`); continue; }
    const fixed = JSON.parse(JSON.stringify(mission));
    apply(fixed, fix);
    const state = (await planned(base, fixed)).result?.coordination?.state;
    check(state === "simultaneous" || state === "sequential", `${name} as the page says makes it feasible (${state})`);
  }
  await page.close();
}

// Another terrain clears the job shown; its mission starts at the new terrain's
// centre (not at (0, 0), which zoomed the map out of the terrain) and the map fits it.
export async function terrainChangeChecks(browser, check, base, jobId, demPath) {
  const page = await browser.newPage({ viewport: { width: 1400, height: 1800 } });
  await page.goto(`${base}/?job=${encodeURIComponent(jobId)}`, { waitUntil: "load" });
  await page.waitForFunction(() => document.querySelectorAll("#cost-table tr").length > 1, null, { timeout: 20000 });
  await page.setInputFiles("#terrain-file", demPath);
  await page.waitForFunction(() => document.getElementById("terrain-info").textContent.includes("73 x 51"), null, { timeout: 20000 });
  const seen = await page.evaluate(() => {
    const gd = document.getElementById("map"), box = terrainBox(state.terrain);
    return { tracks: gd.dataset.trackCount, tables: document.querySelectorAll("#tables table").length, box,
      x: gd._fullLayout.xaxis.range, y: gd._fullLayout.yaxis.range, target: state.mission.target };
  });
  const inside = (p) => p.x >= seen.box.lo.x && p.x <= seen.box.hi.x && p.y >= seen.box.lo.y && p.y <= seen.box.hi.y;
  const width = seen.box.hi.x - seen.box.lo.x;
  const fits = seen.x[0] <= seen.box.lo.x && seen.x[1] >= seen.box.hi.x && seen.x[1] - seen.x[0] < 2 * width;
  check(seen.tracks === "0" && seen.tables === 0, `another terrain clears the job shown (${seen.tracks} tracks)`);
  check(inside(seen.target) && fits, `the new terrain's mission is on it and the map fits it (${JSON.stringify(seen)})`);
  await page.close();
}

// A failed job shows its problem beside the control of its field (the job as the
// server sends it, rewritten to have failed on planner.runs).
export async function failedJobChecks(browser, check, base, jobId) {
  const page = await browser.newPage({ viewport: { width: 1400, height: 1800 } });
  await page.route(/\/v1\/jobs\/[^/?]+(\?.*)?$/, async (route) => {
    const response = await route.fetch();
    const job = await response.json();
    Object.assign(job, { status: "failed", result: undefined, error: { type: "about:blank", title: "Invalid field",
      status: 422, code: "invalid_field", detail: "runs must be 1 to 1000", field: "planner.runs" } });
    await route.fulfill({ response, json: job });
  });
  await page.goto(`${base}/?job=${encodeURIComponent(jobId)}`, { waitUntil: "load" });
  const note = page.locator('.field-error[data-field="planner.runs"]');
  const shown = await note.waitFor({ timeout: 20000 }).then(() => true, () => false);
  const beside = shown && await page.evaluate(() =>
    document.querySelector(".field-error").previousElementSibling === document.getElementById("p-runs").closest("label"));
  check(beside && (await note.textContent()).includes("runs must be 1 to 1000"), "a failed job's problem is shown beside its control");
  await page.close();
}
