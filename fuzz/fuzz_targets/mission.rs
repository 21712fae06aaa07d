//! Mission JSON: parse as the service and the CLI do, validate, check the
//! endpoints on a small terrain; the payload the service stores must parse back valid.
#![no_main]

use libfuzzer_sys::fuzz_target;
use uav_planner::planning::endpoints::check_endpoints;
use uav_planner::planning::validate::validate_mission;
use uav_planner::planning::{Grid, Mission, Point2};

fuzz_target!(|data: &[u8]| {
    let Ok(mission) = serde_json::from_slice::<Mission>(data) else { return };
    if validate_mission(&mission).is_err() {
        return;
    }
    // The submit-time endpoint check (outside, no-data, no-fly, over max altitude).
    let _ = check_endpoints(&terrain(), &mission);
    let payload = serde_json::to_string(&mission).expect("a valid mission serialises");
    let back: Mission = serde_json::from_str(&payload).expect("the stored payload parses back");
    assert!(validate_mission(&back).is_ok(), "the stored payload validates again");
});

/// 8 x 8 cells of 1 km from (-4000, -4000), a hole of no-data in one corner.
fn terrain() -> Grid {
    let mut heights: Vec<f64> = (0..64).map(|i| (i % 8 * 50 + i / 8 * 30) as f64).collect();
    heights[63] = f64::NAN;
    Grid::new(8, 8, 1000.0, 1000.0, Point2::new(-4000.0, -4000.0), heights).expect("a valid grid")
}
