//! Exports of a plan: tracks for the tools UAVs fly with, derived layers, pictures.
//!
//! Every function here is pure: it takes a [`PlanResult`] (and the terrain's
//! [`Georef`], planning space or mission where needed) and returns the file's
//! contents as a `String` or bytes. The caller (the HTTP routes, the `reproduce`
//! command) decides where they go.
//!
//! | module | what |
//! |---|---|
//! | [`geojson`] | `tracks.geojson`: one `LineString` Z per UAV with per-point times |
//! | [`kml`] | `tracks.kml`: one placemark per UAV, absolute altitudes |
//! | [`qgc`] | QGroundControl `.plan` and `QGC WPL 110` waypoint lists per UAV |
//! | [`layers`] | fused terrain, minimum threat surface, point threat field as ESRI ASCII |
//! | [`render`] | the map as SVG (and PNG rendered from it) |
//!
//! # Geodetic coordinates: the local tangent plane
//! Tracks are planned in the terrain's planar frame (metres, x east, y north). A
//! terrain may carry a geodetic anchor ([`Georef::geodetic_anchor`]): a planar point
//! `(xa, ya)` and its WGS 84 position `(lat0, lon0)`. Planar points are turned into
//! longitude and latitude with the local equirectangular frame about the anchor
//! ([`EquirectangularFrame`]): `lon = lon0 + (x - xa) / (N(lat0) cos lat0)`,
//! `lat = lat0 + (y - ya) / M(lat0)` (radians; `M`, `N` the WGS 84 radii of
//! curvature at `lat0`). This is the first-order local tangent plane: exact at the
//! anchor, with a distance error that grows with the square of the distance from it
//! (measured at 45 degrees latitude with the anchor at a corner of a square extent:
//! 0.05 m over 1 km, 8.7 m over the paper terrain's 12.6 km, 138 m over 50 km; an
//! anchor at the centre, as for a terrain that came geographic or an upload with
//! `anchor=center`, quarters the error).
//! For a terrain given in a projected CRS (UTM, a national grid) the planar frame is
//! taken to be true scale with y pointing to true north. That frame's own distortion
//! is not in the reported figure: a UTM grid's scale is off by 0.04 % to 0.1 %
//! (4 to 10 m over 10 km) and its grid north is turned from true north by the grid
//! convergence, about `(lon - lon_cm) sin(lat)` (0.67 degrees for the test fixture
//! in zone 16N, 12 m of offset per km from the anchor; against PROJ the fixture's
//! exported positions are off by up to 90 m from a corner anchor, 46 m from the
//! centre).
//! The error reported ([`TangentPlane::max_error_m`]) is, for a terrain that came in
//! geographic coordinates, the one its projection measured over the whole terrain
//! ([`Projection::max_error_m`]); for an anchor given at upload it is measured the
//! same way ([`EquirectangularFrame::max_error_m`], a 9 x 9 lattice against
//! Vincenty's ellipsoidal distance) over the extent passed to
//! [`TangentPlane::new`]: the terrain's with [`TangentPlane::for_terrain`], the
//! exported tracks' bounding box (and the anchor) when only the georeference is at
//! hand, as in the track exports.
//! Altitudes are the planning surface `S`, on the terrain's own vertical datum,
//! which for the usual DEMs (SRTM, Copernicus) is mean sea level: they are written
//! as AMSL / absolute altitudes unchanged.

pub mod geojson;
pub mod kml;
pub mod layers;
pub mod qgc;
pub mod render;

use crate::planning::coordination::CoordinationState;
use crate::planning::result::{PlanResult, Track, TrackPoint};
use crate::terrain::geo::EquirectangularFrame;
use crate::terrain::grid::{Georef, Grid, GridError, Point2, Projection};

/// Why an export cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExportError {
    /// The export needs longitude and latitude, and the terrain has no geodetic
    /// anchor (the HTTP layer answers `422` with code `no_geodetic_origin`).
    #[error("the terrain has no geodetic position; give one at upload (POST /v1/terrains?lat=..&lon=..)")]
    NoGeodeticOrigin,
    /// No track of the result belongs to this UAV.
    #[error("the result has no UAV {uav_id:?}")]
    UnknownUav {
        /// The id asked for.
        uav_id: String,
    },
    /// A derived layer could not be built (never for a checked terrain).
    #[error("layer: {0}")]
    Layer(#[from] GridError),
    /// The SVG could not be rasterised.
    #[error("render: {0}")]
    Render(String),
    /// The caller's cancel flag was set (the HTTP layer sets it at its export
    /// deadline).
    #[error("canceled")]
    Canceled,
}

