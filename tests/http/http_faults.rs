//! The service while something is wrong, against the real server: trickling
//! uploads are cut by the body rate so a normal upload gets its slot back, and a
//! full disk (a small tmpfs) answers `507 insufficient_storage` with
//! `Retry-After`, turns `/readyz` to 503 until space is freed, and loses no
//! accepted job. (PostgreSQL outages are in the process suite's `faults`.)

use crate::support;

use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};

use reqwest::StatusCode;
use serde_json::Value;
use support::{TestServer, quick_mission};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

/// A small ESRI ASCII grid: 8 x 8 cells of 30 m.
fn small_grid() -> Vec<u8> {
    let mut text = String::from("ncols 8\nnrows 8\nxllcorner 0\nyllcorner 0\ncellsize 30\n");
    for row in 0..8 {
        let line: Vec<String> = (0..8).map(|col| format!("{}", 100 + row * 3 + col)).collect();
        text.push_str(&line.join(" "));
        text.push('\n');
    }
    text.into_bytes()
}

/// An upload that sends its headers, then one byte every `every` (never a gap
/// long enough for `--body-timeout`); returns what the server answered.
async fn trickle(base: String, every: Duration) -> String {
    let mut tcp = TcpStream::connect(base.trim_start_matches("http://")).await.unwrap();
    let head = "POST /v1/terrains?name=trickle HTTP/1.1\r\nHost: localhost\r\n\
        Content-Type: application/octet-stream\r\nContent-Length: 100000\r\n\r\n";
    tcp.write_all(head.as_bytes()).await.unwrap();
    let mut answer = Vec::new();
    let mut buf = [0u8; 4096];
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(30) {
        tokio::select! {
            read = tcp.read(&mut buf) => match read {
                Ok(0) | Err(_) => break,
                Ok(n) => answer.extend_from_slice(&buf[..n]),
            },
            () = tokio::time::sleep(every) => {
                if tcp.write_all(b"1").await.is_err() {
                    // The server closed its side: read what it answered.
                    let _ = tcp.read_to_end(&mut answer).await;
                    break;
                }
            }
        }
    }
    String::from_utf8_lossy(&answer).into_owned()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn four_trickling_uploads_are_cut_by_the_body_rate_and_a_normal_upload_gets_a_slot() {
    let s = TestServer::start(|a| {
        a.max_concurrent_uploads = 4;
        a.timeouts.body_timeout = 1.0;
        a.timeouts.min_body_rate = 1000.0;
    })
    .await;
    let t0 = Instant::now();
    let tricklers: Vec<_> = (0..4).map(|_| tokio::spawn(trickle(s.base.clone(), Duration::from_millis(200)))).collect();
    support::until_all_taken(&s.state().uploads).await;
    let r = s.client.post(s.url("/v1/terrains?name=normal")).body(small_grid()).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::TOO_MANY_REQUESTS, "the tricklers hold every upload slot");
    for t in tricklers {
        let answer = t.await.unwrap();
        assert!(answer.starts_with("HTTP/1.1 408"), "{answer}");
        let body: Value = serde_json::from_str(answer.split("\r\n\r\n").nth(1).unwrap_or("")).unwrap();
        assert_eq!((body["code"].as_str(), body["limit"].as_str()), (Some("request_timeout"), Some("min_body_rate")));
    }
    // Gaps of 0.2 s never reach the 1 s body timeout: the rate cut them, after
    // the 1 s grace plus one ms per byte sent.
    assert!(t0.elapsed() < Duration::from_secs(10), "cut after {:?}", t0.elapsed());
    let r = s.client.post(s.url("/v1/terrains?name=normal")).body(small_grid()).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::CREATED, "{}", r.text().await.unwrap());
    let (_, list) = s.get("/v1/terrains").await;
    let names: Vec<&str> = list["terrains"].as_array().unwrap().iter().filter_map(|t| t["name"].as_str()).collect();
    assert!(!names.contains(&"trickle"), "a cut upload leaves no terrain: {names:?}");
    s.stop().await;
}

/// A tmpfs mounted for the test, unmounted when dropped.
struct SmallDisk {
    dir: PathBuf,
    _parent: tempfile::TempDir,
}

impl SmallDisk {
    /// Mounts a tmpfs of `size` (e.g. `16m`); `Err` says why it cannot (not root,
    /// no `CAP_SYS_ADMIN` in the container).
    fn mount(size: &str) -> Result<SmallDisk, String> {
        let parent = tempfile::tempdir().map_err(|e| e.to_string())?;
        let dir = parent.path().join("disk");
        std::fs::create_dir(&dir).map_err(|e| e.to_string())?;
        let out = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(&dir)
            .output()
            .map_err(|e| format!("mount: {e}"))?;
        if !out.status.success() {
            return Err(format!("mount -t tmpfs: {}", String::from_utf8_lossy(&out.stderr).trim()));
        }
        Ok(SmallDisk { dir, _parent: parent })
    }

