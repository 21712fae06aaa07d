//! The mission items of one UAV, in flight order: the one list both the `.plan`
//! and the WPL text write (see [`super`] for what each item holds).

use crate::export::{ExportError, lat_lon, lat_lon_at};
use crate::planning::fleet::timing::orbit_turns_left;
use crate::planning::mission::EndAction;
use crate::planning::result::{HoldingPattern, RoutePoint, Track};
use crate::terrain::grid::{Georef, Grid, Point2};

/// `MAV_CMD_NAV_WAYPOINT`.
pub const NAV_WAYPOINT: u32 = 16;
/// `MAV_CMD_NAV_LOITER_UNLIM`.
pub const NAV_LOITER_UNLIM: u32 = 17;
/// `MAV_CMD_NAV_LOITER_TIME`.
pub const NAV_LOITER_TIME: u32 = 19;
/// `MAV_CMD_NAV_RETURN_TO_LAUNCH`.
pub const NAV_RETURN_TO_LAUNCH: u32 = 20;
/// `MAV_CMD_NAV_LAND`.
pub const NAV_LAND: u32 = 21;
/// `MAV_CMD_NAV_TAKEOFF`.
pub const NAV_TAKEOFF: u32 = 22;
/// `MAV_CMD_DO_CHANGE_SPEED`.
pub const DO_CHANGE_SPEED: u32 = 178;
/// `MAV_FRAME_GLOBAL`: WGS 84 latitude and longitude, altitude above mean sea level.
pub const FRAME_GLOBAL: u32 = 0;
/// `MAV_FRAME_MISSION`: for commands that are not positions.
pub const FRAME_MISSION: u32 = 2;
/// `MAV_FRAME_GLOBAL_RELATIVE_ALT`: altitude above home.
pub const FRAME_GLOBAL_RELATIVE_ALT: u32 = 3;
/// `MAV_FRAME_GLOBAL_TERRAIN_ALT`: altitude above the terrain under the point.
pub const FRAME_GLOBAL_TERRAIN_ALT: u32 = 10;

/// The altitude frame the positions of a mission are written in (`?altitude=`).
#[derive(Debug, Clone, Copy)]
pub enum AltitudeFrame<'a> {
    /// Above mean sea level (the DEM's datum), `MAV_FRAME_GLOBAL`.
    Amsl,
    /// Above home (the ground at the start), `MAV_FRAME_GLOBAL_RELATIVE_ALT`.
    Relative,
    /// Above the DEM under each point (the raw terrain, bilinear), for autopilots
    /// that follow terrain, `MAV_FRAME_GLOBAL_TERRAIN_ALT`.
    Terrain(&'a Grid),
}

impl AltitudeFrame<'_> {
    /// Its name in `?altitude=` and in the plan's `uav_planner.altitude_frame`.
    pub fn name(&self) -> &'static str {
        match self {
            AltitudeFrame::Amsl => "amsl",
            AltitudeFrame::Relative => "relative",
            AltitudeFrame::Terrain(_) => "terrain",
        }
    }

    /// Its `MAV_FRAME`.
    pub fn mav_frame(&self) -> u32 {
        match self {
            AltitudeFrame::Amsl => FRAME_GLOBAL,
            AltitudeFrame::Relative => FRAME_GLOBAL_RELATIVE_ALT,
            AltitudeFrame::Terrain(_) => FRAME_GLOBAL_TERRAIN_ALT,
        }
    }

    /// Its QGC `AltitudeMode` (1 relative, 2 absolute, 4 terrain frame).
    pub fn qgc_mode(&self) -> u32 {
        match self {
            AltitudeFrame::Amsl => 2,
            AltitudeFrame::Relative => 1,
            AltitudeFrame::Terrain(_) => 4,
        }
    }

    /// The altitude `z` (metres AMSL) of the point `at` in this frame, home's ground
    /// being `home_m` AMSL; in the terrain frame the DEM under `at`, or `fallback_m`
    /// (the ground under the nearest track point) where the DEM has no data.
    fn altitude(&self, z: f64, at: Point2, home_m: f64, fallback_m: f64) -> f64 {
        match self {
            AltitudeFrame::Amsl => z,
            AltitudeFrame::Relative => z - home_m,
            AltitudeFrame::Terrain(dem) => z - dem.sample(at).unwrap_or(fallback_m),
        }
    }
}
/// `DO_CHANGE_SPEED` speed type 0: airspeed (what a fixed-wing autopilot holds;
/// the tracks' `speed_mps` are airspeeds, in calm air also the ground speeds).
pub const SPEED_TYPE_AIRSPEED: f64 = 0.0;
/// Take-off pitch written in `param1` of the take-off item, degrees (fixed wing).
pub const TAKEOFF_PITCH_DEG: f64 = 15.0;

