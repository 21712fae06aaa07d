// The viewer's fleet-in-time views, checked against the job's result as the API
// returns it, with the positions computed here independently of the page: the time
// slider moves the UAV markers to the interpolated track positions (in metres and
// in pixels), the keyboard and the play button move it, the separation figure
// shows every pair with the minima, the flight table has its columns; and, on the
// job rewritten with a holding pattern, a closest approach and resolution steps,
// the orbit is drawn and flown and the text shows them.

// Where the UAV is at t, linear in t_s between track points (no holding).
export function interpolate(points, t) {
  if (t < points[0].t_s || t > points[points.length - 1].t_s) return null;
  for (let k = 1; k < points.length; k++) {
    const a = points[k - 1], b = points[k];
    if (t <= b.t_s) {
      const f = b.t_s > a.t_s ? (t - a.t_s) / (b.t_s - a.t_s) : 1;
      return { x: a.x + f * (b.x - a.x), y: a.y + f * (b.y - a.y), z: a.z + f * (b.z - a.z) };
    }
  }
  return null;
}

// Where the result says the UAV is at t: on its track as `interpolate`, or, while
// it holds, {orbit} (the page flies the orbit; only its circle is checked). It
// joins the orbit at the holding point at start_t_s and leaves it there at
// start_t_s + hold_s.
export function expectedAt(track, t) {
  const h = track.holding, pts = track.points;
  if (!h) return interpolate(pts, t);
  const end = h.start_t_s + h.hold_s;
  if (t >= h.start_t_s && t <= end) return { orbit: h };
  if (t < h.start_t_s) return interpolate([...pts.slice(0, h.at_point), { ...pts[h.at_point], t_s: h.start_t_s }], t);
  return interpolate([{ ...pts[h.at_point], t_s: end }, ...pts.slice(h.at_point + 1)], t);
}

// Within a metre of what the result says (on the orbit's circle while holding).
function near(x, y, want) {
  if (want.orbit) return Math.abs(Math.hypot(x - want.orbit.center.x, y - want.orbit.center.y) - want.orbit.radius_m) <= 1;
  return Math.hypot(x - want.x, y - want.y) <= 1;
}

const lastTime = (result) => Math.max(...result.tracks.map((t) => t.points[t.points.length - 1].t_s));

// The UAV markers as the page holds them (metres) and as drawn (pixels, and the
// pixels the axes put the data at).
async function markers(page) {
  return page.evaluate(() => {
    const gd = document.getElementById("map");
    const index = gd.data.findIndex((t) => t.meta === "positions");
    const tr = gd.data[index];
    const xa = gd._fullLayout.xaxis, ya = gd._fullLayout.yaxis;
    const toPx = (v, a) => a._offset + ((v - a.range[0]) / (a.range[1] - a.range[0])) * a._length;
    const expected = tr.x.map((x, i) => (x === null ? null : [toPx(x, xa), ya._offset + ya._length - (toPx(tr.y[i], ya) - ya._offset)]));
    const layer = gd.querySelectorAll(".scatterlayer .trace")[index - 1]; // trace 0 is the heatmap
    const drawn = [...layer.querySelectorAll("path.point")].map((p) => {
      const m = /translate\(([-\d.e]+),\s*([-\d.e]+)\)/.exec(p.getAttribute("transform"));
      return m ? [Number(m[1]) + xa._offset, Number(m[2]) + ya._offset] : null;
    });
    return { x: tr.x, y: tr.y, expected, drawn, readout: document.getElementById("time-readout").textContent };
  });
}

// Moves the slider to t; returns the markers and the slider's value (the t shown).
async function setTime(page, t) {
  await page.locator("#time-slider").fill(String(t));
  const m = await markers(page);
  m.t = Number(await page.locator("#time-slider").inputValue());
  return m;
}

function matchesTrack(check, result, m, t, what) {
  const want = result.tracks.map((tr) => expectedAt(tr, t));
  const metres = want.every((w, i) => (w === null ? m.x[i] === null : m.x[i] !== null && near(m.x[i], m.y[i], w)));
  check(metres, `${what}: every UAV marker at t = ${t.toFixed(1)} s is within 1 m of its interpolated track position`);
  const present = m.expected.filter(Boolean);
  const pixels = present.length === m.drawn.length &&
    present.every((e, i) => m.drawn[i] && Math.hypot(m.drawn[i][0] - e[0], m.drawn[i][1] - e[1]) <= 1);
  check(pixels, `${what}: the drawn markers are within a pixel of their positions (${JSON.stringify(m.drawn)})`);
}

