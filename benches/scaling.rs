//! Quality and scaling figures for docs/performance.md (a plain harness: one timed run per
//! case, results checked).
//!
//! `cargo bench --bench scaling` prints two Markdown tables:
//! 1. quality on the `paper` preset over seeds 1-10 (median `J` of the planner's grid
//!    track, `grid_cost`, per planner), and
//!    asserts the method's claim (hybrid below astar in threat and total cost) and
//!    that no planner beats `optimal`;
//! 2. wall time of a whole hybrid mission on a 2000 x 2000 synthetic grid for 1 to
//!    16 UAVs (`UAV_SCALING_MAX` caps the count, default 16).

use std::time::Instant;

use uav_planner::planning::mission::{Algorithm, Mission, UavSpec, Xy};
use uav_planner::planning::{PlanOptions, RunControl, plan_mission};
use uav_planner::terrain::synthetic::{generate, paper_preset, rolling_preset};

fn example(name: &str) -> Mission {
    let path = format!("{}/examples/{name}.json", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_slice(&std::fs::read(path).expect("example")).expect("mission")
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { (v[n / 2 - 1] + v[n / 2]) / 2.0 }
}

fn quality() {
    let grid = generate(&paper_preset(), 1 << 30).expect("paper");
    let base = example("paper-mission");
    let mut rows: Vec<(Algorithm, Vec<[f64; 3]>, f64)> = Vec::new();
    for algorithm in [Algorithm::Astar, Algorithm::Hybrid, Algorithm::Optimal] {
        let (mut costs, mut ms) = (Vec::new(), Vec::new());
        for seed in 1..=10 {
            let mut m = base.clone();
            m.planner.algorithm = algorithm;
            m.planner.seed = seed;
            let t0 = Instant::now();
            let r = plan_mission(&grid, &m, &PlanOptions::default(), &RunControl::unattended()).expect("plan");
            ms.push(t0.elapsed().as_secs_f64() * 1e3);
            let c = r.tracks[0].grid_cost;
            costs.push([c.fuel + c.height / 2.0, c.threat, c.total]);
        }
        rows.push((algorithm, costs, median(ms)));
    }
    println!(
        "| planner | fuel + height/2 (median) | threat (median) | total J (median) | vs optimal | wall ms (median) |"
    );
    println!("|---|---|---|---|---|---|");
    let med = |costs: &[[f64; 3]], k: usize| median(costs.iter().map(|c| c[k]).collect());
    let optimal_total = med(&rows[2].1, 2);
    for (a, costs, ms) in &rows {
        let total = med(costs, 2);
        println!(
            "| {} | {:.0} | {:.0} | {:.0} | {:+.2} % | {:.1} |",
            a.name(),
            med(costs, 0),
            med(costs, 1),
            total,
            (total / optimal_total - 1.0) * 100.0,
            ms
        );
    }
    let (astar, hybrid) = (&rows[0].1, &rows[1].1);
    assert!(med(hybrid, 1) < med(astar, 1) && med(hybrid, 2) < med(astar, 2), "hybrid must beat astar");
    for (a, costs, _) in &rows {
        for c in costs {
            assert!(c[2] >= optimal_total * (1.0 - 1e-9), "{} beat optimal", a.name());
        }
    }
    println!();
}

fn scaling() {
    let max: usize = std::env::var("UAV_SCALING_MAX").ok().and_then(|v| v.parse().ok()).unwrap_or(16);
    let spec = rolling_preset(2000, 7);
    let t0 = Instant::now();
    let grid = generate(&spec, 1 << 30).expect("grid");
    println!("2000 x 2000 grid generated in {:.0} ms", t0.elapsed().as_secs_f64() * 1e3);
    let mut base = example("paper-mission");
    // Scale the paper's threats and target to the 60 km square.
    for t in &mut base.threats {
        t.center = Xy { x: t.center.x * 4.76, y: t.center.y * 4.76 };
        if let Some(p) = &mut t.peak {
            p.spread_m = Xy { x: p.spread_m.x * 4.76, y: p.spread_m.y * 4.76 };
        }
    }
    base.target = Xy { x: 57000.0, y: 52800.0 };
    println!("| UAVs | wall ms (whole hybrid mission) | ms per UAV | coordination |");
    println!("|---|---|---|---|");
    let mut n = 1;
    while n <= max {
        let mut m = base.clone();
        m.uavs = (0..n)
            .map(|i| UavSpec {
                id: format!("uav-{i}"),
                start: Xy { x: 1500.0 + 3000.0 * i as f64, y: 1500.0 + 1000.0 * (i % 4) as f64 },
                speed_mps: base.uavs[0].speed_mps,
                launch_time_s: 0.0,
                end: Default::default(),
                start_heading_deg: None,
            })
            .collect();
        let t0 = Instant::now();
        let r = plan_mission(&grid, &m, &PlanOptions::default(), &RunControl::unattended()).expect("plan");
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        assert_eq!(r.tracks.len(), n);
        assert!(r.tracks.iter().all(|t| t.constraints.min_clearance_m >= 50.0 - 1e-6));
        println!("| {n} | {ms:.0} | {:.0} | {:?} |", ms / n as f64, r.coordination.state);
        n *= 2;
    }
}

fn main() {
    // `cargo bench` passes `--bench`; `cargo test --benches` passes nothing and
    // must stay quick, so only run the figures when benchmarking.
    if !std::env::args().any(|a| a == "--bench") {
        return;
    }
    quality();
    scaling();
}
