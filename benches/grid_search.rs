//! The `optimal` grid search against the `pathfinding` crate's A* on the same
//! graph, in one run: the paper preset (420 x 420 cells) and the paper mission,
//! the same successors ([`Surface::step`]), the same edge costs
//! ([`PlanningSpace::edge_cost`], the edge cache warmed first) and the same
//! heuristic. The two are timed alternately and the medians printed with their
//! ratio; the run fails when the two optimal costs differ.
//!
//! `cargo bench --bench grid_search` (`-- ROUNDS`, default 21). The ratio is
//! printed for the wall and for the thread's CPU time (on a shared machine the
//! wall includes waiting for a core).

use std::cmp::Ordering;
use std::ops::Add;
use std::time::Instant;

use pathfinding::directed::astar::astar;
use pathfinding::num_traits::Zero;
use uav_planner::planning::mission::Mission;
use uav_planner::planning::search::lattice_distance;
use uav_planner::planning::search::optimal::optimal_search;
use uav_planner::planning::space::surface::MOVES;
use uav_planner::planning::{PlanningSpace, RunControl, build_space};
use uav_planner::terrain::synthetic::{generate, paper_preset};

/// `f64` with the total order `pathfinding` needs of a cost (all costs here are
/// finite and non-negative, where `total_cmp` is the numeric order).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Cost(f64);

impl Eq for Cost {}
impl PartialOrd for Cost {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Cost {
    fn cmp(&self, other: &Self) -> Ordering {
        self.0.total_cmp(&other.0)
    }
}
impl Add for Cost {
    type Output = Cost;
    fn add(self, other: Cost) -> Cost {
        Cost(self.0 + other.0)
    }
}
impl Zero for Cost {
    fn zero() -> Cost {
        Cost(0.0)
    }
    fn is_zero(&self) -> bool {
        self.0 == 0.0
    }
}

/// How the successors are handed to `pathfinding`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Successors {
    /// A lazy iterator (no allocation).
    Iterator,
    /// A `Vec` per expansion, as the crate's examples do.
    Vec,
}

/// `pathfinding`'s A* over the space's lattice: the optimal cells and cost.
fn pathfinding_search(space: &PlanningSpace, from: usize, to: usize, how: Successors) -> (Vec<usize>, f64) {
    let (surface, goal) = (&space.surface, space.surface.center(to));
    let k = 1.0 - space.beta;
    let edges =
        move |i: usize| (0..8).filter_map(move |d| surface.step(i, d).map(|j| (j, Cost(space.edge_cost(i, d, j)))));
    let heuristic = |&i: &usize| Cost(k * lattice_distance(surface, surface.center(i), goal));
    let found = match how {
        Successors::Iterator => astar(&from, |&i| edges(i), heuristic, |&i| i == to),
        Successors::Vec => astar(&from, |&i| edges(i).collect::<Vec<_>>(), heuristic, |&i| i == to),
    };
    let (cells, cost) = found.expect("pathfinding finds a path");
    (cells, cost.0)
}

/// The cost of a cell path, its edges added in order (as both searches add them).
fn path_cost(space: &PlanningSpace, cells: &[usize]) -> f64 {
    let cols = space.surface.cols() as isize;
    cells.windows(2).fold(0.0, |sum, w| {
        let step = w[1] as isize - w[0] as isize;
        let d = MOVES.iter().position(|&(dc, dr)| dr * cols + dc == step).expect("a lattice move");
        sum + space.edge_cost(w[0], d, w[1])
    })
}

/// This thread's CPU time, ms: unlike the wall time, it leaves out the time the
/// thread waited for a core (the machine is shared).
fn thread_cpu_ms() -> f64 {
    let mut t = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `t` is a valid timespec to write.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    assert_eq!(rc, 0, "clock_gettime");
    t.tv_sec as f64 * 1e3 + t.tv_nsec as f64 / 1e6
}

/// Wall and CPU ms of `f`.
fn timed(f: impl FnOnce()) -> (f64, f64) {
    let (t, cpu) = (Instant::now(), thread_cpu_ms());
    f();
    (t.elapsed().as_secs_f64() * 1e3, thread_cpu_ms() - cpu)
}

fn median(ms: &mut [f64]) -> f64 {
    ms.sort_by(f64::total_cmp);
    ms[ms.len() / 2]
}

