//! Replicas on one PostgreSQL (the "Scaling out" figures in docs/performance.md). Needs a server
//! whose URL in `UAV_TEST_DATABASE_URL` may create databases (each measurement
//! makes and drops its own); `bash benches/replicas.sh` provides one. Measures, on
//! the release binary as child processes:
//! 1. claim-to-finish throughput of trivial jobs with 1, 2 and 4 replicas (2
//!    workers each): jobs finished per second, on the database's clock, from the
//!    end of submission until the queue is empty (a backlog drained);
//! 2. `POST /v1/missions` latency (p50/p99, one client, sequential) while both
//!    workers of one replica are saturated, on SQLite and on PostgreSQL;
//! 3. the time from a replica's death (SIGKILL, or SIGTERM with no drain budget)
//!    to its jobs running on the other replica, on the database's clock;
//! 4. first, `POST /v1/missions` with 1, 2, 4 and 8 concurrent clients on 1 and 2
//!    replicas: submits per second and the p50 latency (`UAV_BENCH_ONLY=submits`
//!    measures these alone).

#[path = "../tests/replicas/cluster.rs"]
mod cluster;

use std::time::{Duration, Instant};

use cluster::{Options, Replica, ScratchDb, eventually, submit};
use serde_json::{Value, json};

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() as f64 - 1.0) * p).round() as usize]
}

async fn terrain(client: &reqwest::Client, base: &str) -> String {
    let spec = json!({"name": "flat", "synthetic": {"cols": 20, "rows": 20, "cell_m": 30.0,
        "base": {"kind": "flat", "height_m": 100.0}}});
    let r = client.post(format!("{base}/v1/terrains")).json(&spec).send().await.unwrap();
    r.json::<Value>().await.unwrap()["id"].as_str().unwrap().to_string()
}

/// The smallest plan there is: one UAV, 4 bees, 1 iteration, 1 waypoint, 1 run.
fn trivial(terrain_id: &str, seed: u64) -> Value {
    json!({"terrain_id": terrain_id, "target": {"x": 500.0, "y": 500.0},
        "uavs": [{"id": "a", "start": {"x": 50.0, "y": 60.0}}], "threats": [],
        "planner": {"population": 4, "iterations": 1, "waypoints": 1, "runs": 1, "seed": seed}})
}

/// A plan of seconds, to keep workers busy.
fn long(terrain_id: &str, seed: u64) -> Value {
    json!({"terrain_id": terrain_id, "target": {"x": 500.0, "y": 500.0},
        "uavs": [{"id": "a", "start": {"x": 50.0, "y": 60.0}}, {"id": "b", "start": {"x": 500.0, "y": 40.0}}],
        "threats": [{"center": {"x": 300.0, "y": 300.0}, "radius_m": 80.0}],
        "planner": {"population": 60, "iterations": 3000, "waypoints": 4, "runs": 40, "seed": seed}})
}

/// Submits `n` missions from `clients` concurrent clients spread over `bases`.
async fn submit_many(bases: &[String], n: u64, clients: u64, make: impl Fn(u64) -> Value) {
    let mut tasks = Vec::new();
    let client = reqwest::Client::new();
    for c in 0..clients {
        let missions: Vec<Value> = (0..n).filter(|i| i % clients == c).map(&make).collect();
        let (client, base) = (client.clone(), bases[c as usize % bases.len()].clone());
        tasks.push(tokio::spawn(async move {
            for m in missions {
                submit(&client, &base, &m).await;
            }
        }));
    }
    for t in tasks {
        t.await.unwrap();
    }
}

async fn throughput(admin: &str, replicas: usize, jobs: u64) -> f64 {
    let db = ScratchDb::create(admin);
    let mut running = Vec::new();
    for i in 0..replicas {
        running.push(Replica::start(&format!("r{i}"), &db.url, 2).await);
    }
    let client = reqwest::Client::new();
    let t = terrain(&client, &running[0].base).await;
    let bases: Vec<String> = running.iter().map(|r| r.base.clone()).collect();
    submit_many(&bases, jobs, 8, |i| trivial(&t, i)).await;
    let submitted = db.now_ms();
    let sql = format!("SELECT count(*), max(finished_at) FROM jobs WHERE finished_at >= {submitted}");
    let left = "SELECT count(*) FROM jobs WHERE status IN ('queued', 'running')";
    eventually("the backlog drains", Duration::from_secs(600), async || {
        (db.query(left)[0].get::<_, i64>(0) == 0).then_some(())
    })
    .await;
    let row = &db.query(&sql)[0];
    let (n, last): (i64, Option<i64>) = (row.get(0), row.get(1));
    drop(running);
    n as f64 / ((last.unwrap_or(submitted) - submitted).max(1) as f64 / 1e3)
}

async fn post_latency(opts: &Options, posts: usize) -> (f64, f64) {
    let r = Replica::start_with("solo", opts).await;
    let client = reqwest::Client::new();
    let t = terrain(&client, &r.base).await;
    for seed in 0..4 {
        submit(&client, &r.base, &long(&t, seed)).await;
    }
    tokio::time::sleep(Duration::from_millis(500)).await;
    let mut ms = Vec::new();
    for seed in 0..posts as u64 {
        let t0 = Instant::now();
        submit(&client, &r.base, &trivial(&t, 100 + seed)).await;
        ms.push(t0.elapsed().as_secs_f64() * 1e3);
    }
    ms.sort_by(f64::total_cmp);
    (percentile(&ms, 0.5), percentile(&ms, 0.99))
}

