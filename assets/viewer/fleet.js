// uav-planner viewer: the fleet in time, drawn: the time slider (every UAV's
// position at t on the map), the separation figure with the result's closest
// approach and resolution steps, and the per-UAV flight table. Uses flight.js for
// the timing and app.js's `state`, `$`, COLOURS and table helpers.
"use strict";

const PLAY_SECONDS = 20; // a play-through of the whole mission takes this long

// The mission's separation minima (SPEC defaults 300 m / 100 m).
function separationMinima() {
  const s = (((state.mission || {}).coordination) || {}).separation || {};
  return { horizontal_m: s.horizontal_m > 0 ? s.horizontal_m : 300, vertical_m: s.vertical_m > 0 ? s.vertical_m : 100 };
}

// ---------- the time slider ----------

// A slider step of about 1/500 of the mission, rounded to 1, 2 or 5 times a power of ten.
function sliderStep(tmax) {
  if (!(tmax > 0)) return 1;
  const raw = tmax / 500, p = 10 ** Math.floor(Math.log10(raw));
  return [1, 2, 5, 10].map((m) => m * p).find((s) => s >= raw);
}

function setupSlider(fleet) {
  const slider = $("time-slider");
  stopPlaying();
  slider.max = String(fleet.tmax);
  slider.step = "any"; // so the end is the last arrival exactly; the keys step by data-step
  slider.dataset.step = String(sliderStep(fleet.tmax));
  slider.value = "0";
  slider.disabled = !(fleet.tmax > 0);
  $("play").disabled = slider.disabled;
  showTime(0);
}

// Markers of every flying UAV at time t (a trace for the map; null where absent).
function positionsTrace(fleet, t) {
  const at = fleet ? fleet.tracks.map((tt) => positionAt(tt, t)) : [];
  const ids = state.result ? state.result.tracks.map((tr) => tr.uav_id) : [];
  return {
    type: "scatter", mode: "markers", name: "UAVs at t", meta: "positions",
    x: at.map((p) => (p ? p.x : null)), y: at.map((p) => (p ? p.y : null)),
    text: at.map((p, i) => (p ? `${plotText(ids[i])}${p.holding ? " (holding)" : ""}<br>z ${p.z.toFixed(0)} m` : "")),
    hovertemplate: "%{text}<extra></extra>",
    marker: { symbol: "circle", size: 13, color: ids.map((_, i) => COLOURS[i % COLOURS.length]),
      line: { color: "#fff", width: 2 } },
  };
}

// Moves the UAV markers to time t (only the markers trace is restyled).
function showTime(t) {
  state.time = t;
  const flying = state.fleet ? state.fleet.tracks.filter((tt) => positionAt(tt, t)).length : 0;
  $("time-readout").textContent = `t = ${t.toFixed(1)} s (${flying} flying)`;
  $("time-slider").setAttribute("aria-valuetext", `${t.toFixed(1)} seconds`);
  const div = $("map");
  if (!div.data || !state.fleet) return;
  const index = div.data.findIndex((tr) => tr.meta === "positions");
  if (index < 0) return;
  const tr = positionsTrace(state.fleet, t);
  Plotly.restyle(div, { x: [tr.x], y: [tr.y], text: [tr.text] }, [index]);
}

function stopPlaying() {
  if (state.player) clearInterval(state.player);
  state.player = null;
  $("play").textContent = "Play";
  $("play").setAttribute("aria-pressed", "false");
}

function togglePlay() {
  if (state.player) return stopPlaying();
  const slider = $("time-slider"), tmax = Number(slider.max);
  if (Number(slider.value) >= tmax) slider.value = "0";
  const tick = 50, dt = (tmax * tick) / (PLAY_SECONDS * 1000);
  $("play").textContent = "Pause";
  $("play").setAttribute("aria-pressed", "true");
  state.player = setInterval(() => {
    const t = Math.min(tmax, Number(slider.value) + dt);
    slider.value = String(t);
    showTime(t);
    if (t >= tmax) stopPlaying();
  }, tick);
}

// The keyboard: arrows move one step, Page Up/Down a tenth of the mission, Home/End
// to either end.
function sliderKey(ev) {
  const slider = ev.target, tmax = Number(slider.max), step = Number(slider.dataset.step || 1);
  const moves = { ArrowRight: step, ArrowUp: step, ArrowLeft: -step, ArrowDown: -step, PageUp: tmax / 10, PageDown: -tmax / 10 };
  let t;
  if (ev.key in moves) t = Number(slider.value) + moves[ev.key];
  else if (ev.key === "Home") t = 0;
  else if (ev.key === "End") t = tmax;
  else return;
  ev.preventDefault();
  slider.value = String(Math.min(tmax, Math.max(0, t)));
  showTime(Number(slider.value));
}

function bindSlider() {
  $("time-slider").addEventListener("input", (ev) => showTime(Number(ev.target.value)));
  $("time-slider").addEventListener("keydown", sliderKey);
  $("play").addEventListener("click", togglePlay);
}

// ---------- the separation figure ----------

function pairName(pair) {
  const ids = state.result.tracks.map((t) => t.uav_id);
  return `${ids[pair.i]} - ${ids[pair.j]}`;
}

