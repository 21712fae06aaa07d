//! Issue 10's "done when", over HTTP against the real server: the three-UAV ridge
//! example (`examples/ridge-3uav.json`, 25-35 m/s) on the real ridge DEM gives
//! three flyable tracks, separated from each other at every instant, whose QGC plans
//! fly the route. Everything is measured here from the points the result gives,
//! independently of the server's own report.

use crate::support;

use reqwest::StatusCode;
use serde_json::Value;
use support::{TestServer, example, root};
use uav_planner::terrain::Grid;
use uav_planner::terrain::formats::{ReadLimits, read_terrain};

const G: f64 = 9.80665;

struct Flown {
    id: String,
    /// `(x, y, z, t_s)` of every track point.
    points: Vec<[f64; 4]>,
}

fn xyzt(points: &Value) -> Vec<[f64; 4]> {
    points.as_array().unwrap().iter().map(|p| ["x", "y", "z", "t_s"].map(|k| p[k].as_f64().unwrap())).collect()
}

fn flown(track: &Value) -> Flown {
    Flown { id: track["uav_id"].as_str().unwrap().to_string(), points: xyzt(&track["points"]) }
}

/// The route as the exports fly it: straight chords between the route points,
/// timed by their `t_s`. A UAV that holds is cut at its holding leg (the orbit is
/// checked along the points): the flights before and after it.
fn route_flights(track: &Value) -> Vec<Flown> {
    let id = track["uav_id"].as_str().unwrap().to_string();
    let route = xyzt(&track["route"]);
    let Some(start) = track["holding"]["start_t_s"].as_f64() else { return vec![Flown { id, points: route }] };
    let end = start + track["holding"]["hold_s"].as_f64().unwrap();
    let before: Vec<[f64; 4]> = route.iter().copied().filter(|p| p[3] <= start).collect();
    let after: Vec<[f64; 4]> = route.iter().copied().filter(|p| p[3] >= end).collect();
    [before, after].into_iter().filter(|p| p.len() >= 2).map(|points| Flown { id: id.clone(), points }).collect()
}

/// The horizontal circumradius of three points (infinite when collinear).
fn circumradius(a: [f64; 4], b: [f64; 4], c: [f64; 4]) -> f64 {
    let side = |p: [f64; 4], q: [f64; 4]| (p[0] - q[0]).hypot(p[1] - q[1]);
    let cross = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
    if cross.abs() < 1e-9 {
        return f64::INFINITY;
    }
    side(a, b) * side(b, c) * side(c, a) / (2.0 * cross.abs())
}

/// Where a UAV is at `t` (linear in time between its points), or `None` when it is
/// not in the air (before its launch, after its arrival).
fn position_at(f: &Flown, t: f64) -> Option<[f64; 3]> {
    let (first, last) = (f.points.first()?, f.points.last()?);
    if t < first[3] || t > last[3] {
        return None;
    }
    let i = f.points.partition_point(|p| p[3] <= t).clamp(1, f.points.len() - 1);
    let (a, b) = (f.points[i - 1], f.points[i]);
    let s = if b[3] > a[3] { (t - a[3]) / (b[3] - a[3]) } else { 1.0 };
    Some([a[0] + (b[0] - a[0]) * s, a[1] + (b[1] - a[1]) * s, a[2] + (b[2] - a[2]) * s])
}

/// Lowest height above `fused` along the straight 3D chords between points.
fn min_clearance(f: &Flown, fused: &Grid) -> f64 {
    let step = fused.dx().min(fused.dy()) / 2.0;
    let mut lowest = f64::INFINITY;
    for w in f.points.windows(2) {
        let (a, b) = (w[0], w[1]);
        let n = (((b[0] - a[0]).hypot(b[1] - a[1]) / step).ceil() as usize).max(1);
        for k in 0..=n {
            let s = k as f64 / n as f64;
            let p = uav_planner::terrain::Point2::new(a[0] + (b[0] - a[0]) * s, a[1] + (b[1] - a[1]) * s);
            if let Some(g) = fused.sample(p) {
                lowest = lowest.min(a[2] + (b[2] - a[2]) * s - g);
            }
        }
    }
    lowest
}

