//! QGroundControl missions for one UAV: the `.plan` JSON and the `QGC WPL 110`
//! waypoint list.
//!
//! Both fly the track's `route` (the ends and one point per turn), not the dense
//! track. Positions are [`Georef::lat_lon_of`] of the planar points ([`super`]);
//! altitudes are in the [`AltitudeFrame`] asked for: above mean sea level (the
//! DEM's datum, frame 0 `MAV_FRAME_GLOBAL`, QGC `AltitudeMode` 2), above home (frame
//! 3 `MAV_FRAME_GLOBAL_RELATIVE_ALT`, mode 1) or above the DEM under the point
//! (frame 10 `MAV_FRAME_GLOBAL_TERRAIN_ALT`, mode 4); commands without a position
//! use frame 2 (`MAV_FRAME_MISSION`). Home itself is always AMSL.
//!
//! **Home** (`plannedHomePosition` in `.plan`; line `0` of the WPL list, `current =
//! 1`, as QGC writes it) is on the ground at the start: the first track point's
//! latitude and longitude, and the raw DEM height there (`z - agl_m`).
//!
//! **Items**, in flight order ([`mission_items`]):
//! 1. `MAV_CMD_NAV_TAKEOFF` (22) at the start, to the first route point's altitude;
//!    `param1` = 15 degrees of pitch (fixed wing), yaw unchanged.
//! 2. `MAV_CMD_DO_CHANGE_SPEED` (178): `param1 = 0` (airspeed: a fixed-wing
//!    autopilot holds airspeed, and lets the wind set the ground speed, as the
//!    timed track does), `param2` = the track's `speed_mps` (the coordinated
//!    airspeed; the maximum when the coordination is infeasible), `param3 = -1`
//!    (throttle unchanged). In calm air airspeed and ground speed are the same.
//! 3. One `MAV_CMD_NAV_WAYPOINT` (16) per route point after the start: hold 0,
//!    acceptance radius 0 (the autopilot's default), `param3` the **pass radius** =
//!    the route point's `turn_radius_m` (so the autopilot flies the planned arc
//!    instead of the corner), signed as MAVLink defines it: positive for a
//!    clockwise (right) turn, negative for a counter-clockwise one; 0 at the ends.
//! 4. With a holding pattern (`track.holding`): `MAV_CMD_NAV_LOITER_TIME` (19) at its
//!    centre and altitude, `param1` = `hold_s`, `param3` = its radius (positive:
//!    clockwise, negative: counter-clockwise, the way the timed track turns),
//!    inserted after the last route point at or before `holding.at_point`; when the
//!    orbit's lap speed (`holding.speed_mps`) is not the track's, a
//!    `MAV_CMD_DO_CHANGE_SPEED` to it before the loiter and back to `speed_mps`
//!    after, so the aircraft flies the hold's whole laps (`hold_s * speed /
//!    (2 pi radius)` turns) as the timed track and the separation check do.
//! 5. The end action (`uavs[].end`): `rtl` -> `MAV_CMD_NAV_RETURN_TO_LAUNCH` (20);
//!    `land` -> `MAV_CMD_NAV_LAND` (21) at the target, at the ground height there
//!    (`z - agl_m` of the last track point); `loiter` -> `MAV_CMD_NAV_LOITER_UNLIM`
//!    (17) at the target, at the route's last altitude, radius the track's
//!    `turn_radius_m` (clockwise).
//!
//! The `.plan` also has a `geoFence` ([`Fence`]: the terrain's extent as the one
//! inclusion polygon, the mission's circle zones as exclusion circles and its polygon
//! zones as exclusion polygons, all `inclusion: false`), `cruiseSpeed` = `speed_mps`,
//! and a `uav_planner` object: speed source, speed, arrival and launch times,
//! `hold_s`, end action, `constraints_ok`, the constraint report's `violations` and
//! the zones' altitude bands (`zone_bands`, which a QGC fence cannot hold; a plan with violations
//! is written only when the caller forces it: the HTTP layer answers `409
//! constraint_violation` otherwise). The WPL list writes the same items in the same
//! order after the home line (an unset yaw, `NaN` here, is written `0` there; it has
//! no geofence).

mod items;