impl From<crate::planning::control::Canceled> for ExportError {
    fn from(_: crate::planning::control::Canceled) -> Self {
        ExportError::Canceled
    }
}

/// The conversion from the terrain's planar frame to WGS 84 (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TangentPlane {
    /// The frame about the anchor's geodetic position (its planar `(0, 0)` is the
    /// anchor).
    pub frame: EquirectangularFrame,
    /// The anchor's point in the terrain's planar frame, metres.
    pub anchor: Point2,
    /// The largest distance error of the frame over the extent it is used on, metres.
    pub max_error_m: f64,
}

impl TangentPlane {
    /// Builds the conversion for points inside a planar extent.
    ///
    /// # Arguments
    /// * `georef` - the terrain's georeference.
    /// * `lo`, `hi` - the south-west and north-east corners of the extent, metres
    ///   (only used to measure the error when the terrain was not projected on load).
    ///
    /// # Returns
    /// `None` when the georeference has no geodetic anchor.
    ///
    /// Complexity: O(1) (81 geodesics when the error is measured).
    pub fn new(georef: &Georef, lo: Point2, hi: Point2) -> Option<TangentPlane> {
        let anchor = georef.geodetic_anchor?;
        let frame = EquirectangularFrame::new(anchor.lat_deg, anchor.lon_deg);
        let anchor = anchor.planar();
        let max_error_m = match &georef.projection {
            Some(Projection { max_error_m, .. }) => *max_error_m,
            None => {
                let (lon_a, lat_a) = frame.inverse(Point2::from(lo - anchor));
                let (lon_b, lat_b) = frame.inverse(Point2::from(hi - anchor));
                frame.max_error_m((lon_a.min(lon_b), lon_a.max(lon_b)), (lat_a.min(lat_b), lat_a.max(lat_b)), 9)
            }
        };
        Some(TangentPlane { frame, anchor, max_error_m })
    }

    /// The conversion over a whole terrain (its error measured over its extent).
    ///
    /// # Returns
    /// `None` when the terrain has no geodetic anchor.
    pub fn for_terrain(terrain: &Grid) -> Option<TangentPlane> {
        TangentPlane::new(&terrain.georef, terrain.origin(), terrain.far_corner())
    }

    /// The conversion over the bounding box of a result's tracks and the anchor.
    ///
    /// # Returns
    /// `None` when the georeference has no geodetic anchor.
    pub fn for_result(georef: &Georef, result: &PlanResult) -> Option<TangentPlane> {
        let anchor = georef.geodetic_anchor?.planar();
        let (mut lo, mut hi) = (anchor, anchor);
        for p in result.tracks.iter().flat_map(|t| &t.points) {
            lo = Point2::new(lo.x.min(p.x), lo.y.min(p.y));
            hi = Point2::new(hi.x.max(p.x), hi.y.max(p.y));
        }
        TangentPlane::new(georef, lo, hi)
    }

    /// `(lon_deg, lat_deg)` of a planar point.
    pub fn lon_lat(&self, x: f64, y: f64) -> (f64, f64) {
        self.frame.inverse(Point2::new(x - self.anchor.x, y - self.anchor.y))
    }

    /// The planar point of a geodetic position (inverse of [`lon_lat`](Self::lon_lat)).
    pub fn planar(&self, lon_deg: f64, lat_deg: f64) -> Point2 {
        let p = self.frame.forward(lon_deg, lat_deg);
        Point2::new(p.x + self.anchor.x, p.y + self.anchor.y)
    }
}

/// How fast a UAV flies its track in an export, and where that speed comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightTiming {
    /// The speed, m/s.
    pub speed_mps: f64,
    /// The arrival time at the target, seconds after the common start.
    pub arrival_time_s: f64,
    /// `true` when the coordination set the speed; `false` when it was infeasible
    /// and the UAV's maximum speed (`length / earliest arrival`) is used instead.
    pub coordinated: bool,
}

/// The track of one UAV, or [`ExportError::UnknownUav`].
///
/// # Errors
/// [`ExportError::UnknownUav`].
pub fn track_of<'r>(result: &'r PlanResult, uav_id: &str) -> Result<&'r Track, ExportError> {
    result
        .tracks
        .iter()
        .find(|t| t.uav_id == uav_id)
        .ok_or_else(|| ExportError::UnknownUav { uav_id: uav_id.to_string() })
}

