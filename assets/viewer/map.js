// uav-planner viewer: the 2D map. The terrain (the job's fused terrain once a job
// has run, the DEM before), the tracks, route points and holding orbits, and the
// mission's points as handles to drag: the target, each start, each threat's and
// no-fly zone's centre, and a radius handle on the east edge of each circle given
// by a radius; each vertex of a polygon zone (planar points only). A click on the map places what the click mode says. Every edit goes
// through setMission, so the JSON box follows. Uses app.js's `state` and helpers.
"use strict";

// The handles, in the order of the map's first annotations: what each one moves.
function missionHandles(m) {
  const handles = [{ kind: "target", at: m.target, label: "\u2605 target" }];
  (m.uavs || []).forEach((u, i) => handles.push({ kind: "start", i, at: u.start, label: `\u25b2 ${u.id}` }));
  (m.threats || []).forEach((t, i) => {
    const name = t.id || `T${i + 1}`;
    handles.push({ kind: "threat", i, at: t.center, label: `\u271b ${name}` });
    if (typeof t.radius_m === "number") {
      handles.push({ kind: "threat-radius", i, at: { x: t.center.x + t.radius_m, y: t.center.y }, label: "\u2194" });
    }
  });
  (Array.isArray(m.no_fly_zones) ? m.no_fly_zones : []).forEach((z, i) => {
    const name = z.id || `Z${i + 1}`;
    if (isPlanar(z.center) && typeof z.radius_m === "number") {
      handles.push({ kind: "zone", i, at: z.center, label: `\u2298 ${name}` });
      handles.push({ kind: "zone-radius", i, at: { x: z.center.x + z.radius_m, y: z.center.y }, label: "\u2194" });
    }
    (Array.isArray(z.polygon) ? z.polygon : []).forEach((v, k) => {
      if (isPlanar(v)) handles.push({ kind: "zone-vertex", i, k, at: v, label: k === 0 ? `\u2298 ${name}` : "\u25c6" });
    });
  });
  return handles;
}

// Whether a point is planar ({x, y}): lat/lon points are not drawn on the planar map.
function isPlanar(p) {
  return !!p && typeof p.x === "number" && typeof p.y === "number";
}

function handleAnnotation(h, k) {
  return { x: h.at.x, y: h.at.y, xref: "x", yref: "y", text: plotText(h.label), showarrow: false,
    font: { size: h.kind === "target" ? 16 : 13, color: "#000" }, bgcolor: "rgba(255,255,255,0.8)",
    bordercolor: "#000", borderwidth: 1, borderpad: 2, captureevents: true, name: `handle-${k}`,
    hovertext: `${plotText(h.label)}: x ${h.at.x.toFixed(0)} m, y ${h.at.y.toFixed(0)} m (drag to move)` };
}

// Applies a dragged handle's new position (x, y) to the mission.
function moveHandle(m, h, x, y) {
  const at = { x: Math.round(x), y: Math.round(y) };
  const radius = (c) => Math.max(1, Math.round(Math.hypot(at.x - c.x, at.y - c.y)));
  if (h.kind === "target") m.target = at;
  if (h.kind === "start") m.uavs[h.i].start = at;
  if (h.kind === "threat") m.threats[h.i].center = at;
  if (h.kind === "threat-radius") m.threats[h.i].radius_m = radius(m.threats[h.i].center);
  if (h.kind === "zone") m.no_fly_zones[h.i].center = at;
  if (h.kind === "zone-radius") m.no_fly_zones[h.i].radius_m = radius(m.no_fly_zones[h.i].center);
  if (h.kind === "zone-vertex") m.no_fly_zones[h.i].polygon[h.k] = at;
  return m;
}

