// uav-planner viewer: choose or upload a terrain, place points, plan, watch the
// job's progress over server-sent events, and read the result. No build step, no
// network beyond this server (Plotly is vendored and served from /viewer/).
// Data from the server is never parsed as HTML: text goes in with textContent and
// elements are built with the DOM (the page's CSP allows no inline script either).
// The API calls, the API key and the event stream are in api.js, loaded first; the
// tracks' colours in colours.js (served from the render palette); the form and
// field errors in form.js; the map, its handles and the cursor in map.js; the
// points form in points.js; an infeasible coordination in infeasible.js; the
// terrain decimated to the screen and refined on zoom in zoom.js; the
// downloads in exports.js; the fleet in time in flight.js (timing) and fleet.js
// (slider, separation, flight table); the profile, convergence and 3D plots in
// plots.js.
"use strict";

const $ = (id) => document.getElementById(id);
const state = {
  terrain: null, heights: null, fused: null, fused3d: null, mission: null, job: null, events: null, result: null,
  fleet: null, time: 0, player: null, // the timed tracks (flight.js), the slider's t, the play timer
  shown: 0, // counts clears and results: a result whose turn has passed is not drawn
};

// The page's error line, and the problem's field beside its control (form.js).
function showError(e) {
  $("error").textContent = e ? String(e.message || e) : "";
  showProblem(e ? e.problem || (e.field ? e : null) : null);
}

// ---------- the mission ----------

// The mission, shown in the JSON box, on the map and in the points form
// (keepPoints: the edit came from that form, which already shows it).
function setMission(m, keepPoints = false) {
  state.mission = m;
  $("mission-json").value = JSON.stringify(m, null, 2);
  drawMap();
  if (!keepPoints) drawPoints(m);
}

// ---------- terrains ----------

async function loadTerrains(select, keepResult = false) {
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
  await chooseTerrain(sel.value, keepResult);
}

// Shows a terrain. A mission with a point outside it (it was made for another
// terrain) is replaced by the terrain's default one, keeping its planner settings.
// A job shown on another terrain is cleared (keepResult: the job being opened).
async function chooseTerrain(id, keepResult = false) {
  if (!id) return;
  if (!keepResult) clearResults();
  mapStatus("Loading the terrain\u2026", "loading"); // drawMap clears it
  state.terrain = await api(`/v1/terrains/${encodeURIComponent(id)}`);
  state.heights = await api(`/v1/terrains/${encodeURIComponent(id)}/heights?max_cells=40000`);
  const t = state.terrain;
  $("terrain-info").textContent =
    `${t.format}, ${t.cols} x ${t.rows} cells of ${t.cell_size_m.x.toFixed(1)} x ${t.cell_size_m.y.toFixed(1)} m, ` +
    `heights ${t.z_min.toFixed(0)}-${t.z_max.toFixed(0)} m` + (t.crs ? `, ${t.crs}` : "") +
    (t.geodetic_anchor
      ? `; at ${t.geodetic_anchor.lat_deg.toFixed(5)}, ${t.geodetic_anchor.lon_deg.toFixed(5)}` + positionNote(t.position)
      : "; no position on Earth (GeoJSON, KML and QGC exports need one)");
  let m;
  try { m = readForm(missionFromEditor()); } catch (e) { m = readForm(defaultMission(t)); }
  if (!keepResult && !missionHandles(m).every((h) => insideTerrain(t, h.at))) {
    m = Object.assign(defaultMission(t), { planner: m.planner, cost: m.cost, constraints: m.constraints,
      coordination: m.coordination });
  }
  setMission(m);
}

function insideTerrain(t, p) {
  const box = terrainBox(t);
  return p && p.x >= box.lo.x && p.x <= box.hi.x && p.y >= box.lo.y && p.y <= box.hi.y;
}

// What the terrain view reports about its position's accuracy, when it reports it.
function positionNote(position) {
  if (!position) return "";
  const error = position.max_position_error_m;
  if (position.accuracy === "exact") return " (exact, from its CRS)";
  const off = typeof error === "number" && error >= 0.005 ? `, up to ${error.toFixed(2)} m off at its edges` : "";
  return ` (placed about one point, its frame taken as true-scale and north-up${off})`;
}

