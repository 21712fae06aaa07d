//! Timed tracks: every point's `t_s` at constant airspeed from the launch time
//! (in wind, at each leg's ground speed), the holding included, and the position
//! of a UAV at any instant.

use super::airspeed::Legs;
use crate::planning::model::track::{HoldingPattern, Track, distance_3d};
use crate::planning::model::wind::Wind;

/// The 3D distance along the track from its start to every point, metres.
pub fn arc_lengths(track: &Track) -> Vec<f64> {
    let mut s = Vec::with_capacity(track.points.len());
    let mut acc = 0.0;
    for (i, q) in track.points.iter().enumerate() {
        if i > 0 {
            acc += distance_3d(&track.points[i - 1], q);
        }
        s.push(acc);
    }
    s
}

/// Sets `t_s` of every point and route point of `track` from its `speed_mps`,
/// `launch_time_s` and `holding`: a point is reached at `launch + s / speed`,
/// plus `hold_s` for the points after the holding point (the holding point itself
/// carries the time the hold starts). Also sets `length_m` and the holding's
/// `start_t_s`.
pub fn time_track(track: &mut Track) {
    let s = arc_lengths(track);
    let speed = track.speed_mps;
    let (at, hold) = track.holding.map_or((usize::MAX, 0.0), |h| (h.at_point, h.hold_s));
    for (i, (p, si)) in track.points.iter_mut().zip(&s).enumerate() {
        p.t_s = track.launch_time_s + si / speed + if i > at { hold } else { 0.0 };
    }
    if let Some(h) = track.holding.as_mut() {
        h.start_t_s = track.points.get(h.at_point).map_or(track.launch_time_s, |p| p.t_s);
    }
    let times: Vec<f64> = track.points.iter().map(|p| p.t_s).collect();
    for r in track.route.iter_mut() {
        r.t_s = times.get(r.at_point).copied().unwrap_or(track.launch_time_s);
    }
    track.length_m = s.last().copied().unwrap_or(0.0);
}

/// [`time_track`] in `wind`: in calm air exactly [`time_track`]; in wind every leg
/// is flown at its ground speed at the track's airspeed `speed_mps` (the wind
/// triangle, [`Legs`]), each point's `groundspeed_mps` is its leg's, and the
/// holding point's leg still carries `hold_s`. A leg without headway (never after
/// validation: the wind is below every minimum airspeed) takes infinite time.
pub fn time_track_in(track: &mut Track, wind: &Wind) {
    if wind.is_calm() {
        time_track(track);
        return;
    }
    let legs = Legs::of(&track.points, wind);
    let (times, ground) = (legs.leg_times_s(track.speed_mps), legs.ground_speeds(track.speed_mps));
    let (at, hold) = track.holding.map_or((usize::MAX, 0.0), |h| (h.at_point, h.hold_s));
    let mut flown = 0.0;
    let n = track.points.len();
    for i in 0..n {
        if i > 0 {
            flown += times[i - 1];
        }
        let p = &mut track.points[i];
        p.t_s = track.launch_time_s + flown + if i > at { hold } else { 0.0 };
        let leg = if i + 1 < n { i } else { i.saturating_sub(1) };
        p.groundspeed_mps = ground.get(leg).copied().flatten();
    }
    if let Some(h) = track.holding.as_mut() {
        h.start_t_s = track.points.get(h.at_point).map_or(track.launch_time_s, |p| p.t_s);
    }
    let times: Vec<f64> = track.points.iter().map(|p| p.t_s).collect();
    for r in track.route.iter_mut() {
        r.t_s = times.get(r.at_point).copied().unwrap_or(track.launch_time_s);
    }
    track.length_m = arc_lengths(track).last().copied().unwrap_or(0.0);
}

/// When the UAV reaches the last point of its track (the target).
pub fn arrival_time(track: &Track) -> f64 {
    track.points.last().map_or(track.launch_time_s, |p| p.t_s)
}

