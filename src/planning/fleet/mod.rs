//! The fleet in time (docs/spec.md §9): arrival coordination with launch times and
//! holding, timed tracks, threat exposure, and separation between every pair of
//! UAVs, with the steps taken to resolve conflicts.
//!
//! Order: the paper's coordination over the flown lengths with launch times
//! ([`coordinate_tracks`]); holding when the windows do not meet and
//! `coordination.holding` allows it ([`fleet_holding`]); the tracks timed at their
//! speeds ([`timing`]); the separation check and its resolution ([`deconflict`]);
//! the threat exposure of the final timed tracks ([`exposure`]); every track's
//! constraint report checked again at the speed it flies.

pub mod airspeed;
mod deconflict;
pub mod exposure;
pub mod holding;
pub mod replan;
mod resolve;
pub mod separation;
#[cfg(test)]
mod testkit;
pub mod timing;

use crate::planning::coordination::{
    Conflict, ConflictKind, Coordination, CoordinationRequest, CoordinationState, CoordinationUav, Cruise,
    ResolutionAction, ResolutionStep, coordinate_cruising, coordinate_launched,
};
use crate::planning::flyable::airspace::check_zones;
use crate::planning::flyable::headings::{EndHeadings, check_end_headings};
use crate::planning::flyable::track::{check_points, limits_at};
use crate::planning::model::control::RunControl;
use crate::planning::model::error::PlanError;
use crate::planning::model::mission::{Holding, Mission, turn_radius_in_wind_m};
use crate::planning::model::track::{HoldingPattern, Track, TrackPoint};
use crate::planning::model::validate::FieldError;
use crate::planning::space::PlanningSpace;
use crate::planning::space::threat::Threat;
use crate::terrain::grid::{Grid, Point2};
use airspeed::TrackCruise;

/// Coordinates the fleet's flown tracks and times them: sets every track's
/// `speed_mps`, every point's and route point's `t_s`, the holding and threat
/// exposure, checks every constraint report again at the track's final speed (the
/// turn radius limit of that speed), and returns the coordination with the
/// separation facts.
///
/// # Errors
/// [`PlanError::Invalid`] naming a mission field the coordination cannot use;
/// [`PlanError::Canceled`].
pub fn fly_fleet(
    terrain: &Grid,
    space: &mut PlanningSpace,
    mission: &Mission,
    tracks: &mut [Track],
    ctl: &RunControl,
) -> Result<Coordination, PlanError> {
    ctl.checkpoint()?;
    let threats = Threat::all(&mission.threats);
    let mut coordination = coordinate_tracks(mission, tracks)?;
    let holds_allowed = mission.coordination.holding == Holding::Allow && tracks.len() > 1;
    if coordination.state != CoordinationState::Simultaneous && holds_allowed {
        fleet_holding(terrain, space, mission, &threats, tracks, &mut coordination, ctl)?;
    }
    for ((t, a), u) in tracks.iter_mut().zip(&coordination.arrivals).zip(&mission.uavs) {
        ctl.checkpoint()?;
        t.speed_mps =
            a.speed_mps.filter(|_| coordination.state != CoordinationState::Infeasible).unwrap_or(u.speed_mps.max);
        timing::time_track_in(t, &mission.wind);
    }
    deconflict::deconflict(terrain, space, mission, tracks, &mut coordination, ctl)?;
    for t in tracks.iter_mut() {
        ctl.checkpoint()?;
        t.threat_exposure_s = exposure::threat_exposure(t, &threats);
        // The turn radius limit is the one of the speed flown (docs/spec.md §8).
        t.constraints = check_points(space, &t.points, &limits_at(mission, t.speed_mps), ctl)?;
        let start_deg = mission.uavs.iter().find(|u| u.id == t.uav_id).and_then(|u| u.start_heading_deg);
        let headings = EndHeadings { start_deg, arrival_deg: mission.approach_heading_deg };
        let planar: Vec<Point2> = t.points.iter().map(TrackPoint::planar).collect();
        check_end_headings(&mut t.constraints, &planar, &headings);
        let z: Vec<f64> = t.points.iter().map(|p| p.z).collect();
        check_zones(&mut t.constraints, &planar, &z, &mission.no_fly_zones);
    }
    holding::report_final_holds(mission, tracks, &mut coordination);
    Ok(coordination)
}

