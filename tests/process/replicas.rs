//! Several replicas (`uav-planner serve` processes) on one PostgreSQL database:
//! a replica killed with SIGKILL while it runs jobs, a stalled holder fenced off,
//! events and terrains across replicas. Each test creates and drops its own
//! database on the server of `UAV_TEST_DATABASE_URL`. They are `#[ignore]`d:
//! `cargo test --test process -- --ignored` runs them (and fails them without the URL).
//!
//! Completions are read from the replicas' JSON logs (they survive a SIGKILL): the
//! worker logs `job ended` with `status` `succeeded` once the store accepted the
//! finish, and `outcome dropped` when it refused one ([`cluster::completions`]).
//! Lease owners, attempts and claim times are read from the `jobs` table.

use crate::cluster;
use crate::support;

use std::collections::{HashMap, HashSet};
use std::time::Duration;

use cluster::{
    JobRow, LEASE_S, Replica, ScratchDb, completions, eventually, get, refused_finishes, required_database_url, submit,
};
use futures_util::StreamExt;
use reqwest::StatusCode;
use serde_json::{Value, json};
use support::TestServer;

const SUITE: &str = "replicas";

fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().unwrap()
}

/// The synthetic terrain the missions plan over (registered on every server compared).
fn terrain_spec() -> Value {
    json!({"name": "hills", "synthetic": {"cols": 40, "rows": 40, "cell_m": 30.0,
        "base": {"kind": "flat", "height_m": 100.0}}})
}

async fn register_terrain(client: &reqwest::Client, base: &str) -> String {
    let r = client.post(format!("{base}/v1/terrains")).json(&terrain_spec()).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::CREATED);
    r.json::<Value>().await.unwrap()["id"].as_str().unwrap().to_string()
}

/// A mission over the terrain; `iterations` and `runs` set how long it plans
/// (debug build: 400 x 20 about half a second, 1000 x 200 some seconds).
fn mission(terrain_id: &str, seed: u64, iterations: u64, runs: u64) -> Value {
    let mut m = support::quick_mission(terrain_id, seed);
    m["planner"]["population"] = json!(20);
    m["planner"]["iterations"] = json!(iterations);
    m["planner"]["runs"] = json!(runs);
    m
}

/// The stored result text of a job as `GET /v1/jobs/{id}` serves it (spliced in
/// verbatim as the view's last field).
async fn served_result(client: &reqwest::Client, base: &str, id: &str) -> String {
    let text = client.get(format!("{base}/v1/jobs/{id}")).send().await.unwrap().text().await.unwrap();
    let at = text.find(",\"result\":").unwrap_or_else(|| panic!("no result in {text}"));
    text[at + ",\"result\":".len()..text.len() - 1].to_string()
}

fn finished(r: &JobRow) -> bool {
    matches!(r.status.as_str(), "succeeded" | "failed" | "canceled")
}

fn running_on(rows: HashMap<String, JobRow>, owner: &str) -> HashMap<String, JobRow> {
    rows.into_iter().filter(|(_, r)| r.status == "running" && r.lease_owner.as_deref() == Some(owner)).collect()
}

/// The results of `missions` on a single node (the in-process server on SQLite).
async fn single_node_results(missions: &[Value]) -> Vec<String> {
    let s = TestServer::start(|_| {}).await;
    let terrain = register_terrain(&s.client, &s.base).await;
    let mut ids = Vec::new();
    for m in missions {
        let mut m = m.clone();
        m["terrain_id"] = json!(terrain);
        ids.push(s.submit(&m).await);
    }
    let mut results = Vec::new();
    for id in &ids {
        assert_eq!(s.wait_done(id).await["status"], "succeeded");
        results.push(served_result(&s.client, &s.base, id).await);
    }
    s.stop().await;
    results
}

