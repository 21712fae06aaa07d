// uav-planner viewer: the basemap under the 2D map (GET /v1/basemap): tiles of the
// server's MBTiles file (or of --basemap-url's server) warped onto the terrain's
// planar frame. Web-Mercator tiles do not line up with a UTM grid, so each pixel of
// an image of the terrain's extent is looked up: its planar point -> lon/lat
// (bilinear in the server's control grid, GET /v1/terrains/{id}/lonlat) -> the
// mercator pixel at the chosen zoom -> the tile's pixel. The image is a Plotly
// layout image under the heatmap. Only for terrains placed exactly (by a CRS): the
// demo, placed about one point, gets a line saying why. map.js calls basemapUnder.
"use strict";

const BASEMAP_GRID = 17; // control points along each side
const BASEMAP_MAX_TILES = 64;
const basemap = { info: null, terrainId: null, image: null, extent: null };

function basemapInfo() {
  if (!basemap.info) basemap.info = api("/v1/basemap").catch(() => ({ configured: false }));
  return basemap.info;
}

// Called by drawMap with the heatmap trace and the layout: hides the terrain when
// unticked, puts the basemap image (once warped for this terrain) under it.
function basemapUnder(heatmap, layout) {
  const t = state.terrain;
  if (!$("terrain-shown").checked) heatmap.visible = false;
  if (basemap.terrainId !== t.id) {
    prepareBasemap(t).catch((e) => { $("basemap-note").textContent = `No basemap: ${e.message || e}`; });
    return;
  }
  const e = basemap.extent;
  if (!basemap.image || !e) return;
  layout.images = [{ source: basemap.image, name: "basemap", xref: "x", yref: "y", x: e.x0, y: e.y1,
    sizex: e.x1 - e.x0, sizey: e.y1 - e.y0, sizing: "stretch", xanchor: "left", yanchor: "top", layer: "below",
    opacity: Number($("basemap-opacity").value) }];
}

// Warps the basemap for terrain `t` (or says why there is none), then redraws.
async function prepareBasemap(t) {
  Object.assign(basemap, { terrainId: t.id, image: null, extent: null });
  const note = $("basemap-note"), map = $("map");
  note.textContent = "";
  map.dataset.basemap = "none";
  const info = await basemapInfo();
  $("basemap-controls").hidden = !info.configured;
  $("basemap-attribution").textContent = info.configured && info.attribution ? `Basemap: ${info.attribution}` : "";
  if (!info.configured || basemap.terrainId !== t.id) return;
  if (!t.position) {
    note.textContent = "No basemap: this terrain has no position on Earth.";
    return;
  }
  if (t.position.accuracy !== "exact") {
    note.textContent = "No basemap: this terrain is placed for convenience (about one point, not by a CRS), " +
      "so a map would not line up with it.";
    return;
  }
  note.textContent = "Loading the basemap\u2026";
  const grid = await api(`/v1/terrains/${encodeURIComponent(t.id)}/lonlat?n=${BASEMAP_GRID}`);
  const image = await warpBasemap(info, grid, Math.max(256, Math.min(1024, map.clientWidth || 800)));
  if (basemap.terrainId !== t.id) return;
  Object.assign(basemap, { image: image.url, extent: { x0: grid.x_min_m, x1: grid.x_max_m, y0: grid.y_min_m,
    y1: grid.y_max_m } });
  note.textContent = `Basemap at zoom ${image.zoom} (${image.tiles} tiles).`;
  map.dataset.basemap = "drawn";
  drawMap();
}

// Web-Mercator of a lon/lat, in [0, 1] (x east, y south).
function mercator(lon, lat) {
  const phi = (Math.max(-85.0511, Math.min(85.0511, lat)) * Math.PI) / 180;
  return [(lon + 180) / 360, (1 - Math.log(Math.tan(phi) + 1 / Math.cos(phi)) / Math.PI) / 2];
}

