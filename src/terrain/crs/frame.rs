//! The planning frame: a proj4 definition in metres, parsed once and shared.

use std::fmt;
use std::sync::{Arc, LazyLock};

use proj4rs::Proj;
use proj4rs::transform::transform;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::CrsError;
use crate::terrain::geodesy::vincenty_distance_m;

/// A planar point of the frame, metres (the same type as [`crate::terrain::grid::Point2`]).
type Point2 = nalgebra::Vector2<f64>;

/// WGS 84 longitude/latitude, the other end of every conversion.
pub const WGS84_LONLAT: &str = "+proj=longlat +datum=WGS84 +no_defs";

static WGS84: LazyLock<Proj> =
    LazyLock::new(|| Proj::from_proj_string(WGS84_LONLAT).expect("the WGS 84 definition parses"));

/// A terrain's planning frame: planar metres, x east and y north, described by a
/// proj4 string. Cloning is cheap (the parsed projection is shared); equality and
/// serialisation use the string.
#[derive(Clone)]
pub struct PlanningFrame {
    proj4: Arc<str>,
    proj: Arc<Proj>,
}

impl PlanningFrame {
    /// Parses a frame.
    ///
    /// # Errors
    /// [`CrsError::Unsupported`] (code 0) when `proj4rs` cannot build it or it is not
    /// in metres.
    pub fn parse(proj4: &str) -> Result<PlanningFrame, CrsError> {
        let bad =
            |reason: String| CrsError::Unsupported { code: 0, reason: format!("planning frame `{proj4}`: {reason}") };
        let proj = Proj::from_proj_string(proj4).map_err(|e| bad(e.to_string()))?;
        if proj.is_latlong() || proj.is_geocent() || proj.to_meter() != 1.0 {
            return Err(bad("it is not a projection in metres".into()));
        }
        Ok(PlanningFrame { proj4: proj4.into(), proj: Arc::new(proj) })
    }

    /// A transverse Mercator (scale 1 on its central meridian) about `(lat0, lon0)`,
    /// on WGS 84, with that point at planar `at`.
    pub fn transverse_mercator(lat0_deg: f64, lon0_deg: f64, at: Point2) -> Result<PlanningFrame, CrsError> {
        PlanningFrame::parse(&format!(
            "+proj=tmerc +lat_0={lat0_deg} +lon_0={lon0_deg} +k=1 +x_0={} +y_0={} +datum=WGS84 +units=m +no_defs",
            at.x, at.y
        ))
    }

    /// The proj4 definition.
    pub fn proj4(&self) -> &str {
        &self.proj4
    }

    /// The parsed projection.
    pub fn proj(&self) -> &Proj {
        &self.proj
    }

    /// The WGS 84 `(lat_deg, lon_deg)` of a planar point; `None` when the
    /// projection cannot invert it (far outside its domain) or it is not finite.
    pub fn lat_lon_of(&self, p: Point2) -> Option<(f64, f64)> {
        let mut pt = (p.x, p.y, 0.0);
        transform(&self.proj, &WGS84, &mut pt).ok()?;
        let (lon, lat) = (pt.0.to_degrees(), pt.1.to_degrees());
        (lon.is_finite() && lat.is_finite()).then_some((lat, lon))
    }

    /// The planar point of a WGS 84 position; `None` outside the projection's domain.
    pub fn planar_of(&self, lat_deg: f64, lon_deg: f64) -> Option<Point2> {
        if !(lat_deg.is_finite() && lon_deg.is_finite() && lat_deg.abs() <= 90.0) {
            return None;
        }
        let mut pt = (lon_deg.to_radians(), lat_deg.to_radians(), 0.0);
        transform(&WGS84, &self.proj, &mut pt).ok()?;
        (pt.0.is_finite() && pt.1.is_finite()).then(|| Point2::new(pt.0, pt.1))
    }