    /// Writes a file until the disk is full; returns its path.
    fn fill(&self) -> PathBuf {
        use std::io::Write;
        let path = self.dir.join("filler");
        let mut f = std::fs::File::create(&path).unwrap();
        let chunk = vec![0u8; 16 * 1024];
        while f.write_all(&chunk).is_ok() {}
        let mut byte = [0u8; 1];
        while f.write_all(&byte).is_ok() {
            byte[0] = byte[0].wrapping_add(1);
        }
        path
    }
}

impl Drop for SmallDisk {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg("-l").arg(&self.dir).status();
    }
}

/// Polls `/readyz` until it answers `status` (at most `within`).
async fn readyz_becomes(s: &TestServer, status: StatusCode, within: Duration) -> Value {
    let t0 = Instant::now();
    loop {
        let (code, body) = s.get("/readyz").await;
        if code == status {
            return body;
        }
        assert!(t0.elapsed() < within, "/readyz still {code} {body} after {within:?}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

/// Submits quick missions until one is refused; returns the accepted ids and the
/// refusal (status, `Retry-After`, body).
async fn submit_until_refused(s: &TestServer, terrain: &str) -> (Vec<String>, (StatusCode, Option<String>, Value)) {
    let mut accepted = Vec::new();
    for seed in 0..2000 {
        let r = s.client.post(s.url("/v1/missions")).json(&quick_mission(terrain, seed)).send().await.unwrap();
        let status = r.status();
        let retry = r.headers().get("retry-after").map(|v| v.to_str().unwrap().to_string());
        let body: Value = r.json().await.unwrap();
        if status != StatusCode::ACCEPTED {
            return (accepted, (status, retry, body));
        }
        accepted.push(body["id"].as_str().unwrap().to_string());
    }
    panic!("2000 submits on a full disk were all accepted");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_full_disk_answers_507_turns_readyz_503_and_loses_no_accepted_job() {
    let disk = match SmallDisk::mount("24m") {
        Ok(d) => d,
        Err(why) => return eprintln!("skipped: no tmpfs for the full-disk test ({why})"),
    };
    let s = TestServer::start_in(&disk.dir, |a| a.workers = Some(1)).await;
    let terrain = s.small_terrain().await;
    let first = s.submit(&quick_mission(&terrain, 1)).await;
    assert_eq!(s.wait_done(&first).await["status"], "succeeded");

    // A job running when the disk fills: its outcome waits for space, it is not lost.
    let running = s.submit(&support::long_mission(6, 150)).await;
    s.wait_for(&running, &["running"], Duration::from_secs(60)).await;
    let filler = disk.fill();
    let (accepted, (status, retry, body)) = submit_until_refused(&s, &terrain).await;
    eprintln!("{} submits accepted on the full disk before the first refusal", accepted.len());
    assert_eq!(status, StatusCode::INSUFFICIENT_STORAGE, "{body}");
    support::problem(&body, 507, "insufficient_storage");
    assert!(retry.is_some(), "507 comes with Retry-After");
    let ready = readyz_becomes(&s, StatusCode::SERVICE_UNAVAILABLE, Duration::from_secs(2)).await;
    assert_eq!(ready["status"], "insufficient_storage", "{ready}");
    let (code, _) = s.get("/v1/jobs?limit=5").await;
    assert_eq!(code, StatusCode::OK, "reads still answer on a full disk");

    // Long enough for the running job to end: it cannot store its outcome yet.
    tokio::time::sleep(Duration::from_secs(3)).await;
    let (_, job) = s.get(&format!("/v1/jobs/{running}")).await;
    eprintln!("the job running when the disk filled: {} at {}", job["status"], job["progress"]);
    std::fs::remove_file(filler).unwrap();
    readyz_becomes(&s, StatusCode::OK, Duration::from_secs(10)).await;
    for id in accepted.iter().chain([&running]) {
        let job = s.wait_for(id, &["succeeded", "failed", "canceled"], Duration::from_secs(120)).await;
        assert_eq!(job["status"], "succeeded", "accepted on a full disk, planned once space came back: {job}");
    }
    let after = s.submit(&quick_mission(&terrain, 9999)).await;
    assert_eq!(s.wait_done(&after).await["status"], "succeeded");
    s.stop().await;
    drop(disk);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_start_that_cannot_bind_its_port_requeues_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let s = TestServer::start_in(dir.path(), |a| a.workers = Some(1)).await;
    let id = s.submit(&support::long_mission(6, 150)).await;
    let running = s.wait_for(&id, &["running"], Duration::from_secs(60)).await;
    // The same data directory and replica id on the port the first one holds: a
    // start that recovered before binding would requeue the running job as its own.
    let mut args = support::test_args(dir.path());
    args.listen = s.base.trim_start_matches("http://").parse().unwrap();
    let err = uav_planner::service::start(args, None).await.err().expect("the port is taken");
    assert!(format!("{err:#}").contains("binding"), "{err:#}");
    let (_, job) = s.get(&format!("/v1/jobs/{id}")).await;
    assert_eq!((&job["status"], &job["attempts"]), (&running["status"], &running["attempts"]), "{job}");
    let done = s.wait_done(&id).await;
    assert_eq!((done["status"].as_str(), done["attempts"].as_u64()), (Some("succeeded"), Some(1)), "{done}");
    s.stop().await;
}
