//! A mission request as the service's `POST /v1/missions` and the command line's
//! `plan --mission` read it: the envelope (`terrain_id`, `time_budget_s`) around the
//! core's mission, its points as given (`{x, y}` or `{lat, lon}`).

use serde_json::Value;

use super::error::RequestError;
use super::json::{parse_json, serde_error};
use super::schemas::mission_components;
use super::shape::Schema;
use crate::planning::bounds::{TIME_BUDGET_S, in_range};
use crate::planning::position::MissionInput;
use crate::planning::validate::validate_mission;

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