    /// Converts a planar point to another CRS's coordinates (degrees for a geographic
    /// one, its own units otherwise).
    pub(crate) fn planar_to_crs(&self, dst: &Proj, p: Point2) -> Option<(f64, f64)> {
        let mut pt = (p.x, p.y, 0.0);
        transform(&self.proj, dst, &mut pt).ok()?;
        let out = if dst.is_latlong() { (pt.0.to_degrees(), pt.1.to_degrees()) } else { (pt.0, pt.1) };
        (out.0.is_finite() && out.1.is_finite()).then_some(out)
    }

    /// Converts another CRS's coordinates (degrees for a geographic one) to planar.
    pub(crate) fn planar_from_crs(&self, src: &Proj, xy: (f64, f64)) -> Option<Point2> {
        let mut pt = if src.is_latlong() { (xy.0.to_radians(), xy.1.to_radians(), 0.0) } else { (xy.0, xy.1, 0.0) };
        transform(src, &self.proj, &mut pt).ok()?;
        (pt.0.is_finite() && pt.1.is_finite()).then(|| Point2::new(pt.0, pt.1))
    }

    /// The largest scale error `|k - 1|` of the frame over an extent, in parts per
    /// million: planar distances against ellipsoidal ones (Vincenty) over 100 m steps
    /// east and north at a 5 x 5 lattice of points spanning `lo..hi`.
    ///
    /// # Returns
    /// The error, ppm; `None` when a lattice point is outside the frame's domain.
    pub fn scale_error_ppm(&self, lo: Point2, hi: Point2) -> Option<f64> {
        const STEP_M: f64 = 100.0;
        let mut worst = 0.0_f64;
        for p in lattice(lo, hi, 5) {
            let (lat, lon) = self.lat_lon_of(p)?;
            for d in [Point2::new(STEP_M, 0.0), Point2::new(0.0, STEP_M)] {
                let (lat2, lon2) = self.lat_lon_of(p + d)?;
                let k = STEP_M / vincenty_distance_m(lat, lon, lat2, lon2);
                worst = worst.max((k - 1.0).abs());
            }
        }
        Some(worst * 1e6)
    }

    /// For a frame placed by an anchor (a transverse Mercator about it): the largest
    /// difference between the planar distance from `anchor` and the ellipsoidal
    /// distance, over a 9 x 9 lattice spanning `lo..hi`. This bounds how far a
    /// position is off when the terrain's own frame is true-scale and north-up about
    /// the anchor (nothing bounds it when it is not).
    ///
    /// # Returns
    /// The error, metres; `None` when a lattice point is outside the domain.
    pub fn anchor_error_m(&self, anchor: Point2, lo: Point2, hi: Point2) -> Option<f64> {
        let (lat0, lon0) = self.lat_lon_of(anchor)?;
        let mut worst = 0.0_f64;
        for p in lattice(lo, hi, 9) {
            let (lat, lon) = self.lat_lon_of(p)?;
            let err = ((p - anchor).norm() - vincenty_distance_m(lat0, lon0, lat, lon)).abs();
            worst = worst.max(err);
        }
        Some(worst)
    }
}

/// An `n x n` lattice of points spanning `lo..hi` (edges and corners included).
fn lattice(lo: Point2, hi: Point2, n: usize) -> impl Iterator<Item = Point2> {
    let step = move |i: usize| i as f64 / (n - 1) as f64;
    (0..n).flat_map(move |i| (0..n).map(move |j| lo + (hi - lo).component_mul(&Point2::new(step(i), step(j)))))
}

impl fmt::Debug for PlanningFrame {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_tuple("PlanningFrame").field(&&*self.proj4).finish()
    }
}

impl PartialEq for PlanningFrame {
    fn eq(&self, other: &Self) -> bool {
        self.proj4 == other.proj4
    }
}

impl Serialize for PlanningFrame {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.proj4)
    }
}

impl<'de> Deserialize<'de> for PlanningFrame {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        PlanningFrame::parse(&s).map_err(serde::de::Error::custom)
    }
}