function threatShapes(m) {
  const shapes = [];
  for (const t of m.threats || []) {
    const r = t.radius_m || (t.peak ? Math.max(t.peak.spread_m.x, t.peak.spread_m.y) : 0);
    shapes.push({ type: "circle", xref: "x", yref: "y", x0: t.center.x - r, x1: t.center.x + r,
      y0: t.center.y - r, y1: t.center.y + r, line: { color: t.peak ? "#8c2d04" : "#b00020", width: 2, dash: "dot" } });
  }
  for (const z of Array.isArray(m.no_fly_zones) ? m.no_fly_zones : []) {
    if (isPlanar(z.center) && typeof z.radius_m === "number") {
      shapes.push({ type: "circle", xref: "x", yref: "y", x0: z.center.x - z.radius_m, x1: z.center.x + z.radius_m,
        y0: z.center.y - z.radius_m, y1: z.center.y + z.radius_m, fillcolor: "rgba(0,0,0,0.25)", line: { color: "#000" } });
    }
    // A polygon and its holes, the holes lighter: dashed when the zone has a band.
    const rings = [z.polygon, ...(z.holes || [])].filter((r) => Array.isArray(r) && r.length >= 3 && r.every(isPlanar));
    rings.forEach((ring, k) => {
      const path = ring.map((v, j) => `${j ? "L" : "M"}${v.x},${v.y}`).join(" ") + " Z";
      const banded = typeof z.floor_m === "number" || typeof z.ceiling_m === "number";
      shapes.push({ type: "path", xref: "x", yref: "y", path, fillcolor: k ? "rgba(255,255,255,0.45)" : "rgba(0,0,0,0.25)",
        line: { color: "#000", dash: banded ? "dash" : "solid" } });
    });
  }
  return shapes;
}

// The axes' ranges: the terrain's extent, grown to hold every point of the mission.
function mapRanges(m) {
  const box = terrainBox(state.terrain);
  const xs = [box.lo.x, box.hi.x], ys = [box.lo.y, box.hi.y];
  for (const h of missionHandles(m)) { xs.push(h.at.x); ys.push(h.at.y); }
  const pad = 0.02 * Math.max(box.hi.x - box.lo.x, box.hi.y - box.lo.y);
  return { x: [Math.min(...xs) - pad, Math.max(...xs) + pad], y: [Math.min(...ys) - pad, Math.max(...ys) + pad] };
}

function drawMap() {
  const m = state.mission || defaultMission(state.terrain);
  const fused = state.result && state.fused, h = mapLayer(fused || state.heights); // zoom.js: a zoom's window
  if (!h || !state.terrain) return;
  const traces = [{ type: "heatmap", x: h.x, y: h.y, z: h.z, colorscale: "Earth", colorbar: { title: { text: "m" } },
    meta: fused ? "fused" : "dem", hovertemplate: "x %{x:.0f} m<br>y %{y:.0f} m<br>z %{z:.0f} m<extra></extra>" }];
  const result = state.result;
  const handles = missionHandles(m);
  const annotations = handles.map(handleAnnotation);
  if (result) {
    result.tracks.forEach((t, i) => traces.push({
      type: "scatter", mode: "lines", name: plotText(t.uav_id), x: t.points.map((p) => p.x), y: t.points.map((p) => p.y),
      line: { color: COLOURS[i % COLOURS.length], width: 3 }, meta: "track", legendgroup: `uav-${i}`,
      text: t.points.map((p) => pointHover(t, p)), hovertemplate: "%{text}<extra></extra>",
    }));
    result.tracks.forEach((t, i) => traces.push(...flightTraces(t, i, annotations)));
    traces.push(positionsTrace(state.fleet, state.time));
  }
  const wind = windAnnotation(m.wind);
  if (wind) annotations.push(wind);
  const ranges = mapRanges(m);
  const what = fused ? "fused terrain (DEM and threat mountains)" : "DEM";
  const div = $("map");
  const legendRows = Math.ceil(traces.filter((t) => t.showlegend !== false && t.type === "scatter").length /
    Math.max(1, Math.floor((div.clientWidth || 800) / 140)));
  // Metres in full ("4062500", not "4.0625M"); the legend below the x axis's title,
  // in rows of its own, and the title on two lines so a narrow map does not clip it.
  const axis = (title, range) => ({ title: { text: title }, range, tickformat: "d", automargin: true });
  const layout = { title: { text: `${plotText(state.terrain.name)}<br><span style="font-size:12px">${what}</span>` },
    shapes: threatShapes(m), annotations, xaxis: axis("x (m)", ranges.x),
    yaxis: Object.assign(axis("y (m)", ranges.y), { scaleanchor: "x" }),
    margin: { t: 56, r: 10, b: 50 + 24 * legendRows, l: 60 },
    legend: { orientation: "h", x: 0, xanchor: "left", yref: "container", y: 0, yanchor: "bottom" },
    // Zoom and pan survive redraws of one terrain; a dragged handle never outlives
    // the draw that follows (the mission says where the handles are).
    uirevision: state.terrain.id, editrevision: (drawMap.count = (drawMap.count || 0) + 1) };
  basemapUnder(traces[0], layout); // basemap.js: the map under the terrain
  Plotly.react("map", traces, layout, Object.assign({}, PLOT_CONFIG, { edits: { annotationPosition: true } }));
  div.dataset.trackCount = result ? String(result.tracks.length) : "0";
  div.dataset.layer = traces[0].meta;
  if (!div.dataset.bound) {
    div.dataset.bound = "1";
    div.on("plotly_click", (ev) => placePoint(clickedAt(div, ev)));
    div.on("plotly_relayout", (ev) => { dragged(ev); refineMap(ev); });
    bindCursor(div);
    bindOutsideClicks(div);
  }
  const unplaced = unplacedZones(m);
  mapStatus(unplaced ? `${unplaced} no-fly zone(s) given in lat/lon or as GeoJSON are drawn once planned ` +
    "(the job holds them in metres)." : "");
  div.dataset.ready = "1";
}

