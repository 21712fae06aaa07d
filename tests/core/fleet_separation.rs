//! Separation of the fleet along the timed tracks (docs/spec.md §9): every pair
//! is separated at every instant (checked here independently, every second and at
//! every track point), or the state is infeasible naming the pair; sequential
//! arrivals keep the interval minimum; launch delays, altitude layers and
//! re-planning show up as resolution steps when they are what works; the route
//! chords the exports fly are separated too; every constraint report is made at
//! the speed flown.

use serde_json::{Value, json};
use uav_planner::planning::coordination::{ConflictKind, CoordinationState, ResolutionAction};
use uav_planner::planning::mission::{Mission, NoFlyZone, Xy, turn_radius_m};
use uav_planner::planning::result::{PlanResult, Track};
use uav_planner::planning::{Grid, PlanOptions, PlanningSpace, Point2, RunControl, build_space_with, plan_mission};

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

/// Position by linear interpolation of timed positions `[x, y, z, t]`; `None`
/// outside launch..arrival.
fn position(ps: &[[f64; 4]], at: f64) -> Option<[f64; 3]> {
    let (first, last) = (ps.first()?, ps.last()?);
    if at < first[3] || at > last[3] {
        return None;
    }
    let i = ps.iter().position(|p| p[3] >= at)?;
    if i == 0 {
        return Some([first[0], first[1], first[2]]);
    }
    let (p, q) = (&ps[i - 1], &ps[i]);
    let u = if q[3] > p[3] { (at - p[3]) / (q[3] - p[3]) } else { 1.0 };
    Some([p[0] + u * (q[0] - p[0]), p[1] + u * (q[1] - p[1]), p[2] + u * (q[2] - p[2])])
}

/// The timed track points of a track. Holding is not used in these missions (asserted).
fn dense(t: &Track) -> Vec<[f64; 4]> {
    assert!(t.holding.is_none());
    t.points.iter().map(|p| [p.x, p.y, p.z, p.t_s]).collect()
}

/// The timed route points of a track (the exports fly straight between them).
fn route(t: &Track) -> Vec<[f64; 4]> {
    assert!(t.holding.is_none());
    t.route.iter().map(|p| [p.x, p.y, p.z, p.t_s]).collect()
}

/// The pairs (by id) closer than the separation at some sampled instant, along
/// the track points or along the route chords.
fn conflicting_pairs(r: &PlanResult, m: &Mission) -> Vec<[String; 2]> {
    let mut out = Vec::new();
    for (i, a) in r.tracks.iter().enumerate() {
        for b in &r.tracks[i + 1..] {
            let lost = [dense, route].iter().any(|way| in_conflict(&way(a), &way(b), m));
            if lost {
                out.push([a.uav_id.clone(), b.uav_id.clone()]);
            }
        }
    }
    out
}