fn main() {
    let rounds: usize = std::env::args().skip(1).find_map(|a| a.parse().ok()).unwrap_or(21);
    let grid = generate(&paper_preset(), 1 << 30).expect("paper preset");
    let path = format!("{}/examples/paper-mission.json", env!("CARGO_MANIFEST_DIR"));
    let mission: Mission = serde_json::from_slice(&std::fs::read(path).expect("example")).expect("mission");
    let space = build_space(&grid, &mission).expect("space");
    let g = &space.surface.fused;
    let (sc, sr) = g.cell_of(mission.uavs[0].start.point());
    let (gc, gr) = g.cell_of(mission.target.point());
    let (from, to) = (g.index(sc, sr), g.index(gc, gr));
    let ctl = RunControl::unattended();
    let ours = || optimal_search(&space, from, to, &ctl).expect("not canceled").expect("a path");

    // Warm the edge cache (both searches then read it) and check the costs.
    let our_cells = ours();
    let (their_cells, their_cost) = pathfinding_search(&space, from, to, Successors::Iterator);
    let (our_cost, their_path_cost) = (path_cost(&space, &our_cells), path_cost(&space, &their_cells));
    let relative = |a: f64, b: f64| (a - b).abs() / a.abs().max(b.abs());
    println!(
        "cost: ours {our_cost:.6} ({} cells), pathfinding {their_cost:.6} ({} cells)",
        our_cells.len(),
        their_cells.len()
    );
    assert!(relative(our_cost, their_cost) <= 1e-6, "the optimal costs differ: {our_cost} vs {their_cost}");
    assert!(relative(our_cost, their_path_cost) <= 1e-6, "pathfinding's path costs {their_path_cost}");

    // `GRID_SEARCH_PROFILE=ours` (or `pathfinding`): only that search, for a profiler.
    if let Ok(which) = std::env::var("GRID_SEARCH_PROFILE") {
        for _ in 0..rounds {
            match which.as_str() {
                "ours" => drop(std::hint::black_box(ours())),
                _ => drop(std::hint::black_box(pathfinding_search(&space, from, to, Successors::Iterator))),
            }
        }
        return;
    }
    let times = time_rounds(
        rounds,
        || assert_eq!(std::hint::black_box(ours()).len(), our_cells.len()),
        |how| {
            let cost = std::hint::black_box(pathfinding_search(&space, from, to, how)).1;
            assert_eq!(cost.to_bits(), their_cost.to_bits(), "{how:?}");
        },
    );
    report(rounds, times);
}

/// Per round: wall and CPU ms of ours and of pathfinding with each kind of
/// successors, and pathfinding's over ours.
fn time_rounds(rounds: usize, ours: impl Fn(), theirs: impl Fn(Successors)) -> [Vec<f64>; 10] {
    let mut times: [Vec<f64>; 10] = Default::default();
    for _ in 0..rounds {
        let (a, a_cpu) = timed(&ours);
        let mut row = vec![a, a_cpu];
        for how in [Successors::Iterator, Successors::Vec] {
            let (b, b_cpu) = timed(|| theirs(how));
            row.extend([b, b_cpu, b / a, b_cpu / a_cpu]);
        }
        times.iter_mut().zip(row).for_each(|(v, x)| v.push(x));
    }
    times
}

fn report(rounds: usize, mut times: [Vec<f64>; 10]) {
    println!("{rounds} rounds, alternating: median (min-max)");
    let names = [
        "ours, wall ms",
        "ours, CPU ms",
        "pathfinding (iterator), wall ms",
        "pathfinding (iterator), CPU ms",
        "ratio (iterator), wall",
        "ratio (iterator), CPU",
        "pathfinding (Vec), wall ms",
        "pathfinding (Vec), CPU ms",
        "ratio (Vec), wall",
        "ratio (Vec), CPU",
    ];
    let mut medians = Vec::new();
    for (name, v) in names.iter().zip(times.iter_mut()) {
        let (lo, hi) = (v.iter().copied().fold(f64::INFINITY, f64::min), v.iter().copied().fold(0.0, f64::max));
        medians.push(median(v));
        println!("  {name:32} {:8.2} ({lo:.2}-{hi:.2})", medians[medians.len() - 1]);
    }
    println!("  ratio of the CPU medians: iterator {:.2}, Vec {:.2}", medians[3] / medians[1], medians[7] / medians[1]);
}