/// Makes the arrival simultaneous at `t* = max_i E_i` (the earliest common
/// arrival): every UAV whose window ends before `t*` splits its wait
/// ([`holding::split_budget`]) into whole laps of an orbit of radius `R` at its
/// slowest speed (at the first holding site back from the target,
/// [`holding::find_site`]), a cruise speed in its range and, for a rest too short
/// for a lap that the speed range cannot take, a later launch. When one of them
/// needs laps and has no site, nothing changes but a conflict naming it.
///
/// # Errors
/// [`PlanError::Canceled`].
pub fn fleet_holding(
    terrain: &Grid,
    space: &PlanningSpace,
    mission: &Mission,
    threats: &[Threat],
    tracks: &mut [Track],
    coordination: &mut Coordination,
    ctl: &RunControl,
) -> Result<(), PlanError> {
    let t_star = coordination.arrivals.iter().map(|a| a.window_s.min).fold(f64::NEG_INFINITY, f64::max);
    let c = &mission.constraints;
    let mut plans = vec![(None, 0.0); tracks.len()];
    for (i, (t, a)) in tracks.iter().zip(&coordination.arrivals).enumerate() {
        if a.window_s.max >= t_star {
            continue;
        }
        let (u, wind) = (&mission.uavs[i], &mission.wind);
        let radius = turn_radius_in_wind_m(u.speed_mps.min, c, wind);
        // In wind the lap depends on the wind at the orbit's altitude: the site first.
        let early_site =
            if wind.is_calm() { None } else { holding::find_site(space, mission, threats, t, radius, ctl)? };
        let wind_lap = early_site.and_then(|s| holding::wind_lap_s(wind, radius, u.speed_mps.min, s.z));
        let lap = wind_lap.unwrap_or_else(|| holding::lap_s(radius, u.speed_mps.min));
        let range = (u.speed_mps.min, u.speed_mps.max);
        let cruise = TrackCruise::of(t, wind);
        let Some(split) = holding::split_cruise(t_star - t.launch_time_s, &cruise, range, Some(lap)) else {
            continue;
        };
        if split.laps == 0 {
            plans[i] = (None, split.delay_s);
            continue;
        }
        let site = match early_site {
            None if wind.is_calm() => holding::find_site(space, mission, threats, t, radius, ctl)?,
            found => found,
        };
        let Some(site) = site else {
            let last = coordination.arrivals.iter().position(|x| x.window_s.min == t_star).unwrap_or(0);
            coordination.conflicts.push(Conflict {
                uav_ids: vec![u.id.clone(), mission.uavs[last].id.clone()],
                kind: ConflictKind::DisjointWindows,
                pair_count: 0,
                detail: format!("holding: {}", holding::no_site_reason(t, radius)),
            });
            return Ok(());
        };
        let laps = (split.laps, u.speed_mps.min);
        plans[i] = (Some(holding::pattern(terrain, &site, radius, laps, wind_lap)), split.delay_s);
    }
    apply_holds(mission, tracks, coordination, &plans, t_star);
    Ok(())
}

/// Every UAV's hold and later launch (`plans`, by UAV) for the common arrival at
/// `t_star`, with their resolution steps; the state becomes simultaneous.
fn apply_holds(
    mission: &Mission,
    tracks: &mut [Track],
    coordination: &mut Coordination,
    plans: &[(Option<HoldingPattern>, f64)],
    t_star: f64,
) {
    for (i, (t, a)) in tracks.iter_mut().zip(coordination.arrivals.iter_mut()).enumerate() {
        let u = &mission.uavs[i];
        let (pattern, delay) = plans[i];
        a.arrival_time_s = Some(t_star);
        t.holding = pattern;
        t.launch_time_s += delay;
        a.hold_s = t.holding.map_or(0.0, |h| h.hold_s);
        let cruise = TrackCruise::of(t, &mission.wind);
        a.speed_mps = Some(cruise.airspeed_for(t_star - t.launch_time_s - a.hold_s, u.speed_mps));
        if let Some(h) = t.holding {
            coordination.resolution.push(ResolutionStep {
                action: ResolutionAction::Holding,
                uav_id: u.id.clone(),
                from_uav_id: None,
                amount: h.hold_s,
                detail: holding::holding_detail(&h, t_star),
            });
        }
        if delay > 0.0 {
            // Its amount and detail are set from the final track (holding::report_final_holds).
            coordination.resolution.push(ResolutionStep {
                action: ResolutionAction::LaunchDelay,
                uav_id: u.id.clone(),
                from_uav_id: None,
                amount: delay,
                detail: String::new(),
            });
        }
    }
    coordination.state = CoordinationState::Simultaneous;
    coordination.interval_s = None;
    coordination.conflicts.clear();
}

