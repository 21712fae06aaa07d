//! Integration tests for arrival-time coordination (docs/spec.md §7): each state,
//! interval bounds, heterogeneous speeds, many UAVs, JSON, and a brute-force
//! oracle on random small cases.

use std::cell::Cell;

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use uav_planner::planning::coordination::{
    ConflictKind, Coordination, CoordinationRequest, CoordinationState, CoordinationUav, Interval, coordinate,
    default_interval, default_speed_range,
};

/// Relative tolerance of the checks (the implementation rounds far tighter).
const REL: f64 = 1e-9;

fn uav(id: &str, l: f64, vmin: f64, vmax: f64) -> CoordinationUav {
    CoordinationUav { id: id.into(), track_length_m: l, speed_mps: Interval { min: vmin, max: vmax } }
}

fn default_uav(id: &str, l: f64) -> CoordinationUav {
    let v = default_speed_range();
    uav(id, l, v.min, v.max)
}

fn req(uavs: Vec<CoordinationUav>, dt_min: f64, dt_max: f64) -> CoordinationRequest {
    CoordinationRequest { uavs, interval_s: Interval { min: dt_min, max: dt_max } }
}

// ---------------------------------------------------------------- oracle ---

/// Windows `(E, T)` in input order.
fn windows(r: &CoordinationRequest) -> Vec<(f64, f64)> {
    r.uavs.iter().map(|u| (u.track_length_m / u.speed_mps.max, u.track_length_m / u.speed_mps.min)).collect()
}

/// Input indices in earliest-arrival order, ties by input order.
fn rank_order(w: &[(f64, f64)]) -> Vec<usize> {
    let mut o: Vec<usize> = (0..w.len()).collect();
    o.sort_by(|&a, &b| w[a].0.total_cmp(&w[b].0));
    o
}

/// The time scale that tolerances are relative to.
fn scale(r: &CoordinationRequest) -> f64 {
    windows(r).iter().map(|w| w.1).fold(r.interval_s.min, f64::max)
}

/// Is `dt` feasible for anchor rank `j` (ranked windows), within `tol` seconds?
fn seq_feasible(ranked: &[(f64, f64)], j: usize, dt: f64, range: Interval, tol: f64) -> bool {
    if dt < range.min - tol || dt > range.max + tol {
        return false;
    }
    let t0 = ranked[j].0;
    ranked.iter().enumerate().all(|(k, &(e, l))| {
        let t = t0 + (k as f64 - j as f64) * dt;
        t >= e - tol && t <= l + tol
    })
}

/// Every breakpoint of anchor `j`'s constraints, plus the range ends.
fn candidates(ranked: &[(f64, f64)], j: usize, range: Interval) -> Vec<f64> {
    let t0 = ranked[j].0;
    let mut c = vec![range.min, range.max];
    for (k, &(e, l)) in ranked.iter().enumerate() {
        if k != j {
            let d = k as f64 - j as f64;
            c.push((e - t0) / d);
            c.push((l - t0) / d);
        }
    }
    c
}

/// Brute force: the smallest feasible dt over all anchors among all breakpoints.
fn oracle_min_dt(r: &CoordinationRequest, tol: f64) -> Option<f64> {
    let w = windows(r);
    let ranked: Vec<_> = rank_order(&w).iter().map(|&i| w[i]).collect();
    (0..ranked.len())
        .flat_map(|j| {
            let ranked = &ranked;
            candidates(ranked, j, r.interval_s)
                .into_iter()
                .filter(move |&dt| seq_feasible(ranked, j, dt, r.interval_s, tol))
        })
        .min_by(f64::total_cmp)
}

fn simultaneous_possible(w: &[(f64, f64)]) -> bool {
    let t = w.iter().map(|w| w.0).fold(0.0, f64::max);
    w.iter().all(|w| t <= w.1)
}

