//! OpenAPI schemas of the mission's airspace and weather: the no-fly zones (an
//! array, or a GeoJSON FeatureCollection) and the wind (uniform or by altitude).
#![allow(dead_code)]

use utoipa::ToSchema;

use super::PointDoc;

/// A no-fly zone: a circle (`center`, `radius_m`) or a polygon (`polygon`, optional
/// `holes`), between an optional `floor_m` and `ceiling_m` (AMSL). A circle blocks
/// the cells whose centres it covers; a polygon every cell it touches, and the
/// flown track is checked against the polygon itself. Either holds only where the
/// UAV would fly within its band widened by `constraints.clearance_m`. 422 for a
/// zone with both shapes or neither, and for a polygon that is not simple (naming
/// the vertex).
#[derive(ToSchema, serde::Deserialize)]
#[schema(as = NoFlyZone)]
pub struct NoFlyZoneDoc {
    /// Unique name (same pattern as a UAV's); default `Z1`, `Z2`, ... by position.
    #[schema(pattern = "^[A-Za-z0-9_-][A-Za-z0-9._-]{0,63}$")]
    id: Option<String>,
    /// Centre of a circle.
    center: Option<PointDoc>,
    /// Radius of a circle, metres, in [1, 1e6].
    #[schema(minimum = 1.0, maximum = 1000000.0)]
    radius_m: Option<f64>,
    /// A polygon's outer ring: at least 3 vertices, all `{x, y}` or all `{lat, lon}`,
    /// not closed (the last joins the first), either orientation, no
    /// self-intersection; at most 10 000 vertices with the holes.
    polygon: Option<Vec<PointDoc>>,
    /// Holes of a polygon (at most 100), rings as `polygon`'s, inside it, apart from
    /// it and from each other.
    #[schema(required = false)]
    holes: Vec<Vec<PointDoc>>,
    /// Lowest altitude the zone holds at, metres AMSL; the ground when omitted.
    #[schema(minimum = -100000.0, maximum = 100000.0)]
    floor_m: Option<f64>,
    /// Highest altitude the zone holds at, metres AMSL (above `floor_m`); no top
    /// when omitted.
    #[schema(minimum = -100000.0, maximum = 100000.0)]
    ceiling_m: Option<f64>,
}

/// `no_fly_zones`: an array of zones, or a GeoJSON FeatureCollection (RFC 7946) of
/// `Polygon` and `MultiPolygon` features in WGS 84 longitude and latitude, each
/// polygon one zone (docs/model.md, "No-fly zones from GeoJSON").
#[derive(ToSchema, serde::Deserialize)]
#[schema(as = NoFlyZones)]
#[serde(untagged)]
pub enum NoFlyZonesDoc {
    /// The zones, at most 100, ids unique.
    Zones(Vec<NoFlyZoneDoc>),
    /// A GeoJSON FeatureCollection.
    FeatureCollection(ZoneFeatureCollectionDoc),
}

/// A GeoJSON FeatureCollection of zones.
#[derive(ToSchema, serde::Deserialize)]
#[schema(as = ZoneFeatureCollection)]
pub struct ZoneFeatureCollectionDoc {
    /// `FeatureCollection`.
    #[schema(pattern = "^FeatureCollection$")]
    r#type: String,
    /// The features, each a `Polygon` or `MultiPolygon`.
    features: Vec<ZoneFeatureDoc>,
}

/// A GeoJSON feature: one zone per polygon.
#[derive(ToSchema, serde::Deserialize)]
#[schema(as = ZoneFeature)]
pub struct ZoneFeatureDoc {
    /// `Feature`.
    #[schema(pattern = "^Feature$")]
    r#type: String,
    /// The zone's id (a string or a number; a MultiPolygon's zones add `-1`, `-2`, ...).
    #[schema(value_type = Option<String>)]
    id: Option<serde_json::Value>,
    /// `{type: "Polygon" | "MultiPolygon", coordinates}`: linear rings of `[lon, lat]`
    /// positions (an altitude after them is ignored), closed, the outer ring first.
    #[schema(value_type = Object)]
    geometry: serde_json::Value,
    /// The band: `floor_m`/`ceiling_m` (metres AMSL), or ED-269 style
    /// `lowerLimit`/`upperLimit` with `uomDimensions` `M` or `FT` and
    /// `lowerVerticalReference`/`upperVerticalReference` `AMSL`; `id` when the feature
    /// has none; other properties are ignored.
    #[schema(value_type = Option<Object>)]
    properties: Option<serde_json::Value>,
}

/// One layer of a layered wind.
#[derive(ToSchema)]
#[schema(as = WindLayer)]
pub struct WindLayerDoc {
    /// Altitude, metres on the DEM's vertical datum (AMSL), in [-1e5, 1e5]; the
    /// layers in strictly increasing altitude.
    #[schema(minimum = -100000.0, maximum = 100000.0)]
    altitude_m: f64,
    /// Wind speed, m/s, in [0, 60].
    #[schema(minimum = 0.0, maximum = 60.0)]
    speed_mps: f64,
    /// Where the wind blows from, degrees clockwise from true north, [0, 360].
    #[schema(minimum = 0.0, maximum = 360.0)]
    from_deg: f64,
}

/// The wind: uniform (`speed_mps`, `from_deg`) or by altitude (`layers`, linear
/// in the wind vector between layers, constant beyond the ends; `speed_mps` then
/// 0). Every UAV flies one constant airspeed and its ground speed follows from the
/// wind; the strongest wind must be below every UAV's `speed_mps.min` (422
/// otherwise). Default: calm.
#[derive(ToSchema)]
#[schema(as = Wind)]
pub struct WindDoc {
    /// Wind speed, m/s, in [0, 60]; default 0.
    #[schema(required = false, minimum = 0.0, maximum = 60.0)]
    speed_mps: f64,
    /// Where the wind blows from, degrees clockwise from true north (turned to the
    /// terrain's grid north at its centre), [0, 360]; default 0.
    #[schema(required = false, minimum = 0.0, maximum = 360.0)]
    from_deg: f64,
    /// The wind by altitude, at most 100 layers.
    #[schema(required = false, max_items = 100)]
    layers: Vec<WindLayerDoc>,
}