// How many no-fly zones the planar map cannot draw yet: those in lat/lon, or the
// features of a GeoJSON FeatureCollection.
function unplacedZones(m) {
  const z = m.no_fly_zones;
  if (z && !Array.isArray(z)) return Array.isArray(z.features) ? z.features.length : 0;
  const placed = (zone) => isPlanar(zone.center) || (Array.isArray(zone.polygon) && zone.polygon.length > 0 &&
    zone.polygon.every(isPlanar));
  return (z || []).filter((zone) => !placed(zone)).length;
}

// The line over the map: "Loading..." until it is drawn, then what a click did not
// do (empty: hidden).
function mapStatus(text, kind = "note") {
  const s = $("map-status");
  s.textContent = text;
  s.className = text ? kind : "";
}

// A click on the plot area off the terrain (where the heatmap has no cell, so
// Plotly reports no click) says why nothing was placed. A drag (a zoom box or a
// handle) is not a click.
function bindOutsideClicks(div) {
  let down = null;
  div.addEventListener("mousedown", (ev) => { down = { x: ev.clientX, y: ev.clientY }; });
  div.addEventListener("click", (ev) => {
    const moved = down ? Math.hypot(ev.clientX - down.x, ev.clientY - down.y) : 0;
    const at = axesPoint(div, ev.clientX, ev.clientY);
    if (!at || moved > 4 || insideTerrain(state.terrain, at)) return;
    const box = terrainBox(state.terrain);
    mapStatus(`Nothing placed: x ${at.x.toFixed(0)} m, y ${at.y.toFixed(0)} m is outside the terrain ` +
      `(x ${box.lo.x.toFixed(0)} to ${box.hi.x.toFixed(0)} m, y ${box.lo.y.toFixed(0)} to ${box.hi.y.toFixed(0)} m).`);
  });
}

// The metres under a mouse position on the map's axes; null outside the plot area.
function axesPoint(div, clientX, clientY) {
  const fl = div._fullLayout, box = div.querySelector(".nsewdrag");
  if (!fl || !fl.xaxis || !fl.yaxis || !box) return null;
  const r = box.getBoundingClientRect();
  if (clientX < r.left || clientX > r.right || clientY < r.top || clientY > r.bottom) return null;
  return { x: fl.xaxis.p2l(clientX - r.left), y: fl.yaxis.p2l(clientY - r.top) };
}

// Where a click landed, in metres: from the mouse position on the axes (so not
// snapped to the heatmap's decimated cells), else the clicked point's.
function clickedAt(div, ev) {
  return (ev.event && axesPoint(div, ev.event.clientX, ev.event.clientY)) || { x: ev.points[0].x, y: ev.points[0].y };
}

