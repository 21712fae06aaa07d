//! Mission points as a caller gives them: planar metres `{"x", "y"}` in the terrain's
//! frame, or WGS 84 degrees `{"lat", "lon"}`. [`resolve`] is the one place that turns
//! a [`MissionInput`] into the planar [`Mission`] the planner works on, converting
//! through the terrain's georeference ([`Georef::planar_of`]).

use serde::de::Deserializer;
use serde::{Deserialize, Serialize, de};

use super::bounds::{in_range, point};
use super::mission::{Mission, Xy};
use super::validate::{FieldError, MissionPoint};
use crate::terrain::grid::{Georef, Point2};

/// A WGS 84 position, degrees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LatLon {
    /// Latitude, degrees north, in [-90, 90].
    pub lat: f64,
    /// Longitude, degrees east, in [-180, 180].
    pub lon: f64,
}

/// A mission point as given: exactly one of the two shapes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Position {
    /// `{"x", "y"}`: planar metres in the terrain's frame.
    Planar(Xy),
    /// `{"lat", "lon"}`: WGS 84 degrees (the terrain must have a position on Earth).
    Geodetic(LatLon),
}

/// Every key either shape may have, to tell a mixed or partial point apart from an
/// unknown key.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PositionKeys {
    x: Option<f64>,
    y: Option<f64>,
    lat: Option<f64>,
    lon: Option<f64>,
}

impl<'de> Deserialize<'de> for Position {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Position, D::Error> {
        let k = PositionKeys::deserialize(d)?;
        match (k.x, k.y, k.lat, k.lon) {
            (Some(x), Some(y), None, None) => Ok(Position::Planar(Xy { x, y })),
            (None, None, Some(lat), Some(lon)) => Ok(Position::Geodetic(LatLon { lat, lon })),
            _ => Err(de::Error::custom(
                "give a point as either {\"x\", \"y\"} (metres in the terrain's frame) or {\"lat\", \"lon\"} \
                 (WGS 84 degrees): both keys of one shape, no key of the other",
            )),
        }
    }
}

impl MissionPoint for Position {
    fn check(&self, field: &str) -> Result<(), FieldError> {
        match *self {
            Position::Planar(p) => point(field, p),
            Position::Geodetic(g) => {
                in_range(&format!("{field}.lat"), g.lat, [-90.0, 90.0])?;
                in_range(&format!("{field}.lon"), g.lon, [-180.0, 180.0])
            }
        }
    }

    fn in_its_plane(&self) -> (Point2, bool) {
        match *self {
            Position::Planar(p) => (p.point(), false),
            Position::Geodetic(g) => (Point2::new(g.lon, g.lat), true),
        }
    }
}

/// A mission as a caller gives it (points planar or geodetic).
pub type MissionInput = Mission<Position>;

/// Why a [`MissionInput`] could not be made planar.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PositionError {
    /// A point is given as lat/lon but the terrain has no position on Earth.
    #[error("{field} is given as lat/lon, but the terrain has no position on Earth")]
    NoGeodeticOrigin {
        /// JSON path of the point.
        field: String,
    },
    /// A position has no finite planar point in the terrain's frame.
    #[error("{0}")]
    Invalid(FieldError),
    /// A point given as lat/lon lies, in the terrain's frame, outside the range of
    /// planar points (`validate_mission`'s range, which it checked on the lat/lon).
    #[error("{0}")]
    OutOfRange(FieldError),
}

/// A planar mission and the points of it that were given as lat/lon.
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    /// The mission the planner works on.
    pub mission: Mission,
    /// `(JSON path, position as given)` of every point given as lat/lon.
    pub geodetic: Vec<(String, LatLon)>,
}

impl Resolved {
    /// A field error about a point, stated with the lat/lon it was given as (when it
    /// was); other errors unchanged.
    pub fn explain(&self, e: FieldError) -> FieldError {
        match self.geodetic.iter().find(|(field, _)| *field == e.field) {
            Some((_, g)) => FieldError { reason: format!("{} (given as lat {}, lon {})", e.reason, g.lat, g.lon), ..e },
            None => e,
        }
    }
}