/// Checks every property of `c` against the brute-force oracle; panics otherwise.
fn check(r: &CoordinationRequest, c: &Coordination) {
    let w = windows(r);
    let order = rank_order(&w);
    let ranked: Vec<_> = order.iter().map(|&i| w[i]).collect();
    let s = scale(r);
    let tol = REL * s;
    assert_eq!(c.arrivals.len(), r.uavs.len());
    // Common to every state: input order, ranks, windows, speeds within range.
    for (i, (a, u)) in c.arrivals.iter().zip(&r.uavs).enumerate() {
        assert_eq!(a.uav_id, u.id);
        assert_eq!(order[a.rank - 1], i, "rank of {}", u.id);
        assert_eq!((a.window_s.min, a.window_s.max), w[i]);
        assert_eq!(a.arrival_time_s.is_some(), c.state != CoordinationState::Infeasible);
        if let (Some(t), Some(v)) = (a.arrival_time_s, a.speed_mps) {
            assert!(v >= u.speed_mps.min && v <= u.speed_mps.max, "speed {v}");
            assert!((v - u.track_length_m / t).abs() <= REL * v, "speed {v} != L/t");
            assert!(t >= w[i].0 - tol && t <= w[i].1 + tol, "{t} outside {:?}", w[i]);
        }
    }
    match c.state {
        CoordinationState::Simultaneous => {
            assert!(
                simultaneous_possible(&w) || {
                    // touching windows, accepted up to rounding
                    let t = w.iter().map(|w| w.0).fold(0.0, f64::max);
                    w.iter().all(|w| t <= w.1 + tol)
                }
            );
            assert_eq!(c.interval_s, None);
            assert!(c.conflicts.is_empty());
            let t_star = w.iter().map(|w| w.0).fold(0.0, f64::max);
            for a in &c.arrivals {
                assert_eq!(a.arrival_time_s, Some(t_star));
            }
            // No earlier common time: slightly earlier misses some window.
            let earlier = t_star - 1e-6 * s;
            assert!(w.iter().any(|w| earlier < w.0));
        }
        CoordinationState::Sequential => {
            assert!(!simultaneous_possible(&w));
            assert!(c.conflicts.is_empty());
            let dt = c.interval_s.expect("sequential has dt");
            assert!(dt >= r.interval_s.min && dt <= r.interval_s.max);
            // Arrivals spaced exactly dt in rank order, some UAV at its earliest.
            let times: Vec<f64> = order.iter().map(|&i| c.arrivals[i].arrival_time_s.unwrap()).collect();
            for p in times.windows(2) {
                assert!((p[1] - p[0] - dt).abs() <= tol, "spacing {} != {dt}", p[1] - p[0]);
            }
            assert!(times.iter().zip(&ranked).any(|(t, w)| *t == w.0));
            // The oracle agrees on the minimum...
            let best = oracle_min_dt(r, tol).expect("oracle finds the returned dt");
            assert!((best - dt).abs() <= 1e-6 * s, "oracle {best} vs {dt}");
            // ...and no clearly smaller dt is feasible: every breakpoint and a dense scan.
            let margin = 1e-6 * s;
            for j in 0..ranked.len() {
                for cand in candidates(&ranked, j, r.interval_s) {
                    if cand < dt - margin {
                        assert!(!seq_feasible(&ranked, j, cand, r.interval_s, tol));
                    }
                }
                let lo = r.interval_s.min;
                for step in 0..=400 {
                    let d = lo + (dt - lo) * step as f64 / 400.0;
                    if d < dt - margin {
                        assert!(!seq_feasible(&ranked, j, d, r.interval_s, tol), "dt {d}");
                    }
                }
            }
        }
        CoordinationState::Infeasible => {
            assert!(!simultaneous_possible(&w));
            assert_eq!(c.interval_s, None);
            assert_eq!(oracle_min_dt(r, tol), None, "oracle found a dt");
            // Linear in the UAVs: at most two entries per UAV, three ids each.
            assert!(c.conflicts.len() <= 2 * r.uavs.len(), "{} conflicts", c.conflicts.len());
            assert!(c.conflicts.iter().all(|x| x.uav_ids.len() <= 3));
            // One disjoint-window entry per UAV `a` whose window ends before some
            // other begins, in input order, naming [a, the UAV beginning last] and
            // counting every window beginning after a's ends (brute force).
            let by_id = |id: &str| r.uavs.iter().position(|u| u.id == id).unwrap();
            let last = (0..w.len()).fold(0, |best, i| if w[i].0 > w[best].0 { i } else { best });
            let expected: Vec<(usize, usize)> = (0..w.len())
                .map(|a| (a, (0..w.len()).filter(|&b| w[a].1 < w[b].0).count()))
                .filter(|&(_, later)| later > 0)
                .collect();
            let disjoint: Vec<_> = c.conflicts.iter().filter(|x| x.kind == ConflictKind::DisjointWindows).collect();
            let got: Vec<(usize, usize)> = disjoint.iter().map(|x| (by_id(&x.uav_ids[0]), x.pair_count)).collect();
            assert_eq!(got, expected, "disjoint entries (first UAV, pair count)");
            for x in &disjoint {
                let (a, b) = (by_id(&x.uav_ids[0]), by_id(&x.uav_ids[1]));
                assert_eq!(b, last, "the far end is the UAV whose window begins last");
                assert!(w[a].1 < w[b].0);
            }
            // One anchor entry per rank, anchor first, after the disjoint entries.
            let anchors: Vec<_> = c.conflicts.iter().filter(|x| x.kind == ConflictKind::SequentialAnchor).collect();
            assert_eq!(anchors.len(), r.uavs.len());
            assert!(c.conflicts[..disjoint.len()].iter().all(|x| x.kind == ConflictKind::DisjointWindows));
            for (j, x) in anchors.iter().enumerate() {
                assert_eq!(by_id(&x.uav_ids[0]), order[j]);
                assert_eq!(x.pair_count, 0);
                assert!(!x.detail.is_empty());
            }
        }
    }
}

