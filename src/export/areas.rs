//! The mission's areas beside the tracks in the GeoJSON, planar JSON and KML
//! exports: every no-fly zone (a circle as its 64-gon, a polygon with its holes) and
//! every threat's range (its 64-gon), as planar rings closed by repeating their first
//! vertex, outer rings counter-clockwise and holes clockwise (RFC 7946's right-hand
//! rule once in longitude and latitude, x east and y north).

use serde_json::{Value, json};

use crate::planning::mission::{Mission, NoFlyZone};
use crate::planning::threat::Threat;
use crate::terrain::grid::Point2;
use crate::terrain::polygon::signed_area2;

/// Vertices of the polygon a circle is written as.
pub const CIRCLE_VERTICES: usize = 64;

/// One area: its id, its rings (outer first) and its properties (`kind`:
/// `"no_fly_zone"` or `"threat"`, and what defines it).
#[derive(Debug, Clone, PartialEq)]
pub struct Area {
    /// The zone's or threat's id (the default one when none was given).
    pub id: String,
    /// Closed rings, the outer one first.
    pub rings: Vec<Vec<Point2>>,
    /// The feature's properties.
    pub properties: Value,
}

/// The no-fly zones, then the threats, of `mission`, in document order.
pub fn mission_areas(mission: &Mission) -> Vec<Area> {
    let zones = mission.no_fly_zones.iter().enumerate().filter_map(|(i, z)| zone_area(i, z));
    let threats = Threat::all(&mission.threats).into_iter().map(|t| Area {
        properties: json!({"kind": "threat", "id": t.id, "radius_m": t.radius, "weight": t.weight,
            "mountain": t.peak.is_some()}),
        rings: vec![closed(circle(t.center, t.radius), true)],
        id: t.id,
    });
    zones.chain(threats).collect()
}

fn zone_area(i: usize, z: &NoFlyZone) -> Option<Area> {
    let id = z.id.clone().unwrap_or_else(|| format!("Z{}", i + 1));
    let (shape, rings) = match (&z.center, z.radius_m, z.area_polygon()) {
        (Some(c), Some(r), _) => ("circle", vec![closed(circle(c.point(), r), true)]),
        (_, _, Some(p)) => {
            let rings = p.rings().iter().enumerate().map(|(k, r)| closed(r.clone(), k == 0)).collect();
            ("polygon", rings)
        }
        _ => return None,
    };
    let properties = json!({"kind": "no_fly_zone", "id": id, "shape": shape, "radius_m": z.radius_m,
        "floor_m": z.floor_m, "ceiling_m": z.ceiling_m});
    Some(Area { id, rings, properties })
}

fn circle(c: Point2, r: f64) -> Vec<Point2> {
    (0..CIRCLE_VERTICES)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / CIRCLE_VERTICES as f64;
            c + Point2::new(r * a.cos(), r * a.sin())
        })
        .collect()
}

/// `ring` oriented (counter-clockwise when `outer`, else clockwise) and closed.
fn closed(mut ring: Vec<Point2>, outer: bool) -> Vec<Point2> {
    if (signed_area2(&ring) > 0.0) != outer {
        ring.reverse();
    }
    ring.push(ring[0]);
    ring
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A clockwise polygon with a counter-clockwise hole comes out the other way
    /// round, closed; a circle as its 64-gon on the circle.
    #[test]
    fn rings_are_closed_outer_counter_clockwise_and_holes_clockwise() {
        let mission: Mission = serde_json::from_value(json!({
            "target": {"x": 0, "y": 0}, "uavs": [{"id": "a", "start": {"x": 1, "y": 1}}],
            "threats": [{"id": "R", "center": {"x": 50, "y": 50}, "radius_m": 20}],
            "no_fly_zones": [
                {"center": {"x": 10, "y": 20}, "radius_m": 5, "ceiling_m": 300},
                {"id": "P", "polygon": [{"x": 0, "y": 0}, {"x": 0, "y": 10}, {"x": 10, "y": 10}, {"x": 10, "y": 0}],
                 "holes": [[{"x": 2, "y": 2}, {"x": 4, "y": 2}, {"x": 4, "y": 4}]]}
            ]
        }))
        .unwrap();
        let areas = mission_areas(&mission);
        let ids: Vec<&str> = areas.iter().map(|a| a.id.as_str()).collect();
        assert_eq!(ids, ["Z1", "P", "R"]);
        for a in &areas {
            for (k, r) in a.rings.iter().enumerate() {
                assert_eq!(r.first(), r.last(), "{} ring {k} closed", a.id);
                assert_eq!(signed_area2(&r[..r.len() - 1]) > 0.0, k == 0, "{} ring {k} oriented", a.id);
            }
        }
        assert_eq!(areas[0].rings[0].len(), CIRCLE_VERTICES + 1);
        assert!(areas[0].rings[0].iter().all(|p| ((p - Point2::new(10.0, 20.0)).norm() - 5.0).abs() < 1e-9));
        assert_eq!(areas[0].properties["ceiling_m"], 300.0);
        assert_eq!(
            areas[1].rings[0][..4],
            [Point2::new(10.0, 0.0), Point2::new(10.0, 10.0), Point2::new(0.0, 10.0), Point2::new(0.0, 0.0)]
        );
        assert_eq!((areas[1].rings.len(), areas[1].properties["shape"].as_str()), (2, Some("polygon")));
        assert_eq!(
            areas[2].properties,
            json!({"kind": "threat", "id": "R", "radius_m": 20.0, "weight": 1.0, "mountain": false})
        );
    }
}
