//! Terrain CRSs over HTTP: read from a GeoTIFF, given as `?crs=` for an ESRI
//! ASCII grid, shown by the terrain, and the 422s of a wrong, unknown or
//! doubled position. On the router without a socket (`TestApp`, `oneshot`).

use crate::support;

use axum::body::Body;
use axum::http::{Request, StatusCode};
use serde_json::Value;
use support::{TestApp, root};

async fn upload(s: &TestApp, dem: &str, query: &str) -> (StatusCode, Value) {
    let bytes = std::fs::read(root().join("tests/fixtures/dem").join(dem)).unwrap();
    s.call(Request::post(format!("/v1/terrains{query}")).body(Body::from(bytes)).unwrap()).await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn uploads_show_their_crs_and_exact_position() {
    let s = TestApp::start(|_| {}).await;
    let (st, tif) = upload(&s, "ridge-utm.tif", "").await;
    assert_eq!(st, StatusCode::CREATED, "{tif}");
    let (st, asc) = upload(&s, "ridge-utm.asc", "?crs=EPSG:32616").await;
    assert_eq!(st, StatusCode::CREATED, "{asc}");
    for t in [&tif, &asc] {
        assert_eq!(t["crs"], "EPSG:32616", "{t}");
        assert_eq!(t["position"]["accuracy"], "exact", "{t}");
        assert_eq!(t["position"]["max_position_error_m"], 0.0, "{t}");
        assert!(t["position"]["planning_frame"].as_str().unwrap().contains("+proj=utm +zone=16"), "{t}");
        // UTM's scale factor 0.9996 on the central meridian: up to 400 ppm
        let ppm = t["position"]["frame_scale_error_ppm"].as_f64().unwrap();
        assert!(ppm > 100.0 && ppm < 400.0, "{ppm}");
        assert_eq!(t["geodetic_anchor"]["source"], "crs");
    }
    // The stored CRS survives a reload: GET shows the same.
    let (st, again) = s.get(&format!("/v1/terrains/{}", asc["id"].as_str().unwrap())).await;
    assert_eq!((st, &again["crs"], &again["position"]), (StatusCode::OK, &asc["crs"], &asc["position"]));

    // `+` unescaped in a query is a space: both spellings name the compound CRS
    let (st, ft) = upload(&s, "ridge-ncspcs-ftus.tif", "?crs=EPSG:2264%2B6360").await;
    assert_eq!(st, StatusCode::CREATED, "{ft}");
    assert_eq!((ft["crs"].as_str(), ft["vertical_crs"].as_str()), (Some("EPSG:2264"), Some("EPSG:6360")));
    assert_eq!(ft["height_unit_in_file"], "us_survey_foot");
    let cell = ft["cell_size_m"]["x"].as_f64().unwrap();
    assert!((cell - 300.0 * 1200.0 / 3937.0).abs() < 1e-9, "cells of 300 ftUS in metres: {cell}");
    let (st, body) = upload(&s, "ridge-ncspcs-ftus.tif", "?crs=EPSG:2264+5703").await;
    assert_eq!((st, body["code"].as_str()), (StatusCode::UNPROCESSABLE_ENTITY, Some("invalid_terrain")), "{body}");

    let (st, plain) = upload(&s, "ridge-utm.asc", "").await;
    assert_eq!((st, &plain["crs"], &plain["position"]), (StatusCode::CREATED, &Value::Null, &Value::Null));
    let (st, placed) = upload(&s, "ridge-utm.asc", "?lat=36.68038&lon=-88.11921").await;
    assert_eq!(st, StatusCode::CREATED, "{placed}");
    assert_eq!(placed["position"]["accuracy"], "approximate");
    let bound = placed["position"]["max_position_error_m"].as_f64().unwrap();
    assert!(bound > 0.0 && bound < 0.1, "the transverse Mercator's own bound over 6.6 x 4.6 km: {bound}");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_wrong_unknown_or_doubled_crs_is_422() {
    let s = TestApp::start(|_| {}).await;
    let (st, body) = upload(&s, "ridge-utm.tif", "?crs=EPSG:32617").await;
    assert_eq!((st, body["code"].as_str()), (StatusCode::UNPROCESSABLE_ENTITY, Some("invalid_terrain")), "{body}");
    let detail = body["detail"].as_str().unwrap();
    assert!(detail.contains("EPSG:32617") && detail.contains("EPSG:32616"), "{detail}");

    let (st, body) = upload(&s, "ridge-utm.asc", "?crs=EPSG:9999").await;
    assert_eq!((st, body["code"].as_str()), (StatusCode::UNPROCESSABLE_ENTITY, Some("unsupported_crs")), "{body}");
    assert!(body["detail"].as_str().unwrap().contains("EPSG:9999"), "{body}");
    let (st, body) = upload(&s, "ridge-utm.asc", "?crs=EPSG:32616+1234").await;
    assert_eq!((st, body["code"].as_str()), (StatusCode::UNPROCESSABLE_ENTITY, Some("unsupported_crs")), "{body}");
    assert!(body["detail"].as_str().unwrap().contains("EPSG:1234"), "{body}");

    let (st, body) = upload(&s, "ridge-utm.asc", "?crs=UTM16").await;
    assert_eq!(
        (st, body["code"].as_str(), body["field"].as_str()),
        (StatusCode::UNPROCESSABLE_ENTITY, Some("invalid_field"), Some("crs"))
    );
    let (st, body) = upload(&s, "ridge-utm.asc", "?crs=EPSG:32616&lat=36.68&lon=-88.12").await;
    assert_eq!((st, body["code"].as_str()), (StatusCode::UNPROCESSABLE_ENTITY, Some("invalid_field")), "{body}");
    assert_eq!(body["field"], "crs");
    let (st, body) = upload(&s, "ridge-utm.tif", "?lat=36.68&lon=-88.12").await;
    assert_eq!((st, body["code"].as_str()), (StatusCode::UNPROCESSABLE_ENTITY, Some("invalid_terrain")), "{body}");
    assert!(body["detail"].as_str().unwrap().contains("EPSG:32616"), "{body}");
    s.stop().await;
}