#[test]
#[ignore = "needs UAV_TEST_DATABASE_URL (a PostgreSQL server; .ci/run sets it)"]
fn two_replicas_one_killed_every_job_succeeds_once_as_on_a_single_node() {
    let admin = required_database_url(SUITE);
    let _one = cluster::one_cluster_at_a_time();
    let db = ScratchDb::create(&admin);
    runtime().block_on(async {
        let mut a = Replica::start("A", &db.url, 2).await;
        let b = Replica::start("B", &db.url, 2).await;
        let client = reqwest::Client::new();
        let terrain = register_terrain(&client, &a.base).await;
        let missions: Vec<Value> = (0..60).map(|i| mission(&terrain, 1000 + i, 400, 20)).collect();
        let mut ids = Vec::new();
        for (i, m) in missions.iter().enumerate() {
            ids.push(submit(&client, if i % 2 == 0 { &a.base } else { &b.base }, m).await);
        }
        // Kill A while it holds leases, once some jobs are done (on either replica).
        eventually("A running jobs after some are done", Duration::from_secs(300), async || {
            let rows = db.jobs();
            let done = rows.values().filter(|r| r.status == "succeeded").count();
            (done >= 6 && !running_on(rows, "A").is_empty()).then_some(())
        })
        .await;
        a.signal(libc::SIGKILL);
        a.wait_exit(Duration::from_secs(10)).await;
        let held_at_kill = running_on(db.jobs(), "A");
        assert!(!held_at_kill.is_empty(), "A held no lease when it died: nothing to take over");
        let done_at_kill = db.jobs().values().filter(|r| r.status == "succeeded").count();
        eprintln!("A killed holding {} jobs, {done_at_kill} of {} done", held_at_kill.len(), ids.len());

        let rows = eventually("every job ends", Duration::from_secs(600), async || {
            let rows = db.jobs();
            (rows.len() == ids.len() && rows.values().all(finished)).then_some(rows)
        })
        .await;
        for id in &ids {
            assert_eq!(rows[id].status, "succeeded", "job {id} lost: {:?}", rows[id]);
        }
        // Taken over by the survivor, after A's lease expired (both on the database's clock).
        for (id, at_kill) in &held_at_kill {
            let row = &rows[id];
            assert_eq!(row.attempts, at_kill.attempts + 1, "job {id} taken over once: {row:?}");
            let (restart, expiry) = (row.started_at.unwrap(), at_kill.lease_expires_at.unwrap());
            assert!(restart >= expiry, "job {id} restarted at {restart} before A's lease expired at {expiry}");
            assert_eq!(completions(&[&b]).get(id), Some(&1), "B finished job {id}");
        }
        // No job was taken from a live replica.
        for id in ids.iter().filter(|id| !held_at_kill.contains_key(*id)) {
            assert_eq!(rows[id].attempts, 1, "job {id} was started twice: {:?}", rows[id]);
        }
        // None ran to completion twice: no run was refused its finish (none ran under
        // a lost lease), and each job's finish was accepted once, but for at most A's two
        // workers' jobs whose finish was stored in the instant before the kill, before
        // its log line.
        assert_eq!(refused_finishes(&[&a, &b]), Vec::<Value>::new());
        let done = completions(&[&a, &b]);
        assert!(done.values().all(|n| *n <= 1), "completed twice: {done:?}");
        let unlogged: HashSet<&String> = ids.iter().filter(|id| done.get(*id).copied().unwrap_or(0) == 0).collect();
        assert!(unlogged.len() <= 2, "finished without a completion logged: {unlogged:?}");
        assert!(unlogged.iter().all(|id| rows[*id].attempts == 1));

        let mut replicated = Vec::new();
        for id in &ids {
            replicated.push(served_result(&client, &b.base, id).await);
        }
        let single = single_node_results(&missions).await;
        for (i, (r, s)) in replicated.iter().zip(&single).enumerate() {
            assert!(r == s, "mission {i} ({}): the replicated result differs from the single node's", ids[i]);
        }
    });
}