export async function sliderChecks(page, check, result) {
  const slider = page.locator("#time-slider");
  check(await slider.getAttribute("type") === "range", "the time slider is a range input");
  const tmax = lastTime(result);
  check(Math.abs(Number(await slider.getAttribute("max")) - tmax) < 1e-6, `the slider ends at the last arrival (${tmax.toFixed(1)} s)`);
  const early = await setTime(page, 0.2 * tmax);
  matchesTrack(check, result, early, early.t, "slider at 20 %");
  const late = await setTime(page, 0.7 * tmax);
  matchesTrack(check, result, late, late.t, "slider at 70 %");
  const moved = early.x.some((x, i) => x !== null && late.x[i] !== null && Math.hypot(x - late.x[i], early.y[i] - late.y[i]) > 10);
  check(moved, "moving the slider moves the UAV markers");
  check(late.readout.startsWith(`t = ${late.t.toFixed(1)} s`), `the readout shows t (${late.readout})`);
  const absent = await setTime(page, tmax);
  const arrived = result.tracks.map((tr) => tr.points[tr.points.length - 1].t_s < absent.t);
  check(absent.x.every((x, i) => (x === null) === arrived[i]), "UAVs that have arrived are not drawn");
  // Keyboard: the arrow keys step the slider and the markers follow.
  await slider.fill("0");
  await slider.focus();
  await page.keyboard.press("ArrowRight");
  await page.keyboard.press("ArrowRight");
  const step = Number(await slider.getAttribute("data-step"));
  const keyed = Number(await slider.inputValue());
  check(Math.abs(keyed - 2 * step) < 1e-9, `two ArrowRight presses move the slider two steps (${keyed})`);
  matchesTrack(check, result, await markers(page), keyed, "after the arrow keys");
  await slider.fill("0");
  await page.click("#play");
  await page.waitForTimeout(600);
  await page.click("#play");
  const played = Number(await slider.inputValue());
  check(played > 0 && played < tmax, `the play button advances the time (${played.toFixed(2)} s) and pauses`);
  check(await page.locator("#play").textContent() === "Play", "paused, the button reads Play");
}

export async function separationChecks(page, check, result) {
  const chart = await page.evaluate(() => {
    const gd = document.getElementById("separation");
    return { svg: !!gd.querySelector(".main-svg"), pairs: gd.dataset.pairs, traces: gd.data.map((t) => ({ meta: t.meta, name: t.name, x: t.x, y: t.y })),
      lines: gd.layout.shapes.map((s) => [s.yref, s.y0]) };
  });
  const n = result.tracks.length;
  check(chart.svg, "the separation chart renders after a plan");
  check(chart.pairs === String((n * (n - 1)) / 2), `every pair is compared (${chart.pairs})`);
  check(JSON.stringify(chart.lines) === JSON.stringify([["y", 300], ["y2", 100]]), `the minima are drawn (${JSON.stringify(chart.lines)})`);
  const h = chart.traces.filter((t) => t.meta === "horizontal");
  check(h.length === Math.min(10, (n * (n - 1)) / 2), `one horizontal line per pair (${h.length})`);
  // A sampled value equals the distance of the two interpolated positions.
  const ids = result.tracks.map((t) => t.uav_id);
  let agree = h.length > 0;
  for (const tr of h) {
    const [a, b] = tr.name.split(" - ").map((id) => result.tracks[ids.indexOf(id)]);
    const on = (k) => tr.y[k] !== null && !expectedAt(a, tr.x[k]).orbit && !expectedAt(b, tr.x[k]).orbit;
    const k = tr.y.findIndex((_, i) => on(i));
    const pa = expectedAt(a, tr.x[k]), pb = expectedAt(b, tr.x[k]);
    agree = agree && k >= 0 && Math.abs(Math.hypot(pa.x - pb.x, pa.y - pb.y) - tr.y[k]) <= 1;
  }
  check(agree, "the separation chart's distances are those of the interpolated tracks");
  check(await page.locator("#closest-approach").textContent() !== "", "the closest approach is reported");
}

