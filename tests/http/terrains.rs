//! Terrains over HTTP: every fixture format uploaded, listed, fetched and deleted, and
//! the client errors of bad uploads, which leave no file behind (on the router
//! without a socket: `TestApp`, `oneshot`).

use crate::support;

use axum::body::Body;
use axum::http::{Request, header};
use reqwest::StatusCode;
use serde_json::{Value, json};
use support::{TestApp, TestServer, problem, root};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn uploads_every_fixture_format_and_deletes() {
    let s = TestServer::start(|_| {}).await;
    let manifest: Value =
        serde_json::from_slice(&std::fs::read(root().join("tests/fixtures/dem/manifest.json")).unwrap()).unwrap();
    let mut formats = std::collections::BTreeSet::new();
    for set in manifest["sets"].as_array().unwrap() {
        for (gdal, file) in set["files"].as_object().unwrap() {
            let bytes = std::fs::read(root().join("tests/fixtures/dem").join(file.as_str().unwrap())).unwrap();
            let r = s
                .client
                .post(s.url(&format!("/v1/terrains?name={gdal}")))
                .header("content-type", "application/octet-stream")
                .body(bytes.clone())
                .send()
                .await
                .unwrap();
            assert_eq!(r.status(), StatusCode::CREATED, "{file}");
            let location = r.headers()["location"].to_str().unwrap().to_string();
            let t: Value = r.json().await.unwrap();
            assert_eq!(location, format!("/v1/terrains/{}", t["id"].as_str().unwrap()));
            assert_eq!(t["name"], gdal.as_str());
            assert_eq!(t["sha256"], hex_sha256(&bytes));
            let (zmin, zmax) = (t["z_min"].as_f64().unwrap(), t["z_max"].as_f64().unwrap());
            let (want_min, want_max) = (set["z_min"].as_f64().unwrap(), set["z_max"].as_f64().unwrap());
            if set["crs"] == "EPSG:4326" {
                // resampled onto its transverse Mercator: bilinear stays within the file's heights
                assert!(zmin >= want_min - 1e-3 && zmax <= want_max + 1e-3, "{file}: {t}");
            } else {
                assert_eq!((&t["cols"], &t["rows"]), (&set["cols"], &set["rows"]), "{file}");
                assert!((zmin - want_min).abs() < 1e-3, "{file}: {t}");
                assert!((zmax - want_max).abs() < 1e-3, "{file}: {t}");
            }
            formats.insert(t["format"].as_str().unwrap().to_string());
            let (code, got) = s.get(&location).await;
            assert_eq!(code, StatusCode::OK);
            assert_eq!(got, t);
        }
    }
    let want: std::collections::BTreeSet<String> =
        ["esri_ascii", "surfer_dsaa", "surfer_dsbb", "surfer_dsrb", "geotiff"].iter().map(|s| s.to_string()).collect();
    assert_eq!(formats, want);
    let (_, list) = s.get("/v1/terrains").await;
    let ids: Vec<&str> = list["terrains"].as_array().unwrap().iter().map(|t| t["id"].as_str().unwrap()).collect();
    assert!(ids.contains(&"demo"));
    assert_eq!(ids.len(), 8, "7 fixtures + demo");
    let victim = ids.iter().find(|i| **i != "demo").unwrap().to_string();
    let r = s.client.delete(s.url(&format!("/v1/terrains/{victim}"))).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::NO_CONTENT);
    let (code, body) = s.get(&format!("/v1/terrains/{victim}")).await;
    assert_eq!(code, StatusCode::NOT_FOUND);
    problem(&body, 404, "not_found");
    assert!(std::fs::read_dir(s.dir.join("terrains")).unwrap().count() == 7, "the file went with the row");
    s.stop().await;
}

fn hex_sha256(bytes: &[u8]) -> String {
    use sha2::Digest;
    hex::encode(sha2::Sha256::digest(bytes))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_uploads_are_client_errors_and_leave_nothing() {
    let s = TestApp::start(|a| {
        a.limits.max_upload_bytes = 10_000;
        a.limits.max_terrain_cells = 1000;
    })
    .await;
    // Bytes without a content type, with their length, as a client sends a file.
    let post = |body: Vec<u8>| {
        let req = Request::post("/v1/terrains").header(header::CONTENT_LENGTH, body.len());
        s.call(req.body(Body::from(body)).unwrap())
    };
    let (status, body) = post(b"hello world".to_vec()).await;
    assert_eq!(status, StatusCode::UNSUPPORTED_MEDIA_TYPE);
    problem(&body, 415, "unsupported_terrain_format");
    let (status, body) = post(vec![b' '; 20_000]).await;
    assert_eq!(status, StatusCode::PAYLOAD_TOO_LARGE);
    problem(&body, 413, "payload_too_large");
    assert_eq!(body["limit"], "max_upload_bytes");
    let (status, body) = post(b"ncols 10\nnrows 10\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n".to_vec()).await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY);
    problem(&body, 422, "invalid_terrain");
    let big = json!({"synthetic": {"cols": 100, "rows": 100, "cell_m": 1.0, "base": {"kind": "flat", "height_m": 0}}});
    let (code, body) = s.post_json("/v1/terrains", &big).await;
    assert_eq!(code, StatusCode::UNPROCESSABLE_ENTITY);
    problem(&body, 422, "limit_exceeded");
    assert_eq!(body["limit"], "max_terrain_cells");
    let unknown = json!({"synthetic": {"cols": 10, "rows": 10, "cell_m": 1.0, "base": {"kind": "flat", "height_m": 0}},
        "colour": "red"});
    let (code, body) = s.post_json("/v1/terrains", &unknown).await;
    assert_eq!(code, StatusCode::UNPROCESSABLE_ENTITY);
    assert_eq!(body["field"], "colour", "{body}");
    let (status, _) = s.post_raw("/v1/terrains", "multipart/form-data; boundary=x", "--x--").await;
    assert_eq!(status, StatusCode::UNSUPPORTED_MEDIA_TYPE);
    let left = std::fs::read_dir(s.dir.join("terrains")).unwrap().count();
    assert_eq!(left, 1, "only the demo terrain, no temporary files");
    s.stop().await;
}
