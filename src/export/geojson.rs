//! `tracks.geojson`: a FeatureCollection with one `LineString` Z per UAV.
//!
//! # Coordinates (a documented choice)
//! - With a geodetic origin: `[lon, lat, altitude]`, WGS 84 degrees and metres on
//!   the terrain's vertical datum, as RFC 7946 requires, through the local tangent
//!   plane (see [`super`]); the collection carries
//!   `"coordinates": "wgs84"` and `"tangent_plane_max_error_m"`.
//! - Without one: `[x, y, altitude]` in the terrain's planar frame (metres, x east,
//!   y north). That is not RFC 7946 (which allows WGS 84 only), so the collection
//!   and every feature say so: `"coordinates": "planar"` and a `"crs"` property
//!   naming the terrain's CRS when it is known. GIS tools read the numbers; they
//!   must be told the CRS.
//!
//! # Properties per feature
//! `uav_id`, `algorithm`, `speed_mps`, `arrival_time_s`, `speed_source`
//! (`"coordination"`, or `"max_speed_coordination_infeasible"` when the arrival
//! coordination found no plan and the UAV's maximum speed is used), `rank`,
//! `window_s` `[earliest, latest]`, `coordination_state`, `cost` (`fuel`, `height`,
//! `threat`, `total`), `length_m`, `constraints_ok`, and `times_s`: one time per
//! coordinate, cumulative 3D distance over the speed (the last is the arrival time).

use serde_json::{Value, json};

use super::{TangentPlane, flight_timing, point_times};
use crate::planning::result::PlanResult;
use crate::terrain::grid::Georef;

/// The tracks of a result as GeoJSON (see the module doc).
///
/// # Arguments
/// * `result` - the plan.
/// * `georef` - the terrain's georeference (its geodetic origin decides the coordinates).
///
/// # Returns
/// The GeoJSON text.
///
/// Complexity: O(track points).
pub fn tracks_geojson(result: &PlanResult, georef: &Georef) -> String {
    let plane = TangentPlane::for_result(georef, result);
    let state = result.coordination.state;
    let features: Vec<Value> = result
        .tracks
        .iter()
        .map(|t| {
            let timing = flight_timing(result, t);
            let times = point_times(&t.points, &timing);
            let coords: Vec<Value> = t
                .points
                .iter()
                .map(|p| match &plane {
                    Some(pl) => {
                        let (lon, lat) = pl.lon_lat(p.x, p.y);
                        json!([lon, lat, p.z])
                    }
                    None => json!([p.x, p.y, p.z]),
                })
                .collect();
            let arrival = result.coordination.arrivals.iter().find(|a| a.uav_id == t.uav_id);
            let mut props = json!({
                "uav_id": t.uav_id,
                "algorithm": t.algorithm.name(),
                "speed_mps": timing.speed_mps,
                "arrival_time_s": timing.arrival_time_s,
                "speed_source": if timing.coordinated { "coordination" } else { "max_speed_coordination_infeasible" },
                "coordination_state": state,
                "rank": arrival.map(|a| a.rank),
                "window_s": arrival.map(|a| [a.window_s.min, a.window_s.max]),
                "cost": t.cost,
                "length_m": t.length_m,
                "constraints_ok": t.constraints.ok,
                "times_s": times,
            });
            if plane.is_none() {
                props["crs"] = json!(planar_note(georef));
            }
            json!({
                "type": "Feature",
                "id": t.uav_id,
                "geometry": { "type": "LineString", "coordinates": coords },
                "properties": props,
            })
        })
        .collect();
    let mut fc = json!({ "type": "FeatureCollection", "features": features });
    match &plane {
        Some(pl) => {
            fc["coordinates"] = json!("wgs84");
            fc["tangent_plane_max_error_m"] = json!(pl.max_error_m);
        }
        None => {
            fc["coordinates"] = json!("planar");
            fc["crs"] = json!(planar_note(georef));
        }
    }
    fc.to_string()
}

fn planar_note(georef: &Georef) -> String {
    let named = georef.crs.as_deref().map(|c| format!(" ({c})")).unwrap_or_default();
    format!(
        "planar metres in the terrain's frame{named}, x east, y north; not WGS 84: the terrain has no geodetic origin"
    )
}
