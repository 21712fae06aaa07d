//! A no-fly zone of the mission: a circle or a polygon with holes, optionally in an
//! altitude band (docs/model.md, "No-fly zones"). Serde types and their shapes; the
//! geometry is [`crate::terrain::polygon`]'s.

use serde::{Deserialize, Serialize};

use crate::terrain::grid::{Point2, Xy};
use crate::terrain::polygon::Polygon;

/// A no-fly zone: a circle (`center`, `radius_m`) or a polygon (`polygon`, optional
/// `holes`), holding between `floor_m` and `ceiling_m` (AMSL; from the ground and
/// without top when omitted) (docs/model.md, "No-fly zones").
///
/// A circle makes the cells whose centres it covers impassable; a polygon every
/// cell it touches, and the flown track is checked against the polygon itself.
/// Either holds at a cell only when the surface there lies in the zone's band
/// widened by the clearance (a UAV passes over a zone whose ceiling it clears, or
/// under its floor).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, bound(deserialize = "P: Deserialize<'de>"))]
pub struct NoFlyZone<P = Xy> {
    /// Name; default `Z1`, `Z2`, ... by position.
    #[serde(default)]
    pub id: Option<String>,
    /// Centre of a circle.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center: Option<P>,
    /// Radius of a circle, metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius_m: Option<f64>,
    /// The outer ring of a polygon: at least 3 vertices, not closed (the last joins
    /// the first), either orientation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub polygon: Option<Vec<P>>,
    /// Holes of a polygon, rings as `polygon`'s.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub holes: Vec<Vec<P>>,
    /// Lowest altitude the zone holds at, metres AMSL; the ground when omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub floor_m: Option<f64>,
    /// Highest altitude the zone holds at, metres AMSL; no top when omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ceiling_m: Option<f64>,
}

impl<P> NoFlyZone<P> {
    /// A circle through the whole column, unnamed.
    pub fn circle(center: P, radius_m: f64) -> NoFlyZone<P> {
        let (center, radius_m) = (Some(center), Some(radius_m));
        NoFlyZone { id: None, center, radius_m, polygon: None, holes: Vec::new(), floor_m: None, ceiling_m: None }
    }

    /// A polygon through the whole column, unnamed.
    pub fn polygon(outer: Vec<P>, holes: Vec<Vec<P>>) -> NoFlyZone<P> {
        NoFlyZone {
            id: None,
            center: None,
            radius_m: None,
            polygon: Some(outer),
            holes,
            floor_m: None,
            ceiling_m: None,
        }
    }

    /// The altitude band it holds in, metres AMSL: `(floor, ceiling)`, infinite
    /// where not given.
    pub fn band(&self) -> (f64, f64) {
        (self.floor_m.unwrap_or(f64::NEG_INFINITY), self.ceiling_m.unwrap_or(f64::INFINITY))
    }
}

impl NoFlyZone {
    /// Whether a point lies inside the zone's area, its boundary included (the
    /// area only: the band is not looked at).
    pub fn covers(&self, p: Point2) -> bool {
        match (&self.center, self.radius_m, &self.polygon) {
            (Some(c), Some(r), _) => (p - c.point()).norm_squared() <= r * r,
            (_, _, Some(_)) => self.area_polygon().is_some_and(|a| a.contains(p)),
            _ => false,
        }
    }

    /// The polygon of a polygon zone, its holes included; `None` for a circle.
    pub fn area_polygon(&self) -> Option<Polygon> {
        let ring = |r: &Vec<Xy>| r.iter().map(|p| p.point()).collect::<Vec<_>>();
        let outer = self.polygon.as_ref()?;
        Some(Polygon::new(ring(outer), self.holes.iter().map(ring).collect()))
    }
}

impl<P> NoFlyZone<P> {
    /// The same zone with every point mapped by `f` (given its JSON path under
    /// `field`), in document order.
    pub(super) fn try_map_points<Q, E>(
        self,
        field: &str,
        f: &mut impl FnMut(&str, P) -> Result<Q, E>,
    ) -> Result<NoFlyZone<Q>, E> {
        let center = self.center.map(|c| f(&format!("{field}.center"), c)).transpose()?;
        let mut ring = |path: String, r: Vec<P>| {
            r.into_iter().enumerate().map(|(k, p)| f(&format!("{path}[{k}]"), p)).collect::<Result<Vec<Q>, E>>()
        };
        let polygon = self.polygon.map(|r| ring(format!("{field}.polygon"), r)).transpose()?;
        let holes = (self.holes.into_iter().enumerate())
            .map(|(h, r)| ring(format!("{field}.holes[{h}]"), r))
            .collect::<Result<_, E>>()?;
        let NoFlyZone { id, radius_m, floor_m, ceiling_m, .. } = self;
        Ok(NoFlyZone { id, center, radius_m, polygon, holes, floor_m, ceiling_m })
    }
}