/// Turns every point of the mission into planar metres of the terrain whose
/// georeference is `georef` (planar points are kept as given), and checks the
/// points it converted: a mission validated as given ([`super::validate::validate_mission`])
/// is then a valid planar mission, with no second validation.
///
/// # Errors
/// [`PositionError::NoGeodeticOrigin`] for the first lat/lon point when `georef` has
/// no position; [`PositionError::Invalid`] when a position has no finite planar point;
/// once every point is converted, [`PositionError::OutOfRange`] for the first
/// converted one (in document order) outside the range of planar points.
pub fn resolve(input: MissionInput, georef: &Georef) -> Result<Resolved, PositionError> {
    let mut geodetic = Vec::new();
    let mut converted = Vec::new();
    let mission = input.try_map_points(|field, p| match p {
        Position::Planar(xy) => Ok(xy),
        Position::Geodetic(g) => {
            let Some(planar) = georef.planar_of(g.lat, g.lon) else {
                return Err(PositionError::NoGeodeticOrigin { field: field.to_string() });
            };
            if !(planar.x.is_finite() && planar.y.is_finite()) {
                let why = format!("lat {}, lon {} has no planar point in the terrain's frame", g.lat, g.lon);
                return Err(PositionError::Invalid(FieldError::new(field, why)));
            }
            geodetic.push((field.to_string(), g));
            converted.push((field.to_string(), Xy::from(planar)));
            Ok(Xy::from(planar))
        }
    })?;
    for (field, p) in &converted {
        point(field, *p).map_err(PositionError::OutOfRange)?;
    }
    Ok(Resolved { mission, geodetic })
}

#[cfg(test)]
mod tests {
    use serde_json::json;

    use super::*;
    use crate::terrain::grid::Point2;

    fn input(target: serde_json::Value) -> Result<MissionInput, serde_json::Error> {
        serde_json::from_value(json!({"target": target, "uavs": [{"id": "a", "start": {"x": 1, "y": 2}}]}))
    }

    #[test]
    fn a_point_is_exactly_one_shape() {
        assert_eq!(input(json!({"x": 3, "y": 4})).unwrap().target, Position::Planar(Xy { x: 3.0, y: 4.0 }));
        let g = input(json!({"lat": 47.5, "lon": 8.5})).unwrap().target;
        assert_eq!(g, Position::Geodetic(LatLon { lat: 47.5, lon: 8.5 }));
        for bad in [json!({"x": 1, "lat": 2}), json!({"lat": 47.5}), json!({"x": 1, "y": 2, "lon": 3}), json!({})] {
            let e = input(bad.clone()).unwrap_err().to_string();
            assert!(e.contains("either {\"x\", \"y\"}"), "{bad}: {e}");
        }
        assert!(input(json!({"x": 1, "y": 2, "z": 3})).unwrap_err().to_string().contains("unknown field `z`"));
    }

    #[test]
    fn resolving_converts_through_the_georef_and_remembers_what_was_geodetic() {
        let georef = Georef::anchored(Point2::new(100.0, 200.0), 47.0, 8.0);
        let m = input(json!({"lat": 47.0, "lon": 8.0})).unwrap();
        let r = resolve(m.clone(), &georef).unwrap();
        assert_eq!(r.mission.target, Xy::from(georef.planar_of(47.0, 8.0).unwrap()));
        assert_eq!(r.mission.uavs[0].start, Xy { x: 1.0, y: 2.0 });
        assert_eq!(r.geodetic, vec![("target".to_string(), LatLon { lat: 47.0, lon: 8.0 })]);
        let e = r.explain(FieldError::new("target", "lies outside"));
        assert_eq!(e.reason, "lies outside (given as lat 47, lon 8)");
        assert_eq!(r.explain(FieldError::new("uavs[0].start", "x")).reason, "x");
        let nowhere = Georef::default();
        assert_eq!(resolve(m, &nowhere), Err(PositionError::NoGeodeticOrigin { field: "target".into() }));
    }

    #[test]
    fn a_converted_point_outside_the_planar_range_is_refused_naming_its_coordinate() {
        // An anchor far east in its own frame: the converted target's x is past 1e8 m.
        let georef = Georef::anchored(Point2::new(99_999_990.0, 0.0), 0.0, 0.0);
        let m = input(json!({"lat": 0.0, "lon": 0.001})).unwrap();
        match resolve(m, &georef) {
            Err(PositionError::OutOfRange(f)) => assert_eq!(f.field, "target.x", "{f}"),
            other => panic!("expected the converted target out of range, got {other:?}"),
        }
        // The planar start is not checked here: the mission was validated as given.
        let m = input(json!({"lat": 0.0, "lon": 0.0})).unwrap();
        assert!(resolve(m, &georef).is_ok());
    }
}
