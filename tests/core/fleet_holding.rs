//! Holding and timed tracks (docs/spec.md §9): a fleet whose windows do
//! not meet arrives together when holding is allowed, on an orbit that keeps the
//! turn radius, clearance and distance from threats; with `holding: none` the
//! paper's state is kept; threat exposure matches an independent integration.

use proptest::prelude::*;
use serde_json::{Value, json};
use uav_planner::planning::coordination::{CoordinationState, ResolutionAction};
use uav_planner::planning::fleet::timing::Flight;
use uav_planner::planning::mission::{ConstraintParams, Interval, Mission, turn_radius_m};
use uav_planner::planning::result::{HoldingPattern, PlanResult, Track};
use uav_planner::planning::{Grid, PlanOptions, Point2, RunControl, plan_mission};

/// A 10 x 10 km terrain of 50 m cells: flat at 100 m with a 400 m hill in the
/// south-east quarter.
fn terrain() -> Grid {
    let (n, d) = (200usize, 50.0);
    let heights = (0..n * n)
        .map(|i| {
            let (x, y) = ((i % n) as f64 * d, (i / n) as f64 * d);
            let r2 = (x - 7500.0).powi(2) + (y - 2500.0).powi(2);
            100.0 + 400.0 * (-r2 / (2.0 * 800.0f64.powi(2))).exp()
        })
        .collect();
    Grid::new(n, n, d, d, Point2::new(0.0, 0.0), heights).unwrap()
}

fn mission(holding: &str, threats: Value) -> Mission {
    serde_json::from_value(json!({
        "target": {"x": 9000.0, "y": 5000.0},
        "uavs": [{"id": "near", "start": {"x": 6000.0, "y": 5000.0}},
                 {"id": "far", "start": {"x": 500.0, "y": 5000.0}}],
        "threats": threats,
        "planner": {"algorithm": "astar"},
        "coordination": {"holding": holding}
    }))
    .unwrap()
}

fn plan(m: &Mission) -> PlanResult {
    plan_mission(&terrain(), m, &PlanOptions::default(), &RunControl::unattended()).unwrap()
}

fn threats() -> Value {
    // One threat beside the near UAV's track close to the target: the first orbits
    // back from the target cross its range.
    json!([{"center": {"x": 8200.0, "y": 6500.0}, "radius_m": 600.0}])
}

#[test]
fn disjoint_windows_become_simultaneous_with_holding() {
    // At 25-35 m/s the near UAV's wait (about 120 s) is several laps of 28 s.
    let m = slow_mission();
    let r = plan(&m);
    assert_eq!(r.coordination.state, CoordinationState::Simultaneous, "{:#?}", r.coordination);
    let near = &r.tracks[0];
    let h = near.holding.expect("the early UAV holds");
    assert!(h.hold_s > 0.0 && r.coordination.arrivals[0].hold_s == h.hold_s);
    assert!(r.tracks[1].holding.is_none());
    let steps = &r.coordination.resolution;
    assert!(steps.iter().any(|s| s.action == ResolutionAction::Holding && s.uav_id == "near"), "{steps:?}");
    let at_target: Vec<f64> = r.tracks.iter().map(|t| t.points.last().unwrap().t_s).collect();
    assert!((at_target[0] - at_target[1]).abs() < 1e-6, "{at_target:?}");
    // The orbit is flown at the slowest speed, the track at a speed in range, and
    // the points after the orbit carry the hold.
    assert_eq!(h.speed_mps, m.uavs[0].speed_mps.min);
    assert_hold_is_flyable(&m.constraints, &m.uavs[0].speed_mps, &h);
    let after = &near.points[h.at_point + 1];
    let before = &near.points[h.at_point];
    let flight = ((after.x - before.x).powi(2) + (after.y - before.y).powi(2) + (after.z - before.z).powi(2)).sqrt()
        / near.speed_mps;
    assert!((after.t_s - before.t_s - flight - h.hold_s).abs() < 1e-6);
    assert_orbit_is_flyable(&m, near);
}