#[test]
#[ignore = "needs UAV_TEST_DATABASE_URL (a PostgreSQL server; .ci/run sets it)"]
fn a_stalled_holder_is_fenced_and_the_stored_result_is_the_new_holders() {
    let admin = required_database_url(SUITE);
    let _one = cluster::one_cluster_at_a_time();
    let db = ScratchDb::create(&admin);
    runtime().block_on(async {
        let (a, client, id) = job_running_on_a(&db, &mission_on_terrain(7, 1000, 200)).await;
        // B starts while A's lease is live: it must not take the job at start-up.
        let b = Replica::start("B", &db.url, 1).await;
        tokio::time::sleep(Duration::from_secs_f64(LEASE_S)).await;
        let row = db.job(&id);
        assert_eq!((row.lease_owner.as_deref(), row.attempts), (Some("A"), 1), "{row:?}");

        a.signal(libc::SIGSTOP);
        let limit = Duration::from_secs(300);
        let by_b =
            eventually("B takes the job over and ends it", limit, async || Some(db.job(&id)).filter(finished)).await;
        assert_eq!((by_b.status.as_str(), by_b.attempts), ("succeeded", 2), "{by_b:?}\n{}", b.log_text());

        a.signal(libc::SIGCONT);
        eventually("A learns that its lease is lost", Duration::from_secs(60), async || {
            (!a.log_about(&id, "lease lost").is_empty()).then_some(())
        })
        .await;
        // A's worker ends the run without storing it ("job stopped here").
        eventually("A stops the job", Duration::from_secs(60), async || {
            (!a.log_about(&id, "job stopped here").is_empty()).then_some(())
        })
        .await;
        // Give A a lease period to (try to) store anything, then the row is still B's.
        tokio::time::sleep(Duration::from_secs_f64(LEASE_S)).await;
        assert_eq!(db.job(&id), by_b, "A changed the job after it lost the lease");
        assert_eq!(completions(&[&a]).get(&id).copied().unwrap_or(0), 0, "A completed the job:\n{}", a.log_text());
        assert_eq!(completions(&[&b]).get(&id), Some(&1));
        let (code, view) = get(&client, &a.base, &format!("/v1/jobs/{id}")).await;
        assert_eq!((code, &view["status"], &view["attempts"]), (StatusCode::OK, &json!("succeeded"), &json!(2)));
        drop(b);
    });
}

/// A mission with `seed`, `iterations` and `runs` (its terrain filled in by
/// [`job_running_on_a`]).
fn mission_on_terrain(seed: u64, iterations: u64, runs: u64) -> impl Fn(&str) -> Value {
    move |terrain: &str| mission(terrain, seed, iterations, runs)
}

/// Replica A (1 worker) on `db` with a terrain and the mission `make` gives for it,
/// once the job runs on A: A, the client and the job id.
async fn job_running_on_a(db: &ScratchDb, make: &impl Fn(&str) -> Value) -> (Replica, reqwest::Client, String) {
    let a = Replica::start("A", &db.url, 1).await;
    let client = reqwest::Client::new();
    let terrain = register_terrain(&client, &a.base).await;
    let id = submit(&client, &a.base, &make(&terrain)).await;
    eventually("the job running on A", Duration::from_secs(60), async || {
        (db.job(&id).lease_owner.as_deref() == Some("A")).then_some(())
    })
    .await;
    (a, client, id)
}