/// Coordinates the planned tracks. Every problem names a field of the mission (the
/// coordination request is built here, so its own paths mean nothing to the client):
/// a track of length 0 is a start on the target, an arrival window that overflows is
/// a speed range the track cannot use.
pub fn coordinate_tracks(mission: &Mission, tracks: &[Track]) -> Result<Coordination, PlanError> {
    for (i, (t, u)) in tracks.iter().zip(&mission.uavs).enumerate() {
        let (len, v) = (t.length_m, u.speed_mps);
        let (field, reason) = if len.is_nan() || len <= 0.0 {
            let at = format!("({}, {})", u.start.x, u.start.y);
            ("start", format!("{at} is the target itself: the track has length 0, so it has no arrival to coordinate"))
        } else if !(len / v.min).is_finite() {
            ("speed_mps.min", format!("{} m/s is too slow to time over the {len} m track (L / min overflows)", v.min))
        } else if len / v.max <= 0.0 {
            ("speed_mps.max", format!("{} m/s is too fast to time over the {len} m track (L / max is 0)", v.max))
        } else {
            continue;
        };
        return Err(PlanError::Invalid(FieldError::new(format!("uavs[{i}].{field}"), reason)));
    }
    let request = CoordinationRequest {
        uavs: tracks
            .iter()
            .zip(&mission.uavs)
            .map(|(t, u)| CoordinationUav { id: u.id.clone(), track_length_m: t.length_m, speed_mps: u.speed_mps })
            .collect(),
        interval_s: mission.coordination.interval_for(&mission.uavs),
    };
    let launches: Vec<f64> = mission.uavs.iter().map(|u| u.launch_time_s).collect();
    let named = |e: crate::planning::coordination::CoordinationError| {
        PlanError::Invalid(FieldError::new(mission_field(&e.field), e.reason))
    };
    if mission.wind.is_calm() {
        return coordinate_launched(&request, &launches).map_err(named);
    }
    let cruises: Vec<TrackCruise> = tracks.iter().map(|t| TrackCruise::of(t, &mission.wind)).collect();
    check_headway(mission, tracks, &cruises)?;
    let dyn_cruises: Vec<&dyn Cruise> = cruises.iter().map(TrackCruise::as_cruise).collect();
    coordinate_cruising(&request, &launches, &dyn_cruises).map_err(named)
}

/// In wind, every UAV must make headway on every leg of its track at every
/// airspeed of its range (so at its minimum): the validation's rule (the wind
/// below every minimum airspeed) guarantees it; a mission that did not pass it
/// is refused here, naming the wind, never timed with an infinite leg.
fn check_headway(mission: &Mission, tracks: &[Track], cruises: &[TrackCruise]) -> Result<(), PlanError> {
    for ((t, u), c) in tracks.iter().zip(&mission.uavs).zip(cruises) {
        if c.flight_s(u.speed_mps.min).is_finite() {
            continue;
        }
        let reason = format!(
            "the wind is too strong for '{}': at {} m/s airspeed it makes no headway on some leg of its {:.0} m track",
            u.id, u.speed_mps.min, t.length_m
        );
        return Err(PlanError::Invalid(FieldError::new("wind.speed_mps", reason)));
    }
    Ok(())
}

/// The mission's path of a coordination request's field: `interval_s` is under
/// `coordination`, a track length is the UAV's track from its start; ids and speed
/// ranges have the same path in both.
pub fn mission_field(field: &str) -> String {
    if field.starts_with("interval_s") {
        return format!("coordination.{field}");
    }
    match field.strip_suffix(".track_length_m") {
        Some(uav) => format!("{uav}.start"),
        None => field.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coordination_paths_map_to_the_mission() {
        assert_eq!(mission_field("interval_s.min"), "coordination.interval_s.min");
        assert_eq!(mission_field("uavs[3].track_length_m"), "uavs[3].start");
        assert_eq!(mission_field("uavs[3].speed_mps.max"), "uavs[3].speed_mps.max");
    }
}
