//! Holding: where on its track an early UAV can orbit until the fleet's common
//! arrival time, and the orbit it flies there.

use super::timing::arrival_time;
use crate::planning::coordination::{Coordination, ResolutionAction};
use crate::planning::model::control::{Canceled, RunControl};
use crate::planning::model::mission::Mission;
use crate::planning::model::track::{HoldingPattern, Track, waypoint};
use crate::planning::space::PlanningSpace;
use crate::planning::space::threat::Threat;
use crate::terrain::grid::{Grid, Point2};

/// An orbit that works at one track point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitSite {
    /// The track point the orbit starts and ends at (tangent to the track there).
    pub at_point: usize,
    /// The orbit's centre.
    pub center: Point2,
    /// Orbit altitude, metres.
    pub z: f64,
}

/// Why no orbit works, for the conflict's detail.
pub fn no_site_reason(track: &Track, radius_m: f64) -> String {
    format!(
        "no point of the track of '{}' before the target has a holding orbit of radius {radius_m:.0} m that \
         stays on passable cells, outside every threat's range, with clearance and under max_altitude_m",
        track.uav_id
    )
}

/// Searches back along `track` from the target for the first point where an
/// orbit of radius `radius_m`, tangent to the track (on its left, else its right),
/// lies wholly outside every threat's range (exactly: centre distance at least the
/// sum of the radii), on passable cells of the surface, and under
/// `max_altitude_m` at an altitude `z` that keeps `clearance_m` over the fused
/// terrain along the orbit (the track's altitude there, raised when needed).
/// Polls `ctl` per point. O(points * orbit samples) in the worst case.
///
/// # Errors
/// [`Canceled`].
pub fn find_site(
    space: &PlanningSpace,
    mission: &Mission,
    threats: &[Threat],
    track: &Track,
    radius_m: f64,
    ctl: &RunControl,
) -> Result<Option<OrbitSite>, Canceled> {
    let n = track.points.len();
    for i in (0..n.saturating_sub(1)).rev() {
        ctl.checkpoint()?;
        let p = track.points[i].planar();
        let d = track.points[i + 1].planar() - p;
        let len = d.norm();
        if len == 0.0 {
            continue;
        }
        let left = nalgebra::Vector2::new(-d.y / len, d.x / len);
        for side in [1.0, -1.0] {
            let center = p + left * (side * radius_m);
            if let Some(z) = orbit_altitude(space, mission, threats, center, radius_m, track.points[i].z) {
                return Ok(Some(OrbitSite { at_point: i, center, z }));
            }
        }
    }
    Ok(None)
}

/// The altitude an orbit can be flown at, or `None` when it cannot be flown.
fn orbit_altitude(
    space: &PlanningSpace,
    mission: &Mission,
    threats: &[Threat],
    center: Point2,
    radius_m: f64,
    track_z: f64,
) -> Option<f64> {
    if threats.iter().any(|t| (center - t.center).norm() < radius_m + t.radius) {
        return None;
    }
    let fused = &space.surface.fused;
    let mut ground = f64::NEG_INFINITY;
    for q in orbit_samples(fused, center, radius_m) {
        if !fused.contains(q) || !space.surface.passable_at(q) {
            return None;
        }
        ground = ground.max(fused.sample(q)?);
    }
    let z = track_z.max(ground + mission.constraints.clearance_m);
    match mission.constraints.max_altitude_m {
        Some(top) if z > top => None,
        _ => Some(z),
    }
}

/// Points around the circle at most half a cell apart (at least 16).
pub fn orbit_samples(grid: &Grid, center: Point2, radius_m: f64) -> impl Iterator<Item = Point2> {
    let step = 0.5 * grid.dx().min(grid.dy());
    let n = ((std::f64::consts::TAU * radius_m / step).ceil() as usize).clamp(16, 1 << 20);
    (0..n).map(move |k| {
        let a = std::f64::consts::TAU * k as f64 / n as f64;
        center + nalgebra::Vector2::new(radius_m * a.cos(), radius_m * a.sin())
    })
}

/// Seconds of one lap of an orbit of radius `radius_m` flown at `speed_mps`.
pub fn lap_s(radius_m: f64, speed_mps: f64) -> f64 {
    std::f64::consts::TAU * radius_m / speed_mps
}

/// Most rounds of [`whole_lap_arrival`] (each moves the arrival later or ends it).
const WHOLE_LAP_ROUNDS: usize = 16;

/// The whole laps of `lap_s` seconds, in seconds, that a UAV whose latest arrival
/// is `latest` holds to arrive at `t` or the first time after it: the fewest that
/// reach `t` (0 when `t <= latest`).
pub fn whole_lap_hold(t: f64, latest: f64, lap_s: f64) -> f64 {
    if t <= latest || lap_s <= 0.0 {
        return 0.0;
    }
    ((t - latest) / lap_s * (1.0 - 1e-12)).ceil().max(1.0) * lap_s
}

