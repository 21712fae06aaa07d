//! Holding: where on its track an early UAV can orbit until the fleet's common
//! arrival time, and the orbit it flies there.

use super::timing::arrival_time;
use crate::planning::coordination::{Coordination, Cruise, ResolutionAction, ResolutionStep, StillAir};
use crate::planning::flyable::airspace::{ring_enters, zone_areas};
use crate::planning::model::control::{Canceled, RunControl};
use crate::planning::model::mission::Interval;
use crate::planning::model::mission::Mission;
use crate::planning::model::track::{HoldingPattern, Track, waypoint};
use crate::planning::model::wind::Wind;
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
         stays on passable cells and out of every polygon zone, outside every threat's range, with clearance and under max_altitude_m",
        track.uav_id
    )
}

/// Searches back along `track` from the target for the first point where an
/// orbit of radius `radius_m`, tangent to the track (on its left, else its right),
/// lies wholly outside every threat's range (exactly: centre distance at least the
/// sum of the radii), on passable cells of the surface, out of every polygon zone
/// at its altitude (its chords checked against the polygon), and under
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
    let orbit: Vec<Point2> = orbit_samples(fused, center, radius_m).collect();
    for &q in &orbit {
        if !fused.contains(q) || !space.surface.passable_at(q) {
            return None;
        }
        ground = ground.max(fused.sample(q)?);
    }
    let z = track_z.max(ground + mission.constraints.clearance_m);
    match mission.constraints.max_altitude_m {
        Some(top) if z > top => None,
        _ if ring_enters(&zone_areas(&mission.no_fly_zones), &orbit, z) => None,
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

/// Samples of the lap integral of [`lap_in_wind_s`]: the integrand is smooth and
/// periodic, so the midpoint rule converges geometrically (720 samples are exact
/// to rounding for a wind up to 0.9 of the airspeed).
const LAP_SAMPLES: usize = 720;

/// Seconds of one lap of a circle of radius `radius_m` on the ground flown at
/// `airspeed_mps` in a wind of `wind_mps` (uniform over the orbit): the ground
/// speed where the track makes the angle `a` with the wind is
/// `w cos a + sqrt(v^2 - w^2 sin^2 a)` (the wind triangle), and the lap is the
/// integral of `radius da / g(a)`. In calm air exactly [`lap_s`]. Infinite when
/// the wind is not below the airspeed.
pub fn lap_in_wind_s(radius_m: f64, airspeed_mps: f64, wind_mps: f64) -> f64 {
    if wind_mps == 0.0 {
        return lap_s(radius_m, airspeed_mps);
    }
    if wind_mps >= airspeed_mps {
        return f64::INFINITY;
    }
    let da = std::f64::consts::TAU / LAP_SAMPLES as f64;
    let sum: f64 = (0..LAP_SAMPLES)
        .map(|k| {
            let a = (k as f64 + 0.5) * da;
            let (sin, cos) = a.sin_cos();
            1.0 / (wind_mps * cos + (airspeed_mps * airspeed_mps - wind_mps * wind_mps * sin * sin).sqrt())
        })
        .sum();
    radius_m * da * sum
}

/// The lap of an orbit of radius `radius_m` at altitude `z_m` flown at
/// `airspeed_mps` in `wind`: `None` in calm air (the lap is [`lap_s`]),
/// [`lap_in_wind_s`] with the wind at the orbit's altitude otherwise.
pub fn wind_lap_s(wind: &Wind, radius_m: f64, airspeed_mps: f64, z_m: f64) -> Option<f64> {
    if wind.is_calm() {
        return None;
    }
    let w = wind.at(z_m);
    Some(lap_in_wind_s(radius_m, airspeed_mps, w[0].hypot(w[1])))
}

/// How a UAV spends the time from its launch to its arrival
/// ([`split_budget`]): whole laps of its holding orbit, its cruise speed and a
/// later launch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeSplit {
    /// Whole laps of the holding orbit (0: no hold).
    pub laps: u32,
    /// The cruise speed along the track, m/s, within the UAV's speed range.
    pub speed_mps: f64,
    /// Seconds the launch moves later (0 when laps and speed take up the time).
    pub delay_s: f64,
}

/// Splits `budget_s` seconds (arrival minus launch) of a UAV over a track of
/// `length_m` with speed range `[v_min, v_max]` into, in this order of preference:
/// 1. the cruise speed alone (`L / budget`, in range: no hold);
/// 2. the fewest whole laps of `lap_s` seconds (`None`: the UAV has no orbit)
///    with which the cruise speed is in range (faster than `v_min` for the rest);
/// 3. when the rest is shorter than a lap and longer than the speed range takes
///    (or there is no orbit), the whole laps below it at `v_min` and a launch
///    delay for what is left.
///
/// `None` when the budget is shorter than the track at `v_max`.
pub fn split_budget(budget_s: f64, length_m: f64, range: (f64, f64), lap_s: Option<f64>) -> Option<TimeSplit> {
    split_cruise(budget_s, &StillAir { length_m }, range, lap_s)
}