fn run(r: &CoordinationRequest) -> Coordination {
    let c = coordinate(r).expect("valid request");
    check(r, &c);
    c
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
}

// ------------------------------------------------------------ fixed cases ---

#[test]
fn one_uav_arrives_at_length_over_vmax() {
    let c = run(&req(vec![default_uav("solo", 30_000.0)], 0.0, 600.0));
    assert_eq!(c.state, CoordinationState::Simultaneous);
    assert_eq!(c.arrivals[0].arrival_time_s, Some(200.0));
    assert_eq!(c.arrivals[0].speed_mps, Some(150.0));
    assert_eq!(c.arrivals[0].rank, 1);
}

#[test]
fn equal_lengths_arrive_together_at_full_speed() {
    let uavs = (0..3).map(|i| default_uav(&format!("u{i}"), 12_000.0)).collect();
    let c = run(&req(uavs, 5.0, 600.0));
    assert_eq!(c.state, CoordinationState::Simultaneous);
    for (i, a) in c.arrivals.iter().enumerate() {
        assert_eq!(a.arrival_time_s, Some(80.0));
        assert_eq!(a.speed_mps, Some(150.0));
        assert_eq!(a.rank, i + 1);
    }
}

#[test]
fn overlapping_windows_arrive_at_the_latest_earliest_time() {
    // Windows [80, 120], [100, 150], [90, 135]: t* = 100.
    let c =
        run(&req(vec![default_uav("a", 12_000.0), default_uav("b", 15_000.0), default_uav("c", 13_500.0)], 0.0, 600.0));
    assert_eq!(c.state, CoordinationState::Simultaneous);
    let v: Vec<f64> = c.arrivals.iter().map(|a| a.speed_mps.unwrap()).collect();
    assert_eq!(v, vec![120.0, 150.0, 135.0]);
    let ranks: Vec<usize> = c.arrivals.iter().map(|a| a.rank).collect();
    assert_eq!(ranks, vec![1, 3, 2]);
}

/// Windows [100, 150], [200, 300], [300, 450]. Anchors 1 and 2 need dt = 100;
/// anchor 3 (at 300) allows dt in [75, 100], so dt = 75: arrivals 150, 225, 300.
fn three_staggered(dt_min: f64, dt_max: f64) -> CoordinationRequest {
    req(vec![default_uav("near", 15_000.0), default_uav("far", 45_000.0), default_uav("mid", 30_000.0)], dt_min, dt_max)
}

#[test]
fn sequential_picks_the_anchor_with_the_smallest_dt() {
    let c = run(&three_staggered(0.0, 600.0));
    assert_eq!(c.state, CoordinationState::Sequential);
    assert_eq!(c.interval_s, Some(75.0));
    let t: Vec<f64> = c.arrivals.iter().map(|a| a.arrival_time_s.unwrap()).collect();
    assert_eq!(t, vec![150.0, 300.0, 225.0]);
    let v: Vec<f64> = c.arrivals.iter().map(|a| a.speed_mps.unwrap()).collect();
    assert_eq!(v[0], 100.0);
    assert_eq!(v[1], 150.0);
    assert!(close(v[2], 30_000.0 / 225.0));
    let ranks: Vec<usize> = c.arrivals.iter().map(|a| a.rank).collect();
    assert_eq!(ranks, vec![1, 3, 2]);
}

