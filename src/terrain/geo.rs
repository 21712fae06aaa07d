//! Geodesy: WGS 84 constants, Vincenty distances, and the georeference's
//! conversions between a grid's planar frame and WGS 84 ([`Georef::planar_of`],
//! [`Georef::lat_lon_of`], exact through the terrain's [`PlanningFrame`]; see
//! [`crate::terrain::crs`]).
//!
//! [`EquirectangularFrame`] is a local equirectangular projection about a centre
//! (`x = N(lat0) cos(lat0) (lon - lon0)`, `y = M(lat0) (lat - lat0)`); it is no longer
//! used for terrains, and kept as a measured reference of what a linear frame costs
//! ([`EquirectangularFrame::max_error_m`]).

use super::crs::PlanningFrame;
use super::grid::{GeodeticAnchor, Georef, Point2};

/// WGS 84 semi-major axis, metres.
pub const WGS84_A: f64 = 6_378_137.0;
/// WGS 84 flattening.
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;
/// WGS 84 semi-minor axis, metres.
pub const WGS84_B: f64 = WGS84_A * (1.0 - WGS84_F);
/// WGS 84 first eccentricity squared.
pub const WGS84_E2: f64 = WGS84_F * (2.0 - WGS84_F);
/// Mean Earth radius (IUGG), metres; used only as a fallback.
const MEAN_RADIUS_M: f64 = 6_371_008.8;

/// A local equirectangular frame about `(lat0, lon0)`: planar `(0, 0)` is that point,
/// x is east and y north, in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EquirectangularFrame {
    lat0_deg: f64,
    lon0_deg: f64,
    /// Metres per radian of longitude: `N(lat0) cos(lat0)`.
    kx: f64,
    /// Metres per radian of latitude: `M(lat0)`.
    ky: f64,
}

impl EquirectangularFrame {
    /// Builds the frame about a centre.
    ///
    /// # Arguments
    /// * `lat0_deg` - latitude of the centre (the latitude of true scale), degrees.
    /// * `lon0_deg` - longitude of the centre (the central meridian), degrees east.
    ///
    /// # Returns
    /// The frame. At the poles (`|lat0| = 90`) the east scale is zero and
    /// [`forward`](Self::forward) collapses longitude; callers check the cell size.
    pub fn new(lat0_deg: f64, lon0_deg: f64) -> EquirectangularFrame {
        let phi = lat0_deg.to_radians();
        let w = (1.0 - WGS84_E2 * phi.sin().powi(2)).sqrt();
        let n = WGS84_A / w;
        let m = WGS84_A * (1.0 - WGS84_E2) / (w * w * w);
        EquirectangularFrame { lat0_deg, lon0_deg, kx: n * phi.cos(), ky: m }
    }

    /// The frame a grid was projected with, from its [`Georef::projection`].
    ///
    /// # Returns
    /// `None` when the grid was not projected from geographic coordinates (or the
    /// projection is not `"equirectangular"`).
    pub fn from_georef(georef: &Georef) -> Option<EquirectangularFrame> {
        let p = georef.projection.as_ref()?;
        (p.kind == "equirectangular").then(|| EquirectangularFrame::new(p.lat0_deg, p.lon0_deg))
    }

    /// The centre latitude, degrees.
    pub fn lat0_deg(&self) -> f64 {
        self.lat0_deg
    }

    /// The central meridian, degrees.
    pub fn lon0_deg(&self) -> f64 {
        self.lon0_deg
    }

    /// Metres per degree of longitude (east) and of latitude (north).
    pub fn metres_per_degree(&self) -> (f64, f64) {
        (self.kx.to_radians(), self.ky.to_radians())
    }