// Hover text of a track point: planar, its position on Earth as the result gives
// it (the viewer never converts), altitude AMSL and above ground, time and speed.
function pointHover(track, p) {
  const where = p.lat !== undefined && p.lon !== undefined ? `<br>${p.lat.toFixed(6)}, ${p.lon.toFixed(6)}` : "";
  const when = typeof p.t_s === "number" ? `<br>t ${p.t_s.toFixed(1)} s` : "";
  const speed = typeof track.speed_mps === "number" ? `, ${track.speed_mps.toFixed(1)} m/s` : "";
  return `${plotText(track.uav_id)}: x ${p.x.toFixed(0)} m, y ${p.y.toFixed(0)} m${where}` +
    `<br>${p.z.toFixed(1)} m AMSL, ${p.agl_m.toFixed(1)} m AGL${when}${speed}`;
}

async function uploadTerrain(file) {
  const query = new URLSearchParams({ name: file.name });
  const [lat, lon] = [$("upload-lat").value, $("upload-lon").value];
  if (lat !== "" || lon !== "") {
    query.set("lat", lat);
    query.set("lon", lon);
    query.set("anchor", $("upload-anchor").value);
  }
  const t = await uploadFile(`/v1/terrains?${query}`, file); // upload.js: progress, cancel, refusal
  $("terrain-file").value = ""; // the same file can be chosen again
  if (t) await loadTerrains(t.id);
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
  clearResults();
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
  const reconnecting = () => { $("job-status").textContent = `job ${id}: reconnecting…`; };
  followEvents(jobPath(id, "/events"), events.signal, on, () => finished, reconnecting)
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
      if ($("terrain-select").value !== job.terrain_id || !state.terrain) await loadTerrains(job.terrain_id, true);
      setMission(job.mission);
    }
    if (job.status === "queued" || job.status === "running") return watch(id);
    $("cancel").disabled = true;
    $("progress").value = job.status === "succeeded" ? 1 : $("progress").value;
    if (!job.result) clearResults(); // a failed or canceled job leaves nothing of another on screen
    if (job.error) {
      const e = new Error(`${job.error.title}: ${job.error.detail}`);
      e.problem = job.error;
      showError(e);
    }
    if (job.result) await showResult(job.result);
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

// Everything drawn from a job, gone: a new submit, another terrain or an example
// must not leave the previous job's tracks, coordination or tables on screen.
function clearResults() {
  state.shown += 1; // a result still loading its fused layer is not drawn after this
  state.result = null;
  state.fleet = null;
  state.fused = null;
  state.fused3d = null;
  stopPlaying();
  for (const id of ["timeline", "separation", "profiles", "convergence", "surface3d"]) {
    if ($(id).data) Plotly.purge($(id));
    delete $(id).dataset.pairs;
  }
  for (const id of ["tables", "coordination-detail", "infeasible", "closest-approach", "closest-sampled", "resolution-list"]) {
    $(id).replaceChildren();
  }
  $("coordination-state").textContent = "-";
  $("coordination-state").dataset.state = "";
  $("time-slider").max = "0";
  $("time-slider").value = "0";
  $("time-slider").disabled = true;
  $("play").disabled = true;
  drawDownloads(null, null);
  $("views").classList.add("no-result"); // the result's panels are hidden, not left empty
  drawMap();
}

async function showResult(result) {
  const turn = (state.shown += 1);
  // The fused terrain decimated on the server (zoom.js): the map's at about screen
  // size drawn first, the 3D view's coarser next; the full-resolution layer is a download.
  const surface = fusedView(state.job, SURFACE_CELLS);
  const fused = await fusedView(state.job, MAP_CELLS);
  // Cleared (a submit, an example, another terrain) or overtaken by another result
  // while the layer loaded: what is on screen now is not this result's to change.
  if (turn !== state.shown) return;
  $("views").classList.remove("no-result");
  state.result = result;
  state.fleet = timedFleet(result);
  state.time = 0;
  state.fused = fused;
  drawMap();
  await nextFrame(); // the map is painted before the rest is drawn
  if (turn !== state.shown) return;
  state.fused3d = await surface;
  if (turn !== state.shown) return;
  draw3d(result);
  await nextFrame();
  if (turn !== state.shown) return;
  setupSlider(state.fleet);
  drawCoordination(result.coordination);
  drawSeparation(state.fleet);
  drawTables(result);
  drawProfiles(result);
  drawConvergence(result);
  drawDownloads(state.job, result);
}