// One line per pair (the 10 least separated when there are more), horizontal
// distance above, vertical below, the minima dashed, the result's closest approach
// marked; loss of separation (both below their minimum) in red.
function drawSeparation(fleet) {
  const div = $("separation");
  const minima = separationMinima();
  const times = sampleTimes(fleet.tmax);
  const pairs = pairSeparations(fleet, times, minima);
  const shown = pairs.filter((p) => p.closest).sort((a, b) => a.closest.s - b.closest.s).slice(0, 10);
  const traces = [];
  shown.forEach((p, n) => {
    const colour = COLOURS[n % COLOURS.length], name = plotText(pairName(p));
    traces.push({ x: times, y: p.h, name, legendgroup: name, meta: "horizontal", line: { color: colour } });
    traces.push({ x: times, y: p.v, name, legendgroup: name, showlegend: false, meta: "vertical", yaxis: "y2",
      line: { color: colour, dash: "dot" } });
    const lost = times.map((t, k) => (p.h[k] !== null && p.h[k] < minima.horizontal_m && p.v[k] < minima.vertical_m ? p.h[k] : null));
    if (lost.some((v) => v !== null)) {
      traces.push({ x: times, y: lost, mode: "markers", name: `${name}: loss of separation`, meta: "conflict",
        marker: { color: "#b00020", symbol: "x", size: 7 } });
    }
  });
  const ca = (state.result.coordination || {}).closest_approach;
  if (ca) {
    traces.push({ x: [ca.t_s], y: [ca.horizontal_m], mode: "markers", name: "closest approach (result)",
      meta: "closest", marker: { symbol: "star", size: 14, color: "#000" } });
    traces.push({ x: [ca.t_s], y: [ca.vertical_m], mode: "markers", yaxis: "y2", showlegend: false, meta: "closest",
      marker: { symbol: "star", size: 14, color: "#000" } });
  }
  const line = (y, yref) => ({ type: "line", xref: "paper", x0: 0, x1: 1, yref, y0: y, y1: y,
    line: { color: "#b00020", dash: "dash", width: 1.5 } });
  const layout = {
    title: { text: "separation between pairs (page, sampled)" }, margin: { t: 40, r: 10, b: 40, l: 70 },
    xaxis: { title: { text: "time (s)" }, range: [0, fleet.tmax || 1], anchor: "y2" },
    yaxis: { title: { text: "horizontal (m)" }, domain: [0.55, 1], rangemode: "tozero" },
    yaxis2: { title: { text: "vertical (m)" }, domain: [0, 0.45], rangemode: "tozero" },
    shapes: [line(minima.horizontal_m, "y"), line(minima.vertical_m, "y2")],
    legend: { orientation: "h" },
  };
  Plotly.react(div, traces, layout, PLOT_CONFIG);
  div.dataset.pairs = String(pairs.length);
  div.dataset.samples = String(times.length);
  div.dataset.horizontalM = String(minima.horizontal_m);
  div.dataset.verticalM = String(minima.vertical_m);
  drawSeparationText(pairs, minima);
}

function drawSeparationText(pairs, minima) {
  const ca = (state.result.coordination || {}).closest_approach;
  $("closest-approach").textContent = ca
    ? `Closest approach (result): ${ca.uav_ids.join(" - ")}, ${ca.horizontal_m.toFixed(0)} m horizontally, ` +
      `${ca.vertical_m.toFixed(0)} m vertically, at t = ${ca.t_s.toFixed(1)} s.`
    : "Closest approach: not in the result.";
  const best = pairs.filter((p) => p.closest).sort((a, b) => a.closest.s - b.closest.s)[0];
  $("closest-sampled").textContent = best
    ? `Least separated in the page's samples: ${pairName(best)}, ${best.closest.horizontal_m.toFixed(0)} m / ` +
      `${best.closest.vertical_m.toFixed(0)} m at t = ${best.closest.t.toFixed(1)} s (minima ` +
      `${minima.horizontal_m} m / ${minima.vertical_m} m; ${pairs.filter((p) => p.conflict).length} pairs below both).`
    : "No two UAVs fly at the same time.";
  const list = $("resolution-list");
  list.replaceChildren();
  const steps = (state.result.coordination || {}).resolution || [];
  for (const s of steps) {
    const unit = s.action === "altitude_layer" ? "m" : "s";
    const from = s.from_uav_id ? ` from ${s.from_uav_id}` : "";
    list.appendChild(el("li", `${s.action.replace(/_/g, " ")}: ${s.uav_id}${from}, ${Number(s.amount).toFixed(1)} ${unit}. ${s.detail}`));
  }
  if (!steps.length) list.appendChild(el("li", "none needed", { class: "muted" }));
}

// ---------- the flight table ----------

function exposureText(track) {
  const list = track.threat_exposure_s || [];
  if (!list.length) return "-";
  return list.map((e) => `${e.threat_id} ${Number(e.exposure_s).toFixed(1)} s`).join(", ");
}

function flightTable(result) {
  const arrivals = new Map(((result.coordination || {}).arrivals || []).map((a) => [a.uav_id, a]));
  const rows = result.tracks.map((t) => {
    const a = arrivals.get(t.uav_id) || {};
    const hold = t.holding ? t.holding.hold_s : a.hold_s;
    const flown = (t.cost || {}).total, grid = (t.grid_cost || {}).total;
    const ratio = flown > 0 && grid > 0 ? `${((100 * flown) / grid).toFixed(1)} %` : "-";
    return [t.uav_id, cell(flightSpeed(t, a)), cell(t.launch_time_s), cell(hold), cell(a.arrival_time_s),
      cell(flown, 0), cell(grid, 0), ratio, cell(t.turn_radius_m, 0), exposureText(t)];
  });
  return table("flight-table", ["UAV", "speed m/s", "launch s", "hold s", "arrival s", "flown J", "grid J",
    "flown / grid", "turn radius m", "threat exposure"], rows);
}
