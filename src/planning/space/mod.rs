//! Floor 2: the cost world of one mission.
//!
//! The planning space of one mission: surface, threats, weights, and the cost
//! model every planner and the final report share (docs/spec.md §4).

pub mod build;
pub mod edge_j;
pub mod surface;
pub mod threat;
pub mod tiles;

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use crate::planning::model::control::{Canceled, RunControl};
use crate::planning::model::mission::NoFlyZone;
use crate::planning::space::surface::{Blocked, MOVES, Surface};
use crate::planning::space::threat::ThreatField;
use crate::planning::space::tiles::{SharedTiles, TILE, TileLayout};
use crate::terrain::grid::Point2;

pub use crate::planning::model::report::TrackCost;

/// Surface, threat field and `beta` of one mission, with a lazily filled cache of
/// grid-edge threat costs shared by every search (safe to share across threads:
/// each entry is a pure function of the edge, so races store the same bits).
#[derive(Debug)]
pub struct PlanningSpace {
    /// The minimum threat surface (shared with a cache of surfaces, when the plan
    /// took it from one: copied on the first [`PlanningSpace::with_extra_no_fly`]).
    pub surface: Arc<Surface>,
    /// The threats.
    pub threats: ThreatField,
    /// `beta`, the threat weight.
    pub beta: f64,
    /// The four edges out of a cell (moves 0-3; moves 4-7 are their reverses), in
    /// tiles allocated where a search first prices an edge: 32 bytes a cell only
    /// around the cells searched, not over the whole terrain.
    edge_threat: Option<SharedTiles<AtomicU64, 4>>,
    /// Per tile of the cache's layout: no threat's range reaches within a cell of
    /// it, so every edge out of its cells costs exactly 0 and is neither computed
    /// nor cached (most of a large terrain, far from the threats).
    threat_free: Vec<bool>,
    layout: TileLayout,
    /// `J` per cell and move, on small grids ([`edge_j`]).
    edge_j: Option<SharedTiles<edge_j::CellCosts, 1>>,
}

const UNSET: u64 = u64::MAX;

impl PlanningSpace {
    /// Builds the space. The edge cache takes no memory until a search prices an
    /// edge (then 128 KiB per 64 x 64-cell tile it reaches).
    pub fn new(surface: impl Into<Arc<Surface>>, threats: ThreatField, beta: f64) -> PlanningSpace {
        let surface = surface.into();
        let (cols, rows) = (surface.cols(), surface.rows());
        let edge_threat = (!threats.is_empty()).then(|| SharedTiles::new(cols, rows, || AtomicU64::new(UNSET)));
        let layout = TileLayout::new(cols, rows);
        let threat_free = threat_free_tiles(&surface, &threats, layout);
        let edge_j = edge_j::j_table(cols, rows);
        PlanningSpace { surface, threats, beta, edge_threat, threat_free, layout, edge_j }
    }

    /// Threat cost of the grid edge from cell `from` by move `d` to cell `to`,
    /// equal to `threats.segment_cost` between the two centres (computed once).
    #[inline]
    pub fn edge_threat(&self, from: usize, d: usize, to: usize) -> f64 {
        self.edge_threat_at(from, self.surface.fused.col_row(from), d, to)
    }

    /// [`PlanningSpace::edge_threat`] for a cell `from` whose column and row the
    /// caller has (a search: no division by the grid's width).
    #[inline]
    pub fn edge_threat_at(&self, from: usize, (c, r): (usize, usize), d: usize, to: usize) -> f64 {
        let Some(cache) = &self.edge_threat else { return 0.0 };
        let (c, r, dir, hi) = if d < 4 {
            (c, r, d, to)
        } else {
            let (dc, dr) = MOVES[d];
            (c.wrapping_add_signed(dc), r.wrapping_add_signed(dr), d - 4, from)
        };
        if self.threat_free[self.layout.locate(c, r).0] {
            return 0.0;
        }
        let slot = cache.get_or_alloc(c, r, dir);
        let bits = slot.load(Ordering::Relaxed);
        if bits != UNSET {
            return f64::from_bits(bits);
        }
        let v = self.threats.segment_cost(self.surface.fused.cell_center(c, r), self.surface.center(hi));
        slot.store(v.to_bits(), Ordering::Relaxed);
        v
    }

