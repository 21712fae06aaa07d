//! Compression over HTTP (`tower-http`'s `CompressionLayer`): with
//! `Accept-Encoding: gzip` or `br` the viewer's scripts, the OpenAPI document, a
//! job, its GeoJSON, KML and layers and a problem come back in that coding and
//! decode to exactly the identity bytes; without it, identity. The event stream,
//! images and tiny bodies are never compressed, and the events still arrive one by
//! one while the job runs.

use crate::support;

use std::io::Read;
use std::time::Duration;

use futures_util::StreamExt;
use reqwest::StatusCode;
use reqwest::header::{ACCEPT_ENCODING, CONTENT_ENCODING, CONTENT_LENGTH, VARY};
use support::{TestServer, long_mission, quick_mission};

/// Status, `Content-Encoding` and the bytes as sent (not decoded: the client has no
/// decoder enabled).
async fn raw(s: &TestServer, path: &str, coding: Option<&str>) -> (StatusCode, Option<String>, Vec<u8>) {
    let mut req = s.client.get(s.url(path));
    if let Some(c) = coding {
        req = req.header(ACCEPT_ENCODING, c);
    }
    let r = req.send().await.unwrap();
    let coding = r.headers().get(CONTENT_ENCODING).map(|v| v.to_str().unwrap().to_string());
    if coding.is_some() {
        let vary = r.headers().get(VARY).map(|v| v.to_str().unwrap().to_lowercase()).unwrap_or_default();
        assert!(vary.contains("accept-encoding"), "{path}: Vary {vary:?}");
    }
    (r.status(), coding, r.bytes().await.unwrap().to_vec())
}

fn decode(coding: &str, bytes: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    match coding {
        "gzip" => flate2::read::GzDecoder::new(bytes).read_to_end(&mut out).unwrap(),
        "br" => brotli::Decompressor::new(bytes, 4096).read_to_end(&mut out).unwrap(),
        other => panic!("unexpected coding {other}"),
    };
    out
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bodies_come_back_compressed_when_asked_and_decode_to_the_identity_bytes() {
    let s = TestServer::start(|_| {}).await;
    let id = s.submit(&quick_mission("demo", 4)).await;
    assert_eq!(s.wait_done(&id).await["status"], "succeeded");
    for path in [
        "/viewer/plotly.min.js".to_string(),
        "/viewer/app.js".into(),
        "/".into(),
        "/openapi.json".into(),
        format!("/v1/jobs/{id}"),
        format!("/v1/jobs/{id}/tracks.geojson"),
        format!("/v1/jobs/{id}/tracks.kml"),
        format!("/v1/jobs/{id}/render.svg"),
        format!("/v1/jobs/{id}/layers/fused.asc"),
        format!("/v1/jobs/{id}/layers/fused.json"),
        "/v1/jobs/j_nope".into(),
    ] {
        let (status, coding, identity) = raw(&s, &path, None).await;
        assert!(status == StatusCode::OK || path.ends_with("j_nope"), "{path}: {status}");
        assert_eq!(coding, None, "{path}: identity when nothing is accepted");
        let (_, coding, _) = raw(&s, &path, Some("identity")).await;
        assert_eq!(coding, None, "{path}: identity when only identity is accepted");
        for want in ["gzip", "br"] {
            let (again, coding, sent) = raw(&s, &path, Some(want)).await;
            assert_eq!(again, status, "{path}");
            assert_eq!(coding.as_deref(), Some(want), "{path}");
            assert_eq!(decode(want, &sent), identity, "{path}: {want} decodes to the identity bytes");
            if identity.len() > 100_000 {
                assert!(sent.len() * 2 < identity.len(), "{path}: {want} {} of {} bytes", sent.len(), identity.len());
            }
        }
    }
    // Images and tiny bodies are sent as they are.
    for path in [format!("/v1/jobs/{id}/render.png"), "/livez".into()] {
        let (status, coding, _) = raw(&s, &path, Some("gzip, br")).await;
        assert_eq!((status, coding), (StatusCode::OK, None), "{path}");
    }
    // HEAD: no body, whatever the coding.
    for coding in ["identity", "gzip"] {
        let r = s.client.head(s.url("/viewer/plotly.min.js")).header(ACCEPT_ENCODING, coding).send().await.unwrap();
        assert_eq!(r.status(), StatusCode::OK);
        assert!(r.bytes().await.unwrap().is_empty());
    }
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_event_stream_is_not_compressed_and_streams_while_the_job_runs() {
    let s = TestServer::start(|_| {}).await;
    let id = s.submit(&long_mission(30, 300)).await;
    let r =
        s.client.get(s.url(&format!("/v1/jobs/{id}/events"))).header(ACCEPT_ENCODING, "gzip, br").send().await.unwrap();
    assert_eq!(r.status(), StatusCode::OK);
    assert!(r.headers()["content-type"].to_str().unwrap().starts_with("text/event-stream"));
    assert!(r.headers().get(CONTENT_ENCODING).is_none(), "{:?}", r.headers());
    assert!(r.headers().get(CONTENT_LENGTH).is_none());
    let mut stream = r.bytes_stream();
    let mut text = String::new();
    let first = tokio::time::timeout(Duration::from_secs(30), async {
        while !text.contains("\n\n") {
            text.push_str(&String::from_utf8_lossy(&stream.next().await.unwrap().unwrap()));
        }
    })
    .await;
    assert!(first.is_ok(), "an event arrives on its own");
    assert!(text.starts_with("event: ") || text.starts_with(':') || text.contains("\nevent: "), "plain text: {text}");
    let (_, job) = s.get(&format!("/v1/jobs/{id}")).await;
    assert!(["queued", "running"].contains(&job["status"].as_str().unwrap()), "read before the job ended: {job}");
    let (code, _) = s.post_json(&format!("/v1/jobs/{id}/cancel"), &serde_json::json!({})).await;
    assert!(code.is_success(), "{code}");
    s.stop().await;
}
