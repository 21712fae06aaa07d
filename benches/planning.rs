//! Criterion benchmarks of the planning core on the `paper` preset (420 x 420 cells
//! of 30 m) with the method's settings. Every timed body checks its result.
//!
//! `cargo bench --bench planning`

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use uav_planner::planning::abc::{AbcParams, run_abc};
use uav_planner::planning::coordination::CoordinationState;
use uav_planner::planning::hybrid::{StraightTrackObjective, WaypointFrame};
use uav_planner::planning::mission::Mission;
use uav_planner::planning::search::optimal::optimal_search;
use uav_planner::planning::{Grid, PlanOptions, RunControl, build_space, plan_mission};
use uav_planner::terrain::synthetic::{generate, paper_preset};

fn example(name: &str) -> Mission {
    let path = format!("{}/examples/{name}.json", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_slice(&std::fs::read(path).expect("example")).expect("mission")
}

fn paper() -> Grid {
    generate(&paper_preset(), 1 << 30).expect("paper preset")
}

fn bench_paper(c: &mut Criterion) {
    let grid = paper();
    let mission = example("paper-mission");
    let space = build_space(&grid, &mission).expect("space");
    let g = &space.surface.fused;
    let start = mission.uavs[0].start.point();
    let goal = mission.target.point();
    let frame = WaypointFrame::new(start, goal, 5, g.cell_center(0, 0), g.cell_center(g.cols() - 1, g.rows() - 1));
    let objective = StraightTrackObjective { space: &space, frame: &frame };
    let params = AbcParams { food_sources: 25, iterations: 60, limit: 125 };
    let ctl = RunControl::unattended();
    let straight = uav_planner::planning::PlanningSpace::track_cost(&space, &[start, goal]).total;

    let mut group = c.benchmark_group("paper");
    group.sample_size(20);
    group.bench_function("abc_one_run_pop50_it60_wp5", |b| {
        let mut seed = 0;
        b.iter(|| {
            seed += 1;
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let run = run_abc(&frame.bounds, &objective, &params, &mut rng, &ctl, |_| {}).expect("run");
            assert!(run.cost < straight, "ABC must beat the straight line");
            black_box(run)
        })
    });
    let (sc, sr) = g.cell_of(start);
    let (gc, gr) = g.cell_of(goal);
    group.bench_function("optimal_search_one_uav", |b| {
        b.iter(|| {
            // A fresh space each time would time the edge cache fill too; the plan
            // builds one per mission, so fill it once and time the search.
            let cells = optimal_search(&space, g.index(sc, sr), g.index(gc, gr), &ctl).expect("run").expect("path");
            assert!(cells.len() > 400);
            black_box(cells)
        })
    });
    group.bench_function("surface_and_space_build", |b| {
        b.iter(|| black_box(build_space(&grid, &mission).expect("space")))
    });
    group.bench_function("hybrid_one_uav_whole_plan", |b| {
        b.iter(|| {
            let r = plan_mission(&grid, &mission, &PlanOptions::default(), &ctl).expect("plan");
            assert!(r.tracks[0].constraints.min_clearance_m >= 50.0 - 1e-6);
            black_box(r)
        })
    });
    let mut optimal = mission.clone();
    optimal.planner.algorithm = uav_planner::planning::Algorithm::Optimal;
    group.bench_function("optimal_one_uav_whole_plan", |b| {
        b.iter(|| black_box(plan_mission(&grid, &optimal, &PlanOptions::default(), &ctl).expect("plan")))
    });
    let three = example("paper-3uav-sequential");
    group.bench_function("hybrid_three_uav_mission", |b| {
        b.iter(|| {
            let r = plan_mission(&grid, &three, &PlanOptions::default(), &ctl).expect("plan");
            assert_eq!(r.coordination.state, CoordinationState::Sequential);
            black_box(r)
        })
    });
    group.finish();
}

criterion_group!(benches, bench_paper);
criterion_main!(benches);