#[test]
fn dt_min_binds_exactly() {
    let c = run(&three_staggered(90.0, 600.0));
    assert_eq!(c.state, CoordinationState::Sequential);
    assert_eq!(c.interval_s, Some(90.0));
    let t: Vec<f64> = c.arrivals.iter().map(|a| a.arrival_time_s.unwrap()).collect();
    assert_eq!(t, vec![120.0, 300.0, 210.0]);
    // Above anchors 2 and 3's upper end (100) only anchor 1 ("near", dt <= 175) works.
    let c = run(&three_staggered(100.5, 600.0));
    assert_eq!(c.state, CoordinationState::Sequential);
    assert_eq!(c.interval_s, Some(100.5));
    assert_eq!(c.arrivals[0].arrival_time_s, Some(100.0));
    // Above every anchor's upper end nothing works.
    let c = run(&three_staggered(176.0, 600.0));
    assert_eq!(c.state, CoordinationState::Infeasible);
    // One disjoint entry ("near" ends before "mid" and "far" begin), then the
    // anchors: "near" first.
    assert_eq!(c.conflicts[1].kind, ConflictKind::SequentialAnchor);
    assert!(c.conflicts[1].detail.contains("interval_s.min"), "{}", c.conflicts[1].detail);
}

#[test]
fn dt_max_at_the_boundary_and_below() {
    let c = run(&three_staggered(0.0, 75.0));
    assert_eq!(c.state, CoordinationState::Sequential);
    assert_eq!(c.interval_s, Some(75.0));
    // dt would have to exceed dt_max: infeasible, and the conflicts say so.
    let c = run(&three_staggered(0.0, 70.0));
    assert_eq!(c.state, CoordinationState::Infeasible);
    assert!(c.arrivals.iter().all(|a| a.arrival_time_s.is_none() && a.speed_mps.is_none()));
    let anchors: Vec<_> = c.conflicts.iter().filter(|x| x.kind == ConflictKind::SequentialAnchor).collect();
    assert_eq!(anchors.len(), 3);
    assert_eq!(anchors[2].uav_ids[0], "far");
    assert!(anchors[2].detail.contains("interval_s.max"), "{}", anchors[2].detail);
    assert!(anchors[2].detail.contains("dt >= 75.000"), "{}", anchors[2].detail);
    // [near, mid] and [near, far] are disjoint; mid and far touch at 300: one
    // entry for "near", naming "far" (which begins last) and counting both.
    let pairs: Vec<(Vec<String>, usize)> = c
        .conflicts
        .iter()
        .filter(|x| x.kind == ConflictKind::DisjointWindows)
        .map(|x| (x.uav_ids.clone(), x.pair_count))
        .collect();
    assert_eq!(pairs, vec![(vec!["near".to_string(), "far".to_string()], 2)]);
    assert!(c.conflicts[0].detail.contains("and 1 other UAV"), "{}", c.conflicts[0].detail);
}

#[test]
fn narrow_windows_with_uneven_gaps_are_infeasible() {
    // Windows [100, 101], [200, 201], [250, 251]: gaps 100 and 50 cannot be one dt.
    let c = run(&req(
        vec![
            uav("a", 15_000.0, 15_000.0 / 101.0, 150.0),
            uav("b", 30_000.0, 30_000.0 / 201.0, 150.0),
            uav("c", 37_500.0, 37_500.0 / 251.0, 150.0),
        ],
        0.0,
        600.0,
    ));
    assert_eq!(c.state, CoordinationState::Infeasible);
    // Disjoint: a before b and c (one entry, two pairs), b before c (one entry).
    let kinds: Vec<ConflictKind> = c.conflicts.iter().map(|x| x.kind).collect();
    assert_eq!(kinds.len(), 2 + 3);
    assert_eq!((c.conflicts[0].pair_count, c.conflicts[1].pair_count), (2, 1));
    assert_eq!(c.conflicts[0].uav_ids, vec!["a", "c"]);
    assert_eq!(c.conflicts[1].uav_ids, vec!["b", "c"]);
    // Anchor a: rank b pushes dt >= 100 but rank c caps it at 75.5.
    let a = &c.conflicts[2];
    assert_eq!(a.uav_ids, vec!["a", "b", "c"]);
    assert!(a.detail.contains("dt >= 100.000"), "{}", a.detail);
    assert!(a.detail.contains("dt <= 75.500"), "{}", a.detail);
}

