//! Crop to the mission (`planner.crop_to_mission`, docs/large-terrains.md) on
//! seeded random terrains: cropping never changes the optimum (the exact `optimal`
//! and `astar` planners find the same cost as on the whole terrain, the oracle),
//! the surface inside a window is the whole terrain's bit for bit, and a window that does
//! not hold every cheaper path grows until it does.

use serde_json::json;
use uav_planner::planning::crop;
use uav_planner::planning::mission::{Algorithm, Mission};
use uav_planner::planning::result::PlanResult;
use uav_planner::planning::surface::Surface;
use uav_planner::planning::{Grid, PlanOptions, Point2, RunControl, build_space, plan_mission, surface_params};
use uav_planner::terrain::grid::window::Window;
use uav_planner::terrain::synthetic::{generate, rolling_preset};

const SIDE: usize = 320;
const CELL: f64 = 30.0;

/// A small fixed-wing UAV's (turn radius 110 to 220 m at 30 degrees of bank).
fn speed() -> serde_json::Value {
    json!({ "min": 25.0, "max": 35.0 })
}

fn plan(grid: &Grid, mission: &Mission) -> PlanResult {
    plan_mission(grid, mission, &PlanOptions::default(), &RunControl::unattended()).expect("plan")
}

fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Two UAVs and a target within a 60-cell square placed from `seed` on the
/// terrain, a threat between them, a threat mountain far away (it raises the
/// relief, so the surface margin), a no-fly zone, and a climb limit of 8 to 40
/// degrees (the steeper the limit, the narrower the margin).
fn mission(seed: u64, algorithm: Algorithm, crop: bool) -> Mission {
    let mut next = uniform(seed);
    let extent = SIDE as f64 * CELL;
    let span = 60.0 * CELL;
    let (x0, y0) = (next() * (extent - span), next() * (extent - span));
    let mut at = || json!({ "x": x0 + next() * span, "y": y0 + next() * span });
    let (target, a, b, threat, zone) = (at(), at(), at(), at(), at());
    let far = json!({ "x": extent - x0 - span / 2.0, "y": extent - y0 - span / 2.0 });
    serde_json::from_value(json!({
        "target": target,
        "uavs": [{ "id": "a", "start": a, "speed_mps": speed() }, { "id": "b", "start": b, "speed_mps": speed() }],
        "threats": [
            { "center": threat, "radius_m": 400.0 },
            { "center": far, "radius_m": 900.0, "peak": { "height_m": 500.0, "spread_m": { "x": 900.0, "y": 900.0 } } }
        ],
        "no_fly_zones": [{ "center": zone, "radius_m": 150.0 }],
        "constraints": { "max_climb_deg": 8.0 + 32.0 * next(), "smoothing_cells": 1 + seed as usize % 2 },
        "planner": { "algorithm": algorithm, "seed": seed, "crop_to_mission": crop, "runs": 2, "iterations": 10 },
        "coordination": { "holding": "none" }
    }))
    .expect("mission")
}

fn assert_same_optimum(whole: &PlanResult, cropped: &PlanResult, what: &str) {
    for (w, c) in whole.tracks.iter().zip(&cropped.tracks) {
        let (jw, jc) = (w.grid_cost.total, c.grid_cost.total);
        assert!((jw - jc).abs() <= 1e-9 * jw, "{what} {}: whole {jw}, cropped {jc}", w.uav_id);
    }
}

/// Where both endpoints (the target and a start) fall on impassable cells the
/// mission is left out: the point of the test is the optimum, not the error.
fn plannable(grid: &Grid, m: &Mission) -> bool {
    plan_mission(grid, m, &PlanOptions::default(), &RunControl::unattended()).is_ok()
}

#[test]
fn cropping_never_changes_the_optimum() {
    let mut smaller = 0;
    let mut planned = 0;
    for seed in 1..=10u64 {
        let grid = generate(&rolling_preset(SIDE, seed), 1 << 30).expect("terrain");
        for algorithm in [Algorithm::Optimal, Algorithm::Astar] {
            let whole_m = mission(seed, algorithm, false);
            if !plannable(&grid, &whole_m) {
                continue;
            }
            planned += 1;
            let whole = plan(&grid, &whole_m);
            assert_eq!(whole.surface.window, None, "not cropped: no window reported");
            let cropped = plan(&grid, &mission(seed, algorithm, true));
            assert_same_optimum(&whole, &cropped, &format!("seed {seed} {algorithm:?}"));
            let w = cropped.surface.window.expect("a cropped plan reports its window");
            assert!(w.col + w.cols <= SIDE && w.row + w.rows <= SIDE && w.attempts >= 1, "{w:?}");
            smaller += usize::from(w.cols * w.rows < SIDE * SIDE);
        }
    }
    println!("windows smaller than the terrain: {smaller} of {planned}");
    assert!(planned >= 16, "only {planned} of 20 missions planned");
    assert!(smaller * 4 >= planned * 3, "the window was smaller than the terrain in only {smaller} of {planned}");
}

