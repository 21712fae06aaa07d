//! Tests of the conflict resolutions: launch delays, altitude layers, re-timing.

use super::*;
use crate::planning::fleet::testkit::{line, track};

fn mission() -> Mission {
    serde_json::from_value(serde_json::json!({
        "target": {"x": 4000.0, "y": 0.0},
        "uavs": [{"id": "k", "start": {"x": 0.0, "y": 0.0}}, {"id": "o", "start": {"x": 4000.0, "y": 10.0}}]
    }))
    .unwrap()
}

#[test]
fn a_layer_clears_the_other_at_every_instant_the_check_tests() {
    // k flies east at 100 m in two 10 s segments; o flies alongside 100 m north,
    // launched 0.5 s later, at 100 m but for a 30 m spike at x = 1000, which it
    // passes at 10.5 s: between k's own 1 s samples, at an instant of o's points
    // (one the separation check tests).
    let m = mission();
    let k = track(&line(0.0, 2000.0, 0.0, 100.0, 1000.0), &[0, 2], 100.0, 0.0);
    let mut o_points = line(0.0, 2000.0, 100.0, 100.0, 50.0);
    o_points[20].2 = 130.0;
    let o = track(&o_points, &[0, 40], 100.0, 0.5);
    let ctl = RunControl::unattended();
    let sep = m.coordination.separation;
    let tracks = vec![k.clone(), o.clone()];
    assert!(check_flights(&Flights::of(&k), &Flights::of(&o), &sep, &ctl).unwrap().conflict.is_some());
    let (layered, raise, _) = altitude_layer(&tracks, (0, 1), &m, &LayerMemory::new(&k), &ctl).unwrap().unwrap();
    assert!((raise - (30.0 + sep.vertical_m + LAYER_MARGIN_M)).abs() < 1e-9, "{raise}");
    let check = check_flights(&Flights::of(&layered), &Flights::of(&o), &sep, &ctl).unwrap();
    assert_eq!(check.conflict, None, "{:?}", check.closest);
}

#[test]
fn a_track_of_one_leg_is_layered_and_of_one_point_is_not() {
    // k is one 4 km leg (two points) east, o flies it head-on west: the leg is raised.
    let m = mission();
    let k = track(&line(0.0, 4000.0, 0.0, 100.0, 4000.0), &[0, 1], 100.0, 0.0);
    let o = track(&line(4000.0, 0.0, 10.0, 100.0, 50.0), &[0, 80], 100.0, 0.0);
    let ctl = RunControl::unattended();
    let tracks = vec![k.clone(), o.clone()];
    let (layered, raise, _) = altitude_layer(&tracks, (0, 1), &m, &LayerMemory::new(&k), &ctl).unwrap().unwrap();
    assert!((raise - 101.0).abs() < 1e-9, "{raise}");
    assert!(layered.points.iter().all(|p| (p.z - 201.0).abs() < 1e-9));
    let sep = m.coordination.separation;
    assert_eq!(check_flights(&Flights::of(&layered), &Flights::of(&o), &sep, &ctl).unwrap().conflict, None);
    // A track of one point has no stretch to raise.
    let one = track(&[(2000.0, 0.0, 100.0)], &[0], 100.0, 0.0);
    assert!(altitude_layer(&[one.clone(), o], (0, 1), &m, &LayerMemory::new(&one), &ctl).unwrap().is_none());
}

#[test]
fn a_canceled_layer_stops() {
    let m = mission();
    let k = track(&line(0.0, 4000.0, 0.0, 100.0, 50.0), &[0, 80], 100.0, 0.0);
    let o = track(&line(4000.0, 0.0, 10.0, 100.0, 50.0), &[0, 80], 100.0, 0.0);
    let flag = std::sync::atomic::AtomicBool::new(true);
    let ctl = RunControl::new(&flag, &|_| {});
    let layered = altitude_layer(&[k.clone(), o], (0, 1), &m, &LayerMemory::new(&k), &ctl);
    assert!(matches!(layered, Err(Canceled)));
}

#[test]
fn a_pair_layered_twice_gets_one_layer_over_both_stretches() {
    // k flies east, o head-on west at the same altitude: they meet at x = 2000,
    // and at x = 2500 when o launches 10 s later.
    let m = mission();
    let (k0, o0) =
        (track(&line(0.0, 4000.0, 0.0, 100.0, 50.0), &[0, 80], 100.0, 0.0), line(4000.0, 0.0, 10.0, 100.0, 50.0));
    let ctl = RunControl::unattended();
    let mut tracks = vec![k0.clone(), track(&o0, &[0, 80], 100.0, 0.0)];
    let memory = LayerMemory::new(&tracks[0]);
    let (first, raise, memory) = altitude_layer(&tracks, (0, 1), &m, &memory, &ctl).unwrap().unwrap();
    assert!((raise - 101.0).abs() < 1e-9, "{raise}");
    let z_at = |t: &Track, x: f64| t.points.iter().find(|p| (p.x - x).abs() < 1.0).unwrap().z;
    assert!((z_at(&first, 2000.0) - 201.0).abs() < 1e-9);
    assert!(z_at(&first, 2600.0) < 201.0 - 1.0, "the first layer is local");
    tracks[0] = first;
    crate::planning::fleet::timing::time_track(&mut tracks[0]);
    tracks[1] = track(&o0, &[0, 80], 100.0, 10.0);
    assert!(memory.fits(&tracks[0]));
    let (second, raise, memory) = altitude_layer(&tracks, (0, 1), &m, &memory, &ctl).unwrap().unwrap();
    assert!((raise - 101.0).abs() < 1e-9, "{raise}");
    // One layer of 101 m over both stretches, not one stacked on the other.
    assert!((z_at(&second, 2000.0) - 201.0).abs() < 1e-9);
    assert!((z_at(&second, 2500.0) - 201.0).abs() < 1e-9);
    let top = second.points.iter().map(|p| p.z).fold(f64::NEG_INFINITY, f64::max);
    assert!((top - 201.0).abs() < 1e-9, "{top}");
    assert_eq!(second.points.len(), k0.points.len());
    assert!(second.route.iter().all(|r| r.z <= 201.0 + 1e-9));
    assert_eq!(memory.pairs.len(), 1);
    assert_eq!(memory.raises().iter().filter(|r| **r > 0.0).count(), memory.pairs[0].1.iter().filter(|m| **m).count());
    // A re-planned track (other points) is not described by the memory.
    let other = track(&line(0.0, 4000.0, 0.0, 100.0, 100.0), &[0, 40], 100.0, 0.0);
    assert!(!memory.fits(&other));
}

#[test]
fn the_envelope_keeps_the_slope_and_the_raise() {
    let at = |i: usize| TrackPoint {
        x: i as f64 * 10.0,
        y: 0.0,
        z: 0.0,
        lat: None,
        lon: None,
        agl_m: 0.0,
        t_s: 0.0,
        groundspeed_mps: None,
    };
    let pts: Vec<TrackPoint> = (0..11).map(at).collect();
    let mut raised = vec![0.0; 11];
    raised[5] = 30.0;
    raised[9] = 5.0;
    let z = ramped(&pts, &raised, 1.0);
    assert_eq!(&z[1..=10], &[0.0, 0.0, 10.0, 20.0, 30.0, 20.0, 10.0, 0.0, 5.0, 0.0]);
    assert!(z.windows(2).all(|w| (w[1] - w[0]).abs() <= 10.0 + 1e-9));
}
