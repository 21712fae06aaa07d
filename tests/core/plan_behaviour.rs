//! End-to-end behaviour of `plan_mission`: the examples come out as their names say,
//! results are byte-identical across runs and thread counts, cancellation and
//! progress work, and bad missions fail with the field named.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

use uav_planner::planning::coordination::CoordinationState;
use uav_planner::planning::mission::Mission;
use uav_planner::planning::{Grid, PlanError, PlanOptions, Progress, RunControl, plan_mission};
use uav_planner::terrain::synthetic::{generate, paper_preset};

fn example(name: &str) -> Mission {
    let path = format!("{}/examples/{name}.json", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

fn paper() -> Grid {
    generate(&paper_preset(), 1 << 30).unwrap()
}

fn plan_json(grid: &Grid, mission: &Mission, threads: usize) -> String {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    let r = pool.install(|| plan_mission(grid, mission, &PlanOptions::default(), &RunControl::unattended())).unwrap();
    serde_json::to_string(&r).unwrap()
}

#[test]
fn same_seed_same_bytes_whatever_the_thread_count() {
    let grid = paper();
    let mission = example("paper-3uav-sequential");
    let one = plan_json(&grid, &mission, 1);
    assert_eq!(one, plan_json(&grid, &mission, 2));
    assert_eq!(one, plan_json(&grid, &mission, 3));
    let mut other = mission.clone();
    other.planner.seed += 1;
    assert_ne!(one, plan_json(&grid, &other, 2), "the seed must matter");
}

#[test]
fn examples_coordinate_as_their_names_say() {
    let grid = paper();
    for (name, state) in [
        ("paper-3uav-simultaneous", CoordinationState::Simultaneous),
        ("paper-3uav-sequential", CoordinationState::Sequential),
    ] {
        let m = example(name);
        let r = plan_mission(&grid, &m, &PlanOptions::default(), &RunControl::unattended()).unwrap();
        assert_eq!(r.tracks.len(), 3, "{name}");
        assert_eq!(r.coordination.state, state, "{name}");
        for (t, u) in r.tracks.iter().zip(&m.uavs) {
            let first = t.points.first().unwrap();
            let last = t.points.last().unwrap();
            assert_eq!((first.x, first.y), (u.start.x, u.start.y));
            assert_eq!((last.x, last.y), (m.target.x, m.target.y));
            assert!(t.constraints.min_clearance_m >= m.constraints.clearance_m - 1e-6, "{name}: clearance");
            assert_eq!(t.convergence.len(), m.planner.iterations);
            assert!(t.convergence.windows(2).all(|w| w[1] <= w[0]));
        }
    }
}

#[test]
fn single_uav_paper_mission_beats_astar_on_threat_and_total() {
    let grid = paper();
    let mut m = example("paper-mission");
    let hybrid = plan_mission(&grid, &m, &PlanOptions::default(), &RunControl::unattended()).unwrap();
    m.planner.algorithm = uav_planner::planning::Algorithm::Astar;
    let astar = plan_mission(&grid, &m, &PlanOptions::default(), &RunControl::unattended()).unwrap();
    // The method's claim is about its grid tracks (the flown ones of both get the
    // lattice search on the full cost).
    let (h, a) = (hybrid.tracks[0].grid_cost, astar.tracks[0].grid_cost);
    assert!(h.threat < a.threat && h.total < a.total, "hybrid {h:?} vs astar {a:?}");
}

#[test]
fn a_set_cancel_flag_stops_the_plan_and_progress_is_reported() {
    let grid = paper();
    let m = example("paper-mission");
    let cancel = AtomicBool::new(false);
    let seen: Mutex<Vec<Progress>> = Mutex::new(Vec::new());
    let progress = |p: Progress| {
        let mut s = seen.lock().unwrap();
        s.push(p);
        if s.len() == 20 {
            cancel.store(true, Ordering::Relaxed);
        }
    };
    let ctl = RunControl::new(&cancel, &progress);
    assert_eq!(plan_mission(&grid, &m, &PlanOptions::default(), &ctl), Err(PlanError::Canceled));
    // ABC polls once per iteration: at most one iteration per run in flight after the flag.
    let n = seen.lock().unwrap().len();
    assert!((20..20 + 2 * rayon::current_num_threads() + 2).contains(&n), "{n} reports");

    let reports: Mutex<Vec<Progress>> = Mutex::new(Vec::new());
    let record = |p: Progress| reports.lock().unwrap().push(p);
    let never = AtomicBool::new(false);
    plan_mission(&grid, &m, &PlanOptions::default(), &RunControl::new(&never, &record)).unwrap();
    let r = reports.lock().unwrap();
    assert_eq!(r.last().unwrap().fraction, 1.0);
    assert!(r.len() > m.planner.runs * m.planner.iterations, "one report per ABC iteration");
}

fn expect_field(grid: &Grid, m: &Mission, field: &str) {
    match plan_mission(grid, m, &PlanOptions::default(), &RunControl::unattended()) {
        Err(PlanError::Invalid(e)) | Err(PlanError::OffTerrain(e)) | Err(PlanError::Unreachable(e)) => {
            assert_eq!(e.field, field, "{e}")
        }
        other => panic!("expected an error on {field}, got {other:?}"),
    }
}

#[test]
fn bad_missions_name_the_field() {
    let grid = paper();
    let base = example("paper-mission");
    let mut m = base.clone();
    m.uavs[0].start.x = -5.0;
    expect_field(&grid, &m, "uavs[0].start");
    let mut m = base.clone();
    m.cost.threat_weight = 1.5;
    expect_field(&grid, &m, "cost.threat_weight");
    let mut m = base.clone();
    m.uavs[0].speed_mps.min = 200.0;
    expect_field(&grid, &m, "uavs[0].speed_mps.min");
    let mut m = base.clone();
    m.planner.population = 2;
    expect_field(&grid, &m, "planner.population");
    // A no-fly zone on the start; a ring of no-fly zones around the target.
    let zone = |x: f64, y: f64, r: f64| {
        uav_planner::planning::mission::NoFlyZone::circle(uav_planner::planning::mission::Xy { x, y }, r)
    };
    let mut m = base.clone();
    m.no_fly_zones.push(zone(300.0, 378.0, 100.0));
    expect_field(&grid, &m, "uavs[0].start");
    let mut m = base.clone();
    m.planner.algorithm = uav_planner::planning::Algorithm::Optimal;
    m.no_fly_zones = (0..72)
        .map(|k| {
            let a = (k as f64 * 5.0).to_radians();
            zone(12000.0 + 500.0 * a.cos(), 11100.0 + 500.0 * a.sin(), 60.0)
        })
        .collect();
    expect_field(&grid, &m, "target");
    let err = serde_json::from_str::<Mission>(r#"{"target":{"x":1,"y":2},"uavs":[],"colour":"red"}"#).unwrap_err();
    assert!(err.to_string().contains("unknown field `colour`"), "{err}");
}

#[test]
fn the_first_failing_uav_in_mission_order_is_the_one_reported() {
    let grid = paper();
    let mut m = example("paper-3uav-sequential");
    m.planner.algorithm = uav_planner::planning::Algorithm::Optimal;
    // A ring of no-fly zones around the target: every UAV fails.
    m.no_fly_zones = (0..72)
        .map(|k| {
            let a = (k as f64 * 5.0).to_radians();
            uav_planner::planning::mission::NoFlyZone::circle(
                uav_planner::planning::mission::Xy { x: 12000.0 + 500.0 * a.cos(), y: 11100.0 + 500.0 * a.sin() },
                60.0,
            )
        })
        .collect();
    for threads in [1, 2, 3] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let err = pool.install(|| plan_mission(&grid, &m, &PlanOptions::default(), &RunControl::unattended()));
        match err {
            Err(PlanError::Unreachable(e)) => assert!(e.reason.contains("uavs[0]"), "{threads} threads: {e}"),
            other => panic!("expected unreachable, got {other:?}"),
        }
    }
}

mod endpoint_checks {
    use proptest::prelude::*;
    use uav_planner::planning::build_space;
    use uav_planner::planning::endpoints::{check_endpoints, endpoints};
    use uav_planner::planning::mission::{Mission, NoFlyZone, Xy};
    use uav_planner::planning::{Grid, Point2};

    /// A random terrain with no-data cells, a mountain, no-fly zones and a ceiling.
    fn case() -> impl Strategy<Value = (Grid, Mission)> {
        let heights = proptest::collection::vec(prop_oneof![9 => 0.0..300.0f64, 1 => Just(f64::NAN)], 12 * 10);
        let zones = proptest::collection::vec((0.0..360.0f64, 0.0..300.0f64, 5.0..60.0f64), 0..4);
        let points = proptest::collection::vec((0.0..360.0f64, 0.0..300.0f64), 2..6);
        (heights, zones, points, proptest::option::of(150.0..400.0f64), 0.0..80.0f64).prop_filter_map(
            "not all no-data",
            |(heights, zones, points, ceiling, clearance)| {
                let grid = Grid::new(12, 10, 30.0, 30.0, Point2::new(0.0, 0.0), heights).ok()?;
                let uavs: Vec<serde_json::Value> = points[1..]
                    .iter()
                    .enumerate()
                    .map(|(i, (x, y))| serde_json::json!({"id": format!("u{i}"), "start": {"x": x, "y": y}}))
                    .collect();
                let mission = serde_json::json!({
                    "target": {"x": points[0].0, "y": points[0].1}, "uavs": uavs,
                    "threats": [{"center": {"x": 180.0, "y": 150.0}, "peak": {"height_m": 250.0, "spread_m": {"x": 60.0, "y": 80.0}}}],
                    "constraints": {"clearance_m": clearance, "max_altitude_m": ceiling},
                });
                let mut m: Mission = serde_json::from_value(mission).ok()?;
                m.no_fly_zones =
                    zones.iter().map(|(x, y, r)| NoFlyZone::circle(Xy { x: *x, y: *y }, *r)).collect();
                Some((grid, m))
            },
        )
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]

        /// Sound: a point refused before planning is impassable on the built surface.
        /// Complete for what needs no surface: every no-data or no-fly endpoint is refused.
        #[test]
        fn the_pre_check_refuses_only_impassable_points((grid, m) in case()) {
            let space = build_space(&grid, &m).unwrap();
            let points: Vec<(String, Xy)> = endpoints(&m).collect();
            match check_endpoints(&grid, &m) {
                Err(e) => {
                    let (field, p) = points.iter().find(|(f, _)| *f == e.field).expect("a known field");
                    prop_assert!(!space.surface.passable_at(p.point()), "{field}: {e} but the surface is passable there");
                }
                Ok(()) => {
                    for (field, p) in &points {
                        let (c, r) = grid.cell_of(p.point());
                        let centre = grid.cell_center(c, r);
                        prop_assert!(!grid.heights()[grid.index(c, r)].is_nan(), "{field} on no-data accepted");
                        prop_assert!(!m.no_fly_zones.iter().any(|z| z.covers(centre)), "{field} in a no-fly zone accepted");
                    }
                }
            }
        }
    }
}

#[test]
fn absurd_cells_past_the_upload_bounds_fail_with_an_error_not_a_panic() {
    // Grid::new alone does not bound the cell size (uploads do): 1e300 m cells used to
    // make the hybrid's waypoint bounds unsampleable and panic inside ABC. Points on
    // such a grid are now outside their documented range (the mission is refused
    // naming the first one); ABC's own guard is tested in `abc.rs`.
    let cell = 1e300;
    let grid = Grid::new(3, 3, cell, cell, uav_planner::planning::Point2::new(0.0, 0.0), vec![1.0; 9]).unwrap();
    let mission: Mission = serde_json::from_value(serde_json::json!({
        "target": {"x": 2.5 * cell, "y": 2.5 * cell},
        "uavs": [{"id": "a", "start": {"x": 0.5 * cell, "y": 0.5 * cell}}],
        "planner": {"population": 4, "iterations": 2, "waypoints": 2, "runs": 1}
    }))
    .unwrap();
    match plan_mission(&grid, &mission, &PlanOptions::default(), &RunControl::unattended()) {
        Err(PlanError::Invalid(f)) => assert_eq!(f.field, "target.x", "{f}"),
        other => panic!("expected an invalid target.x, got {other:?}"),
    }
}
