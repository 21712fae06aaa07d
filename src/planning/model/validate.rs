//! Checks a mission before any planning: every problem names the JSON field and why.
//! The ranges are those of [`super::bounds`] (docs/model.md, the mission JSON, OpenAPI schema).

use std::collections::HashSet;

use super::bounds as b;
use super::bounds::{at_most, count_in, height, in_range, interval, point};
use super::mission::{Mission, Xy};
use crate::terrain::grid::Point2;
use crate::terrain::polygon::{HoleDefect, RingDefect, holes_defect, ring_defect};

pub use crate::terrain::fields::FieldError;

type Check = Result<(), FieldError>;

/// A point type of a mission, checked for its documented range.
pub trait MissionPoint {
    /// Checks the point found at JSON path `field`.
    ///
    /// # Errors
    /// A [`FieldError`] naming the failing coordinate, e.g. `target.x`.
    fn check(&self, field: &str) -> Check;

    /// The point in the plane its form gives it (planar metres, or longitude and
    /// latitude as `(x, y)`), and whether that form is latitude and longitude: a
    /// zone's rings are checked for simplicity in it (a simple ring in degrees is
    /// simple once projected, at the scale of a terrain).
    fn in_its_plane(&self) -> (Point2, bool);
}

impl MissionPoint for Xy {
    fn check(&self, field: &str) -> Check {
        point(field, *self)
    }

    fn in_its_plane(&self) -> (Point2, bool) {
        (self.point(), false)
    }
}

/// Checks that `id` (the id given, or the default one) is not taken yet.
fn unique(seen: &mut HashSet<String>, field: &str, id: &str, given: bool) -> Check {
    if seen.insert(id.to_string()) {
        return Ok(());
    }
    let whose = if given { "" } else { " (the default id of this entry)" };
    Err(FieldError::new(field, format!("duplicate id {id:?}{whose}")))
}

/// Checks everything about a mission that does not need the terrain (whatever form
/// its points are given in).
///
/// # Errors
/// The first [`FieldError`] found, in document order.
pub fn validate_mission<P: MissionPoint>(m: &Mission<P>) -> Check {
    m.target.check("target")?;
    if m.uavs.is_empty() {
        return Err(FieldError::new("uavs", "at least one UAV is needed"));
    }
    at_most("uavs", m.uavs.len(), b::MAX_UAVS)?;
    let mut ids = HashSet::new();
    for (i, u) in m.uavs.iter().enumerate() {
        let f = format!("uavs[{i}]");
        b::id(&format!("{f}.id"), &u.id)?;
        unique(&mut ids, &format!("{f}.id"), &u.id, true)?;
        u.start.check(&format!("{f}.start"))?;
        interval(&format!("{f}.speed_mps"), u.speed_mps, b::SPEED_MPS)?;
        in_range(&format!("{f}.launch_time_s"), u.launch_time_s, b::LAUNCH_TIME_S)?;
        if let Some(h) = u.start_heading_deg {
            in_range(&format!("{f}.start_heading_deg"), h, b::HEADING_DEG)?;
        }
    }
    if let Some(h) = m.approach_heading_deg {
        in_range("approach_heading_deg", h, b::HEADING_DEG)?;
    }
    validate_threats(m)?;
    validate_zones(m)?;
    validate_settings(m)?;
    validate_wind(m)
}

