//! The command line: `plan`, `coordinate` and `reproduce` call the core directly.
//!
//! Output flags are the same wherever they mean something: `--out` says where the
//! output goes (a file for the JSON of `plan` and `coordinate`, default stdout; the
//! directory of `reproduce`'s report), `--pretty` indents JSON, and `--timings`
//! adds wall-clock timings to `plan`'s result (`reproduce` always writes its run
//! times apart, to `timings.md`).

pub mod progress;

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand};

use crate::planning::coordination::{CoordinationRequest, coordinate};
use crate::planning::position::{PositionError, Resolved};
use crate::planning::{Grid, Mission, PlanError, PlanOptions, Progress, RunControl, plan_checked};
use crate::request::json::parse_json;
use crate::request::shape::Schema;
use crate::request::{MissionRequest, OnTerrainError, on_terrain};
use crate::terrain::crs::TerrainCrs;
use crate::terrain::formats::{ReadLimits, read_terrain_in};
use crate::terrain::synthetic::{generate, paper_preset};
use progress::{Interrupted, PlanBar, ctrl_c_flag};

/// Plans threat-avoiding 3D tracks for UAV teams and coordinates their arrival.
#[derive(Debug, Parser)]
#[command(name = "uav-planner", version, about, args_conflicts_with_subcommands = true)]
pub struct Cli {
    /// What to do; without a subcommand the HTTP service starts (`serve`).
    #[command(subcommand)]
    pub command: Option<Command>,
    /// The service's flags, when no subcommand is given (same as `serve`).
    #[command(flatten)]
    pub serve: crate::service::config::ServeArgs,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Plan a mission over a terrain and print the result JSON on stdout.
    Plan(PlanArgs),
    /// Coordinate arrival times for given track lengths and print the result JSON.
    Coordinate(CoordinateArgs),
    /// Run the HTTP service (the default).
    Serve(Box<crate::service::config::ServeArgs>),
    /// Exit 0 when the service on `--listen` answers `/livez` (for container health checks).
    Healthcheck {
        /// Address of the service.
        #[arg(long, env = "UAV_LISTEN", default_value = "127.0.0.1:8080")]
        listen: std::net::SocketAddr,
    },
    /// Print the OpenAPI document (YAML) on stdout.
    Openapi,
    /// Run the method's published experiments on the `paper` preset and write
    /// `report.md` with its SVG figures, and the run times in `timings.md`, into a
    /// directory.
    Reproduce {
        /// The directory to write into (created if missing).
        #[arg(long)]
        out: PathBuf,
    },
}

/// Where and how a subcommand's JSON result is written.
#[derive(Debug, Args)]
pub struct JsonOutput {
    /// Pretty-print the JSON.
    #[arg(long)]
    pub pretty: bool,
    /// Write the JSON to this file instead of stdout.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

impl JsonOutput {
    /// Writes `value` as JSON (and a newline) to `--out` or stdout.
    ///
    /// # Errors
    /// When the value does not serialise or the file cannot be written.
    pub fn write<T: serde::Serialize>(&self, value: &T) -> Result<()> {
        let mut text = to_json(value, self.pretty)?;
        text.push('\n');
        match &self.out {
            Some(path) => std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display())),
            None => {
                print!("{text}");
                Ok(())
            }
        }
    }
}

/// Arguments of `coordinate`.
#[derive(Debug, Args)]
pub struct CoordinateArgs {
    /// A coordination request JSON file (`-` for stdin).
    pub request: PathBuf,
    /// Where the result goes.
    #[command(flatten)]
    pub output: JsonOutput,
}