    /// Projects a geodetic position to the plane.
    ///
    /// # Arguments
    /// * `lon_deg`, `lat_deg` - the position, degrees. Longitude is taken as given
    ///   (no wrapping), so a grid crossing the antimeridian must use continuous
    ///   longitudes.
    ///
    /// # Returns
    /// The planar point, metres (x east, y north) from the centre.
    pub fn forward(&self, lon_deg: f64, lat_deg: f64) -> Point2 {
        Point2::new(self.kx * (lon_deg - self.lon0_deg).to_radians(), self.ky * (lat_deg - self.lat0_deg).to_radians())
    }

    /// Inverse of [`forward`](Self::forward).
    ///
    /// # Arguments
    /// * `p` - a planar point, metres.
    ///
    /// # Returns
    /// `(lon_deg, lat_deg)`. Longitude is `NaN` when the frame is centred on a pole.
    pub fn inverse(&self, p: Point2) -> (f64, f64) {
        let lon = if self.kx > 0.0 { self.lon0_deg + (p.x / self.kx).to_degrees() } else { f64::NAN };
        (lon, self.lat0_deg + (p.y / self.ky).to_degrees())
    }

    /// The largest difference between the planar distance from the centre and the
    /// true ellipsoidal distance ([`vincenty_distance_m`]), over an `n x n` lattice
    /// of positions spanning the given extent (its edges and corners included).
    ///
    /// # Arguments
    /// * `lon_range`, `lat_range` - `(min, max)` of the extent, degrees.
    /// * `n` - lattice points per side (at least 2 is used).
    ///
    /// # Returns
    /// The error, metres (finite, `>= 0`).
    pub fn max_error_m(&self, lon_range: (f64, f64), lat_range: (f64, f64), n: usize) -> f64 {
        let n = n.max(2);
        let mut worst = 0.0_f64;
        for i in 0..n {
            let t = i as f64 / (n - 1) as f64;
            let lon = lon_range.0 + t * (lon_range.1 - lon_range.0);
            for j in 0..n {
                let s = j as f64 / (n - 1) as f64;
                let lat = lat_range.0 + s * (lat_range.1 - lat_range.0);
                let planar = self.forward(lon, lat).norm();
                let truth = vincenty_distance_m(self.lat0_deg, self.lon0_deg, lat, lon);
                let err = (planar - truth).abs();
                if err.is_finite() {
                    worst = worst.max(err);
                }
            }
        }
        worst
    }
}

impl Georef {
    /// The georeference of a grid in an unknown local frame placed on Earth by one
    /// of its planar points: its frame is a transverse Mercator (scale 1) about that
    /// position, which is exact only when the local frame is true-scale and north-up
    /// there (see [`PlanningFrame::anchor_error_m`] for the bound).
    ///
    /// # Arguments
    /// * `at` - the planar point, metres, in the grid's frame.
    /// * `lat_deg`, `lon_deg` - its WGS 84 position, degrees.
    pub fn anchored(at: Point2, lat_deg: f64, lon_deg: f64) -> Georef {
        Georef {
            geodetic_anchor: Some(GeodeticAnchor { x_m: at.x, y_m: at.y, lat_deg, lon_deg }),
            frame: PlanningFrame::transverse_mercator(lat_deg, lon_deg, at).ok(),
            ..Georef::default()
        }
    }

    /// The planning frame positions convert through: the stored one, or for a
    /// georeference that carries only an anchor, the transverse Mercator about it.
    pub fn planning_frame(&self) -> Option<PlanningFrame> {
        if let Some(f) = &self.frame {
            return Some(f.clone());
        }
        let a = self.geodetic_anchor?;
        PlanningFrame::transverse_mercator(a.lat_deg, a.lon_deg, a.planar()).ok()
    }

    /// Whether the grid has a position on Earth.
    pub fn is_positioned(&self) -> bool {
        self.frame.is_some() || self.geodetic_anchor.is_some()
    }