/// The wind: every speed in [`b::WIND_SPEED_MPS`], every direction in
/// [`b::HEADING_DEG`], layers in strictly increasing altitude (and then no uniform
/// speed beside them), and the strongest wind below every UAV's minimum airspeed:
/// at a slower airspeed a UAV could not make headway on some heading, and the
/// planner chooses headings and the coordination airspeeds freely
/// (docs/model.md, "Wind").
fn validate_wind<P>(m: &Mission<P>) -> Check {
    let w = &m.wind;
    in_range("wind.speed_mps", w.speed_mps, b::WIND_SPEED_MPS)?;
    in_range("wind.from_deg", w.from_deg, b::HEADING_DEG)?;
    at_most("wind.layers", w.layers.len(), b::MAX_FEATURES)?;
    if !w.layers.is_empty() && w.speed_mps != 0.0 {
        return Err(FieldError::new(
            "wind.speed_mps",
            "give either a uniform wind (speed_mps, from_deg) or layers, not both: with layers, speed_mps must be 0",
        ));
    }
    for (i, l) in w.layers.iter().enumerate() {
        let f = format!("wind.layers[{i}]");
        height(&format!("{f}.altitude_m"), l.altitude_m)?;
        in_range(&format!("{f}.speed_mps"), l.speed_mps, b::WIND_SPEED_MPS)?;
        in_range(&format!("{f}.from_deg"), l.from_deg, b::HEADING_DEG)?;
        if i > 0 && l.altitude_m <= w.layers[i - 1].altitude_m {
            return Err(FieldError::new(
                format!("{f}.altitude_m"),
                format!(
                    "layers must be in increasing altitude: {} m is not above {} m",
                    l.altitude_m,
                    w.layers[i - 1].altitude_m
                ),
            ));
        }
    }
    let strongest = w.max_speed_mps();
    if strongest == 0.0 {
        return Ok(());
    }
    let field = match w.layers.iter().position(|l| l.speed_mps == strongest) {
        Some(i) => format!("wind.layers[{i}].speed_mps"),
        None => "wind.speed_mps".to_string(),
    };
    for (i, u) in m.uavs.iter().enumerate() {
        if strongest >= u.speed_mps.min {
            return Err(FieldError::new(
                field,
                format!(
                    "a wind of {strongest} m/s is not below the minimum airspeed {} m/s of '{}'                      (uavs[{i}].speed_mps.min): against it the UAV would make no headway",
                    u.speed_mps.min, u.id
                ),
            ));
        }
    }
    Ok(())
}

fn validate_threats<P: MissionPoint>(m: &Mission<P>) -> Check {
    at_most("threats", m.threats.len(), b::MAX_FEATURES)?;
    let mut ids = HashSet::new();
    for (i, t) in m.threats.iter().enumerate() {
        let f = format!("threats[{i}]");
        if let Some(id) = &t.id {
            b::id(&format!("{f}.id"), id)?;
        }
        let id = t.id.clone().unwrap_or_else(|| format!("T{}", i + 1));
        unique(&mut ids, &format!("{f}.id"), &id, t.id.is_some())?;
        t.center.check(&format!("{f}.center"))?;
        match (t.radius_m, t.peak) {
            (Some(r), _) => in_range(&format!("{f}.radius_m"), r, b::RADIUS_M)?,
            (None, None) => {
                return Err(FieldError::new(format!("{f}.radius_m"), "is required for a threat without a peak"));
            }
            (None, Some(_)) => {}
        }
        in_range(&format!("{f}.weight"), t.weight, [0.0, 1e6])?;
        if let Some(p) = t.peak {
            height(&format!("{f}.peak.height_m"), p.height_m)?;
            in_range(&format!("{f}.peak.spread_m.x"), p.spread_m.x, b::RADIUS_M)?;
            in_range(&format!("{f}.peak.spread_m.y"), p.spread_m.y, b::RADIUS_M)?;
        }
    }
    Ok(())
}

fn validate_zones<P: MissionPoint>(m: &Mission<P>) -> Check {
    at_most("no_fly_zones", m.no_fly_zones.len(), b::MAX_FEATURES)?;
    let mut ids = HashSet::new();
    for (i, z) in m.no_fly_zones.iter().enumerate() {
        let f = format!("no_fly_zones[{i}]");
        if let Some(id) = &z.id {
            b::id(&format!("{f}.id"), id)?;
        }
        let id = z.id.clone().unwrap_or_else(|| format!("Z{}", i + 1));
        unique(&mut ids, &format!("{f}.id"), &id, z.id.is_some())?;
        match (&z.center, z.radius_m, &z.polygon) {
            (Some(c), Some(r), None) if z.holes.is_empty() => {
                c.check(&format!("{f}.center"))?;
                in_range(&format!("{f}.radius_m"), r, b::RADIUS_M)?;
            }
            (None, None, Some(outer)) => validate_polygon(&f, outer, &z.holes)?,
            (Some(_), None, None) => return Err(FieldError::new(format!("{f}.radius_m"), "is required with center")),
            (None, Some(_), None) => return Err(FieldError::new(format!("{f}.center"), "is required with radius_m")),
            (Some(_), Some(_), None) => {
                return Err(FieldError::new(format!("{f}.holes"), "are for a polygon, not a circle"));
            }
            (None, None, None) => {
                return Err(FieldError::new(&f, "needs a shape: center and radius_m (a circle) or polygon"));
            }
            (_, _, Some(_)) => {
                return Err(FieldError::new(&f, "is a circle (center, radius_m) or a polygon, not both"));
            }
        }
        validate_band(&f, z.floor_m, z.ceiling_m)?;
    }
    Ok(())
}