#[test]
#[ignore = "needs UAV_TEST_DATABASE_URL (a PostgreSQL server; .ci/run sets it)"]
fn events_on_b_follow_a_job_running_on_a() {
    let admin = required_database_url(SUITE);
    let _one = cluster::one_cluster_at_a_time();
    let db = ScratchDb::create(&admin);
    runtime().block_on(async {
        let (a, client, id) = job_running_on_a(&db, &mission_on_terrain(11, 1000, 80)).await;
        let b = Replica::start("B", &db.url, 1).await;
        let r = client.get(b.url(&format!("/v1/jobs/{id}/events"))).send().await.unwrap();
        assert_eq!(r.status(), StatusCode::OK);
        let read = async {
            let mut text = String::new();
            let mut body = r.bytes_stream();
            while let Some(Ok(chunk)) = body.next().await {
                text.push_str(&String::from_utf8_lossy(&chunk));
            }
            text
        };
        let text = tokio::time::timeout(Duration::from_secs(300), read).await.expect("the stream ends");
        let events = support::sse_events(&text);
        assert!(events.iter().any(|(e, d)| e == "progress" && d["fraction"].as_f64() > Some(0.0)), "{text}");
        let (last, data) = events.last().unwrap_or_else(|| panic!("no events: {text}"));
        assert_eq!((last.as_str(), &data["status"]), ("status", &json!("succeeded")), "{text}");
        let row = db.job(&id);
        assert_eq!((row.status.as_str(), row.attempts), ("succeeded", 1), "ran on A only: {row:?}");
        assert_eq!(completions(&[&a]).get(&id), Some(&1), "A finished it");
    });
}

/// A small ESRI ASCII grid: a hill in the middle of a 40 x 40 plain, 30 m cells.
fn ascii_grid() -> Vec<u8> {
    let mut text = String::from("ncols 40\nnrows 40\nxllcorner 0\nyllcorner 0\ncellsize 30\nNODATA_value -9999\n");
    for row in 0..40 {
        let line: Vec<String> = (0..40)
            .map(|col| {
                let d2 = ((row as f64 - 20.0).powi(2) + (col as f64 - 20.0).powi(2)) / 40.0;
                format!("{:.1}", 100.0 + 150.0 * (-d2).exp())
            })
            .collect();
        text.push_str(&line.join(" "));
        text.push('\n');
    }
    text.into_bytes()
}

#[test]
#[ignore = "needs UAV_TEST_DATABASE_URL (a PostgreSQL server; .ci/run sets it)"]
fn a_terrain_uploaded_to_a_is_planned_over_and_exported_by_b() {
    let admin = required_database_url(SUITE);
    let _one = cluster::one_cluster_at_a_time();
    let db = ScratchDb::create(&admin);
    runtime().block_on(async {
        let a = Replica::start("A", &db.url, 1).await;
        let b = Replica::start("B", &db.url, 1).await;
        let client = reqwest::Client::new();
        let r = client.post(a.url("/v1/terrains?name=hill")).body(ascii_grid()).send().await.unwrap();
        assert_eq!(r.status(), StatusCode::CREATED);
        let terrain = r.json::<Value>().await.unwrap()["id"].as_str().unwrap().to_string();
        let (code, row) = get(&client, &b.base, &format!("/v1/terrains/{terrain}")).await;
        assert_eq!(code, StatusCode::OK, "B lists A's terrain: {row}");
        // A leaves (with its data dir's copy): only the shared store has the bytes.
        a.stop_cleanly(Duration::from_secs(30)).await;

        let id = submit(&client, &b.base, &mission(&terrain, 5, 10, 2)).await;
        let done = eventually("the job ends", Duration::from_secs(120), async || {
            Some(get(&client, &b.base, &format!("/v1/jobs/{id}")).await.1)
                .filter(|j| j["status"] != "queued" && j["status"] != "running")
        })
        .await;
        assert_eq!(done["status"], "succeeded", "{done}");
        for path in [format!("/v1/jobs/{id}/render.svg"), format!("/v1/terrains/{terrain}/heights")] {
            let r = client.get(b.url(&path)).send().await.unwrap();
            assert_eq!(r.status(), StatusCode::OK, "{path}: {}", r.text().await.unwrap());
        }
        let (_, heights) = get(&client, &b.base, &format!("/v1/terrains/{terrain}/heights")).await;
        let top =
            heights["z"].as_array().unwrap().iter().flat_map(|row| row.as_array().unwrap()).filter_map(Value::as_f64);
        assert_eq!(top.fold(f64::MIN, f64::max), 250.0, "B serves the uploaded hill's heights");
    });
}
