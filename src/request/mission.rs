//! A mission request as the service's `POST /v1/missions` and the command line's
//! `plan --mission` read it: the envelope (`terrain_id`, `time_budget_s`) around the
//! core's mission, its points as given (`{x, y}` or `{lat, lon}`).
//!
//! One way from bytes to a plannable mission, each check once:
//! [`MissionRequest::parse`], [`MissionRequest::validate`] (everything that needs no
//! terrain, before any I/O), then [`on_terrain`] (the points made planar, the
//! converted ones range-checked, the endpoints checked on the terrain). The mission
//! is then ready for [`crate::planning::plan_checked`].

use serde_json::Value;

use super::error::RequestError;
use super::json::{parse_json, serde_error};
use super::schemas::mission_components;
use super::shape::Schema;
use super::zone_import::zones_from_geojson;
use crate::planning::Grid;
use crate::planning::bounds::{TIME_BUDGET_S, in_range};
use crate::planning::endpoints::check_endpoints;
use crate::planning::position::{MissionInput, PositionError, Resolved, resolve};
use crate::planning::validate::{FieldError, validate_mission};
use crate::planning::wind::Wind;

/// A mission request body as a JSON document whose shape fits the `Mission` schema
/// (the envelope's keys included).
#[derive(Debug, serde::Deserialize)]
#[serde(transparent)]
pub struct MissionBody(pub Value);

impl Schema for MissionBody {
    const NAME: &'static str = "Mission";

    fn components() -> &'static Value {
        mission_components()
    }
}

/// The request envelope: the service's fields around the core's mission.
#[derive(Debug, Clone, PartialEq)]
pub struct MissionRequest {
    /// The terrain to plan over (the service's default when none is named).
    pub terrain_id: Option<String>,
    /// Wall-clock budget for the job, seconds (capped by the server's).
    pub time_budget_s: Option<f64>,
    /// The mission, its points as given.
    pub mission: MissionInput,
}

/// One envelope field, typed, named in its error.
fn envelope_field<T: serde::de::DeserializeOwned>(doc: &mut Value, key: &str) -> Result<Option<T>, RequestError> {
    let Some(v) = doc.as_object_mut().and_then(|o| o.remove(key)) else { return Ok(None) };
    serde_json::from_value::<Option<T>>(v)
        .map_err(|e| RequestError::invalid(format!("wrong type or value: {e}")).field(key))
}

impl MissionRequest {
    /// Parses a request body (or a mission file of the command line): JSON errors
    /// and shape mismatches as [`parse_json`] reports them, then the envelope's keys
    /// taken out and the rest read as the mission with the failing field's path
    /// (unknown fields refused).
    ///
    /// # Errors
    /// Malformed JSON, or an invalid field named.
    pub fn parse(bytes: &[u8]) -> Result<MissionRequest, RequestError> {
        let MissionBody(doc) = parse_json(bytes)?;
        MissionRequest::from_document(doc)
    }

    /// [`MissionRequest::parse`] of an already parsed document.
    ///
    /// # Errors
    /// An invalid field named.
    pub fn from_document(mut doc: Value) -> Result<MissionRequest, RequestError> {
        let terrain_id = envelope_field::<String>(&mut doc, "terrain_id")?;
        let time_budget_s = envelope_field::<f64>(&mut doc, "time_budget_s")?;
        if let Some(zones) = doc.get_mut("no_fly_zones").filter(|z| z.is_object()) {
            *zones = zones_from_geojson(zones)?;
        }
        // A document's errors are data errors (its syntax was read already): no bytes needed.
        let mission = serde_path_to_error::deserialize(doc).map_err(|e| serde_error(&[], e))?;
        Ok(MissionRequest { terrain_id, time_budget_s, mission })
    }

    /// Checks the time budget and everything about the mission that needs no terrain.
    ///
    /// # Errors
    /// An invalid field named.
    pub fn validate(&self) -> Result<(), RequestError> {
        let budget = self.time_budget_s.map_or(Ok(()), |t| in_range("time_budget_s", t, TIME_BUDGET_S));
        Ok(budget.and_then(|()| validate_mission(&self.mission))?)
    }
}

/// Why a validated mission cannot be planned on its terrain.
#[derive(Debug, Clone, PartialEq)]
pub enum OnTerrainError {
    /// A point could not be made planar, or lies outside the planar range once it is.
    Position(PositionError),
    /// The target or a start lies outside the terrain or on impassable terrain
    /// (stated with the lat/lon it was given as, when it was).
    OffTerrain(FieldError),
}

/// A validated mission on its terrain: its points made planar (only the converted
/// ones checked again), its wind turned from true north to the terrain's grid
/// north ([`grid_wind`]) and its endpoints checked on the terrain, once.
///
/// # Errors
/// The first point that cannot be made planar or lies off the terrain.
pub fn on_terrain(mission: MissionInput, terrain: &Grid) -> Result<Resolved, OnTerrainError> {
    let mut resolved = resolve(mission, &terrain.georef).map_err(OnTerrainError::Position)?;
    resolved.mission.wind = grid_wind(&resolved.mission.wind, terrain);
    check_endpoints(terrain, &resolved.mission).map_err(|f| OnTerrainError::OffTerrain(resolved.explain(f)))?;
    Ok(resolved)
}

/// The wind of a mission (directions from true north) with its directions from
/// the terrain's grid north: turned by the grid bearing of true north at the
/// terrain's centre ([`crate::planning::Georef::grid_bearing_of_true_north`]), one
/// turn for the whole terrain (the convergence changes by about a degree across
/// 100 km east to west at 45 degrees latitude). On a
/// terrain without a position on Earth, grid north is true north. A calm wind is
/// returned as it is.
pub fn grid_wind(wind: &Wind, terrain: &Grid) -> Wind {
    if wind.is_calm() {
        return wind.clone();
    }
    let centre = terrain.origin() + (terrain.far_corner() - terrain.origin()) * 0.5;
    wind.turned_by(terrain.georef.grid_bearing_of_true_north(centre).unwrap_or(0.0))
}