/// A polygon zone's rings: vertex counts, each vertex, one form of point per
/// zone, each ring simple, the holes inside the outer ring and apart.
fn validate_polygon<P: MissionPoint>(f: &str, outer: &[P], holes: &[Vec<P>]) -> Check {
    at_most(&format!("{f}.holes"), holes.len(), b::MAX_ZONE_HOLES)?;
    let vertices = outer.len() + holes.iter().map(Vec::len).sum::<usize>();
    at_most(&format!("{f}.polygon"), vertices, b::MAX_ZONE_VERTICES)?;
    let rings = std::iter::once((format!("{f}.polygon"), outer))
        .chain(holes.iter().enumerate().map(|(h, r)| (format!("{f}.holes[{h}]"), r.as_slice())));
    let mut planes = Vec::with_capacity(holes.len() + 1);
    let mut form = None;
    for (field, ring) in rings {
        let mut plane = Vec::with_capacity(ring.len());
        for (k, p) in ring.iter().enumerate() {
            p.check(&format!("{field}[{k}]"))?;
            let (q, geodetic) = p.in_its_plane();
            if *form.get_or_insert(geodetic) != geodetic {
                return Err(FieldError::new(format!("{field}[{k}]"), "mixes {x, y} and {lat, lon} points in one zone"));
            }
            plane.push(q);
        }
        if let Some(defect) = ring_defect(&plane) {
            let at = match defect {
                RingDefect::RepeatedVertex(k) | RingDefect::SelfIntersection(k, _) => format!("{field}[{k}]"),
                RingDefect::TooFewVertices(_) | RingDefect::NoArea => field,
            };
            return Err(FieldError::new(at, format!("is not a simple polygon: {defect}")));
        }
        planes.push(plane);
    }
    match holes_defect(&planes[0], &planes[1..]) {
        Some(d @ (HoleDefect::Outside(h, _) | HoleDefect::Crosses(h, _) | HoleDefect::Nested(h, _))) => {
            Err(FieldError::new(format!("{f}.holes[{h}]"), d.to_string()))
        }
        None => Ok(()),
    }
}

/// A zone's altitude band: heights, the floor under the ceiling.
fn validate_band(f: &str, floor: Option<f64>, ceiling: Option<f64>) -> Check {
    if let Some(v) = floor {
        height(&format!("{f}.floor_m"), v)?;
    }
    if let Some(v) = ceiling {
        height(&format!("{f}.ceiling_m"), v)?;
    }
    match (floor, ceiling) {
        (Some(lo), Some(hi)) if lo >= hi => {
            Err(FieldError::new(format!("{f}.ceiling_m"), format!("must be above floor_m ({lo} m)")))
        }
        _ => Ok(()),
    }
}

