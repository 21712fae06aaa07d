// uav-planner viewer: choose or upload a terrain, place points, plan, watch the
// job's progress over server-sent events, and read the result. No build step, no
// network beyond this server (Plotly is vendored and served from /viewer/).
// Data from the server is never parsed as HTML: text goes in with textContent and
// elements are built with the DOM (the page's CSP allows no inline script either).
// The API calls, the API key and the event stream are in api.js, loaded first; the
// fleet in time in flight.js (timing) and fleet.js (slider, separation, flight
// table); the profile, convergence and 3D plots in plots.js.
"use strict";

const $ = (id) => document.getElementById(id);
const COLOURS = ["#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#e377c2", "#8c564b"];
const state = {
  terrain: null, heights: null, mission: null, job: null, events: null, result: null,
  fleet: null, time: 0, player: null, // the timed tracks (flight.js), the slider's t, the play timer
};

function showError(e) {
  $("error").textContent = e ? String(e.message || e) : "";
}

// ---------- mission state <-> form ----------

function defaultMission() {
  return { target: { x: 0, y: 0 }, uavs: [], threats: [] };
}

function readForm(m) {
  const num = (id) => Number($(id).value);
  m.planner = Object.assign({}, m.planner, {
    algorithm: $("p-algorithm").value, population: num("p-population"), iterations: num("p-iterations"),
    waypoints: num("p-waypoints"), runs: num("p-runs"), seed: num("p-seed"),
  });
  m.cost = { threat_weight: num("p-beta") };
  m.constraints = Object.assign({}, m.constraints, {
    clearance_m: num("p-clearance"), max_climb_deg: num("p-climb"), max_turn_deg: num("p-turn"),
    max_bank_deg: num("p-bank"),
  });
  const c = Object.assign({}, m.coordination, {
    separation: { horizontal_m: num("p-sep-h"), vertical_m: num("p-sep-v") }, holding: $("p-holding").value,
  });
  // Both interval fields empty: the server's default (from the separation and speeds).
  if ($("p-dtmin").value === "" && $("p-dtmax").value === "") delete c.interval_s;
  else c.interval_s = { min: num("p-dtmin"), max: num("p-dtmax") };
  m.coordination = c;
  return m;
}

function writeForm(m) {
  const p = m.planner || {}, c = m.constraints || {}, co = m.coordination || {}, k = co.interval_s || {};
  const set = (id, v) => { if (v !== undefined && v !== null) $(id).value = v; };
  set("p-algorithm", p.algorithm); set("p-population", p.population); set("p-iterations", p.iterations);
  set("p-waypoints", p.waypoints); set("p-runs", p.runs); set("p-seed", p.seed);
  set("p-beta", (m.cost || {}).threat_weight); set("p-clearance", c.clearance_m);
  set("p-climb", c.max_climb_deg); set("p-turn", c.max_turn_deg); set("p-bank", c.max_bank_deg);
  $("p-dtmin").value = k.min ?? ""; $("p-dtmax").value = k.max ?? "";
  const sep = co.separation || {};
  set("p-sep-h", sep.horizontal_m); set("p-sep-v", sep.vertical_m); set("p-holding", co.holding);
}

function missionFromEditor() {
  const text = $("mission-json").value.trim();
  return text ? JSON.parse(text) : defaultMission();
}

function setMission(m) {
  state.mission = m;
  $("mission-json").value = JSON.stringify(m, null, 2);
  drawMap();
}

// ---------- terrains ----------

async function loadTerrains(select) {
  const list = await api("/v1/terrains");
  const sel = $("terrain-select");
  sel.replaceChildren();
  for (const t of list.terrains) {
    const o = document.createElement("option");
    o.value = t.id;
    o.textContent = `${t.name} (${t.id}, ${t.cols} x ${t.rows})`;
    sel.appendChild(o);
  }
  if (select) sel.value = select;
  await chooseTerrain(sel.value);
}

async function chooseTerrain(id) {
  if (!id) return;
  state.terrain = await api(`/v1/terrains/${encodeURIComponent(id)}`);
  state.heights = await api(`/v1/terrains/${encodeURIComponent(id)}/heights?max_cells=40000`);
  const t = state.terrain;
  $("terrain-info").textContent =
    `${t.format}, ${t.cols} x ${t.rows} cells of ${t.cell_size_m.x.toFixed(1)} x ${t.cell_size_m.y.toFixed(1)} m, ` +
    `heights ${t.z_min.toFixed(0)}-${t.z_max.toFixed(0)} m` +
    (t.geodetic_anchor
      ? `; at ${t.geodetic_anchor.lat_deg.toFixed(5)}, ${t.geodetic_anchor.lon_deg.toFixed(5)}` +
        positionNote(t.geodetic_anchor)
      : "; no position on Earth (GeoJSON, KML and QGC exports need one)");
  drawMap();
}