/// Arguments of `plan`.
#[derive(Debug, Args)]
pub struct PlanArgs {
    /// A DEM file (ESRI ASCII, Surfer DSAA/DSBB/DSRB, GeoTIFF) or `paper` for the
    /// method's synthetic 420 x 420 preset.
    #[arg(long)]
    pub terrain: String,
    /// The DEM's CRS, `EPSG:NNNN[+VVVV]`, for a file that names none (ESRI ASCII,
    /// Surfer); a GeoTIFF's own must match. Coordinates and heights become metres.
    #[arg(long)]
    pub crs: Option<String>,
    /// The mission JSON file (`-` for stdin). Points may be `{x, y}` or, on a terrain
    /// with a position on Earth, `{lat, lon}`; `terrain_id` and `time_budget_s` are
    /// accepted and ignored.
    #[arg(long)]
    pub mission: PathBuf,
    /// Worker threads for the ABC runs and UAVs (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Add wall-clock timings per stage to the result (they differ run to run).
    #[arg(long)]
    pub timings: bool,
    /// Where the result goes.
    #[command(flatten)]
    pub output: JsonOutput,
    /// Largest terrain accepted, in cells.
    #[arg(long, default_value_t = crate::terrain::DEFAULT_MAX_CELLS)]
    pub max_cells: u64,
}

fn read_input(path: &Path) -> Result<Vec<u8>> {
    if path == Path::new("-") {
        let mut buf = Vec::new();
        std::io::Read::read_to_end(&mut std::io::stdin(), &mut buf)?;
        return Ok(buf);
    }
    std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))
}

/// A DEM file's bytes: a regular, non-empty file is mapped (no heap copy and no
/// zeroed buffer for a 400 MB GeoTIFF; docs/large-terrains.md), anything else
/// (`-` for stdin, a pipe) is read. The file must not be changed while it is read:
/// like other tools that map their input, a file truncated under the reader ends
/// the process (SIGBUS).
fn terrain_bytes(path: &Path) -> Result<Box<dyn std::ops::Deref<Target = [u8]>>> {
    let regular = path != Path::new("-") && std::fs::metadata(path).is_ok_and(|m| m.is_file() && m.len() > 0);
    if regular && let Ok(file) = std::fs::File::open(path) {
        // SAFETY: the map is only read, by the terrain parser, before this function's
        // caller returns; the file is the user's input, which the doc comment asks
        // not to be modified meanwhile (as `rg` and GDAL do with theirs).
        if let Ok(map) = unsafe { memmap2::Mmap::map(&file) } {
            return Ok(Box::new(map));
        }
    }
    Ok(Box::new(read_input(path)?))
}

/// Loads a terrain argument: `paper` or a DEM file.
///
/// # Errors
/// When the file cannot be read or parsed.
pub fn load_terrain(arg: &str, max_cells: u64) -> Result<Grid> {
    load_terrain_in(arg, max_cells, None)
}

/// [`load_terrain`] with the DEM's CRS given (`EPSG:NNNN[+VVVV]`, see `plan --crs`).
///
/// # Errors
/// As [`load_terrain`]; an unknown CRS, or one given for `paper`.
pub fn load_terrain_in(arg: &str, max_cells: u64, crs: Option<&str>) -> Result<Grid> {
    let crs = crs.map(TerrainCrs::parse).transpose().context("--crs")?;
    if arg == "paper" {
        anyhow::ensure!(crs.is_none(), "--crs is for a DEM file, not the synthetic `paper` terrain");
        return Ok(generate(&paper_preset(), max_cells)?);
    }
    let bytes = terrain_bytes(Path::new(arg))?;
    let limits = ReadLimits { max_cells };
    let (grid, _) = read_terrain_in(&bytes, &limits, crs.as_ref()).with_context(|| format!("terrain {arg}"))?;
    Ok(grid)
}

fn to_json<T: serde::Serialize>(value: &T, pretty: bool) -> Result<String> {
    Ok(if pretty { serde_json::to_string_pretty(value)? } else { serde_json::to_string(value)? })
}

/// Parses a request file as the service parses a body: no data after the document,
/// the JSON shape of the OpenAPI schema (no array for an object), the field named.
fn parse_request<T: serde::de::DeserializeOwned + Schema>(bytes: &[u8]) -> Result<T> {
    Ok(parse_json(bytes)?)
}

