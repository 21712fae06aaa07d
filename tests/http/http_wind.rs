//! Wind over HTTP (docs/model.md, "Wind"): the three-UAV ridge mission on the real
//! DEM fixture in a 12 m/s wind, checked from the result's own points (the
//! airspeed of every leg, the bank of every turn, the common arrival), a calm wind
//! given explicitly planning byte for byte as no wind, and the wind's 422s.

use crate::support;

use reqwest::StatusCode;
use serde_json::{Value, json};
use support::{TestServer, example, problem, root};

/// The WGS 84 semi-major axis and first eccentricity squared (the test's own
/// copy: the oracle of the grid convergence must not be the code's).
const A: f64 = 6_378_137.0;
const E2: f64 = 6.694_379_990_14e-3;
const G: f64 = 9.80665;

/// Uploads the ridge fixture; returns its terrain id.
async fn ridge(s: &TestServer) -> Value {
    let dem = std::fs::read(root().join("tests/fixtures/dem/ridge-utm.tif")).unwrap();
    let r = s.client.post(s.url("/v1/terrains?name=ridge")).body(dem).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::CREATED);
    r.json::<Value>().await.unwrap()["id"].clone()
}

/// Plans `mission` and returns the finished job's result.
async fn plan(s: &TestServer, mission: &Value) -> Value {
    let id = s.submit(mission).await;
    let job = s.wait_done(&id).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    job["result"].clone()
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// The grid bearing of true north, radians, measured from the track points' own
/// planar and WGS 84 positions: over each leg, its grid bearing less its true
/// bearing (a short leg's, from the ellipsoid's radii of curvature), averaged.
fn convergence_rad(tracks: &[Value]) -> f64 {
    let (mut sum, mut n) = (0.0, 0);
    for t in tracks {
        for w in t["points"].as_array().unwrap().windows(2) {
            let (dx, dy) = (f(&w[1]["x"]) - f(&w[0]["x"]), f(&w[1]["y"]) - f(&w[0]["y"]));
            if dx.hypot(dy) < 20.0 {
                continue;
            }
            let lat = 0.5 * (f(&w[0]["lat"]) + f(&w[1]["lat"])).to_radians();
            let s = 1.0 - E2 * lat.sin().powi(2);
            let (m, prime) = (A * (1.0 - E2) / s.powf(1.5), A / s.sqrt());
            let north = (f(&w[1]["lat"]) - f(&w[0]["lat"])).to_radians() * m;
            let east = (f(&w[1]["lon"]) - f(&w[0]["lon"])).to_radians() * prime * lat.cos();
            let mut d = dx.atan2(dy) - east.atan2(north);
            d = (d + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
            sum += d;
            n += 1;
        }
    }
    sum / f64::from(n)
}

/// Checks every leg's airspeed (ground velocity from consecutive points less the
/// wind, turned to grid north by the measured convergence) against the UAV's
/// range and its track's airspeed, and every turn's bank (ground speed squared
/// over the radius of the circle through three consecutive points) against 30
/// degrees. Returns the largest bank seen, degrees (printed with the figures the
/// wind table of docs/model.md gives).
pub(crate) fn check_legs_and_turns(result: &Value, speed_range: (f64, f64), wind_mps: f64, from_deg: f64) -> f64 {
    let tracks = result["tracks"].as_array().unwrap();
    let gamma = convergence_rad(tracks);
    let from = from_deg.to_radians() + gamma;
    let wind = [-wind_mps * from.sin(), -wind_mps * from.cos()];
    let mut steepest = 0.0_f64;
    for t in tracks {
        let id = &t["uav_id"];
        let pts = t["points"].as_array().unwrap();
        let holding_at = t["holding"]["at_point"].as_u64().map(|i| i as usize);
        let airspeed = f(&t["speed_mps"]);
        assert!(airspeed >= speed_range.0 - 1e-9 && airspeed <= speed_range.1 + 1e-9, "{id}: {airspeed}");
        let mut ground = vec![f64::NAN; pts.len()];
        for i in 0..pts.len() - 1 {
            let (p, q) = (&pts[i], &pts[i + 1]);
            let d = [f(&q["x"]) - f(&p["x"]), f(&q["y"]) - f(&p["y"]), f(&q["z"]) - f(&p["z"])];
            let dt = f(&q["t_s"]) - f(&p["t_s"]) - if holding_at == Some(i) { f(&t["holding"]["hold_s"]) } else { 0.0 };
            let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            if len < 1e-6 {
                continue;
            }
            assert!(dt > 0.0, "{id} leg {i}: {dt} s");
            let v = [d[0] / dt, d[1] / dt, d[2] / dt];
            ground[i] = len / dt;
            let air = ((v[0] - wind[0]).powi(2) + (v[1] - wind[1]).powi(2) + v[2] * v[2]).sqrt();
            assert!(air >= speed_range.0 - 0.01 && air <= speed_range.1 + 0.01, "{id} leg {i}: airspeed {air}");
            assert!((air - airspeed).abs() < 0.01, "{id} leg {i}: airspeed {air}, the track's {airspeed}");
            let reported = f(&p["groundspeed_mps"]);
            assert!((reported - ground[i]).abs() < 1e-6 * reported, "{id} leg {i}: {reported} vs {}", ground[i]);
        }
        for i in 1..pts.len() - 1 {
            let xy = |k: usize| [f(&pts[k]["x"]), f(&pts[k]["y"])];
            let (a, b, c) = (xy(i - 1), xy(i), xy(i + 1));
            let (ab, bc, ca) =
                ((b[0] - a[0]).hypot(b[1] - a[1]), (c[0] - b[0]).hypot(c[1] - b[1]), (a[0] - c[0]).hypot(a[1] - c[1]));
            let cross = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
            if cross.abs() < 1e-9 * ab * bc || ab < 1e-6 || bc < 1e-6 {
                continue;
            }
            let radius = ab * bc * ca / (2.0 * cross.abs());
            let g = ground[i - 1].max(ground[i]);
            if !g.is_finite() {
                continue;
            }
            let bank = (g * g / (G * radius)).atan().to_degrees();
            steepest = steepest.max(bank);
            assert!(bank <= 30.0 + 0.05, "{id} at point {i}: {bank} degrees at {g} m/s on a radius of {radius} m");
        }
    }
    let arrivals: Vec<f64> =
        tracks.iter().map(|t| f(&t["points"].as_array().unwrap().last().unwrap()["t_s"])).collect();
    let (lo, hi) = arrivals.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), t| (l.min(*t), h.max(*t)));
    assert!(hi - lo <= 0.5, "arrivals {arrivals:?}");
    eprintln!("wind from {from_deg}: arrivals {arrivals:?}, steepest bank {steepest:.1} degrees");
    steepest
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_ridge_mission_in_a_12_mps_wind_flies_every_leg_at_its_airspeed_and_every_turn_within_the_bank() {
    let s = TestServer::start(|_| {}).await;
    let terrain = ridge(&s).await;
    let mut mission = example("ridge-3uav.json").unwrap();
    mission["terrain_id"] = terrain;
    let calm = plan(&s, &mission).await;
    // From 060 a headwind on the north-east-bound tracks, from 240 a tailwind: the
    // turns then fly at up to 47 m/s over the ground.
    for from_deg in [60.0, 240.0] {
        mission["wind"] = json!({"speed_mps": 12.0, "from_deg": from_deg});
        let windy = plan(&s, &mission).await;
        assert_eq!(windy["coordination"]["state"], "simultaneous", "{}", windy["coordination"]);
        let bank = check_legs_and_turns(&windy, (25.0, 35.0), 12.0, from_deg);
        assert!(bank > 5.0, "the track turns: {bank}");
        // The arrivals are airspeeds in range, and the wind moved the common arrival.
        let at = |r: &Value| f(&r["coordination"]["arrivals"][0]["arrival_time_s"]);
        for a in windy["coordination"]["arrivals"].as_array().unwrap() {
            let v = f(&a["speed_mps"]);
            assert!((25.0..=35.0).contains(&v), "{a}");
        }
        assert!((at(&windy) - at(&calm)).abs() > 20.0, "calm {} s, wind {} s", at(&calm), at(&windy));
    }
    // The calm plan has no ground speeds, the windy one one per point.
    assert!(calm["tracks"][0]["points"][0].get("groundspeed_mps").is_none());
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_calm_wind_given_explicitly_plans_byte_for_byte_as_no_wind() {
    let s = TestServer::start(|_| {}).await;
    let terrain = ridge(&s).await;
    let mut mission = example("ridge-3uav.json").unwrap();
    mission["terrain_id"] = terrain;
    let none = plan(&s, &mission).await;
    mission["wind"] = json!({"speed_mps": 0.0, "from_deg": 0.0});
    let zero = plan(&s, &mission).await;
    mission["wind"] = json!({"speed_mps": 0.0, "from_deg": 200.0, "layers": []});
    let zero_from_elsewhere = plan(&s, &mission).await;
    let bytes = |v: &Value| serde_json::to_vec(v).unwrap();
    assert_eq!(bytes(&none), bytes(&zero));
    assert_eq!(bytes(&none), bytes(&zero_from_elsewhere));
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_wind_out_of_range_or_too_strong_for_a_uav_is_a_422_naming_the_field() {
    let s = TestServer::start(|_| {}).await;
    let terrain = ridge(&s).await;
    let mut mission = example("ridge-3uav.json").unwrap();
    mission["terrain_id"] = terrain;
    let cases = [
        (json!({"speed_mps": -1.0, "from_deg": 0.0}), "wind.speed_mps"),
        (json!({"speed_mps": 61.0, "from_deg": 0.0}), "wind.speed_mps"),
        (json!({"speed_mps": 5.0, "from_deg": 361.0}), "wind.from_deg"),
        (json!({"speed_mps": 25.0, "from_deg": 10.0}), "wind.speed_mps"),
        (
            json!({"layers": [{"altitude_m": 500.0, "speed_mps": 5.0, "from_deg": 0.0},
                           {"altitude_m": 400.0, "speed_mps": 5.0, "from_deg": 0.0}]}),
            "wind.layers[1].altitude_m",
        ),
        (
            json!({"layers": [{"altitude_m": 500.0, "speed_mps": 5.0, "from_deg": 0.0},
                           {"altitude_m": 900.0, "speed_mps": 26.0, "from_deg": 0.0}]}),
            "wind.layers[1].speed_mps",
        ),
        (
            json!({"speed_mps": 3.0, "layers": [{"altitude_m": 500.0, "speed_mps": 5.0, "from_deg": 0.0}]}),
            "wind.speed_mps",
        ),
        (json!({"speed_mps": 3.0, "from_deg": 0.0, "gusts": 9}), "wind"),
        (json!({"speed_mps": "fast", "from_deg": 0.0}), "wind.speed_mps"),
    ];
    for (wind, field) in cases {
        mission["wind"] = wind.clone();
        let (st, body) = s.post_json("/v1/missions", &mission).await;
        assert_eq!(st, StatusCode::UNPROCESSABLE_ENTITY, "{wind}: {body}");
        problem(&body, 422, body["code"].as_str().unwrap());
        assert!(body["field"].as_str().unwrap().starts_with(field), "{wind}: {body}");
    }
    // The too-strong wind names the UAV it stops.
    mission["wind"] = json!({"speed_mps": 25.0, "from_deg": 10.0});
    let (_, body) = s.post_json("/v1/missions", &mission).await;
    assert!(body["detail"].as_str().unwrap().contains("'uav-1'"), "{body}");
    s.stop().await;
}
