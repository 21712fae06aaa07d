//! The planning space of one mission: surface, threats, weights, and the cost
//! model every planner and the final report share (SPEC 4).

use std::sync::atomic::{AtomicU64, Ordering};

use serde::{Deserialize, Serialize};

use super::surface::Surface;
use super::threat::ThreatField;
use super::tiles::SharedTiles;
use crate::terrain::grid::Point2;

/// The four numbers every track reports (SPEC 4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrackCost {
    /// Total horizontal length, metres.
    pub fuel: f64,
    /// Total climb plus descent on the surface, metres.
    pub height: f64,
    /// Sum of segment threat costs.
    pub threat: f64,
    /// `J = (1 - beta)(fuel + height / 2) + beta * threat`.
    pub total: f64,
}

/// Surface, threat field and `beta` of one mission, with a lazily filled cache of
/// grid-edge threat costs shared by every search (safe to share across threads:
/// each entry is a pure function of the edge, so races store the same bits).
#[derive(Debug)]
pub struct PlanningSpace {
    /// The minimum threat surface.
    pub surface: Surface,
    /// The threats.
    pub threats: ThreatField,
    /// `beta`, the threat weight.
    pub beta: f64,
    /// The four edges out of a cell (moves 0-3; moves 4-7 are their reverses), in
    /// tiles allocated where a search first prices an edge: 32 bytes a cell only
    /// around the cells searched, not over the whole terrain.
    edge_threat: Option<SharedTiles<AtomicU64, 4>>,
}

const UNSET: u64 = u64::MAX;

impl PlanningSpace {
    /// Builds the space. The edge cache takes no memory until a search prices an
    /// edge (then 128 KiB per 64 x 64-cell tile it reaches).
    pub fn new(surface: Surface, threats: ThreatField, beta: f64) -> PlanningSpace {
        let edge_threat =
            (!threats.is_empty()).then(|| SharedTiles::new(surface.cols(), surface.rows(), || AtomicU64::new(UNSET)));
        PlanningSpace { surface, threats, beta, edge_threat }
    }

    /// Threat cost of the grid edge from cell `from` by move `d` to cell `to`,
    /// equal to `threats.segment_cost` between the two centres (computed once).
    #[inline]
    pub fn edge_threat(&self, from: usize, d: usize, to: usize) -> f64 {
        let Some(cache) = &self.edge_threat else { return 0.0 };
        let (lo, dir, hi) = if d < 4 { (from, d, to) } else { (to, d - 4, from) };
        let (c, r) = self.surface.fused.col_row(lo);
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

    /// `J` from its parts.
    #[inline]
    pub fn combine(&self, fuel: f64, height: f64, threat: f64) -> f64 {
        (1.0 - self.beta) * (fuel + height / 2.0) + self.beta * threat
    }

    /// The parts of one straight segment's cost (SPEC 4).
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

    /// The cost of a polyline (SPEC 4): the one function every planner's final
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