pub use items::{
    AltitudeFrame, DO_CHANGE_SPEED, FRAME_GLOBAL, FRAME_GLOBAL_RELATIVE_ALT, FRAME_GLOBAL_TERRAIN_ALT, FRAME_MISSION,
    MissionItem, NAV_LAND, NAV_LOITER_TIME, NAV_LOITER_UNLIM, NAV_RETURN_TO_LAUNCH, NAV_TAKEOFF, NAV_WAYPOINT,
    SPEED_TYPE_AIRSPEED, TAKEOFF_PITCH_DEG, home, mission_items, pass_radius,
};
use serde_json::{Value, json};

use super::{ExportError, flight_timing, lat_lon_at, track_of};
use crate::planning::mission::NoFlyZone;
use crate::planning::result::PlanResult;
use crate::terrain::grid::{Georef, Point2};

/// A `NaN` parameter as QGC writes it in a `.plan` (`null`).
fn param(v: f64) -> Value {
    if v.is_nan() { Value::Null } else { json!(v) }
}

fn plan_item(i: usize, item: &MissionItem, frame: AltitudeFrame) -> Value {
    let mut v = json!({
        "type": "SimpleItem",
        "autoContinue": true,
        "command": item.command,
        "doJumpId": i + 1,
        "frame": item.frame,
        "params": item.params.iter().map(|p| param(*p)).collect::<Vec<_>>(),
    });
    if item.is_position() {
        let alt = item.params[6];
        v["AltitudeMode"] = json!(frame.qgc_mode());
        v["Altitude"] = json!(alt);
        // QGC's own AMSL altitude of the item; written for the AMSL frame only.
        v["AMSLAltAboveTerrain"] = if matches!(frame, AltitudeFrame::Amsl) { json!(alt) } else { Value::Null };
    }
    v
}

/// What the `.plan`'s geofence holds: the mission's zones (exclusions) and the
/// terrain's extent (the one inclusion, when given).
#[derive(Debug, Clone, Copy)]
pub struct Fence<'a> {
    /// The mission's no-fly zones.
    pub zones: &'a [NoFlyZone],
    /// The terrain's lower-left and upper-right corners, planar.
    pub extent: Option<(Point2, Point2)>,
}

/// The `geoFence` of a `.plan`: the circle zones as exclusion circles; the polygon
/// zones as exclusion polygons (their outer rings: a QGC fence has no holes, so the
/// fence also keeps the aircraft out of a hole); the terrain's extent, when given,
/// as the first polygon, an inclusion. QGC fences have no altitudes: a zone's band
/// is in the `uav_planner` object.
fn geofence(fence: &Fence, georef: &Georef) -> Result<Value, ExportError> {
    let ring = |points: &[Point2]| -> Result<Vec<[f64; 2]>, ExportError> {
        points.iter().map(|p| lat_lon_at(georef, *p).map(|(lat, lon)| [lat, lon])).collect()
    };
    let mut circles = Vec::new();
    let mut polygons = Vec::new();
    if let Some((lo, hi)) = fence.extent {
        let corners = [lo, Point2::new(hi.x, lo.y), hi, Point2::new(lo.x, hi.y)];
        polygons.push(json!({ "inclusion": true, "polygon": ring(&corners)?, "version": 1 }));
    }
    for z in fence.zones {
        match (&z.center, z.radius_m, z.area_polygon()) {
            (Some(c), Some(r), _) => {
                let (lat, lon) = lat_lon_at(georef, c.point())?;
                circles
                    .push(json!({ "circle": { "center": [lat, lon], "radius": r }, "inclusion": false, "version": 1 }));
            }
            (_, _, Some(area)) => {
                polygons.push(json!({ "inclusion": false, "polygon": ring(&area.rings()[0])?, "version": 1 }));
            }
            _ => {}
        }
    }
    Ok(json!({ "circles": circles, "polygons": polygons, "version": 2 }))
}

/// The bands of the zones that have one, by id, for the `uav_planner` object.
fn zone_bands(zones: &[NoFlyZone]) -> Vec<Value> {
    (zones.iter().enumerate())
        .filter(|(_, z)| z.floor_m.is_some() || z.ceiling_m.is_some())
        .map(|(i, z)| {
            let id = z.id.clone().unwrap_or_else(|| format!("Z{}", i + 1));
            json!({ "id": id, "floor_m": z.floor_m, "ceiling_m": z.ceiling_m })
        })
        .collect()
}

