// uav-planner viewer: the map's terrain at about the screen's resolution. The
// server decimates (every stride-th cell, the layer's own values): the page asks
// for the job's fused terrain at MAP_CELLS for the map and SURFACE_CELLS for the 3D view
// (app.js), and on a zoom or pan for the visible window at MAP_CELLS, which
// replaces the heatmap's data until the layer shown changes or the view is reset.
// The full-resolution layers stay in the downloads (exports.js). Uses app.js's
// `state` and api.js.
"use strict";

const MAP_CELLS = 250000;
const SURFACE_CELLS = 20000;
// The refined window: the layer it refines (the object drawMap would draw), its view.
const zoom = { base: null, view: null, asked: 0, timer: null };

// The job's fused terrain decimated to `cells` (optionally over a window); null
// when it cannot be had.
async function fusedView(job, cells, window = null) {
  try {
    return await api(jobPath(job, `/layers/fused.json?${drawQuery(cells, window)}`));
  } catch (e) {
    return null;
  }
}

// Resolves once the browser has painted what is drawn so far.
function nextFrame() {
  return new Promise((done) => requestAnimationFrame(() => setTimeout(done, 0)));
}

function drawQuery(cells, window) {
  const q = new URLSearchParams({ max_cells: String(cells) });
  if (window) {
    for (const [k, v] of Object.entries(window)) q.set(k, v.toFixed(3));
  }
  return q;
}

// What drawMap draws for layer `h`: its refined window when there is one.
function mapLayer(h) {
  return zoom.base === h && zoom.view ? zoom.view : h;
}

// A relayout of the map: a zoom or pan asks for the visible window (debounced),
// a reset (autorange, or a window holding the whole terrain) drops the refinement.
function refineMap(ev) {
  if (!Object.keys(ev).some((k) => /^[xy]axis\./.test(k))) return;
  clearTimeout(zoom.timer);
  zoom.timer = setTimeout(refineNow, 150);
}

async function refineNow() {
  const div = $("map"), fl = div._fullLayout, t = state.terrain;
  const base = (state.result && state.fused) || state.heights;
  if (!fl || !fl.xaxis || !fl.yaxis || !t || !base) return;
  const [x0, x1] = [...fl.xaxis.range].sort((a, b) => a - b), [y0, y1] = [...fl.yaxis.range].sort((a, b) => a - b);
  const box = terrainBox(t), asked = (zoom.asked += 1);
  let view = null;
  const whole = x0 <= box.lo.x && x1 >= box.hi.x && y0 <= box.lo.y && y1 >= box.hi.y;
  const misses = x0 >= box.hi.x || x1 <= box.lo.x || y0 >= box.hi.y || y1 <= box.lo.y;
  if (!whole && !misses) {
    const window = { x_min: x0, x_max: x1, y_min: y0, y_max: y1 };
    view = state.result && state.fused
      ? await fusedView(state.job, MAP_CELLS, window)
      : await api(`/v1/terrains/${encodeURIComponent(t.id)}/heights?${drawQuery(MAP_CELLS, window)}`).catch(() => null);
    if (!view) return;
  }
  // Overtaken by another zoom, or the layer changed while the window loaded.
  if (asked !== zoom.asked || base !== ((state.result && state.fused) || state.heights)) return;
  Object.assign(zoom, { base, view });
  const h = mapLayer(base);
  if (div.data && div.data[0] && div.data[0].type === "heatmap") {
    await Plotly.restyle(div, { x: [h.x], y: [h.y], z: [h.z] }, [0]);
    div.dataset.stride = String(h.stride);
  }
}
