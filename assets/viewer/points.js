// uav-planner viewer: the mission's points as a form, the keyboard's way to what
// the map's handles do: the target; each UAV's start, speed range, launch time and
// end action; each threat's centre, radius and weight; each no-fly zone's centre
// and radius; buttons to add and remove them. Edits go through setMission, so the
// map and the JSON box follow; the form is redrawn from every other change.
"use strict";

// One labelled input; `set(m, value)` writes it into the mission `m`.
function pointInput(label, value, set, attrs = {}) {
  const input = el("input", null, Object.assign({ type: "number", step: "any", value: value ?? "" }, attrs));
  input.addEventListener("change", () => editPoints((m) => set(m, input.value === "" ? undefined : Number(input.value))));
  const l = el("label", `${label} `);
  l.append(input);
  return l;
}

function removeButton(what, remove) {
  const b = el("button", "remove", { type: "button", "aria-label": `remove ${what}` });
  b.addEventListener("click", () => editPoints(remove, true));
  return b;
}

// Applies `edit` to the mission from the editor; `redraw` rebuilds the form too
// (a removal changes its rows; a value typed in is already shown).
function editPoints(edit, redraw = false) {
  try {
    const m = readForm(missionFromEditor());
    edit(m);
    setMission(m, !redraw);
  } catch (e) {
    showError(e);
  }
}

function pointGroup(title, ...children) {
  const f = el("fieldset", null, { class: "point" });
  f.append(el("legend", title), ...children);
  return f;
}

function uavGroup(u, i) {
  const speed = u.speed_mps || {};
  const end = el("select", null, { "aria-label": `${u.id} end action` });
  for (const v of ["rtl", "land", "loiter"]) end.append(el("option", v, { value: v }));
  end.value = u.end || "rtl";
  end.addEventListener("change", () => editPoints((m) => { m.uavs[i].end = end.value; }));
  const endLabel = el("label", "end ");
  endLabel.append(end);
  return pointGroup(`UAV ${u.id}`,
    pointInput("x", u.start.x, (m, v) => { m.uavs[i].start.x = v; }),
    pointInput("y", u.start.y, (m, v) => { m.uavs[i].start.y = v; }),
    pointInput("speed min m/s", speed.min, (m, v) => { m.uavs[i].speed_mps = Object.assign({}, DEFAULT_SPEED, m.uavs[i].speed_mps, { min: v }); }, { min: 0 }),
    pointInput("max", speed.max, (m, v) => { m.uavs[i].speed_mps = Object.assign({}, DEFAULT_SPEED, m.uavs[i].speed_mps, { max: v }); }, { min: 0 }),
    pointInput("launch s", u.launch_time_s ?? 0, (m, v) => { m.uavs[i].launch_time_s = v ?? 0; }, { min: 0 }),
    endLabel, removeButton(`UAV ${u.id}`, (m) => m.uavs.splice(i, 1)));
}

function threatGroup(t, i) {
  const name = t.id || `T${i + 1}`;
  const items = [
    pointInput("x", t.center.x, (m, v) => { m.threats[i].center.x = v; }),
    pointInput("y", t.center.y, (m, v) => { m.threats[i].center.y = v; }),
    pointInput("radius m", t.radius_m, (m, v) => { m.threats[i].radius_m = v; }, { min: 0 }),
    pointInput("weight", t.weight ?? 1, (m, v) => { m.threats[i].weight = v ?? 1; }, { min: 0 }),
  ];
  return pointGroup(`${t.peak ? "threat mountain" : "threat"} ${name}`, ...items,
    removeButton(`threat ${name}`, (m) => m.threats.splice(i, 1)));
}

// A circle zone's centre and radius; a polygon zone's vertex count (its vertices
// are dragged on the map or edited in the JSON); either's floor and ceiling.
function zoneGroup(z, i) {
  const name = z.id || `Z${i + 1}`;
  const band = [
    pointInput("floor m", z.floor_m, (m, v) => { m.no_fly_zones[i].floor_m = v ?? undefined; }),
    pointInput("ceiling m", z.ceiling_m, (m, v) => { m.no_fly_zones[i].ceiling_m = v ?? undefined; }),
  ];
  const remove = removeButton(`no-fly zone ${name}`, (m) => m.no_fly_zones.splice(i, 1));
  if (Array.isArray(z.polygon)) {
    const holes = z.holes && z.holes.length ? `, ${z.holes.length} holes` : "";
    const shape = el("span", `polygon, ${z.polygon.length} vertices${holes}`);
    return pointGroup(`no-fly zone ${name}`, shape, ...band, remove);
  }
  return pointGroup(`no-fly zone ${name}`,
    pointInput("x", z.center.x, (m, v) => { m.no_fly_zones[i].center.x = v; }),
    pointInput("y", z.center.y, (m, v) => { m.no_fly_zones[i].center.y = v; }),
    pointInput("radius m", z.radius_m, (m, v) => { m.no_fly_zones[i].radius_m = v; }, { min: 0 }),
    ...band, remove);
}

// "+ UAV", "+ threat", "+ no-fly zone": a new one at the terrain's centre, as a
// click there in that mode would place it.
function addButton(label, mode) {
  const b = el("button", label, { type: "button", "data-add": mode });
  b.addEventListener("click", () => placePoint(terrainBox(state.terrain).centre, mode));
  return b;
}

function drawPoints(m) {
  const box = $("points");
  if (!box || !m || !m.target) return;
  const target = pointGroup("target",
    pointInput("x", m.target.x, (mm, v) => { mm.target.x = v; }),
    pointInput("y", m.target.y, (mm, v) => { mm.target.y = v; }));
  const add = el("div", null, { class: "row" });
  if (state.terrain) add.append(addButton("+ UAV", "uav"), addButton("+ threat", "threat"), addButton("+ no-fly zone", "zone"));
  box.replaceChildren(target, ...(m.uavs || []).map(uavGroup), ...(m.threats || []).map(threatGroup),
    ...(Array.isArray(m.no_fly_zones) ? m.no_fly_zones : []).map(zoneGroup), add);
}
