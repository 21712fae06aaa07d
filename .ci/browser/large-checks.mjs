// The viewer on a large terrain and over the wire, against the real server: a
// Surfer binary grid (DSRB) of 2,520 x 2,520 = 6.35 M cells is made here (smooth
// hills, not committed), uploaded and planned over cheaply; opened after the page
// went idle, its job's map is drawn within 5 s from a decimated fused terrain
// whose values are the full layer's at the kept cells, a zoom refines it to the
// window's full resolution, the 3D view is drawn from a coarser decimation, and the
// downloads still link the full-resolution layer. The viewer's scripts come back
// compressed (gzip or br) when asked, identity when not; the page's cold-load bytes
// on the wire and decoded are printed (docs/performance.md, "The viewer").

import { open } from "node:fs/promises";

export const LARGE = { cols: 2520, rows: 2520, cell: 10 };
const DRAWN_WITHIN_MS = 5000;
// The 3D view (software WebGL in headless chromium) is drawn after the map: 3-4.5 s
// on 2 quiet cores, 5-6 s under a load of 8 (docs/performance.md, "The viewer").
const SURFACE_WITHIN_MS = 10000;

// A Surfer 7 binary grid: DSRB, GRID and DATA sections, heights south row first.
export function dsrb({ cols, rows, cell }) {
  const data = 8 * cols * rows;
  const buf = Buffer.alloc(12 + 8 + 72 + 8 + data);
  let at = 0;
  const tag = (t, size) => { buf.write(t, at, "latin1"); buf.writeInt32LE(size, at + 4); at += 8; };
  tag("DSRB", 4);
  buf.writeInt32LE(2, at); at += 4;
  tag("GRID", 72);
  buf.writeInt32LE(rows, at); buf.writeInt32LE(cols, at + 4); at += 8;
  const height = (c, r) => {
    const x = c * cell, y = r * cell;
    return 400 + 250 * Math.sin(x / 3100) * Math.cos(y / 4300) + 90 * Math.sin((x + 2 * y) / 1700);
  };
  for (const v of [cell / 2, cell / 2, cell, cell, 0, 1000, 0, 1.70141e38]) { buf.writeDoubleLE(v, at); at += 8; }
  tag("DATA", data);
  for (let r = 0; r < rows; r++) for (let c = 0; c < cols; c++, at += 8) buf.writeDoubleLE(height(c, r), at);
  return buf;
}

// Uploads the large terrain and plans a cheap one-UAV mission over it (a threat
// mountain, so the fused terrain is not the DEM); returns the job's id.
export async function largeJob(base) {
  const up = await fetch(`${base}/v1/terrains?name=large-hills.grd`, {
    method: "POST", headers: { "content-type": "application/octet-stream" }, body: dsrb(LARGE),
  });
  if (up.status !== 201) throw new Error(`upload: ${up.status} ${await up.text()}`);
  const terrain = await up.json();
  const size = LARGE.cols * LARGE.cell;
  const mission = { terrain_id: terrain.id, target: { x: 0.8 * size, y: 0.8 * size },
    uavs: [{ id: "uav-1", start: { x: 0.1 * size, y: 0.1 * size } }],
    threats: [{ id: "M1", center: { x: 0.45 * size, y: 0.5 * size },
      peak: { height_m: 500, spread_m: { x: 0.1 * size, y: 0.1 * size } } }],
    planner: { population: 10, iterations: 5, waypoints: 3, runs: 1, seed: 1 } };
  const sent = await fetch(`${base}/v1/missions`, { method: "POST", headers: { "content-type": "application/json" },
    body: JSON.stringify(mission) });
  if (sent.status !== 202) throw new Error(`submit: ${sent.status} ${await sent.text()}`);
  const { id } = await sent.json();
  for (let k = 0; k < 600; k++) {
    const job = await (await fetch(`${base}/v1/jobs/${id}`)).json();
    if (job.status === "succeeded") return id;
    if (job.status === "failed" || job.status === "canceled") throw new Error(`job ${id}: ${JSON.stringify(job.error)}`);
    await new Promise((done) => setTimeout(done, 500));
  }
  throw new Error(`job ${id} did not finish`);
}

// The full-resolution fused layer (ESRI ASCII, first data row north), parsed only
// at the cells asked for: `at(col, row)` with row 0 south.
async function fullLayer(base, jobId) {
  const text = await (await fetch(`${base}/v1/jobs/${jobId}/layers/fused.asc`)).text();
  const lines = text.split("\n");
  const head = {};
  let i = 0;
  for (; /^[a-zA-Z_]/.test(lines[i]); i++) {
    const [k, v] = lines[i].trim().split(/\s+/);
    head[k.toLowerCase()] = Number(v);
  }
  const rows = new Map();
  const at = (c, r) => {
    const fileRow = head.nrows - 1 - r;
    if (!rows.has(fileRow)) rows.set(fileRow, lines[i + fileRow].trim().split(/\s+/).map(Number));
    const v = rows.get(fileRow)[c];
    return v === head.nodata_value ? null : v;
  };
  return { head, at };
}

