//! Hostile and slow clients against the real server: idle and half-sent requests
//! are closed, stalled bodies get 408, slow uploads cannot starve the probes, the
//! security headers, `/metrics` behind the key, and how 503s are logged.

use crate::support;

use std::time::Duration;

use reqwest::StatusCode;
use serde_json::{Value, json};
use support::{TestServer, quick_mission};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

/// Longest any test here waits for the server to close a connection (the
/// timeouts under test are a fraction of a second).
const CLOSE_BOUND: Duration = Duration::from_secs(10);

async fn connect(s: &TestServer) -> TcpStream {
    TcpStream::connect(s.base.trim_start_matches("http://")).await.unwrap()
}

/// Reads until the server closes the connection; `None` if it is still open
/// after [`CLOSE_BOUND`].
async fn read_until_closed(tcp: &mut TcpStream) -> Option<String> {
    let mut got = Vec::new();
    let read = tokio::time::timeout(CLOSE_BOUND, async {
        let mut buf = [0u8; 4096];
        loop {
            match tcp.read(&mut buf).await {
                Ok(0) | Err(_) => return,
                Ok(n) => got.extend_from_slice(&buf[..n]),
            }
        }
    });
    read.await.ok().map(|()| String::from_utf8_lossy(&got).into_owned())
}

