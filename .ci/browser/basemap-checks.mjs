// The basemap under the map, against a server started with --basemap-mbtiles
// tests/fixtures/basemap/ridge-utm.mbtiles ($BASEMAP_BASE_URL): upload the ridge
// DEM (placed exactly, by its CRS), plan examples/ridge-3uav.json on it, open the
// job, and check that the page drew tiles of the server's file under the heatmap,
// that no request left the server, that the attribution, the opacity slider and the
// terrain checkbox work; then that the demo (placed for convenience) gets no
// basemap and a line saying why.
import { readFile } from "node:fs/promises";
import { fileURLToPath } from "node:url";

const repo = (path) => fileURLToPath(new URL(`../../${path}`, import.meta.url));

// Uploads the ridge DEM and plans the example on it; returns the job id.
async function plannedRidgeJob(base) {
  const dem = await readFile(repo("tests/fixtures/dem/ridge-utm.tif"));
  const terrain = await (await fetch(`${base}/v1/terrains?name=ridge`, { method: "POST", body: dem })).json();
  const mission = JSON.parse(await readFile(repo("examples/ridge-3uav.json"), "utf8"));
  mission.terrain_id = terrain.id;
  const res = await fetch(`${base}/v1/missions`, { method: "POST", headers: { "content-type": "application/json" },
    body: JSON.stringify(mission) });
  const job = await res.json();
  for (let k = 0; k < 600; k++) {
    const status = (await (await fetch(`${base}/v1/jobs/${job.id}`)).json()).status;
    if (status === "succeeded") return job.id;
    if (status === "failed" || status === "canceled") throw new Error(`the ridge job ${status}`);
    await new Promise((r) => setTimeout(r, 200));
  }
  throw new Error("the ridge job did not finish");
}

// What the basemap image holds: its size, its pixels with some opacity, its grey levels.
function imagePixels() {
  return (async () => {
    const im = document.getElementById("map").layout.images[0];
    const img = new Image();
    img.src = im.source;
    await img.decode();
    const c = document.createElement("canvas");
    Object.assign(c, { width: img.width, height: img.height });
    const ctx = c.getContext("2d");
    ctx.drawImage(img, 0, 0);
    const d = ctx.getImageData(0, 0, c.width, c.height).data;
    let opaque = 0;
    const levels = new Set();
    for (let k = 0; k < d.length; k += 4) {
      if (d[k + 3] > 0) { opaque++; levels.add(d[k]); }
    }
    return { width: c.width, height: c.height, opaque, levels: levels.size };
  })();
}

