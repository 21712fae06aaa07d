//! `tracks.geojson`: an RFC 7946 FeatureCollection with one `LineString` per UAV;
//! and `tracks.planar.json`, the same collection in the terrain's planar frame.
//!
//! # `tracks.geojson` (GeoJSON, `application/geo+json`)
//! Positions are `[lon, lat, h]`: WGS 84 degrees from [`Georef::lat_lon_of`] (see
//! [`super`]) and `h` the height above the WGS 84 ellipsoid, as RFC 7946 requires:
//! the track's altitude above mean sea level plus the EGM96 geoid undulation `N`
//! ([`super::geoid`]; about -29.8 m at the ridge fixture). The collection has only
//! the members RFC 7946 defines (`type`, `features`); each feature has `type`,
//! `id`, `geometry` and `properties`. A terrain without a position on Earth has no
//! GeoJSON: [`ExportError::NoGeodeticOrigin`].
//!
//! # `tracks.planar.json` (not GeoJSON, `application/json`)
//! The same features with `[x, y, z]` in the terrain's planar frame (metres, x
//! east, y north, `z` on the DEM's vertical datum), for any terrain. It is not RFC
//! 7946 (which allows WGS 84 only), so the collection says what it is:
//! `"coordinates": "planar"` and a `"crs"` text naming the terrain's CRS when known.
//!
//! # Properties per feature (both)
//! `uav_id`, `algorithm`, `speed_mps`, `arrival_time_s`, `speed_source`
//! (`"coordination"`, or `"max_speed_coordination_infeasible"` when the arrival
//! coordination found no plan and the UAV's maximum speed is used), `rank`,
//! `window_s` `[earliest, latest]`, `coordination_state`, `cost` (`fuel`, `height`,
//! `threat`, `total`), `length_m`, `constraints_ok`, `kind: "track"`, `times_s`
//! (the `t_s` of every position: seconds from the mission's time zero, launch time
//! and holding included; the last is the arrival time), `amsl_m` (the altitude of
//! every position above mean sea level, the DEM's datum) and `agl_m` (its height
//! above the DEM).
//!
//! # The mission's areas (both)
//! After the tracks, one `Polygon` feature per no-fly zone and per threat
//! ([`super::areas`]: a circle as its 64-gon, a polygon with its holes), id the
//! zone's or threat's, positions `[lon, lat]` (planar `[x, y]`) without altitude,
//! properties `kind` (`"no_fly_zone"` or `"threat"`), `id`, and for a zone `shape`,
//! `radius_m`, `floor_m`, `ceiling_m`, for a threat `radius_m`, `weight`,
//! `mountain`.
//!
//! # Holding orbits (both)
//! A UAV that holds has a second feature, id `{uav_id}-holding`: a closed
//! `LineString` ring on the orbit ([`holding_ring`], at the orbit's altitude) with
//! properties `kind: "holding"`, `uav_id`, `radius_m`, `hold_s`, `start_t_s` and
//! `at_point` (the track point where it leaves the track).

use serde_json::{Value, json};

use super::areas::{Area, mission_areas};
use super::geoid::GeoidCache;
use super::{ExportError, flight_timing, holding_ring, lat_lon, lat_lon_at};
use crate::planning::control::RunControl;
use crate::planning::mission::Mission;
use crate::planning::result::{HoldingPattern, PlanResult, Track};
use crate::terrain::grid::{Georef, Point2};