    /// The planar point (metres, the grid's frame) of a WGS 84 position: one
    /// `proj4rs` transform through [`Georef::frame`].
    ///
    /// # Returns
    /// `None` when the grid has no position on Earth (or the position is outside
    /// the frame's domain).
    pub fn planar_of(&self, lat_deg: f64, lon_deg: f64) -> Option<Point2> {
        match &self.frame {
            Some(f) => f.planar_of(lat_deg, lon_deg),
            None => self.planning_frame()?.planar_of(lat_deg, lon_deg),
        }
    }

    /// The WGS 84 `(lat_deg, lon_deg)` of a planar point of the grid's frame.
    ///
    /// # Returns
    /// `None` when the grid has no position on Earth (or the point is outside the
    /// frame's domain).
    pub fn lat_lon_of(&self, p: Point2) -> Option<(f64, f64)> {
        match &self.frame {
            Some(f) => f.lat_lon_of(p),
            None => self.planning_frame()?.lat_lon_of(p),
        }
    }
}

/// The geodesic distance between two positions on the WGS 84 ellipsoid (Vincenty's
/// inverse formula).
///
/// # Arguments
/// * `lat1`, `lon1`, `lat2`, `lon2` - the two positions, degrees.
///
/// # Returns
/// The distance, metres. Accuracy: better than 1 mm wherever the iteration converges
/// (all pairs that are not nearly antipodal). For nearly antipodal pairs (within about
/// half a degree of the antipode), where Vincenty's iteration may not converge, the
/// spherical great-circle distance on the mean radius is returned instead (error up to
/// about 0.5 %). `NaN` if an input is not finite.
pub fn vincenty_distance_m(lat1: f64, lon1: f64, lat2: f64, lon2: f64) -> f64 {
    if !(lat1.is_finite() && lon1.is_finite() && lat2.is_finite() && lon2.is_finite()) {
        return f64::NAN;
    }
    let (a, b, f) = (WGS84_A, WGS84_B, WGS84_F);
    let l = (lon2 - lon1).to_radians();
    let u1 = ((1.0 - f) * lat1.to_radians().tan()).atan();
    let u2 = ((1.0 - f) * lat2.to_radians().tan()).atan();
    let (sin_u1, cos_u1) = u1.sin_cos();
    let (sin_u2, cos_u2) = u2.sin_cos();
    let mut lambda = l;
    for _ in 0..200 {
        let (sin_l, cos_l) = lambda.sin_cos();
        let sin_sigma = ((cos_u2 * sin_l).powi(2) + (cos_u1 * sin_u2 - sin_u1 * cos_u2 * cos_l).powi(2)).sqrt();
        if sin_sigma == 0.0 {
            return 0.0; // coincident points
        }
        let cos_sigma = sin_u1 * sin_u2 + cos_u1 * cos_u2 * cos_l;
        let sigma = sin_sigma.atan2(cos_sigma);
        let sin_alpha = cos_u1 * cos_u2 * sin_l / sin_sigma;
        let cos2_alpha = 1.0 - sin_alpha * sin_alpha;
        let cos_2sm = if cos2_alpha != 0.0 { cos_sigma - 2.0 * sin_u1 * sin_u2 / cos2_alpha } else { 0.0 };
        let c = f / 16.0 * cos2_alpha * (4.0 + f * (4.0 - 3.0 * cos2_alpha));
        let prev = lambda;
        lambda = l
            + (1.0 - c)
                * f
                * sin_alpha
                * (sigma + c * sin_sigma * (cos_2sm + c * cos_sigma * (-1.0 + 2.0 * cos_2sm * cos_2sm)));
        if (lambda - prev).abs() < 1e-12 {
            let u_sq = cos2_alpha * (a * a - b * b) / (b * b);
            let ca = 1.0 + u_sq / 16384.0 * (4096.0 + u_sq * (-768.0 + u_sq * (320.0 - 175.0 * u_sq)));
            let cb = u_sq / 1024.0 * (256.0 + u_sq * (-128.0 + u_sq * (74.0 - 47.0 * u_sq)));
            let delta_sigma = cb
                * sin_sigma
                * (cos_2sm
                    + cb / 4.0
                        * (cos_sigma * (-1.0 + 2.0 * cos_2sm * cos_2sm)
                            - cb / 6.0
                                * cos_2sm
                                * (-3.0 + 4.0 * sin_sigma * sin_sigma)
                                * (-3.0 + 4.0 * cos_2sm * cos_2sm)));
            return b * ca * (sigma - delta_sigma);
        }
    }
    haversine_m(lat1, lon1, lat2, lon2)
}