/// The QGroundControl `.plan` of one UAV (see the module doc).
///
/// # Arguments
/// * `result` - the plan.
/// * `uav_id` - which UAV.
/// * `georef` - the terrain's georeference.
/// * `fence` - the mission's zones and the terrain's extent, written as the geofence.
/// * `frame` - the altitude frame of the positions ([`AltitudeFrame`]).
///
/// # Returns
/// The `.plan` JSON (`fileType "Plan"`, `version 1`, a fixed-wing mission).
///
/// # Errors
/// [`ExportError::UnknownUav`], [`ExportError::NoGeodeticOrigin`],
/// [`ExportError::EmptyTrack`].
///
/// Complexity: O(route points + zones).
pub fn mission_plan(
    result: &PlanResult,
    uav_id: &str,
    georef: &Georef,
    fence: &Fence,
    frame: AltitudeFrame,
) -> Result<String, ExportError> {
    let track = track_of(result, uav_id)?;
    let timing = flight_timing(result, track);
    let (hlat, hlon, halt) = home(track, georef)?;
    let items: Vec<Value> =
        mission_items(track, georef, frame)?.iter().enumerate().map(|(i, it)| plan_item(i, it, frame)).collect();
    let plan = json!({
        "fileType": "Plan",
        "version": 1,
        "groundStation": "uav-planner",
        "geoFence": geofence(fence, georef)?,
        "rallyPoints": { "points": [], "version": 2 },
        "mission": {
            "version": 2,
            "firmwareType": 0,
            "vehicleType": 1,
            "cruiseSpeed": track.speed_mps,
            "hoverSpeed": 5,
            "globalPlanAltitudeMode": frame.qgc_mode(),
            "plannedHomePosition": [hlat, hlon, halt],
            "items": items,
        },
        "uav_planner": {
            "uav_id": track.uav_id,
            "speed_source": timing.speed_source(),
            "speed_mps": track.speed_mps,
            "arrival_time_s": timing.arrival_time_s,
            "launch_time_s": track.launch_time_s,
            "hold_s": track.holding.map_or(0.0, |h| h.hold_s),
            "end": track.end,
            "turn_radius_m": track.turn_radius_m,
            "constraints_ok": track.constraints.ok,
            "violations": track.constraints.violations,
            "zone_bands": zone_bands(fence.zones),
            "altitude_frame": frame.name(),
        },
    });
    Ok(serde_json::to_string_pretty(&plan).unwrap_or_default())
}

/// The `QGC WPL 110` waypoint list of one UAV (see the module doc): tab-separated
/// `index, current, frame, command, p1, p2, p3, p4, lat, lon, alt, autocontinue`.
///
/// # Errors
/// [`ExportError::UnknownUav`], [`ExportError::NoGeodeticOrigin`],
/// [`ExportError::EmptyTrack`].
///
/// Complexity: O(route points).
pub fn mission_waypoints(
    result: &PlanResult,
    uav_id: &str,
    georef: &Georef,
    frame: AltitudeFrame,
) -> Result<String, ExportError> {
    let track = track_of(result, uav_id)?;
    let (hlat, hlon, halt) = home(track, georef)?;
    let mut out = String::from("QGC WPL 110\n");
    let n = |v: f64| if v.is_nan() { "0".to_string() } else { v.to_string() };
    let mut line = |index: usize, current: u8, frame: u32, command: u32, params: &[f64; 7]| {
        let mut fields = vec![index.to_string(), current.to_string(), frame.to_string(), command.to_string()];
        fields.extend(params.iter().map(|p| n(*p)));
        fields.push("1".into());
        out.push_str(&fields.join("\t"));
        out.push('\n');
    };
    line(0, 1, FRAME_GLOBAL, NAV_WAYPOINT, &[0.0, 0.0, 0.0, 0.0, hlat, hlon, halt]);
    for (i, item) in mission_items(track, georef, frame)?.iter().enumerate() {
        line(i + 1, 0, item.frame, item.command, &item.params);
    }
    Ok(out)
}
