//! Checks a mission before any planning: every problem names the JSON field and why.

use std::collections::HashSet;

use super::coordination::Interval;
use super::mission::{Mission, Xy};

/// A mission field that is wrong, and why. The service answers it as a `422`.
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

type Check = Result<(), FieldError>;

fn finite(field: &str, v: f64) -> Check {
    if v.is_finite() { Ok(()) } else { Err(FieldError::new(field, "must be a finite number")) }
}

fn positive(field: &str, v: f64) -> Check {
    finite(field, v)?;
    if v > 0.0 { Ok(()) } else { Err(FieldError::new(field, format!("must be > 0, got {v}"))) }
}

fn in_range(field: &str, v: f64, lo: f64, hi: f64) -> Check {
    finite(field, v)?;
    if v >= lo && v <= hi {
        Ok(())
    } else {
        Err(FieldError::new(field, format!("must be within [{lo}, {hi}], got {v}")))
    }
}

fn xy(field: &str, p: Xy) -> Check {
    finite(&format!("{field}.x"), p.x)?;
    finite(&format!("{field}.y"), p.y)
}

/// Checks an interval `{min, max}` with `lower <= min <= max`, both finite.
///
/// # Errors
/// A [`FieldError`] naming `field.min` or `field.max`.
pub fn interval(field: &str, i: Interval, lower: f64, strict_lower: bool) -> Check {
    let min_field = format!("{field}.min");
    finite(&min_field, i.min)?;
    finite(&format!("{field}.max"), i.max)?;
    if (strict_lower && i.min <= lower) || i.min < lower {
        let op = if strict_lower { ">" } else { ">=" };
        return Err(FieldError::new(min_field, format!("must be {op} {lower}, got {}", i.min)));
    }
    if i.min > i.max {
        return Err(FieldError::new(min_field, format!("must be <= max ({}), got {}", i.max, i.min)));
    }
    Ok(())
}

/// Checks everything about a mission that does not need the terrain.
///
/// # Errors
/// The first [`FieldError`] found, in document order.
pub fn validate_mission(m: &Mission) -> Check {
    if let Some(b) = m.time_budget_s {
        positive("time_budget_s", b)?;
    }
    xy("target", m.target)?;
    if m.uavs.is_empty() {
        return Err(FieldError::new("uavs", "at least one UAV is needed"));
    }
    let mut ids = HashSet::new();
    for (i, u) in m.uavs.iter().enumerate() {
        let f = format!("uavs[{i}]");
        if u.id.trim().is_empty() {
            return Err(FieldError::new(format!("{f}.id"), "must not be empty"));
        }
        if !ids.insert(u.id.as_str()) {
            return Err(FieldError::new(format!("{f}.id"), format!("duplicate id {:?}", u.id)));
        }
        xy(&format!("{f}.start"), u.start)?;
        interval(&format!("{f}.speed_mps"), u.speed_mps, 0.0, true)?;
    }
    for (i, t) in m.threats.iter().enumerate() {
        let f = format!("threats[{i}]");
        xy(&format!("{f}.center"), t.center)?;
        match (t.radius_m, t.peak) {
            (Some(r), _) => positive(&format!("{f}.radius_m"), r)?,
            (None, None) => {
                return Err(FieldError::new(format!("{f}.radius_m"), "is required for a threat without a peak"));
            }
            (None, Some(_)) => {}
        }
        in_range(&format!("{f}.weight"), t.weight, 0.0, 1e6)?;
        if let Some(p) = t.peak {
            finite(&format!("{f}.peak.height_m"), p.height_m)?;
            positive(&format!("{f}.peak.spread_m.x"), p.spread_m.x)?;
            positive(&format!("{f}.peak.spread_m.y"), p.spread_m.y)?;
        }
    }
    for (i, z) in m.no_fly_zones.iter().enumerate() {
        let f = format!("no_fly_zones[{i}]");
        xy(&format!("{f}.center"), z.center)?;
        positive(&format!("{f}.radius_m"), z.radius_m)?;
    }
    validate_settings(m)
}

fn validate_settings(m: &Mission) -> Check {
    let p = &m.planner;
    if p.population < 4 {
        return Err(FieldError::new("planner.population", "must be at least 4 (two food sources)"));
    }
    if p.iterations == 0 {
        return Err(FieldError::new("planner.iterations", "must be at least 1"));
    }
    if p.waypoints == 0 {
        return Err(FieldError::new("planner.waypoints", "must be at least 1"));
    }
    if p.runs == 0 {
        return Err(FieldError::new("planner.runs", "must be at least 1"));
    }
    if p.abc_limit == Some(0) {
        return Err(FieldError::new("planner.abc_limit", "must be at least 1"));
    }
    in_range("cost.threat_weight", m.cost.threat_weight, 0.0, 1.0)?;
    let c = &m.constraints;
    in_range("constraints.clearance_m", c.clearance_m, 0.0, 1e5)?;
    in_range("constraints.max_climb_deg", c.max_climb_deg, 0.1, 89.9)?;
    in_range("constraints.max_turn_deg", c.max_turn_deg, 0.0, 180.0)?;
    if let Some(a) = c.max_altitude_m {
        finite("constraints.max_altitude_m", a)?;
    }
    if let Some(r) = c.min_turn_radius_m {
        in_range("constraints.min_turn_radius_m", r, 0.0, 1e6)?;
    }
    if c.smoothing_cells > 50 {
        return Err(FieldError::new("constraints.smoothing_cells", "must be at most 50"));
    }
    interval("coordination.interval_s", m.coordination.interval_s, 0.0, false)
}