#[test]
fn a_wait_shorter_than_a_lap_is_a_later_launch() {
    // At 100-150 m/s the near UAV's wait (about 27 s) is shorter than a lap (111 s):
    // it launches later at its slowest speed instead of holding.
    let m = mission("allow", threats());
    let r = plan(&m);
    assert_eq!(r.coordination.state, CoordinationState::Simultaneous, "{:#?}", r.coordination);
    assert!(r.tracks.iter().all(|t| t.holding.is_none()), "no whole lap fits");
    let near = &r.tracks[0];
    assert!(near.launch_time_s > 10.0, "{}", near.launch_time_s);
    let at_target: Vec<f64> = r.tracks.iter().map(|t| t.points.last().unwrap().t_s).collect();
    assert!((at_target[0] - at_target[1]).abs() < 1e-6, "{at_target:?}");
    assert_launch_delays_are_reported(&m, &r);
}

/// Every launch later than the mission's is the sum of the reported launch delays.
fn assert_launch_delays_are_reported(m: &Mission, r: &PlanResult) {
    for (t, u) in r.tracks.iter().zip(&m.uavs) {
        let steps = r.coordination.resolution.iter().filter(|s| s.action == ResolutionAction::LaunchDelay);
        let reported: f64 = steps.filter(|s| s.uav_id == u.id).map(|s| s.amount).sum();
        assert!(
            (t.launch_time_s - u.launch_time_s - reported).abs() < 1e-6,
            "{}: {:?}",
            u.id,
            r.coordination.resolution
        );
    }
}

/// The orbit: radius at least R at its lap speed, tangent to the track at the
/// holding point, outside every threat's range, with clearance over the terrain
/// (sampled every 10 m around it).
fn assert_orbit_is_flyable(m: &Mission, t: &Track) {
    let h = t.holding.unwrap();
    let c = &m.constraints;
    let r = turn_radius_m(h.speed_mps, c.max_bank_deg, c.min_turn_radius_m);
    assert!(h.radius_m >= r - 1e-9, "radius {} < {r} at the lap speed", h.radius_m);
    let p = &t.points[h.at_point];
    let d = ((p.x - h.center.x).powi(2) + (p.y - h.center.y).powi(2)).sqrt();
    assert!((d - h.radius_m).abs() < 1e-6, "the orbit passes through its holding point");
    let grid = terrain();
    let n = (std::f64::consts::TAU * h.radius_m / 10.0) as usize;
    for k in 0..n {
        let a = std::f64::consts::TAU * k as f64 / n as f64;
        let q = Point2::new(h.center.x + h.radius_m * a.cos(), h.center.y + h.radius_m * a.sin());
        for th in &m.threats {
            let dist = ((q.x - th.center.x).powi(2) + (q.y - th.center.y).powi(2)).sqrt();
            assert!(dist >= th.radius_m.unwrap(), "orbit point {q:?} inside a threat");
        }
        let ground = grid.sample(q).unwrap();
        assert!(h.z - ground >= c.clearance_m - 1.0, "clearance {} at {q:?}", h.z - ground);
    }
}

#[test]
fn without_holding_the_state_is_the_papers() {
    let m = mission("none", threats());
    let r = plan(&m);
    assert!(
        matches!(r.coordination.state, CoordinationState::Sequential | CoordinationState::Infeasible),
        "{:?}",
        r.coordination.state
    );
    assert!(r.tracks.iter().all(|t| t.holding.is_none()));
    assert!(r.coordination.arrivals.iter().all(|a| a.hold_s == 0.0));
}

