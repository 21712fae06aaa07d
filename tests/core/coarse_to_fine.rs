//! Coarse to fine (`planner.coarsening`, docs/large-terrains.md) against the exact
//! `optimal` planner on seeded random terrains: never better than the optimum
//! (it is a grid track), never worse than the bound docs/large-terrains.md states (1.05 x),
//! and the measured gap printed; a terrain whose only passage is narrower than a
//! block falls back to the method at full resolution.

use serde_json::json;
use uav_planner::planning::mission::{Algorithm, Mission};
use uav_planner::planning::result::PlanResult;
use uav_planner::planning::{Grid, Phase, PlanOptions, RunControl, plan_mission};
use uav_planner::terrain::synthetic::{generate, rolling_preset};

/// The bound docs/large-terrains.md states for coarse to fine against `optimal`.
const BOUND: f64 = 1.05;

fn plan(grid: &Grid, mission: &Mission) -> PlanResult {
    plan_mission(grid, mission, &PlanOptions::default(), &RunControl::unattended()).expect("plan")
}

/// A mission corner to corner on a `side`-cell terrain of 30 m cells, with three
/// threats placed from `seed` near the diagonal.
fn mission(side: usize, seed: u64, coarsening: usize) -> Mission {
    let extent = side as f64 * 30.0;
    let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let threats: Vec<_> = (0..3)
        .map(|_| {
            let along = 0.2 + 0.6 * next();
            let across = (next() - 0.5) * 0.3;
            let (x, y) = ((along + across) * extent, (along - across) * extent);
            json!({ "center": { "x": x, "y": y }, "radius_m": extent * (0.06 + 0.06 * next()) })
        })
        .collect();
    serde_json::from_value(json!({
        "target": { "x": extent * 0.95, "y": extent * 0.93 },
        "uavs": [{ "id": "u", "start": { "x": extent * 0.04, "y": extent * 0.06 } }],
        "threats": threats,
        "planner": { "algorithm": "hybrid", "seed": seed, "coarsening": coarsening, "runs": 4, "iterations": 30 },
        "coordination": { "holding": "none" }
    }))
    .expect("mission")
}

#[test]
fn coarse_to_fine_is_never_better_than_optimal_nor_worse_than_the_bound() {
    let mut worst: f64 = 1.0;
    let mut widened = 0;
    for seed in 1..=8u64 {
        let grid = generate(&rolling_preset(400, seed), 1 << 30).expect("terrain");
        let factor = [2, 2, 3, 4][seed as usize % 4];
        let m = mission(400, seed, factor);
        let c2f = plan(&grid, &m);
        let mut exact = m.clone();
        exact.planner.algorithm = Algorithm::Optimal;
        let opt = plan(&grid, &exact);
        let (t, o) = (&c2f.tracks[0], &opt.tracks[0]);
        let report = t.coarse_to_fine.expect("planned coarse to fine");
        assert_eq!(report.factor, factor);
        widened += usize::from(report.widenings > 0);
        let ratio = t.grid_cost.total / o.grid_cost.total;
        assert!(ratio >= 1.0 - 1e-9, "seed {seed}: {} below the optimum {}", t.grid_cost.total, o.grid_cost.total);
        assert!(ratio <= BOUND, "seed {seed}, factor {factor}: {ratio:.4} x optimal ({report:?})");
        worst = worst.max(ratio);
        assert!(t.constraints.ok, "seed {seed}: {:?}", t.constraints.violations);
    }
    println!("coarse to fine, 8 seeded 400 x 400 terrains: worst {worst:.5} x optimal, {widened} widened");
    assert!(widened > 0, "no case widened its corridor: the widening is untested");
}

#[test]
fn the_factor_one_is_the_method_and_the_default_is_full_resolution_on_small_grids() {
    let grid = generate(&rolling_preset(120, 3), 1 << 30).expect("terrain");
    let one = plan(&grid, &mission(120, 3, 1));
    let mut unset = mission(120, 3, 1);
    unset.planner.coarsening = None;
    let default = plan(&grid, &unset);
    assert_eq!(one.tracks[0].coarse_to_fine, None);
    assert_eq!(serde_json::to_string(&one).unwrap(), serde_json::to_string(&default).unwrap());
    let coarse = plan(&grid, &mission(120, 3, 3));
    assert!(coarse.tracks[0].coarse_to_fine.is_some());
    assert_ne!(serde_json::to_string(&one).unwrap(), serde_json::to_string(&coarse).unwrap());
}

/// A wall of no-fly zones across the terrain with one gap narrower than a block:
/// every coarse block on the wall is impassable, the coarse grid has no track,
/// and the method plans at full resolution through the gap.
#[test]
fn a_passage_narrower_than_a_block_falls_back_to_full_resolution() {
    let grid = generate(&rolling_preset(120, 4), 1 << 30).expect("terrain");
    let mut m = mission(120, 4, 8);
    m.threats.clear();
    // Discs of 40 m every 60 m along x = 1800 m (wall), leaving out one at y = 1815.
    let zones: Vec<_> = (0..60)
        .map(|k| 15.0 + 60.0 * k as f64)
        .filter(|y| (y - 1815.0).abs() > 1.0)
        .map(|y| json!({ "center": { "x": 1800.0, "y": y }, "radius_m": 44.0 }))
        .collect();
    m.no_fly_zones = serde_json::from_value(json!(zones)).expect("zones");
    // ABC runs on the coarse grid, then again at full resolution: the planning phase
    // still reports within its band (0.05 to 0.9; coordinating comes after).
    let reports = std::sync::Mutex::new(Vec::new());
    let record = |p: uav_planner::planning::Progress| reports.lock().unwrap().push(p);
    let never = std::sync::atomic::AtomicBool::new(false);
    let r = plan_mission(&grid, &m, &PlanOptions::default(), &RunControl::new(&never, &record)).expect("plan");
    let reports = reports.into_inner().unwrap();
    let planning: Vec<f64> = reports.iter().filter(|p| p.phase == Phase::Planning).map(|p| p.fraction).collect();
    assert!(planning.len() > 8 && planning.iter().all(|f| (0.05..=0.9).contains(f)), "{planning:?}");
    let t = &r.tracks[0];
    assert_eq!(t.coarse_to_fine, None, "the coarse grid is walled off: full resolution");
    let crossing =
        t.points.windows(2).find(|w| (w[0].x - 1800.0) * (w[1].x - 1800.0) <= 0.0).expect("crosses the wall");
    assert!((crossing[0].y - 1815.0).abs() < 60.0, "through the gap: {crossing:?}");
}
