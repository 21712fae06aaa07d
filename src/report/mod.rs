//! The reproduction report (`uav-planner reproduce --out <dir>`): runs the method's
//! published experiments and builds a Markdown report with SVG figures, as strings.
//! The command line reads the inputs and writes the files; nothing here does I/O.
//!
//! Experiments (all on the given terrain, normally the `paper` preset, seeds from
//! the missions):
//! - **(a)** `astar` versus `hybrid`, with `optimal` beside them, on the one-UAV
//!   mission: fuel, height, fuel + height / 2, threat and total `J` of the final
//!   track, its length and the run time; and a map of the three tracks.
//! - **(b)** ABC convergence of the hybrid with population 100 and 30 at 5
//!   waypoints: the best-so-far straight-track `J` per iteration of the kept run,
//!   the final track's `J` and run times.
//! - **(c)** 5 versus 8 waypoints at population 100.
//! - **(d)** the three-UAV simultaneous and sequential missions: state, interval,
//!   and per UAV its track length, window, rank, arrival time and speed; a map per
//!   case and an arrival timeline.
//!
//! Run times are wall-clock and vary between runs, so they are kept apart
//! ([`Report::timings`], written as `timings.md`): the same commit builds the same
//! `report.md` and figures, byte for byte.

pub mod figures;
mod steer;

use std::fmt::Write;
use std::time::Instant;

use crate::export::render::render_svg;
use crate::planning::coordination::{Coordination, CoordinationState};
use crate::planning::mission::{Algorithm, Mission};
use crate::planning::report::FlyableMethod;
use crate::planning::{Grid, PlanError, fused_terrain};
pub use steer::{PLANS, ReproduceControl};
use steer::{Run, Runner};

use figures::{Series, arrival_timeline, line_chart};

/// What the experiments run on.
#[derive(Debug, Clone, Copy)]
pub struct ReproduceInputs<'a> {
    /// The terrain (the `paper` preset for the published setting).
    pub terrain: &'a Grid,
    /// Label of the terrain in the report, e.g. `paper`.
    pub terrain_name: &'a str,
    /// The one-UAV mission (`examples/paper-mission.json`).
    pub single: &'a Mission,
    /// The three-UAV mission that arrives simultaneously.
    pub simultaneous: &'a Mission,
    /// The three-UAV mission that arrives sequentially.
    pub sequential: &'a Mission,
}

/// Overrides that shrink the experiments (tests); `None` keeps the missions' values.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ReproduceSettings {
    /// ABC iterations per run.
    pub iterations: Option<usize>,
    /// Independent ABC runs.
    pub runs: Option<usize>,
}

/// One SVG figure of the report.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// File name the Markdown links to, e.g. `convergence.svg`.
    pub file_name: String,
    /// The SVG document.
    pub svg: String,
}

/// The report: `report.md` and the figures it links to.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// The Markdown text; deterministic (no run times).
    pub markdown: String,
    /// The run times of the experiments as Markdown (`timings.md`); wall-clock,
    /// different on every run.
    pub timings: String,
    /// The figures, in the order the Markdown shows them.
    pub figures: Vec<Figure>,
}

fn with(
    base: &Mission,
    settings: &ReproduceSettings,
    algorithm: Algorithm,
    population: Option<usize>,
    waypoints: Option<usize>,
) -> Mission {
    let mut m = base.clone();
    m.planner.algorithm = algorithm;
    if let Some(p) = population {
        m.planner.population = p;
    }
    if let Some(w) = waypoints {
        m.planner.waypoints = w;
    }
    if let Some(i) = settings.iterations {
        m.planner.iterations = i;
    }
    if let Some(r) = settings.runs {
        m.planner.runs = r;
    }
    m
}

fn state_text(c: &Coordination) -> String {
    match c.state {
        CoordinationState::Simultaneous => "simultaneous".into(),
        CoordinationState::Sequential => format!("sequential, interval dt = {:.2} s", c.interval_s.unwrap_or(0.0)),
        CoordinationState::Infeasible => format!("infeasible ({} conflicts)", c.conflicts.len()),
    }
}

