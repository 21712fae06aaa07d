//! The separation check: every pair of timed tracks, at every track point time of
//! either UAV and every second while both are in the air, along the dense track
//! points and along the exported route's chords (the exports fly the route, whose
//! corners lie outside the arcs the points follow), the closest approach and the
//! conflict over both.

use super::timing::Flight;
use crate::planning::model::control::{Canceled, RunControl};
use crate::planning::model::mission::Separation;
use crate::planning::model::track::{Track, TrackPoint};

/// Sampling step of the check, seconds (besides every track point time).
pub const SAMPLE_STEP_S: f64 = 1.0;

/// Two UAVs' distances at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Encounter {
    /// When, seconds.
    pub t_s: f64,
    /// Horizontal distance, metres.
    pub horizontal_m: f64,
    /// Vertical distance, metres.
    pub vertical_m: f64,
    /// Where the first UAV is.
    pub at: [f64; 3],
}

impl Encounter {
    /// The separation metric: `max(dh / horizontal_m, dv / vertical_m)`; below 1
    /// is a loss of separation.
    pub fn ratio(&self, sep: &Separation) -> f64 {
        (self.horizontal_m / sep.horizontal_m).max(self.vertical_m / sep.vertical_m)
    }
}

/// What the check found for one pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairCheck {
    /// The closest instant (least ratio), `None` when never both in the air.
    pub closest: Option<Encounter>,
    /// The first and last instants of conflict, when any.
    pub conflict: Option<(Encounter, Encounter)>,
}

/// The sample times of a pair: every point time of either flight and every
/// [`SAMPLE_STEP_S`] while both are in the air, sorted.
pub fn sample_times(a: &Flight, b: &Flight) -> Vec<f64> {
    let (lo, hi) = (a.start().max(b.start()), a.end().min(b.end()));
    if lo > hi {
        return Vec::new();
    }
    let inside = |t: &&f64| **t >= lo && **t <= hi;
    let mut ts: Vec<f64> = a.times().iter().filter(inside).chain(b.times().iter().filter(inside)).copied().collect();
    let steps = ((hi - lo) / SAMPLE_STEP_S).floor() as usize;
    ts.extend((0..=steps).map(|k| lo + k as f64 * SAMPLE_STEP_S));
    ts.push(hi);
    ts.sort_by(f64::total_cmp);
    ts.dedup();
    ts
}

/// The encounter of two flights at `t`, when both are in the air.
pub fn encounter(a: &Flight, b: &Flight, t: f64) -> Option<Encounter> {
    let (p, q) = (a.position(t)?, b.position(t)?);
    Some(Encounter {
        t_s: t,
        horizontal_m: ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt(),
        vertical_m: (p[2] - q[2]).abs(),
        at: p,
    })
}

/// Whether an encounter breaks the separation: closer than `horizontal_m`
/// horizontally and closer than `vertical_m` vertically.
pub fn in_conflict(e: &Encounter, sep: &Separation) -> bool {
    e.horizontal_m < sep.horizontal_m && e.vertical_m < sep.vertical_m
}

/// Checks one pair over [`sample_times`], polling `ctl` every 4096 samples.
///
/// # Errors
/// [`Canceled`].
pub fn check_pair(a: &Flight, b: &Flight, sep: &Separation, ctl: &RunControl) -> Result<PairCheck, Canceled> {
    let mut out = PairCheck { closest: None, conflict: None };
    for (k, t) in sample_times(a, b).into_iter().enumerate() {
        if k % 4096 == 0 {
            ctl.checkpoint()?;
        }
        let Some(e) = encounter(a, b, t) else { continue };
        if out.closest.is_none_or(|c| e.ratio(sep) < c.ratio(sep)) {
            out.closest = Some(e);
        }
        if in_conflict(&e, sep) {
            out.conflict = Some(out.conflict.map_or((e, e), |(first, _)| (first, e)));
        }
    }
    Ok(out)
}

/// A timed track flown two ways: along its dense points and along its route's
/// chords (straight between route points, timed by the route points' `t_s`).
#[derive(Debug, Clone)]
pub struct Flights {
    /// Along the track points.
    pub points: Flight,
    /// Along the route chords.
    pub route: Flight,
}

impl Flights {
    /// Both flights of a timed track.
    pub fn of(track: &Track) -> Flights {
        Flights { points: Flight::of(track), route: Flight::of(&route_track(track)) }
    }
}

