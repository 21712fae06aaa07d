//! Input validation for [`coordinate`](super::coordinate).

use super::CoordinationRequest;
use crate::planning::model::bounds as b;
use crate::planning::model::validate::FieldError;

/// Why a [`CoordinationRequest`] was rejected: one field and the reason.
///
/// Returned by [`coordinate`](super::coordinate) before any planning is done; the
/// HTTP layer turns it into a 422 response naming [`field`](Self::field).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{field}: {reason}")]
pub struct CoordinationError {
    /// The JSON path of the offending field, e.g. `uavs[2].speed_mps.min`,
    /// `interval_s.max` or `uavs` (for an empty list).
    pub field: String,
    /// Why the value is not acceptable, e.g. `must be > 0 and <= max (got 0)`.
    pub reason: String,
}

impl CoordinationError {
    fn new(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self { field: field.into(), reason: reason.into() }
    }
}

impl From<FieldError> for CoordinationError {
    fn from(e: FieldError) -> Self {
        Self { field: e.field, reason: e.reason }
    }
}

/// Checks every field of `request`, in document order, and returns the first
/// problem found.
///
/// Rules (the ranges of [`crate::planning::model::bounds`]): at least one UAV; ids
/// matching [`ID_PATTERN`](crate::planning::model::bounds::ID_PATTERN) and unique;
/// `track_length_m` in `[1, 1e8]`; `speed_mps` ends in `[0.1, 1000]` with
/// `min <= max`; `interval_s` ends in `[0, 86400]` with `min <= max`. These keep
/// every arrival window finite and > 0.
///
/// Complexity: O(n) expected for n UAVs (the duplicate-id check hashes).
pub(super) fn validate(request: &CoordinationRequest) -> Result<(), CoordinationError> {
    if request.uavs.is_empty() {
        return Err(CoordinationError::new("uavs", "at least one UAV is required"));
    }
    let mut seen = std::collections::HashMap::with_capacity(request.uavs.len());
    for (i, uav) in request.uavs.iter().enumerate() {
        let path = |f: &str| format!("uavs[{i}].{f}");
        b::id(&path("id"), &uav.id)?;
        if let Some(first) = seen.insert(uav.id.as_str(), i) {
            return Err(CoordinationError::new(
                path("id"),
                format!("must be unique ('{}' is also uavs[{first}].id)", uav.id),
            ));
        }
        b::in_range(&path("track_length_m"), uav.track_length_m, b::TRACK_LENGTH_M)?;
        b::interval(&path("speed_mps"), uav.speed_mps, b::SPEED_MPS)?;
    }
    b::interval("interval_s", request.interval_s, b::INTERVAL_S)?;
    Ok(())
}