// The map's heatmap as drawn: its axes and values, and where its cells are.
const heatmapOf = (page) => page.evaluate(() => {
  const t = (document.getElementById("map").data || [])[0];
  return t && t.type === "heatmap" ? { meta: t.meta, x: Array.from(t.x), y: Array.from(t.y), z: t.z } : null;
});

// Whether the drawn heatmap's values are the full layer's at a few of its cells.
function sameAsLayer(drawn, layer) {
  const { head } = layer;
  const x0 = head.xllcorner ?? head.xllcenter - head.cellsize / 2, y0 = head.yllcorner ?? head.yllcenter - head.cellsize / 2;
  const bad = [];
  for (const [i, j] of [[0, 0], [drawn.y.length - 1, drawn.x.length - 1], [drawn.y.length >> 1, drawn.x.length >> 1],
    [drawn.y.length >> 2, (3 * drawn.x.length) >> 2], [(3 * drawn.y.length) >> 2, 1]]) {
    const c = Math.round((drawn.x[j] - x0) / head.cellsize - 0.5), r = Math.round((drawn.y[i] - y0) / head.cellsize - 0.5);
    const want = layer.at(c, r), got = drawn.z[i][j];
    if (want === null ? got !== null : Math.abs(got - want) > 1e-6 * Math.max(1, Math.abs(want))) {
      bad.push(`cell (${c}, ${r}): drawn ${got}, layer ${want}`);
    }
  }
  return bad;
}

// The large job's map and 3D view drawn soon after the page went idle, the values
// the layer's, a zoom refined to full resolution, the downloads full resolution.
export async function largeMapChecks(browser, check, base, jobId) {
  const page = await browser.newPage({ viewport: { width: 1400, height: 1800 } });
  const errors = [];
  page.on("console", (m) => { if (m.type() === "error") errors.push(m.text()); });
  page.on("pageerror", (e) => errors.push(String(e)));
  await page.goto(base + "/", { waitUntil: "load" });
  await page.waitForLoadState("networkidle");
  await page.waitForFunction(() => typeof openJob === "function" && document.querySelectorAll("#terrain-select option").length > 0,
    null, { timeout: 20000 });
  // The times the map's fused heatmap and the 3D surface are drawn, in the page
  // (the page's own clock: a poll from here would wait for its busy thread).
  const times = await page.evaluate((id) => new Promise((done) => {
    const t0 = performance.now(), at = {};
    const seen = () => {
      const map = document.getElementById("map"), t = (map.data || [])[0];
      if (!at.map && t && t.type === "heatmap" && t.meta === "fused" && map.dataset.layer === "fused") at.map = performance.now() - t0;
      const s = (document.getElementById("surface3d").data || [])[0];
      if (!at.surface && s && s.type === "surface") at.surface = performance.now() - t0;
      if (at.map && at.surface) { observer.disconnect(); done(at); }
    };
    const observer = new MutationObserver(seen);
    observer.observe(document.getElementById("views"), { subtree: true, childList: true, attributes: true });
    history.replaceState(null, "", `/?job=${id}`);
    openJob(id);
    setTimeout(() => done(at), 60000);
  }), jobId);
  const [drawn, surface] = [times.map && Math.round(times.map), times.surface && Math.round(times.surface)];
  check(drawn && drawn <= DRAWN_WITHIN_MS,
    `the map of the ${(LARGE.cols * LARGE.rows / 1e6).toFixed(2)} M-cell job is drawn ${drawn} ms after the idle page opened it (at most ${DRAWN_WITHIN_MS})`);
  const cells3d = await page.evaluate(() => {
    const t = (document.getElementById("surface3d").data || [])[0];
    return t ? t.z.length * t.z[0].length : 0;
  });
  check(surface && surface <= SURFACE_WITHIN_MS && cells3d > 0 && cells3d <= 20000,
    `the 3D view is drawn ${surface} ms after (at most ${SURFACE_WITHIN_MS}), from ${cells3d} cells (at most 20000)`);
  const map = await heatmapOf(page);
  const cells = map.x.length * map.y.length;
  check(cells > 40000 && cells <= 400000, `the map is drawn at about screen resolution (${map.x.length} x ${map.y.length})`);
  const layer = await fullLayer(base, jobId);
  const wrong = sameAsLayer(map, layer);
  check(wrong.length === 0, `the drawn heights are the full fused layer's at the kept cells (${wrong.join("; ")})`);
  // Zoom to a window of 200 x 150 cells: redrawn from that window at full resolution.
  const [xa, ya] = [map.x[Math.floor(map.x.length / 3)], map.y[Math.floor(map.y.length / 3)]];
  await page.evaluate(([x, y, w, h]) => Plotly.relayout("map", { "xaxis.range": [x, x + w], "yaxis.range": [y, y + h] }),
    [xa, ya, 200 * LARGE.cell, 150 * LARGE.cell]);
  const refined = await page.waitForFunction(() => {
    const t = document.getElementById("map").data[0];
    return t.x.length > 1 && t.x[1] - t.x[0] < 11;
  }, null, { timeout: 10000, polling: 50 }).then(() => true, () => false);
  const zoomed = await heatmapOf(page);
  check(refined && zoomed.x[0] <= xa && zoomed.x[zoomed.x.length - 1] >= xa + 200 * LARGE.cell - LARGE.cell,
    `a zoom redraws the window at full resolution (${zoomed.x.length} x ${zoomed.y.length}, step ${zoomed.x[1] - zoomed.x[0]} m)`);
  const zoomWrong = sameAsLayer(zoomed, layer);
  check(zoomWrong.length === 0, `the zoomed heights are the full layer's (${zoomWrong.join("; ")})`);
  const [download] = await Promise.all([page.waitForEvent("download", { timeout: 60000 }).catch(() => null),
    page.click('#download-buttons button[data-file="fused.asc"]')]);
  let head = "";
  if (download && await download.failure() === null) {
    const file = await open(await download.path());
    const { buffer, bytesRead } = await file.read(Buffer.alloc(64), 0, 64, 0);
    await file.close();
    head = buffer.subarray(0, bytesRead).toString().replace(/\s+/g, " ");
  }
  check(download && download.suggestedFilename() === "fused.asc" && head.startsWith(`ncols ${LARGE.cols} nrows ${LARGE.rows}`),
    `the downloads keep the full-resolution fused layer (fused.asc: ${head})`);
  check(errors.length === 0, `no console errors on the large terrain (${errors.join(" | ")})`);
  await page.close();
  return { drawn, surface };
}