/// Great-circle distance on a sphere of the mean Earth radius (fallback).
fn haversine_m(lat1: f64, lon1: f64, lat2: f64, lon2: f64) -> f64 {
    let (p1, p2) = (lat1.to_radians(), lat2.to_radians());
    let dp = p2 - p1;
    let dl = (lon2 - lon1).to_radians();
    let h = (dp / 2.0).sin().powi(2) + p1.cos() * p2.cos() * (dl / 2.0).sin().powi(2);
    2.0 * MEAN_RADIUS_M * h.sqrt().min(1.0).asin()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_degree_of_latitude_at_45_is_about_111132_m() {
        let f = EquirectangularFrame::new(45.0, 0.0);
        let (_, per_lat) = f.metres_per_degree();
        // 111132.92 - 559.82 cos 2φ + 1.175 cos 4φ at 45 degrees
        assert!((per_lat - 111_131.75).abs() < 0.05, "{per_lat}");
        let d = vincenty_distance_m(44.5, 0.0, 45.5, 0.0);
        assert!((d - 111_131.75).abs() < 0.05, "{d}");
        // one degree of longitude on the equator: a * pi / 180
        let e = vincenty_distance_m(0.0, 0.0, 0.0, 1.0);
        assert!((e - 111_319.49).abs() < 0.01, "{e}");
    }

    #[test]
    fn vincenty_matches_a_known_geodesic() {
        // Flinders Peak -> Buninyong (Vincenty 1975 / Geoscience Australia): 54972.271 m
        let d = vincenty_distance_m(
            -(37.0 + 57.0 / 60.0 + 3.72030 / 3600.0),
            144.0 + 25.0 / 60.0 + 29.52440 / 3600.0,
            -(37.0 + 39.0 / 60.0 + 10.15610 / 3600.0),
            143.0 + 55.0 / 60.0 + 35.38390 / 3600.0,
        );
        assert!((d - 54_972.271).abs() < 0.01, "{d}");
        assert_eq!(vincenty_distance_m(10.0, 20.0, 10.0, 20.0), 0.0);
        // nearly antipodal: the fallback is still about half the circumference
        let anti = vincenty_distance_m(0.0, 0.0, 0.5, 179.7);
        assert!(anti > 19_900_000.0 && anti < 20_100_000.0, "{anti}");
        assert!(vincenty_distance_m(f64::NAN, 0.0, 0.0, 0.0).is_nan());
    }

    #[test]
    fn forward_inverse_round_trip() {
        let f = EquirectangularFrame::new(36.34, -84.21);
        for (lon, lat) in [(-84.21, 36.34), (-84.25, 36.30), (-84.1, 36.5), (-85.0, 35.0)] {
            let p = f.forward(lon, lat);
            let (lon2, lat2) = f.inverse(p);
            assert!((lon - lon2).abs() < 1e-12 && (lat - lat2).abs() < 1e-12);
        }
        assert_eq!(f.forward(-84.21, 36.34), Point2::new(0.0, 0.0));
    }

    #[test]
    fn max_error_is_small_for_a_small_extent_and_grows() {
        let f = EquirectangularFrame::new(36.34, -84.21);
        let small = f.max_error_m((-84.25, -84.17), (36.32, 36.36), 9);
        assert!(small < 0.5, "{small}");
        let large = f.max_error_m((-86.21, -82.21), (34.34, 38.34), 9);
        assert!(large > small && large < 2_000.0, "{large}");
    }
}
