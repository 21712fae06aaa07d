// uav-planner viewer: the result's plots beside the map: altitude profiles, the ABC
// convergence and the 3D view over the fused terrain. Uses app.js's `state` and COLOURS.
"use strict";

function drawProfiles(result) {
  const clearance = ((state.mission || {}).constraints || {}).clearance_m ?? 50;
  const traces = [];
  result.tracks.forEach((t, i) => {
    const d = [0];
    for (let k = 1; k < t.points.length; k++) {
      const a = t.points[k - 1], b = t.points[k];
      d.push(d[k - 1] + Math.hypot(b.x - a.x, b.y - a.y));
    }
    const colour = COLOURS[i % COLOURS.length];
    const ground = t.points.map((p) => p.z - p.agl_m); // the DEM under the track
    const name = plotText(t.uav_id);
    traces.push({ x: d, y: t.points.map((p) => p.z), name: `${name} track`, line: { color: colour } });
    traces.push({ x: d, y: ground, name: `${name} ground (DEM)`, line: { color: colour, dash: "dot", width: 1 } });
    traces.push({ x: d, y: ground.map((g) => g + clearance), name: `${name} clearance`,
      line: { color: colour, dash: "dash", width: 1 }, visible: "legendonly" });
  });
  Plotly.react("profiles", traces, { title: { text: "altitude profiles" }, xaxis: { title: { text: "distance (m)" } },
    yaxis: { title: { text: "altitude (m)" } }, margin: { t: 40, r: 10, b: 40, l: 60 } }, PLOT_CONFIG);
}

function drawConvergence(result) {
  const traces = result.tracks.map((t, i) => ({
    y: t.convergence, name: plotText(t.uav_id), line: { color: COLOURS[i % COLOURS.length] } }))
    .filter((tr) => tr.y.length);
  Plotly.react("convergence", traces, { title: { text: "ABC convergence (best-so-far J)" },
    xaxis: { title: { text: "iteration" } }, margin: { t: 40, r: 10, b: 40, l: 70 } }, PLOT_CONFIG);
}

// The fused terrain (DEM with the threat mountains) is what the tracks fly over
// (app.js fetches it decimated once per job); the plain DEM when it could not be had.
function draw3d(result) {
  const h = state.fused3d || state.heights;
  if (!h) return;
  const traces = [{ type: "surface", x: h.x, y: h.y, z: h.z, colorscale: "Earth", showscale: false, opacity: 0.9 }];
  result.tracks.forEach((t, i) => traces.push({ type: "scatter3d", mode: "lines", name: plotText(t.uav_id),
    x: t.points.map((p) => p.x), y: t.points.map((p) => p.y), z: t.points.map((p) => p.z),
    line: { color: COLOURS[i % COLOURS.length], width: 6 } }));
  Plotly.react("surface3d", traces, { title: { text: "3D view (fused terrain)" }, margin: { t: 40, r: 0, b: 0, l: 0 },
    scene: { aspectmode: "manual", aspectratio: { x: 1, y: 1, z: 0.3 } } }, PLOT_CONFIG);
}