#[cfg(test)]
mod tests {
    use serde_json::json;

    use super::*;
    use crate::planning::mission::Xy;
    use crate::planning::{Georef, Point2};
    use crate::request::ErrorKind;

    /// 200 m x 200 m of flat ground at the origin.
    fn terrain(georef: Georef) -> Grid {
        let mut g = Grid::new(20, 20, 10.0, 10.0, Point2::new(0.0, 0.0), vec![50.0; 400]).unwrap();
        g.georef = georef;
        g
    }

    fn validated(target: Value) -> MissionInput {
        let doc = json!({"terrain_id": "t", "target": target, "uavs": [{"id": "a", "start": {"x": 15, "y": 15}}]});
        let request = MissionRequest::from_document(doc).unwrap();
        request.validate().unwrap();
        assert_eq!(request.terrain_id.as_deref(), Some("t"));
        request.mission
    }

    #[test]
    fn parse_errors_are_malformed_or_name_the_field() {
        let e = MissionRequest::parse(b"{").unwrap_err();
        assert_eq!((e.kind, e.field), (ErrorKind::Malformed, None));
        let e = MissionRequest::parse(br#"{"target": [1, 2], "uavs": []}"#).unwrap_err();
        assert_eq!((e.kind, e.field.as_deref()), (ErrorKind::Invalid, Some("target")));
        let e = MissionRequest::parse(br#"{"target": {"x": 1, "y": 2}, "uavs": [], "time_budget_s": "9"}"#);
        assert_eq!(e.unwrap_err().field.as_deref(), Some("time_budget_s"));
        let bad = MissionRequest::parse(br#"{"target": {"x": 1, "y": 2}, "uavs": []}"#).unwrap().validate();
        let e = bad.unwrap_err();
        assert_eq!((e.kind, e.field.as_deref()), (ErrorKind::Invalid, Some("uavs")));
        assert_eq!(e.to_string(), "uavs: uavs: at least one UAV is needed", "the service's detail, field first");
    }

    #[test]
    fn a_validated_mission_is_made_planar_and_its_endpoints_checked_on_the_terrain() {
        let flat = terrain(Georef::default());
        let placed = on_terrain(validated(json!({"x": 150, "y": 150})), &flat).unwrap();
        assert_eq!(placed.mission.target, Xy { x: 150.0, y: 150.0 });
        match on_terrain(validated(json!({"x": 500, "y": 150})), &flat) {
            Err(OnTerrainError::OffTerrain(f)) => assert_eq!(f.field, "target"),
            other => panic!("expected the target off the terrain, got {other:?}"),
        }
        match on_terrain(validated(json!({"lat": 47.0, "lon": 8.0})), &flat) {
            Err(OnTerrainError::Position(PositionError::NoGeodeticOrigin { field })) => assert_eq!(field, "target"),
            other => panic!("expected no geodetic origin, got {other:?}"),
        }
        let placed_on_earth = terrain(Georef::anchored(Point2::new(100.0, 100.0), 47.0, 8.0));
        match on_terrain(validated(json!({"lat": 47.1, "lon": 8.0})), &placed_on_earth) {
            Err(OnTerrainError::OffTerrain(f)) => assert!(f.reason.ends_with("(given as lat 47.1, lon 8)"), "{f}"),
            other => panic!("expected the target off the terrain, got {other:?}"),
        }
        assert!(on_terrain(validated(json!({"lat": 47.0, "lon": 8.0})), &placed_on_earth).is_ok());
    }

    #[test]
    fn the_wind_is_turned_by_the_convergence_at_the_terrain_centre() {
        use crate::terrain::crs::PlanningFrame;
        // The ridge fixture's place, UTM zone 16N (central meridian 87 W): 20 x 20
        // cells of 100 m centred on (405800, 4064100).
        let mut g = Grid::new(20, 20, 100.0, 100.0, Point2::new(404_800.0, 4_063_100.0), vec![50.0; 400]).unwrap();
        g.georef.frame = Some(PlanningFrame::parse("+proj=utm +zone=16 +datum=WGS84 +units=m +no_defs").unwrap());
        let centre = Point2::new(405_800.0, 4_064_100.0);
        let (lat, lon) = g.georef.lat_lon_of(centre).unwrap();
        // The transverse Mercator's convergence: atan(tan(lon - lon0) sin(lat)),
        // true north east of grid north west of the central meridian.
        let expected = ((lon + 87.0).to_radians().tan() * lat.to_radians().sin()).atan().to_degrees();
        assert!(expected < -0.5, "west of the meridian: {expected}");
        let gamma = g.georef.grid_bearing_of_true_north(centre).unwrap();
        assert!((gamma + expected).abs() < 2e-3, "grid bearing of true north {gamma}, convergence {expected}");
        let wind = Wind { speed_mps: 10.0, from_deg: 0.0, layers: Vec::new() };
        let turned = grid_wind(&wind, &g);
        assert!((turned.from_deg - gamma).abs() < 1e-9, "{turned:?}");
        // Without a position on Earth, grid north is true north; calm stays calm.
        assert_eq!(grid_wind(&wind, &terrain(Georef::default())), wind);
        let calm = Wind { speed_mps: 0.0, from_deg: 123.0, layers: Vec::new() };
        assert_eq!(grid_wind(&calm, &g), calm);
    }
}
