//! The fleet in a layered wind (docs/model.md, "Wind"): every leg of every planned
//! track is flown at its track's airspeed once the wind (interpolated here by the
//! test's own rule) is taken out of its ground velocity; the turn radius is the one
//! of the largest ground speed; an early UAV's holding laps are the wind's; a wind
//! of speed 0 at every layer plans as no wind; a wind a UAV cannot fly against is
//! refused naming it.

use serde_json::{Value, json};
use uav_planner::planning::coordination::CoordinationState;
use uav_planner::planning::mission::{Mission, turn_radius_m};
use uav_planner::planning::{Grid, PlanError, PlanOptions, PlanResult, Point2, RunControl, plan_mission};

/// A 10 x 10 km terrain of 50 m cells: flat at 100 m with a 400 m hill in the
/// south-east quarter (the tracks climb into the upper layer over it).
fn terrain() -> Grid {
    let (n, d) = (200usize, 50.0);
    let heights = (0..n * n)
        .map(|i| {
            let (x, y) = ((i % n) as f64 * d, (i / n) as f64 * d);
            let r2 = (x - 7500.0).powi(2) + (y - 4500.0).powi(2);
            100.0 + 400.0 * (-r2 / (2.0 * 800.0f64.powi(2))).exp()
        })
        .collect();
    Grid::new(n, n, d, d, Point2::new(0.0, 0.0), heights).unwrap()
}

/// The layers: 6 m/s from the west at 150 m, 16 m/s from the south at 450 m.
const LAYERS: [(f64, f64, f64); 2] = [(150.0, 6.0, 270.0), (450.0, 16.0, 180.0)];

/// The two UAVs in `wind` (`null`: a mission without the field).
fn mission(wind: Value) -> Mission {
    let mut m = json!({
        "target": {"x": 9000.0, "y": 5000.0},
        "uavs": [{"id": "near", "start": {"x": 6000.0, "y": 5500.0}, "speed_mps": {"min": 25.0, "max": 35.0}},
                 {"id": "far", "start": {"x": 500.0, "y": 4500.0}, "speed_mps": {"min": 25.0, "max": 35.0}}],
        "planner": {"algorithm": "astar"},
        "wind": wind
    });
    if m["wind"].is_null() {
        m.as_object_mut().unwrap().remove("wind");
    }
    serde_json::from_value(m).unwrap()
}

fn layered() -> Value {
    let layers: Vec<Value> =
        LAYERS.iter().map(|(z, v, from)| json!({"altitude_m": z, "speed_mps": v, "from_deg": from})).collect();
    json!({ "layers": layers })
}

fn plan(m: &Mission) -> Result<PlanResult, PlanError> {
    plan_mission(&terrain(), m, &PlanOptions::default(), &RunControl::unattended())
}

/// The test's own wind at altitude `z`: `[east, north]` of each layer (blowing
/// towards `from + 180`), linear between them, constant beyond.
fn wind_at(z: f64) -> [f64; 2] {
    let vector = |(_, v, from): (f64, f64, f64)| {
        let a = f64::to_radians(from + 180.0);
        [v * a.sin(), v * a.cos()]
    };
    let (lo, hi) = (LAYERS[0], LAYERS[1]);
    let u = ((z - lo.0) / (hi.0 - lo.0)).clamp(0.0, 1.0);
    let (a, b) = (vector(lo), vector(hi));
    [a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1])]
}

#[test]
fn every_leg_is_flown_at_the_airspeed_in_the_layered_wind() {
    let r = plan(&mission(layered())).unwrap();
    assert_eq!(r.coordination.state, CoordinationState::Simultaneous, "{:#?}", r.coordination);
    let mut climbed = false;
    for t in &r.tracks {
        assert!((25.0..=35.0).contains(&t.speed_mps), "{}: {}", t.uav_id, t.speed_mps);
        let hold_at = t.holding.map(|h| (h.at_point, h.hold_s));
        for (i, w) in t.points.windows(2).enumerate() {
            let d = [w[1].x - w[0].x, w[1].y - w[0].y, w[1].z - w[0].z];
            let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            if len == 0.0 {
                continue;
            }
            let hold = hold_at.filter(|h| h.0 == i).map_or(0.0, |h| h.1);
            let dt = w[1].t_s - w[0].t_s - hold;
            let wind = wind_at(0.5 * (w[0].z + w[1].z));
            let air = ((d[0] / dt - wind[0]).powi(2) + (d[1] / dt - wind[1]).powi(2) + (d[2] / dt).powi(2)).sqrt();
            assert!((air - t.speed_mps).abs() < 1e-6 * t.speed_mps, "{} leg {i}: airspeed {air}", t.uav_id);
            climbed |= w[0].z > 300.0;
        }
        // Turns planned for 35 m/s plus the strongest layer's 16 m/s.
        assert!((t.turn_radius_m - turn_radius_m(51.0, 30.0, None)).abs() < 1e-9, "{}", t.turn_radius_m);
        let last = t.points.last().unwrap().t_s;
        assert!((last - r.coordination.arrivals[0].arrival_time_s.unwrap()).abs() < 1e-6);
    }
    assert!(climbed, "some leg flies in the upper layer");
    // The near UAV waits on an orbit whose laps are the wind's (longer than in calm air).
    let h = r.tracks[0].holding.expect("the near UAV holds");
    let lap = h.lap_s.expect("a lap in wind");
    assert!((h.hold_s - f64::from(h.laps) * lap).abs() < 1e-9 * h.hold_s);
    assert!(lap > std::f64::consts::TAU * h.radius_m / h.speed_mps, "{h:?}");
    assert!((h.radius_m - turn_radius_m(25.0 + 16.0, 30.0, None)).abs() < 1e-9, "{h:?}");
}

#[test]
fn a_layered_wind_of_speed_zero_plans_as_no_wind() {
    let calm = plan(&mission(Value::Null)).unwrap();
    let zero = json!({"layers": [{"altitude_m": 0.0, "speed_mps": 0.0, "from_deg": 90.0},
                                 {"altitude_m": 900.0, "speed_mps": 0.0, "from_deg": 10.0}]});
    let still = plan(&mission(zero)).unwrap();
    assert_eq!(serde_json::to_vec(&calm).unwrap(), serde_json::to_vec(&still).unwrap());
    assert!(calm.tracks[0].points.iter().all(|p| p.groundspeed_mps.is_none()));
}

#[test]
fn a_wind_a_uav_cannot_fly_against_is_refused_naming_it() {
    let strong = json!({"layers": [{"altitude_m": 150.0, "speed_mps": 6.0, "from_deg": 0.0},
                                   {"altitude_m": 450.0, "speed_mps": 25.0, "from_deg": 0.0}]});
    match plan(&mission(strong)) {
        Err(PlanError::Invalid(f)) => {
            assert_eq!(f.field, "wind.layers[1].speed_mps");
            assert!(f.reason.contains("'near'"), "{f}");
        }
        other => panic!("expected the wind refused, got {other:?}"),
    }
}
