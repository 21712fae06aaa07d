//! Load benchmark of the HTTP service (its figures in docs/performance.md).
//!
//! `cargo bench --bench http_load` starts the service in-process on a loopback
//! port with 2 workers and a temp data dir, then measures:
//! 1. `POST /v1/missions` latency (p50/p99) while both workers are saturated;
//! 2. the three-UAV example end to end (submit -> succeeded, polled every 1 ms)
//!    against the same plan run directly on the core (what the command line does,
//!    minus process start and terrain generation);
//! 3. `GET /v1/jobs/{id}` throughput with 32 concurrent keep-alive clients.
//!
//! With `BENCH_ASSERT=1` it fails unless p99 < 5 ms, overhead <= 50 ms and
//! >= 5,000 requests/s (the targets).

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use serde_json::{Value, json};
use uav_planner::planning::{Mission, PlanOptions, RunControl, plan_mission};
use uav_planner::service::config::ServeArgs;
use uav_planner::terrain::synthetic::{generate, paper_preset};

fn example(name: &str) -> Value {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples").join(name);
    serde_json::from_slice(&std::fs::read(path).expect("example")).expect("json")
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() as f64 - 1.0) * p).round() as usize]
}

async fn wait_succeeded(client: &reqwest::Client, base: &str, id: &str, every: Duration) -> Value {
    loop {
        let job: Value = client.get(format!("{base}/v1/jobs/{id}")).send().await.unwrap().json().await.unwrap();
        match job["status"].as_str() {
            Some("succeeded") => return job,
            Some("failed" | "canceled") => panic!("job {id} ended as {job}"),
            _ => tokio::time::sleep(every).await,
        }
    }
}

async fn submit(client: &reqwest::Client, base: &str, mission: &Value) -> String {
    let r = client.post(format!("{base}/v1/missions")).json(mission).send().await.unwrap();
    assert_eq!(r.status(), 202);
    r.json::<Value>().await.unwrap()["id"].as_str().unwrap().to_string()
}

async fn submit_latency(client: &reqwest::Client, base: &str, saturate: bool) -> (f64, f64) {
    let mut long = example("paper-mission.json");
    long["planner"]["runs"] = json!(200);
    long["planner"]["iterations"] = json!(2000);
    let mut busy = Vec::new();
    for _ in 0..(if saturate { 2 } else { 0 }) {
        busy.push(submit(client, base, &long).await);
    }
    let quick = example("paper-3uav-sequential.json");
    tokio::time::sleep(Duration::from_millis(200)).await;
    let mut ms = Vec::new();
    let mut queued = Vec::new();
    for i in 0..600 {
        let t0 = Instant::now();
        let id = submit(client, base, &quick).await;
        if i >= 100 {
            ms.push(t0.elapsed().as_secs_f64() * 1e3);
        }
        queued.push(id);
    }
    for id in busy.iter().chain(&queued) {
        let _ = client.post(format!("{base}/v1/jobs/{id}/cancel")).send().await;
    }
    ms.sort_by(f64::total_cmp);
    (percentile(&ms, 0.5), percentile(&ms, 0.99))
}

async fn end_to_end(client: &reqwest::Client, base: &str) -> (f64, f64) {
    let mission = example("paper-3uav-sequential.json");
    let grid = generate(&paper_preset(), u64::MAX).unwrap();
    let m: Mission = serde_json::from_value(mission.clone()).unwrap();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let (mut core, mut service) = (Vec::new(), Vec::new());
    for _ in 0..7 {
        tokio::time::sleep(Duration::from_millis(100)).await;
        let t0 = Instant::now();
        pool.install(|| plan_mission(&grid, &m, &PlanOptions::default(), &RunControl::unattended())).unwrap();
        core.push(t0.elapsed().as_secs_f64() * 1e3);
        let t0 = Instant::now();
        let id = submit(client, base, &mission).await;
        wait_succeeded(client, base, &id, Duration::from_millis(1)).await;
        service.push(t0.elapsed().as_secs_f64() * 1e3);
    }
    core.sort_by(f64::total_cmp);
    service.sort_by(f64::total_cmp);
    (percentile(&core, 0.5), percentile(&service, 0.5))
}