// A handle was dragged: Plotly reports "annotations[k].x" and ".y".
function dragged(ev) {
  const moved = new Map();
  for (const [key, v] of Object.entries(ev)) {
    const hit = /^annotations\[(\d+)\]\.([xy])$/.exec(key);
    if (hit) moved.set(Number(hit[1]), Object.assign(moved.get(Number(hit[1])) || {}, { [hit[2]]: v }));
  }
  if (!moved.size) return;
  try {
    const m = readForm(missionFromEditor());
    const handles = missionHandles(m);
    for (const [k, at] of moved) {
      const h = handles[k];
      if (!h) continue; // a holding label: not a handle
      moveHandle(m, h, at.x ?? h.at.x, at.y ?? h.at.y);
    }
    setMission(m);
  } catch (e) {
    showError(e);
  }
}

// The mission's wind as an arrow in the map's top-right corner, pointing where it
// blows (from `from_deg`, clockwise from north; the map's north is the grid's, a
// fraction of a degree off true north on a UTM terrain), labelled with its speed:
// the wind itself, or its strongest layer.
function windAnnotation(w) {
  if (!w) return null;
  const layers = Array.isArray(w.layers) ? w.layers : [];
  const strongest = layers.reduce((a, l) => (!a || l.speed_mps > a.speed_mps ? l : a), null);
  const shown = typeof w.speed_mps === "number" ? w : strongest;
  if (!shown || !(shown.speed_mps > 0)) return null;
  const to = ((shown.from_deg + 180) * Math.PI) / 180;
  const from = String(Math.round(shown.from_deg) % 360).padStart(3, "0");
  const text = `wind ${shown.speed_mps} m/s from ${from}\u00b0` + (shown === w ? "" : " (strongest layer)");
  // The tail 40 px from the head, up the wind (screen y grows downwards).
  return { x: 0.97, y: 0.95, xref: "paper", yref: "paper", showarrow: true, arrowhead: 2, arrowsize: 1.5,
    arrowwidth: 2, arrowcolor: "#1f4e79", ax: -40 * Math.sin(to), ay: 40 * Math.cos(to), text: plotText(text),
    font: { size: 12, color: "#1f4e79" }, bgcolor: "rgba(255,255,255,0.8)", name: "wind" };
}

// A click: the target, a new UAV start, a new threat (radar) or no-fly zone there,
// as `mode` says (by default the "A click places" choice).
function placePoint(at, mode = document.querySelector("input[name=click-mode]:checked").value) {
  if (!(Number.isFinite(at.x) && Number.isFinite(at.y))) return;
  mapStatus("");
  const m = readForm(missionFromEditor());
  const p = { x: Math.round(at.x), y: Math.round(at.y) };
  const box = terrainBox(state.terrain), size = Math.max(box.hi.x - box.lo.x, box.hi.y - box.lo.y);
  if (mode === "target") m.target = p;
  if (mode === "uav") {
    m.uavs = m.uavs || [];
    m.uavs.push({ id: freeId(m.uavs, "uav-"), start: p });
  }
  if (mode === "threat") {
    m.threats = m.threats || [];
    m.threats.push({ id: freeId(m.threats, "T"), center: p, radius_m: Math.round(size / 10) });
  }
  if (mode === "zone" && m.no_fly_zones && !Array.isArray(m.no_fly_zones)) {
    return mapStatus("The no-fly zones are a GeoJSON FeatureCollection: add a zone to it in the mission JSON.");
  }
  if (mode === "zone") {
    m.no_fly_zones = m.no_fly_zones || [];
    m.no_fly_zones.push({ id: freeId(m.no_fly_zones, "Z"), center: p, radius_m: Math.round(size / 20) });
  }
  setMission(m);
}

// The first `${prefix}${n}` no item of `list` is named.
function freeId(list, prefix) {
  const taken = new Set(list.map((x) => x.id));
  let n = list.length + 1;
  while (taken.has(`${prefix}${n}`)) n++;
  return `${prefix}${n}`;
}

