//! Floor 7: the plan.
//!
//! The one entry point the service and the command line call: mission in, tracks
//! and coordination out.

pub mod crop;
pub mod on_terrain;
pub mod result;

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use rayon::prelude::*;

use crate::planning::fleet::fly_fleet;
use crate::planning::flyable::track::build_track;
use crate::planning::model::control::{Canceled, Phase, RunControl};
use crate::planning::model::error::PlanError;
use crate::planning::model::mission::{Algorithm, Mission, Xy};
use crate::planning::model::track::Track;
use crate::planning::model::validate::{FieldError, validate_mission};
use crate::planning::plan::on_terrain::check_endpoints;
use crate::planning::plan::result::{PlanResult, PlannedWindow, SurfaceSummary};
use crate::planning::planners::{PlannerFailure, UavPlan, plan_uav, prepare_shared};
use crate::planning::space::PlanningSpace;
use crate::planning::space::build::{NoSurfaces, SurfaceStore, build_space_in};
use crate::terrain::grid::window::Window;
use crate::terrain::grid::{Grid, Point2};

pub use crate::planning::flyable::track::polyline;

/// Options that do not change the plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PlanOptions {
    /// Put wall-clock timings into the result (then two identical runs differ there).
    pub record_timings: bool,
}

/// The cell index of a target or start on the built surface ([`on_terrain::locate`]).
fn locate(space: &PlanningSpace, p: Xy, field: String) -> Result<(usize, Point2), PlanError> {
    let g = &space.surface.fused;
    let impassable = |c, r| {
        (!space.surface.is_passable(g.index(c, r))).then(|| {
            "the planning surface is impassable there (no-data, a no-fly zone, or a surface raised above \
             max_altitude_m)"
                .to_string()
        })
    };
    let (c, r) =
        on_terrain::locate(g, p, impassable).map_err(|why| PlanError::OffTerrain(FieldError::new(field, why)))?;
    Ok((g.index(c, r), p.point()))
}

/// Plans every UAV of a mission over a terrain and coordinates their arrival,
/// after checking the mission ([`validate_mission`]) and its endpoints on the
/// terrain ([`check_endpoints`]): the entry point of a caller that has not checked
/// them (tests, benches, the report). A caller that has, once, before any work
/// (the service at submission, the command line) calls [`plan_checked`].
///
/// Deterministic: the same terrain, mission and seed give the same result, whatever
/// the number of threads (UAVs and ABC runs run in parallel on rayon; each draws
/// from its own seeded stream). Progress is reported through `ctl` per ABC
/// iteration; the cancel flag is polled in every loop whose length depends on the
/// input (see [`RunControl`]).
///
/// # Errors
/// [`PlanError`]: an invalid field, an endpoint off the terrain, an unreachable
/// target, or cancellation.
pub fn plan_mission(
    terrain: &Grid,
    mission: &Mission,
    options: &PlanOptions,
    ctl: &RunControl,
) -> Result<PlanResult, PlanError> {
    validate_mission(mission).map_err(PlanError::Invalid)?;
    check_endpoints(terrain, mission).map_err(PlanError::OffTerrain)?;
    plan_checked(terrain, mission, options, ctl)
}

/// [`plan_mission`] of a mission that passed [`validate_mission`] and
/// [`check_endpoints`] on this terrain already: plans without checking them again.
/// The endpoints are still located on the surface the plan builds (their cells, and
/// what the built surface alone makes impassable), so a point off the terrain is
/// refused all the same; an unchecked field is the caller's fault.
///
/// # Errors
/// As [`plan_mission`], less what the two checks find.
pub fn plan_checked(
    terrain: &Grid,
    mission: &Mission,
    options: &PlanOptions,
    ctl: &RunControl,
) -> Result<PlanResult, PlanError> {
    plan_reusing(terrain, mission, options, &NoSurfaces, ctl)
}