function drawCoordination(c) {
  const el = $("coordination-state");
  el.textContent = c.state;
  el.dataset.state = c.state;
  let detail = "";
  if (c.state === "sequential") detail = `interval ${c.interval_s.toFixed(1)} s`;
  $("coordination-detail").textContent = detail;
  drawInfeasible(c); // infeasible.js: the windows and the changes that would fix it
  const order = [...c.arrivals].sort((a, b) => a.rank - b.rank);
  const traces = [{ type: "bar", orientation: "h", name: "arrival window", y: order.map((a) => plotText(a.uav_id)),
    x: order.map((a) => a.window_s.max - a.window_s.min), base: order.map((a) => a.window_s.min),
    marker: { color: "rgba(31,119,180,0.3)" } },
  { type: "scatter", mode: "markers", name: "arrival", y: order.map((a) => plotText(a.uav_id)),
    x: order.map((a) => a.arrival_time_s), marker: { symbol: "diamond", size: 12, color: order.map((a) => uavColour(a.uav_id)) },
    text: order.map((a) => (a.speed_mps ? `${a.speed_mps.toFixed(1)} m/s` : "")) }];
  Plotly.react("timeline", traces, { title: { text: `arrival timeline: ${c.state}` }, barmode: "overlay",
    xaxis: { title: { text: "time (s)" } }, margin: { t: 40, r: 10, b: 40, l: 80 } }, PLOT_CONFIG);
}

// A UAV's colour: its track's place in the result, as in the renders and the KML.
function uavColour(id) {
  const i = state.result ? state.result.tracks.findIndex((t) => t.uav_id === id) : -1;
  return i < 0 ? "#666" : COLOURS[i % COLOURS.length];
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
    // Each cell names its column: a narrow screen stacks a row's cells (style.css).
    [...r.children].forEach((c, k) => { if (head[k]) c.dataset.label = head[k]; });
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

// The examples and the terrain each is made for: the paper's on "demo", the
// ridge mission on the ridge DEM fixture, uploaded from /viewer/examples/ the first
// time (and found by its name after that).
const EXAMPLE_TERRAINS = { "ridge-3uav": { file: "ridge-utm.tif", name: "ridge-utm.tif (example)" } };

async function loadExample(name) {
  if (!name) return;
  const m = await api(`/viewer/examples/${encodeURIComponent(name)}.json`);
  writeForm(m);
  clearResults();
  const made = EXAMPLE_TERRAINS[name];
  const terrain = made ? await exampleTerrain(made) : "demo";
  if ($("terrain-select").value !== terrain) await loadTerrains(terrain, true);
  setMission(m);
}

// The id of the example's terrain: the one of its name, else uploaded.
async function exampleTerrain(made) {
  const list = await api("/v1/terrains");
  const known = list.terrains.find((t) => t.name === made.name);
  if (known) return known.id;
  const res = await fetch(`/viewer/examples/${encodeURIComponent(made.file)}`);
  if (!res.ok) throw new Error(`the example terrain ${made.file}: ${res.status}`);
  const t = await api(`/v1/terrains?${new URLSearchParams({ name: made.name })}`, {
    method: "POST", headers: { "content-type": "application/octet-stream" }, body: await res.blob(),
  });
  return t.id;
}

function bind() {
  $("terrain-select").addEventListener("change", (ev) => chooseTerrain(ev.target.value).catch(showError));
  $("terrain-file").addEventListener("change", (ev) => ev.target.files[0] && uploadTerrain(ev.target.files[0]).catch(showError));
  $("example-select").addEventListener("change", (ev) => loadExample(ev.target.value).catch(showError));
  $("clear-uavs").addEventListener("click", () => { const m = missionFromEditor(); m.uavs = []; setMission(m); });
  $("mission-json").addEventListener("change", () => {
    try { const m = missionFromEditor(); writeForm(m); setMission(m); showError(null); } catch (e) { showError(e); }
  });
  for (const input of document.querySelectorAll("#params input, #params select")) {
    input.addEventListener("change", () => { try { setMission(readForm(missionFromEditor())); } catch (e) { showError(e); } });
  }
  $("submit").addEventListener("click", submit);
  $("cancel").addEventListener("click", cancel);
  bindSlider();
}

async function start() {
  bind(); // the mission is the chosen terrain's default one (its target at the centre)
  try {
    await loadTerrains("demo");
    const health = await api("/readyz");
    $("server-status").textContent = `server ${health.status}`;
  } catch (e) {
    showError(e);
    mapStatus(`The map could not be loaded: ${e.message || e}`);
  }
  await refreshJobs();
  const job = new URLSearchParams(location.search).get("job");
  if (job) await openJob(job);
}

start();