#[test]
fn heterogeneous_speed_ranges() {
    // slow [60, 80]: window [250, 333.3]; fast [200, 300]: window [66.7, 100].
    let c = run(&req(vec![uav("slow", 20_000.0, 60.0, 80.0), uav("fast", 20_000.0, 200.0, 300.0)], 0.0, 600.0));
    assert_eq!(c.state, CoordinationState::Sequential);
    // Anchor fast at 66.67 -> dt >= 183.3; anchor slow at 250 -> dt >= 150.
    assert!(close(c.interval_s.unwrap(), 150.0));
    assert_eq!(c.arrivals[0].arrival_time_s, Some(250.0));
    assert!(close(c.arrivals[1].arrival_time_s.unwrap(), 100.0));
    assert_eq!(c.arrivals[1].speed_mps, Some(200.0));
    // Overlapping heterogeneous windows: [100, 200] and [120, 150] -> t* = 120.
    let c = run(&req(vec![uav("x", 20_000.0, 100.0, 200.0), uav("y", 18_000.0, 120.0, 150.0)], 0.0, 600.0));
    assert_eq!(c.state, CoordinationState::Simultaneous);
    assert_eq!(c.arrivals[0].arrival_time_s, Some(120.0));
    assert!(close(c.arrivals[0].speed_mps.unwrap(), 20_000.0 / 120.0));
}

#[test]
fn ten_uavs() {
    // Windows [100 k, 150 k] for k = 1..=10, listed in reverse: sequential.
    let uavs: Vec<_> = (1..=10).rev().map(|k| default_uav(&format!("u{k}"), 15_000.0 * k as f64)).collect();
    let c = run(&req(uavs.clone(), 0.0, 600.0));
    assert_eq!(c.state, CoordinationState::Sequential);
    for (i, a) in c.arrivals.iter().enumerate() {
        assert_eq!(a.rank, 10 - i);
    }
    // Windows [100k, 150k]: anchor k=10 at 1000 needs 1000 - 9dt <= 150 -> dt >= 94.4;
    // the best anchor's exact minimum is confirmed by the oracle in `check`.
    let dt = c.interval_s.unwrap();
    assert!(dt > 0.0 && dt <= 100.0);
    // The same fleet with a cap below that minimum is infeasible.
    let c = run(&req(uavs, 0.0, dt * 0.99));
    assert_eq!(c.state, CoordinationState::Infeasible);
    // Ten nearly equal tracks: simultaneous.
    let uavs = (0..10).map(|k| default_uav(&format!("s{k}"), 30_000.0 + 500.0 * k as f64)).collect();
    let c = run(&req(uavs, 0.0, 600.0));
    assert_eq!(c.state, CoordinationState::Simultaneous);
    assert_eq!(c.arrivals[9].arrival_time_s, Some(34_500.0 / 150.0));
}

#[test]
fn result_does_not_depend_on_input_order() {
    let base = three_staggered(0.0, 600.0);
    let a = run(&base);
    let mut rev = base.clone();
    rev.uavs.reverse();
    let b = run(&rev);
    assert_eq!(a.interval_s, b.interval_s);
    for x in &a.arrivals {
        let y = b.arrivals.iter().find(|y| y.uav_id == x.uav_id).unwrap();
        assert_eq!(x, y);
    }
}

#[test]
fn invalid_input_names_the_field() {
    let mut r = three_staggered(0.0, 600.0);
    r.uavs[2].speed_mps.min = 0.0;
    let e = coordinate(&r).unwrap_err();
    assert_eq!(e.field, "uavs[2].speed_mps.min");
    r.uavs[2].speed_mps.min = 100.0;
    r.uavs[1].track_length_m = f64::NAN;
    assert_eq!(coordinate(&r).unwrap_err().field, "uavs[1].track_length_m");
    assert_eq!(coordinate(&req(vec![], 0.0, 1.0)).unwrap_err().field, "uavs");
}

// ------------------------------------------------------------------- JSON ---

