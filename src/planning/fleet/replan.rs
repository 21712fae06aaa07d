//! (c) of the resolution: UAV `k` planned again around the track of the UAV it
//! conflicts with, when neither a launch delay nor an altitude layer separated
//! them (docs/spec.md §9).
//!
//! The other UAV's track is a moving obstacle; it is approximated by a static one:
//! discs of radius `horizontal_m` plus [`margin_m`] around its positions (along
//! its track points and its route chords) over the conflicting stretch of time,
//! padded by one sample step on either side. That is conservative: the discs
//! block the place for the whole stretch, not only while the other UAV is there,
//! and whatever the altitudes. The discs are extra no-fly zones of the mission's
//! own planning space for the time of the re-plan
//! ([`crate::planning::space::PlanningSpace::with_extra_no_fly`]): the surface heights do not change, only
//! the impassable mask, so marking them costs O(the discs' cells), without a copy
//! of the surface or rebuilding it, and the edge costs the first plans priced are
//! kept. Every stage that reads the mask sees the discs: ABC's objective (it
//! counts impassable samples), the coarse grid of coarse to fine (max-pooled from
//! the mask), the A* searches, and the flyable stage (shortcuts and fillets check
//! the mask). A predicate in the A* alone would not do: ABC would place its
//! waypoints as if the discs were not there, and the shortcut of the flyable stage
//! would cut straight through the obstacle again.
//!
//! The new track is planned with the mission's planner, made flyable, re-timed to
//! the UAV's coordinated arrival from its launch ([`retime`]) and accepted only
//! when it is separated from every other UAV; when it conflicts again the
//! positions of that conflict are added to the obstacles, up to
//! [`REPLAN_ATTEMPTS`] plans. The start and the common target cannot be blocked:
//! a conflict whose obstacle covers either is not re-planned, and the reason says
//! so.

use super::resolve::{first_conflict, retime};
use super::separation::{Flights, SAMPLE_STEP_S};
use super::timing::arrival_time;
use crate::planning::flyable::track::build_track;
use crate::planning::model::control::{Canceled, RunControl};
use crate::planning::model::mission::{Mission, NoFlyZone, Xy};
use crate::planning::model::track::Track;
use crate::planning::planners::{PlannerFailure, plan_uav};
use crate::planning::space::PlanningSpace;
use crate::terrain::grid::{Grid, Point2};

/// Plans tried, each with the obstacles of every conflict so far.
pub const REPLAN_ATTEMPTS: usize = 3;
/// Share of `horizontal_m` added to the obstacle radius (besides a cell diagonal).
const MARGIN_SHARE: f64 = 0.1;

/// A re-planned track and what was done.
#[derive(Debug, Clone)]
pub struct Replanned {
    /// The new track, timed.
    pub track: Track,
    /// How much longer it is than the old one, metres.
    pub added_m: f64,
    /// Obstacle discs in the last plan.
    pub discs: usize,
    /// Plans made.
    pub attempts: usize,
}

/// The margin on top of `horizontal_m` of the obstacle discs: a tenth of it, plus
/// a cell diagonal (a cell is blocked only when its centre is inside a disc).
pub fn margin_m(space: &PlanningSpace, horizontal_m: f64) -> f64 {
    let g = &space.surface.fused;
    MARGIN_SHARE * horizontal_m + g.dx().hypot(g.dy())
}

