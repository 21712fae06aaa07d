//! The errors of request fields and the range checks shared by every request: a
//! [`FieldError`] names the JSON path of the field and why it is wrong. The ranges
//! of the terrain's own inputs (points, heights, radii, seeds, counts of features)
//! are here; the planner's are in `planning::bounds`, which re-exports these.

use super::grid::Xy;

/// Largest `|x|`, `|y|` of any point, metres (beyond every projected frame).
pub const COORD_M: f64 = 1e8;
/// Largest `|height|` of a peak, altitude or synthetic base, metres.
pub const HEIGHT_M: f64 = 1e5;
/// Range of a radius or a peak spread, metres.
pub const RADIUS_M: [f64; 2] = [1.0, 1e6];
/// Largest seed: 2^53 - 1, the largest integer every JSON reader keeps exactly.
pub const MAX_SEED: u64 = (1 << 53) - 1;
/// Most threats, no-fly zones or synthetic peaks in one request (each costs a pass
/// over the terrain).
pub const MAX_FEATURES: usize = 100;

/// A request field that is wrong, and why. The service answers it as a `422`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {reason}")]
pub struct FieldError {
    /// JSON path of the field, e.g. `uavs[2].speed_mps.min`.
    pub field: String,
    /// What is wrong with it, in words for the user.
    pub reason: String,
}

impl FieldError {
    /// Builds a field error.
    pub fn new(field: impl Into<String>, reason: impl Into<String>) -> FieldError {
        FieldError { field: field.into(), reason: reason.into() }
    }
}

/// The result of one check.
pub type Check = Result<(), FieldError>;

/// A finite number.
///
/// # Errors
/// NaN or an infinity.
pub fn finite(field: &str, v: f64) -> Check {
    if v.is_finite() { Ok(()) } else { Err(FieldError::new(field, "must be a finite number")) }
}

/// A number in `[lo, hi]`.
///
/// # Errors
/// Outside it, or not finite.
pub fn in_range(field: &str, v: f64, [lo, hi]: [f64; 2]) -> Check {
    finite(field, v)?;
    if v >= lo && v <= hi {
        Ok(())
    } else {
        Err(FieldError::new(field, format!("must be within [{lo}, {hi}], got {v}")))
    }
}

/// A count in `[lo, hi]`.
///
/// # Errors
/// Outside it.
pub fn count_in(field: &str, v: usize, [lo, hi]: [usize; 2]) -> Check {
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(FieldError::new(field, format!("must be within [{lo}, {hi}], got {v}")))
    }
}

/// At most `max` items.
///
/// # Errors
/// More.
pub fn at_most(field: &str, len: usize, max: usize) -> Check {
    if len <= max { Ok(()) } else { Err(FieldError::new(field, format!("at most {max} items, got {len}"))) }
}

/// A seed in `[0, MAX_SEED]`.
///
/// # Errors
/// Above it.
pub fn seed(field: &str, v: u64) -> Check {
    if v <= MAX_SEED { Ok(()) } else { Err(FieldError::new(field, format!("must be at most {MAX_SEED}, got {v}"))) }
}

/// A height in `[-HEIGHT_M, HEIGHT_M]`.
///
/// # Errors
/// Outside it.
pub fn height(field: &str, v: f64) -> Check {
    in_range(field, v, [-HEIGHT_M, HEIGHT_M])
}

/// A point with both coordinates in `[-COORD_M, COORD_M]`.
///
/// # Errors
/// Naming `field.x` or `field.y`.
pub fn point(field: &str, p: Xy) -> Check {
    in_range(&format!("{field}.x"), p.x, [-COORD_M, COORD_M])?;
    in_range(&format!("{field}.y"), p.y, [-COORD_M, COORD_M])
}