#[test]
fn launch_times_shift_the_windows() {
    let mut m = mission("none", json!([]));
    m.uavs[1].launch_time_s = 0.0;
    m.uavs[0].launch_time_s = 40.0;
    let r = plan(&m);
    for (a, t) in r.coordination.arrivals.iter().zip(&r.tracks) {
        let v = &m.uavs.iter().find(|u| u.id == a.uav_id).unwrap().speed_mps;
        let launch = t.launch_time_s;
        assert!((a.window_s.min - (launch + t.length_m / v.max)).abs() < 1e-6);
        assert!((a.window_s.max - (launch + t.length_m / v.min)).abs() < 1e-6);
        assert!((t.points[0].t_s - launch).abs() < 1e-9);
    }
}

/// Time inside each threat's range, against dense sampling of the timed track; the
/// first threat has no weight (the track's cost ignores it, so the track crosses it).
#[test]
fn threat_exposure_matches_dense_sampling() {
    let m: Mission = serde_json::from_value(json!({
        "target": {"x": 9000.0, "y": 5000.0},
        "uavs": [{"id": "a", "start": {"x": 1000.0, "y": 5030.0}, "speed_mps": {"min": 100.0, "max": 100.0}}],
        "threats": [{"center": {"x": 5000.0, "y": 5200.0}, "radius_m": 1000.0, "weight": 0.0},
                    {"id": "far", "center": {"x": 5000.0, "y": 9000.0}, "radius_m": 500.0}],
        "planner": {"algorithm": "astar"}
    }))
    .unwrap();
    let r = plan(&m);
    let t = &r.tracks[0];
    let ids: Vec<&str> = t.threat_exposure_s.iter().map(|e| e.threat_id.as_str()).collect();
    assert_eq!(ids, ["T1", "far"]);
    for (e, th) in t.threat_exposure_s.iter().zip(&m.threats) {
        let dense = dense_exposure(t, Point2::new(th.center.x, th.center.y), th.radius_m.unwrap());
        assert!((e.exposure_s - dense).abs() < 0.01, "{}: {} vs {dense}", e.threat_id, e.exposure_s);
    }
    assert!(t.threat_exposure_s[0].exposure_s > 10.0);
    assert_eq!(t.threat_exposure_s[1].exposure_s, 0.0);
}

/// Time inside the range, sampled every millisecond of the timed track.
fn dense_exposure(t: &Track, c: Point2, radius: f64) -> f64 {
    let dt = 1e-3;
    let mut inside = 0.0;
    for w in t.points.windows(2) {
        let steps = ((w[1].t_s - w[0].t_s) / dt).ceil() as usize;
        for s in 0..steps {
            let u = (s as f64 + 0.5) / steps as f64;
            let (x, y) = (w[0].x + u * (w[1].x - w[0].x), w[0].y + u * (w[1].y - w[0].y));
            if ((x - c.x).powi(2) + (y - c.y).powi(2)).sqrt() < radius {
                inside += (w[1].t_s - w[0].t_s) / steps as f64;
            }
        }
    }
    inside
}