/// [`plan_checked`], with the surfaces of `surfaces` (one terrain's, kept between
/// plans: the service's cache): a surface built before under the same
/// [`surface_key`](crate::planning::space::build::surface_key) is taken from it,
/// one built here is kept there. The result is the same bytes either way.
///
/// # Errors
/// As [`plan_checked`].
pub fn plan_reusing(
    terrain: &Grid,
    mission: &Mission,
    options: &PlanOptions,
    surfaces: &dyn SurfaceStore,
    ctl: &RunControl,
) -> Result<PlanResult, PlanError> {
    let t0 = Instant::now();
    if terrain.len() >= u32::MAX as usize {
        let reason = format!("the terrain has {} cells; the planners index at most {}", terrain.len(), u32::MAX - 1);
        return Err(PlanError::Invalid(FieldError::new("terrain_id", reason)));
    }
    ctl.report(Phase::Surface, 0.0);
    let p = &mission.planner;
    let units_per_uav = if p.algorithm == Algorithm::Hybrid { p.runs * p.iterations } else { 1 };
    let total_units = (units_per_uav * mission.uavs.len()).max(1) as f64;
    let done = AtomicUsize::new(0);
    // Clamped: a coarse-to-fine plan that falls back to full resolution, or a
    // cropped one whose window grows, runs ABC more than once.
    let tick = || {
        let d = done.fetch_add(1, Ordering::Relaxed) + 1;
        ctl.report(Phase::Planning, 0.05 + 0.85 * (d as f64 / total_units).min(1.0));
    };
    let Planned { mut space, goal, starts, plans, window, surface_ms } =
        plan_in_windows(terrain, mission, surfaces, ctl, &tick, t0)?;
    let planned_ms = t0.elapsed().as_secs_f64() * 1e3;
    ctl.report(Phase::Coordinating, 0.9);
    // The UAVs' flyable stages in parallel (the lattice search is most of it),
    // collected in mission order.
    let tracks: Vec<Track> = plans
        .into_par_iter()
        .zip(&mission.uavs)
        .zip(&starts)
        .map(|((plan, uav), start)| {
            build_track(terrain, &space, mission, uav, plan, (start.1, goal.1), options.record_timings, ctl)
        })
        .collect::<Result<_, Canceled>>()?;
    let mut tracks = tracks;
    let flown_ms = t0.elapsed().as_secs_f64() * 1e3;
    let coordination = fly_fleet(terrain, &mut space, mission, &mut tracks, ctl)?;
    let mut timings_ms = BTreeMap::new();
    if options.record_timings {
        // Wall time of each stage in order: the surface, the planners (UAVs in
        // parallel), the flyable tracks with their reports (UAVs in parallel), the fleet (coordination,
        // timing, holding, separation).
        timings_ms.insert("surface".to_string(), surface_ms);
        timings_ms.insert("planners".to_string(), planned_ms - surface_ms);
        timings_ms.insert("flyable".to_string(), flown_ms - planned_ms);
        timings_ms.insert("fleet".to_string(), t0.elapsed().as_secs_f64() * 1e3 - flown_ms);
        timings_ms.insert("total".to_string(), t0.elapsed().as_secs_f64() * 1e3);
    }
    ctl.report(Phase::Coordinating, 1.0);
    Ok(PlanResult { tracks, coordination, surface: summarize(&space, window), seed: p.seed, timings_ms })
}

/// The UAVs' plans and the space they were planned on.
struct Planned {
    space: PlanningSpace,
    goal: (usize, Point2),
    starts: Vec<(usize, Point2)>,
    plans: Vec<UavPlan>,
    window: Option<PlannedWindow>,
    surface_ms: f64,
}

/// Plans every UAV on the whole terrain or, when the mission is cropped
/// ([`crop::crops`]), on windows of it from [`crop::first_window`], grown by
/// [`crop::window_needed`] until one holds every path cheaper than the tracks found
/// (or a target unreachable in a window is looked for on the whole terrain).
fn plan_in_windows(
    terrain: &Grid,
    mission: &Mission,
    surfaces: &dyn SurfaceStore,
    ctl: &RunControl,
    tick: &(dyn Fn() + Sync),
    t0: Instant,
) -> Result<Planned, PlanError> {
    let cropped = crop::crops(terrain, mission);
    let mut window = if cropped { crop::first_window(terrain, mission) } else { Window::whole(terrain) };
    let margin = if window.is_whole(terrain) { 0 } else { crop::surface_margin_cells(terrain, mission) };
    let (mut attempts, mut surface_ms) = (0, t0.elapsed().as_secs_f64() * 1e3);
    loop {
        attempts += 1;
        let built = Instant::now();
        let space = build_space_in(terrain, mission, (window, margin), surfaces, ctl)?;
        surface_ms += built.elapsed().as_secs_f64() * 1e3;
        let goal = locate(&space, mission.target, "target".into())?;
        let starts = mission
            .uavs
            .iter()
            .enumerate()
            .map(|(i, u)| locate(&space, u.start, format!("uavs[{i}].start")))
            .collect::<Result<Vec<_>, _>>()?;
        ctl.checkpoint().map_err(|_| PlanError::Canceled)?;
        if attempts == 1 {
            ctl.report(Phase::Planning, 0.05);
        }
        let next = match plan_uavs(&space, goal, &starts, mission, ctl, tick) {
            Err(PlanError::Unreachable(_)) if !window.is_whole(terrain) => Window::whole(terrain),
            Err(e) => return Err(e),
            Ok(plans) => {
                let a = mission.planner.algorithm;
                let at = |cell: usize| space.surface.center(cell);
                let ellipses: Vec<_> =
                    plans.iter().zip(&starts).map(|(p, s)| (at(s.0), at(goal.0), crop::reach(&space, a, p))).collect();
                let next = crop::window_needed(terrain, window, &ellipses);
                if next == window || window.is_whole(terrain) {
                    let w = window;
                    let window = cropped.then_some(PlannedWindow {
                        col: w.col,
                        row: w.row,
                        cols: w.cols,
                        rows: w.rows,
                        attempts,
                    });
                    return Ok(Planned { space, goal, starts, plans, window, surface_ms });
                }
                next
            }
        };
        window = next;
    }
}