/// The tracks of a result as RFC 7946 GeoJSON (see the module doc).
///
/// # Arguments
/// * `result` - the plan.
/// * `mission` - its mission (the zones and threats written beside the tracks).
/// * `georef` - the terrain's georeference.
/// * `ctl` - its cancel flag is polled before every geoid evaluation.
///
/// # Returns
/// The GeoJSON text.
///
/// # Errors
/// [`ExportError::NoGeodeticOrigin`] when the terrain has no position on Earth;
/// [`ExportError::Canceled`].
///
/// Complexity: O(track points), plus one geoid evaluation (about 0.6 ms) per
/// 30-arc-second lattice node the tracks pass near.
pub fn tracks_geojson(
    result: &PlanResult,
    mission: &Mission,
    georef: &Georef,
    ctl: &RunControl,
) -> Result<String, ExportError> {
    let mut geoid = GeoidCache::new(ctl);
    let mut features = Vec::with_capacity(result.tracks.len());
    for t in &result.tracks {
        let mut coords = Vec::with_capacity(t.points.len());
        for p in &t.points {
            let (lat, lon) = lat_lon(georef, p)?;
            coords.push(json!([lon, lat, geoid.ellipsoidal_height_m(lat, lon, p.z)?]));
        }
        features.push(feature(result, t, coords));
        if let Some(h) = &t.holding {
            let mut ring = Vec::new();
            for p in holding_ring(h) {
                let (lat, lon) = lat_lon_at(georef, p)?;
                ring.push(json!([lon, lat, geoid.ellipsoidal_height_m(lat, lon, h.z)?]));
            }
            features.push(holding_feature(t, h, ring));
        }
    }
    for area in mission_areas(mission) {
        let ring = |r: &Vec<Point2>| {
            r.iter().map(|p| lat_lon_at(georef, *p).map(|(lat, lon)| json!([lon, lat]))).collect::<Result<Vec<_>, _>>()
        };
        let rings = area.rings.iter().map(ring).collect::<Result<Vec<_>, _>>()?;
        features.push(area_feature(&area, rings));
    }
    Ok(json!({ "type": "FeatureCollection", "features": features }).to_string())
}

/// The tracks in the terrain's planar frame (see the module doc): not GeoJSON.
///
/// Complexity: O(track points).
pub fn tracks_planar_json(result: &PlanResult, mission: &Mission, georef: &Georef) -> String {
    let mut features: Vec<Value> = Vec::with_capacity(result.tracks.len());
    for t in &result.tracks {
        features.push(feature(result, t, t.points.iter().map(|p| json!([p.x, p.y, p.z])).collect()));
        if let Some(h) = &t.holding {
            features.push(holding_feature(t, h, holding_ring(h).iter().map(|p| json!([p.x, p.y, h.z])).collect()));
        }
    }
    for area in mission_areas(mission) {
        let rings = area.rings.iter().map(|r| r.iter().map(|p| json!([p.x, p.y])).collect()).collect();
        features.push(area_feature(&area, rings));
    }
    let named = georef.crs.as_deref().map(|c| format!(" ({c})")).unwrap_or_default();
    let crs = format!("planar metres in the terrain's frame{named}, x east, y north, z on the DEM's vertical datum");
    json!({ "type": "FeatureCollection", "coordinates": "planar", "crs": crs, "features": features }).to_string()
}

/// One UAV's feature with the given positions.
fn feature(result: &PlanResult, t: &Track, coords: Vec<Value>) -> Value {
    let timing = flight_timing(result, t);
    let arrival = result.coordination.arrivals.iter().find(|a| a.uav_id == t.uav_id);
    let props = json!({
        "uav_id": t.uav_id,
        "algorithm": t.algorithm.name(),
        "speed_mps": timing.speed_mps,
        "arrival_time_s": timing.arrival_time_s,
        "speed_source": timing.speed_source(),
        "coordination_state": result.coordination.state,
        "rank": arrival.map(|a| a.rank),
        "window_s": arrival.map(|a| [a.window_s.min, a.window_s.max]),
        "cost": t.cost,
        "length_m": t.length_m,
        "constraints_ok": t.constraints.ok,
        "kind": "track",
        "times_s": t.points.iter().map(|p| p.t_s).collect::<Vec<_>>(),
        "amsl_m": t.points.iter().map(|p| p.z).collect::<Vec<_>>(),
        "agl_m": t.points.iter().map(|p| p.agl_m).collect::<Vec<_>>(),
    });
    json!({
        "type": "Feature",
        "id": t.uav_id,
        "geometry": { "type": "LineString", "coordinates": coords },
        "properties": props,
    })
}

/// One zone's or threat's `Polygon` with the given rings of positions.
fn area_feature(area: &Area, rings: Vec<Vec<Value>>) -> Value {
    json!({
        "type": "Feature",
        "id": area.id,
        "geometry": { "type": "Polygon", "coordinates": rings },
        "properties": area.properties,
    })
}

/// The ring of one UAV's holding orbit with the given positions.
fn holding_feature(t: &Track, h: &HoldingPattern, ring: Vec<Value>) -> Value {
    json!({
        "type": "Feature",
        "id": format!("{}-holding", t.uav_id),
        "geometry": { "type": "LineString", "coordinates": ring },
        "properties": {
            "kind": "holding",
            "uav_id": t.uav_id,
            "radius_m": h.radius_m,
            "hold_s": h.hold_s,
            "start_t_s": h.start_t_s,
            "at_point": h.at_point,
        },
    })
}
