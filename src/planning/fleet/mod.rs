//! The fleet in time (issue 10): arrival coordination with launch times and
//! holding, timed tracks, threat exposure, and separation between every pair of
//! UAVs, with the steps taken to resolve conflicts.
//!
//! BASE STUB: the paper's coordination of the flown lengths (launch times and
//! holding ignored), each track timed at its coordinated speed, no separation
//! check. Replaced by the fleet stage.

use super::control::RunControl;
use super::coordination::{Coordination, CoordinationRequest, CoordinationState, CoordinationUav, coordinate};
use super::mission::Mission;
use super::plan::PlanError;
use super::result::Track;
use super::space::PlanningSpace;
use super::validate::FieldError;
use crate::terrain::grid::Grid;

/// Coordinates the fleet's flown tracks and times them: sets every track's
/// `speed_mps`, every point's and route point's `t_s`, the holding and threat
/// exposure, and returns the coordination with the separation facts.
///
/// # Errors
/// [`PlanError::Invalid`] naming a mission field the coordination cannot use;
/// [`PlanError::Canceled`].
pub fn fly_fleet(
    terrain: &Grid,
    space: &PlanningSpace,
    mission: &Mission,
    tracks: &mut [Track],
    ctl: &RunControl,
) -> Result<Coordination, PlanError> {
    let _ = (terrain, space);
    ctl.checkpoint()?;
    let coordination = coordinate_tracks(mission, tracks)?;
    for (t, a) in tracks.iter_mut().zip(&coordination.arrivals) {
        let speed = match (coordination.state, a.speed_mps) {
            (CoordinationState::Infeasible, _) | (_, None) => t.length_m / a.window_s.min,
            (_, Some(v)) => v,
        };
        t.speed_mps = speed;
        let mut s = 0.0;
        let mut times = Vec::with_capacity(t.points.len());
        for i in 0..t.points.len() {
            if i > 0 {
                let (p, q) = (&t.points[i - 1], &t.points[i]);
                s += ((q.x - p.x).powi(2) + (q.y - p.y).powi(2) + (q.z - p.z).powi(2)).sqrt();
            }
            times.push(t.launch_time_s + s / speed);
        }
        for (p, ts) in t.points.iter_mut().zip(&times) {
            p.t_s = *ts;
        }
        for r in t.route.iter_mut() {
            r.t_s = times.get(r.at_point).copied().unwrap_or(t.launch_time_s);
        }
    }
    Ok(coordination)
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
    coordinate(&request).map_err(|e| PlanError::Invalid(FieldError::new(mission_field(&e.field), e.reason)))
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
