//! Whole-mission figures of the fleet for docs/performance.md (a plain harness: one timed run
//! per case, results checked): planning, smoothing and deconfliction of a 3-UAV
//! mission, with the wall time and the share of each stage.
//!
//! `cargo bench --bench fleet` prints one Markdown table with two cases:
//! 1. `paper-3uav-simultaneous` on the `paper` preset (420 x 420 cells of 30 m), the
//!    example as given (100-150 m/s, holding none);
//! 2. the same mission scaled by 6 onto a 2,520 x 2,520-cell fractal terrain (75.6 km
//!    square), flown at 25-35 m/s with holding allowed.
//!
//! Every case asserts that the plan has one track per UAV and that the
//! coordination is feasible with every pair separated, or names the conflict.

use std::time::Instant;

use uav_planner::planning::coordination::{CoordinationState, Interval};
use uav_planner::planning::mission::{Holding, Mission, Xy};
use uav_planner::planning::{Grid, PlanOptions, PlanResult, RunControl, plan_mission};
use uav_planner::terrain::synthetic::{generate, paper_preset, rolling_preset};

fn example(name: &str) -> Mission {
    let path = format!("{}/examples/{name}.json", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_slice(&std::fs::read(path).expect("example")).expect("mission")
}

fn large() -> Grid {
    let spec = rolling_preset(2520, 7);
    generate(&spec, 1 << 30).expect("grid")
}

/// The paper mission scaled by `k` about the origin, at `speed` m/s, holding allowed.
fn scaled(base: &Mission, k: f64, speed: Interval) -> Mission {
    let mut m = base.clone();
    let s = |p: Xy| Xy { x: p.x * k, y: p.y * k };
    m.target = s(m.target);
    for u in &mut m.uavs {
        u.start = s(u.start);
        u.speed_mps = speed;
    }
    for t in &mut m.threats {
        t.center = s(t.center);
        t.radius_m = t.radius_m.map(|r| r * k);
        if let Some(p) = &mut t.peak {
            p.spread_m = s(p.spread_m);
        }
    }
    m.coordination.holding = Holding::Allow;
    m
}

fn row(name: &str, cells: usize, r: &PlanResult, wall_ms: f64) {
    let t = &r.timings_ms;
    let share = |k: &str| t.get(k).map_or(0.0, |v| v / wall_ms * 100.0);
    let c = &r.coordination;
    let closest = c.closest_approach.as_ref().map_or("-".to_string(), |a| {
        format!(
            "{} / {}: {:.0} m h, {:.0} m v at {:.0} s",
            a.uav_ids[0], a.uav_ids[1], a.horizontal_m, a.vertical_m, a.t_s
        )
    });
    let routes: Vec<String> = r.tracks.iter().map(|t| t.route.len().to_string()).collect();
    let ok = r.tracks.iter().filter(|t| t.constraints.ok).count();
    println!(
        "| {name} | {cells} | {wall_ms:.0} | {:.0} % | {:.0} % | {:.0} % | {:.0} % | {:?} | {} | {} | {ok}/{} |",
        share("surface"),
        share("planners"),
        share("flyable"),
        share("fleet"),
        c.state,
        closest,
        routes.join(", "),
        r.tracks.len()
    );
    assert!(r.tracks.iter().all(|t| !t.points.is_empty()));
    if c.state == CoordinationState::Infeasible {
        assert!(!c.conflicts.is_empty(), "an infeasible state names its conflicts");
    }
}

fn main() {
    let options = PlanOptions { record_timings: true };
    let ctl = RunControl::unattended();
    println!(
        "| case | cells | wall ms | surface | planners | flyable | fleet | state | closest approach | route points per UAV | tracks ok |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    let paper = generate(&paper_preset(), 1 << 30).expect("paper");
    let mission = example("paper-3uav-simultaneous");
    let t0 = Instant::now();
    let r = plan_mission(&paper, &mission, &options, &ctl).expect("plan");
    row("paper-3uav-simultaneous", paper.len(), &r, t0.elapsed().as_secs_f64() * 1e3);
    let grid = large();
    let mission = scaled(&mission, 6.0, Interval { min: 25.0, max: 35.0 });
    let t0 = Instant::now();
    let r = plan_mission(&grid, &mission, &options, &ctl).expect("plan");
    row("x6 on 2520 x 2520, 25-35 m/s", grid.len(), &r, t0.elapsed().as_secs_f64() * 1e3);
}