/// [`split_budget`] over a track whose flight time at an airspeed is `cruise`'s
/// (in wind, the legs' ground speeds): the cruise airspeed is the one whose
/// flight time fills the time left.
pub fn split_cruise(
    budget_s: f64,
    cruise: &dyn Cruise,
    (v_min, v_max): (f64, f64),
    lap_s: Option<f64>,
) -> Option<TimeSplit> {
    let range = Interval { min: v_min, max: v_max };
    let (fastest, slowest) = (cruise.flight_s(v_max), cruise.flight_s(v_min));
    let tol = 1e-9 * budget_s.abs().max(1.0);
    if !(budget_s.is_finite() && budget_s >= fastest - tol) {
        return None;
    }
    let excess = budget_s - slowest;
    if excess <= tol {
        return Some(TimeSplit { laps: 0, speed_mps: cruise.airspeed_for(budget_s, range), delay_s: 0.0 });
    }
    let lap = lap_s.filter(|l| l.is_finite() && *l > 0.0);
    if let Some(lap) = lap {
        let laps = (excess / lap - 1e-9).ceil().max(1.0);
        let cruise_s = budget_s - laps * lap;
        if cruise_s >= fastest - tol && laps <= f64::from(u32::MAX) {
            let speed_mps = cruise.airspeed_for(cruise_s.max(fastest), range);
            return Some(TimeSplit { laps: laps as u32, speed_mps, delay_s: 0.0 });
        }
    }
    let laps = lap.map_or(0.0, |l| (excess / l + 1e-9).floor().min(f64::from(u32::MAX)));
    let delay_s = (excess - laps * lap.unwrap_or(0.0)).max(0.0);
    Some(TimeSplit { laps: laps as u32, speed_mps: v_min, delay_s })
}

/// The holding pattern at `site`: `laps` whole laps of radius `radius_m` flown at
/// `speed_mps`, so its `hold_s` is `laps * lap_s(radius_m, speed_mps)` (its start
/// time is set when the track is timed); in wind (`wind_lap_s` given), `laps` of
/// that lap.
pub fn pattern(
    terrain: &Grid,
    site: &OrbitSite,
    radius_m: f64,
    (laps, speed_mps): (u32, f64),
    wind_lap_s: Option<f64>,
) -> HoldingPattern {
    let lap = wind_lap_s.unwrap_or_else(|| lap_s(radius_m, speed_mps));
    HoldingPattern {
        center: waypoint(terrain, site.center),
        z: site.z,
        radius_m,
        at_point: site.at_point,
        start_t_s: 0.0,
        hold_s: f64::from(laps) * lap,
        laps,
        speed_mps,
        lap_s: wind_lap_s,
    }
}

