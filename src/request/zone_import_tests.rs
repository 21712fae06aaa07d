//! GeoJSON zones: polygons and multipolygons with holes, metres and feet, the
//! refusals by field.

use serde_json::json;

use super::*;

fn collection(features: Value) -> Value {
    json!({"type": "FeatureCollection", "features": features})
}

fn square(lon: f64, lat: f64, d: f64) -> Value {
    json!([[lon, lat], [lon + d, lat], [lon + d, lat + d], [lon, lat + d], [lon, lat]])
}

#[test]
fn a_polygon_feature_is_one_zone_with_its_band() {
    let doc = collection(json!([{
        "type": "Feature", "id": "ctr",
        "geometry": {"type": "Polygon", "coordinates": [square(8.0, 47.0, 0.1)]},
        "properties": {"floor_m": 300, "ceiling_m": 1200.5, "name": "Town CTR"}
    }]));
    let zones = zones_from_geojson(&doc).unwrap();
    assert_eq!(
        zones,
        json!([{"id": "ctr", "floor_m": 300.0, "ceiling_m": 1200.5, "polygon": [
            {"lat": 47.0, "lon": 8.0}, {"lat": 47.0, "lon": 8.1}, {"lat": 47.1, "lon": 8.1}, {"lat": 47.1, "lon": 8.0}
        ]}])
    );
}

/// A MultiPolygon of two polygons, the first with a hole, limits in feet AMSL
/// (ED-269 style): two zones `area-1`, `area-2`, the hole kept, 1000 ft = 304.8 m.
#[test]
fn a_multipolygon_with_a_hole_in_feet_is_a_zone_per_polygon() {
    let doc = collection(json!([{
        "type": "Feature", "properties": {"id": "area", "lowerLimit": 1000, "upperLimit": 5000, "uomDimensions": "FT",
            "lowerVerticalReference": "AMSL", "upperVerticalReference": "AMSL"},
        "geometry": {"type": "MultiPolygon", "coordinates": [
            [square(8.0, 47.0, 0.1), square(8.02, 47.02, 0.02)],
            [square(9.0, 46.0, 0.05)]
        ]}
    }, {
        "type": "Feature", "id": 7, "geometry": {"type": "Polygon", "coordinates": [square(7.0, 45.0, 0.01)]}, "properties": null
    }]));
    let zones = zones_from_geojson(&doc).unwrap();
    let zones = zones.as_array().unwrap();
    assert_eq!(zones.len(), 3);
    assert_eq!(
        (zones[0]["id"].as_str(), zones[1]["id"].as_str(), zones[2]["id"].as_str()),
        (Some("area-1"), Some("area-2"), Some("7"))
    );
    assert_eq!(zones[0]["holes"].as_array().unwrap().len(), 1);
    assert_eq!(zones[0]["holes"][0][0], json!({"lat": 47.02, "lon": 8.02}));
    assert!(zones[1].get("holes").is_none() && zones[2].get("floor_m").is_none());
    for z in &zones[..2] {
        assert!((z["floor_m"].as_f64().unwrap() - 304.8).abs() < 1e-9);
        assert!((z["ceiling_m"].as_f64().unwrap() - 1524.0).abs() < 1e-9);
    }
}

#[test]
fn what_is_not_supported_is_refused_naming_the_field() {
    let feature = |geometry: Value, properties: Value| {
        collection(json!([{"type": "Feature", "geometry": geometry, "properties": properties}]))
    };
    let polygon = json!({"type": "Polygon", "coordinates": [square(8.0, 47.0, 0.1)]});
    let open_ring = json!({"type": "Polygon", "coordinates": [[[8.0, 47.0], [8.1, 47.0], [8.1, 47.1], [8.0, 47.1]]]});
    let short_ring = json!({"type": "Polygon", "coordinates": [[[8.0, 47.0], [8.1, 47.0], [8.0, 47.0]]]});
    let bad_position = json!({"type": "Polygon", "coordinates": [[[8.0, 47.0], [8.1], [8.1, 47.1], [8.0, 47.0]]]});
    let agl = json!({"lowerLimit": 0, "upperLimit": 120, "uomDimensions": "M", "lowerVerticalReference": "AGL", "upperVerticalReference": "AMSL"});
    let cases = [
        (json!({"type": "Feature"}), "no_fly_zones.type"),
        (json!({"type": "FeatureCollection"}), "no_fly_zones.features"),
        (collection(json!([{"type": "Point"}])), "no_fly_zones.features[0].type"),
        (
            feature(json!({"type": "Point", "coordinates": [8.0, 47.0]}), json!({})),
            "no_fly_zones.features[0].geometry.type",
        ),
        (feature(json!({"coordinates": []}), json!({})), "no_fly_zones.features[0].geometry.type"),
        (feature(open_ring, json!({})), "no_fly_zones.features[0].geometry.coordinates[0]"),
        (feature(short_ring, json!({})), "no_fly_zones.features[0].geometry.coordinates[0]"),
        (feature(bad_position, json!({})), "no_fly_zones.features[0].geometry.coordinates[0][1]"),
        (
            feature(json!({"type": "MultiPolygon", "coordinates": {}}), json!({})),
            "no_fly_zones.features[0].geometry.coordinates",
        ),
        (feature(polygon.clone(), agl), "no_fly_zones.features[0].properties.lowerVerticalReference"),
        (
            feature(polygon.clone(), json!({"upperLimit": 120, "uomDimensions": "M"})),
            "no_fly_zones.features[0].properties.upperVerticalReference",
        ),
        (
            feature(polygon.clone(), json!({"upperLimit": 120, "uomDimensions": "KM"})),
            "no_fly_zones.features[0].properties.uomDimensions",
        ),
        (
            feature(polygon.clone(), json!({"upperLimit": 120, "ceiling_m": 3, "uomDimensions": "M"})),
            "no_fly_zones.features[0].properties",
        ),
        (feature(polygon, json!({"floor_m": "low"})), "no_fly_zones.features[0].properties.floor_m"),
    ];
    for (doc, field) in cases {
        let e = zones_from_geojson(&doc).unwrap_err();
        assert_eq!(e.field.as_deref(), Some(field), "{e}");
    }
}
