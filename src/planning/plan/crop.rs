//! Crop to the mission (beyond the method, docs/large-terrains.md):
//! on a large terrain, plan on the window of it the mission can use.
//!
//! **Why the window loses nothing.** Every cost is at least its length term: a grid
//! path's objective is at least `w` times its horizontal length (`w = 1 - beta` for
//! `J`, 1 for the `astar` planner's fuel plus half height), and a path from `s`
//! through `x` to `t` is at least `|s - x| + |x - t|` long. So every path cheaper
//! than one found, of objective `J`, lies in the ellipse with foci `s` and `t` and
//! major axis `J / w`. The UAVs are planned on a first window ([`first_window`]);
//! when a UAV's ellipse reaches a cell centre outside the window, the window grows
//! to hold every ellipse ([`window_needed`]) and the UAVs are planned again. The
//! window that ends the loop holds every path that could beat the tracks found: for
//! the exact planners (`optimal`, `astar`) the optimum is the whole terrain's.
//!
//! **Why the surface in the window is the whole terrain's, bit for bit.** It is
//! [`Surface::build_in_window`](crate::planning::space::surface::Surface::build_in_window)'s:
//! the box means from the summed-area table streamed from the terrain's corner,
//! the slope limit on the window grown by a halo, [`surface_margin_cells`] to start
//! with: the slope limit raises a cell only from cells that stand higher than its
//! own `S0` by `tan(max_climb)` times their distance, so never from beyond the
//! terrain's relief over `tan(max_climb)`. The build checks that bound on the
//! window's own values and grows the halo when it does not hold.

use crate::planning::model::mission::{Algorithm, Mission};
use crate::planning::planners::UavPlan;
use crate::planning::space::PlanningSpace;
use crate::planning::space::surface::MOVES;
use crate::terrain::grid::window::Window;
use crate::terrain::grid::{Grid, Point2};

/// Terrains above this many cells are cropped when the mission leaves
/// `planner.crop_to_mission` unset (the size above which coarse to fine starts).
pub const AUTO_MIN_CELLS: usize = crate::planning::planners::coarse::AUTO_MAX_CELLS;

/// Cells around a window whose surface the window's depends on (module doc): the
/// smoothing reach plus the terrain's relief over `tan(max_climb)` in cells, plus
/// one. The relief is bounded by the highest of the DEM and the sum of the threat
/// peaks, less the lowest DEM height. O(cells) (the DEM's height range).
pub fn surface_margin_cells(terrain: &Grid, mission: &Mission) -> usize {
    let (lo, hi) = terrain.z_range();
    let peaks: f64 = mission.threats.iter().filter_map(|t| t.peak).map(|p| p.height_m.max(0.0)).sum();
    let relief = hi.max(peaks) - lo;
    let per_cell = mission.constraints.max_climb_deg.to_radians().tan() * terrain.dx().min(terrain.dy());
    // `as` saturates: a margin too large for `usize` is the whole terrain.
    let slope_cells = (relief / per_cell).floor() as usize;
    slope_cells.saturating_add(mission.constraints.smoothing_cells.max(1)).saturating_add(1)
}

/// Whether `mission` is planned on a window of `terrain` (`planner.crop_to_mission`,
/// unset: on terrains above [`AUTO_MIN_CELLS`] cells). Never when its objective puts
/// no weight on length (`beta = 1` for `optimal` and `hybrid`): no window would hold.
pub fn crops(terrain: &Grid, mission: &Mission) -> bool {
    let bounded = mission.planner.algorithm == Algorithm::Astar || mission.cost.threat_weight < 1.0;
    bounded && mission.planner.crop_to_mission.unwrap_or(terrain.len() > AUTO_MIN_CELLS)
}