/// A timed track, for positions at any instant: the UAV exists from its launch
/// to its arrival; on its orbit while holding.
#[derive(Debug, Clone)]
pub struct Flight {
    times: Vec<f64>,
    points: Vec<[f64; 3]>,
    holding: Option<Orbit>,
}

/// A holding orbit in time.
#[derive(Debug, Clone, Copy)]
struct Orbit {
    at_point: usize,
    start: f64,
    end: f64,
    center: [f64; 2],
    z: f64,
    /// Angular speed, radians per second, signed (positive: counter-clockwise):
    /// the lap speed over the radius.
    omega: f64,
}

impl Flight {
    /// The flight of a timed track (its `t_s` set by [`time_track`]).
    pub fn of(track: &Track) -> Flight {
        let times = track.points.iter().map(|p| p.t_s).collect();
        let points = track.points.iter().map(|p| [p.x, p.y, p.z]).collect();
        let holding = track.holding.map(|h| orbit_of(track, &h));
        Flight { times, points, holding }
    }

    /// Take-off time.
    pub fn start(&self) -> f64 {
        self.times.first().copied().unwrap_or(0.0)
    }

    /// Arrival time at the target.
    pub fn end(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }

    /// The point times (for sampling).
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Position at `t` (linear between points, on the orbit while holding, the leg
    /// after the holding point flown from the end of the hold); `None` before launch
    /// and after arrival (not in the air). O(log n).
    pub fn position(&self, t: f64) -> Option<[f64; 3]> {
        if self.times.is_empty() || t < self.start() || t > self.end() {
            return None;
        }
        if let Some(o) = self.holding
            && t >= o.start
            && t <= o.end
        {
            let p = self.points[o.at_point];
            let a = o.omega * (t - o.start);
            let (dx, dy) = (p[0] - o.center[0], p[1] - o.center[1]);
            let (sin, cos) = a.sin_cos();
            return Some([o.center[0] + dx * cos - dy * sin, o.center[1] + dx * sin + dy * cos, o.z]);
        }
        let i = self.times.partition_point(|&x| x <= t).clamp(1, self.times.len().max(2) - 1);
        if self.times.len() == 1 {
            return Some(self.points[0]);
        }
        // The leg after the holding point is flown from the end of the hold.
        let t0 = match self.holding {
            Some(o) if o.at_point == i - 1 => o.end,
            _ => self.times[i - 1],
        };
        let t1 = self.times[i];
        let (p, q) = (self.points[i - 1], self.points[i]);
        let u = if t1 > t0 { ((t - t0) / (t1 - t0)).clamp(0.0, 1.0) } else { 1.0 };
        Some([p[0] + u * (q[0] - p[0]), p[1] + u * (q[1] - p[1]), p[2] + u * (q[2] - p[2])])
    }
}

/// Whether the orbit of `h` on `track` turns left (counter-clockwise): its centre
/// is on the left of the track's leg from the holding point (or on it).
pub fn orbit_turns_left(track: &Track, h: &HoldingPattern) -> bool {
    let Some(p) = track.points.get(h.at_point) else { return true };
    let q = track.points.get(h.at_point + 1).unwrap_or(p);
    let (dx, dy) = (q.x - p.x, q.y - p.y);
    let (cx, cy) = (h.center.x - p.x, h.center.y - p.y);
    dx * cy - dy * cx >= 0.0
}

/// The orbit of a holding pattern: flown at its lap speed
/// ([`HoldingPattern::lap_speed`]) for `hold_s`, which is whole laps at that speed
/// (in wind, at the mean angular rate of its `lap_s`: the ground speed changes
/// round the orbit, the position along it is taken at the lap's mean rate),
/// so it starts and ends at the holding point and the leg after it goes on from
/// where the orbit ends; turning towards the centre's side of the track. The
/// viewer (`assets/viewer/flight.js`) and the QGC loiter fly the same orbit.
fn orbit_of(track: &Track, h: &HoldingPattern) -> Orbit {
    let left = orbit_turns_left(track, h);
    let rate = match h.lap_s {
        _ if h.hold_s <= 0.0 => 0.0,
        Some(lap) => std::f64::consts::TAU / lap,
        None => h.lap_speed(track.speed_mps) / h.radius_m,
    };
    let omega = if left { rate } else { -rate };
    Orbit {
        at_point: h.at_point,
        start: h.start_t_s,
        end: h.start_t_s + h.hold_s,
        center: [h.center.x, h.center.y],
        z: h.z,
        omega,
    }
}

#[cfg(test)]
mod tests {
    use super::{Flight, time_track};
    use crate::planning::fleet::testkit::track;
    use crate::planning::model::track::{HoldingPattern, Waypoint};