export async function basemapChecks(browser, check, base) {
  const origin = new URL(base).origin;
  const info = await (await fetch(`${base}/v1/basemap`)).json();
  check(info.configured && info.source === "mbtiles", `the basemap server has the MBTiles basemap (${JSON.stringify(info)})`);
  const jobId = await plannedRidgeJob(base);
  const page = await browser.newPage({ viewport: { width: 1400, height: 1800 } });
  const errors = [], requests = [], tiles = [];
  page.on("console", (m) => { if (m.type() === "error") errors.push(m.text()); });
  page.on("pageerror", (e) => errors.push(String(e)));
  page.on("request", (r) => requests.push(r.url()));
  page.on("response", (r) => {
    if (new URL(r.url()).pathname.startsWith("/v1/basemap/tiles/")) tiles.push(r.status());
  });
  await page.goto(`${base}/?job=${encodeURIComponent(jobId)}`, { waitUntil: "load" });
  await page.waitForFunction(() => document.getElementById("map").dataset.basemap === "drawn" &&
    (document.getElementById("map").layout.images || []).length === 1, null, { timeout: 60000 });
  const tracks = await page.locator("#map").getAttribute("data-track-count");
  check(tracks === "3", `the ridge job's three tracks are drawn over the basemap (got ${tracks})`);
  check(tiles.length > 0 && tiles.every((s) => s === 200),
    `the page loaded tiles from /v1/basemap/tiles (${tiles.length}, statuses ${[...new Set(tiles)].join(", ")})`);
  const away = requests.filter((u) => new URL(u).origin !== origin && !u.startsWith("data:"));
  check(away.length === 0, `every request went to the server (${requests.length} made; elsewhere: ${away.join(" | ")})`);
  const image = await page.evaluate(() => {
    const div = document.getElementById("map"), im = div.layout.images[0];
    return { layer: im.layer, xref: im.xref, yref: im.yref, x: im.x, y: im.y, sizex: im.sizex, sizey: im.sizey,
      drawnBelow: below(div.querySelector(".layer-subplot .imagelayer image"), div.querySelector(".heatmaplayer image")),
      heatmap: div.data[0].type };
    // Drawn first (so under it): the basemap's <image> precedes the heatmap's.
    function below(image, heatmap) {
      return !!image && !!heatmap && !!(image.compareDocumentPosition(heatmap) & Node.DOCUMENT_POSITION_FOLLOWING);
    }
  });
  check(image.layer === "below" && image.drawnBelow && image.heatmap === "heatmap",
    `the basemap is a layout image drawn below the heatmap (${JSON.stringify(image)})`);
  check(image.xref === "x" && image.x === 400000 && image.y === 4064590 && image.sizex === 6570 && image.sizey === 4590,
    "the basemap image spans the terrain's extent in its metres");
  const pixels = await page.evaluate(imagePixels);
  check(pixels.opaque > 0.9 * pixels.width * pixels.height && pixels.levels > 10,
    `the basemap image is the hillshade, not transparent (${JSON.stringify(pixels)})`);
  const attribution = await page.locator("#basemap-attribution").textContent();
  check(!!info.attribution && attribution.includes(info.attribution), `the attribution is shown ("${attribution}")`);
  await page.locator("#basemap-opacity").fill("0.3");
  await page.waitForFunction(() => document.getElementById("map").layout.images[0].opacity === 0.3, null, { timeout: 5000 })
    .catch(() => {});
  const opacity = await page.evaluate(() => ({ layout: document.getElementById("map").layout.images[0].opacity,
    drawn: document.querySelector("#map .layer-subplot .imagelayer image")?.getAttribute("opacity") }));
  check(opacity.layout === 0.3 && Number(opacity.drawn) === 0.3, `the slider sets the basemap's opacity (${JSON.stringify(opacity)})`);
  const heatmapShown = () => page.evaluate(() => document.getElementById("map")._fullData[0].visible);
  const heatmapBecomes = (v) => page.waitForFunction((want) =>
    document.getElementById("map")._fullData[0].visible === want, v, { timeout: 5000 }).catch(() => {});
  check(await heatmapShown() === true, "the terrain heatmap is shown at first");
  await page.locator("#terrain-shown").uncheck();
  await heatmapBecomes(false);
  check(await heatmapShown() === false, "unticking the terrain hides the heatmap");
  check(await page.evaluate(() => document.getElementById("map").layout.images.length) === 1, "the basemap stays when the terrain is hidden");
  await page.locator("#terrain-shown").check();
  await heatmapBecomes(true);
  check(await heatmapShown() === true, "ticking it shows the heatmap again");
  await page.selectOption("#terrain-select", "demo");
  await page.waitForFunction(() => /placed for convenience/.test(document.getElementById("basemap-note").textContent),
    null, { timeout: 20000 }).catch(() => {});
  const demo = await page.evaluate(() => ({ note: document.getElementById("basemap-note").textContent,
    images: (document.getElementById("map").layout.images || []).length }));
  check(/placed for convenience/.test(demo.note) && demo.images === 0, `the demo gets no basemap, and says why (${JSON.stringify(demo)})`);
  check(errors.length === 0, `no console errors on the basemap page (${errors.join(" | ")})`);
  await page.close();
}
