//! The reproduction report on a reduced setting: a coarse version of the paper
//! terrain and few ABC iterations. Checks the tables and that every figure parses.

use resvg::usvg;
use uav_planner::planning::RunControl;
use uav_planner::planning::mission::{Mission, Xy};
use uav_planner::report::{PLANS, ReproduceControl, ReproduceInputs, ReproduceSettings, reproduce_steered};
use uav_planner::terrain::synthetic::{SyntheticSpec, generate, paper_preset};

fn example(name: &str) -> Mission {
    let path = format!("{}/examples/{name}.json", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

#[test]
fn the_report_has_every_table_and_its_figures_parse() {
    // The paper's 12.6 km square at 105 m cells instead of 30 m.
    let spec = SyntheticSpec { cols: 120, rows: 120, cell_m: 105.0, origin: Xy { x: 0.0, y: 0.0 }, ..paper_preset() };
    let terrain = generate(&spec, 1 << 20).unwrap();
    let (single, simultaneous, sequential) =
        (example("paper-mission"), example("paper-3uav-simultaneous"), example("paper-3uav-sequential"));
    let inputs = ReproduceInputs {
        terrain: &terrain,
        terrain_name: "paper (coarse)",
        single: &single,
        simultaneous: &simultaneous,
        sequential: &sequential,
    };
    // Steered as the command line steers it: every plan is counted, in order.
    let counted = std::sync::Mutex::new(Vec::new());
    let done = |n: usize| counted.lock().unwrap().push(n);
    let steer = ReproduceControl { ctl: RunControl::unattended(), plan_done: &done };
    let report = reproduce_steered(&inputs, &ReproduceSettings { iterations: Some(8), runs: Some(2) }, steer).unwrap();
    assert_eq!(*counted.lock().unwrap(), (1..=PLANS).collect::<Vec<_>>(), "each of the {PLANS} plans is counted");
    let md = &report.markdown;
    for heading in ["## (a)", "## (b)", "## (c)", "## (d)", "### simultaneous", "### sequential"] {
        assert!(md.contains(heading), "missing {heading}");
    }
    // (a): one row per planner with fuel, height, threat and total columns.
    assert!(md.contains("| planner | fuel (m) | height (m) | fuel + height/2 | threat | total J |"));
    for planner in ["| `astar` |", "| `hybrid` |", "| `optimal` |"] {
        assert!(md.contains(planner), "{planner}");
    }
    let optimal_row = md.lines().find(|l| l.starts_with("| `optimal` |")).unwrap();
    assert_eq!(optimal_row.split('|').nth(7).unwrap().trim(), "1.0000", "optimal is its own reference");
    // (b) and (c): populations 100 and 30 at 5 waypoints, 8 waypoints at 100.
    assert!(md.contains("| 100 | 5 |") && md.contains("| 30 | 5 |") && md.contains("| 100 | 8 |"));
    // (d): states, windows, arrivals and speeds for three UAVs each.
    assert!(md.contains("State: **simultaneous**") && md.contains("State: **sequential, interval dt = "));
    assert_eq!(md.lines().filter(|l| l.starts_with("| uav-")).count(), 6);
    // Every linked figure is there and parses as SVG.
    let names: Vec<&str> = report.figures.iter().map(|f| f.file_name.as_str()).collect();
    assert_eq!(
        names,
        [
            "tracks-planners.svg",
            "convergence.svg",
            "waypoints.svg",
            "tracks-simultaneous.svg",
            "tracks-sequential.svg",
            "arrivals.svg"
        ]
    );
    for f in &report.figures {
        assert!(md.contains(&format!("]({})", f.file_name)), "{} not linked", f.file_name);
        usvg::Tree::from_str(&f.svg, &usvg::Options::default()).unwrap_or_else(|e| panic!("{}: {e}", f.file_name));
        let doc = usvg::roxmltree::Document::parse(&f.svg).unwrap();
        let count = |class: &str| doc.descendants().filter(|n| n.attribute("class") == Some(class)).count();
        match f.file_name.as_str() {
            "convergence.svg" | "waypoints.svg" => assert_eq!(count("series"), 2),
            "arrivals.svg" => assert_eq!((count("window"), count("arrival")), (6, 6)),
            _ => assert_eq!(count("track"), 3),
        }
    }
}

/// `docs/reproduction` is what `reproduce` writes for this commit, byte for byte:
/// the report and figures hold no run-dependent figure (the run times go to
/// `timings.md`, which git ignores), so regenerating it leaves the tree clean.
#[test]
fn the_committed_report_is_what_this_commit_reproduces() {
    let report = uav_planner::cli::bundled_report().unwrap();
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/reproduction");
    let committed = |name: &str| std::fs::read_to_string(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    let stale = "stale: regenerate with `cargo run --release -- reproduce --out docs/reproduction`";
    assert!(committed("report.md") == report.markdown, "report.md is {stale}");
    for f in &report.figures {
        assert!(committed(&f.file_name) == f.svg, "{} is {stale}", f.file_name);
    }
    assert!(!report.markdown.contains(" ms") && !report.markdown.contains("time (ms)"), "no run times in report.md");
    assert!(report.timings.contains("| plan | time (ms) |") && report.timings.contains("Total time"));
    let ignored = std::fs::read_to_string(dir.join("../../.gitignore")).unwrap();
    assert!(ignored.lines().any(|l| l == "/docs/reproduction/timings.md"), "timings.md is ignored");
}