/// The speed and arrival time of a track: the coordinated ones, or (infeasible or
/// missing coordination) the UAV's maximum speed, read back from its window
/// (`vmax = L / window.min`).
pub fn flight_timing(result: &PlanResult, track: &Track) -> FlightTiming {
    let arrival = result.coordination.arrivals.iter().find(|a| a.uav_id == track.uav_id);
    if result.coordination.state != CoordinationState::Infeasible
        && let Some(a) = arrival
        && let (Some(t), Some(v)) = (a.arrival_time_s, a.speed_mps)
    {
        return FlightTiming { speed_mps: v, arrival_time_s: t, coordinated: true };
    }
    let earliest = arrival.map(|a| a.window_s.min).filter(|t| *t > 0.0);
    // Without a window (never for a planned result) fall back to the default vmax.
    let speed_mps = earliest.map_or(crate::planning::coordination::default_speed_range().max, |t| track.length_m / t);
    FlightTiming { speed_mps, arrival_time_s: track.length_m / speed_mps, coordinated: false }
}

/// Cumulative 3D distance along the points, metres (`0` at the first).
pub fn cumulative_length(points: &[TrackPoint]) -> Vec<f64> {
    let mut out = Vec::with_capacity(points.len());
    let mut s = 0.0;
    for (i, p) in points.iter().enumerate() {
        if i > 0 {
            let q = &points[i - 1];
            s += ((p.x - q.x).powi(2) + (p.y - q.y).powi(2) + (p.z - q.z).powi(2)).sqrt();
        }
        out.push(s);
    }
    out
}

/// The time at every track point, seconds: cumulative 3D distance over the speed,
/// scaled so the last point is reached exactly at `timing.arrival_time_s`.
///
/// Strictly increasing when consecutive points differ (tracks never repeat a point).
pub fn point_times(points: &[TrackPoint], timing: &FlightTiming) -> Vec<f64> {
    let cum = cumulative_length(points);
    let total = cum.last().copied().unwrap_or(0.0);
    if total <= 0.0 {
        return vec![0.0; points.len()];
    }
    cum.iter().map(|s| if *s == total { timing.arrival_time_s } else { s / total * timing.arrival_time_s }).collect()
}

/// Thins a dense grid track to the waypoints an autopilot flies straight between.
///
/// 1. Horizontal turn points: the first and last points and every interior point
///    where the heading changes. A point is dropped when it lies on the straight
///    line from the last kept point to the next point, going forward: the sine of
///    the angle between the two horizontal legs is at most `1e-9` (the grid's
///    exactly collinear runs) and they point the same way.
/// 2. Altitude: on each straight horizontal leg the track still climbs and dives
///    with the surface, so the vertices of the upper convex hull of the leg's
///    altitude profile (altitude over distance along the leg) are kept too. Flying
///    straight between consecutive kept points is then never lower than the
///    planned track at any dropped point, and never steeper than its steepest
///    segment (a hull chord's slope is an average of the slopes under it).
///
/// Complexity: O(points).
pub fn turn_points(points: &[TrackPoint]) -> Vec<TrackPoint> {
    const SIN_TOLERANCE: f64 = 1e-9;
    if points.len() <= 2 {
        return points.to_vec();
    }
    let h = |a: &TrackPoint, b: &TrackPoint| Point2::new(b.x - a.x, b.y - a.y);
    let mut corners = vec![0usize];
    for i in 1..points.len() - 1 {
        let last = &points[corners[corners.len() - 1]];
        let (u, w) = (h(last, &points[i]), h(&points[i], &points[i + 1]));
        let scale = u.norm() * w.norm();
        let straight = scale > 0.0 && (u.x * w.y - u.y * w.x).abs() <= SIN_TOLERANCE * scale && u.dot(&w) > 0.0;
        if !straight {
            corners.push(i);
        }
    }
    corners.push(points.len() - 1);
    let mut kept = vec![points[0]];
    for leg in corners.windows(2) {
        let (a, b) = (leg[0], leg[1]);
        // Upper hull of (distance from the leg's start, z), monotone chain.
        let mut hull: Vec<(f64, usize)> = Vec::new();
        for (i, p) in points.iter().enumerate().take(b + 1).skip(a) {
            let s = h(&points[a], p).norm();
            while hull.len() >= 2 {
                let (s1, i1) = hull[hull.len() - 2];
                let (s2, i2) = hull[hull.len() - 1];
                let (z1, z2) = (points[i1].z, points[i2].z);
                // Drop the middle vertex when it is on or below the chord from 1 to p.
                if (s2 - s1) * (p.z - z1) - (z2 - z1) * (s - s1) >= 0.0 {
                    hull.pop();
                } else {
                    break;
                }
            }
            hull.push((s, i));
        }
        kept.extend(hull.iter().skip(1).map(|&(_, i)| points[i]));
    }
    kept
}