/// The obstacle discs of `o`'s flights between `from` and `to` (seconds, padded by
/// [`SAMPLE_STEP_S`]): its positions at most `margin / 2` apart (so the union of
/// the discs covers a band of at least `horizontal_m` around its path), radius
/// `horizontal_m + margin`.
pub fn obstacle_discs(o: &Flights, (from, to): (f64, f64), horizontal_m: f64, margin: f64) -> Vec<NoFlyZone> {
    let (from, to) = (from - SAMPLE_STEP_S, to + SAMPLE_STEP_S);
    let radius = horizontal_m + margin;
    let mut out: Vec<NoFlyZone> = Vec::new();
    for f in [&o.points, &o.route] {
        let mut last: Option<[f64; 3]> = None;
        let mut t = from.max(f.start());
        let to = to.min(f.end());
        // At most 10 samples a second: finer than any UAV needs at margin / 2.
        let dt = 0.1;
        while t <= to + 1e-9 {
            if let Some(p) = f.position(t.min(to))
                && last.is_none_or(|q| (p[0] - q[0]).hypot(p[1] - q[1]) >= margin / 2.0)
            {
                out.push(disc(p, radius));
                last = Some(p);
            }
            t += dt;
        }
        if let Some(p) = f.position(to) {
            out.push(disc(p, radius));
        }
    }
    out
}

fn disc(p: [f64; 3], radius_m: f64) -> NoFlyZone {
    NoFlyZone::circle(Xy { x: p[0], y: p[1] }, radius_m)
}

/// Re-plans UAV `k` around UAV `o` (conflicting from `when.0` to `when.1`), see
/// the module doc. `Ok(Err(reason))` when it cannot: the obstacle covers the
/// start or the target, no track avoids it, or the detour cannot be flown by the
/// arrival time, or every attempt still conflicts.
///
/// # Errors
/// [`Canceled`].
pub fn replan_around(
    terrain: &Grid,
    space: &mut PlanningSpace,
    mission: &Mission,
    tracks: &[Track],
    (k, o): (usize, usize),
    when: (f64, f64),
    ctl: &RunControl,
) -> Result<Result<Replanned, String>, Canceled> {
    let (old, uav) = (&tracks[k], &mission.uavs[k]);
    let horizontal = mission.coordination.separation.horizontal_m;
    let margin = margin_m(space, horizontal);
    let (start, goal) = (old.points[0].planar(), mission.target.point());
    let mut discs: Vec<NoFlyZone> = Vec::new();
    let mut against = (o, when);
    for attempt in 1..=REPLAN_ATTEMPTS {
        let (j, span) = against;
        let more = obstacle_discs(&Flights::of(&tracks[j]), span, horizontal, margin);
        if let Some(why) = blocks_an_end(&more, (start, goal), &mission.uavs[j].id) {
            return Ok(Err(why));
        }
        discs.extend(more);
        let Some(mut c) = plan_around(terrain, space, mission, k, &discs, (start, goal), ctl)? else {
            return Ok(Err(format!(
                "no track from the start to the target avoids {} m around the track of '{}'",
                horizontal.round(),
                mission.uavs[j].id
            )));
        };
        c.launch_time_s = old.launch_time_s;
        let arrival = arrival_time(old);
        if retime(&mut c, uav, &mission.wind, arrival, old.launch_time_s).is_none() {
            return Ok(Err(format!(
                "the detour ({:.0} m instead of {:.0} m) cannot reach the target at {arrival:.1} s within {} to {} m/s",
                c.length_m, old.length_m, uav.speed_mps.min, uav.speed_mps.max
            )));
        }
        match first_conflict(tracks, k, &c, mission, ctl)? {
            None => {
                let added_m = c.length_m - old.length_m;
                return Ok(Ok(Replanned { track: c, added_m, discs: discs.len(), attempts: attempt }));
            }
            Some(next) => against = next,
        }
    }
    Ok(Err(format!(
        "{REPLAN_ATTEMPTS} re-planned tracks around the other UAVs' positions still came closer than the separation"
    )))
}

/// Why obstacle discs of UAV `other` cannot be used: one covers the start or the
/// target (a conflict at the common target needs a layer or a delay, not a detour).
fn blocks_an_end(discs: &[NoFlyZone], (start, goal): (Point2, Point2), other: &str) -> Option<String> {
    if discs.iter().any(|d| d.covers(goal)) {
        return Some(format!(
            "the conflict reaches the common target: '{other}' is within the separation of it, and re-planning \
             cannot move the target"
        ));
    }
    discs.iter().any(|d| d.covers(start)).then(|| {
        format!("the conflict reaches the start: '{other}' passes within the separation of it while it is in the air")
    })
}