/// One MAVLink mission item (`MISSION_ITEM_INT` without its sequence number).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MissionItem {
    /// `MAV_CMD`.
    pub command: u32,
    /// `MAV_FRAME`.
    pub frame: u32,
    /// `param1..param4`, latitude, longitude, altitude (`NaN` = unchanged/unset).
    pub params: [f64; 7],
}

impl MissionItem {
    /// Whether the item is a position (a global frame: AMSL, relative or terrain).
    pub fn is_position(&self) -> bool {
        matches!(self.frame, FRAME_GLOBAL | FRAME_GLOBAL_RELATIVE_ALT | FRAME_GLOBAL_TERRAIN_ALT)
    }
}

/// Where the UAV is on the ground before take-off: `(lat, lon, alt)` of the first
/// track point, `alt` the raw DEM height there (`z - agl_m`, above mean sea level).
///
/// # Errors
/// [`ExportError::NoGeodeticOrigin`], [`ExportError::EmptyTrack`].
pub fn home(track: &Track, georef: &Georef) -> Result<(f64, f64, f64), ExportError> {
    let first = track.points.first().ok_or_else(|| ExportError::EmptyTrack { uav_id: track.uav_id.clone() })?;
    let (lat, lon) = lat_lon(georef, first)?;
    Ok((lat, lon, first.z - first.agl_m))
}

/// The signed pass radius of route point `i`: its `turn_radius_m`, positive for a
/// clockwise (right) turn, negative for a counter-clockwise (left) one, as MAVLink
/// defines `param3` of `NAV_WAYPOINT`; `0` at the ends and where it does not turn.
pub fn pass_radius(route: &[RoutePoint], i: usize) -> f64 {
    let Some(r) = route[i].turn_radius_m else { return 0.0 };
    if i == 0 || i + 1 >= route.len() {
        return 0.0;
    }
    let (a, b, c) = (&route[i - 1], &route[i], &route[i + 1]);
    let cross = (b.x - a.x) * (c.y - b.y) - (b.y - a.y) * (c.x - b.x);
    if cross < 0.0 {
        r
    } else if cross > 0.0 {
        -r
    } else {
        0.0
    }
}

fn at(georef: &Georef, x: f64, y: f64) -> Result<(f64, f64), ExportError> {
    lat_lon_at(georef, Point2::new(x, y))
}

