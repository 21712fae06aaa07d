//! Feedback on long work over HTTP: the job event stream's `id:`s and `retry:`, a
//! reconnect with `Last-Event-ID`, and an upload whose client goes away mid-body.

use crate::support;

use std::time::{Duration, Instant};

use futures_util::StreamExt;
use reqwest::StatusCode;
use serde_json::{Value, json};
use support::{TestServer, long_mission};
use tokio::io::AsyncWriteExt;

/// One SSE block: its event, id, retry and data.
#[derive(Debug, Clone)]
struct Block {
    event: String,
    id: Option<u64>,
    retry: Option<u64>,
    data: Value,
}

fn blocks(text: &str) -> Vec<Block> {
    text.split("\n\n")
        .filter_map(|b| {
            let field = |name: &str| b.lines().find_map(|l| l.strip_prefix(name)).map(str::to_string);
            Some(Block {
                event: field("event: ")?,
                id: field("id: ").map(|v| v.parse().expect("a numeric id")),
                retry: field("retry: ").map(|v| v.parse().expect("a numeric retry")),
                data: serde_json::from_str(&field("data: ")?).unwrap(),
            })
        })
        .collect()
}

/// Opens the job's stream (with `Last-Event-ID` if given) and reads it until
/// `enough` holds of the blocks so far or it ends (60 s at most); the blocks read.
async fn read_events(s: &TestServer, job: &str, last: Option<&str>, enough: impl Fn(&[Block]) -> bool) -> Vec<Block> {
    let mut req = s.client.get(s.url(&format!("/v1/jobs/{job}/events")));
    if let Some(l) = last {
        req = req.header("last-event-id", l);
    }
    let r = req.send().await.unwrap();
    assert_eq!(r.status(), StatusCode::OK);
    let mut stream = r.bytes_stream();
    let mut text = String::new();
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(60) {
        match tokio::time::timeout(Duration::from_secs(5), stream.next()).await {
            Ok(Some(chunk)) => text.push_str(&String::from_utf8_lossy(&chunk.unwrap())),
            Ok(None) => break,
            Err(_) => {}
        }
        let complete = &text[..text.rfind("\n\n").map_or(0, |i| i + 2)];
        if enough(&blocks(complete)) {
            return blocks(complete);
        }
    }
    blocks(&text)
}