    /// Tiles of the edge cache allocated so far (each 128 KiB).
    pub fn edge_cache_tiles(&self) -> usize {
        self.edge_threat.as_ref().map_or(0, SharedTiles::allocated_tiles)
    }

    /// Runs `f` on this space with the cells whose centres lie in `zones`
    /// impassable too ([`Surface::block`]), then makes them passable again, even
    /// when `f` panics. `f` sees the space [`PlanningSpace::new`] would make of
    /// [`Surface::with_no_fly`] (the zones change no height, and no cached edge
    /// cost depends on the mask), without the copy of the surface and with the
    /// edge costs priced so far. O(the zones' bounding boxes) besides `f`; a
    /// surface shared with a cache is copied first (once: the space keeps its copy).
    ///
    /// # Errors
    /// [`Canceled`] when the flag of `ctl` is set while the zones are marked.
    pub fn with_extra_no_fly<R>(
        &mut self,
        zones: &[NoFlyZone],
        ctl: &RunControl,
        f: impl FnOnce(&PlanningSpace) -> R,
    ) -> Result<R, Canceled> {
        /// Gives the blocked cells back when dropped.
        struct Unblock<'s>(&'s mut PlanningSpace, Option<Blocked>);
        impl Drop for Unblock<'_> {
            fn drop(&mut self) {
                if let Some(b) = self.1.take() {
                    Arc::make_mut(&mut self.0.surface).unblock(b);
                }
            }
        }
        let blocked = Arc::make_mut(&mut self.surface).block(zones, ctl)?;
        let guard = Unblock(self, Some(blocked));
        Ok(f(&*guard.0))
    }

    /// Fuel + half height of a grid edge: the baseline A*'s edge cost.
    #[inline]
    pub fn edge_distance_cost(&self, from: usize, d: usize, to: usize) -> f64 {
        let s = self.surface.values();
        self.surface.move_length(d) + (s[to] - s[from]).abs() / 2.0
    }

    /// The full `J` of a grid edge (the `optimal` and refinement edge cost).
    #[inline]
    pub fn edge_cost(&self, from: usize, d: usize, to: usize) -> f64 {
        (1.0 - self.beta) * self.edge_distance_cost(from, d, to) + self.beta * self.edge_threat(from, d, to)
    }

    /// [`PlanningSpace::edge_cost`] for a cell `from` at `(col, row)` (the same bits).
    #[inline]
    pub fn edge_cost_at(&self, from: usize, at: (usize, usize), d: usize, to: usize) -> f64 {
        (1.0 - self.beta) * self.edge_distance_cost(from, d, to) + self.beta * self.edge_threat_at(from, at, d, to)
    }

    /// `J` from its parts.
    #[inline]
    pub fn combine(&self, fuel: f64, height: f64, threat: f64) -> f64 {
        (1.0 - self.beta) * (fuel + height / 2.0) + self.beta * threat
    }

    /// The parts of one straight segment's cost (docs/spec.md §4).
    /// O(length / cell + threats).
    #[inline]
    pub fn segment(&self, a: Point2, b: Point2) -> SegmentCost {
        let (height, blocked) = self.surface.profile(a, b);
        SegmentCost { fuel: (b - a).norm(), height, threat: self.threats.segment_cost(a, b), blocked }
    }

    /// Adds segment costs up, in order, into a track cost and a blocked-sample count.
    pub fn sum_segments<'s>(&self, segments: impl IntoIterator<Item = &'s SegmentCost>) -> (TrackCost, usize) {
        let (mut fuel, mut height, mut threat, mut blocked) = (0.0, 0.0, 0.0, 0);
        for s in segments {
            fuel += s.fuel;
            height += s.height;
            threat += s.threat;
            blocked += s.blocked;
        }
        (TrackCost { fuel, height, threat, total: self.combine(fuel, height, threat) }, blocked)
    }

    /// The cost of a polyline (docs/spec.md §4): the one function every planner's final
    /// track is measured with. Also returns the number of impassable samples.
    /// O(length / cell + points * threats).
    pub fn polyline_cost(&self, points: &[Point2]) -> (TrackCost, usize) {
        let segments: Vec<SegmentCost> = points.windows(2).map(|w| self.segment(w[0], w[1])).collect();
        self.sum_segments(&segments)
    }

    /// [`PlanningSpace::polyline_cost`] without the blocked count.
    pub fn track_cost(&self, points: &[Point2]) -> TrackCost {
        self.polyline_cost(points).0
    }
}

