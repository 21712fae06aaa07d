//! Smoothed-track `J` against the grid optimum: the paper mission (one UAV, paper
//! terrain) at 25-35 m/s with the hybrid planner over seeds 1-10, beside the
//! `optimal` planner's grid `J`. Prints a Markdown table (docs/performance.md).
//!
//! `cargo bench --bench flyable` (or `--profile dev` for a quicker build)

use std::time::Instant;

use uav_planner::planning::mission::{Algorithm, Mission};
use uav_planner::planning::result::Track;
use uav_planner::planning::{PlanOptions, RunControl, plan_mission};
use uav_planner::terrain::synthetic::{generate, paper_preset};

fn mission(algorithm: Algorithm, seed: u64) -> Mission {
    let path = format!("{}/examples/paper-mission.json", env!("CARGO_MANIFEST_DIR"));
    let mut m: Mission = serde_json::from_slice(&std::fs::read(path).expect("example")).expect("mission");
    m.planner.algorithm = algorithm;
    m.planner.seed = seed;
    for u in &mut m.uavs {
        u.speed_mps.min = 25.0;
        u.speed_mps.max = 35.0;
    }
    m
}

/// The checks every benchmarked track must pass: from start to target, few route
/// points, and a report that is ok or names what breaks.
fn assert_sane(t: &Track) {
    assert!(t.cost.total.is_finite() && t.cost.total > 0.0, "flown J {}", t.cost.total);
    let horizontal: f64 = t.points.windows(2).map(|w| (w[1].x - w[0].x).hypot(w[1].y - w[0].y)).sum();
    assert!(t.route.len() as f64 <= horizontal / (2.0 * t.turn_radius_m) + 2.0, "{} route points", t.route.len());
    assert_eq!(t.constraints.ok, t.constraints.violations.is_empty());
    if !t.constraints.ok {
        eprintln!("{}: violations {:?}", t.uav_id, t.constraints.violations);
    }
}

fn main() {
    let grid = generate(&paper_preset(), 1 << 30).expect("paper preset");
    let options = PlanOptions { record_timings: true };
    let ctl = RunControl::unattended();
    let optimal = plan_mission(&grid, &mission(Algorithm::Optimal, 1), &options, &ctl).expect("optimal");
    let optimal_j = optimal.tracks[0].grid_cost.total;
    assert_sane(&optimal.tracks[0]);
    println!("| seed | grid J (hybrid) | flown J | optimal grid J | flown/optimal | smoothing ms |");
    println!("|---:|---:|---:|---:|---:|---:|");
    let t0 = Instant::now();
    for seed in 1..=10 {
        let r = plan_mission(&grid, &mission(Algorithm::Hybrid, seed), &options, &ctl).expect("hybrid");
        let t = &r.tracks[0];
        assert_sane(t);
        assert!(t.grid_cost.total >= optimal_j * (1.0 - 1e-9), "the grid optimum is a lower bound on grid tracks");
        println!(
            "| {seed} | {:.1} | {:.1} | {optimal_j:.1} | {:.4} | {:.1} |",
            t.grid_cost.total,
            t.cost.total,
            t.cost.total / optimal_j,
            t.timings_ms.get("flyable").copied().unwrap_or(f64::NAN)
        );
    }
    println!("\n(optimal flown J {:.1}; {:.1} s in all)", optimal.tracks[0].cost.total, t0.elapsed().as_secs_f64());
}
