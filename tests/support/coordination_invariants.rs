//! What the coordination module documents about a result, checked cheaply: used
//! by the `coordination` fuzz target (fuzz/) and by tests/core/fuzz_regressions.rs.

use uav_planner::planning::coordination::{Coordination, CoordinationRequest, CoordinationState};

/// Panics unless `out` is what the coordination module documents for `req`.
pub fn check(req: &CoordinationRequest, out: &Coordination) {
    let n = req.uavs.len();
    assert_eq!(out.arrivals.len(), n);
    let mut ranks: Vec<usize> = out.arrivals.iter().map(|a| a.rank).collect();
    ranks.sort_unstable();
    assert_eq!(ranks, (1..=n).collect::<Vec<_>>(), "ranks are a permutation of 1..=n");
    // Rounding allowance, relative to each compared time (the solver's is 1e-12).
    const REL: f64 = 1e-9;
    for (u, a) in req.uavs.iter().zip(&out.arrivals) {
        assert_eq!(a.uav_id, u.id);
        assert_eq!(a.window_s.min, u.track_length_m / u.speed_mps.max);
        assert_eq!(a.window_s.max, u.track_length_m / u.speed_mps.min);
        match (a.arrival_time_s, a.speed_mps) {
            (Some(t), Some(v)) => {
                assert_ne!(out.state, CoordinationState::Infeasible);
                assert!(t.is_finite() && v.is_finite());
                let (lo, hi) = (a.window_s.min * (1.0 - REL), a.window_s.max * (1.0 + REL));
                assert!(t >= lo && t <= hi, "{t} outside {:?}", a.window_s);
                assert!(v >= u.speed_mps.min && v <= u.speed_mps.max, "speed {v} outside {:?}", u.speed_mps);
                let implied = u.track_length_m / t;
                assert!((implied - v).abs() <= REL * v.max(implied), "speed {v} for L/t = {implied}");
            }
            (None, None) => assert_eq!(out.state, CoordinationState::Infeasible),
            other => panic!("arrival time and speed disagree: {other:?}"),
        }
    }
    // Ranks follow earliest arrival, ties in input order.
    let mut by_rank: Vec<usize> = (0..n).collect();
    by_rank.sort_by_key(|&i| out.arrivals[i].rank);
    for w in by_rank.windows(2) {
        let (a, b) = (&out.arrivals[w[0]], &out.arrivals[w[1]]);
        assert!(a.window_s.min < b.window_s.min || (a.window_s.min == b.window_s.min && w[0] < w[1]));
    }
    // The windows intersect (no rounding allowance: the solver's is smaller).
    let common = out.arrivals.iter().map(|a| a.window_s.min).fold(0.0, f64::max)
        <= out.arrivals.iter().map(|a| a.window_s.max).fold(f64::INFINITY, f64::min);
    match out.state {
        CoordinationState::Simultaneous => {
            assert!(out.interval_s.is_none() && out.conflicts.is_empty());
            let t0 = out.arrivals[0].arrival_time_s;
            assert!(out.arrivals.iter().all(|a| a.arrival_time_s == t0), "everyone arrives together");
        }
        CoordinationState::Sequential => {
            assert!(!common, "sequential although the windows intersect");
            assert!(out.conflicts.is_empty());
            let dt = out.interval_s.expect("a sequential dt");
            assert!(dt >= req.interval_s.min && dt <= req.interval_s.max, "dt {dt} outside {:?}", req.interval_s);
            let last = out.arrivals.iter().filter_map(|a| a.arrival_time_s).fold(dt, f64::max);
            for w in by_rank.windows(2) {
                let (t0, t1) = (out.arrivals[w[0]].arrival_time_s.unwrap(), out.arrivals[w[1]].arrival_time_s.unwrap());
                let gap_slack = REL * last;
                assert!((t1 - t0 - dt).abs() <= gap_slack, "consecutive arrivals {t0}, {t1} are not dt = {dt} apart");
            }
        }
        CoordinationState::Infeasible => {
            assert!(out.interval_s.is_none());
            assert!(!out.conflicts.is_empty(), "an infeasible answer says why");
            assert!(!common, "infeasible although the windows intersect");
        }
    }
}
