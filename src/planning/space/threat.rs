//! Threats, the fused terrain and the threat cost (docs/spec.md §2).

use crate::planning::model::control::{CANCEL_POLL_SAMPLES, Canceled, RunControl};
use crate::planning::model::mission::ThreatSpec;
use crate::terrain::grid::{Grid, GridError, Point2};
use crate::terrain::peaks;
use crate::terrain::peaks::PlacedPeak;

pub use crate::terrain::peaks::Peak;

/// A resolved threat: every default applied.
#[derive(Debug, Clone, PartialEq)]
pub struct Threat {
    /// Name.
    pub id: String,
    /// Centre.
    pub center: Point2,
    /// Range radius `R`, metres.
    pub radius: f64,
    /// Weight `w`.
    pub weight: f64,
    /// Set for a threat mountain.
    pub peak: Option<Peak>,
}

impl Threat {
    /// Resolves a mission threat; a threat mountain without a radius gets
    /// `R = max(sx, sy)`. Call after validation (a plain threat has a radius).
    pub fn from_spec(index: usize, spec: &ThreatSpec) -> Threat {
        let peak = spec.peak.map(|p| Peak { height: p.height_m, sx: p.spread_m.x, sy: p.spread_m.y });
        let radius = spec.radius_m.or(peak.map(|p| p.sx.max(p.sy))).unwrap_or(0.0);
        Threat {
            id: spec.id.clone().unwrap_or_else(|| format!("T{}", index + 1)),
            center: spec.center.point(),
            radius,
            weight: spec.weight,
            peak,
        }
    }

    /// Every threat of a mission, resolved in order ([`Threat::from_spec`]; an
    /// unnamed one is named by its position).
    pub fn all(specs: &[ThreatSpec]) -> Vec<Threat> {
        specs.iter().enumerate().map(|(i, t)| Threat::from_spec(i, t)).collect()
    }
}

/// The threat mountains' peaks with their centres.
fn placed_peaks(threats: &[Threat]) -> impl Iterator<Item = PlacedPeak> + '_ {
    threats.iter().filter_map(|t| t.peak.map(|p| (t.center, p)))
}

/// The DEM with the threat mountains fused in (docs/spec.md §2), see [`peaks::fuse_peaks`].
///
/// # Errors
/// Only if the DEM itself was invalid (never for a checked grid).
pub fn fuse_peaks(dem: &Grid, threats: &[Threat]) -> Result<Grid, GridError> {
    peaks::fuse_peaks(dem, &placed_peaks(threats).collect::<Vec<_>>())
}

/// The heights of [`fuse_peaks`], row-major, polling the cancel flag of `ctl` once per
/// peak and every [`CANCEL_POLL_SAMPLES`] / peaks cells.
///
/// # Errors
/// [`Canceled`] when the flag is set.
pub fn fused_heights(dem: &Grid, threats: &[Threat], ctl: &RunControl) -> Result<Vec<f64>, Canceled> {
    let placed: Vec<PlacedPeak> = placed_peaks(threats).collect();
    peaks::fused_heights(dem, &placed, CANCEL_POLL_SAMPLES, || ctl.checkpoint())
}

/// The factors of the threat mountains of `threats` over `dem`'s columns and rows,
/// from which a cell's fused height is [`fused_heights`]'s ([`peaks::PeakFactors`]);
/// polls the cancel flag of `ctl` once per peak. O((cols + rows) * peaks).
///
/// # Errors
/// [`Canceled`] when the flag is set.
pub fn peak_factors(dem: &Grid, threats: &[Threat], ctl: &RunControl) -> Result<peaks::PeakFactors, Canceled> {
    peaks::PeakFactors::new(dem, &placed_peaks(threats).collect::<Vec<_>>(), || ctl.checkpoint())
}

/// The highest the threat mountains of `threats` can stand anywhere: the sum of
/// their peak heights (those above 0). O(threats).
pub fn peaks_top(threats: &[Threat]) -> f64 {
    placed_peaks(threats).map(|(_, p)| p.height.max(0.0)).sum()
}

/// What the fused terrain of `threats` depends on besides the DEM: the threat
/// mountains' centres and peaks in order, bit for bit; empty when there is none
/// (the fused terrain is then the DEM itself). A cache of fused terrains keys them
/// by it. O(threats).
pub fn fusion_key(threats: &[Threat]) -> String {
    let bits = |v: f64| format!("{:016x}", v.to_bits());
    placed_peaks(threats).map(|(c, p)| [c.x, c.y, p.height, p.sx, p.sy].map(bits).join(",") + ";").collect()
}

