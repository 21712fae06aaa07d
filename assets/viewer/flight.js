// uav-planner viewer: the fleet in time, computed in the page from the result (no
// drawing here). A track's position at time t is interpolated linearly in `t_s`
// along its `points`; during its holding pattern the UAV is on the orbit; before its
// launch (its first point's time) and after its arrival (its last) it is absent.
// Results without `t_s` (older jobs) are timed from `launch_time_s` at the speed.
"use strict";

// The UAV's speed as the result gives it (the track's, else its arrival's).
function flightSpeed(track, arrival) {
  if (track.speed_mps > 0) return track.speed_mps;
  if (arrival && arrival.speed_mps > 0) return arrival.speed_mps;
  if (arrival && arrival.arrival_time_s > 0) return track.length_m / arrival.arrival_time_s;
  return null;
}

function pointTimes(track, speed) {
  const pts = track.points;
  if (pts.every((p) => typeof p.t_s === "number" && Number.isFinite(p.t_s))) return pts.map((p) => p.t_s);
  if (!speed) return null;
  let s = 0;
  return pts.map((p, i) => {
    if (i > 0) s += Math.hypot(p.x - pts[i - 1].x, p.y - pts[i - 1].y, p.z - pts[i - 1].z);
    return (track.launch_time_s || 0) + s / speed;
  });
}

// The holding orbit as the planner times it (src/planning/fleet/timing.rs): from
// the holding point, at the orbit's lap speed (holding.speed_mps; the track's
// speed in older results), turning towards the centre's side of the track
// (counter-clockwise when the centre is on the left), for hold_s: whole laps, so
// it ends at the holding point. In wind (holding.lap_s given) at the lap's mean
// angular rate, as the planner's separation check takes it.
function holdingOrbit(track, speed) {
  const h = track.holding;
  if (!h || !h.center || !(h.radius_m > 0) || !(h.hold_s > 0)) return null;
  const k = Math.min(Math.max(0, h.at_point | 0), track.points.length - 1);
  const p = track.points[k];
  const q = track.points[Math.min(k + 1, track.points.length - 1)];
  const left = (q.x - p.x) * (h.center.y - p.y) - (q.y - p.y) * (h.center.x - p.x) >= 0;
  const lapSpeed = h.speed_mps > 0 ? h.speed_mps : speed || 0;
  const rate = h.lap_s > 0 ? (2 * Math.PI) / h.lap_s : lapSpeed / h.radius_m;
  const omega = rate * (left ? 1 : -1);
  return {
    cx: h.center.x, cy: h.center.y, z: typeof h.z === "number" ? h.z : p.z, r: h.radius_m, k, omega,
    start: h.start_t_s, end: h.start_t_s + h.hold_s, hold_s: h.hold_s,
    theta0: Math.atan2(p.y - h.center.y, p.x - h.center.x),
  };
}

// A run of points with non-decreasing times (a leg the UAV flies without holding).
function leg(points, times) {
  for (let i = 1; i < times.length; i++) times[i] = Math.max(times[i], times[i - 1]);
  return { points, times, t0: times[0], t1: times[times.length - 1] };
}

// The timed track of one UAV: its legs (two around a holding pattern, else one).
function timedTrack(track, arrival) {
  if (!track.points || track.points.length === 0) return null;
  const speed = flightSpeed(track, arrival);
  const times = pointTimes(track, speed);
  if (!times) return null;
  const hold = holdingOrbit(track, speed);
  const pts = track.points;
  let legs;
  if (hold) {
    const before = times.slice(0, hold.k + 1);
    before[hold.k] = hold.start; // joins the orbit at the holding point
    const after = times.slice(hold.k);
    after[0] = hold.end; // and leaves it there
    legs = [leg(pts.slice(0, hold.k + 1), before), leg(pts.slice(hold.k), after)];
  } else {
    legs = [leg(pts, times.slice())];
  }
  return { uav_id: track.uav_id, legs, hold, t0: legs[0].t0, t1: legs[legs.length - 1].t1 };
}

// Every UAV's timed track (null where the result gives no way to time it) and the
// last arrival.
function timedFleet(result) {
  const arrivals = new Map(((result.coordination || {}).arrivals || []).map((a) => [a.uav_id, a]));
  const tracks = result.tracks.map((t) => timedTrack(t, arrivals.get(t.uav_id)));
  const tmax = Math.max(0, ...tracks.filter(Boolean).map((t) => t.t1));
  return { tracks, tmax };
}

function onOrbit(hold, t) {
  const a = hold.theta0 + hold.omega * (Math.min(t, hold.end) - hold.start);
  return { x: hold.cx + hold.r * Math.cos(a), y: hold.cy + hold.r * Math.sin(a), z: hold.z, holding: true };
}

function alongLeg(l, t) {
  const ts = l.times;
  let lo = 0, hi = ts.length - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (ts[mid] <= t) lo = mid; else hi = mid;
  }
  const a = l.points[lo], b = l.points[hi];
  const span = ts[hi] - ts[lo];
  const f = span > 0 ? Math.min(1, Math.max(0, (t - ts[lo]) / span)) : 1;
  return { x: a.x + f * (b.x - a.x), y: a.y + f * (b.y - a.y), z: a.z + f * (b.z - a.z), holding: false };
}

// Where a timed track's UAV is at time t: {x, y, z, holding}, or null when it is
// not flying (before launch, after arrival).
function positionAt(tt, t) {
  if (!tt || !(t >= tt.t0 && t <= tt.t1)) return null;
  if (tt.hold && t >= tt.hold.start && t <= tt.hold.end) return onOrbit(tt.hold, t);
  const l = tt.legs.find((g) => t >= g.t0 && t <= g.t1) || tt.legs[tt.legs.length - 1];
  return alongLeg(l, t);
}

// Times to sample the fleet at: about 1 s apart, 200 to 2000 samples over [0, tmax].
function sampleTimes(tmax) {
  const n = Math.min(2000, Math.max(200, Math.ceil(tmax)));
  return Array.from({ length: n + 1 }, (_, i) => (tmax * i) / n);
}

// Pairwise separation of the fleet at the sampled times: for each pair (i < j)
// the horizontal and vertical distances (null while either UAV is not flying), and
// the sample where the pair is least separated (smallest max(h / H, v / V)).
function pairSeparations(fleet, times, minima) {
  const pos = fleet.tracks.map((tt) => times.map((t) => positionAt(tt, t)));
  const pairs = [];
  for (let i = 0; i < pos.length; i++) {
    for (let j = i + 1; j < pos.length; j++) {
      const h = [], v = [];
      let closest = null;
      times.forEach((t, k) => {
        const a = pos[i][k], b = pos[j][k];
        if (!a || !b) { h.push(null); v.push(null); return; }
        const dh = Math.hypot(a.x - b.x, a.y - b.y), dv = Math.abs(a.z - b.z);
        h.push(dh);
        v.push(dv);
        const s = Math.max(dh / minima.horizontal_m, dv / minima.vertical_m);
        if (!closest || s < closest.s) closest = { s, t, horizontal_m: dh, vertical_m: dv };
      });
      pairs.push({ i, j, h, v, closest, conflict: closest ? closest.s < 1 : false });
    }
  }
  return pairs;
}