/// The first window: the box of the target and the starts, grown on every side by
/// the largest of: a quarter of the longest start-to-target distance, two of the
/// fastest UAV's turn radii (room for its turns and a holding orbit) and 64 cells.
pub fn first_window(terrain: &Grid, mission: &Mission) -> Window {
    let t = mission.target.point();
    let (mut lo, mut hi, mut longest) = (t, t, 0.0_f64);
    for u in &mission.uavs {
        let s = u.start.point();
        lo = lo.inf(&s);
        hi = hi.sup(&s);
        longest = longest.max((s - t).norm());
    }
    let c = &mission.constraints;
    let fastest = mission.uavs.iter().map(|u| u.speed_mps.max).fold(0.0, f64::max);
    let turns = 2.0 * crate::planning::model::mission::turn_radius_in_wind_m(fastest, c, &mission.wind);
    let pad = (0.25 * longest).max(turns).max(64.0 * terrain.dx().max(terrain.dy()));
    let pad = Point2::new(pad, pad);
    Window::covering(terrain, lo - pad, hi + pad)
}

/// How far a UAV's ellipse reaches: the objective its planner minimised over the
/// cells of `plan` divided by that objective's weight on length (module doc);
/// infinite when the weight is 0 (`beta = 1`: the length bounds nothing).
pub fn reach(space: &PlanningSpace, algorithm: Algorithm, plan: &UavPlan) -> f64 {
    let weight = if algorithm == Algorithm::Astar { 1.0 } else { 1.0 - space.beta };
    let g = &space.surface.fused;
    let objective: f64 = plan
        .cells
        .windows(2)
        .map(|w| {
            let ((ca, ra), (cb, rb)) = (g.col_row(w[0]), g.col_row(w[1]));
            let step = (cb as isize - ca as isize, rb as isize - ra as isize);
            match (MOVES.iter().position(|&m| m == step), algorithm) {
                (Some(d), Algorithm::Astar) => space.edge_distance_cost(w[0], d, w[1]),
                (Some(d), _) => space.edge_cost(w[0], d, w[1]),
                // Not neighbours (no planner's path has such a step): no bound, so
                // the window grows to the whole terrain.
                (None, _) => f64::INFINITY,
            }
        })
        .sum();
    if weight > 0.0 { objective / weight } else { f64::INFINITY }
}

/// The window that holds `window` and the cell centres of every ellipse, one per
/// UAV: foci `s` and `t` (its start and goal cell centres), major axis `reach`
/// (widened by a millionth for rounding). Equal to `window` when the window holds
/// them all, so that no path left out is cheaper than the ones found.
pub fn window_needed(terrain: &Grid, window: Window, ellipses: &[(Point2, Point2, f64)]) -> Window {
    ellipses.iter().fold(window, |w, &(s, t, reach)| {
        if !reach.is_finite() {
            return Window::whole(terrain);
        }
        let (lo, hi) = ellipse_box(s, t, reach * (1.0 + 1e-6) + 1e-6 * terrain.dx().min(terrain.dy()));
        w.union(&Window::covering(terrain, lo, hi).clipped_to_centres(terrain, lo, hi))
    })
}

impl Window {
    /// This window less its edge columns and rows whose cell centres lie outside
    /// `lo`..`hi` ([`Window::covering`] also takes the cells holding the corners).
    fn clipped_to_centres(mut self, g: &Grid, lo: Point2, hi: Point2) -> Window {
        if self.cols > 1 && g.cell_center(self.col, 0).x < lo.x {
            self.col += 1;
            self.cols -= 1;
        }
        if self.cols > 1 && g.cell_center(self.col + self.cols - 1, 0).x > hi.x {
            self.cols -= 1;
        }
        if self.rows > 1 && g.cell_center(0, self.row).y < lo.y {
            self.row += 1;
            self.rows -= 1;
        }
        if self.rows > 1 && g.cell_center(0, self.row + self.rows - 1).y > hi.y {
            self.rows -= 1;
        }
        self
    }
}