/// The fused height of one cell, as [`fuse_peaks`] computes it (`NaN` on no-data).
///
/// Complexity: O(peaks).
pub fn fused_height(dem: &Grid, threats: &[Threat], col: usize, row: usize) -> f64 {
    peaks::fused_height(dem, placed_peaks(threats), col, row)
}

#[derive(Debug, Clone, Copy)]
struct Term {
    cx: f64,
    cy: f64,
    r2: f64,
    weight: f64,
}

/// The point and segment threat cost of a set of threats (docs/spec.md §2).
///
/// `f(p) = sum over threats with d <= R of w (R / max(d, d_min))^4`, `d_min` one
/// cell size (the smaller of `dx`, `dy`), so `f = w` at the range boundary.
#[derive(Debug, Clone)]
pub struct ThreatField {
    terms: Vec<Term>,
    d_min2: f64,
}

impl ThreatField {
    /// Builds the field; `d_min` is the singularity guard (one cell size).
    pub fn new(threats: &[Threat], d_min: f64) -> ThreatField {
        let terms = threats
            .iter()
            .filter(|t| t.radius > 0.0 && t.weight > 0.0)
            .map(|t| Term { cx: t.center.x, cy: t.center.y, r2: t.radius * t.radius, weight: t.weight })
            .collect();
        ThreatField { terms, d_min2: d_min * d_min }
    }

    /// Whether there is no threat at all (every cost is 0).
    pub fn is_empty(&self) -> bool {
        self.terms.is_empty()
    }

    /// How many threats add to the cost (the work of one [`point_cost`](Self::point_cost)).
    pub fn len(&self) -> usize {
        self.terms.len()
    }

    /// Point threat cost `f(p)` (dimensionless). O(threats).
    #[inline]
    pub fn point_cost(&self, p: Point2) -> f64 {
        let mut f = 0.0;
        for t in &self.terms {
            let ex = p.x - t.cx;
            let ey = p.y - t.cy;
            let d2 = ex * ex + ey * ey;
            if d2 <= t.r2 {
                let q = t.r2 / d2.max(self.d_min2);
                f += t.weight * q * q;
            }
        }
        f
    }

    /// Whether some threat's range reaches the box `lo..=hi` (corners, `lo <= hi`).
    /// When not, [`point_cost`](Self::point_cost) is 0 at every point of the box,
    /// so [`segment_cost`](Self::segment_cost) is 0 for every segment in it. The
    /// ranges are grown by a margin (a millionth of `R^2`, and 1 m^2) far above the
    /// rounding of the sample positions. O(threats).
    pub fn reaches_box(&self, lo: Point2, hi: Point2) -> bool {
        self.terms.iter().any(|t| {
            let ex = (lo.x - t.cx).max(t.cx - hi.x).max(0.0);
            let ey = (lo.y - t.cy).max(t.cy - hi.y).max(0.0);
            ex * ex + ey * ey <= t.r2 * (1.0 + 1e-6) + 1.0
        })
    }