/// Plans every UAV on `space` (in parallel), reporting the first failure in
/// mission order whatever the threads did.
fn plan_uavs(
    space: &PlanningSpace,
    goal: (usize, Point2),
    starts: &[(usize, Point2)],
    mission: &Mission,
    ctl: &RunControl,
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<UavPlan>, PlanError> {
    let p = &mission.planner;
    if starts.len() > 1 {
        prepare_shared(space, p, ctl).map_err(|Canceled| PlanError::Canceled)?;
    }
    let outcomes: Vec<Result<UavPlan, PlanError>> = starts
        .par_iter()
        .enumerate()
        .map(|(i, &start)| {
            let plan = plan_uav(space, start, goal, p, i as u64, ctl, tick);
            if p.algorithm != Algorithm::Hybrid {
                tick();
            }
            plan.map_err(|e| match e {
                PlannerFailure::Canceled => PlanError::Canceled,
                PlannerFailure::BadWaypointBounds { .. } => {
                    PlanError::Invalid(FieldError::new("terrain_id", format!("uavs[{i}]: {e}")))
                }
                PlannerFailure::Unreachable => PlanError::Unreachable(FieldError::new(
                    "target",
                    format!("cannot be reached from uavs[{i}].start over passable terrain"),
                )),
            })
        })
        .collect();
    outcomes.into_iter().collect()
}

fn summarize(space: &PlanningSpace, window: Option<PlannedWindow>) -> SurfaceSummary {
    let v = space.surface.values();
    let (min_m, max_m) = v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    SurfaceSummary {
        min_m,
        max_m,
        impassable_cells: space.surface.passable().iter().filter(|p| !**p).count(),
        slope_limit: space.surface.slope_limit(),
        window,
    }
}

#[cfg(test)]
mod reuse_tests;

#[cfg(test)]
mod tests {
    use super::*;

    fn flat() -> Grid {
        Grid::new(20, 20, 10.0, 10.0, Point2::new(0.0, 0.0), vec![50.0; 400]).unwrap()
    }

    fn mission(start: (f64, f64), speed: (f64, f64)) -> Mission {
        serde_json::from_value(serde_json::json!({
            "target": {"x": 150.0, "y": 150.0},
            "uavs": [{"id": "far", "start": {"x": 15.0, "y": 15.0}},
                     {"id": "b", "start": {"x": start.0, "y": start.1}, "speed_mps": {"min": speed.0, "max": speed.1}}],
            "planner": {"algorithm": "astar"}
        }))
        .unwrap()
    }

    fn failed_field(m: &Mission) -> String {
        match plan_mission(&flat(), m, &PlanOptions::default(), &RunControl::unattended()) {
            Err(PlanError::Invalid(f)) => f.field,
            other => panic!("expected an invalid field, got {other:?}"),
        }
    }

    #[test]
    fn a_start_on_the_target_names_the_start_not_the_track_length() {
        assert_eq!(failed_field(&mission((150.0, 150.0), (100.0, 150.0))), "uavs[1].start");
        // Elsewhere in the target's cell the track is short but not empty: it plans.
        let ok = plan_mission(
            &flat(),
            &mission((152.0, 151.0), (100.0, 150.0)),
            &PlanOptions::default(),
            &RunControl::unattended(),
        );
        assert!(ok.is_ok(), "{ok:?}");
    }

    #[test]
    fn a_window_that_overflows_names_the_speed_range() {
        assert_eq!(failed_field(&mission((15.0, 150.0), (1e-310, 1.0))), "uavs[1].speed_mps.min");
    }
}
