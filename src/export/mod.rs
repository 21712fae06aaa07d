//! Exports of a plan: tracks for the tools UAVs fly with, derived layers, pictures.
//!
//! Every function here is pure: it takes a [`PlanResult`] (and the terrain's
//! [`Georef`], planning space or mission where needed) and returns the file's
//! contents as a `String` or bytes. The caller (the HTTP routes, the `reproduce`
//! command) decides where they go.
//!
//! | module | what |
//! |---|---|
//! | [`geojson`] | `tracks.geojson`: RFC 7946, one `LineString` Z per UAV with per-point times |
//! | [`geojson`] | `tracks.planar.json`: the same collection in the terrain's planar frame (not GeoJSON) |
//! | [`kml`] | `tracks.kml`: one placemark per UAV, absolute altitudes |
//! | [`qgc`] | QGroundControl `.plan` and `QGC WPL 110` waypoint lists per UAV |
//! | [`geoid`] | the EGM96 geoid undulation, for GeoJSON's ellipsoidal heights |
//! | [`layers`] | fused terrain, minimum threat surface, point threat field as ESRI ASCII |
//! | [`render`] | the map as SVG (and PNG rendered from it) |
//!
//! # Positions on Earth
//! Tracks are planned in the terrain's planar frame (metres, x east, y north). Every
//! exported longitude and latitude is [`Georef::lat_lon_of`] of the planar point
//! ([`lat_lon`]), the same conversion that gives the result's track points their
//! `lat` and `lon`: the exports and the result agree, and they are as exact as that
//! conversion. A terrain without a position on Earth has no WGS 84 export
//! ([`ExportError::NoGeodeticOrigin`]).
//!
//! # Heights and their datum
//! Track altitudes are the planning surface `S`, on the DEM's vertical datum: mean
//! sea level for the usual DEMs (SRTM, Copernicus, national grids). KML
//! (`altitudeMode absolute`) and the QGC plans (`MAV_FRAME_GLOBAL`) take heights
//! above mean sea level and write them unchanged. GeoJSON (RFC 7946) takes heights
//! above the WGS 84 ellipsoid: it writes `H + N`, `N` the EGM96 geoid undulation
//! ([`geoid`]).

pub mod geoid;
pub mod geojson;
pub mod kml;
pub mod layers;
pub mod qgc;
pub mod render;

use crate::planning::coordination::CoordinationState;
use crate::planning::result::{PlanResult, Track, TrackPoint};
use crate::terrain::grid::{Georef, GridError, Point2};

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

/// The WGS 84 `(lat_deg, lon_deg)` of a track point: [`Georef::lat_lon_of`] of its
/// planar point (the one conversion every export uses).
///
/// # Errors
/// [`ExportError::NoGeodeticOrigin`] when the terrain has no position on Earth.
pub fn lat_lon(georef: &Georef, p: &TrackPoint) -> Result<(f64, f64), ExportError> {
    georef.lat_lon_of(p.planar()).ok_or(ExportError::NoGeodeticOrigin)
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
        TrackPoint { x, y, z, lat: None, lon: None, agl_m: 0.0, t_s: 0.0 }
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
}
