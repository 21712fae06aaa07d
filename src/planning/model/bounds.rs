//! The documented range of every numeric field and id of a request (docs/model.md,
//! the mission JSON; the OpenAPI schema), and the checks that enforce them: each failure is a
//! [`FieldError`] naming the field.
//!
//! The planner's counts (`population`, `iterations`, `waypoints`, `runs`, UAVs) also
//! have server limits (`--max-population`, ...); the caps here are the absolute ones
//! the command line, which has no limits, is held to.

use crate::planning::model::mission::Interval;
pub use crate::terrain::fields::{
    COORD_M, Check, FieldError, HEIGHT_M, MAX_FEATURES, MAX_SEED, RADIUS_M, at_most, count_in, finite, height,
    in_range, point, seed,
};

/// Range of an airspeed, m/s.
pub const SPEED_MPS: [f64; 2] = [0.1, 1000.0];
/// Range of a wind speed, m/s ([`crate::planning::model::wind::MAX_WIND_MPS`]).
pub const WIND_SPEED_MPS: [f64; 2] = [0.0, crate::planning::model::wind::MAX_WIND_MPS];
/// Range of a sequential arrival interval, seconds.
pub const INTERVAL_S: [f64; 2] = [0.0, 86_400.0];
/// Range of a UAV's `launch_time_s`, seconds.
pub const LAUNCH_TIME_S: [f64; 2] = [0.0, 86_400.0];
/// Range of a heading (`uavs[].start_heading_deg`, `approach_heading_deg`), degrees
/// clockwise from grid north.
pub const HEADING_DEG: [f64; 2] = [0.0, 360.0];
/// Range of `constraints.max_bank_deg`, degrees.
pub const BANK_DEG: [f64; 2] = [1.0, 89.0];
/// Range of each separation distance, metres.
pub const SEPARATION_M: [f64; 2] = [0.0, 1e5];
/// Range of a mission's `time_budget_s`, seconds.
pub const TIME_BUDGET_S: [f64; 2] = [0.1, 86_400.0];
/// Range of a coordination track length, metres.
pub const TRACK_LENGTH_M: [f64; 2] = [1.0, 1e8];
/// Most UAVs in one mission without a server limit.
pub const MAX_UAVS: usize = 10_000;
/// Ranges of the planner's counts without a server limit.
pub const POPULATION: [usize; 2] = [4, 100_000];
/// See [`POPULATION`].
pub const ITERATIONS: [usize; 2] = [1, 1_000_000];
/// See [`POPULATION`].
pub const WAYPOINTS: [usize; 2] = [1, 1000];
/// See [`POPULATION`].
pub const RUNS: [usize; 2] = [1, 10_000];
/// Range of `planner.abc_limit`.
pub const ABC_LIMIT: [usize; 2] = [1, 1_000_000];
/// Largest coarsening factor a mission may ask for (`planner.coarsening`).
pub const MAX_COARSENING: usize = 32;
/// `planner.coarsening`.
pub const COARSENING: [usize; 2] = [1, MAX_COARSENING];
/// Most vertices of one no-fly zone, its holes included.
pub const MAX_ZONE_VERTICES: usize = 10_000;
/// Most holes of one no-fly zone.
pub const MAX_ZONE_HOLES: usize = 100;
/// Longest id of a UAV, threat or zone.
pub const ID_MAX_LEN: usize = 64;
/// The id pattern, as in the OpenAPI schema: it becomes a path segment of
/// `uavs/{id}/mission.plan`, so no leading dot (no `.` or `..`).
pub const ID_PATTERN: &str = "^[A-Za-z0-9_-][A-Za-z0-9._-]{0,63}$";

/// An interval `{min, max}` with both ends in `range` and `min <= max`.
///
/// # Errors
/// Naming `field.min` or `field.max`.
pub fn interval(field: &str, i: Interval, range: [f64; 2]) -> Check {
    let min_field = format!("{field}.min");
    in_range(&min_field, i.min, range)?;
    in_range(&format!("{field}.max"), i.max, range)?;
    if i.min > i.max {
        return Err(FieldError::new(min_field, format!("must be <= max ({}), got {}", i.max, i.min)));
    }
    Ok(())
}

/// An id matching [`ID_PATTERN`].
///
/// # Errors
/// Empty, too long, a leading dot or another character.
pub fn id(field: &str, id: &str) -> Check {
    let allowed = |c: char| c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-');
    if id.is_empty() || id.len() > ID_MAX_LEN || id.starts_with('.') || !id.chars().all(allowed) {
        return Err(FieldError::new(
            field,
            format!("must be 1 to {ID_MAX_LEN} of A-Z a-z 0-9 . _ - not starting with a dot, got {id:?}"),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_are_path_safe_names() {
        for ok in ["u1", "UAV-2", "a.b_c", "-", &"x".repeat(64)] {
            assert!(id("f", ok).is_ok(), "{ok}");
        }
        for bad in ["", ".", "..", ".hidden", "a/b", "a b", "ü", "a%2F", &"x".repeat(65)] {
            assert_eq!(id("f", bad).unwrap_err().field, "f", "{bad}");
        }
    }
}
