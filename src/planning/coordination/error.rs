//! Input validation for [`coordinate`](super::coordinate).

use super::{CoordinationRequest, Interval};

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

/// Checks every field of `request`, in document order, and returns the first
/// problem found.
///
/// Rules: at least one UAV; ids non-empty and unique; `track_length_m` finite
/// and > 0; `speed_mps.min` finite, > 0 and <= `speed_mps.max`; `speed_mps.max`
/// finite; the resulting arrival window finite and at least `f64::MIN_POSITIVE`
/// (no overflow, no subnormal underflow);
/// `interval_s.min` finite, >= 0 and <= `interval_s.max`; `interval_s.max` finite.
///
/// Complexity: O(n log n) for n UAVs (the duplicate-id check).
pub(super) fn validate(request: &CoordinationRequest) -> Result<(), CoordinationError> {
    if request.uavs.is_empty() {
        return Err(CoordinationError::new("uavs", "at least one UAV is required"));
    }
    let mut seen = std::collections::HashMap::with_capacity(request.uavs.len());
    for (i, uav) in request.uavs.iter().enumerate() {
        let path = |f: &str| format!("uavs[{i}].{f}");
        if uav.id.is_empty() {
            return Err(CoordinationError::new(path("id"), "must be non-empty"));
        }
        if let Some(first) = seen.insert(uav.id.as_str(), i) {
            return Err(CoordinationError::new(
                path("id"),
                format!("must be unique ('{}' is also uavs[{first}].id)", uav.id),
            ));
        }
        let l = uav.track_length_m;
        if !(l.is_finite() && l > 0.0) {
            return Err(CoordinationError::new(path("track_length_m"), format!("must be finite and > 0 (got {l})")));
        }
        let v = uav.speed_mps;
        if !v.max.is_finite() {
            return Err(CoordinationError::new(path("speed_mps.max"), format!("must be finite (got {})", v.max)));
        }
        if !(v.min.is_finite() && v.min > 0.0 && v.min <= v.max) {
            return Err(CoordinationError::new(
                path("speed_mps.min"),
                format!("must be finite, > 0 and <= max (got {}, max {})", v.min, v.max),
            ));
        }
        let (earliest, latest) = (l / v.max, l / v.min);
        // Normal, not only > 0: subnormal times lose the precision that
        // speed = length / time needs (the speed would leave its range).
        if !(earliest.is_normal() && latest.is_normal()) {
            return Err(CoordinationError::new(
                path("track_length_m"),
                format!(
                    "the arrival window [{earliest}, {latest}] s it gives must be finite and at least {:e} s",
                    f64::MIN_POSITIVE
                ),
            ));
        }
    }
    validate_interval(&request.interval_s)
}

fn validate_interval(dt: &Interval) -> Result<(), CoordinationError> {
    if !dt.max.is_finite() {
        return Err(CoordinationError::new("interval_s.max", format!("must be finite (got {})", dt.max)));
    }
    if !(dt.min.is_finite() && dt.min >= 0.0 && dt.min <= dt.max) {
        return Err(CoordinationError::new(
            "interval_s.min",
            format!("must be finite, >= 0 and <= max (got {}, max {})", dt.min, dt.max),
        ));
    }
    Ok(())
}