/// The bounding box of the ellipse `{x : |s - x| + |x - t| <= reach}` (the segment's
/// own box when `reach` is below `|s - t|`).
pub fn ellipse_box(s: Point2, t: Point2, reach: f64) -> (Point2, Point2) {
    let centre = (s + t) / 2.0;
    let a = (reach / 2.0).max((t - s).norm() / 2.0);
    let focal = (t - s).norm() / 2.0;
    let b2 = (a * a - focal * focal).max(0.0);
    let (cos, sin) = if focal > 0.0 { ((t.x - s.x) / (2.0 * focal), (t.y - s.y) / (2.0 * focal)) } else { (1.0, 0.0) };
    let ex = (a * a * cos * cos + b2 * sin * sin).sqrt();
    let ey = (a * a * sin * sin + b2 * cos * cos).sqrt();
    (centre - Point2::new(ex, ey), centre + Point2::new(ex, ey))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::grid::window::cells_of;

    fn grid(cols: usize, rows: usize) -> Grid {
        Grid::new(cols, rows, 10.0, 20.0, Point2::new(100.0, -50.0), vec![0.0; cols * rows]).unwrap()
    }

    #[test]
    fn the_ellipse_box_is_the_box_of_its_points() {
        let cases = [
            (Point2::new(0.0, 0.0), Point2::new(30.0, 40.0), 80.0),
            (Point2::new(5.0, -3.0), Point2::new(-20.0, 1.0), 26.0),
            (Point2::new(1.0, 1.0), Point2::new(1.0, 1.0), 10.0),
            (Point2::new(0.0, 0.0), Point2::new(0.0, 10.0), 10.0),
        ];
        for (s, t, reach) in cases {
            let (lo, hi) = ellipse_box(s, t, reach);
            // Brute force: walk each ray from the centre out to the ellipse's edge.
            let (centre, mut blo, mut bhi) =
                ((s + t) / 2.0, Point2::repeat(f64::INFINITY), Point2::repeat(f64::NEG_INFINITY));
            for k in 0..20_000 {
                let a = k as f64 / 20_000.0 * std::f64::consts::TAU;
                let dir = Point2::new(a.cos(), a.sin());
                let (mut inside, mut out) = (0.0, reach);
                for _ in 0..60 {
                    let m = (inside + out) / 2.0;
                    let p = centre + dir * m;
                    if (s - p).norm() + (p - t).norm() <= reach { inside = m } else { out = m }
                }
                let p = centre + dir * inside;
                blo = blo.inf(&p);
                bhi = bhi.sup(&p);
            }
            for (got, want) in [(lo, blo), (hi, bhi)] {
                assert!((got - want).norm() < 1e-3 * reach, "{s} {t} {reach}: {got} against {want}");
            }
        }
    }

    #[test]
    fn a_window_holding_every_ellipse_is_kept_and_others_grow_to_hold_them() {
        let g = grid(100, 50);
        let w = Window { col: 20, row: 10, cols: 40, rows: 20 };
        // Cell centres: x = 105 + 10 c, y = -40 + 20 r. The window's are x in
        // [305, 695], y in [160, 540]; outside, the nearest are x 295 and 705, y 140 and 560.
        let s = Point2::new(450.0, 350.0);
        let t = Point2::new(550.0, 350.0);
        // Semi-axes 186.8 and 180: x in [313, 687], y in [170, 530].
        let fits = 2.0 * (50.0_f64.powi(2) + 180.0_f64.powi(2)).sqrt() - 1e-3;
        assert_eq!(window_needed(&g, w, &[(s, t, fits)]), w, "the ellipse stays inside");
        assert_eq!(window_needed(&g, w, &[(s, t, fits), (t, s, 0.0)]), w, "a reach below |s - t| is the segment");
        // Semi-axes 216.8 and 211.0: x in [283.2, 716.8], y in [139.0, 561.0].
        let grown = window_needed(&g, w, &[(s, t, fits + 60.0)]);
        assert_eq!(grown, Window { col: 18, row: 9, cols: 44, rows: 22 });
        assert_eq!(window_needed(&g, w, &[(s, t, f64::INFINITY)]), Window::whole(&g));
        let wide = window_needed(&g, w, &[(s, t, 1e9)]);
        assert!(wide.is_whole(&g), "clipped to the grid: {wide:?}");
        assert_eq!(
            w.union(&Window { col: 70, row: 0, cols: 5, rows: 3 }),
            Window { col: 20, row: 0, cols: 55, rows: 30 }
        );
        assert_eq!(w.grown(25, &g), Window { col: 0, row: 0, cols: 85, rows: 50 });
        assert_eq!(w.cells(), 800);
    }

    #[test]
    fn covering_takes_the_cells_whose_centres_lie_in_the_box() {
        let g = grid(100, 50);
        let w = Window::covering(&g, Point2::new(300.0, 150.0), Point2::new(700.0, 550.0)).clipped_to_centres(
            &g,
            Point2::new(300.0, 150.0),
            Point2::new(700.0, 550.0),
        );
        assert_eq!(w, Window { col: 20, row: 10, cols: 40, rows: 20 });
        let cells = cells_of(&grid(100, 50).with_values((0..5000).map(f64::from).collect()).unwrap(), w).unwrap();
        assert_eq!((cells.cols(), cells.rows(), cells.origin()), (40, 20, Point2::new(300.0, 150.0)));
        assert_eq!(cells.heights()[0], 1020.0);
        assert_eq!(cells.heights()[41], 1121.0);
    }

    #[test]
    fn the_first_window_pads_the_box_of_the_points_by_the_largest_of_its_three_terms() {
        // 15 x 12.5 km of 10 x 5 m cells: 64 cells are 640 m (the larger side).
        let g = Grid::new(1500, 2500, 10.0, 5.0, Point2::new(0.0, 0.0), vec![0.0; 1500 * 2500]).unwrap();
        let mission = |start_x: f64, speed: f64| -> Mission {
            serde_json::from_value(serde_json::json!({
                "target": { "x": 5000.0, "y": 5000.0 },
                "uavs": [{ "id": "a", "start": { "x": start_x, "y": 5000.0 }, "speed_mps": { "min": 5.0, "max": speed } },
                         { "id": "b", "start": { "x": 4900.0, "y": 5200.0 }, "speed_mps": { "min": 5.0, "max": 5.0 } }]
            }))
            .unwrap()
        };
        let boxed = |lo_x: f64, hi_x: f64, pad: f64| {
            Window::covering(&g, Point2::new(lo_x - pad, 5000.0 - pad), Point2::new(hi_x + pad, 5200.0 + pad))
        };
        // A quarter of the longest leg (4 km) beats two turn radii (318 m) and 64 cells.
        assert_eq!(first_window(&g, &mission(9000.0, 30.0)), boxed(4900.0, 9000.0, 1000.0));
        // Two turn radii of the fastest UAV (1,765 m at 100 m/s and 30 degrees).
        let m = mission(9000.0, 100.0);
        let turns = 2.0 * crate::planning::model::mission::turn_radius_m(100.0, 30.0, None);
        assert!(turns > 3500.0, "{turns}");
        assert_eq!(first_window(&g, &m), boxed(4900.0, 9000.0, turns));
        // Points close together, slow: 64 of the larger cell side.
        assert_eq!(first_window(&g, &mission(5100.0, 10.0)), boxed(4900.0, 5100.0, 640.0));
    }

    #[test]
    fn the_surface_margin_is_the_relief_over_the_climb_per_cell_plus_the_smoothing() {
        // The relief is the range, not the highest height: the terrain stands at 1000 m.
        let heights: Vec<f64> = (0..100).map(|i| if i == 55 { 1300.0 } else { 1000.0 }).collect();
        let g = Grid::new(10, 10, 10.0, 20.0, Point2::new(0.0, 0.0), heights).unwrap();
        let mut m: Mission = serde_json::from_value(serde_json::json!({
            "target": { "x": 5.0, "y": 5.0 }, "uavs": [{ "id": "a", "start": { "x": 95.0, "y": 95.0 } }]
        }))
        .unwrap();
        m.constraints.max_climb_deg = 45.0;
        m.constraints.smoothing_cells = 0;
        // 300 m of relief at 10 m per cell (tan 45 x the smaller side): 30 cells, + 1 + 1.
        assert_eq!(surface_margin_cells(&g, &m), 32);
        m.constraints.smoothing_cells = 4;
        assert_eq!(surface_margin_cells(&g, &m), 35);
        m.threats = serde_json::from_value(serde_json::json!([
            { "center": { "x": 0.0, "y": 0.0 }, "peak": { "height_m": 500.0, "spread_m": { "x": 10.0, "y": 10.0 } } }
        ]))
        .unwrap();
        assert_eq!(surface_margin_cells(&g, &m), 35, "a peak lower than the terrain's top adds nothing");
        m.threats[0].peak.as_mut().unwrap().height_m = 1500.0;
        assert_eq!(surface_margin_cells(&g, &m), 55, "the peak raises the relief to 500 m");
    }
}
