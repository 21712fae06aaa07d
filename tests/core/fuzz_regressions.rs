//! Every minimised input the fuzz targets (fuzz/, see docs/testing.md) failed on,
//! committed under tests/fixtures/fuzz/TARGET/, replayed through the target's
//! code path: each must give a typed error or a valid result, never a panic.

#[path = "../support/coordination_invariants.rs"]
mod coordination_invariants;

use std::path::PathBuf;

use uav_planner::planning::coordination::{CoordinationRequest, coordinate};
use uav_planner::planning::endpoints::check_endpoints;
use uav_planner::planning::validate::validate_mission;
use uav_planner::planning::{Grid, Mission, Point2};
use uav_planner::terrain::formats::{ReadLimits, TerrainFormat, read_terrain, read_terrain_as};

/// The committed inputs of one target, by file name (none when it found nothing).
fn inputs(target: &str) -> Vec<(String, Vec<u8>)> {
    let dir: PathBuf = [env!("CARGO_MANIFEST_DIR"), "tests/fixtures/fuzz", target].iter().collect();
    let Ok(entries) = std::fs::read_dir(&dir) else { return Vec::new() };
    let mut out: Vec<(String, Vec<u8>)> = entries
        .map(|e| {
            let path = e.expect("a directory entry").path();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
            (format!("{target}/{name}"), bytes)
        })
        .collect();
    out.sort();
    out
}

#[test]
fn terrain_inputs_give_a_grid_or_a_typed_error() {
    let limits = ReadLimits::default();
    for (name, bytes) in inputs("detect_dispatch") {
        if let Err(e) = read_terrain(&bytes, &limits) {
            assert!(!e.to_string().is_empty(), "{name}");
        }
    }
    let readers = [
        ("read_esri", TerrainFormat::EsriAscii),
        ("read_dsaa", TerrainFormat::SurferDsaa),
        ("read_dsbb", TerrainFormat::SurferDsbb),
        ("read_dsrb", TerrainFormat::SurferDsrb),
        ("read_geotiff", TerrainFormat::GeoTiff),
    ];
    for (target, format) in readers {
        for (name, bytes) in inputs(target) {
            match read_terrain_as(&bytes, format, &limits) {
                Ok(grid) => assert_eq!(grid.heights().len(), grid.cols() * grid.rows(), "{name}"),
                Err(e) => assert!(!e.to_string().is_empty(), "{name}"),
            }
        }
    }
}

#[test]
fn mission_inputs_parse_validate_and_check_without_panicking() {
    let terrain = Grid::new(2, 2, 1000.0, 1000.0, Point2::new(0.0, 0.0), vec![0.0, 1.0, 2.0, f64::NAN]).unwrap();
    for (name, bytes) in inputs("mission") {
        let Ok(mission) = serde_json::from_slice::<Mission>(&bytes) else { continue };
        if validate_mission(&mission).is_ok() {
            let _ = check_endpoints(&terrain, &mission);
            let payload = serde_json::to_string(&mission).unwrap_or_else(|e| panic!("{name}: {e}"));
            let back: Mission = serde_json::from_str(&payload).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert!(validate_mission(&back).is_ok(), "{name}");
        }
    }
}

#[test]
fn coordination_inputs_are_refused_or_solved_as_documented() {
    let cases = inputs("coordination");
    assert!(!cases.is_empty(), "the coordination target's findings are committed");
    for (name, bytes) in cases {
        let request: CoordinationRequest =
            serde_json::from_slice(&bytes).unwrap_or_else(|e| panic!("{name} is a request: {e}"));
        match coordinate(&request) {
            Ok(out) => coordination_invariants::check(&request, &out),
            Err(e) => assert!(!e.field.is_empty(), "{name}: {e}"),
        }
    }
}
