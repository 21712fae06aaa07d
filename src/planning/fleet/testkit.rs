//! Hand-made timed tracks for the fleet's unit tests.

use std::collections::BTreeMap;

use super::timing::time_track;
use crate::planning::model::mission::{Algorithm, EndAction};
use crate::planning::model::report::{ConstraintReport, TrackCost};
use crate::planning::model::track::{RoutePoint, Track, TrackPoint};

/// A track through `points` (x, y, z) flown at `speed` from `launch`, with route
/// points at the point indices `route`, timed.
pub fn track(points: &[(f64, f64, f64)], route: &[usize], speed: f64, launch: f64) -> Track {
    let points: Vec<TrackPoint> = points
        .iter()
        .map(|&(x, y, z)| TrackPoint { x, y, z, lat: None, lon: None, agl_m: z, t_s: 0.0, groundspeed_mps: None })
        .collect();
    let route = route
        .iter()
        .map(|&i| {
            let p = &points[i];
            RoutePoint { x: p.x, y: p.y, z: p.z, lat: None, lon: None, turn_radius_m: None, at_point: i, t_s: 0.0 }
        })
        .collect();
    let cost = TrackCost { fuel: 0.0, height: 0.0, threat: 0.0, total: 0.0 };
    let mut t = Track {
        uav_id: "t".to_string(),
        algorithm: Algorithm::Astar,
        points,
        route,
        waypoints: Vec::new(),
        length_m: 0.0,
        cost,
        grid_cost: cost,
        grid_length_m: 0.0,
        turn_radius_m: 0.0,
        speed_mps: speed,
        launch_time_s: launch,
        holding: None,
        threat_exposure_s: Vec::new(),
        end: EndAction::Rtl,
        constraints: ConstraintReport {
            min_clearance_m: 0.0,
            max_climb_deg: 0.0,
            max_dive_deg: 0.0,
            max_turn_deg: 0.0,
            min_turn_radius_m: None,
            checks: Vec::new(),
            ok: true,
            violations: Vec::new(),
        },
        convergence: Vec::new(),
        stats: None,
        expanded_nodes: 0,
        coarse_to_fine: None,
        flyable: None,
        timings_ms: BTreeMap::new(),
    };
    time_track(&mut t);
    t
}

/// Points every `step` metres along x at `y`, from `x0` to `x1`, at altitude `z`.
pub fn line(x0: f64, x1: f64, y: f64, z: f64, step: f64) -> Vec<(f64, f64, f64)> {
    let n = ((x1 - x0).abs() / step).round() as usize;
    (0..=n).map(|i| (x0 + (x1 - x0) * i as f64 / n as f64, y, z)).collect()
}