/// The route of a timed track as a track of its own: one point per route point
/// (its position, altitude and `t_s`), and the holding point where the exports fly
/// the loiter (after the last route point at or before it), twice: when the hold
/// starts and when it ends, so the chord after the orbit starts at the orbit's end.
/// An empty route gives the track itself. The result has no route of its own: a
/// route point's `at_point` indexes the first track's points, not these.
pub fn route_track(track: &Track) -> Track {
    let mut out = Track { points: Vec::with_capacity(track.route.len() + 2), route: Vec::new(), ..track.clone() };
    if track.route.is_empty() {
        out.points.clone_from(&track.points);
        return out;
    }
    let at = |r: &crate::planning::model::track::RoutePoint| TrackPoint {
        x: r.x,
        y: r.y,
        z: r.z,
        lat: r.lat,
        lon: r.lon,
        agl_m: 0.0,
        t_s: r.t_s,
        groundspeed_mps: None,
    };
    let mut hold = track.holding;
    for r in &track.route {
        if let Some(h) = hold.filter(|h| h.at_point <= r.at_point) {
            let mut p = if h.at_point == r.at_point { at(r) } else { track.points[h.at_point] };
            p.t_s = h.start_t_s;
            out.points.push(p);
            p.t_s += h.hold_s;
            out.points.push(p);
            if let Some(o) = out.holding.as_mut() {
                o.at_point = out.points.len() - 1;
            }
            hold = None;
            if h.at_point == r.at_point {
                continue;
            }
        }
        out.points.push(at(r));
    }
    out
}

/// One pair `(i, j)`, `i < j`, and its check.
pub type PairResult = ((usize, usize), PairCheck);

/// Two checks of one pair as one: the closest instant of either (least ratio,
/// the first on a tie), the conflict from the first to the last instant of either
/// (the first's encounter where both have that instant).
pub fn merge(x: PairCheck, y: PairCheck, sep: &Separation) -> PairCheck {
    let closest = match (x.closest, y.closest) {
        (Some(a), Some(b)) => Some(if b.ratio(sep) < a.ratio(sep) { b } else { a }),
        (a, b) => a.or(b),
    };
    let conflict = match (x.conflict, y.conflict) {
        (Some(a), Some(b)) => {
            Some((if b.0.t_s < a.0.t_s { b.0 } else { a.0 }, if b.1.t_s > a.1.t_s { b.1 } else { a.1 }))
        }
        (a, b) => a.or(b),
    };
    PairCheck { closest, conflict }
}

/// Checks one pair along the track points and along the route chords
/// ([`merge`]).
///
/// # Errors
/// [`Canceled`].
pub fn check_flights(a: &Flights, b: &Flights, sep: &Separation, ctl: &RunControl) -> Result<PairCheck, Canceled> {
    let points = check_pair(&a.points, &b.points, sep, ctl)?;
    let route = check_pair(&a.route, &b.route, sep, ctl)?;
    Ok(merge(points, route, sep))
}