/// `POST /v1/missions` from `clients` concurrent clients, `per_client` each, spread
/// over `replicas` replicas (1 worker each, a queue bound no submit reaches):
/// submits per second over the whole run and the p50 latency, ms.
async fn submit_rate(admin: &str, replicas: usize, clients: usize, per_client: usize) -> (f64, f64) {
    let db = ScratchDb::create(admin);
    let mut running = Vec::new();
    for i in 0..replicas {
        let opts = Options { extra: vec!["--max-queued".into(), "1000000".into()], ..Options::on(&db.url, 1) };
        running.push(Replica::start_with(&format!("r{i}"), &opts).await);
    }
    let client = reqwest::Client::new();
    let t = terrain(&client, &running[0].base).await;
    let t0 = Instant::now();
    let mut tasks = Vec::new();
    for c in 0..clients {
        let (client, base, t) = (client.clone(), running[c % replicas].base.clone(), t.clone());
        tasks.push(tokio::spawn(async move {
            let mut ms = Vec::with_capacity(per_client);
            for k in 0..per_client {
                let started = Instant::now();
                submit(&client, &base, &trivial(&t, (c * per_client + k) as u64)).await;
                ms.push(started.elapsed().as_secs_f64() * 1e3);
            }
            ms
        }));
    }
    let mut ms = Vec::new();
    for task in tasks {
        ms.extend(task.await.unwrap());
    }
    let rate = ms.len() as f64 / t0.elapsed().as_secs_f64();
    ms.sort_by(f64::total_cmp);
    drop(running);
    (rate, percentile(&ms, 0.5))
}

/// A holds two long jobs and dies (`signal`); ms until both run on B.
async fn handover(admin: &str, lease_s: f64, signal: i32) -> f64 {
    let db = ScratchDb::create(admin);
    let opts = |workers| Options {
        lease_s,
        extra: vec!["--drain-budget".into(), "0".into()],
        ..Options::on(&db.url, workers)
    };
    let mut a = Replica::start_with("A", &opts(2)).await;
    let client = reqwest::Client::new();
    let t = terrain(&client, &a.base).await;
    let ids = [submit(&client, &a.base, &long(&t, 1)).await, submit(&client, &a.base, &long(&t, 2)).await];
    eventually("both running on A", Duration::from_secs(60), async || {
        ids.iter().all(|id| db.job(id).lease_owner.as_deref() == Some("A")).then_some(())
    })
    .await;
    let _b = Replica::start_with("B", &opts(2)).await;
    let died = db.now_ms();
    a.signal(signal);
    a.wait_exit(Duration::from_secs(30)).await;
    // Restarted: claimed again (attempt 2) by B, the only replica left.
    let restarted = eventually("both restarted on B", Duration::from_secs(120), async || {
        let rows: Vec<_> = ids.iter().map(|id| db.job(id)).collect();
        rows.iter().all(|r| r.attempts == 2).then(|| rows.iter().filter_map(|r| r.started_at).max())
    })
    .await;
    (restarted.unwrap_or(died) - died) as f64
}

fn main() {
    let Some(admin) = cluster::database_url("benches/replicas") else { return };
    let rt = tokio::runtime::Builder::new_multi_thread().enable_all().build().unwrap();
    // `UAV_BENCH_ONLY=submits` measures the submit rates alone.
    let only_submits = std::env::var("UAV_BENCH_ONLY").is_ok_and(|v| v == "submits");
    rt.block_on(async {
        println!("| measurement | value |\n|---|---|");
        for (replicas, clients) in [(1, 1), (1, 2), (1, 4), (1, 8), (2, 1), (2, 2), (2, 4), (2, 8)] {
            let (rate, p50) = submit_rate(&admin, replicas, clients, 400 / clients.min(4)).await;
            println!("| `POST /v1/missions`, {clients} client(s) on {replicas} replica(s) | {rate:.0} submits/s, p50 {p50:.2} ms |");
        }
        if only_submits {
            return;
        }
        for n in [1, 2, 4] {
            let rate = throughput(&admin, n, 600).await;
            println!("| trivial jobs, {n} replica(s) x 2 workers | {rate:.0} jobs/s |");
        }
        let sqlite = Options { database_url: None, ..Options::on("", 2) };
        let (p50, p99) = post_latency(&sqlite, 500).await;
        println!("| `POST /v1/missions`, SQLite, workers saturated | p50 {p50:.2} ms, p99 {p99:.2} ms |");
        let db = ScratchDb::create(&admin);
        let (p50, p99) = post_latency(&Options::on(&db.url, 2), 500).await;
        println!("| `POST /v1/missions`, PostgreSQL, workers saturated | p50 {p50:.2} ms, p99 {p99:.2} ms |");
        drop(db);
        for (lease, signal, how) in
            [(2.0, libc::SIGKILL, "SIGKILL"), (10.0, libc::SIGKILL, "SIGKILL"), (10.0, libc::SIGTERM, "SIGTERM")]
        {
            let ms = handover(&admin, lease, signal).await;
            println!(
                "| replica death ({how}, `--lease {lease}`) to its 2 jobs running elsewhere | {:.2} s |",
                ms / 1e3
            );
        }
    });
}