// What the terrain view reports about its position's accuracy, when it reports it.
function positionNote(anchor) {
  const error = anchor.tangent_plane_max_error_m;
  return typeof error === "number" ? ` (conversion error up to ${error.toFixed(2)} m)` : "";
}

// Hover text of a track point: planar, its position on Earth as the result gives
// it (the viewer never converts), altitude and height above the DEM.
function pointHover(p) {
  const where = p.lat !== undefined && p.lon !== undefined ? `<br>${p.lat.toFixed(6)}, ${p.lon.toFixed(6)}` : "";
  return `x ${p.x.toFixed(0)} m, y ${p.y.toFixed(0)} m${where}<br>z ${p.z.toFixed(1)} m, ${p.agl_m.toFixed(1)} m above ground`;
}

async function uploadTerrain(file) {
  const bytes = await file.arrayBuffer();
  const query = new URLSearchParams({ name: file.name });
  const [lat, lon] = [$("upload-lat").value, $("upload-lon").value];
  if (lat !== "" || lon !== "") {
    query.set("lat", lat);
    query.set("lon", lon);
    query.set("anchor", $("upload-anchor").value);
  }
  const t = await api(`/v1/terrains?${query}`, {
    method: "POST", headers: { "content-type": "application/octet-stream" }, body: bytes,
  });
  await loadTerrains(t.id);
}

// ---------- the map ----------

function threatShapes(m) {
  const shapes = [];
  for (const t of m.threats || []) {
    const r = t.radius_m || (t.peak ? Math.max(t.peak.spread_m.x, t.peak.spread_m.y) : 0);
    shapes.push({ type: "circle", xref: "x", yref: "y", x0: t.center.x - r, x1: t.center.x + r,
      y0: t.center.y - r, y1: t.center.y + r, line: { color: t.peak ? "#8c2d04" : "#b00020", width: 2, dash: "dot" } });
  }
  for (const z of m.no_fly_zones || []) {
    shapes.push({ type: "circle", xref: "x", yref: "y", x0: z.center.x - z.radius_m, x1: z.center.x + z.radius_m,
      y0: z.center.y - z.radius_m, y1: z.center.y + z.radius_m, fillcolor: "rgba(0,0,0,0.25)", line: { color: "#000" } });
  }
  return shapes;
}

function drawMap() {
  const h = state.heights, m = state.mission || defaultMission();
  if (!h) return;
  const traces = [{ type: "heatmap", x: h.x, y: h.y, z: h.z, colorscale: "Earth", colorbar: { title: { text: "m" } },
    hovertemplate: "x %{x:.0f} m<br>y %{y:.0f} m<br>z %{z:.0f} m<extra></extra>" }];
  const result = state.result;
  const annotations = [];
  if (result) {
    result.tracks.forEach((t, i) => traces.push({
      type: "scatter", mode: "lines", name: plotText(t.uav_id), x: t.points.map((p) => p.x), y: t.points.map((p) => p.y),
      line: { color: COLOURS[i % COLOURS.length], width: 3 }, meta: "track", legendgroup: `uav-${i}`,
      text: t.points.map(pointHover), hovertemplate: "%{text}<extra></extra>",
    }));
    result.tracks.forEach((t, i) => traces.push(...flightTraces(t, i, annotations)));
  }
  traces.push({ type: "scatter", mode: "markers+text", name: "starts", text: m.uavs.map((u) => plotText(u.id)),
    textposition: "top center", x: m.uavs.map((u) => u.start.x), y: m.uavs.map((u) => u.start.y),
    marker: { symbol: "triangle-up", size: 12, color: "#fff", line: { color: "#000", width: 1.5 } } });
  traces.push({ type: "scatter", mode: "markers", name: "target", x: [m.target.x], y: [m.target.y],
    marker: { symbol: "star", size: 18, color: "#ffd700", line: { color: "#000", width: 1.5 } } });
  if (result) traces.push(positionsTrace(state.fleet, state.time));
  const layout = { title: { text: state.terrain ? plotText(state.terrain.name) : "" }, shapes: threatShapes(m), annotations,
    xaxis: { title: { text: "x (m)" } }, yaxis: { title: { text: "y (m)" }, scaleanchor: "x" },
    margin: { t: 40, r: 10, b: 40, l: 60 }, legend: { orientation: "h" } };
  Plotly.react("map", traces, layout, { responsive: true });
  const div = $("map");
  div.dataset.trackCount = result ? String(result.tracks.length) : "0";
  if (!div.dataset.clickBound) {
    div.dataset.clickBound = "1";
    div.on("plotly_click", (ev) => placePoint(ev.points[0].x, ev.points[0].y));
  }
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
    annotations.push({ x: h.center.x, y: h.center.y + h.radius_m, xref: "x", yref: "y", yanchor: "bottom",
      text: `${name} hold ${Number(h.hold_s).toFixed(0)} s`, showarrow: false, font: { color: colour },
      bgcolor: "rgba(255,255,255,0.7)" });
  }
  return out;
}

