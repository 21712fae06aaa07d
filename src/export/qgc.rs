//! QGroundControl missions for one UAV: the `.plan` JSON and the `QGC WPL 110`
//! waypoint list.
//!
//! Both fly the track's turn points ([`turn_points`]: the dense grid track with its
//! exactly collinear interior points dropped). The first turn point, the start, is
//! the home position (`plannedHomePosition` in `.plan`; line `0` of the WPL list,
//! `current = 1`, as QGC writes it). The mission items are:
//! 1. `MAV_CMD_DO_CHANGE_SPEED` (178), frame 2 (`MAV_FRAME_MISSION`),
//!    `param1 = 0` (airspeed), `param2` = the coordinated speed (m/s; the maximum
//!    speed when the coordination is infeasible), `param3 = -1` (throttle unchanged);
//! 2. one `MAV_CMD_NAV_WAYPOINT` (16) per remaining turn point, frame 0
//!    (`MAV_FRAME_GLOBAL`: altitude above mean sea level), hold 0, acceptance
//!    radius 0 (the autopilot's default), pass-through, yaw unchanged; latitude and
//!    longitude from [`Georef::lat_lon_of`] ([`super`]), altitude the planning
//!    surface `S` on the DEM's vertical datum (mean sea level), unchanged.
//!
//! So the WPL text has `1 + 1 + turn points` lines (header, speed item, home and
//! waypoints) and the `.plan` has `1 + turn points - 1` items.

use serde_json::{Value, json};

use super::{ExportError, FlightTiming, flight_timing, lat_lon, track_of, turn_points};
use crate::planning::result::{PlanResult, Track, TrackPoint};
use crate::terrain::grid::Georef;

/// `MAV_CMD_NAV_WAYPOINT`.
pub const NAV_WAYPOINT: u32 = 16;
/// `MAV_CMD_DO_CHANGE_SPEED`.
pub const DO_CHANGE_SPEED: u32 = 178;
/// `MAV_FRAME_GLOBAL`: WGS 84 latitude and longitude, altitude above mean sea level.
pub const FRAME_GLOBAL: u32 = 0;
/// `MAV_FRAME_MISSION`: for commands that are not positions.
pub const FRAME_MISSION: u32 = 2;

struct Prepared<'r> {
    track: &'r Track,
    timing: FlightTiming,
    /// `(lat, lon, alt)` of every turn point.
    points: Vec<(f64, f64, f64)>,
}

fn prepare<'r>(result: &'r PlanResult, uav_id: &str, georef: &Georef) -> Result<Prepared<'r>, ExportError> {
    let track = track_of(result, uav_id)?;
    let timing = flight_timing(result, track);
    let points = turn_points(&track.points)
        .iter()
        .map(|p: &TrackPoint| lat_lon(georef, p).map(|(lat, lon)| (lat, lon, p.z)))
        .collect::<Result<_, _>>()?;
    Ok(Prepared { track, timing, points })
}

/// The QGroundControl `.plan` of one UAV (see the module doc).
///
/// # Arguments
/// * `result` - the plan.
/// * `uav_id` - which UAV.
/// * `georef` - the terrain's georeference.
///
/// # Returns
/// The `.plan` JSON (`fileType "Plan"`, `version 1`, a fixed-wing mission).
///
/// # Errors
/// [`ExportError::UnknownUav`], [`ExportError::NoGeodeticOrigin`].
///
/// Complexity: O(track points).
pub fn mission_plan(result: &PlanResult, uav_id: &str, georef: &Georef) -> Result<String, ExportError> {
    let p = prepare(result, uav_id, georef)?;
    let mut items = vec![json!({
        "type": "SimpleItem",
        "autoContinue": true,
        "command": DO_CHANGE_SPEED,
        "doJumpId": 1,
        "frame": FRAME_MISSION,
        "params": [0, p.timing.speed_mps, -1, 0, 0, 0, 0],
    })];
    for (i, &(lat, lon, alt)) in p.points.iter().enumerate().skip(1) {
        items.push(json!({
            "type": "SimpleItem",
            "autoContinue": true,
            "command": NAV_WAYPOINT,
            "doJumpId": i + 1,
            "frame": FRAME_GLOBAL,
            "AltitudeMode": 2,
            "Altitude": alt,
            "AMSLAltAboveTerrain": alt,
            "params": [0, 0, 0, Value::Null, lat, lon, alt],
        }));
    }
    let (hlat, hlon, halt) = p.points[0];
    let plan = json!({
        "fileType": "Plan",
        "version": 1,
        "groundStation": "uav-planner",
        "geoFence": { "circles": [], "polygons": [], "version": 2 },
        "rallyPoints": { "points": [], "version": 2 },
        "mission": {
            "version": 2,
            "firmwareType": 0,
            "vehicleType": 1,
            "cruiseSpeed": p.timing.speed_mps,
            "hoverSpeed": 5,
            "globalPlanAltitudeMode": 2,
            "plannedHomePosition": [hlat, hlon, halt],
            "items": items,
        },
        "uav_planner": {
            "uav_id": p.track.uav_id,
            "speed_source": if p.timing.coordinated { "coordination" } else { "max_speed_coordination_infeasible" },
            "arrival_time_s": p.timing.arrival_time_s,
        },
    });
    Ok(serde_json::to_string_pretty(&plan).unwrap_or_default())
}

/// The `QGC WPL 110` waypoint list of one UAV (see the module doc): tab-separated
/// `index, current, frame, command, p1, p2, p3, p4, lat, lon, alt, autocontinue`.
///
/// # Errors
/// [`ExportError::UnknownUav`], [`ExportError::NoGeodeticOrigin`].
///
/// Complexity: O(track points).
pub fn mission_waypoints(result: &PlanResult, uav_id: &str, georef: &Georef) -> Result<String, ExportError> {
    let p = prepare(result, uav_id, georef)?;
    let mut out = String::from("QGC WPL 110\n");
    let line = |out: &mut String, fields: [String; 12]| {
        out.push_str(&fields.join("\t"));
        out.push('\n');
    };
    let n = |v: f64| v.to_string();
    let (hlat, hlon, halt) = p.points[0];
    let home = ["0", "1", "0", "16", "0", "0", "0", "0"].map(String::from);
    let [a, b, c, d, e, f, g, h] = home;
    line(&mut out, [a, b, c, d, e, f, g, h, n(hlat), n(hlon), n(halt), "1".into()]);
    let speed = [
        "1".into(),
        "0".into(),
        FRAME_MISSION.to_string(),
        DO_CHANGE_SPEED.to_string(),
        "0".into(),
        n(p.timing.speed_mps),
        "-1".into(),
        "0".into(),
        "0".into(),
        "0".into(),
        "0".into(),
        "1".into(),
    ];
    line(&mut out, speed);
    for (i, &(lat, lon, alt)) in p.points.iter().enumerate().skip(1) {
        let wp = [
            (i + 1).to_string(),
            "0".into(),
            FRAME_GLOBAL.to_string(),
            NAV_WAYPOINT.to_string(),
            "0".into(),
            "0".into(),
            "0".into(),
            "0".into(),
            n(lat),
            n(lon),
            n(alt),
            "1".into(),
        ];
        line(&mut out, wp);
    }
    Ok(out)
}