/// The run times as Markdown: one row per plan, then the total.
fn timings_markdown(times: &[(String, f64)], total_s: f64) -> String {
    let mut md = String::from(
        "# Reproduction run times\n\nWall-clock times of this run of `uav-planner reproduce` (they vary between runs; \
         `report.md` beside this file has everything else).\n\n| plan | time (ms) |\n|---|---:|\n",
    );
    for (what, ms) in times {
        let _ = writeln!(md, "| {what} | {ms:.0} |");
    }
    let _ = writeln!(md, "\nTotal time to run the experiments: {total_s:.2} s.");
    md
}

/// Runs the experiments and builds the report (see the module doc).
///
/// # Arguments
/// * `inputs` - terrain and missions.
/// * `settings` - overrides that shrink the runs (default: none).
///
/// # Returns
/// The Markdown and its figures (`tracks-planners.svg`, `convergence.svg`,
/// `waypoints.svg`, `tracks-simultaneous.svg`, `tracks-sequential.svg`,
/// `arrivals.svg`).
///
/// # Errors
/// [`PlanError`] from any plan (an invalid mission, an unreachable target).
///
/// Complexity: eight plans of the single mission and two of the three-UAV ones.
pub fn reproduce(inputs: &ReproduceInputs, settings: &ReproduceSettings) -> Result<Report, PlanError> {
    reproduce_steered(inputs, settings, ReproduceControl::unattended())
}