function placePoint(x, y) {
  const m = readForm(missionFromEditor());
  const mode = document.querySelector("input[name=click-mode]:checked").value;
  if (mode === "target") {
    m.target = { x, y };
  } else {
    m.uavs.push({ id: `uav-${m.uavs.length + 1}`, start: { x, y } });
  }
  setMission(m);
}

// ---------- jobs ----------

async function submit() {
  showError(null);
  let m;
  try {
    m = readForm(missionFromEditor());
  } catch (e) {
    return showError(`the mission JSON does not parse: ${e.message}`);
  }
  m.terrain_id = $("terrain-select").value;
  setMission(m);
  try {
    const receipt = await api("/v1/missions", {
      method: "POST", headers: { "content-type": "application/json" }, body: JSON.stringify(m),
    });
    history.replaceState(null, "", `/?job=${encodeURIComponent(receipt.id)}`);
    watch(receipt.id);
    refreshJobs();
  } catch (e) {
    showError(e);
  }
}

function watch(id) {
  if (state.events) state.events.abort();
  state.job = id;
  state.result = null;
  state.fleet = null;
  stopPlaying();
  $("cancel").disabled = false;
  $("progress").value = 0;
  $("job-status").textContent = `job ${id}: queued`;
  const events = new AbortController();
  state.events = events;
  let finished = false;
  const on = (type, data) => {
    if (type === "progress") {
      const p = JSON.parse(data);
      $("progress").value = p.fraction;
      $("job-status").textContent = `job ${id}: ${p.phase || "running"} ${(100 * p.fraction).toFixed(0)} %`;
    }
    if (type === "status") {
      const s = JSON.parse(data);
      $("job-status").textContent = `job ${id}: ${s.status}`;
      if (["succeeded", "failed", "canceled"].includes(s.status)) {
        finished = true;
        events.abort();
        $("cancel").disabled = true;
        openJob(id);
      }
    }
  };
  readEvents(jobPath(id, "/events"), events.signal, on)
    .catch(() => {})
    .finally(() => { if (!finished && !events.signal.aborted) openJob(id); });
}

async function openJob(id) {
  try {
    const job = await api(jobPath(id));
    state.job = id;
    $("job-status").textContent = `job ${id}: ${job.status}`;
    if (job.mission) {
      writeForm(job.mission);
      if ($("terrain-select").value !== job.terrain_id) await loadTerrains(job.terrain_id);
      setMission(job.mission);
    }
    if (job.status === "queued" || job.status === "running") return watch(id);
    $("cancel").disabled = true;
    $("progress").value = job.status === "succeeded" ? 1 : $("progress").value;
    if (job.error) showError(`${job.error.title}: ${job.error.detail}`);
    if (job.result) showResult(job.result);
    refreshJobs();
  } catch (e) {
    showError(e);
  }
}

async function cancel() {
  if (!state.job) return;
  try {
    await api(jobPath(state.job, "/cancel"), { method: "POST" });
  } catch (e) {
    showError(e);
  }
}

async function refreshJobs() {
  try {
    const list = await api("/v1/jobs?limit=20");
    const ul = $("job-list");
    ul.replaceChildren();
    for (const j of list.jobs) {
      const href = `/?job=${encodeURIComponent(j.id)}`;
      const a = el("a", String(j.id).slice(0, 12), { href });
      a.addEventListener("click", (ev) => { ev.preventDefault(); history.replaceState(null, "", href); openJob(j.id); });
      const li = el("li");
      li.append(a, ` ${j.status} `, el("span", j.created_at, { class: "muted" }));
      ul.appendChild(li);
    }
  } catch (e) {
    $("server-status").textContent = String(e.message || e);
  }
}

// ---------- results ----------

function showResult(result) {
  state.result = result;
  state.fleet = timedFleet(result);
  state.time = 0;
  drawMap();
  setupSlider(state.fleet);
  drawCoordination(result.coordination);
  drawSeparation(state.fleet);
  drawTables(result);
  drawProfiles(result);
  drawConvergence(result);
  draw3d(result);
}