async fn fetch(s: &TestServer, path: &str) -> (StatusCode, Vec<u8>) {
    let r = s.client.get(s.url(path)).send().await.unwrap();
    (r.status(), r.bytes().await.unwrap().to_vec())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn three_uavs_on_the_ridge_fly_separated_flyable_tracks_with_their_qgc_plans() {
    let s = TestServer::start(|_| {}).await;
    let dem = std::fs::read(root().join("tests/fixtures/dem/ridge-utm.tif")).unwrap();
    let r = s.client.post(s.url("/v1/terrains?name=ridge")).body(dem).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::CREATED);
    let terrain: Value = r.json().await.unwrap();
    let mut mission = example("ridge-3uav.json").unwrap();
    mission["terrain_id"] = terrain["id"].clone();
    for u in mission["uavs"].as_array().unwrap() {
        assert_eq!((u["speed_mps"]["min"].as_f64(), u["speed_mps"]["max"].as_f64()), (Some(25.0), Some(35.0)));
    }
    let id = s.submit(&mission).await;
    let job = s.wait_done(&id).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    let result = &job["result"];
    let state = result["coordination"]["state"].as_str().unwrap();
    assert!(["simultaneous", "sequential"].contains(&state), "{}", result["coordination"]);
    let (st, fused) = fetch(&s, &format!("/v1/jobs/{id}/layers/fused.asc")).await;
    assert_eq!(st, StatusCode::OK);
    let (fused, _) = read_terrain(&fused, &ReadLimits { max_cells: 1 << 22 }).unwrap();

    let tracks = result["tracks"].as_array().unwrap();
    assert_eq!(tracks.len(), 3);
    let mut fleet = Vec::new();
    let chords: Vec<Flown> = tracks.iter().flat_map(route_flights).collect();
    for t in tracks {
        let f = flown(t);
        let speed = t["speed_mps"].as_f64().unwrap();
        assert!((25.0..=35.0).contains(&speed), "{}: {speed} m/s", f.id);
        let r_min = speed * speed / (G * 30f64.to_radians().tan());
        assert_eq!(t["constraints"]["ok"], true, "{}: {}", f.id, t["constraints"]);
        let tightest = f.points.windows(3).map(|w| circumradius(w[0], w[1], w[2])).fold(f64::INFINITY, f64::min);
        assert!(tightest >= r_min * (1.0 - 1e-6), "{}: a turn of radius {tightest} m < R = {r_min} m", f.id);
        let clearance = min_clearance(&f, &fused);
        assert!(clearance >= 50.0 - 1e-6, "{}: clearance {clearance} m", f.id);
        // The route: the ends plus one point per turn, at most one per 2 R of track.
        let route = t["route"].as_array().unwrap();
        let length = t["length_m"].as_f64().unwrap();
        assert!(route.len() >= 2 && route.len() as f64 <= length / (2.0 * r_min) + 2.0, "{}: {}", f.id, route.len());
        // Its QGC plan flies the route: one waypoint per route point after the start.
        let (st, plan) = fetch(&s, &format!("/v1/jobs/{id}/uavs/{}/mission.plan", f.id)).await;
        assert_eq!(st, StatusCode::OK, "{}", String::from_utf8_lossy(&plan));
        let plan: Value = serde_json::from_slice(&plan).unwrap();
        let items = plan["mission"]["items"].as_array().unwrap();
        let waypoints = items.iter().filter(|i| i["command"] == 16).count();
        assert_eq!(waypoints, route.len() - 1, "{}", f.id);
        fleet.push(f);
    }

    // Every pair separated (300 m horizontally or 100 m vertically) at every second
    // and at every track point's time of either UAV, while both are in the air,
    // along the track points and along the route chords.
    let mut closest = f64::INFINITY;
    for flights in [&fleet, &chords] {
        closest = closest.min(closest_separated(flights));
    }
    let approach = &result["coordination"]["closest_approach"];
    let reported =
        (approach["horizontal_m"].as_f64().unwrap() / 300.0).max(approach["vertical_m"].as_f64().unwrap() / 100.0);
    // The server samples at other instants (and its route flight waits at the
    // holding point): the same closest approach within 5 %, never a loss.
    assert!(reported >= 1.0 - 1e-6 && (reported - closest).abs() <= 0.05 * closest.max(1.0), "{approach} vs {closest}");
    s.stop().await;
}

/// The least separation ratio `max(h / 300, v / 100)` over every pair of
/// `flights` of different UAVs, asserting every pair separated.
fn closest_separated(flights: &[Flown]) -> f64 {
    let mut closest = f64::INFINITY;
    for (i, a) in flights.iter().enumerate() {
        for b in flights[i + 1..].iter().filter(|b| b.id != a.id) {
            let mut times: Vec<f64> = a.points.iter().chain(&b.points).map(|p| p[3]).collect();
            let end = times.iter().copied().fold(0.0, f64::max);
            times.extend((0..=end.ceil() as usize).map(|s| s as f64));
            for t in times {
                let (Some(p), Some(q)) = (position_at(a, t), position_at(b, t)) else { continue };
                let (h, v) = ((p[0] - q[0]).hypot(p[1] - q[1]), (p[2] - q[2]).abs());
                closest = closest.min((h / 300.0).max(v / 100.0));
                assert!(h >= 300.0 - 1e-6 || v >= 100.0 - 1e-6, "{} and {} at t = {t} s: {h} m, {v} m", a.id, b.id);
            }
        }
    }
    closest
}
