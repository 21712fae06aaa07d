// uav-planner viewer: an infeasible coordination as a table (each UAV's arrival
// window, launch and speed range) and, per conflict, the changes that would make it
// feasible, worked out from the result's windows: a window is
// [launch + L / vmax, launch + L / vmin] (SPEC 7), so for two disjoint windows the
// gap says how much later the early UAV must launch or hold, and which speed
// would close it. Uses app.js's `state`, `table` and `cell`.
"use strict";

function missionUav(id) {
  return ((state.mission || {}).uavs || []).find((u) => u.id === id) || {};
}

// The changes, any one of which joins the window of `early` (ends first) to the one
// of `late` (begins last): text lines with the numbers.
function disjointFixes(early, late) {
  const ue = missionUav(early.uav_id), ul = missionUav(late.uav_id);
  const se = Object.assign({}, DEFAULT_SPEED, ue.speed_mps), sl = Object.assign({}, DEFAULT_SPEED, ul.speed_mps);
  const le = ue.launch_time_s || 0, ll = ul.launch_time_s || 0;
  const gap = late.window_s.min - early.window_s.max;
  const fixes = [`launch ${early.uav_id} ${gap.toFixed(1)} s later (launch_time_s ${(le + gap).toFixed(1)})`];
  const holding = (((state.mission || {}).coordination) || {}).holding;
  if (holding === "none") fixes.push(`allow holding (coordination.holding "allow"): ${early.uav_id} holds ${gap.toFixed(1)} s`);
  // L = (window.max - launch) * vmin: the slowest speed that still reaches the target by the late window.
  const vmin = (se.min * (early.window_s.max - le)) / (late.window_s.min - le);
  if (vmin > 0) fixes.push(`lower ${early.uav_id}'s minimum speed to ${vmin.toFixed(1)} m/s (now ${se.min})`);
  if (early.window_s.max > ll) {
    const vmax = (sl.max * (late.window_s.min - ll)) / (early.window_s.max - ll);
    fixes.push(`raise ${late.uav_id}'s maximum speed to ${vmax.toFixed(1)} m/s (now ${sl.max})`);
  }
  return fixes;
}

function conflictFixes(c, arrivals) {
  const byId = new Map(arrivals.map((a) => [a.uav_id, a]));
  const [a, b] = c.uav_ids.map((id) => byId.get(id));
  if (c.kind === "disjoint_windows" && a && b && b.window_s.min > a.window_s.max) return disjointFixes(a, b);
  if (c.kind === "sequential_anchor") {
    const k = (((state.mission || {}).coordination) || {}).interval_s;
    const now = k ? ` (now ${k.min} to ${k.max} s)` : "";
    return [`widen coordination.interval_s${now}`, `widen the speed ranges of ${c.uav_ids.join(", ")}`];
  }
  if (c.kind === "loss_of_separation") {
    return [`launch one of ${c.uav_ids.join(" and ")} later`, "lower coordination.separation if the airspace allows",
      "or move a start so that their tracks cross apart"];
  }
  return [];
}

// The table and the fixes into #infeasible (emptied unless the state is infeasible).
function drawInfeasible(c) {
  const box = $("infeasible");
  box.replaceChildren();
  if (c.state !== "infeasible") return;
  const rows = [...c.arrivals].sort((x, y) => x.rank - y.rank).map((a) => {
    const u = missionUav(a.uav_id), s = Object.assign({}, DEFAULT_SPEED, u.speed_mps);
    return [a.uav_id, cell(a.window_s.min), cell(a.window_s.max), cell(u.launch_time_s || 0), `${s.min} - ${s.max}`];
  });
  box.append(table("window-table", ["UAV", "earliest arrival s", "latest arrival s", "launch s", "speed m/s"], rows));
  for (const k of c.conflicts) {
    const item = el("div", null, { class: "conflict", "data-kind": k.kind });
    item.append(el("p", `${k.kind.replace(/_/g, " ")}: ${k.uav_ids.join(", ")}`, { class: "conflict-title" }));
    const fixes = conflictFixes(k, c.arrivals);
    if (fixes.length) {
      item.append(el("p", "Any one of these would make it feasible:"));
      const ul = el("ul", null, { class: "fixes" });
      ul.append(...fixes.map((f) => el("li", f)));
      item.append(ul);
    }
    const why = el("details");
    why.append(el("summary", "the planner's explanation"), el("p", k.detail));
    item.append(why);
    box.append(item);
  }
}