/// [`reproduce`] under the caller's cancel flag and progress, counting the
/// [`PLANS`] plans as they are done.
///
/// # Errors
/// As [`reproduce`]; [`PlanError::Canceled`] once the flag is set.
pub fn reproduce_steered(
    inputs: &ReproduceInputs,
    settings: &ReproduceSettings,
    steer: ReproduceControl,
) -> Result<Report, PlanError> {
    let runner = Runner::new(steer);
    let ctl = &steer.ctl;
    let t0 = Instant::now();
    let terrain = inputs.terrain;
    let single = inputs.single;
    let mut times: Vec<(String, f64)> = Vec::new();
    let mut md = String::new();
    let mut figures = Vec::new();
    let _ = writeln!(md, "# Reproduction report\n");
    let _ = writeln!(
        md,
        "Produced by `uav-planner reproduce` on the `{}` terrain ({} x {} cells of {} x {} m). \
         Seed {}; costs are the track cost of docs/spec.md §4, computed by one function over every final track. \
         Everything here is deterministic; the run times, which vary between runs, are written beside it in \
         `timings.md` (not committed).\n",
        inputs.terrain_name,
        terrain.cols(),
        terrain.rows(),
        terrain.dx(),
        terrain.dy(),
        single.planner.seed
    );
    if *settings != ReproduceSettings::default() {
        let _ = writeln!(md, "Reduced setting: {settings:?}.\n");
    }

    // (a) astar vs hybrid, optimal beside them.
    let planners = [Algorithm::Astar, Algorithm::Hybrid, Algorithm::Optimal];
    let mut runs = Vec::new();
    for a in planners {
        runs.push(runner.run(terrain, &with(single, settings, a, None, None))?);
    }
    let optimal_total = runs[2].result.tracks[0].grid_cost.total;
    let _ = writeln!(md, "## (a) Planners on the one-UAV mission\n");
    let p = &single.planner;
    let _ = writeln!(
        md,
        "`hybrid`: population {}, {} iterations, {} waypoints, {} runs. `optimal` is the exact grid optimum of `J` \
         (beyond the method), the reference for the others. The columns up to `length` are the method's grid \
         track; `flown J` and `flown length` are the track after smoothing (shortcut and turn arcs, docs/spec.md §8).\n",
        p.population,
        settings.iterations.unwrap_or(p.iterations),
        p.waypoints,
        settings.runs.unwrap_or(p.runs)
    );
    md.push_str(
        "| planner | fuel (m) | height (m) | fuel + height/2 | threat | total J | J / optimal | length (m) | flown J | \
         flown length (m) |\n",
    );
    md.push_str("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for (a, r) in planners.iter().zip(&runs) {
        let t = &r.result.tracks[0];
        let c = t.grid_cost;
        let _ = writeln!(
            md,
            "| `{}` | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.4} | {:.1} | {:.1} | {:.1} |",
            a.name(),
            c.fuel,
            c.height,
            c.fuel + c.height / 2.0,
            c.threat,
            c.total,
            c.total / optimal_total,
            t.grid_length_m,
            t.cost.total,
            t.length_m
        );
        times.push((format!("(a) `{}`, one UAV", a.name()), r.ms));
    }
    let fused = fused_terrain(terrain, single, ctl)?;
    let mut combined = runs[1].result.clone();
    combined.tracks = planners
        .iter()
        .zip(&runs)
        .map(|(a, r)| {
            let mut t = r.result.tracks[0].clone();
            t.uav_id = a.name().to_string();
            t
        })
        .collect();
    combined.coordination.arrivals = planners
        .iter()
        .zip(&runs)
        .map(|(a, r)| {
            let mut arr = r.result.coordination.arrivals[0].clone();
            arr.uav_id = a.name().to_string();
            arr
        })
        .collect();
    figures.push(Figure { file_name: "tracks-planners.svg".into(), svg: render_svg(&combined, &fused, single) });
    md.push_str("\n![astar, hybrid and optimal tracks](tracks-planners.svg)\n\n");

    // (b) convergence at population 100 and 30; (c) 5 vs 8 waypoints at 100.
    let mut abc = Vec::new();
    for (pop, wp) in [(100, 5), (30, 5), (100, 8)] {
        let r = runner.run(terrain, &with(single, settings, Algorithm::Hybrid, Some(pop), Some(wp)))?;
        times.push((format!("(b, c) `hybrid`, population {pop}, {wp} waypoints"), r.ms));
        abc.push((pop, wp, r));
    }
    let table = |md: &mut String, rows: &[&(usize, usize, Run)]| {
        md.push_str("| population | waypoints | final ABC J (straight track) | final track J | threat | flown J |\n");
        md.push_str("|---:|---:|---:|---:|---:|---:|\n");
        for (pop, wp, r) in rows {
            let t = &r.result.tracks[0];
            let _ = writeln!(
                md,
                "| {pop} | {wp} | {:.1} | {:.1} | {:.1} | {:.1} |",
                t.convergence.last().copied().unwrap_or(f64::NAN),
                t.grid_cost.total,
                t.grid_cost.threat,
                t.cost.total
            );
        }
    };
    let series = |rows: &[&(usize, usize, Run)]| -> Vec<Series> {
        rows.iter()
            .map(|(pop, wp, r)| Series {
                label: format!("pop {pop}, {wp} wp"),
                values: r.result.tracks[0].convergence.clone(),
            })
            .collect()
    };
    let _ = writeln!(md, "## (b) ABC convergence, population 100 versus 30 (5 waypoints)\n");
    let b_rows = [&abc[0], &abc[1]];
    table(&mut md, &b_rows);
    figures.push(Figure {
        file_name: "convergence.svg".into(),
        svg: line_chart("ABC convergence (kept run)", "iteration", "best straight-track J", &series(&b_rows)),
    });
    md.push_str("\n![ABC convergence, population 100 and 30](convergence.svg)\n\n");
    let _ = writeln!(md, "## (c) 5 versus 8 waypoints (population 100)\n");
    let c_rows = [&abc[0], &abc[2]];
    table(&mut md, &c_rows);
    figures.push(Figure {
        file_name: "waypoints.svg".into(),
        svg: line_chart("ABC convergence, 5 vs 8 waypoints", "iteration", "best straight-track J", &series(&c_rows)),
    });
    md.push_str("\n![ABC convergence, 5 and 8 waypoints](waypoints.svg)\n\n");

    // (d) three UAVs.
    let _ = writeln!(md, "## (d) Three UAVs: arrival coordination\n");
    let mut cases = Vec::new();
    for (name, m) in [("simultaneous", inputs.simultaneous), ("sequential", inputs.sequential)] {
        let mission = with(m, settings, m.planner.algorithm, None, None);
        let r = runner.run(terrain, &mission)?;
        times.push((format!("(d) three UAVs, {name}"), r.ms));
        let c = &r.result.coordination;
        let iv = mission.coordination.interval_for(&mission.uavs);
        let _ =
            writeln!(md, "### {name}\n\nState: **{}**; allowed interval [{}, {}] s.\n", state_text(c), iv.min, iv.max);
        md.push_str(
            "| UAV | speed range (m/s) | track length (m) | window (s) | rank | arrival (s) | speed (m/s) | J | flown J \
             |\n",
        );
        md.push_str("|---|---|---:|---|---:|---:|---:|---:|---:|\n");
        for ((a, t), u) in c.arrivals.iter().zip(&r.result.tracks).zip(&mission.uavs) {
            let opt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.2}"));
            let _ = writeln!(
                md,
                "| {} | [{}, {}] | {:.1} | [{:.2}, {:.2}] | {} | {} | {} | {:.1} | {:.1} |",
                a.uav_id,
                u.speed_mps.min,
                u.speed_mps.max,
                t.length_m,
                a.window_s.min,
                a.window_s.max,
                a.rank,
                opt(a.arrival_time_s),
                opt(a.speed_mps),
                t.grid_cost.total,
                t.cost.total
            );
        }
        let fused = fused_terrain(terrain, &mission, ctl)?;
        let file_name = format!("tracks-{name}.svg");
        figures.push(Figure { file_name: file_name.clone(), svg: render_svg(&r.result, &fused, &mission) });
        let _ = writeln!(md, "\n![{name} tracks]({file_name})\n");
        cases.push((format!("{name} example"), r.result.coordination.clone()));
    }
    let case_refs: Vec<(&str, &Coordination)> = cases.iter().map(|(n, c)| (n.as_str(), c)).collect();
    figures.push(Figure {
        file_name: "arrivals.svg".into(),
        svg: arrival_timeline("Arrival windows and planned arrivals", &case_refs),
    });
    md.push_str("![arrival timeline](arrivals.svg)\n");
    let flown = [("one UAV", single), ("simultaneous", inputs.simultaneous), ("sequential", inputs.sequential)];
    flown_table(&mut md, &runner, terrain, &flown, settings, &mut times)?;
    let timings = timings_markdown(&times, t0.elapsed().as_secs_f64());
    Ok(Report { markdown: md, timings, figures })
}

