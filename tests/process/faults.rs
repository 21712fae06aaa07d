//! Replicas on PostgreSQL while something is wrong: a graceful stop exits 0 idle
//! and busy (the pools are dropped off the runtime, the last signals sent), and an
//! outage (the database's connections cut and refused by a TCP proxy between the
//! replica and PostgreSQL, as when it stops) answers within its budgets: `/readyz`
//! 503 within a second, requests `503 store_unavailable` with `Retry-After`, and
//! every accepted job succeeds once the database is back. `#[ignore]`d like the
//! replica tests: `cargo test --test process -- --ignored`.

use crate::cluster;

use std::net::SocketAddr;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use cluster::{Options, Replica, ScratchDb, eventually, get, required_database_url, submit};
use reqwest::StatusCode;
use serde_json::{Value, json};
use tokio::net::{TcpListener, TcpStream};
use tokio::task::JoinHandle;

const SUITE: &str = "faults";

fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().unwrap()
}

/// A TCP proxy to PostgreSQL that can be cut: every connection closed and new ones
/// refused (its port is not listened on), then restored on the same port.
struct Proxy {
    addr: SocketAddr,
    upstream: String,
    accept: Option<JoinHandle<()>>,
    conns: Arc<Mutex<Vec<JoinHandle<()>>>>,
}

impl Proxy {
    async fn start(upstream: &str) -> Proxy {
        let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
        let addr = listener.local_addr().unwrap();
        let mut p = Proxy { addr, upstream: upstream.to_string(), accept: None, conns: Arc::default() };
        p.serve(listener);
        p
    }

    fn serve(&mut self, listener: TcpListener) {
        let (upstream, conns) = (self.upstream.clone(), self.conns.clone());
        self.accept = Some(tokio::spawn(async move {
            while let Ok((mut client, _)) = listener.accept().await {
                let upstream = upstream.clone();
                let conn = tokio::spawn(async move {
                    if let Ok(mut server) = TcpStream::connect(&upstream).await {
                        let _ = tokio::io::copy_bidirectional(&mut client, &mut server).await;
                    }
                });
                conns.lock().unwrap().push(conn);
            }
        }));
    }

    /// The outage: the listener closed, every proxied connection dropped.
    fn cut(&mut self) {
        if let Some(a) = self.accept.take() {
            a.abort();
        }
        for c in self.conns.lock().unwrap().drain(..) {
            c.abort();
        }
    }

    /// The database is back, on the same port.
    async fn restore(&mut self) {
        let listener = TcpListener::bind(self.addr).await.expect("the proxy's port again");
        self.serve(listener);
    }
}

/// Where `host:port` is in `url` (between the credentials and the database name).
fn address_span(url: &str) -> (usize, usize) {
    let at = url.rfind('@').map_or(url.find("://").map_or(0, |i| i + 3), |i| i + 1);
    let end = url[at..].find('/').map_or(url.len(), |i| at + i);
    (at, end)
}

/// `url` with its `host:port` replaced by `addr`.
fn through(url: &str, addr: SocketAddr) -> String {
    let (at, end) = address_span(url);
    format!("{}{addr}{}", &url[..at], &url[end..])
}

/// `host:port` of `url`.
fn address_of(url: &str) -> String {
    let (at, end) = address_span(url);
    url[at..end].to_string()
}

#[test]
fn the_database_address_is_swapped_for_the_proxys() {
    let url = "postgres://u:p@127.0.0.1:5432/db?sslmode=disable";
    assert_eq!(address_of(url), "127.0.0.1:5432");
    assert_eq!(through(url, "127.0.0.1:9".parse().unwrap()), "postgres://u:p@127.0.0.1:9/db?sslmode=disable");
}

/// A mission of about half a second (debug build), or of some seconds (`long`).
fn mission(terrain: &str, seed: u64) -> Value {
    let mut m = crate::support::quick_mission(terrain, seed);
    m["planner"]["population"] = json!(20);
    m["planner"]["iterations"] = json!(400);
    m["planner"]["runs"] = json!(20);
    m
}

async fn terrain(client: &reqwest::Client, base: &str) -> String {
    let spec = crate::support::small_terrain_spec();
    let r = client.post(format!("{base}/v1/terrains")).json(&spec).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::CREATED);
    r.json::<Value>().await.unwrap()["id"].as_str().unwrap().to_string()
}

/// `GET path`: status, `Retry-After`, body and how long it took (`None`: no answer
/// within `budget`).
async fn timed(client: &reqwest::Client, url: &str, budget: Duration) -> Option<(StatusCode, bool, Value, Duration)> {
    let t0 = Instant::now();
    let r = tokio::time::timeout(budget, client.get(url).send()).await.ok()?.ok()?;
    let (status, retry) = (r.status(), r.headers().contains_key("retry-after"));
    Some((status, retry, r.json().await.unwrap_or(Value::Null), t0.elapsed()))
}