fn validate_settings<P>(m: &Mission<P>) -> Check {
    let p = &m.planner;
    count_in("planner.population", p.population, b::POPULATION)?;
    count_in("planner.iterations", p.iterations, b::ITERATIONS)?;
    count_in("planner.waypoints", p.waypoints, b::WAYPOINTS)?;
    count_in("planner.runs", p.runs, b::RUNS)?;
    b::seed("planner.seed", p.seed)?;
    if let Some(l) = p.abc_limit {
        count_in("planner.abc_limit", l, b::ABC_LIMIT)?;
    }
    if let Some(k) = p.coarsening {
        count_in("planner.coarsening", k, b::COARSENING)?;
    }
    in_range("cost.threat_weight", m.cost.threat_weight, [0.0, 1.0])?;
    let c = &m.constraints;
    in_range("constraints.clearance_m", c.clearance_m, [0.0, 1e5])?;
    in_range("constraints.max_climb_deg", c.max_climb_deg, [0.1, 89.9])?;
    in_range("constraints.max_turn_deg", c.max_turn_deg, [0.0, 180.0])?;
    if let Some(a) = c.max_altitude_m {
        height("constraints.max_altitude_m", a)?;
    }
    if let Some(r) = c.min_turn_radius_m {
        in_range("constraints.min_turn_radius_m", r, [0.0, 1e6])?;
    }
    count_in("constraints.smoothing_cells", c.smoothing_cells, [0, 50])?;
    in_range("constraints.max_bank_deg", c.max_bank_deg, b::BANK_DEG)?;
    let k = &m.coordination;
    if let Some(i) = k.interval_s {
        interval("coordination.interval_s", i, b::INTERVAL_S)?;
    }
    in_range("coordination.separation.horizontal_m", k.separation.horizontal_m, b::SEPARATION_M)?;
    in_range("coordination.separation.vertical_m", k.separation.vertical_m, b::SEPARATION_M)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mission(wind: serde_json::Value) -> Mission {
        serde_json::from_value(serde_json::json!({
            "target": {"x": 1000.0, "y": 0.0},
            "uavs": [{"id": "a", "start": {"x": 0.0, "y": 0.0}, "speed_mps": {"min": 25.0, "max": 35.0}},
                     {"id": "b", "start": {"x": 0.0, "y": 50.0}, "speed_mps": {"min": 20.0, "max": 35.0}}],
            "wind": wind
        }))
        .unwrap()
    }

    fn field(wind: serde_json::Value) -> Option<String> {
        validate_mission(&mission(wind)).err().map(|e| e.field)
    }

    #[test]
    fn a_wind_is_checked_for_its_ranges_and_against_every_minimum_airspeed() {
        use serde_json::json;
        assert_eq!(field(json!({"speed_mps": 12.0, "from_deg": 360.0})), None);
        assert_eq!(field(json!({"speed_mps": f64::MAX, "from_deg": 0.0})).as_deref(), Some("wind.speed_mps"));
        assert_eq!(field(json!({"speed_mps": 5.0, "from_deg": -0.5})).as_deref(), Some("wind.from_deg"));
        // 20 m/s is below a's 25 but not below b's 20: b would make no headway against it.
        let e = validate_mission(&mission(json!({"speed_mps": 20.0, "from_deg": 90.0}))).unwrap_err();
        assert_eq!(e.field, "wind.speed_mps");
        assert!(e.reason.contains("'b'") && e.reason.contains("uavs[1].speed_mps.min"), "{e}");
        assert_eq!(field(json!({"speed_mps": 19.9, "from_deg": 90.0})), None);
        // Layers: increasing altitude, the strongest one named, no uniform speed beside them.
        let layer = |z: f64, v: f64| json!({"altitude_m": z, "speed_mps": v, "from_deg": 10.0});
        assert_eq!(field(json!({"layers": [layer(100.0, 5.0), layer(900.0, 15.0)]})), None);
        assert_eq!(
            field(json!({"layers": [layer(100.0, 5.0), layer(100.0, 15.0)]})).as_deref(),
            Some("wind.layers[1].altitude_m")
        );
        assert_eq!(
            field(json!({"layers": [layer(100.0, 5.0), layer(900.0, 22.0), layer(1200.0, 3.0)]})).as_deref(),
            Some("wind.layers[1].speed_mps")
        );
        assert_eq!(field(json!({"speed_mps": 1.0, "layers": [layer(100.0, 5.0)]})).as_deref(), Some("wind.speed_mps"));
        assert_eq!(field(json!({"layers": [layer(100.0, 61.0)]})).as_deref(), Some("wind.layers[0].speed_mps"));
    }
}
