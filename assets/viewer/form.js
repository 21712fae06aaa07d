// uav-planner viewer: the mission form (planner settings) <-> the mission JSON, a
// default mission on the chosen terrain, and a problem's field shown beside the
// control that sets it. Loaded after api.js, before app.js (which owns `state`).
"use strict";

// The form control that sets each mission field a problem can name (its JSON path
// with indices removed); fields without one are shown beside the JSON box.
const FIELD_CONTROLS = {
  "terrain_id": "terrain-select",
  "planner.algorithm": "p-algorithm", "planner.population": "p-population", "planner.iterations": "p-iterations",
  "planner.waypoints": "p-waypoints", "planner.runs": "p-runs", "planner.seed": "p-seed",
  "cost.threat_weight": "p-beta",
  "constraints.clearance_m": "p-clearance", "constraints.max_climb_deg": "p-climb",
  "constraints.max_turn_deg": "p-turn", "constraints.max_bank_deg": "p-bank",
  "coordination.separation.horizontal_m": "p-sep-h", "coordination.separation.vertical_m": "p-sep-v",
  "coordination.holding": "p-holding",
  "coordination.interval_s.min": "p-dtmin", "coordination.interval_s.max": "p-dtmax",
  "coordination.interval_s": "p-dtmin",
};

// The mission schema's default `uavs[].speed_mps`, m/s.
const DEFAULT_SPEED = Object.freeze({ min: 100, max: 150 });

// The mission a terrain starts with: the target at its centre, no UAVs yet.
function defaultMission(terrain) {
  const box = terrain ? terrainBox(terrain) : { lo: { x: 0, y: 0 }, hi: { x: 0, y: 0 }, centre: { x: 0, y: 0 } };
  // One UAV a tenth of the way in from the south-west corner, so the first Plan
  // plans something; click "a UAV start" to add more, "clear UAVs" to start over.
  const start = { x: Math.round(box.lo.x + 0.1 * (box.hi.x - box.lo.x)), y: Math.round(box.lo.y + 0.1 * (box.hi.y - box.lo.y)) };
  return { target: { x: Math.round(box.centre.x), y: Math.round(box.centre.y) }, uavs: [{ id: "uav-1", start }], threats: [] };
}

// A terrain view's planar extent (metres) and its centre.
function terrainBox(t) {
  const lo = t.origin || { x: 0, y: 0 };
  const hi = { x: lo.x + t.cols * t.cell_size_m.x, y: lo.y + t.rows * t.cell_size_m.y };
  return { lo, hi, centre: { x: (lo.x + hi.x) / 2, y: (lo.y + hi.y) / 2 } };
}

function readForm(m) {
  const num = (id) => Number($(id).value);
  m.planner = Object.assign({}, m.planner, {
    algorithm: $("p-algorithm").value, population: num("p-population"), iterations: num("p-iterations"),
    waypoints: num("p-waypoints"), runs: num("p-runs"), seed: num("p-seed"),
  });
  m.cost = Object.assign({}, m.cost, { threat_weight: num("p-beta") });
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
  return text ? JSON.parse(text) : defaultMission(state.terrain);
}

// The control for a problem's field ("uavs[1].speed_mps.min" -> the JSON box).
function controlFor(field) {
  const path = String(field || "").replace(/\[\d+\]/g, "");
  for (let p = path; p; p = p.includes(".") ? p.slice(0, p.lastIndexOf(".")) : "") {
    if (FIELD_CONTROLS[p]) return $(FIELD_CONTROLS[p]);
  }
  return $("mission-json");
}

// Shows a problem (an RFC 9457 body, or an Error carrying one) beside the control of
// its field, and in the page's error line; null clears every such message.
function showProblem(problem) {
  for (const old of document.querySelectorAll(".field-error")) old.remove();
  for (const bad of document.querySelectorAll("[aria-invalid=true]")) bad.removeAttribute("aria-invalid");
  if (!problem) return;
  const text = problem.detail ? `${problem.title}: ${problem.detail}` : String(problem.message || problem);
  if (!problem.field) return;
  const control = controlFor(problem.field);
  const note = el("p", `${problem.field}: ${problem.detail || text}`, { class: "field-error error", role: "alert",
    "data-field": problem.field, id: `${control.id}-error` });
  control.setAttribute("aria-invalid", "true");
  control.setAttribute("aria-describedby", note.id);
  (control.closest("label") || control).after(note);
}