/// (e): per UAV of each mission, the method's grid `J`, the grid optimum's, the
/// fillet-flown and the lattice-flown `J`, the method kept and the flown `J` over the
/// grid optimum (docs/spec.md §8).
fn flown_table(
    md: &mut String,
    runner: &Runner,
    terrain: &Grid,
    missions: &[(&str, &Mission)],
    settings: &ReproduceSettings,
    times: &mut Vec<(String, f64)>,
) -> Result<(), PlanError> {
    let _ = writeln!(md, "\n## (e) Flown tracks: the fillet and the curvature-aware lattice\n");
    md.push_str(
        "Beyond the method: the flown track is the better of the grid track shortcut and filleted and the \
         lattice search's (docs/spec.md §8). `grid optimum` is `optimal`'s grid `J` for the same UAV.\n\n",
    );
    md.push_str(
        "| mission | UAV | R (m) | method's grid J | grid optimum | fillet J | lattice J | flown | flown / optimum |\n",
    );
    md.push_str("|---|---|---:|---:|---:|---:|---:|---|---:|\n");
    for (name, m) in missions {
        let method = runner.run(terrain, &with(m, settings, m.planner.algorithm, None, None))?;
        let optimal = runner.run(terrain, &with(m, settings, Algorithm::Optimal, None, None))?;
        times.push((format!("(e) {name}, the method and `optimal`"), method.ms + optimal.ms));
        for (t, o) in method.result.tracks.iter().zip(&optimal.result.tracks) {
            let Some(f) = t.flyable else { continue };
            let lattice = f.lattice.map_or("-".to_string(), |l| format!("{:.1}", l.cost));
            let _ = writeln!(
                md,
                "| {name} | {} | {:.0} | {:.1} | {:.1} | {:.1} | {lattice} | {} | {:.3} |",
                t.uav_id,
                t.turn_radius_m,
                t.grid_cost.total,
                o.grid_cost.total,
                f.fillet.cost,
                match f.method {
                    FlyableMethod::Lattice => "lattice",
                    FlyableMethod::Fillet => "fillet",
                },
                t.cost.total / o.grid_cost.total
            );
        }
    }
    Ok(())
}