/// Horizontal and vertical gap between two positions.
fn gap(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The holding mission flown at 25-35 m/s (turn radius 110 m at 25 m/s: laps of 28 s).
fn slow_mission() -> Mission {
    let mut m = mission("allow", threats());
    for u in &mut m.uavs {
        (u.speed_mps.min, u.speed_mps.max) = (25.0, 35.0);
    }
    m
}

/// The holding track of `m`'s first UAV: its orbit ends at the holding point and the
/// position is continuous in time at the orbit's entry and exit; after the hold
/// it flies on along its track from the holding point.
fn assert_orbit_exit_is_continuous(m: &Mission) -> Track {
    let r = plan(m);
    let t = r.tracks[0].clone();
    let h = t.holding.expect("the early UAV holds");
    let f = Flight::of(&t);
    let (start, end) = (h.start_t_s, h.start_t_s + h.hold_s);
    let p = &t.points[h.at_point];
    let exit = f.position(end).unwrap();
    assert!(gap(exit, [p.x, p.y, h.z]) < 1e-6, "leaves the orbit at {exit:?}, entered at ({}, {})", p.x, p.y);
    // No step larger than the distance flown at a few times the top speed in the
    // time step (plus the orbit's altitude above the track's, where it was raised).
    let dt = 1e-3;
    let step_bound = 3.0 * m.uavs[0].speed_mps.max * dt + (h.z - p.z).abs();
    for at in [start, end] {
        let (before, after) = (f.position(at - dt).unwrap(), f.position(at + dt).unwrap());
        assert!(gap(before, after) <= step_bound, "jump of {} m at t = {at}", gap(before, after));
    }
    // Half way through the next segment's flight time it is half way along it.
    let q = &t.points[h.at_point + 1];
    let mid = f.position((end + q.t_s) / 2.0).unwrap();
    let half = [(p.x + q.x) / 2.0, (p.y + q.y) / 2.0, (p.z + q.z) / 2.0];
    assert!(gap(mid, half) < 1e-6, "{mid:?} is not half way to the next point {half:?}");
    t
}

#[test]
fn the_orbit_ends_where_it_began_and_the_track_goes_on_from_there() {
    // At 25-35 m/s the common arrival waits for whole laps at the slowest speed.
    let m = slow_mission();
    let t = assert_orbit_exit_is_continuous(&m);
    let h = t.holding.unwrap();
    assert_hold_is_flyable(&m.constraints, &m.uavs[0].speed_mps, &h);
}

/// A hold is whole laps (at least one) flown at a speed in `range`, on an orbit of
/// radius at least `R` at that speed, and `hold_s` is exactly those laps.
fn assert_hold_is_flyable(c: &ConstraintParams, range: &Interval, h: &HoldingPattern) {
    let v = h.speed_mps;
    assert!(v >= range.min - 1e-9 && v <= range.max + 1e-9, "lap speed {v} outside {range:?}: {h:?}");
    let r = turn_radius_m(v, c.max_bank_deg, c.min_turn_radius_m);
    assert!(h.radius_m >= r - 1e-6, "radius {} < R {r} at {v} m/s", h.radius_m);
    let lap_s = std::f64::consts::TAU * h.radius_m / v;
    assert!(h.laps >= 1, "{h:?}");
    assert!((h.hold_s - f64::from(h.laps) * lap_s).abs() < 1e-6, "{} s is not {} laps of {lap_s} s", h.hold_s, h.laps);
}

/// Loads the ridge fixture (a projected GeoTIFF, 6.6 km).
fn ridge() -> Grid {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/dem/ridge-utm.tif");
    let bytes = std::fs::read(path).unwrap();
    uav_planner::terrain::formats::read_terrain(&bytes, &Default::default()).unwrap().0
}

/// issue 26 item 4: two UAVs on the ridge at the default 100-150 m/s whose windows
/// miss by 0.47 s. The old hold was 1.2 s on a 1,766 m orbit (one lap at 9,498 m/s);
/// a wait that short is taken by a later launch, and any hold is whole laps at a
/// speed in range, the arrival simultaneous and every step reported.
#[test]
fn a_wait_too_short_for_a_lap_on_the_ridge_is_a_later_launch() {
    let m: Mission = serde_json::from_value(json!({
        "target": {"x": 405800.0, "y": 4064100.0},
        "uavs": [{"id": "uav-1", "start": {"x": 404431.0, "y": 4060609.0}},
                 {"id": "uav-2", "start": {"x": 400939.0, "y": 4061111.0}}],
        "planner": {"runs": 2, "seed": 1}
    }))
    .unwrap();
    let r = plan_mission(&ridge(), &m, &PlanOptions::default(), &RunControl::unattended()).unwrap();
    let c = &r.coordination;
    assert_eq!(c.state, CoordinationState::Simultaneous, "{c:#?}");
    let at_target: Vec<f64> = r.tracks.iter().map(|t| t.points.last().unwrap().t_s).collect();
    assert!((at_target[0] - at_target[1]).abs() < 1e-6, "{at_target:?}");
    for (t, u) in r.tracks.iter().zip(&m.uavs) {
        assert!(t.speed_mps >= u.speed_mps.min - 1e-9 && t.speed_mps <= u.speed_mps.max + 1e-9, "{}", t.speed_mps);
        if let Some(h) = &t.holding {
            assert_hold_is_flyable(&m.constraints, &u.speed_mps, h);
        }
    }
    assert!(r.tracks[0].holding.is_none(), "no lap fits a wait under a second: {:?}", r.tracks[0].holding);
    let wait = c.resolution.iter().find(|s| s.action == ResolutionAction::LaunchDelay && s.from_uav_id.is_none());
    let wait = wait.unwrap_or_else(|| panic!("the wait is a reported launch delay: {:?}", c.resolution));
    assert_eq!(wait.uav_id, "uav-1");
    assert!(
        (wait.amount - r.tracks[0].launch_time_s).abs() < 1e-9 && wait.amount > 0.4 && wait.amount < 2.0,
        "{wait:?}"
    );
    assert_eq!(
        r.tracks[0].speed_mps, m.uavs[0].speed_mps.min,
        "it waits on the ground only what its speed cannot take"
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 6, failure_persistence: None, ..ProptestConfig::default() })]

    /// Random two-UAV missions on the hill terrain, at random speed ranges: every
    /// hold is whole laps at a speed in range on an orbit of at least R there, every
    /// cruise speed is in range, and a simultaneous state has one arrival time
    /// (else the state is reported as not simultaneous with a conflict or the
    /// paper's sequential state).
    #[test]
    fn every_hold_is_whole_laps_at_a_speed_in_range(
        near_x in 3000.0..8000.0f64,
        near_y in 1000.0..9000.0f64,
        far_y in 1000.0..9000.0f64,
        v_min in 20.0..120.0f64,
        spread in 0.0..40.0f64,
    ) {
        let mut m = mission("allow", json!([]));
        m.uavs[0].start.x = near_x;
        m.uavs[0].start.y = near_y;
        m.uavs[1].start.y = far_y;
        for u in &mut m.uavs {
            (u.speed_mps.min, u.speed_mps.max) = (v_min, v_min + spread);
        }
        let r = plan(&m);
        for (t, u) in r.tracks.iter().zip(&m.uavs) {
            prop_assert!(t.speed_mps >= u.speed_mps.min - 1e-9 && t.speed_mps <= u.speed_mps.max + 1e-9);
            prop_assert!(t.launch_time_s >= u.launch_time_s);
            if let Some(h) = &t.holding {
                assert_hold_is_flyable(&m.constraints, &u.speed_mps, h);
            }
        }
        let c = &r.coordination;
        if c.state == CoordinationState::Simultaneous {
            let at_target: Vec<f64> = r.tracks.iter().map(|t| t.points.last().unwrap().t_s).collect();
            prop_assert!((at_target[0] - at_target[1]).abs() < 1e-6, "{:?}", at_target);
        } else {
            prop_assert!(!c.conflicts.is_empty() || c.state == CoordinationState::Sequential, "{:?}", c);
        }
    }
}

#[test]
fn the_holding_step_reports_the_final_hold() {
    // Whatever re-timing follows the hold (a launch delay, a layer that moves every
    // arrival later), the holding step and the arrival give the final hold, and the
    // launch delays add up to the final launch.
    for m in [slow_mission(), mission("allow", threats())] {
        let r = plan(&m);
        for step in r.coordination.resolution.iter().filter(|s| s.action == ResolutionAction::Holding) {
            let i = m.uavs.iter().position(|u| u.id == step.uav_id).unwrap();
            let h = r.tracks[i].holding.unwrap();
            assert_eq!(step.amount, h.hold_s, "{step:?}");
            assert_eq!(r.coordination.arrivals[i].hold_s, h.hold_s);
            assert!(step.detail.starts_with(&format!("holds {:.1} s", h.hold_s)), "{}", step.detail);
        }
        assert_launch_delays_are_reported(&m, &r);
    }
}