#[test]
#[ignore = "needs UAV_TEST_DATABASE_URL (a PostgreSQL server; .ci/run sets it)"]
fn a_replica_stopped_idle_or_busy_exits_0_and_its_requeued_job_succeeds_elsewhere() {
    let admin = required_database_url(SUITE);
    let _one = cluster::one_cluster_at_a_time();
    let db = ScratchDb::create(&admin);
    runtime().block_on(async {
        Replica::start("idle", &db.url, 1).await.stop_cleanly(Duration::from_secs(30)).await;

        // A drain budget far below the job's length: the stop requeues it, however
        // fast the build plans.
        let opts = Options { extra: vec!["--drain-budget".into(), "0.2".into()], ..Options::on(&db.url, 1) };
        let a = Replica::start_with("A", &opts).await;
        let client = reqwest::Client::new();
        let terrain = terrain(&client, &a.base).await;
        let mut long = mission(&terrain, 3);
        long["planner"]["iterations"] = json!(2000);
        long["planner"]["runs"] = json!(200);
        let id = submit(&client, &a.base, &long).await;
        eventually("the job running on A", Duration::from_secs(60), async || {
            (db.job(&id).lease_owner.as_deref() == Some("A")).then_some(())
        })
        .await;
        a.stop_cleanly(Duration::from_secs(60)).await;
        let row = db.job(&id);
        assert_eq!(
            (row.status.as_str(), row.lease_owner.as_deref()),
            ("queued", None),
            "requeued by the drain: {row:?}"
        );
        let b = Replica::start("B", &db.url, 1).await;
        let done = eventually("B runs it to the end", Duration::from_secs(300), async || {
            Some(get(&client, &b.base, &format!("/v1/jobs/{id}")).await.1).filter(|j| j["status"] == "succeeded")
        })
        .await;
        assert_eq!(done["status"], "succeeded");
        b.stop_cleanly(Duration::from_secs(30)).await;
    });
}

#[test]
#[ignore = "needs UAV_TEST_DATABASE_URL (a PostgreSQL server; .ci/run sets it)"]
fn a_database_outage_answers_within_budgets_and_every_accepted_job_succeeds_after() {
    let admin = required_database_url(SUITE);
    let _one = cluster::one_cluster_at_a_time();
    let db = ScratchDb::create(&admin);
    runtime().block_on(async {
        let mut proxy = Proxy::start(&address_of(&db.url)).await;
        let mut opts = Options::on(&through(&db.url, proxy.addr), 1);
        opts.lease_s = 10.0;
        let a = Replica::start_with("A", &opts).await;
        let client = reqwest::Client::new();
        let terrain = terrain(&client, &a.base).await;
        let mut accepted: Vec<String> = Vec::new();
        for seed in 0..4 {
            accepted.push(submit(&client, &a.base, &mission(&terrain, seed)).await);
        }

        proxy.cut();
        let t_cut = Instant::now();
        let budget = Duration::from_secs(1);
        let ready = eventually("/readyz 503", Duration::from_secs(5), async || {
            let (status, _, body, took) = timed(&client, &a.url("/readyz"), budget).await.expect("/readyz within 1 s");
            assert!(took < budget, "/readyz took {took:?}");
            (status == StatusCode::SERVICE_UNAVAILABLE).then_some(body)
        })
        .await;
        assert_eq!(ready["status"], "store_unavailable", "{ready}");
        eprintln!("/readyz turned 503 {:?} after the cut", t_cut.elapsed());
        let job = timed(&client, &a.url(&format!("/v1/jobs/{}", accepted[0])), Duration::from_secs(3)).await;
        let (status, retry, body, took) = job.expect("GET /v1/jobs/{id} within 3 s");
        assert_eq!((status, retry), (StatusCode::SERVICE_UNAVAILABLE, true), "{body}");
        assert_eq!(body["code"], "store_unavailable", "{body}");
        let t0 = Instant::now();
        let r = client.post(a.url("/v1/missions")).json(&mission(&terrain, 99)).send().await.unwrap();
        assert_eq!(r.status(), StatusCode::SERVICE_UNAVAILABLE);
        assert!(r.headers().contains_key("retry-after"));
        eprintln!("during the outage: GET a job {took:?}, POST a mission {:?}", t0.elapsed());
        assert!(t0.elapsed() < Duration::from_secs(3), "the submit took {:?}", t0.elapsed());

        tokio::time::sleep(Duration::from_secs(2)).await;
        proxy.restore().await;
        eventually("/readyz 200 again", Duration::from_secs(15), async || {
            (get(&client, &a.base, "/readyz").await.0 == StatusCode::OK).then_some(())
        })
        .await;
        accepted.push(submit(&client, &a.base, &mission(&terrain, 100)).await);
        for id in &accepted {
            let done = eventually("the job ends", Duration::from_secs(120), async || {
                Some(get(&client, &a.base, &format!("/v1/jobs/{id}")).await.1)
                    .filter(|j| j["status"] != "queued" && j["status"] != "running")
            })
            .await;
            assert_eq!(done["status"], "succeeded", "{done}");
        }
        let log = a.log_text();
        assert!(!log.contains("taken over by another replica"), "one replica: no takeover\n{log}");
        a.stop_cleanly(Duration::from_secs(30)).await;
    });
}
