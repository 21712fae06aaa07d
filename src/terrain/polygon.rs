//! Planar polygons with holes, for airspace zones: whether a point, a segment or an
//! axis-aligned rectangle (a grid cell) meets one, and whether a ring is simple.
//!
//! Every test is on the closed region (its boundary included): a point on an edge
//! is inside, a segment that touches a vertex meets the polygon, a cell whose side
//! lies along an edge is touched. The region is the even-odd interior of its rings
//! (the outer ring minus its holes), which for the simple, nested rings
//! [`ring_defect`] and [`holes_defect`] admit is the usual area. O(vertices) per test.

use crate::terrain::grid::Point2;

/// A polygon: its outer ring and its holes, each ring its vertices in order (either
/// orientation, not closed: the last vertex joins the first).
#[derive(Debug, Clone, PartialEq)]
pub struct Polygon {
    rings: Vec<Vec<Point2>>,
    min: Point2,
    max: Point2,
}

/// Why a ring is not a simple polygon, naming the vertex (0-based) where it fails.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum RingDefect {
    /// Fewer than three vertices.
    #[error("{0} vertices; a polygon needs at least 3")]
    TooFewVertices(usize),
    /// A vertex equal to the one before it.
    #[error("vertex {0} repeats the vertex before it")]
    RepeatedVertex(usize),
    /// All vertices on one line: no area.
    #[error("no area: its vertices are collinear")]
    NoArea,
    /// The edge from vertex `.0` meets the non-adjacent edge from vertex `.1`.
    #[error("the edge from vertex {0} crosses the edge from vertex {1} (the polygon intersects itself)")]
    SelfIntersection(usize, usize),
}

/// Why holes do not fit their outer ring.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum HoleDefect {
    /// Hole `.0` has vertex `.1` outside the outer ring.
    #[error("vertex {1} of hole {0} is outside the outer ring")]
    Outside(usize, usize),
    /// Hole `.0` crosses or touches the outer ring or another hole (`.1`: that
    /// ring, 0 the outer, `k + 1` hole `k`).
    #[error("hole {0} crosses or touches ring {1} (ring 0 is the outer ring, k + 1 hole k)")]
    Crosses(usize, usize),
    /// Hole `.0` and hole `.1` lie one inside the other.
    #[error("holes {1} and {0} lie one inside the other")]
    Nested(usize, usize),
}

impl Polygon {
    /// The polygon of `outer` minus `holes` (rings as given; check them first with
    /// [`ring_defect`] and [`holes_defect`]).
    pub fn new(outer: Vec<Point2>, holes: Vec<Vec<Point2>>) -> Polygon {
        let mut rings = vec![outer];
        rings.extend(holes);
        let all = rings.iter().flatten();
        let min = all.clone().fold(Point2::repeat(f64::INFINITY), |m, p| m.inf(p));
        let max = all.fold(Point2::repeat(f64::NEG_INFINITY), |m, p| m.sup(p));
        Polygon { rings, min, max }
    }

    /// The outer ring, then the holes.
    pub fn rings(&self) -> &[Vec<Point2>] {
        &self.rings
    }

    /// The bounding box: its lowest and highest corner.
    pub fn bounds(&self) -> (Point2, Point2) {
        (self.min, self.max)
    }

    /// Every edge of every ring.
    fn edges(&self) -> impl Iterator<Item = (Point2, Point2)> + '_ {
        self.rings.iter().flat_map(|r| ring_edges(r))
    }

    /// Whether `p` lies in the closed region.
    pub fn contains(&self, p: Point2) -> bool {
        if p.x < self.min.x || p.x > self.max.x || p.y < self.min.y || p.y > self.max.y {
            return false;
        }
        let mut inside = false;
        for (a, b) in self.edges() {
            if on_segment(p, a, b) {
                return true;
            }
            // Crossings of the ray from p towards +x (half-open in y).
            if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x) {
                inside = !inside;
            }
        }
        inside
    }

    /// Whether the closed segment `a -> b` meets the closed region.
    pub fn meets_segment(&self, a: Point2, b: Point2) -> bool {
        let (lo, hi) = (a.inf(&b), a.sup(&b));
        if hi.x < self.min.x || lo.x > self.max.x || hi.y < self.min.y || lo.y > self.max.y {
            return false;
        }
        self.contains(a) || self.edges().any(|(p, q)| segments_meet((a, b), (p, q)))
    }

    /// Whether the closed axis-aligned rectangle `[lo, hi]` meets the closed region.
    pub fn meets_rectangle(&self, lo: Point2, hi: Point2) -> bool {
        if hi.x < self.min.x || lo.x > self.max.x || hi.y < self.min.y || lo.y > self.max.y {
            return false;
        }
        let corners = [lo, Point2::new(hi.x, lo.y), hi, Point2::new(lo.x, hi.y)];
        let inside_rectangle = |p: &Point2| p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y;
        self.contains(lo)
            || self.rings.iter().flatten().any(inside_rectangle)
            || ring_edges(&corners).any(|side| self.edges().any(|e| segments_meet(side, e)))
    }
}

