//! Exports of a plan: tracks for the tools UAVs fly with, derived layers, pictures.
//!
//! Every function here is pure: it takes a [`PlanResult`] (and the terrain's
//! [`Georef`], planning space or mission where needed) and returns the file's
//! contents as a `String` or bytes. The caller (the HTTP routes, the `reproduce`
//! command) decides where they go.
//!
//! | module | what |
//! |---|---|
//! | [`geojson`] | `tracks.geojson`: RFC 7946, one `LineString` Z per UAV with per-point times, one ring per holding orbit |
//! | [`geojson`] | `tracks.planar.json`: the same collection in the terrain's planar frame (not GeoJSON) |
//! | [`kml`] | `tracks.kml`: one placemark per UAV (and per holding orbit), absolute altitudes |
//! | [`qgc`] | QGroundControl `.plan` and `QGC WPL 110` waypoint lists per UAV: take-off, speed, the route, holding, end action, geofence |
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

pub mod areas;
pub mod geoid;
pub mod geojson;
pub mod kml;
pub mod layers;
pub mod qgc;
pub mod render;

use crate::planning::coordination::CoordinationState;
use crate::planning::result::{HoldingPattern, PlanResult, Track, TrackPoint};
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
    /// The track has no points or no route (never for a planned result).
    #[error("the track of UAV {uav_id:?} has no points or no route")]
    EmptyTrack {
        /// Whose track.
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
    /// The speed, m/s: the track's `speed_mps`.
    pub speed_mps: f64,
    /// When the UAV reaches the target, seconds from the mission's time zero: the
    /// `t_s` of the track's last point (launch time and holding included).
    pub arrival_time_s: f64,
    /// `true` when the coordination set the speed; `false` when it was infeasible
    /// and the track flies at the UAV's maximum speed.
    pub coordinated: bool,
}

impl FlightTiming {
    /// `"coordination"`, or `"max_speed_coordination_infeasible"`.
    pub fn speed_source(&self) -> &'static str {
        if self.coordinated { "coordination" } else { "max_speed_coordination_infeasible" }
    }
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

/// The speed and arrival of a track as the fleet stage timed it: `track.speed_mps`
/// and the last point's `t_s`; coordinated unless the coordination is infeasible or
/// gives this UAV no speed.
pub fn flight_timing(result: &PlanResult, track: &Track) -> FlightTiming {
    let arrival = result.coordination.arrivals.iter().find(|a| a.uav_id == track.uav_id);
    let coordinated = result.coordination.state != CoordinationState::Infeasible
        && arrival.is_some_and(|a| a.speed_mps.is_some() && a.arrival_time_s.is_some());
    let arrival_time_s = track.points.last().map_or(track.launch_time_s, |p| p.t_s);
    FlightTiming { speed_mps: track.speed_mps, arrival_time_s, coordinated }
}

/// Segments of the ring [`holding_ring`] draws.
pub const HOLDING_RING_SEGMENTS: usize = 72;

/// The orbit of a holding pattern as a closed planar ring: `HOLDING_RING_SEGMENTS + 1`
/// points on the circle of `radius_m` around the centre, the first repeated last.
pub fn holding_ring(h: &HoldingPattern) -> Vec<Point2> {
    (0..=HOLDING_RING_SEGMENTS)
        .map(|k| {
            let a = std::f64::consts::TAU * (k % HOLDING_RING_SEGMENTS) as f64 / HOLDING_RING_SEGMENTS as f64;
            Point2::new(h.center.x + h.radius_m * a.cos(), h.center.y + h.radius_m * a.sin())
        })
        .collect()
}

/// The WGS 84 `(lat_deg, lon_deg)` of a planar point.
///
/// # Errors
/// [`ExportError::NoGeodeticOrigin`] when the terrain has no position on Earth.
pub fn lat_lon_at(georef: &Georef, p: Point2) -> Result<(f64, f64), ExportError> {
    georef.lat_lon_of(p).ok_or(ExportError::NoGeodeticOrigin)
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
