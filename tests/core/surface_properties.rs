//! docs/spec.md §3 properties of the minimum threat surface on seeded random terrains,
//! against a brute-force oracle `S(p) = max_q (S0(q) - tan(climb) * dist(p, q))`
//! with `dist` the 8-neighbour path length (the metric the slope limit is defined on).

use proptest::prelude::*;
use uav_planner::planning::surface::{MOVES, Surface, SurfaceParams, base_surface};
use uav_planner::terrain::grid::{Grid, Point2};

fn grid_strategy() -> impl Strategy<Value = Grid> {
    (2usize..9, 2usize..9, 10.0f64..60.0, 10.0f64..60.0).prop_flat_map(|(cols, rows, dx, dy)| {
        proptest::collection::vec(prop_oneof![9 => -50.0f64..400.0, 1 => Just(f64::NAN)], cols * rows)
            .prop_filter_map("needs a valid cell", move |h| {
                Grid::new(cols, rows, dx, dy, Point2::new(-100.0, 250.0), h).ok()
            })
    })
}

fn params_strategy() -> impl Strategy<Value = SurfaceParams> {
    (0.0f64..80.0, 5.0f64..80.0, 0usize..3).prop_map(|(clearance, climb, k)| SurfaceParams {
        clearance,
        max_climb: climb.to_radians(),
        smoothing_cells: k,
        max_altitude: None,
    })
}

/// All-pairs 8-neighbour path lengths by Floyd-Warshall (tiny grids only).
fn lattice_distances(g: &Grid) -> Vec<Vec<f64>> {
    let n = g.len();
    let mut d = vec![vec![f64::INFINITY; n]; n];
    for (i, row) in d.iter_mut().enumerate() {
        row[i] = 0.0;
        let (c, r) = g.col_row(i);
        for &(dc, dr) in &MOVES {
            let (nc, nr) = (c as isize + dc, r as isize + dr);
            if nc >= 0 && nr >= 0 && (nc as usize) < g.cols() && (nr as usize) < g.rows() {
                let len = ((dc as f64 * g.dx()).powi(2) + (dr as f64 * g.dy()).powi(2)).sqrt();
                row[g.index(nc as usize, nr as usize)] = len;
            }
        }
    }
    for k in 0..n {
        for i in 0..n {
            for j in 0..n {
                let via = d[i][k] + d[k][j];
                if via < d[i][j] {
                    d[i][j] = via;
                }
            }
        }
    }
    d
}

fn tol(v: f64) -> f64 {
    1e-9 * v.abs().max(1.0)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, rng_seed: proptest::test_runner::RngSeed::Fixed(3), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn surface_matches_the_brute_force_oracle(g in grid_strategy(), p in params_strategy()) {
        let s0 = base_surface(&g, &p);
        let s = Surface::build(g.clone(), &p, &[]);
        let t = p.max_climb.tan();
        let d = lattice_distances(&g);
        for (i, row) in d.iter().enumerate() {
            let oracle = row.iter().zip(&s0).map(|(dist, s)| s - t * dist).fold(f64::NEG_INFINITY, f64::max);
            prop_assert!((s.values()[i] - oracle).abs() <= tol(oracle), "cell {}: {} vs oracle {}", i, s.values()[i], oracle);
        }
    }

    #[test]
    fn surface_clears_the_terrain_and_respects_the_slope(g in grid_strategy(), p in params_strategy()) {
        let s0 = base_surface(&g, &p);
        let s = Surface::build(g.clone(), &p, &[]);
        let t = p.max_climb.tan();
        for i in 0..g.len() {
            let (c, r) = g.col_row(i);
            if let Some(z) = g.get(c, r) {
                prop_assert!(s.values()[i] >= z + p.clearance - tol(z), "below terrain + clearance at {}", i);
                prop_assert!(s.values()[i] >= s0[i] - tol(z));
            }
            let mut shadowed = false;
            for (m, &(dc, dr)) in MOVES.iter().enumerate() {
                let (nc, nr) = (c as isize + dc, r as isize + dr);
                if nc < 0 || nr < 0 || nc as usize >= g.cols() || nr as usize >= g.rows() {
                    continue;
                }
                let j = g.index(nc as usize, nr as usize);
                let len = ((dc as f64 * g.dx()).powi(2) + (dr as f64 * g.dy()).powi(2)).sqrt();
                let slope = (s.values()[j] - s.values()[i]).abs() / len;
                prop_assert!(slope <= t + 1e-9, "slope {} > {} on move {} from {}", slope, t, m, i);
                shadowed |= s0[j] - t * len > s0[i];
            }
            // Not shadowed by a steeper neighbour, and none further away either: S == S0.
            if !s0[i].is_infinite() && !shadowed && s.values()[i] > s0[i] + tol(s0[i]) {
                // Raised by a cone from further away: that must come through a neighbour.
                let through_neighbour = MOVES.iter().any(|&(dc, dr)| {
                    let (nc, nr) = (c as isize + dc, r as isize + dr);
                    nc >= 0 && nr >= 0 && (nc as usize) < g.cols() && (nr as usize) < g.rows() && {
                        let j = g.index(nc as usize, nr as usize);
                        let len = ((dc as f64 * g.dx()).powi(2) + (dr as f64 * g.dy()).powi(2)).sqrt();
                        (s.values()[j] - t * len - s.values()[i]).abs() <= tol(s.values()[i])
                    }
                });
                prop_assert!(through_neighbour, "cell {} raised with no tight neighbour", i);
            }
        }
    }

    #[test]
    fn diagonal_chords_clear_the_terrain(g in grid_strategy(), p in params_strategy()) {
        // Flying straight between diagonal neighbours on S stays `clearance` above the
        // bilinear terrain (the diagonal chord guard of the smoothing operator).
        let s = Surface::build(g.clone(), &p, &[]);
        for i in (0..g.len()).filter(|&i| s.is_passable(i)) {
            for m in [1usize, 3, 5, 7] {
                let Some(j) = s.step(i, m) else { continue };
                let (a, b) = (s.center(i), s.center(j));
                for k in 1..16 {
                    let t = k as f64 / 16.0;
                    let chord = s.values()[i] * (1.0 - t) + s.values()[j] * t;
                    if let Some(z) = g.sample(a + (b - a) * t) {
                        prop_assert!(chord >= z + p.clearance - 1e-6, "chord {} below {} at t={}", chord, z + p.clearance, t);
                    }
                }
            }
        }
    }
}

