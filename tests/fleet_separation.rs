//! Separation of the fleet along the timed tracks (issue 10, item 5): every pair
//! is separated at every instant (checked here independently, every second and at
//! every track point), or the state is infeasible naming the pair; sequential
//! arrivals keep the interval minimum; launch delays and altitude layers show up
//! as resolution steps when they are what works.

use serde_json::{Value, json};
use uav_planner::planning::coordination::{ConflictKind, CoordinationState, ResolutionAction};
use uav_planner::planning::mission::Mission;
use uav_planner::planning::result::{PlanResult, Track};
use uav_planner::planning::{Grid, PlanOptions, Point2, RunControl, plan_mission};

/// A flat 10 x 10 km terrain of 50 m cells at 100 m.
fn flat() -> Grid {
    Grid::new(200, 200, 50.0, 50.0, Point2::new(0.0, 0.0), vec![100.0; 200 * 200]).unwrap()
}

fn mission(uavs: Value, extra: Value) -> Mission {
    let mut m = json!({"target": {"x": 5000.0, "y": 5000.0}, "uavs": uavs, "planner": {"algorithm": "astar"}});
    for (k, v) in extra.as_object().unwrap() {
        m[k] = v.clone();
    }
    serde_json::from_value(m).unwrap()
}

fn plan(m: &Mission) -> PlanResult {
    plan_mission(&flat(), m, &PlanOptions::default(), &RunControl::unattended()).unwrap()
}

/// Position by linear interpolation of the track points' `t_s`; `None` outside
/// launch..arrival. Holding is not used in these missions (asserted).
fn position(t: &Track, at: f64) -> Option<[f64; 3]> {
    assert!(t.holding.is_none());
    let (first, last) = (t.points.first()?, t.points.last()?);
    if at < first.t_s || at > last.t_s {
        return None;
    }
    let i = t.points.iter().position(|p| p.t_s >= at)?;
    if i == 0 {
        return Some([first.x, first.y, first.z]);
    }
    let (p, q) = (&t.points[i - 1], &t.points[i]);
    let u = if q.t_s > p.t_s { (at - p.t_s) / (q.t_s - p.t_s) } else { 1.0 };
    Some([p.x + u * (q.x - p.x), p.y + u * (q.y - p.y), p.z + u * (q.z - p.z)])
}

/// The pairs (by id) closer than the separation at some sampled instant.
fn conflicting_pairs(r: &PlanResult, m: &Mission) -> Vec<[String; 2]> {
    let sep = m.coordination.separation;
    let mut out = Vec::new();
    for (i, a) in r.tracks.iter().enumerate() {
        for b in &r.tracks[i + 1..] {
            let mut times: Vec<f64> = a.points.iter().chain(&b.points).map(|p| p.t_s).collect();
            let end = a.points.last().unwrap().t_s.max(b.points.last().unwrap().t_s);
            times.extend((0..=end.ceil() as usize).map(|s| s as f64));
            let lost = times.iter().any(|&t| match (position(a, t), position(b, t)) {
                (Some(p), Some(q)) => {
                    let h = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt();
                    h < sep.horizontal_m - 1e-6 && (p[2] - q[2]).abs() < sep.vertical_m - 1e-6
                }
                _ => false,
            });
            if lost {
                out.push([a.uav_id.clone(), b.uav_id.clone()]);
            }
        }
    }
    out
}

/// Every pair is separated, or the state is infeasible with a loss-of-separation
/// conflict naming each pair that is not.
fn assert_separated_or_named(r: &PlanResult, m: &Mission) {
    let lost = conflicting_pairs(r, m);
    if r.coordination.state != CoordinationState::Infeasible {
        assert!(lost.is_empty(), "pairs in conflict: {lost:?}");
    }
    for pair in &lost {
        assert!(
            r.coordination
                .conflicts
                .iter()
                .any(|c| c.kind == ConflictKind::LossOfSeparation && c.uav_ids == pair.to_vec()),
            "{pair:?} is in conflict but not named: {:?}",
            r.coordination.conflicts
        );
    }
    let closest = r.coordination.closest_approach.as_ref().expect("a closest approach for two or more UAVs");
    let ratio = (closest.horizontal_m / m.coordination.separation.horizontal_m)
        .max(closest.vertical_m / m.coordination.separation.vertical_m);
    assert_eq!(ratio >= 1.0 - 1e-9, lost.is_empty(), "closest approach {closest:?}");
}

fn uav(id: &str, x: f64, y: f64) -> Value {
    json!({"id": id, "start": {"x": x, "y": y}})
}