/// Whether two timed position lists come closer than the separation at some
/// instant (their own times and every second).
fn in_conflict(a: &[[f64; 4]], b: &[[f64; 4]], m: &Mission) -> bool {
    let sep = m.coordination.separation;
    let mut times: Vec<f64> = a.iter().chain(b).map(|p| p[3]).collect();
    let end = a.last().unwrap()[3].max(b.last().unwrap()[3]);
    times.extend((0..=end.ceil() as usize).map(|s| s as f64));
    times.iter().any(|&t| match (position(a, t), position(b, t)) {
        (Some(p), Some(q)) => {
            let h = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt();
            h < sep.horizontal_m - 1e-6 && (p[2] - q[2]).abs() < sep.vertical_m - 1e-6
        }
        _ => false,
    })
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

/// "b" is overtaken by the faster "a" on the same line, far from the target and
/// from b's start; b's window leaves a few seconds of launch delay (too few: a
/// still catches it in the air) and `max_altitude_m` leaves no room for a layer.
fn overtaking(target_x: f64) -> Mission {
    let mut a = uav("a", 500.0, 5000.0);
    a["speed_mps"] = json!({"min": 140.0, "max": 150.0});
    let mut b = uav("b", 4500.0, 5000.0);
    b["speed_mps"] = json!({"min": 30.0, "max": 35.0});
    let extra = json!({
        "coordination": {"holding": "none", "interval_s": {"min": 94.0, "max": 100.0}},
        "constraints": {"max_altitude_m": 180.0}
    });
    let mut m = mission(json!([a, b]), extra);
    m.target.x = target_x;
    m
}

#[test]
fn a_detour_separates_uavs_that_neither_a_delay_nor_a_layer_can() {
    let m = overtaking(9500.0);
    let r = plan(&m);
    let steps = &r.coordination.resolution;
    assert_ne!(r.coordination.state, CoordinationState::Infeasible, "{:#?}", r.coordination);
    assert_separated_or_named(&r, &m);
    let replans: Vec<_> = steps.iter().filter(|s| s.action == ResolutionAction::Replan).collect();
    assert_eq!(replans.len(), 1, "{steps:?}");
    assert_eq!((replans[0].uav_id.as_str(), replans[0].from_uav_id.as_deref()), ("b", Some("a")));
    assert!(!steps.iter().any(|s| s.action == ResolutionAction::AltitudeLayer), "{steps:?}");
    // The detour leaves the line a flies and is longer; b keeps its window.
    let b = &r.tracks[1];
    let off = b.points.iter().map(|p| (p.y - 5000.0).abs()).fold(0.0, f64::max);
    assert!(off >= m.coordination.separation.horizontal_m, "b strays {off} m from a's line");
    // The amount is what the detour added to b's first track, which is b's track
    // planned alone (the grid A* is deterministic and plans each UAV on its own).
    let mut alone = m.clone();
    alone.uavs.retain(|u| u.id == "b");
    let first = &plan(&alone).tracks[0];
    assert!(first.length_m >= 5000.0 - 1e-6 && b.length_m > first.length_m);
    assert!(
        (replans[0].amount - (b.length_m - first.length_m)).abs() < 1e-6,
        "{} vs {}",
        replans[0].amount,
        b.length_m - first.length_m
    );
    let arrival = b.points.last().unwrap().t_s;
    let (lo, hi) = (b.length_m / 35.0, b.length_m / 30.0);
    assert!(arrival >= b.launch_time_s + lo - 1e-6 && arrival <= b.launch_time_s + hi + 1e-6, "{arrival}");
    assert!(b.speed_mps >= 30.0 - 1e-9 && b.speed_mps <= 35.0 + 1e-9);
}

#[test]
fn a_conflict_at_the_common_target_is_not_replanned_and_is_named() {
    // Two UAVs arriving together from west and south: no layer fits under
    // max_altitude_m, no delay keeps them apart, and a detour cannot move the target.
    let extra = json!({"constraints": {"max_altitude_m": 180.0}});
    let m = mission(json!([uav("w", 1000.0, 5000.0), uav("s", 5000.0, 1000.0)]), extra);
    let r = plan(&m);
    assert_eq!(r.coordination.state, CoordinationState::Infeasible, "{:#?}", r.coordination);
    assert_separated_or_named(&r, &m);
    assert!(!r.coordination.resolution.iter().any(|s| s.action == ResolutionAction::Replan));
    let lost: Vec<_> = r.coordination.conflicts.iter().filter(|c| c.kind == ConflictKind::LossOfSeparation).collect();
    assert_eq!(lost.len(), 1, "{:?}", r.coordination.conflicts);
    assert!(lost[0].detail.contains("common target"), "{}", lost[0].detail);
}

#[test]
fn every_pair_given_up_at_the_common_target_is_tried_and_named() {
    // Three UAVs arriving together from west, south and east under a ceiling no
    // layer fits below: each pair meets at the target, none can be separated, and
    // each must have been tried (a pair given up does not stop the others'), so
    // each conflict says why, not only that it is "not resolved".
    let extra = json!({"constraints": {"max_altitude_m": 180.0}});
    let uavs = json!([uav("w", 1000.0, 5000.0), uav("s", 5000.0, 1000.0), uav("e", 9000.0, 5000.0)]);
    let m = mission(uavs, extra);
    let r = plan(&m);
    assert_eq!(r.coordination.state, CoordinationState::Infeasible, "{:#?}", r.coordination);
    assert_separated_or_named(&r, &m);
    let lost: Vec<_> = r.coordination.conflicts.iter().filter(|c| c.kind == ConflictKind::LossOfSeparation).collect();
    assert_eq!(lost.len(), 3, "{:?}", r.coordination.conflicts);
    for c in lost {
        assert!(c.detail.contains("common target"), "{:?}: {}", c.uav_ids, c.detail);
    }
}

#[test]
fn every_report_has_the_radius_limit_of_the_speed_flown() {
    // Sequential from opposite sides: no conflict, so no layer; the speeds flown
    // differ from the maximum the tracks were smoothed at.
    let at = |id: &str, x: f64, v: (f64, f64)| {
        let mut u = uav(id, x, 5000.0);
        u["speed_mps"] = json!({"min": v.0, "max": v.1});
        u
    };
    let uavs = json!([at("w", 1000.0, (100.0, 150.0)), at("e", 8000.0, (25.0, 35.0))]);
    let m = mission(uavs, json!({"coordination": {"holding": "none"}}));
    let r = plan(&m);
    assert!(r.coordination.resolution.is_empty(), "{:?}", r.coordination.resolution);
    let c = &m.constraints;
    let mut slower = 0;
    for (t, u) in r.tracks.iter().zip(&m.uavs) {
        let limit = t.constraints.checks.iter().find(|k| k.constraint == "turn_radius").and_then(|k| k.limit);
        let expected = turn_radius_m(t.speed_mps, c.max_bank_deg, c.min_turn_radius_m);
        assert!((limit.unwrap() - expected).abs() < 1e-9, "{}: {limit:?} vs {expected}", t.uav_id);
        slower += usize::from(t.speed_mps < u.speed_mps.max - 1e-6);
    }
    assert!(slower > 0, "some UAV flies below its maximum: {:?}", r.coordination.arrivals);
}

/// A rolling terrain of `n x n` cells of 30 m.
fn rolling(n: usize) -> Grid {
    let z = (0..n * n).map(|i| 200.0 + 80.0 * ((i % n) as f64 / 37.0).sin() * ((i / n) as f64 / 53.0).cos()).collect();
    Grid::new(n, n, 30.0, 30.0, Point2::new(0.0, 0.0), z).unwrap()
}

fn zones(n: usize) -> Vec<NoFlyZone> {
    (0..40).map(|i| NoFlyZone::circle(Xy { x: 200.0 + i as f64 * n as f64 * 0.6, y: n as f64 * 15.0 }, 330.0)).collect()
}

#[test]
fn the_surface_with_extra_zones_is_the_one_built_with_them() {
    let (g, n) = (rolling(120), 120);
    let m = mission(
        json!([uav("a", 100.0, 100.0)]),
        json!({"threats": [{"center": {"x": 1800.0, "y": 1800.0}, "radius_m": 500.0}]}),
    );
    let ctl = RunControl::unattended();
    let space = build_space_with(&g, &m, &ctl).unwrap();
    let mut with = m.clone();
    with.no_fly_zones = zones(n);
    let rebuilt = build_space_with(&g, &with, &ctl).unwrap();
    let copied = space.surface.with_no_fly(&with.no_fly_zones, &ctl).unwrap();
    assert_eq!(copied.values(), rebuilt.surface.values());
    assert_eq!(copied.passable(), rebuilt.surface.passable());
    assert!(copied.passable().iter().filter(|p| !**p).count() > 100);
    assert!(space.surface.passable().iter().all(|p| *p));
    // The profile (which skips the mask walk on a fully passable surface) sees the zones.
    let (a, b) = (Point2::new(0.0, n as f64 * 15.0), Point2::new(n as f64 * 30.0 - 1.0, n as f64 * 15.0));
    assert_eq!(copied.profile(a, b).1, rebuilt.surface.profile(a, b).1);
    assert!(copied.profile(a, b).1 > 0);
}

/// The cost of the ways to add the re-planning obstacles, on a 2,520 x 2,520-cell
/// terrain: `cargo test --test core obstacle_costs -- --ignored --nocapture`.
#[test]
#[ignore = "a measurement, run by hand"]
fn obstacle_costs() {
    let n = 2520;
    let g = rolling(n);
    let m = mission(
        json!([uav("a", 100.0, 100.0)]),
        json!({"threats": [{"center": {"x": 30000.0, "y": 30000.0}, "radius_m": 5000.0}]}),
    );
    let ctl = RunControl::unattended();
    let t0 = std::time::Instant::now();
    let space = build_space_with(&g, &m, &ctl).unwrap();
    let full = t0.elapsed();
    let mut with = m.clone();
    with.no_fly_zones = zones(n);
    let t1 = std::time::Instant::now();
    let _ = build_space_with(&g, &with, &ctl).unwrap();
    let rebuilt = t1.elapsed();
    let t2 = std::time::Instant::now();
    let s = space.surface.with_no_fly(&with.no_fly_zones, &ctl).unwrap();
    let copied = t2.elapsed();
    let t3 = std::time::Instant::now();
    let _blocked = PlanningSpace::new(s, space.threats.clone(), space.beta);
    let wrapped = t3.elapsed();
    println!(
        "build_space_with {full:?}; again with 40 discs {rebuilt:?}; Surface::with_no_fly {copied:?} + PlanningSpace::new {wrapped:?}"
    );
}