    /// Straight at 10 m/s in several directions, holding one lap at the fourth
    /// point (300 m out) on an orbit of 200 m centred on either side: the orbit
    /// goes on in the track's direction and turns towards its centre.
    #[test]
    fn the_orbit_goes_on_from_the_track_towards_its_centre() {
        for heading in [0.0, 0.3, 1.2, 2.5, 3.1, 4.0, 5.5_f64] {
            let (ux, uy) = (heading.cos(), heading.sin());
            let points: Vec<(f64, f64, f64)> =
                (0..=10).map(|i| (100.0 * i as f64 * ux, 100.0 * i as f64 * uy, 50.0)).collect();
            for side in [1.0, -1.0] {
                let mut t = track(&points, &[], 10.0, 0.0);
                let center = Waypoint {
                    x: 300.0 * ux - 200.0 * side * uy,
                    y: 300.0 * uy + 200.0 * side * ux,
                    lat: None,
                    lon: None,
                };
                let hold_s = std::f64::consts::TAU * 200.0 / 10.0;
                t.holding = Some(HoldingPattern {
                    center,
                    z: 50.0,
                    radius_m: 200.0,
                    at_point: 3,
                    start_t_s: 0.0,
                    hold_s,
                    laps: 1,
                    speed_mps: 10.0,
                    lap_s: None,
                });
                time_track(&mut t);
                // 2 s into the orbit: 0.1 rad round it, 19.97 m on and 1.00 m across.
                let p = Flight::of(&t).position(32.0).unwrap();
                let (dx, dy) = (p[0] - 300.0 * ux, p[1] - 300.0 * uy);
                let (on, across) = (dx * ux + dy * uy, dy * ux - dx * uy);
                assert!((on - 19.97).abs() < 0.01, "{heading} {side}: on along the track, {on}");
                assert!((across * side - 1.0).abs() < 0.01, "{heading} {side}: towards the centre's side, {across}");
                // A centre ahead or behind on that side: still turning towards it
                // (counter-clockwise round a centre on the left).
                for phi in [0.5, 2.6_f64] {
                    let (along, off) = (200.0 * phi.cos(), 200.0 * side * phi.sin());
                    let c = [300.0 * ux + along * ux - off * uy, 300.0 * uy + along * uy + off * ux];
                    let h = t.holding.as_mut().unwrap();
                    (h.center.x, h.center.y) = (c[0], c[1]);
                    let q = Flight::of(&t).position(32.0).unwrap();
                    let (a, b) = ([300.0 * ux - c[0], 300.0 * uy - c[1]], [q[0] - 300.0 * ux, q[1] - 300.0 * uy]);
                    assert!((a[0] * b[1] - a[1] * b[0]) * side > 0.0, "{heading} {side} {phi}: {q:?}");
                }
                // A hold of no time is no orbit: the holding point at its instant.
                t.holding.as_mut().unwrap().hold_s = 0.0;
                time_track(&mut t);
                let q = Flight::of(&t).position(30.0).unwrap();
                assert!((q[0] - points[3].0).abs() < 1e-9 && (q[1] - points[3].1).abs() < 1e-9, "{q:?}");
            }
        }
    }
}