/// The earliest common arrival time at or after `t_star` at which every UAV either
/// arrives within its window without holding (`t <= latest[i]`; `t_star` is at
/// least every window's start) or holds whole laps of `lap_s[i]` at its slowest
/// speed (`t = latest[i] + k lap_s[i]`), so that every orbit ends where it began.
/// Each round moves the time to the latest arrival after whole laps of the UAVs
/// that are early; when no time works within [`WHOLE_LAP_ROUNDS`] rounds (laps
/// that do not line up), `t_star` itself (timing then flies the nearest whole laps
/// of each hold, [`super::timing::orbit_laps`]).
pub fn whole_lap_arrival(t_star: f64, latest: &[f64], lap_s: &[f64]) -> f64 {
    let mut t = t_star;
    for _ in 0..WHOLE_LAP_ROUNDS {
        let early = latest.iter().zip(lap_s).filter(|&(&end, _)| end < t);
        let next = early.map(|(&end, &lap)| end + whole_lap_hold(t, end, lap)).fold(t, f64::max);
        if next - t <= 1e-9 * t.abs().max(1.0) {
            return t;
        }
        t = next;
    }
    t_star
}

/// The holding pattern at `site` for `hold_s` seconds (its start time is set when
/// the track is timed).
pub fn pattern(terrain: &Grid, site: &OrbitSite, radius_m: f64, hold_s: f64) -> HoldingPattern {
    HoldingPattern {
        center: waypoint(terrain, site.center),
        z: site.z,
        radius_m,
        at_point: site.at_point,
        start_t_s: 0.0,
        hold_s,
    }
}

/// The account of a hold on `h` by a UAV that reaches the target at `arrival_s`.
pub fn holding_detail(h: &HoldingPattern, arrival_s: f64) -> String {
    format!(
        "holds {:.1} s on an orbit of radius {:.0} m at track point {} (centre ({:.0}, {:.0}), altitude {:.0} m) \
         so that it arrives at {arrival_s:.1} s",
        h.hold_s, h.radius_m, h.at_point, h.center.x, h.center.y, h.z
    )
}

/// Brings the holding steps of `coordination.resolution` up to the final timed
/// `tracks` (in mission order): re-timing after the holding was added (a launch
/// delay, an altitude layer, a later common arrival) changes `hold_s`, so each
/// holding step's `amount` and `detail` are set from its UAV's final pattern (0
/// when it no longer holds). Called at the end of the fleet stage.
pub fn report_final_holds(mission: &Mission, tracks: &[Track], coordination: &mut Coordination) {
    for step in coordination.resolution.iter_mut().filter(|s| s.action == ResolutionAction::Holding) {
        let Some(track) = mission.uavs.iter().position(|u| u.id == step.uav_id).and_then(|i| tracks.get(i)) else {
            continue;
        };
        let Some(h) = track.holding else {
            step.amount = 0.0;
            step.detail = "no longer holds: the re-timed track arrives without it".to_string();
            continue;
        };
        step.amount = h.hold_s;
        step.detail = holding_detail(&h, arrival_time(track));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_arrival_waits_for_whole_laps_of_every_early_uav_when_they_line_up() {
        // Latest arrivals 100 s (laps of 30 s), 150 s (laps of 40 s), 1000 s, from 140 s:
        // the first holds 2 laps (160 s), which makes the second early: 1 lap (190 s),
        // then the first holds 3 laps: both end at 190 s.
        let (latest, laps) = ([100.0, 150.0, 1000.0], [30.0, 40.0, 10.0]);
        assert_eq!(whole_lap_arrival(140.0, &latest, &laps), 190.0);
        assert_eq!(whole_lap_hold(190.0, 100.0, 30.0), 90.0);
        assert_eq!(whole_lap_hold(190.0, 150.0, 40.0), 40.0);
        assert_eq!(whole_lap_hold(190.0, 1000.0, 10.0), 0.0);
        assert_eq!(whole_lap_hold(101.0, 100.0, 30.0), 30.0);
        // Whole laps already, or nobody early: unchanged.
        assert_eq!(whole_lap_arrival(160.0, &[100.0, 1000.0], &[30.0, 10.0]), 160.0);
        assert_eq!(whole_lap_arrival(90.0, &[100.0], &[30.0]), 90.0);
        // Laps that never line up (equal laps, ends 15 s apart): the time is kept.
        assert_eq!(whole_lap_arrival(130.0, &[100.0, 115.0], &[30.0, 30.0]), 130.0);
        assert!((lap_s(100.0, 25.0) - std::f64::consts::TAU * 4.0).abs() < 1e-12);
    }
}