async fn get_throughput(base: &str, id: &str) -> f64 {
    let done = Arc::new(AtomicU64::new(0));
    let until = Instant::now() + Duration::from_secs(3);
    let mut tasks = Vec::new();
    for _ in 0..32 {
        let (done, url) = (done.clone(), format!("{base}/v1/jobs/{id}"));
        tasks.push(tokio::spawn(async move {
            let client = reqwest::Client::new();
            while Instant::now() < until {
                let r = client.get(&url).send().await.unwrap();
                assert_eq!(r.status(), 200);
                let _ = r.bytes().await.unwrap();
                done.fetch_add(1, Ordering::Relaxed);
            }
        }));
    }
    let t0 = Instant::now();
    for t in tasks {
        t.await.unwrap();
    }
    done.load(Ordering::Relaxed) as f64 / t0.elapsed().as_secs_f64()
}

fn main() {
    if std::env::args().any(|a| a == "--list") {
        println!("http_load: bench");
        return;
    }
    let rt = tokio::runtime::Builder::new_multi_thread().enable_all().build().unwrap();
    rt.block_on(async {
        let dir = tempfile::tempdir().unwrap();
        let mut args = ServeArgs::new("127.0.0.1:0".parse().unwrap(), dir.path().to_path_buf());
        args.workers = Some(2);
        args.drain_budget = 0.0;
        let server = uav_planner::service::start(args, None).await.unwrap();
        let base = format!("http://{}", server.addr);
        let client = reqwest::Client::new();
        // Warm the terrain cache and the connection.
        let id = submit(&client, &base, &example("paper-3uav-sequential.json")).await;
        wait_succeeded(&client, &base, &id, Duration::from_millis(5)).await;

        let (i50, i99) = submit_latency(&client, &base, false).await;
        println!("POST /v1/missions, workers running the submitted 3-UAV jobs: p50 {i50:.2} ms, p99 {i99:.2} ms (500 requests)");
        tokio::time::sleep(Duration::from_secs(1)).await;
        let (p50, p99) = submit_latency(&client, &base, true).await;
        println!("POST /v1/missions with both workers saturated: p50 {p50:.2} ms, p99 {p99:.2} ms (500 requests)");
        // Let the cancels drain.
        tokio::time::sleep(Duration::from_secs(1)).await;
        let (core_ms, service_ms) = end_to_end(&client, &base).await;
        let overhead = service_ms - core_ms;
        println!(
            "3-UAV example: core {core_ms:.1} ms, service submit->succeeded {service_ms:.1} ms, overhead {overhead:.1} ms (medians of 7)"
        );
        let rps_big = get_throughput(&base, &id).await;
        println!("GET /v1/jobs/{{id}} (succeeded 3-UAV job, 86 kB result): {rps_big:.0} requests/s with 32 clients");
        let mut small = example("paper-3uav-sequential.json");
        small["planner"]["runs"] = json!(200);
        small["planner"]["iterations"] = json!(5000);
        let running = submit(&client, &base, &small).await;
        let rps = get_throughput(&base, &running).await;
        println!("GET /v1/jobs/{{id}} (running job, status polling): {rps:.0} requests/s with 32 clients");
        let _ = client.post(format!("{base}/v1/jobs/{running}/cancel")).send().await;
        server.shutdown().await;
        if std::env::var_os("BENCH_ASSERT").is_some() {
            assert!(p99 < 5.0, "p99 {p99} ms");
            assert!(overhead <= 50.0, "overhead {overhead} ms");
            assert!(rps >= 5000.0, "{rps} rps");
        }
    });
}