/// The account of a hold on `h` by a UAV that reaches the target at `arrival_s`.
pub fn holding_detail(h: &HoldingPattern, arrival_s: f64) -> String {
    format!(
        "holds {:.1} s ({} whole lap(s) at {:.2} m/s) on an orbit of radius {:.0} m at track point {} (centre \
         ({:.0}, {:.0}), altitude {:.0} m) so that it arrives at {arrival_s:.1} s",
        h.hold_s, h.laps, h.speed_mps, h.radius_m, h.at_point, h.center.x, h.center.y, h.z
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
    report_ground_waits(mission, tracks, coordination);
}

/// The launch delays no separation step asked for (the rest of a wait that whole
/// laps and the speed range cannot take, [`split_budget`]): per UAV, the final
/// launch time less the mission's and less the separation steps' delays, as one
/// `launch_delay` step without `from_uav_id` (added, updated or dropped).
fn report_ground_waits(mission: &Mission, tracks: &[Track], coordination: &mut Coordination) {
    let is_wait = |s: &ResolutionStep| s.action == ResolutionAction::LaunchDelay && s.from_uav_id.is_none();
    for (u, t) in mission.uavs.iter().zip(tracks) {
        let asked: f64 = coordination
            .resolution
            .iter()
            .filter(|s| s.action == ResolutionAction::LaunchDelay && s.from_uav_id.is_some() && s.uav_id == u.id)
            .map(|s| s.amount)
            .sum();
        let wait = t.launch_time_s - u.launch_time_s - asked;
        let at = coordination.resolution.iter().position(|s| is_wait(s) && s.uav_id == u.id);
        if wait <= 1e-6 {
            if let Some(at) = at {
                coordination.resolution.remove(at);
            }
            continue;
        }
        let step = ResolutionStep {
            action: ResolutionAction::LaunchDelay,
            uav_id: u.id.clone(),
            from_uav_id: None,
            amount: wait,
            detail: format!(
                "launches {wait:.1} s later (at {:.1} s) and flies {:.2} m/s: a wait too short for a whole lap of a \
                 holding orbit at a speed in its range, taken on the ground",
                t.launch_time_s, t.speed_mps
            ),
        };
        match at {
            Some(at) => coordination.resolution[at] = step,
            None => coordination.resolution.push(step),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn a_wait_is_speed_then_whole_laps_then_a_later_launch() {
        // 3000 m at 100-150 m/s: 20-30 s; laps of 100 s.
        let (len, range, lap) = (3000.0, (100.0, 150.0), Some(100.0));
        // Within the window: the speed alone.
        assert_eq!(split_budget(25.0, len, range, lap), Some(TimeSplit { laps: 0, speed_mps: 120.0, delay_s: 0.0 }));
        // 120 s: one lap and 20 s at 150 m/s; 130 s: one lap and 30 s at 100 m/s.
        assert_eq!(split_budget(120.0, len, range, lap), Some(TimeSplit { laps: 1, speed_mps: 150.0, delay_s: 0.0 }));
        assert_eq!(split_budget(130.0, len, range, lap), Some(TimeSplit { laps: 1, speed_mps: 100.0, delay_s: 0.0 }));
        // 31 s or 135 s: the rest (1 s, 5 s) is shorter than a lap and longer than the
        // range takes: the laps below it at 100 m/s and a later launch.
        let short = split_budget(31.0, len, range, lap).unwrap();
        assert_eq!((short.laps, short.speed_mps), (0, 100.0));
        assert!((short.delay_s - 1.0).abs() < 1e-9);
        let between = split_budget(135.0, len, range, lap).unwrap();
        assert_eq!((between.laps, between.speed_mps), (1, 100.0));
        assert!((between.delay_s - 5.0).abs() < 1e-9);
        // No orbit: a later launch for all of it; too little time: none.
        let ground = split_budget(130.0, len, range, None).unwrap();
        assert_eq!((ground.laps, ground.speed_mps), (0, 100.0));
        assert!((ground.delay_s - 100.0).abs() < 1e-9);
        assert_eq!(split_budget(19.0, len, range, lap), None);
        assert!((lap_s(100.0, 25.0) - std::f64::consts::TAU * 4.0).abs() < 1e-12);
    }

    #[test]
    fn a_lap_that_is_not_a_positive_time_is_no_orbit_and_rounding_at_the_top_speed_is_tolerated() {
        // 3000 m at 100-150 m/s: 20-30 s.
        let (len, range) = (3000.0, (100.0, 150.0));
        let ground = split_budget(130.0, len, range, None);
        for lap in [0.0, -5.0, f64::NAN, f64::INFINITY] {
            assert_eq!(split_budget(130.0, len, range, Some(lap)), ground, "lap {lap}");
        }
        // A budget a rounding error short of the top speed's 20 s is that speed; a
        // budget a millisecond short is not flyable.
        let at_top = split_budget(20.0 - 1e-9, len, range, None).unwrap();
        assert_eq!((at_top.laps, at_top.speed_mps, at_top.delay_s), (0, 150.0, 0.0));
        assert_eq!(split_budget(20.0 - 1e-3, len, range, None), None);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        /// The split fills the budget exactly with a speed in range and whole laps; it
        /// delays the launch only when no number of whole laps leaves a cruise time
        /// in range (brute force over the lap counts), and then by less than a lap.
        #[test]
        fn the_split_fills_the_budget_with_whole_laps_at_a_speed_in_range(
            len in 100.0..20_000.0f64,
            v_min in 10.0..150.0f64,
            spread in 0.0..60.0f64,
            lap in 5.0..400.0f64,
            extra in 0.0..2_000.0f64,
            orbit in any::<bool>(),
        ) {
            let v_max = v_min + spread;
            let budget = len / v_max + extra;
            let lap_s = orbit.then_some(lap);
            let s = split_budget(budget, len, (v_min, v_max), lap_s).unwrap();
            prop_assert!(s.speed_mps >= v_min && s.speed_mps <= v_max, "{s:?}");
            prop_assert!(s.delay_s >= 0.0);
            let filled = len / s.speed_mps + f64::from(s.laps) * lap_s.unwrap_or(0.0) + s.delay_s;
            prop_assert!((filled - budget).abs() < 1e-6 * budget.max(1.0), "{s:?} fills {filled} of {budget}");
            let fits = |k: f64| {
                let cruise = budget - k * lap;
                cruise >= len / v_max - 1e-9 && cruise <= len / v_min + 1e-9
            };
            let any_fit = if orbit { (0..=((budget / lap) as usize + 1)).any(|k| fits(k as f64)) } else { fits(0.0) };
            if any_fit {
                prop_assert!(s.delay_s < 1e-6 * budget.max(1.0), "a delay of {} s where laps fit: {s:?}", s.delay_s);
            } else if orbit {
                prop_assert!(s.delay_s < lap, "{s:?}");
            }
        }
    }
}