/// Escapes text for XML content and attribute values.
pub fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tp(x: f64, y: f64, z: f64) -> TrackPoint {
        TrackPoint { x, y, z, agl_m: 0.0 }
    }

    #[test]
    fn turn_points_drop_exactly_collinear_points_only() {
        let pts = [tp(0.0, 0.0, 0.0), tp(1.0, 0.0, 0.0), tp(2.0, 0.0, 0.0), tp(3.0, 1.0, 0.0), tp(4.0, 2.0, 1.0)];
        let kept = turn_points(&pts);
        assert_eq!(kept, vec![pts[0], pts[2], pts[4]]);
        // a bump on a straight leg is kept, a dip is flown over
        let bump = [tp(0.0, 0.0, 0.0), tp(1.0, 0.0, 5.0), tp(2.0, 0.0, 0.0), tp(3.0, 0.0, -5.0), tp(4.0, 0.0, 0.0)];
        assert_eq!(turn_points(&bump), vec![bump[0], bump[1], bump[4]]);
        // a reversal is a turn
        let back = [tp(0.0, 0.0, 0.0), tp(2.0, 0.0, 0.0), tp(1.0, 0.0, 0.0)];
        assert_eq!(turn_points(&back).len(), 3);
    }

    #[test]
    fn a_given_anchor_measures_its_error_over_the_extent() {
        let anchor = crate::terrain::grid::GeodeticAnchor { x_m: 0.0, y_m: 0.0, lat_deg: 45.0, lon_deg: 7.0 };
        let georef = Georef { geodetic_anchor: Some(anchor), ..Georef::default() };
        let small = TangentPlane::new(&georef, Point2::new(0.0, 0.0), Point2::new(1000.0, 1000.0)).unwrap();
        let large = TangentPlane::new(&georef, Point2::new(0.0, 0.0), Point2::new(50_000.0, 50_000.0)).unwrap();
        let paper = TangentPlane::new(&georef, Point2::new(0.0, 0.0), Point2::new(12_600.0, 12_600.0)).unwrap();
        eprintln!(
            "errors: 1 km {} m, 12.6 km {} m, 50 km {} m",
            small.max_error_m, paper.max_error_m, large.max_error_m
        );
        assert!(small.max_error_m < 0.1 && paper.max_error_m > small.max_error_m, "{small:?} {paper:?}");
        assert!(large.max_error_m > paper.max_error_m, "{paper:?} {large:?}");
        assert!(TangentPlane::new(&Georef::default(), Point2::new(0.0, 0.0), Point2::new(1.0, 1.0)).is_none());
    }

    #[test]
    fn an_anchor_off_the_planar_origin_moves_the_frame_with_it() {
        // a UTM-like terrain: the same geometry 400 km east and 4,060 km north
        let (lat, lon) = (36.68, -88.12);
        let at = |x_m, y_m| {
            let anchor = crate::terrain::grid::GeodeticAnchor { x_m, y_m, lat_deg: lat, lon_deg: lon };
            Georef { geodetic_anchor: Some(anchor), ..Georef::default() }
        };
        let near = TangentPlane::new(&at(0.0, 0.0), Point2::new(0.0, 0.0), Point2::new(6570.0, 4590.0)).unwrap();
        let (x0, y0) = (400_000.0, 4_060_000.0);
        let far = TangentPlane::new(&at(x0, y0), Point2::new(x0, y0), Point2::new(x0 + 6570.0, y0 + 4590.0)).unwrap();
        assert_eq!(far.lon_lat(x0, y0), (lon, lat), "exact at the anchor");
        for (dx, dy) in [(0.0, 0.0), (6570.0, 0.0), (0.0, 4590.0), (3210.5, 1234.25)] {
            let (a, b) = (near.lon_lat(dx, dy), far.lon_lat(x0 + dx, y0 + dy));
            assert!((a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12, "{a:?} {b:?}");
            let back = far.planar(b.0, b.1);
            assert!((back.x - x0 - dx).abs() < 1e-6 && (back.y - y0 - dy).abs() < 1e-6, "{back:?}");
        }
        assert!((near.max_error_m - far.max_error_m).abs() < 1e-9, "{near:?} {far:?}");
        assert!(far.max_error_m > 0.0 && far.max_error_m < 2.0, "{far:?}");
    }
}