// The zoom where a tile pixel is about an image pixel, within the tileset's zooms
// and BASEMAP_MAX_TILES tiles; and the tiles' range.
function basemapZoom(info, merc, grid, width) {
  const n = grid.n, lat = grid.lat_deg[(n - 1) >> 1][(n - 1) >> 1];
  const metresPerPixel = (grid.x_max_m - grid.x_min_m) / width;
  const ideal = Math.log2((156543.03392 * Math.cos((lat * Math.PI) / 180)) / metresPerPixel);
  let z = Math.max(info.min_zoom, Math.min(info.max_zoom, Math.round(ideal)));
  const xs = merc.flat().map((p) => p[0]), ys = merc.flat().map((p) => p[1]);
  for (;;) {
    const side = 2 ** z, clamp = (v) => Math.max(0, Math.min(side - 1, Math.floor(v * side)));
    const range = { x0: clamp(Math.min(...xs)), x1: clamp(Math.max(...xs)), y0: clamp(Math.min(...ys)),
      y1: clamp(Math.max(...ys)) };
    const count = (range.x1 - range.x0 + 1) * (range.y1 - range.y0 + 1);
    if (count <= BASEMAP_MAX_TILES || z <= info.min_zoom) return { z, range };
    z--;
  }
}

// One tile's pixels (ImageData), or null when the server has none there. The
// server's own tiles go with the API key; another server's never do.
async function basemapTile(info, z, x, y) {
  const url = info.tiles.replace("{z}", z).replace("{x}", x).replace("{y}", y);
  const res = info.source === "mbtiles" ? await keyedFetch(url) : await fetch(url, { mode: "cors", credentials: "omit" });
  if (!res.ok) return null;
  const bitmap = await createImageBitmap(await res.blob());
  const canvas = document.createElement("canvas");
  Object.assign(canvas, { width: bitmap.width, height: bitmap.height });
  const ctx = canvas.getContext("2d");
  ctx.drawImage(bitmap, 0, 0);
  return ctx.getImageData(0, 0, bitmap.width, bitmap.height);
}

// The basemap as a PNG data URL of the terrain's extent, `width` pixels wide.
async function warpBasemap(info, grid, width) {
  const n = grid.n, ext = { w: grid.x_max_m - grid.x_min_m, h: grid.y_max_m - grid.y_min_m };
  let w = Math.round(width), h = Math.round((width * ext.h) / ext.w);
  if (h > 1024) { w = Math.round((w * 1024) / h); h = 1024; }
  w = Math.max(1, w); h = Math.max(1, h);
  const merc = grid.lat_deg.map((row, r) => row.map((lat, c) => mercator(grid.lon_deg[r][c], lat)));
  const { z, range } = basemapZoom(info, merc, grid, w);
  const tiles = new Map(), wanted = [];
  for (let ty = range.y0; ty <= range.y1; ty++) {
    for (let tx = range.x0; tx <= range.x1; tx++) {
      wanted.push(basemapTile(info, z, tx, ty).then((img) => { if (img) tiles.set(`${tx}/${ty}`, img); }));
    }
  }
  await Promise.all(wanted);
  const canvas = document.createElement("canvas");
  Object.assign(canvas, { width: w, height: h });
  const ctx = canvas.getContext("2d"), out = ctx.createImageData(w, h), side = 2 ** z;
  for (let j = 0; j < h; j++) {
    const v = (1 - (j + 0.5) / h) * (n - 1), r = Math.min(n - 2, Math.floor(v)), fv = v - r; // row 0 south
    for (let i = 0; i < w; i++) {
      const u = ((i + 0.5) / w) * (n - 1), c = Math.min(n - 2, Math.floor(u)), fu = u - c;
      const a = merc[r][c], b = merc[r][c + 1], d = merc[r + 1][c], e = merc[r + 1][c + 1];
      const mx = (a[0] * (1 - fu) + b[0] * fu) * (1 - fv) + (d[0] * (1 - fu) + e[0] * fu) * fv;
      const my = (a[1] * (1 - fu) + b[1] * fu) * (1 - fv) + (d[1] * (1 - fu) + e[1] * fu) * fv;
      const tx = Math.floor(mx * side), ty = Math.floor(my * side), tile = tiles.get(`${tx}/${ty}`);
      if (!tile) continue;
      const px = Math.min(tile.width - 1, Math.floor((mx * side - tx) * tile.width));
      const py = Math.min(tile.height - 1, Math.floor((my * side - ty) * tile.height));
      const from = (py * tile.width + px) * 4, to = (j * w + i) * 4;
      for (let k = 0; k < 4; k++) out.data[to + k] = tile.data[from + k];
    }
  }
  ctx.putImageData(out, 0, 0);
  return { url: canvas.toDataURL("image/png"), zoom: z, tiles: tiles.size };
}

// (app.js, which defines `$`, loads after this file.)
document.getElementById("basemap-opacity").addEventListener("input", () => state.terrain && drawMap());
document.getElementById("terrain-shown").addEventListener("change", () => state.terrain && drawMap());