/// Runs `plan`, with a progress bar on a terminal's stderr; Ctrl-C cancels it.
///
/// # Errors
/// Bad input files, an invalid mission, an unreachable target; [`Interrupted`]
/// after a Ctrl-C (nothing is written).
pub fn run_plan(args: &PlanArgs) -> Result<()> {
    let cancel = ctrl_c_flag();
    let grid = load_terrain_in(&args.terrain, args.max_cells, args.crs.as_deref())?;
    let resolved = read_mission(&args.mission, &grid)?;
    let options = PlanOptions { record_timings: args.timings };
    let pool = match args.threads {
        Some(0) => bail!("--threads must be at least 1"),
        Some(n) => Some(rayon::ThreadPoolBuilder::new().num_threads(n).build()?),
        None => None,
    };
    let bar = PlanBar::new();
    let report = |p: Progress| bar.report(p);
    let ctl = RunControl::new(cancel, &report);
    let plan = || plan_checked(&grid, &resolved.mission, &options, &ctl);
    let result = match &pool {
        Some(pool) => pool.install(plan),
        None => plan(),
    };
    bar.clear();
    let result = result.map_err(|e| match e {
        PlanError::Canceled => Interrupted("plan cancelled (Ctrl-C); no result written".into()).into(),
        PlanError::OffTerrain(f) => PlanError::OffTerrain(resolved.explain(f)).into(),
        e => anyhow::Error::from(e),
    })?;
    args.output.write(&result)
}

/// Reads a mission file as the service reads a request (its envelope's keys ignored),
/// converts its points to the terrain's frame and checks its endpoints there: each
/// check once, as the service does, so the plan runs unchecked ([`plan_checked`]).
fn read_mission(path: &Path, grid: &Grid) -> Result<Resolved> {
    let context = || format!("mission {}", path.display());
    let request = MissionRequest::parse(&read_input(path)?).with_context(context)?;
    request.validate().with_context(context)?;
    let no_origin = |field: String| anyhow::anyhow!("{field}: is given as lat/lon, but the terrain has no position");
    on_terrain(request.mission, grid).map_err(|e| match e {
        // What the planner itself refuses, worded as it words it.
        OnTerrainError::Position(PositionError::OutOfRange(f)) => PlanError::Invalid(f).into(),
        OnTerrainError::OffTerrain(f) => PlanError::OffTerrain(f).into(),
        OnTerrainError::Position(PositionError::NoGeodeticOrigin { field }) => no_origin(field).context(context()),
        OnTerrainError::Position(PositionError::Invalid(f)) => anyhow::anyhow!("{f}").context(context()),
    })
}

/// Runs `coordinate`.
///
/// # Errors
/// A bad request file.
pub fn run_coordinate(args: &CoordinateArgs) -> Result<()> {
    let path = &args.request;
    let request: CoordinationRequest =
        parse_request(&read_input(path)?).with_context(|| format!("request {}", path.display()))?;
    let result = coordinate(&request)?;
    args.output.write(&result)
}

/// The report of `reproduce`: the paper preset and the bundled example missions
/// (compiled in, so the command works from any directory), built by
/// [`crate::report::reproduce`] at the missions' own settings.
///
/// # Errors
/// A plan that fails.
pub fn bundled_report() -> Result<crate::report::Report> {
    bundled_report_steered(crate::report::ReproduceControl::unattended())
}

/// [`bundled_report`] under a cancel flag and progress.
///
/// # Errors
/// A plan that fails; [`PlanError::Canceled`] once the flag is set.
pub fn bundled_report_steered(steer: crate::report::ReproduceControl) -> Result<crate::report::Report> {
    let parse = |name: &str, text: &str| -> Result<Mission> {
        serde_json::from_str(text).with_context(|| format!("bundled example {name}"))
    };
    let single = parse("paper-mission", include_str!("../examples/paper-mission.json"))?;
    let simultaneous = parse("paper-3uav-simultaneous", include_str!("../examples/paper-3uav-simultaneous.json"))?;
    let sequential = parse("paper-3uav-sequential", include_str!("../examples/paper-3uav-sequential.json"))?;
    let terrain = load_terrain("paper", u64::MAX)?;
    let inputs = crate::report::ReproduceInputs {
        terrain: &terrain,
        terrain_name: "paper",
        single: &single,
        simultaneous: &simultaneous,
        sequential: &sequential,
    };
    let settings = crate::report::ReproduceSettings::default();
    Ok(crate::report::reproduce_steered(&inputs, &settings, steer)?)
}