#[test]
fn the_surface_in_a_window_is_the_whole_terrains_bit_for_bit() {
    let bits = |s: &Surface| (s.values().iter().map(|v| v.to_bits()).collect::<Vec<_>>(), s.passable().to_vec());
    for seed in 1..=6u64 {
        let grid = generate(&rolling_preset(SIDE, seed), 1 << 30).expect("terrain");
        let m = mission(seed, Algorithm::Optimal, true);
        let window = Window { col: 120, row: 100, cols: 70, rows: 90 };
        let space = build_space(&grid, &m).expect("space");
        let whole = space.surface.window((120, 100), (70, 90)).expect("window");
        let (params, zones) = (surface_params(&m), &m.no_fly_zones);
        let margin = crop::surface_margin_cells(&grid, &m);
        // From the crop's margin, and from too short a halo, which grows.
        for halo in [margin, margin / 10, 0] {
            let ctl = RunControl::unattended();
            let got = Surface::build_in_window(&space.surface.fused, &params, zones, (window, halo), &ctl);
            let got = got.expect("not canceled").expect("cells");
            assert_eq!(bits(&got), bits(&whole), "seed {seed}: halo {halo} of margin {margin} cells");
            assert_eq!(got.fused.origin(), whole.fused.origin());
        }
    }
}

#[test]
fn a_window_too_small_for_the_detour_grows_until_it_holds_it() {
    let grid = generate(&rolling_preset(SIDE, 3), 1 << 30).expect("terrain");
    let (cx, cy) = (160.0 * CELL, 160.0 * CELL);
    let base = |crop: bool, gap_cells: f64| {
        // A wall of no-fly zones across the straight line, its gap `gap_cells` north
        // of the line: the track detours through the gap.
        let zones: Vec<_> = (-34..=34)
            .map(|k| k as f64 * 150.0)
            .filter(|dy| (dy - gap_cells * CELL).abs() > 150.0)
            .map(|dy| json!({ "center": { "x": cx, "y": cy + dy }, "radius_m": 90.0 }))
            .collect();
        serde_json::from_value::<Mission>(json!({
            "target": { "x": cx + 20.0 * CELL, "y": cy },
            "uavs": [{ "id": "u", "start": { "x": cx - 20.0 * CELL, "y": cy }, "speed_mps": speed() }],
            "no_fly_zones": zones,
            "planner": { "algorithm": "optimal", "crop_to_mission": crop },
            "coordination": { "holding": "none" }
        }))
        .expect("mission")
    };
    let first = crop::first_window(&grid, &base(true, 0.0));
    let north_edge = (first.row + first.rows) as f64 - 160.0;
    // The gap just inside the first window's north edge: the track is found there,
    // but its ellipse reaches past the window, which grows once.
    let cropped = plan(&grid, &base(true, north_edge - 2.0));
    let whole = plan(&grid, &base(false, north_edge - 2.0));
    assert_same_optimum(&whole, &cropped, "gap inside");
    let w = cropped.surface.window.expect("window");
    assert!(w.attempts >= 2 && w.rows > first.rows, "{w:?} from {first:?}");
    // The gap beyond the first window: no track inside it, the whole terrain is searched.
    let cropped = plan(&grid, &base(true, north_edge + 20.0));
    assert_same_optimum(&plan(&grid, &base(false, north_edge + 20.0)), &cropped, "gap beyond");
    let w = cropped.surface.window.expect("window");
    assert_eq!((w.cols, w.rows, w.attempts), (SIDE, SIDE, 2), "{w:?}");
}

#[test]
fn unset_crops_only_terrains_above_the_automatic_size() {
    let grid = generate(&rolling_preset(64, 1), 1 << 30).expect("terrain");
    let mut m = mission(1, Algorithm::Optimal, true);
    m.planner.crop_to_mission = None;
    assert!(!crop::crops(&grid, &m), "{} cells", grid.len());
    m.planner.crop_to_mission = Some(true);
    assert!(crop::crops(&grid, &m));
    // At the automatic size (8 M cells) and one row beyond it, flat: only the count matters.
    let flat = |rows: usize| {
        let cols = 4000;
        Grid::new(cols, rows, CELL, CELL, Point2::new(0.0, 0.0), vec![0.0; cols * rows]).expect("grid")
    };
    m.planner.crop_to_mission = None;
    assert!(!crop::crops(&flat(crop::AUTO_MIN_CELLS / 4000), &m));
    assert!(crop::crops(&flat(crop::AUTO_MIN_CELLS / 4000 + 1), &m));
    // beta = 1: length bounds no cheaper path, so `optimal` is never cropped; the
    // `astar` objective is all length.
    m.planner.crop_to_mission = Some(true);
    m.cost.threat_weight = 1.0;
    assert!(!crop::crops(&grid, &m));
    m.planner.algorithm = Algorithm::Astar;
    assert!(crop::crops(&grid, &m));
    m.cost.threat_weight = 0.999;
    m.planner.algorithm = Algorithm::Hybrid;
    assert!(crop::crops(&grid, &m));
}