/// Every mission item of a track, in flight order: take-off, speed change, one
/// waypoint per route point after the start with the loiter of the holding pattern
/// inserted after the last route point at or before `holding.at_point`, the end
/// action; every position's altitude in `frame`.
///
/// # Errors
/// [`ExportError::NoGeodeticOrigin`], [`ExportError::EmptyTrack`].
///
/// Complexity: O(route points).
pub fn mission_items(track: &Track, georef: &Georef, frame: AltitudeFrame) -> Result<Vec<MissionItem>, ExportError> {
    let route = &track.route;
    let (Some(start), Some(first), Some(last)) = (route.first(), track.points.first(), track.points.last()) else {
        return Err(ExportError::EmptyTrack { uav_id: track.uav_id.clone() });
    };
    let home_m = first.z - first.agl_m;
    let ground_near = |i: usize| track.points.get(i).map_or(home_m, |p| p.z - p.agl_m);
    let alt = |z: f64, x: f64, y: f64, near: usize| frame.altitude(z, Point2::new(x, y), home_m, ground_near(near));
    let position = |command: u32, params: [f64; 4], (x, y, z, near): (f64, f64, f64, usize)| {
        let (lat, lon) = at(georef, x, y)?;
        let [p1, p2, p3, p4] = params;
        Ok(MissionItem { command, frame: frame.mav_frame(), params: [p1, p2, p3, p4, lat, lon, alt(z, x, y, near)] })
    };
    let mut items = vec![
        position(NAV_TAKEOFF, [TAKEOFF_PITCH_DEG, 0.0, 0.0, f64::NAN], (start.x, start.y, start.z, 0))?,
        MissionItem {
            command: DO_CHANGE_SPEED,
            frame: FRAME_MISSION,
            params: [SPEED_TYPE_AIRSPEED, track.speed_mps, -1.0, 0.0, 0.0, 0.0, 0.0],
        },
    ];
    let mut holding = track.holding;
    for (i, p) in route.iter().enumerate().skip(1) {
        if let Some(h) = holding.filter(|h| p.at_point > h.at_point) {
            hold_items(&mut items, track, &h, &|h| {
                position(NAV_LOITER_TIME, [0.0; 4], (h.center.x, h.center.y, h.z, h.at_point))
            })?;
            holding = None;
        }
        items.push(position(NAV_WAYPOINT, [0.0, 0.0, pass_radius(route, i), f64::NAN], (p.x, p.y, p.z, p.at_point))?);
    }
    if let Some(h) = holding {
        hold_items(&mut items, track, &h, &|h| {
            position(NAV_LOITER_TIME, [0.0; 4], (h.center.x, h.center.y, h.z, h.at_point))
        })?;
    }
    let end = route.last().unwrap_or(start);
    let target = track.points.len() - 1;
    items.push(match track.end {
        EndAction::Rtl => MissionItem { command: NAV_RETURN_TO_LAUNCH, frame: FRAME_MISSION, params: [0.0; 7] },
        EndAction::Land => position(NAV_LAND, [0.0, 0.0, 0.0, f64::NAN], (end.x, end.y, last.z - last.agl_m, target))?,
        EndAction::Loiter => {
            position(NAV_LOITER_UNLIM, [0.0, 0.0, track.turn_radius_m, f64::NAN], (end.x, end.y, end.z, target))?
        }
    });
    Ok(items)
}

/// The hold: its loiter, flown at its lap speed (a `DO_CHANGE_SPEED` to it before
/// and back to the track's cruise speed after, when they differ), so the
/// aircraft flies the whole laps the timed track holds, turning the same way
/// ([`orbit_turns_left`]).
fn hold_items(
    items: &mut Vec<MissionItem>,
    track: &Track,
    h: &HoldingPattern,
    loiter_at: &dyn Fn(&HoldingPattern) -> Result<MissionItem, ExportError>,
) -> Result<(), ExportError> {
    let cruise_mps = track.speed_mps;
    let lap_speed = h.lap_speed(cruise_mps);
    let change = (lap_speed - cruise_mps).abs() > 1e-9;
    let speed = |v: f64| MissionItem {
        command: DO_CHANGE_SPEED,
        frame: FRAME_MISSION,
        params: [SPEED_TYPE_AIRSPEED, v, -1.0, 0.0, 0.0, 0.0, 0.0],
    };
    if change {
        items.push(speed(lap_speed));
    }
    // `NAV_LOITER_TIME` at the holding centre: `param1` the hold, `param3` the
    // radius (positive: clockwise, negative when the orbit turns left), `param4 = 0`
    // (leave from the circle's centre line).
    let mut loiter = loiter_at(h)?;
    let radius = if orbit_turns_left(track, h) { -h.radius_m } else { h.radius_m };
    loiter.params[..4].copy_from_slice(&[h.hold_s, 0.0, radius, 0.0]);
    items.push(loiter);
    if change {
        items.push(speed(cruise_mps));
    }
    Ok(())
}