function drawCoordination(c) {
  const el = $("coordination-state");
  el.textContent = c.state;
  el.dataset.state = c.state;
  let detail = "";
  if (c.state === "sequential") detail = `interval ${c.interval_s.toFixed(1)} s`;
  if (c.state === "infeasible") detail = c.conflicts.map((k) => k.detail).join("; ");
  $("coordination-detail").textContent = detail;
  const order = [...c.arrivals].sort((a, b) => a.rank - b.rank);
  const traces = [{ type: "bar", orientation: "h", name: "arrival window", y: order.map((a) => plotText(a.uav_id)),
    x: order.map((a) => a.window_s.max - a.window_s.min), base: order.map((a) => a.window_s.min),
    marker: { color: "rgba(31,119,180,0.3)" } },
  { type: "scatter", mode: "markers", name: "arrival", y: order.map((a) => plotText(a.uav_id)),
    x: order.map((a) => a.arrival_time_s), marker: { symbol: "diamond", size: 12, color: "#d62728" },
    text: order.map((a) => (a.speed_mps ? `${a.speed_mps.toFixed(1)} m/s` : "")) }];
  Plotly.react("timeline", traces, { title: { text: `arrival timeline: ${c.state}` }, barmode: "overlay",
    xaxis: { title: { text: "time (s)" } }, margin: { t: 40, r: 10, b: 40, l: 80 } }, { responsive: true });
}

function cell(v, digits = 1) {
  return v === null || v === undefined ? "-" : Number(v).toFixed(digits);
}

// A table of text cells: the first row is the header.
function table(id, head, rows) {
  const t = el("table", null, { id });
  const tr = el("tr");
  tr.append(...head.map((h) => el("th", h)));
  t.appendChild(tr);
  for (const cells of rows) {
    const r = el("tr");
    r.append(...cells.map((c) => (c instanceof Node ? c : el("td", c))));
    t.appendChild(r);
  }
  return t;
}

function drawTables(result) {
  const rows = result.tracks.map((t) => [t.uav_id, t.algorithm, cell(t.length_m, 0),
    cell(t.cost.fuel, 0), cell(t.cost.height, 0), cell(t.cost.threat, 0), cell(t.cost.total, 0)]);
  const checks = [];
  for (const t of result.tracks) {
    for (const c of t.constraints.checks) {
      const verdict = el("td", c.holds ? "holds" : "VIOLATED", { class: c.holds ? "good" : "bad" });
      checks.push([t.uav_id, c.constraint, cell(c.value, 2), cell(c.limit, 2), verdict]);
    }
  }
  $("tables").replaceChildren(
    table("cost-table", ["UAV", "planner", "length m", "fuel", "height", "threat", "total J"], rows),
    flightTable(result),
    table("constraint-table", ["UAV", "constraint", "worst", "limit", ""], checks));
}

// ---------- wiring ----------

async function loadExample(name) {
  if (!name) return;
  const m = await api(`/viewer/examples/${encodeURIComponent(name)}.json`);
  writeForm(m);
  if ($("terrain-select").value !== "demo") await loadTerrains("demo");
  setMission(m);
}

function bind() {
  $("terrain-select").addEventListener("change", (ev) => chooseTerrain(ev.target.value).catch(showError));
  $("terrain-file").addEventListener("change", (ev) => ev.target.files[0] && uploadTerrain(ev.target.files[0]).catch(showError));
  $("example-select").addEventListener("change", (ev) => loadExample(ev.target.value).catch(showError));
  $("clear-uavs").addEventListener("click", () => { const m = missionFromEditor(); m.uavs = []; setMission(m); });
  $("mission-json").addEventListener("change", () => { try { setMission(missionFromEditor()); showError(null); } catch (e) { showError(e); } });
  for (const input of document.querySelectorAll("#params input, #params select")) {
    input.addEventListener("change", () => { try { setMission(readForm(missionFromEditor())); } catch (e) { showError(e); } });
  }
  $("submit").addEventListener("click", submit);
  $("cancel").addEventListener("click", cancel);
  bindSlider();
}

async function start() {
  bind();
  setMission(readForm(defaultMission()));
  try {
    await loadTerrains("demo");
    const health = await api("/readyz");
    $("server-status").textContent = `server ${health.status}`;
  } catch (e) {
    showError(e);
  }
  await refreshJobs();
  const job = new URLSearchParams(location.search).get("job");
  if (job) await openJob(job);
}

start();