// A track's route points (hover: the turn radius) and its holding orbit (dashed,
// labelled with hold_s); pushes the orbit's label onto `annotations`.
function flightTraces(t, i, annotations) {
  const colour = COLOURS[i % COLOURS.length], name = plotText(t.uav_id), out = [];
  const route = t.route || [];
  if (route.length) {
    out.push({ type: "scatter", mode: "markers", name: `${name} route`, meta: "route", legendgroup: `uav-${i}`,
      showlegend: false, x: route.map((r) => r.x), y: route.map((r) => r.y),
      marker: { symbol: "circle", size: 7, color: "#fff", line: { color: colour, width: 2 } },
      text: route.map((r) => `${name} route point<br>` +
        (typeof r.turn_radius_m === "number" ? `turn radius ${r.turn_radius_m.toFixed(0)} m` : "no turn") +
        (typeof r.t_s === "number" ? `<br>t ${r.t_s.toFixed(1)} s` : "")),
      hovertemplate: "%{text}<extra></extra>" });
  }
  const h = t.holding;
  if (h && h.center && h.radius_m > 0) {
    const n = 72, a = Array.from({ length: n + 1 }, (_, k) => (2 * Math.PI * k) / n);
    out.push({ type: "scatter", mode: "lines", name: `${name} holding`, meta: "holding", legendgroup: `uav-${i}`,
      x: a.map((v) => h.center.x + h.radius_m * Math.cos(v)), y: a.map((v) => h.center.y + h.radius_m * Math.sin(v)),
      line: { color: colour, dash: "dash", width: 2 }, hoverinfo: "skip" });
    annotations.push(Object.assign(holdingLabelAt(h, (state.mission || {}).target), {
      text: `${name} hold ${Number(h.hold_s).toFixed(0)} s`, showarrow: false, font: { color: colour },
      bgcolor: "rgba(255,255,255,0.7)" }));
  }
  return out;
}

// Where a holding orbit's label goes: outside the orbit on the side away from the
// target (below it when the target is at its centre), so it never covers the
// target; as the server's map does.
function holdingLabelAt(h, target) {
  const dx = target ? h.center.x - target.x : 0, dy = target ? h.center.y - target.y : 0, d = Math.hypot(dx, dy);
  const [ux, uy] = d < 1 ? [0, -1] : [dx / d, dy / d];
  return { x: h.center.x + ux * h.radius_m, y: h.center.y + uy * h.radius_m, xref: "x", yref: "y",
    xanchor: ux > 0.35 ? "left" : ux < -0.35 ? "right" : "center",
    yanchor: uy > 0.35 ? "bottom" : uy < -0.35 ? "top" : "middle" };
}

// ---------- the cursor's position ----------

// Under the map: the cursor's planar x, y and (from the server, the transform the
// tracks and exports use) its latitude and longitude, with the CRS's name. One
// request at a time; the latest position wins.
const cursor = { pending: null, busy: false };

function bindCursor(div) {
  div.addEventListener("mousemove", (ev) => {
    const at = state.terrain && axesPoint(div, ev.clientX, ev.clientY);
    if (!at) return;
    cursor.pending = at;
    showCursor();
  });
}

async function showCursor() {
  if (cursor.busy || !cursor.pending) return;
  const at = cursor.pending, t = state.terrain;
  cursor.pending = null;
  const planar = `x ${at.x.toFixed(0)} m, y ${at.y.toFixed(0)} m`;
  if (!t.position) {
    $("cursor-readout").textContent = `${planar} (the terrain has no position on Earth)`;
    return showCursor();
  }
  cursor.busy = true;
  try {
    const query = new URLSearchParams({ x: at.x.toFixed(2), y: at.y.toFixed(2) });
    const p = await api(`/v1/terrains/${encodeURIComponent(t.id)}/position?${query}`);
    const crs = p.crs ? `from ${p.crs}` : "placed by lat/lon";
    $("cursor-readout").textContent = `${planar} = ${p.lat_deg.toFixed(6)}, ${p.lon_deg.toFixed(6)} ` +
      `(WGS 84; ${crs}, ${p.accuracy})`;
    Object.assign($("cursor-readout").dataset, { x: query.get("x"), y: query.get("y") });
    $("cursor-readout").dataset.lat = String(p.lat_deg);
    $("cursor-readout").dataset.lon = String(p.lon_deg);
  } catch (e) {
    $("cursor-readout").textContent = `${planar} (${e.message || e})`;
  } finally {
    cursor.busy = false;
  }
  showCursor();
}