/// Per tile of `layout`, whether no threat of `threats` reaches the box of its
/// cells' centres grown by one cell each way: the box holds every grid edge out of
/// its cells, and [`ThreatField::segment_cost`] of a segment in such a box is 0.
/// O(tiles * threats).
fn threat_free_tiles(surface: &Surface, threats: &ThreatField, layout: TileLayout) -> Vec<bool> {
    let g = &surface.fused;
    let (cols, rows) = (g.cols(), g.rows());
    let mut free = vec![true; layout.tiles()];
    let step = Point2::new(g.dx(), g.dy());
    for r0 in (0..rows).step_by(TILE) {
        for c0 in (0..cols).step_by(TILE) {
            let (c1, r1) = ((c0 + TILE).min(cols) - 1, (r0 + TILE).min(rows) - 1);
            let (lo, hi) = (g.cell_center(c0, r0) - step, g.cell_center(c1, r1) + step);
            free[layout.locate(c0, r0).0] = !threats.reaches_box(lo, hi);
        }
    }
    free
}

/// The parts of one segment's cost, kept per segment so that ABC can re-evaluate
/// only the segments a move changed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentCost {
    /// Horizontal length.
    pub fuel: f64,
    /// Climb plus descent on the surface.
    pub height: f64,
    /// Threat cost (5-sample rule).
    pub threat: f64,
    /// Samples on impassable cells.
    pub blocked: usize,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planning::space::surface::SurfaceParams;
    use crate::planning::space::threat::Threat;
    use crate::terrain::grid::Grid;

    fn space_with(threats: &[Threat]) -> PlanningSpace {
        let (cols, rows) = (200, 150);
        let heights = (0..cols * rows).map(|i| ((i % 37) as f64).sin() * 20.0 + 100.0).collect();
        let grid = Grid::new(cols, rows, 30.0, 25.0, Point2::new(-1000.0, 500.0), heights).unwrap();
        let params = SurfaceParams { clearance: 50.0, max_climb: 0.5, smoothing_cells: 1, max_altitude: None };
        PlanningSpace::new(Surface::build(grid, &params, &[]), ThreatField::new(threats, 25.0), 0.5)
    }

    fn radar(x: f64, y: f64, radius: f64) -> Threat {
        Threat { id: "r".into(), center: Point2::new(x, y), radius, weight: 1.0, peak: None }
    }

    #[test]
    fn every_cached_edge_is_the_segment_cost_and_tiles_far_from_the_threats_are_skipped() {
        // Ranges that end inside tiles, on a tile's edge and across several tiles.
        every_edge_is_the_segment_cost(&space_with(&[radar(700.0, 2100.0, 1250.0), radar(4500.0, 3300.0, 310.0)]));
        // A range that ends half a cell west of the first column of the second
        // column of tiles (x = 935 m), reached only by edges to the north-west.
        every_edge_is_the_segment_cost(&space_with(&[radar(600.0, 2500.0, 320.0)]));
        // And one that ends half a cell east of the first tile's last column
        // (x = 905 m), reached only by its edges to the east and north-east.
        every_edge_is_the_segment_cost(&space_with(&[radar(1240.0, 2500.0, 320.0)]));
    }

    /// Inside `with_extra_no_fly` the space is the one built on a copy of the
    /// surface with the zones, and keeps its edge costs; after it (returned,
    /// canceled or panicked) the space is what it was.
    #[test]
    fn extra_zones_are_the_copys_for_the_time_of_the_call_and_given_back() {
        use crate::planning::model::mission::Xy;
        let mut space = space_with(&[radar(700.0, 2100.0, 1250.0)]);
        every_edge_is_the_segment_cost(&space);
        let (mask, warm) = (space.surface.passable().to_vec(), space.edge_cache_tiles());
        assert!(!space.surface.any_impassable() && warm > 0);
        let zone = |x: f64, y: f64, r: f64| NoFlyZone::circle(Xy { x, y }, r);
        // Overlapping zones, one off the grid.
        let zones = [zone(500.0, 1500.0, 300.0), zone(700.0, 1600.0, 300.0), zone(-9000.0, 0.0, 10.0)];
        let ctl = RunControl::unattended();
        let copy = space.surface.with_no_fly(&zones, &ctl).unwrap();
        let (a, b) = (Point2::new(-900.0, 1500.0), Point2::new(3000.0, 1700.0));
        let inside = space
            .with_extra_no_fly(&zones, &ctl, |s| {
                assert_eq!(s.surface.passable(), copy.passable());
                assert_eq!(s.surface.any_impassable(), copy.any_impassable());
                assert_eq!(s.surface.profile(a, b), copy.profile(a, b));
                assert_eq!(s.edge_cache_tiles(), warm, "the edge costs priced so far are kept");
                s.surface.passable().iter().filter(|p| !**p).count()
            })
            .unwrap();
        assert!(inside > 100, "{inside} cells blocked");
        assert_eq!((space.surface.passable(), space.surface.any_impassable()), (&mask[..], false));
        // Nothing off the grid: nothing blocked, nothing changed.
        assert_eq!(space.with_extra_no_fly(&zones[2..], &ctl, |s| s.surface.any_impassable()), Ok(false));
        let flag = std::sync::atomic::AtomicBool::new(true);
        let canceled = RunControl::new(&flag, &|_| {});
        assert_eq!(space.with_extra_no_fly(&zones, &canceled, |_| ()), Err(Canceled));
        assert_eq!((space.surface.passable(), space.surface.any_impassable()), (&mask[..], false));
        let panicked = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            space.with_extra_no_fly(&zones, &ctl, |_| panic!("inside")).unwrap();
        }));
        assert!(panicked.is_err());
        assert_eq!((space.surface.passable(), space.surface.any_impassable()), (&mask[..], false));
        // Over cells impassable already, the zones give back only the cells they blocked.
        let first = Arc::make_mut(&mut space.surface).block(&zones[..1], &ctl).unwrap();
        let (one, overlap) =
            (space.surface.passable().to_vec(), space.surface.with_no_fly(&zones[1..2], &ctl).unwrap());
        let both = space.with_extra_no_fly(&zones[1..2], &ctl, |s| s.surface.passable().to_vec()).unwrap();
        assert_eq!((&both[..], space.surface.passable()), (overlap.passable(), &one[..]));
        assert!(space.surface.any_impassable());
        Arc::make_mut(&mut space.surface).unblock(first);
        assert_eq!((space.surface.passable(), space.surface.any_impassable()), (&mask[..], false));
    }

    fn every_edge_is_the_segment_cost(space: &PlanningSpace) {
        let s = &space.surface;
        for from in 0..s.cols() * s.rows() {
            let (c, r) = s.fused.col_row(from);
            for d in 0..8 {
                let Some(to) = s.step_from(from, c, r, d) else { continue };
                let (lo, hi) = if d < 4 { (from, to) } else { (to, from) };
                let expect = space.threats.segment_cost(s.center(lo), s.center(hi));
                assert_eq!(space.edge_threat(from, d, to).to_bits(), expect.to_bits(), "cell {from}, move {d}");
            }
        }
        let (free, tiles) = (space.threat_free.iter().filter(|f| **f).count(), space.layout.tiles());
        assert!(free > 0 && free < tiles, "{free} of {tiles} tiles free");
        assert_eq!(space.edge_cache_tiles(), tiles - free, "only tiles a threat reaches are cached");
    }
}