/// Every pair `(i, j)`, `i < j`, of `flights` with its check ([`check_flights`]).
///
/// # Errors
/// [`Canceled`].
pub fn check_all(flights: &[Flights], sep: &Separation, ctl: &RunControl) -> Result<Vec<PairResult>, Canceled> {
    let mut out = Vec::new();
    for i in 0..flights.len() {
        for j in i + 1..flights.len() {
            out.push(((i, j), check_flights(&flights[i], &flights[j], sep, ctl)?));
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planning::fleet::testkit::track;
    use crate::planning::model::track::HoldingPattern;

    const SEP: Separation = Separation { horizontal_m: 300.0, vertical_m: 100.0 };

    /// A cuts the corner at (1000, 0) on its points, its route flies the corner;
    /// B loiters (very slowly) 212 m outside the corner.
    fn corner_pair() -> (Track, Track) {
        let a = track(
            &[(0.0, 0.0, 100.0), (700.0, 0.0, 100.0), (1000.0, 300.0, 100.0), (1000.0, 1000.0, 100.0)],
            &[0, 1, 3],
            100.0,
            0.0,
        );
        let mut a = a;
        // The route's corner is the corner of the legs, timed at the cut's end.
        a.route[1].x = 1000.0;
        a.route[1].y = 0.0;
        a.route[1].at_point = 2;
        a.route[1].t_s = a.points[2].t_s;
        let b = track(&[(1150.0, -150.0, 100.0), (1151.0, -150.0, 100.0)], &[0, 1], 0.01, 0.0);
        (a, b)
    }

    #[test]
    fn the_route_chords_are_checked_besides_the_points() {
        let (a, b) = corner_pair();
        let ctl = RunControl::unattended();
        let (fa, fb) = (Flights::of(&a), Flights::of(&b));
        let points = check_pair(&fa.points, &fb.points, &SEP, &ctl).unwrap();
        assert!(points.conflict.is_none(), "{points:?}");
        assert!(points.closest.unwrap().horizontal_m > 400.0);
        let both = check_flights(&fa, &fb, &SEP, &ctl).unwrap();
        let (first, last) = both.conflict.expect("the route's corner is 212 m from B");
        assert!(first.t_s <= a.points[2].t_s && last.t_s >= a.points[2].t_s - 1e-9, "{first:?} {last:?}");
        let closest = both.closest.unwrap();
        assert!((closest.horizontal_m - 150.0 * 2f64.sqrt()).abs() < 1.0, "{closest:?}");
        let all = check_all(&[fa, fb], &SEP, &ctl).unwrap();
        assert_eq!(all.len(), 1);
        assert_eq!(all[0].1, both);
    }

    #[test]
    fn merging_keeps_the_closest_and_the_whole_conflict() {
        let at = |t_s: f64, h: f64| Encounter { t_s, horizontal_m: h, vertical_m: 0.0, at: [0.0; 3] };
        let x = PairCheck { closest: Some(at(5.0, 100.0)), conflict: Some((at(4.0, 200.0), at(6.0, 200.0))) };
        let y = PairCheck { closest: Some(at(9.0, 50.0)), conflict: Some((at(3.0, 250.0), at(5.0, 250.0))) };
        let m = merge(x, y, &SEP);
        assert_eq!(m.closest, y.closest);
        assert_eq!(m.conflict, Some((at(3.0, 250.0), at(6.0, 200.0))));
        assert_eq!(merge(y, x, &SEP), m);
        let none = PairCheck { closest: None, conflict: None };
        assert_eq!(merge(x, none, &SEP), x);
        assert_eq!(merge(none, x, &SEP), x);
        // A tie keeps the first.
        let z = PairCheck { closest: Some(at(7.0, 100.0)), conflict: None };
        assert_eq!(merge(x, z, &SEP).closest, x.closest);
        let w = PairCheck { closest: None, conflict: Some((at(4.0, 250.0), at(6.0, 250.0))) };
        assert_eq!(merge(x, w, &SEP).conflict, x.conflict);
    }

    #[test]
    fn the_route_track_keeps_the_holding_where_the_exports_fly_it() {
        let pts: Vec<(f64, f64, f64)> = (0..=10).map(|i| (i as f64 * 100.0, 0.0, 50.0)).collect();
        let mut t = track(&pts, &[0, 5, 10], 10.0, 0.0);
        let center = crate::planning::model::track::Waypoint { x: 300.0, y: 200.0, lat: None, lon: None };
        t.holding = Some(HoldingPattern {
            center,
            z: 50.0,
            radius_m: 200.0,
            at_point: 3,
            start_t_s: 0.0,
            hold_s: 60.0,
            laps: 1,
            speed_mps: std::f64::consts::TAU * 200.0 / 60.0,
            lap_s: None,
        });
        crate::planning::fleet::timing::time_track(&mut t);
        let r = route_track(&t);
        let xs: Vec<f64> = r.points.iter().map(|p| p.x).collect();
        assert_eq!(xs, vec![0.0, 300.0, 300.0, 500.0, 1000.0]);
        assert_eq!(r.holding.unwrap().at_point, 2);
        assert!(r.route.is_empty(), "a route indexing the first track's points: {:?}", r.route);
        let (f, g) = (Flight::of(&t), Flight::of(&r));
        for s in [10.0, 30.0, 45.0, 60.0, 89.0, 100.0, 130.0, 160.0] {
            let (p, q) = (f.position(s).unwrap(), g.position(s).unwrap());
            assert!((p[0] - q[0]).abs() < 1e-6 && (p[1] - q[1]).abs() < 1e-6, "{s}: {p:?} {q:?}");
        }
        // A holding point that is a route point is not inserted again.
        t.holding.as_mut().unwrap().at_point = 5;
        crate::planning::fleet::timing::time_track(&mut t);
        let r = route_track(&t);
        let xs: Vec<f64> = r.points.iter().map(|p| p.x).collect();
        assert_eq!(xs, vec![0.0, 500.0, 500.0, 1000.0]);
        assert_eq!(r.holding.unwrap().at_point, 2);
        let (f, g) = (Flight::of(&t), Flight::of(&r));
        for s in [20.0, 50.0, 80.0, 109.0, 110.0, 140.0, 160.0] {
            let (p, q) = (f.position(s).unwrap(), g.position(s).unwrap());
            assert!((p[0] - q[0]).abs() < 1e-6 && (p[1] - q[1]).abs() < 1e-6, "{s}: {p:?} {q:?}");
        }
        // No route: the track itself.
        t.route.clear();
        assert_eq!(route_track(&t).points, t.points);
    }
}