fn ids(blocks: &[Block]) -> Vec<u64> {
    blocks.iter().map(|b| b.id.unwrap_or_else(|| panic!("an event without an id: {b:?}"))).collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_event_has_a_growing_id_and_the_stream_one_retry() {
    let s = TestServer::start(|_| {}).await;
    let id = s.submit(&long_mission(20, 100)).await;
    let events = read_events(&s, &id, None, |_| false).await;
    assert!(events.len() >= 3, "{events:?}");
    assert!(events.iter().any(|b| b.event == "progress"), "{events:?}");
    let ids = ids(&events);
    assert!(ids.windows(2).all(|w| w[0] < w[1]), "ids grow: {ids:?}");
    let retries: Vec<(usize, u64)> = events.iter().enumerate().filter_map(|(i, b)| Some((i, b.retry?))).collect();
    assert_eq!(retries, vec![(0, 1000)], "one retry, on the first event");
    let last = events.last().unwrap();
    assert_eq!((last.event.as_str(), &last.data["status"]), ("status", &json!("succeeded")));
    // A finished job's stream is its final status with the same id, whatever the client had.
    for header in [None, Some(last.id.unwrap().to_string()), Some("garbage".to_string())] {
        let again = read_events(&s, &id, header.as_deref(), |_| false).await;
        assert_eq!(again.len(), 1, "{header:?}: {again:?}");
        assert_eq!((again[0].id, &again[0].data["status"]), (last.id, &json!("succeeded")), "{header:?}");
    }
    s.stop().await;
}

/// Documented in docs/api.md: a reconnect with `Last-Event-ID` starts with what
/// the client lacks (no second `running`), its ids above the one sent, and ends
/// with the final status; one without the header starts with the status.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_reconnect_with_last_event_id_sends_only_what_the_client_lacks() {
    let s = TestServer::start(|a| a.workers = Some(1)).await;
    let job = s.submit(&long_mission(100, 1000)).await;
    let has_progress = |b: &[Block]| b.iter().filter(|b| b.event == "progress").count() >= 2;
    let first = read_events(&s, &job, None, has_progress).await;
    assert!(has_progress(&first), "{first:?}");
    assert!(first.iter().any(|b| b.data["status"] == "running"), "{first:?}");
    let seen = *ids(&first).last().unwrap();
    // a fresh stream starts with the status (the state a client without an id lacks)
    let fresh = read_events(&s, &job, None, |b| !b.is_empty()).await;
    assert_eq!((fresh[0].event.as_str(), &fresh[0].data["status"]), ("status", &json!("running")), "{fresh:?}");
    // a reconnect gets progress past what it had, and no repeated running status
    let resumed = read_events(&s, &job, Some(&seen.to_string()), |b| !b.is_empty()).await;
    assert!(!resumed.is_empty());
    assert_eq!(resumed[0].event, "progress", "{resumed:?}");
    assert!(ids(&resumed)[0] > seen, "{seen} then {resumed:?}");
    let fraction = |b: &Block| b.data["fraction"].as_f64().unwrap();
    assert!(fraction(&resumed[0]) >= fraction(first.last().unwrap()) - 1e-6, "{first:?} then {resumed:?}");
    let (code, _) = s.post_json(&format!("/v1/jobs/{job}/cancel"), &json!({})).await;
    assert_eq!(code, StatusCode::ACCEPTED);
    let rest = read_events(&s, &job, Some(&seen.to_string()), |_| false).await;
    let ids = ids(&rest);
    assert!(ids[0] > seen && ids.windows(2).all(|w| w[0] < w[1]), "{seen} then {ids:?}");
    assert!(rest.iter().all(|b| b.data["status"] != "running"), "{rest:?}");
    assert_eq!(rest.last().unwrap().data["status"], "canceled", "{rest:?}");
    s.stop().await;
}

fn terrain_files(s: &TestServer) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(s.dir.join("terrains"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// A client that sends part of an upload's body and goes away leaves no terrain
/// and no file behind.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_upload_cut_mid_body_leaves_the_terrains_as_they_were() {
    let s = TestServer::start(|_| {}).await;
    let (_, before) = s.get("/v1/terrains").await;
    let files_before = terrain_files(&s);
    let addr = s.base.trim_start_matches("http://").to_string();
    let mut sock = tokio::net::TcpStream::connect(&addr).await.unwrap();
    let head = format!(
        "POST /v1/terrains?name=cut HTTP/1.1\r\nhost: {addr}\r\ncontent-type: application/octet-stream\r\n\
         content-length: 8000000\r\n\r\n"
    );
    sock.write_all(head.as_bytes()).await.unwrap();
    let mut body = b"ncols 1000\nnrows 1000\nxllcorner 0\nyllcorner 0\ncellsize 30\n".to_vec();
    body.extend(b"12.5 ".repeat(200_000));
    sock.write_all(&body).await.unwrap();
    sock.flush().await.unwrap();
    // the handler is receiving: its temporary file is there
    let t0 = Instant::now();
    while !terrain_files(&s).iter().any(|n| n.ends_with(".part")) {
        assert!(t0.elapsed() < Duration::from_secs(10), "no temporary file: {:?}", terrain_files(&s));
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    drop(sock);
    let t0 = Instant::now();
    while terrain_files(&s) != files_before {
        assert!(t0.elapsed() < Duration::from_secs(10), "{:?} left, was {files_before:?}", terrain_files(&s));
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let (code, after) = s.get("/v1/terrains").await;
    assert_eq!(code, StatusCode::OK);
    assert_eq!(after, before, "no terrain was added");
    // the server still takes a whole upload
    let asc = b"ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 30\n1 2\n3 4\n".to_vec();
    let r = s.client.post(s.url("/v1/terrains")).body(asc).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::CREATED);
    s.stop().await;
}