/// `profile` by its definition: `steps + 1` evenly spaced samples read with the
/// grid's own bilinear sampling, climb plus descent summed.
fn profile_oracle(s: &Surface, a: Point2, b: Point2) -> f64 {
    let g = &s.fused;
    let steps = (((b.x - a.x).abs() / g.dx()).max((b.y - a.y).abs() / g.dy()) - 1e-9).ceil().max(1.0) as usize;
    let z: Vec<f64> = (0..=steps).map(|k| s.height_at(a + (b - a) * (k as f64 / steps as f64))).collect();
    z.windows(2).map(|w| (w[1] - w[0]).abs()).sum()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// Segments anywhere on the terrain, inside the lattice of cell centres (the
    /// unclamped path) or reaching the half cell along its edges (clamped).
    #[test]
    fn profile_matches_its_definition(
        g in grid_strategy().prop_filter("no no-data", |g| g.nodata_count() == 0),
        p in params_strategy(),
        ends in proptest::array::uniform4(0.0f64..1.0),
    ) {
        let s = Surface::build(g.clone(), &p, &[]);
        let (lo, hi) = (g.origin(), g.far_corner());
        let at = |fx: f64, fy: f64| Point2::new(lo.x + fx * (hi.x - lo.x), lo.y + fy * (hi.y - lo.y));
        let (a, b) = (at(ends[0], ends[1]), at(ends[2], ends[3]));
        let (climb, blocked) = s.profile(a, b);
        let want = profile_oracle(&s, a, b);
        prop_assert!((climb - want).abs() <= 1e-9 * want.max(1.0), "{climb} vs {want}");
        prop_assert_eq!(blocked, 0);
    }
}

#[test]
fn a_spike_raises_a_cone_and_far_cells_keep_s0() {
    // A single spike on an 11 x 11 plain: at 45 degrees its cone drops 100 m per
    // cell, so it lifts its neighbours and leaves cells 4+ cells away at S0.
    let mut h = vec![0.0; 121];
    h[60] = 300.0;
    let g = Grid::new(11, 11, 100.0, 100.0, Point2::new(0.0, 0.0), h).unwrap();
    let p = SurfaceParams { clearance: 10.0, max_climb: 45f64.to_radians(), smoothing_cells: 0, max_altitude: None };
    let s = Surface::build(g.clone(), &p, &[]);
    let s0 = base_surface(&g, &p);
    assert_eq!(s.values()[60], 310.0);
    assert!((s.values()[61] - 210.0).abs() < 1e-9);
    assert!((s.values()[62] - 110.0).abs() < 1e-9);
    for far in [0, 10, 55, 65, 110, 120] {
        assert_eq!(s.values()[far], s0[far], "cell {far}");
        assert_eq!(s0[far], 10.0);
    }
}