#[test]
fn two_uavs_meeting_at_the_target_are_layered() {
    let m = mission(json!([uav("w", 1000.0, 5000.0), uav("s", 5000.0, 1000.0)]), json!({}));
    let r = plan(&m);
    assert_eq!(r.coordination.state, CoordinationState::Simultaneous, "{:#?}", r.coordination);
    assert_separated_or_named(&r, &m);
    let layers: Vec<_> =
        r.coordination.resolution.iter().filter(|s| s.action == ResolutionAction::AltitudeLayer).collect();
    assert!(!layers.is_empty(), "{:?}", r.coordination.resolution);
    assert!(layers.iter().all(|s| s.amount >= m.coordination.separation.vertical_m));
    // The arrivals are still simultaneous, and the layered track keeps its limits.
    let arrivals: Vec<f64> = r.tracks.iter().map(|t| t.points.last().unwrap().t_s).collect();
    assert!((arrivals[0] - arrivals[1]).abs() < 1e-6, "{arrivals:?}");
    for t in &r.tracks {
        assert!(t.constraints.max_climb_deg <= m.constraints.max_climb_deg + 1e-6, "{}", t.uav_id);
        assert!(t.constraints.max_dive_deg <= m.constraints.max_climb_deg + 1e-6, "{}", t.uav_id);
    }
}

#[test]
fn a_launch_delay_separates_uavs_that_start_side_by_side() {
    // Two UAVs 200 m apart flying parallel; "b" is slower, so it arrives second,
    // at least 30 s later: it can take off later and still be on time.
    let mut b = uav("b", 1000.0, 5100.0);
    b["speed_mps"] = json!({"min": 50.0, "max": 80.0});
    let extra = json!({"coordination": {"interval_s": {"min": 30.0, "max": 600.0}, "holding": "none"}});
    let m = mission(json!([uav("a", 1000.0, 4900.0), b]), extra);
    let r = plan(&m);
    assert_eq!(r.coordination.state, CoordinationState::Sequential, "{:#?}", r.coordination);
    assert_separated_or_named(&r, &m);
    let steps = &r.coordination.resolution;
    assert!(steps.iter().any(|s| s.action == ResolutionAction::LaunchDelay && s.uav_id == "b"), "{steps:?}");
    assert!(r.tracks[1].launch_time_s > 0.0);
    let gap = r.tracks[1].points.last().unwrap().t_s - r.tracks[0].points.last().unwrap().t_s;
    assert!(gap >= 30.0 - 1e-6, "arrivals {gap} s apart");
}

#[test]
fn five_uavs_on_crossing_tracks_are_separated_or_named() {
    // A no-fly zone between the starts and the target bends the tracks so they cross.
    let uavs = json!([
        uav("u1", 500.0, 4000.0),
        uav("u2", 500.0, 6000.0),
        uav("u3", 1500.0, 500.0),
        uav("u4", 1500.0, 9500.0),
        uav("u5", 9500.0, 9000.0)
    ]);
    let extra = json!({"no_fly_zones": [{"center": {"x": 3000.0, "y": 5000.0}, "radius_m": 1200.0}]});
    let m = mission(uavs, extra);
    let r = plan(&m);
    assert_separated_or_named(&r, &m);
}

#[test]
fn sequential_arrivals_keep_the_interval_minimum_and_separation() {
    // Three speed classes from three sides: the windows are disjoint, a common
    // interval works.
    let at = |id: &str, x: f64, y: f64, v: (f64, f64)| {
        let mut u = uav(id, x, y);
        u["speed_mps"] = json!({"min": v.0, "max": v.1});
        u
    };
    let uavs = json!([
        at("fast", 1000.0, 5000.0, (100.0, 150.0)),
        at("mid", 5000.0, 9000.0, (50.0, 70.0)),
        at("slow", 9000.0, 5000.0, (25.0, 35.0))
    ]);
    let m = mission(uavs, json!({"coordination": {"holding": "none"}}));
    let r = plan(&m);
    assert_eq!(r.coordination.state, CoordinationState::Sequential, "{:#?}", r.coordination);
    assert_separated_or_named(&r, &m);
    let min = m.coordination.interval_for(&m.uavs).min;
    let mut arrivals: Vec<f64> = r.tracks.iter().map(|t| t.points.last().unwrap().t_s).collect();
    arrivals.sort_by(f64::total_cmp);
    assert!(arrivals.windows(2).all(|w| w[1] - w[0] >= min - 1e-6), "{arrivals:?} with minimum {min}");
}
