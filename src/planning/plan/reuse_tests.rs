//! Plans that reuse a surface ([`plan_reusing`]): the same bytes as a plan that
//! builds its own, the store asked and filled under keys that name what the surface
//! is a function of, and only that.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use super::*;
use crate::planning::space::build::surface_key;
use crate::planning::space::surface::Surface;

/// A store that counts what it was asked.
#[derive(Default)]
struct Recording {
    kept: Mutex<HashMap<String, Arc<Surface>>>,
    hits: Mutex<usize>,
}

impl SurfaceStore for Recording {
    fn get(&self, key: &str) -> Option<Arc<Surface>> {
        let found = self.kept.lock().unwrap().get(key).cloned();
        *self.hits.lock().unwrap() += usize::from(found.is_some());
        found
    }
    fn keep(&self, key: &str, surface: Arc<Surface>) {
        self.kept.lock().unwrap().insert(key.to_string(), surface);
    }
}

fn rolling() -> Grid {
    let (cols, rows) = (90, 80);
    let z = (0..cols * rows).map(|i| 200.0 + 60.0 * ((i % cols) as f64 / 9.0).sin() * ((i / cols) as f64 / 7.0).cos());
    Grid::new(cols, rows, 30.0, 30.0, Point2::new(0.0, 0.0), z.collect()).unwrap()
}

fn mission(start_x: f64, crop: bool) -> Mission {
    serde_json::from_value(serde_json::json!({
        "target": {"x": 2500.0, "y": 2200.0},
        "uavs": [{"id": "a", "start": {"x": start_x, "y": 100.0}}, {"id": "b", "start": {"x": 300.0, "y": 1800.0}}],
        "threats": [
            {"center": {"x": 1300.0, "y": 1200.0}, "peak": {"height_m": 250.0, "spread_m": {"x": 300.0, "y": 260.0}}},
            {"center": {"x": 1800.0, "y": 600.0}, "radius_m": 400.0}
        ],
        "no_fly_zones": [{"center": {"x": 700.0, "y": 1500.0}, "radius_m": 150.0}],
        "planner": {"algorithm": "optimal", "crop_to_mission": crop}
    }))
    .unwrap()
}

fn json(r: &PlanResult) -> String {
    serde_json::to_string(r).unwrap()
}

#[test]
fn a_kept_surface_plans_the_same_bytes_and_a_second_mission_takes_it() {
    let (grid, ctl, opts) = (rolling(), RunControl::unattended(), PlanOptions::default());
    for crop in [false, true] {
        let store = Recording::default();
        let first = mission(100.0, crop);
        let reused = plan_reusing(&grid, &first, &opts, &store, &ctl).unwrap();
        assert_eq!(json(&reused), json(&plan_checked(&grid, &first, &opts, &ctl).unwrap()), "crop {crop}");
        assert_eq!(*store.hits.lock().unwrap(), 0, "an empty store has nothing to give");
        let kept = store.kept.lock().unwrap().len();
        assert!(kept >= 1, "the built surface is kept");
        // Another start, another seed, the same surface inputs: taken from the store.
        let mut second = mission(160.0, crop);
        second.planner.seed = 9;
        let again = plan_reusing(&grid, &second, &opts, &store, &ctl).unwrap();
        assert_eq!(json(&again), json(&plan_checked(&grid, &second, &opts, &ctl).unwrap()), "crop {crop}");
        assert!(*store.hits.lock().unwrap() >= 1, "crop {crop}: the second mission reused the surface");
        // What the plans did on their spaces (blocking cells around other UAVs) is
        // not in the kept surfaces: each is still what a build gives.
        let fresh = Recording::default();
        plan_reusing(&grid, &first, &opts, &fresh, &ctl).unwrap();
        for (k, s) in fresh.kept.lock().unwrap().iter() {
            let kept = store.kept.lock().unwrap()[k].clone();
            assert_eq!((kept.passable(), kept.values()), (s.passable(), s.values()), "crop {crop}");
        }
    }
}

#[test]
fn the_key_names_every_input_of_the_surface_and_nothing_else() {
    let base = mission(100.0, false);
    let key = |m: &Mission| surface_key(m, None);
    let k0 = key(&base);
    let mut changed: Vec<(&str, Mission)> = Vec::new();
    let mut m = base.clone();
    m.threats[0].peak.as_mut().unwrap().height_m += 1.0;
    changed.push(("a mountain's height", m));
    for (what, edit) in [
        ("clearance", (|m: &mut Mission| m.constraints.clearance_m += 1.0) as fn(&mut Mission)),
        ("climb", |m| m.constraints.max_climb_deg += 1.0),
        ("smoothing", |m| m.constraints.smoothing_cells += 1),
        ("ceiling", |m| m.constraints.max_altitude_m = Some(900.0)),
        ("zones", |m| m.no_fly_zones.clear()),
    ] {
        let mut m = base.clone();
        edit(&mut m);
        changed.push((what, m));
    }
    for (what, m) in &changed {
        assert_ne!(key(m), k0, "{what} shapes the surface");
    }
    let w = crate::terrain::grid::window::Window { col: 1, row: 2, cols: 30, rows: 40 };
    assert_ne!(surface_key(&base, Some(w)), k0, "the window covered");
    let mut same = base.clone();
    same.uavs[0].start.x += 30.0;
    same.planner.seed += 1;
    same.threats[1].radius_m = Some(500.0);
    same.cost.threat_weight = 0.3;
    assert_eq!(key(&same), k0, "starts, seed, a threat's range and the weight do not shape the surface");
}