/// Runs `reproduce`: [`bundled_report`] written to `out` (`report.md`, the
/// figures, `timings.md`), with a bar counting the plans on a terminal's stderr;
/// Ctrl-C stops it (nothing is written).
///
/// # Errors
/// A plan that fails, or a file that cannot be written; [`Interrupted`] after a
/// Ctrl-C, saying how many plans were done.
pub fn run_reproduce(out: &Path) -> Result<()> {
    use crate::report::{PLANS, ReproduceControl};
    let cancel = ctrl_c_flag();
    let bar = progress::count_bar(PLANS);
    let done = |n: usize| bar.set_position(n as u64);
    let steer = ReproduceControl { ctl: RunControl::new(cancel, &|_| {}), plan_done: &done };
    let report = bundled_report_steered(steer);
    let finished = bar.position();
    bar.finish_and_clear();
    let report = match report {
        Err(e) if matches!(e.downcast_ref::<PlanError>(), Some(PlanError::Canceled)) => {
            let msg = format!("reproduce cancelled (Ctrl-C) after {finished} of {PLANS} plans; nothing written");
            return Err(Interrupted(msg).into());
        }
        r => r?,
    };
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let write = |name: &str, text: &str| {
        let path = out.join(name);
        std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))
    };
    write("report.md", &report.markdown)?;
    for f in &report.figures {
        write(&f.file_name, &f.svg)?;
    }
    write("timings.md", &report.timings)?;
    eprintln!(
        "wrote {}, {} figures and the run times in {}",
        out.join("report.md").display(),
        report.figures.len(),
        out.join("timings.md").display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planning::{Georef, Point2};

    /// `plan`'s message for a mission file holding `target` on a 200 m flat terrain.
    fn refusal(target: &str, georef: Georef) -> (String, String) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.json");
        let mission = format!(r#"{{"target": {target}, "uavs": [{{"id": "a", "start": {{"x": 15, "y": 15}}}}]}}"#);
        std::fs::write(&path, mission).unwrap();
        let mut grid = Grid::new(20, 20, 10.0, 10.0, Point2::new(0.0, 0.0), vec![50.0; 400]).unwrap();
        grid.georef = georef;
        (format!("{:#}", read_mission(&path, &grid).unwrap_err()), format!("mission {}: ", path.display()))
    }

    /// What the planner refused before the checks moved ahead of it is worded as it
    /// words it; what reading refuses names the file.
    #[test]
    fn a_refused_mission_reads_as_before_the_checks_moved_out_of_the_planner() {
        let far_east = Georef::anchored(Point2::new(99_999_990.0, 0.0), 0.0, 0.0);
        let (e, _) = refusal(r#"{"lat": 0.0, "lon": 0.001}"#, far_east);
        assert!(e.starts_with("invalid mission: target.x: must be within [-100000000, 100000000]"), "{e}");
        let (e, _) = refusal(r#"{"x": 500, "y": 15}"#, Georef::default());
        assert!(e.starts_with("not on passable terrain: target: (500, 15) lies outside the terrain"), "{e}");
        let (e, file) = refusal(r#"{"lat": 47.0, "lon": 8.0}"#, Georef::default());
        assert_eq!(e, format!("{file}target: is given as lat/lon, but the terrain has no position"));
        let (e, file) = refusal(r#"{"x": 1e9, "y": 15}"#, Georef::default());
        assert_eq!(e, format!("{file}target.x: target.x: must be within [-100000000, 100000000], got 1000000000"));
    }
}