export async function tableChecks(page, check, result) {
  const head = await page.locator("#flight-table th").allTextContents();
  const want = ["speed m/s", "launch s", "hold s", "flown J", "grid J", "turn radius m", "threat exposure"];
  check(want.every((w) => head.includes(w)), `the flight table has the columns ${want.join(", ")} (${head.join(", ")})`);
  check(await page.locator("#flight-table tr").count() === result.tracks.length + 1, "the flight table has one row per UAV");
  const col = (name) => head.indexOf(name) + 1;
  const first = (name) => page.locator(`#flight-table tr:nth-child(2) td:nth-child(${col(name)})`).textContent();
  const t = result.tracks[0];
  check(await first("speed m/s") === t.speed_mps.toFixed(1), "the table shows the UAV's speed");
  check(await first("turn radius m") === t.turn_radius_m.toFixed(0), "the table shows the turn radius");
  check(await first("grid J") === t.grid_cost.total.toFixed(0), "the table shows the grid track's J");
}

// The job with uav-1 holding for 60 s half-way along its track (later points'
// times moved on by 60 s), a closest approach and two resolution steps.
export function withHolding(job) {
  const t = job.result.tracks[0], k = Math.floor(t.points.length / 2), p = t.points[k];
  const radius = 400, hold = 60;
  for (const q of t.points.slice(k + 1)) q.t_s += hold;
  t.holding = { center: { x: p.x + radius, y: p.y }, z: p.z, radius_m: radius, at_point: k, start_t_s: p.t_s, hold_s: hold };
  const c = job.result.coordination;
  c.closest_approach = { horizontal_m: 1234.5, vertical_m: 67.8, uav_ids: [job.result.tracks[0].uav_id, job.result.tracks[1].uav_id], t_s: 12.5 };
  c.resolution = [
    { action: "launch_delay", uav_id: job.result.tracks[1].uav_id, from_uav_id: t.uav_id, amount: 5, detail: "delayed to keep 300 m" },
    { action: "holding", uav_id: t.uav_id, amount: hold, detail: "holds before the target" },
  ];
  return job;
}

export async function holdingChecks(page, check, job) {
  const t = job.result.tracks[0], h = t.holding;
  const orbit = await page.evaluate(() => {
    const gd = document.getElementById("map");
    const tr = gd.data.find((d) => d.meta === "holding");
    return tr ? { x: tr.x, y: tr.y, dash: tr.line.dash, labels: gd.layout.annotations.map((a) => a.text) } : null;
  });
  check(orbit !== null, "the holding orbit is drawn");
  if (!orbit) return;
  const onCircle = orbit.x.every((x, i) => Math.abs(Math.hypot(x - h.center.x, orbit.y[i] - h.center.y) - h.radius_m) < 1);
  check(onCircle && orbit.dash === "dash", "the orbit is a dashed circle of radius_m around the centre");
  check(orbit.labels.some((l) => l.endsWith("hold 60 s")), `the orbit is labelled with hold_s (${orbit.labels.join(", ")})`);
  const during = await setTime(page, h.start_t_s + h.hold_s / 3);
  check(during.t > h.start_t_s && during.t < h.start_t_s + h.hold_s, `the slider is inside the holding (${during.t})`);
  const r = Math.hypot(during.x[0] - h.center.x, during.y[0] - h.center.y);
  check(Math.abs(r - h.radius_m) < 1, `while holding the UAV is on its orbit (${r.toFixed(1)} m from the centre)`);
  const later = await setTime(page, h.start_t_s + h.hold_s * 0.6);
  check(Math.hypot(later.x[0] - during.x[0], later.y[0] - during.y[0]) > 10, "the UAV moves along its orbit");
  const after = h.start_t_s + h.hold_s + 0.5 * (t.points[h.at_point + 1].t_s - h.start_t_s - h.hold_s);
  const m = await setTime(page, after);
  const want = expectedAt(t, m.t);
  check(!want.orbit && near(m.x[0], m.y[0], want), "after holding the UAV is back on its track");
  const before = await setTime(page, 0.5 * h.start_t_s);
  check(near(before.x[0], before.y[0], expectedAt(t, before.t)), "before holding the UAV is on its track");
  const text = await page.locator("#closest-approach").textContent();
  check(text.includes("1235 m horizontally") && text.includes("68 m vertically") && text.includes("12.5 s"),
    `the result's closest approach is shown (${text})`);
  const steps = await page.locator("#resolution-list li").allTextContents();
  check(steps.length === 2 && steps[0].startsWith("launch delay") && steps[1].includes("holds before the target"),
    `the resolution steps are listed (${steps.join(" | ")})`);
  const holdCell = await page.locator("#flight-table tr:nth-child(2) td:nth-child(4)").textContent();
  check(holdCell === "60.0", `the flight table shows hold_s (${holdCell})`);
  const stars = await page.evaluate(() => document.getElementById("separation").data.filter((d) => d.meta === "closest").length);
  check(stars === 2, "the separation figure marks the closest approach");
}