#[test]
fn json_defaults_and_round_trip() {
    let text = r#"{"uavs":[{"id":"a","track_length_m":15000},{"id":"b","track_length_m":45000}]}"#;
    let r: CoordinationRequest = serde_json::from_str(text).unwrap();
    assert_eq!(r.interval_s, default_interval());
    assert_eq!(r.interval_s, Interval { min: 0.0, max: 600.0 });
    assert_eq!(r.uavs[0].speed_mps, default_speed_range());
    assert_eq!(r.uavs[1].speed_mps, Interval { min: 100.0, max: 150.0 });
    let back: CoordinationRequest = serde_json::from_str(&serde_json::to_string(&r).unwrap()).unwrap();
    assert_eq!(back, r);

    for bad in [
        r#"{"uavs":[],"extra":1}"#,
        r#"{"uavs":[{"id":"a","track_length_m":1,"speed":3}]}"#,
        r#"{"uavs":[{"id":"a","track_length_m":1,"speed_mps":{"min":1,"max":2,"x":0}}]}"#,
    ] {
        assert!(serde_json::from_str::<CoordinationRequest>(bad).is_err(), "{bad}");
    }

    let c = coordinate(&r).unwrap();
    let v = serde_json::to_value(&c).unwrap();
    assert_eq!(v["state"], "sequential");
    // Windows [100, 150] and [300, 450]: anchoring b at 300 gives dt in [150, 200].
    assert_eq!(v["interval_s"], 150.0);
    assert_eq!(v["arrivals"][0]["uav_id"], "a");
    assert_eq!(v["arrivals"][0]["rank"], 1);
    assert_eq!(v["arrivals"][1]["window_s"]["max"], 450.0);
    let back: Coordination = serde_json::from_value(v).unwrap();
    assert_eq!(back, c);

    let c = coordinate(&three_staggered(0.0, 70.0)).unwrap();
    let v = serde_json::to_value(&c).unwrap();
    assert_eq!(v["state"], "infeasible");
    assert!(v["interval_s"].is_null());
    assert!(v["arrivals"][0]["arrival_time_s"].is_null());
    assert_eq!(v["conflicts"][0]["kind"], "disjoint_windows");
    assert_eq!(v["conflicts"][2]["kind"], "sequential_anchor");
    assert!(v["conflicts"][0]["uav_ids"].is_array());
    assert!(v["conflicts"][0]["detail"].is_string());
    let v = serde_json::to_value(coordinate(&req(vec![default_uav("a", 1.0)], 0.0, 1.0)).unwrap()).unwrap();
    assert_eq!(v["state"], "simultaneous");
    assert!(v["interval_s"].is_null());
}

// ----------------------------------------------------------------- oracle ---

fn arb_request() -> impl Strategy<Value = CoordinationRequest> {
    let arb_uav = (1_000.0..100_000.0f64, 50.0..150.0f64, prop_oneof![1 => Just(0.0), 6 => 0.0..1.5f64]);
    let arb_interval =
        (prop_oneof![2 => Just(0.0), 3 => 0.0..150.0f64], prop_oneof![1 => Just(0.0), 6 => 0.0..600.0f64]);
    (proptest::collection::vec(arb_uav, 1..=6), arb_interval).prop_map(|(u, (lo, width))| {
        req(
            u.into_iter()
                .enumerate()
                .map(|(i, (l, vmin, f))| uav(&format!("u{i}"), l, vmin, vmin * (1.0 + f)))
                .collect(),
            lo,
            lo + width,
        )
    })
}

#[test]
fn random_cases_match_the_brute_force_oracle() {
    let config = Config { cases: 3000, failure_persistence: None, ..Config::default() };
    let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &[7u8; 32]);
    let mut runner = TestRunner::new_with_rng(config, rng);
    let counts = [Cell::new(0), Cell::new(0), Cell::new(0)];
    runner
        .run(&arb_request(), |r| {
            let c = coordinate(&r).expect("generated requests are valid");
            check(&r, &c);
            counts[c.state as usize].set(counts[c.state as usize].get() + 1);
            Ok(())
        })
        .unwrap();
    let counts = counts.map(|c| c.get());
    eprintln!("state counts (simultaneous, sequential, infeasible): {counts:?}");
    // The generator exercises every state substantially.
    assert!(counts.iter().all(|&n| n >= 200), "state counts {counts:?}");
}