/// The headers and part of the body of a terrain upload that then stalls.
async fn stalled_upload(s: &TestServer) -> TcpStream {
    let mut tcp = connect(s).await;
    let head = "POST /v1/terrains?name=slow HTTP/1.1\r\nHost: localhost\r\n\
        Content-Type: application/octet-stream\r\nContent-Length: 100000\r\n\r\nncols 10\n";
    tcp.write_all(head.as_bytes()).await.unwrap();
    tcp
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn silent_and_half_sent_requests_are_closed_after_the_header_timeout() {
    let s = TestServer::start(|a| a.timeouts.header_read_timeout = 0.5).await;
    let mut silent = connect(&s).await;
    let mut half = connect(&s).await;
    half.write_all(b"GET /livez HTTP/1.1\r\nHost: localhost\r\nX-Slow: ").await.unwrap();
    assert!(read_until_closed(&mut silent).await.is_some(), "a connection that sends nothing stays open");
    assert!(read_until_closed(&mut half).await.is_some(), "a connection that sends half a header stays open");
    // A whole request on a fresh connection is still answered.
    let mut whole = connect(&s).await;
    whole.write_all(b"GET /livez HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\n\r\n").await.unwrap();
    let answer = read_until_closed(&mut whole).await.expect("closed after the answer");
    assert!(answer.starts_with("HTTP/1.1 200"), "{answer}");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_idle_keep_alive_connection_is_closed_after_the_idle_timeout() {
    let s = TestServer::start(|a| {
        a.timeouts.header_read_timeout = 60.0;
        a.timeouts.idle_timeout = 0.5;
    })
    .await;
    let mut tcp = connect(&s).await;
    tcp.write_all(b"GET /livez HTTP/1.1\r\nHost: localhost\r\n\r\n").await.unwrap();
    let answer = read_until_closed(&mut tcp).await.expect("the idle connection stays open");
    assert!(answer.starts_with("HTTP/1.1 200"), "{answer}");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_stalled_upload_body_is_cut_with_408() {
    let s = TestServer::start(|a| a.timeouts.body_timeout = 0.5).await;
    let mut tcp = stalled_upload(&s).await;
    let answer = read_until_closed(&mut tcp).await.expect("the stalled upload stays open");
    assert!(answer.starts_with("HTTP/1.1 408"), "{answer}");
    let body: Value = serde_json::from_str(answer.split("\r\n\r\n").nth(1).unwrap_or("")).unwrap();
    assert_eq!(body["code"], "request_timeout", "{body}");
    assert_eq!(body["limit"], "body_timeout", "{body}");
    let (_, list) = s.get("/v1/terrains").await;
    assert_eq!(list["terrains"].as_array().unwrap().len(), 1, "only the demo terrain: {list}");
    s.stop().await;
}

/// Polls `path` until it answers `status` (bounded); returns the last answer.
async fn until_status(s: &TestServer, path: &str, status: StatusCode) -> (StatusCode, Value) {
    let mut last = (StatusCode::OK, Value::Null);
    for _ in 0..200 {
        last = s.get(path).await;
        if last.0 == status {
            break;
        }
        tokio::time::sleep(Duration::from_millis(25)).await;
    }
    last
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn slow_uploads_filling_the_inflight_limit_leave_the_probes_answering() {
    let s = TestServer::start(|a| {
        a.max_inflight = 2;
        a.max_concurrent_uploads = 2;
    })
    .await;
    let _slow = [stalled_upload(&s).await, stalled_upload(&s).await];
    // Before any poll: a poll served first would leave a stalled upload no place.
    support::until_all_taken(&s.state().inflight).await;
    let (code, body) = until_status(&s, "/v1/terrains", StatusCode::TOO_MANY_REQUESTS).await;
    assert_eq!(code, StatusCode::TOO_MANY_REQUESTS, "the uploads never filled the limit: {body}");
    assert_eq!(body["limit"], "max_inflight", "{body}");
    for probe in ["/livez", "/readyz", "/metrics"] {
        let r = s.client.get(s.url(probe)).send().await.unwrap();
        assert_eq!(r.status(), StatusCode::OK, "{probe}");
    }
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn uploads_have_their_own_concurrency_limit() {
    let s = TestServer::start(|a| a.max_concurrent_uploads = 2).await;
    let slow = [stalled_upload(&s).await, stalled_upload(&s).await];
    support::until_all_taken(&s.state().uploads).await;
    let mut answer = None;
    for _ in 0..200 {
        let r = s.client.post(s.url("/v1/terrains?name=third")).body("ncols 1\n").send().await.unwrap();
        if r.status() == StatusCode::TOO_MANY_REQUESTS {
            answer = Some(r);
            break;
        }
        tokio::time::sleep(Duration::from_millis(25)).await;
    }
    let r = answer.expect("a third upload was taken");
    assert!(r.headers().contains_key("retry-after"));
    let body: Value = r.json().await.unwrap();
    assert_eq!(body["code"], "too_many_requests", "{body}");
    assert_eq!(body["limit"], "max_concurrent_uploads", "{body}");
    assert_eq!(s.get("/v1/terrains").await.0, StatusCode::OK, "other requests still served");
    drop(slow);
    // The stalled uploads' places come back when their clients go.
    let spec = json!({"name": "after", "synthetic": {"cols": 20, "rows": 20, "cell_m": 30.0,
        "base": {"kind": "flat", "height_m": 100.0}}});
    let mut code = StatusCode::TOO_MANY_REQUESTS;
    for _ in 0..200 {
        code = s.post_json("/v1/terrains", &spec).await.0;
        if code != StatusCode::TOO_MANY_REQUESTS {
            break;
        }
        tokio::time::sleep(Duration::from_millis(25)).await;
    }
    assert_eq!(code, StatusCode::CREATED);
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn responses_say_nosniff_and_pages_carry_a_script_policy() {
    let s = TestServer::start(|_| {}).await;
    for path in ["/", "/viewer/app.js", "/docs", "/docs/init.js", "/openapi.json", "/v1/terrains", "/livez", "/nope"] {
        let r = s.client.get(s.url(path)).send().await.unwrap();
        assert_eq!(r.headers().get("x-content-type-options").map(|v| v.to_str().unwrap()), Some("nosniff"), "{path}");
    }
    for path in ["/", "/docs"] {
        let r = s.client.get(s.url(path)).send().await.unwrap();
        let csp = r.headers().get("content-security-policy").map(|v| v.to_str().unwrap().to_string());
        let csp = csp.unwrap_or_else(|| panic!("{path} has no content security policy"));
        let directive = |name: &str| csp.split(';').map(str::trim).find(|d| d.starts_with(name)).unwrap_or("");
        assert_eq!(directive("script-src"), "script-src 'self'", "{path}: {csp}");
        assert_eq!(directive("frame-ancestors"), "frame-ancestors 'none'", "{path}: {csp}");
        let html = r.text().await.unwrap();
        for script in html.split("<script").skip(1) {
            let tag = script.split('>').next().unwrap_or("");
            assert!(tag.contains("src="), "{path} has an inline script: <script{tag}>");
        }
    }
    let r = s.client.get(s.url("/docs/init.js")).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::OK);
    assert!(r.text().await.unwrap().contains("SwaggerUIBundle"));
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn metrics_need_the_key_when_keys_are_set() {
    let s = TestServer::start(|a| a.api_keys = vec!["s3cret".into()]).await;
    let r = s.client.get(s.url("/metrics")).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::UNAUTHORIZED);
    let body: Value = r.json().await.unwrap();
    assert_eq!(body["code"], "unauthorized");
    let r = s.client.get(s.url("/metrics")).bearer_auth("s3cret").send().await.unwrap();
    assert_eq!(r.status(), StatusCode::OK);
    assert!(r.text().await.unwrap().contains("uav_http_requests_total"));
    for probe in ["/livez", "/readyz"] {
        assert_eq!(s.get(probe).await.0, StatusCode::OK, "{probe} stays open");
    }
    s.stop().await;
}

#[test]
fn a_queue_full_503_is_logged_as_a_warning_not_an_error() {
    use std::process::{Command, Stdio};
    let dir = tempfile::tempdir().unwrap();
    let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    let base = format!("http://127.0.0.1:{port}");
    let child = Command::new(env!("CARGO_BIN_EXE_uav-planner"))
        .args(["serve", "--listen", &format!("127.0.0.1:{port}"), "--workers", "1", "--max-queued", "0"])
        .arg("--data-dir")
        .arg(dir.path())
        .env("RUST_LOG", "info")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let rt = tokio::runtime::Builder::new_current_thread().enable_all().build().unwrap();
    let status = rt.block_on(async {
        let client = reqwest::Client::new();
        for _ in 0..300 {
            if client.get(format!("{base}/readyz")).send().await.is_ok_and(|r| r.status() == StatusCode::OK) {
                break;
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
        let r = client.post(format!("{base}/v1/missions")).json(&quick_mission("demo", 1)).send().await.unwrap();
        r.status()
    });
    // SAFETY: signals the child this test started.
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    let out = child.wait_with_output().unwrap();
    let log = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert_eq!(status, StatusCode::SERVICE_UNAVAILABLE, "{log}");
    let lines: Vec<&str> = log.lines().filter(|l| l.contains("503")).collect();
    assert!(lines.iter().any(|l| l.contains("WARN")), "no warning about the 503:\n{log}");
    assert!(!log.lines().any(|l| l.contains("ERROR")), "an error was logged:\n{log}");
}
