//! Browsers against a service without API keys, over the real socket: a page of
//! another site may not change state (CSRF: `Origin`, and the body types a page
//! may send anywhere) and a foreign `Host` is not answered (DNS rebinding), while
//! the service's own pages, scripts without `Origin` and the probes keep working.
//! With an API key the key alone judges.

use crate::support;

use reqwest::StatusCode;
use serde_json::Value;
use support::{TestServer, problem, quick_mission};

const EVIL: &str = "http://evil.example";

fn ridge_asc() -> Vec<u8> {
    std::fs::read(support::root().join("tests/fixtures/dem/ridge-utm.asc")).unwrap()
}

async fn answer(r: reqwest::RequestBuilder) -> (StatusCode, Value) {
    let r = r.send().await.unwrap();
    let status = r.status();
    (status, r.json().await.unwrap_or(Value::Null))
}

async fn terrain_count(s: &TestServer) -> usize {
    let (status, list) = s.get("/v1/terrains").await;
    assert_eq!(status, StatusCode::OK, "{list}");
    list["terrains"].as_array().unwrap().len()
}

/// `host:port` of the server with another name.
fn host_named(s: &TestServer, name: &str) -> String {
    let port = s.base.rsplit(':').next().unwrap();
    format!("{name}:{port}")
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn without_a_key_a_cross_origin_upload_is_refused_and_stores_nothing() {
    let s = TestServer::start(|_| {}).await;
    let before = terrain_count(&s).await;
    let post = || s.client.post(s.url("/v1/terrains?name=csrf"));
    // What a page of another site can send without asking: text/plain, no preflight.
    let (status, body) =
        answer(post().header("origin", EVIL).header("content-type", "text/plain").body(ridge_asc())).await;
    assert_eq!(status, StatusCode::FORBIDDEN, "{body}");
    problem(&body, 403, "forbidden_origin");
    // The same from another site as octet-stream (after a preflight it would not get).
    let (status, body) =
        answer(post().header("origin", EVIL).header("content-type", "application/octet-stream").body(ridge_asc()))
            .await;
    problem(&body, 403, "forbidden_origin");
    assert_eq!(status, StatusCode::FORBIDDEN);
    // A sandboxed page sends Origin: null.
    let (status, _) = answer(post().header("origin", "null").body(ridge_asc())).await;
    assert_eq!(status, StatusCode::FORBIDDEN);
    // A form or text body is refused even without Origin (an old browser's form), naming what is accepted.
    for simple in ["text/plain;charset=UTF-8", "application/x-www-form-urlencoded", "multipart/form-data; boundary=b"] {
        let (status, body) = answer(post().header("content-type", simple).body(ridge_asc())).await;
        assert_eq!(status, StatusCode::UNSUPPORTED_MEDIA_TYPE, "{simple}: {body}");
        problem(&body, 415, "unsupported_media_type");
        let detail = body["detail"].as_str().unwrap();
        assert!(detail.contains("application/json") && detail.contains("application/octet-stream"), "{detail}");
    }
    let job = quick_mission("demo", 1).to_string();
    let (status, _) = answer(
        s.client
            .post(s.url("/v1/missions"))
            .header("origin", EVIL)
            .header("content-type", "application/json")
            .body(job),
    )
    .await;
    assert_eq!(status, StatusCode::FORBIDDEN);
    let (status, _) = answer(s.client.delete(s.url("/v1/terrains/demo")).header("origin", EVIL)).await;
    assert_eq!(status, StatusCode::FORBIDDEN);
    assert_eq!(terrain_count(&s).await, before, "nothing was stored or deleted");
    let (_, jobs) = s.get("/v1/jobs").await;
    assert_eq!(jobs["jobs"].as_array().unwrap().len(), 0, "no job: {jobs}");
    // Reads from another origin are the browser's to withhold (no CORS): answered.
    let (status, _) = answer(s.client.get(s.url("/v1/terrains")).header("origin", EVIL)).await;
    assert_eq!(status, StatusCode::OK);
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_services_own_pages_and_scripts_without_origin_may_change_state() {
    let s = TestServer::start(|_| {}).await;
    let own = s.base.clone();
    // What the viewer sends: octet-stream uploads and JSON missions from its own origin.
    let (status, body) = answer(
        s.client
            .post(s.url("/v1/terrains?name=ridge"))
            .header("origin", &own)
            .header("content-type", "application/octet-stream")
            .body(ridge_asc()),
    )
    .await;
    assert_eq!(status, StatusCode::CREATED, "{body}");
    let mission = quick_mission(&s.small_terrain().await, 1).to_string();
    let (status, body) = answer(
        s.client
            .post(s.url("/v1/missions"))
            .header("origin", &own)
            .header("content-type", "application/json")
            .body(mission),
    )
    .await;
    assert_eq!(status, StatusCode::ACCEPTED, "{body}");
    let id = body["id"].as_str().unwrap();
    let (status, body) = answer(s.client.post(s.url(&format!("/v1/jobs/{id}/cancel"))).header("origin", &own)).await;
    assert!(status == StatusCode::ACCEPTED || status == StatusCode::CONFLICT, "{status} {body}");
    // A script (no Origin) uploading a file of its own type, or with no type at all.
    let (status, body) = answer(
        s.client
            .post(s.url("/v1/terrains"))
            .header("content-type", "image/tiff")
            .body(std::fs::read(support::root().join("tests/fixtures/dem/ridge-utm.tif")).unwrap()),
    )
    .await;
    assert_eq!(status, StatusCode::CREATED, "{body}");
    let (status, body) = answer(s.client.post(s.url("/v1/terrains")).body(ridge_asc())).await;
    assert_eq!(status, StatusCode::CREATED, "{body}");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_foreign_host_is_refused_and_the_probes_answer_any() {
    let s = TestServer::start(|_| {}).await;
    let evil_host = host_named(&s, "evil.example");
    let (status, body) = answer(s.client.get(s.url("/v1/terrains")).header("host", &evil_host)).await;
    assert_eq!(status, StatusCode::MISDIRECTED_REQUEST, "{body}");
    problem(&body, 421, "unknown_host");
    assert!(body["detail"].as_str().unwrap().contains("--allowed-hosts"), "{body}");
    let (status, _) = answer(s.client.get(s.url("/")).header("host", &evil_host)).await;
    assert_eq!(status, StatusCode::MISDIRECTED_REQUEST, "the viewer page too");
    for probe in ["/livez", "/readyz"] {
        let (status, _) = answer(s.client.get(s.url(probe)).header("host", &evil_host)).await;
        assert_eq!(status, StatusCode::OK, "{probe}");
    }
    let (status, _) = answer(s.client.get(s.url("/v1/terrains")).header("host", host_named(&s, "localhost"))).await;
    assert_eq!(status, StatusCode::OK, "localhost is served");
    s.stop().await;

    let s = TestServer::start(|a| a.allowed_hosts = vec!["planner.example".into()]).await;
    let (status, _) =
        answer(s.client.get(s.url("/v1/terrains")).header("host", host_named(&s, "planner.example"))).await;
    assert_eq!(status, StatusCode::OK, "an allowed host is served");
    let (status, _) = answer(s.client.get(s.url("/v1/terrains"))).await;
    assert_eq!(status, StatusCode::MISDIRECTED_REQUEST, "the list replaces the defaults");
    let addr: std::net::SocketAddr = s.base.trim_start_matches("http://").parse().unwrap();
    uav_planner::service::healthcheck(addr).expect("the container's health check still passes");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn with_an_api_key_the_key_alone_judges_a_cross_origin_request() {
    let s = TestServer::start(|a| a.api_keys = vec!["sekret".into()]).await;
    let cross = || {
        s.client
            .post(s.url("/v1/terrains?name=keyed"))
            .header("origin", EVIL)
            .header("host", host_named(&s, "evil.example"))
            .header("content-type", "text/plain")
            .body(ridge_asc())
    };
    let (status, body) = answer(cross()).await;
    assert_eq!(status, StatusCode::UNAUTHORIZED, "{body}");
    let (status, body) = answer(cross().bearer_auth("sekret")).await;
    assert_eq!(status, StatusCode::CREATED, "{body}");
    s.stop().await;
}