/// UAV `k` planned from `start` to `goal` with `discs` as extra no-fly zones and
/// made flyable (not timed); `None` when no track avoids them.
fn plan_around(
    terrain: &Grid,
    space: &mut PlanningSpace,
    mission: &Mission,
    k: usize,
    discs: &[NoFlyZone],
    (start, goal): (Point2, Point2),
    ctl: &RunControl,
) -> Result<Option<Track>, Canceled> {
    space.with_extra_no_fly(discs, ctl, |blocked| {
        let cell = |p: Point2| {
            let g = &blocked.surface.fused;
            let (c, r) = g.cell_of(p);
            g.index(c, r)
        };
        let (from, to) = ((cell(start), start), (cell(goal), goal));
        let plan = match plan_uav(blocked, from, to, &mission.planner, k as u64, ctl, &|| {}) {
            Ok(plan) => plan,
            Err(PlannerFailure::Canceled) => return Err(Canceled),
            Err(PlannerFailure::Unreachable | PlannerFailure::BadWaypointBounds { .. }) => return Ok(None),
        };
        let t = build_track(terrain, blocked, mission, &mission.uavs[k], plan, (start, goal), false, ctl)?;
        Ok(Some(t))
    })?
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planning::fleet::testkit::{line, track};
    use crate::planning::space::surface::{Surface, SurfaceParams};
    use crate::planning::space::threat::ThreatField;

    /// A flat 110 x 110 grid of 30 m cells, no zones.
    fn flat(cells: usize) -> PlanningSpace {
        let grid = Grid::new(cells, cells, 30.0, 30.0, Point2::new(0.0, 0.0), vec![100.0; cells * cells]).unwrap();
        let params = SurfaceParams { clearance: 50.0, max_climb: 0.5, smoothing_cells: 0, max_altitude: None };
        PlanningSpace::new(Surface::build(grid, &params, &[]), ThreatField::new(&[], 30.0), 0.5)
    }

    /// An L-shaped track east then north at `speed` whose route is its two ends
    /// only, so its route chord (the diagonal) is far from its points at the corner.
    fn ell(speed: f64) -> Flights {
        let mut pts = line(300.0, 2700.0, 300.0, 200.0, 30.0);
        pts.extend(line(300.0, 2700.0, 0.0, 200.0, 30.0).into_iter().skip(1).map(|(y, _, z)| (2700.0, y, z)));
        let last = pts.len() - 1;
        Flights::of(&track(&pts, &[0, last], speed, 0.0))
    }

    /// The least horizontal distance from `q` to either flight of `o` at 0.01 s steps over `span`.
    fn distance_to(o: &Flights, (from, to): (f64, f64), q: Point2) -> f64 {
        let steps = ((to - from) / 0.01).round() as usize;
        (0..=steps)
            .map(|i| from + (to - from) * i as f64 / steps as f64)
            .flat_map(|t| [o.points.position(t), o.route.position(t)])
            .flatten()
            .map(|p| (p[0] - q.x).hypot(p[1] - q.y))
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn the_margin_is_a_tenth_of_the_separation_and_a_cell_diagonal() {
        let space = flat(10);
        assert!((margin_m(&space, 300.0) - (30.0 + 30.0 * 2f64.sqrt())).abs() < 1e-9);
        assert!((margin_m(&space, 1000.0) - (100.0 + 30.0 * 2f64.sqrt())).abs() < 1e-9);
    }

    /// The blocked cells are exactly what the module doc promises: every cell whose
    /// centre is within `horizontal_m` (plus half a cell diagonal, so every point
    /// within `horizontal_m` lies in a blocked cell) of the other UAV's points or
    /// route chords over the conflicting stretch padded by a sample step, and no
    /// cell farther than `horizontal_m + margin` from them.
    /// At 30 m/s (a sample step's padding within the margin) and at 150 m/s (the
    /// padding 150 m, beyond it).
    #[test]
    fn the_discs_block_the_band_around_both_flights_over_the_padded_stretch_and_nothing_else() {
        for speed in [30.0, 150.0] {
            discs_block_the_band(speed);
        }
    }

    fn discs_block_the_band(speed: f64) {
        let space = flat(110);
        let o = ell(speed);
        let duration = 4800.0 / speed;
        let (horizontal, when) = (300.0, (0.375 * duration, 0.6875 * duration));
        let margin = margin_m(&space, horizontal);
        let discs = obstacle_discs(&o, when, horizontal, margin);
        let blocked = space.surface.with_no_fly(&discs, &RunControl::unattended()).unwrap();
        let g = &blocked.fused;
        let padded = (when.0 - SAMPLE_STEP_S, when.1 + SAMPLE_STEP_S);
        // Discs every margin / 2 along each flight, not every sample: the points fly
        // speed * padded span, the route chord (the diagonal) 1 / sqrt(2) of that.
        let flown = speed * (padded.1 - padded.0);
        let most = (flown / (margin / 2.0)).ceil() * (1.0 + 0.5f64.sqrt()) + 4.0;
        assert!(discs.len() as f64 <= most, "{speed} m/s: {} discs, at most {most:.0}", discs.len());
        // And at most margin / 2 apart, as the doc says: each disc's nearest other one
        // is within margin / 2 plus one 0.1 s sample step of flight.
        let centre = |z: &NoFlyZone| z.center.expect("a disc").point();
        let apart = |a: &NoFlyZone, b: &NoFlyZone| (centre(a) - centre(b)).norm();
        for (i, a) in discs.iter().enumerate() {
            let nearest =
                discs.iter().enumerate().filter(|&(j, _)| j != i).map(|(_, b)| apart(a, b)).fold(f64::MAX, f64::min);
            assert!(
                nearest <= margin / 2.0 + speed * 0.1 + 1e-6,
                "{speed} m/s: disc {i} is {nearest:.1} m from the next"
            );
        }
        let half_diagonal = g.dx().hypot(g.dy()) / 2.0;
        let (mut inside, mut outside) = (0, 0);
        for row in 0..g.rows() {
            for col in 0..g.cols() {
                let d = distance_to(&o, padded, g.cell_center(col, row));
                let is_blocked = !blocked.is_passable(g.index(col, row));
                if d <= horizontal + half_diagonal {
                    inside += 1;
                    assert!(is_blocked, "{speed} m/s: cell ({col}, {row}) {d:.1} m from the path is not blocked");
                } else if d > horizontal + margin + 0.5 {
                    outside += 1;
                    assert!(!is_blocked, "{speed} m/s: cell ({col}, {row}) {d:.1} m from the path is blocked");
                }
            }
        }
        assert!(inside > 500 && outside > 5000, "{inside} cells inside the band, {outside} outside");
    }

    /// What `plan_around` did before it planned on the mission's own space: the
    /// same plan on a copy of the surface with the discs, in a fresh space.
    fn planned_on_a_copy(
        terrain: &Grid,
        space: &PlanningSpace,
        mission: &Mission,
        discs: &[NoFlyZone],
        (start, goal): (Point2, Point2),
    ) -> Option<Track> {
        let ctl = RunControl::unattended();
        let copy =
            PlanningSpace::new(space.surface.with_no_fly(discs, &ctl).unwrap(), space.threats.clone(), space.beta);
        let g = &copy.surface.fused;
        let cell = |p: Point2| g.index(g.cell_of(p).0, g.cell_of(p).1);
        let plan = plan_uav(&copy, (cell(start), start), (cell(goal), goal), &mission.planner, 0, &ctl, &|| {}).ok()?;
        Some(build_track(terrain, &copy, mission, &mission.uavs[0], plan, (start, goal), false, &ctl).unwrap())
    }

    /// A re-plan on the mission's space with the discs blocked for its time is the
    /// one on a copy, bit for bit: the hybrid planner (ABC sees the discs), coarse
    /// to fine (so does the coarse grid) and astar, past a radar and a mountain;
    /// twice in a row (the space is given back as it was, its edge costs warm).
    #[test]
    fn a_replan_on_the_missions_space_is_the_one_on_a_copy() {
        let n = 90;
        let z = (0..n * n).map(|i| 150.0 + 60.0 * ((i % n) as f64 / 17.0).sin() * ((i / n) as f64 / 23.0).cos());
        let terrain = Grid::new(n, n, 30.0, 30.0, Point2::new(0.0, 0.0), z.collect()).unwrap();
        for planner in [
            serde_json::json!({"algorithm": "hybrid", "population": 10, "iterations": 8, "runs": 2, "seed": 4}),
            serde_json::json!({"algorithm": "hybrid", "population": 10, "iterations": 8, "runs": 2, "coarsening": 3}),
            serde_json::json!({"algorithm": "astar"}),
        ] {
            let mission: Mission = serde_json::from_value(serde_json::json!({
                "target": {"x": 2500.0, "y": 2400.0},
                "uavs": [{"id": "a", "start": {"x": 150.0, "y": 200.0}}],
                "threats": [
                    {"center": {"x": 1300.0, "y": 900.0}, "radius_m": 400.0},
                    {"center": {"x": 900.0, "y": 1800.0}, "peak": {"height_m": 300.0, "spread_m": {"x": 250.0, "y": 250.0}}}
                ],
                "planner": planner
            }))
            .unwrap();
            let mut space = crate::planning::space::build::build_space(&terrain, &mission).unwrap();
            let (start, goal) = (Point2::new(150.0, 200.0), Point2::new(2500.0, 2400.0));
            let discs: Vec<NoFlyZone> = (0..6).map(|i| disc([900.0 + 120.0 * i as f64, 1200.0, 0.0], 200.0)).collect();
            let mask = space.surface.passable().to_vec();
            let expected = planned_on_a_copy(&terrain, &space, &mission, &discs, (start, goal)).expect("a detour");
            let direct = planned_on_a_copy(&terrain, &space, &mission, &[], (start, goal)).unwrap();
            assert!(expected.length_m > direct.length_m, "the discs are in the way");
            let ctl = RunControl::unattended();
            // The first plan, without the discs, prices the edges it reaches.
            let g = &space.surface.fused;
            let (from, to) =
                (g.index(g.cell_of(start).0, g.cell_of(start).1), g.index(g.cell_of(goal).0, g.cell_of(goal).1));
            plan_uav(&space, (from, start), (to, goal), &mission.planner, 0, &ctl, &|| {}).unwrap();
            for round in 0..2 {
                let t = plan_around(&terrain, &mut space, &mission, 0, &discs, (start, goal), &ctl).unwrap().unwrap();
                let json = |t: &Track| serde_json::to_string(t).unwrap();
                assert_eq!(json(&t), json(&expected), "{}, round {round}", mission.planner.algorithm.name());
                assert_eq!(space.surface.passable(), &mask[..], "the discs are given back");
            }
            // astar prices no threat; the others' searches fill the cache.
            let astar = mission.planner.algorithm == crate::planning::model::mission::Algorithm::Astar;
            assert!(astar || space.edge_cache_tiles() > 0);
        }
    }

    #[test]
    fn the_ends_are_never_blocked() {
        let d = [disc([0.0, 0.0, 0.0], 100.0)];
        let (near, far) = (Point2::new(50.0, 0.0), Point2::new(500.0, 0.0));
        assert!(blocks_an_end(&d, (far, near), "o").unwrap().contains("common target"));
        assert!(blocks_an_end(&d, (near, far), "o").unwrap().contains("start"));
        assert_eq!(blocks_an_end(&d, (far, far), "o"), None);
    }
}
