//! Unit tests: validation paths, rounding at touching windows, ranks.

use super::*;

fn uav(id: &str, l: f64, vmin: f64, vmax: f64) -> CoordinationUav {
    CoordinationUav { id: id.into(), track_length_m: l, speed_mps: Interval { min: vmin, max: vmax } }
}

fn req(uavs: Vec<CoordinationUav>, dt_min: f64, dt_max: f64) -> CoordinationRequest {
    CoordinationRequest { uavs, interval_s: Interval { min: dt_min, max: dt_max } }
}

fn field_of(r: &CoordinationRequest) -> String {
    coordinate(r).expect_err("must be rejected").field
}

#[test]
fn validation_names_the_field() {
    let ok = || vec![uav("a", 1000.0, 100.0, 150.0), uav("b", 2000.0, 100.0, 150.0)];
    assert_eq!(field_of(&req(vec![], 0.0, 1.0)), "uavs");
    let mut u = ok();
    u[1].id.clear();
    assert_eq!(field_of(&req(u, 0.0, 1.0)), "uavs[1].id");
    let mut u = ok();
    u[1].id = "a".into();
    let e = coordinate(&req(u, 0.0, 1.0)).unwrap_err();
    assert_eq!(e.field, "uavs[1].id");
    assert!(e.reason.contains("uavs[0].id"), "{e}");
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let mut u = ok();
        u[1].track_length_m = bad;
        assert_eq!(field_of(&req(u, 0.0, 1.0)), "uavs[1].track_length_m");
    }
    for (vmin, vmax, field) in [
        (0.0, 150.0, "uavs[0].speed_mps.min"),
        (-5.0, 150.0, "uavs[0].speed_mps.min"),
        (160.0, 150.0, "uavs[0].speed_mps.min"),
        (f64::NAN, 150.0, "uavs[0].speed_mps.min"),
        (100.0, f64::INFINITY, "uavs[0].speed_mps.max"),
        (100.0, f64::NAN, "uavs[0].speed_mps.max"),
    ] {
        let mut u = ok();
        u[0].speed_mps = Interval { min: vmin, max: vmax };
        assert_eq!(field_of(&req(u, 0.0, 1.0)), field);
    }
    for (lo, hi, field) in [
        (-1.0, 10.0, "interval_s.min"),
        (11.0, 10.0, "interval_s.min"),
        (f64::NAN, 10.0, "interval_s.min"),
        (0.0, f64::INFINITY, "interval_s.max"),
    ] {
        assert_eq!(field_of(&req(ok(), lo, hi)), field);
    }
    // A window that overflows is rejected rather than producing infinities.
    assert_eq!(field_of(&req(vec![uav("a", 1e300, 1e-300, 1.0)], 0.0, 1.0)), "uavs[0].track_length_m");
    let e = coordinate(&req(vec![], 0.0, 1.0)).unwrap_err();
    assert_eq!(e.to_string(), "uavs: at least one UAV is required");
}

#[test]
fn touching_windows_count_as_intersecting() {
    // Window a = [1000/150, 1000/100] = [6.67, 10]; b = [1500/150, ...] = [10, 15].
    let r = req(vec![uav("a", 1000.0, 100.0, 150.0), uav("b", 1500.0, 100.0, 150.0)], 0.0, 600.0);
    let c = coordinate(&r).unwrap();
    assert_eq!(c.state, CoordinationState::Simultaneous);
    assert_eq!(c.arrivals[0].arrival_time_s, Some(10.0));
    assert_eq!(c.arrivals[0].speed_mps, Some(100.0));
    assert_eq!(c.arrivals[1].speed_mps, Some(150.0));
}

#[test]
fn ranks_follow_earliest_arrival_with_input_order_on_ties() {
    let r = req(
        vec![uav("long", 3000.0, 100.0, 150.0), uav("tie1", 1500.0, 100.0, 150.0), uav("tie2", 1500.0, 100.0, 150.0)],
        0.0,
        600.0,
    );
    let c = coordinate(&r).unwrap();
    let ranks: Vec<usize> = c.arrivals.iter().map(|a| a.rank).collect();
    assert_eq!(ranks, vec![3, 1, 2]);
}

/// `n` UAVs at one fixed speed each, arriving 10 s apart: every pair of windows is
/// disjoint, and with `dt <= 1` no sequence works either.
fn all_disjoint(n: usize) -> CoordinationRequest {
    let uavs = (0..n).map(|k| uav(&format!("u{k}"), 1000.0 * (k + 1) as f64, 100.0, 100.0)).collect();
    req(uavs, 0.0, 1.0)
}

#[test]
fn conflicts_are_linear_in_the_uav_count() {
    for n in [1usize, 2, 3, 50, 400] {
        let c = coordinate(&all_disjoint(n)).unwrap();
        if n == 1 {
            assert_eq!(c.state, CoordinationState::Simultaneous);
            continue;
        }
        assert_eq!(c.state, CoordinationState::Infeasible);
        assert!(c.conflicts.len() <= 2 * n, "{n} UAVs, {} conflicts", c.conflicts.len());
        assert!(c.conflicts.iter().all(|x| x.uav_ids.len() <= 3));
        let disjoint: Vec<_> = c.conflicts.iter().filter(|x| x.kind == ConflictKind::DisjointWindows).collect();
        // Every pair is counted once, by the UAV whose window ends first...
        assert_eq!(disjoint.iter().map(|x| x.pair_count).sum::<usize>(), n * (n - 1) / 2);
        // ...each entry naming the UAV arriving last as the far end.
        assert!(disjoint.iter().all(|x| x.uav_ids[1] == format!("u{}", n - 1)));
        assert_eq!(disjoint.len(), n - 1);
        let bytes = serde_json::to_vec(&c).unwrap().len();
        assert!(bytes < 1000 * n, "{n} UAVs: {bytes} bytes");
    }
}