// The viewer's scripts and the API's bodies come back compressed when asked.
export async function compressionChecks(check, base, jobId) {
  const paths = ["/viewer/plotly.min.js", "/viewer/app.js", "/viewer/map.js", "/openapi.json", `/v1/jobs/${jobId}`];
  for (const coding of ["gzip", "br"]) {
    for (const path of paths) {
      const r = await fetch(base + path, { headers: { "accept-encoding": coding } });
      const got = r.headers.get("content-encoding");
      check(r.ok && got === coding, `${path} comes back ${coding} when asked (content-encoding ${got})`);
      await r.arrayBuffer();
    }
  }
  const plain = await fetch(base + "/viewer/plotly.min.js", { headers: { "accept-encoding": "identity" } });
  check(plain.headers.get("content-encoding") === null, "the Plotly bundle is identity when no coding is accepted");
  await plain.arrayBuffer();
}

// The viewer's cold load in a fresh context: bytes on the wire and decoded, summed
// over every response (CDP's encodedDataLength and dataLength).
export async function coldLoad(browser, base) {
  const context = await browser.newContext();
  const page = await context.newPage();
  const cdp = await context.newCDPSession(page);
  await cdp.send("Network.enable");
  await cdp.send("Network.setCacheDisabled", { cacheDisabled: true });
  const decoded = new Map(), wire = new Map(), urls = new Map();
  cdp.on("Network.responseReceived", (e) => urls.set(e.requestId, e.response.url));
  cdp.on("Network.dataReceived", (e) => decoded.set(e.requestId, (decoded.get(e.requestId) || 0) + e.dataLength));
  cdp.on("Network.loadingFinished", (e) => wire.set(e.requestId, e.encodedDataLength));
  await page.goto(base + "/", { waitUntil: "load" });
  await page.waitForLoadState("networkidle");
  const sum = (m) => [...m.values()].reduce((a, b) => a + b, 0);
  const out = { requests: urls.size, wire: sum(wire), decoded: sum(decoded) };
  await context.close();
  return out;
}

// Everything of this file: the large job, the compression, the cold load.
export async function largeChecks(browser, check, base) {
  const load = await coldLoad(browser, base);
  console.log(`# cold load of /: ${load.requests} responses, ${load.wire} bytes on the wire, ${load.decoded} decoded`);
  check(load.wire < 0.5 * load.decoded, `the cold load is compressed on the wire (${load.wire} of ${load.decoded} bytes)`);
  const t = Date.now();
  const jobId = await largeJob(base);
  console.log(`# the large terrain uploaded and planned in ${Date.now() - t} ms (job ${jobId})`);
  await compressionChecks(check, base, jobId);
  const times = await largeMapChecks(browser, check, base, jobId);
  console.log(`# large job: map drawn ${times.drawn} ms, 3D view ${times.surface} ms after the idle page opened it`);
}