/// The edges of a ring, the closing one last.
fn ring_edges(ring: &[Point2]) -> impl Iterator<Item = (Point2, Point2)> + '_ {
    (0..ring.len()).map(move |i| (ring[i], ring[(i + 1) % ring.len()]))
}

fn cross(o: Point2, a: Point2, b: Point2) -> f64 {
    (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
}

/// Whether `p` lies on the closed segment `a -> b` (exactly: no tolerance).
fn on_segment(p: Point2, a: Point2, b: Point2) -> bool {
    cross(a, b, p) == 0.0 && p.x >= a.x.min(b.x) && p.x <= a.x.max(b.x) && p.y >= a.y.min(b.y) && p.y <= a.y.max(b.y)
}

/// Whether two closed segments share a point (touching and collinear overlap included).
fn segments_meet((a, b): (Point2, Point2), (c, d): (Point2, Point2)) -> bool {
    let (d1, d2) = (cross(c, d, a), cross(c, d, b));
    let (d3, d4) = (cross(a, b, c), cross(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0)) && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0)) {
        return true;
    }
    on_segment(a, c, d) || on_segment(b, c, d) || on_segment(c, a, b) || on_segment(d, a, b)
}

/// Twice the signed area of a ring (positive counter-clockwise).
pub fn signed_area2(ring: &[Point2]) -> f64 {
    ring_edges(ring).map(|(a, b)| a.x * b.y - b.x * a.y).sum()
}

/// Why `ring` is not a simple polygon, or `None` when it is: at least three
/// vertices, none repeating the one before it (the first counts as after the last),
/// some area, and no two edges meeting except adjacent ones at their shared vertex.
/// O(vertices^2).
pub fn ring_defect(ring: &[Point2]) -> Option<RingDefect> {
    let n = ring.len();
    if n < 3 {
        return Some(RingDefect::TooFewVertices(n));
    }
    if let Some(i) = (0..n).find(|&i| ring[i] == ring[(i + n - 1) % n]) {
        return Some(RingDefect::RepeatedVertex(i));
    }
    if signed_area2(ring) == 0.0 {
        return Some(RingDefect::NoArea);
    }
    let edge = |i: usize| (ring[i], ring[(i + 1) % n]);
    for i in 0..n {
        for j in i + 1..n {
            let adjacent = j == i + 1 || (i == 0 && j == n - 1);
            let meet =
                if adjacent { adjacent_edges_overlap(edge(i), edge(j)) } else { segments_meet(edge(i), edge(j)) };
            if meet {
                return Some(RingDefect::SelfIntersection(i, j));
            }
        }
    }
    None
}

/// Whether two edges that share a vertex meet anywhere else: they fold back along
/// one line.
fn adjacent_edges_overlap((a, b): (Point2, Point2), (c, d): (Point2, Point2)) -> bool {
    let (shared, p, q) = if b == c { (b, a, d) } else { (a, b, c) };
    cross(shared, p, q) == 0.0 && (p - shared).dot(&(q - shared)) > 0.0
}

/// Why the holes do not lie inside `outer`, apart from it and from each other, or
/// `None` (each ring already simple). O(vertices^2).
pub fn holes_defect(outer: &[Point2], holes: &[Vec<Point2>]) -> Option<HoleDefect> {
    let outer_only = Polygon::new(outer.to_vec(), Vec::new());
    for (h, hole) in holes.iter().enumerate() {
        if let Some(v) = hole.iter().position(|p| !outer_only.contains(*p)) {
            return Some(HoleDefect::Outside(h, v));
        }
        let rings = std::iter::once(outer).chain(holes.iter().take(h).map(Vec::as_slice));
        for (k, other) in rings.enumerate() {
            let crosses = ring_edges(hole).any(|e| ring_edges(other).any(|o| segments_meet(e, o)));
            if crosses {
                return Some(HoleDefect::Crosses(h, k));
            }
        }
        for (k, other) in holes.iter().enumerate().take(h) {
            let one_in_other = Polygon::new(other.clone(), Vec::new()).contains(hole[0])
                || Polygon::new(hole.clone(), Vec::new()).contains(other[0]);
            if one_in_other {
                return Some(HoleDefect::Nested(h, k));
            }
        }
    }
    None
}

#[cfg(test)]
#[path = "polygon_tests.rs"]
mod tests;