    /// Segment threat cost: `(L / 5) * sum of f` at 1/10, 3/10, ..., 9/10 of the
    /// segment (the method's 5-sample rule). The same for `(a, b)` and `(b, a)` up to
    /// rounding. O(threats).
    #[inline]
    pub fn segment_cost(&self, a: Point2, b: Point2) -> f64 {
        if self.terms.is_empty() {
            return 0.0;
        }
        let d = b - a;
        let sum: f64 = [0.1, 0.3, 0.5, 0.7, 0.9].iter().map(|&t| self.point_cost(a + d * t)).sum();
        d.norm() / 5.0 * sum
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn threat(x: f64, y: f64, r: f64, w: f64) -> Threat {
        Threat { id: "t".into(), center: Point2::new(x, y), radius: r, weight: w, peak: None }
    }

    #[test]
    fn point_cost_is_w_at_the_boundary_and_zero_outside() {
        let f = ThreatField::new(&[threat(0.0, 0.0, 100.0, 2.0)], 10.0);
        assert!((f.point_cost(Point2::new(100.0, 0.0)) - 2.0).abs() < 1e-12);
        assert!((f.point_cost(Point2::new(50.0, 0.0)) - 32.0).abs() < 1e-9);
        assert_eq!(f.point_cost(Point2::new(100.1, 0.0)), 0.0);
        // capped at d_min
        assert!((f.point_cost(Point2::new(0.0, 0.0)) - 2.0 * 1e4).abs() < 1e-6);
    }

    #[test]
    fn segment_cost_uses_the_five_samples() {
        let f = ThreatField::new(&[threat(0.0, 0.0, 100.0, 1.0)], 1.0);
        let a = Point2::new(-200.0, 50.0);
        let b = Point2::new(200.0, 50.0);
        let expect: f64 =
            [0.1, 0.3, 0.5, 0.7, 0.9].iter().map(|t| f.point_cost(a + (b - a) * *t)).sum::<f64>() * 400.0 / 5.0;
        assert!((f.segment_cost(a, b) - expect).abs() < 1e-9);
        assert!((f.segment_cost(a, b) - f.segment_cost(b, a)).abs() < 1e-9);
        assert_eq!(f.segment_cost(Point2::new(500.0, 0.0), Point2::new(600.0, 0.0)), 0.0);
    }

    #[test]
    fn a_box_is_reached_when_a_range_comes_within_it() {
        let f = ThreatField::new(&[threat(0.0, 0.0, 100.0, 1.0)], 1.0);
        let reaches = |x0: f64, y0: f64, x1: f64, y1: f64| f.reaches_box(Point2::new(x0, y0), Point2::new(x1, y1));
        assert!(reaches(-10.0, -10.0, 10.0, 10.0), "around the centre");
        assert!(reaches(99.0, -5.0, 150.0, 5.0) && reaches(-150.0, -5.0, -99.0, 5.0), "east and west");
        assert!(reaches(-5.0, 99.0, 5.0, 150.0) && reaches(-5.0, -150.0, 5.0, -99.0), "north and south");
        assert!(reaches(70.0, 70.0, 80.0, 80.0), "a corner at 99 m");
        assert!(!reaches(72.0, 72.0, 80.0, 80.0), "a corner at 101.8 m");
        assert!(!reaches(101.0, -5.0, 150.0, 5.0) && !reaches(-150.0, -5.0, -101.0, 5.0), "101 m east and west");
        assert!(!reaches(-5.0, 101.0, 5.0, 150.0) && !reaches(-5.0, -150.0, 5.0, -101.0), "101 m north and south");
        assert!(!ThreatField::new(&[], 1.0).reaches_box(Point2::new(-1.0, -1.0), Point2::new(1.0, 1.0)));
    }

    #[test]
    fn peaks_raise_the_terrain_but_never_lower_it() {
        let dem = Grid::new(3, 3, 10.0, 10.0, Point2::new(-15.0, -15.0), vec![50.0; 9]).unwrap();
        let mut t = threat(0.0, 0.0, 0.0, 1.0);
        t.peak = Some(Peak { height: 100.0, sx: 10.0, sy: 10.0 });
        let fused = fuse_peaks(&dem, &[t]).unwrap();
        assert_eq!(fused.get(1, 1), Some(100.0));
        let corner = 100.0 * (-2.0f64).exp();
        assert_eq!(fused.get(0, 0), Some(50.0f64.max(corner)));
    }

    #[test]
    fn the_fusion_key_names_every_mountain_and_nothing_else() {
        let mountain =
            |x: f64, h: f64| Threat { peak: Some(Peak { height: h, sx: 10.0, sy: 20.0 }), ..threat(x, 0.0, 0.0, 1.0) };
        assert_eq!(fusion_key(&[threat(0.0, 0.0, 100.0, 1.0)]), "", "a plain threat fuses nothing");
        let one = fusion_key(&[mountain(5.0, 100.0)]);
        assert_eq!(one.matches(';').count(), 1);
        // A radar more or with another weight, or a mountain's own range and weight,
        // change no height; its place and peak do.
        let mut weighted = mountain(5.0, 100.0);
        (weighted.radius, weighted.weight) = (300.0, 7.0);
        assert_eq!(fusion_key(&[threat(9.0, 9.0, 50.0, 2.0), weighted]), one);
        assert_ne!(fusion_key(&[mountain(5.0 + 1e-9, 100.0)]), one);
        assert_ne!(fusion_key(&[mountain(5.0, 100.5)]), one);
        let two = fusion_key(&[mountain(5.0, 100.0), mountain(6.0, 100.0)]);
        assert!(two.starts_with(&one) && two.len() == 2 * one.len());
    }

    #[test]
    fn a_set_cancel_flag_stops_the_fusion() {
        let dem = Grid::new(3, 3, 10.0, 10.0, Point2::new(-15.0, -15.0), vec![50.0; 9]).unwrap();
        let mut t = threat(0.0, 0.0, 0.0, 1.0);
        t.peak = Some(Peak { height: 100.0, sx: 10.0, sy: 10.0 });
        let flag = std::sync::atomic::AtomicBool::new(true);
        let ctl = RunControl::new(&flag, &|_| {});
        assert_eq!(fused_heights(&dem, std::slice::from_ref(&t), &ctl), Err(Canceled));
        let flag = std::sync::atomic::AtomicBool::new(false);
        let ctl = RunControl::new(&flag, &|_| {});
        assert_eq!(fused_heights(&dem, &[t], &ctl).unwrap()[4], 100.0);
    }
}
