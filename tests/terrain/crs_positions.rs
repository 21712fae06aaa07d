//! Every terrain knows its CRS: the fixtures read through the server's reader
//! (`read_terrain_in`) convert planar points to WGS 84 and back as PROJ does
//! (pyproj references in `tests/fixtures/crs/*.csv`), within 1 mm.

use serde_json::Value;
use uav_planner::terrain::crs::TerrainCrs;
use uav_planner::terrain::formats::{ReadLimits, read_terrain_in};
use uav_planner::terrain::{Grid, Point2, vincenty_distance_m};

const MM: f64 = 1e-3;

fn fixture(path: &str) -> Vec<u8> {
    std::fs::read(format!("{}/tests/fixtures/{path}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

fn read(dem: &str, crs: Option<&str>) -> Grid {
    let crs = crs.map(|c| TerrainCrs::parse(c).unwrap());
    read_terrain_in(&fixture(&format!("dem/{dem}")), &ReadLimits::default(), crs.as_ref()).unwrap().0
}

/// The CSV's rows as maps from column name to value.
fn csv(name: &str) -> Vec<std::collections::HashMap<String, f64>> {
    let text = String::from_utf8(fixture(&format!("crs/{name}"))).unwrap();
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().unwrap().split(',').map(str::to_string).collect();
    lines.map(|l| head.iter().cloned().zip(l.split(',').map(|v| v.parse().unwrap())).collect()).collect()
}

/// Checks both directions at every reference point; returns the worst error, metres.
fn check_both_ways(grid: &Grid, rows: &[std::collections::HashMap<String, f64>], label: &str) -> f64 {
    assert!(rows.len() >= 100, "{label}: {} rows", rows.len());
    let mut worst = 0.0_f64;
    for r in rows {
        let (p, lat, lon) = (Point2::new(r["x_m"], r["y_m"]), r["lat"], r["lon"]);
        let (lat2, lon2) = grid.georef.lat_lon_of(p).unwrap_or_else(|| panic!("{label}: no position"));
        let inverse = vincenty_distance_m(lat, lon, lat2, lon2);
        let forward = (grid.georef.planar_of(lat, lon).unwrap() - p).norm();
        assert!(inverse < MM && forward < MM, "{label} at {r:?}: {inverse} m / {forward} m");
        worst = worst.max(inverse).max(forward);
    }
    worst
}

/// A projected set: the reference cell centres are the grid's, in metres.
fn check_projected(grid: &Grid, csv_name: &str, label: &str) {
    let rows = csv(csv_name);
    for r in &rows {
        let centre = grid.cell_center(r["col"] as usize, r["row"] as usize);
        let d = (centre - Point2::new(r["x_m"], r["y_m"])).norm();
        assert!(d < MM, "{label}: cell ({}, {}) centre {centre:?} is {d} m off", r["col"], r["row"]);
    }
    let worst = check_both_ways(grid, &rows, label);
    eprintln!("{label}: worst {worst:.2e} m");
}

#[test]
fn utm_geotiff_reads_its_crs_and_converts_exactly() {
    let grid = read("ridge-utm.tif", None);
    assert_eq!(grid.georef.crs.as_deref(), Some("EPSG:32616"));
    check_projected(&grid, "ridge-utm.csv", "ridge-utm.tif");
}

#[test]
fn utm_ascii_grid_with_a_given_crs_converts_exactly() {
    let bare = read("ridge-utm.asc", None);
    assert!(bare.georef.lat_lon_of(Point2::new(400_045.0, 4_060_045.0)).is_none(), "no CRS, no position");
    let grid = read("ridge-utm.asc", Some("EPSG:32616"));
    check_projected(&grid, "ridge-utm.csv", "ridge-utm.asc + EPSG:32616");
}

#[test]
fn southern_utm_converts_exactly() {
    let grid = read("ridge-utm33s.tif", None);
    assert_eq!(grid.georef.crs.as_deref(), Some("EPSG:32733"));
    check_projected(&grid, "ridge-utm33s.csv", "ridge-utm33s.tif");
}

#[test]
fn state_plane_in_us_feet_is_planned_in_metres() {
    let grid = read("ridge-ncspcs-ftus.tif", None);
    assert_eq!(grid.georef.crs.as_deref(), Some("EPSG:2264"));
    assert_eq!(grid.georef.vertical_crs.as_deref(), Some("EPSG:6360"));
    let ft = 1200.0 / 3937.0;
    assert!((grid.dx() - 300.0 * ft).abs() < 1e-9 && (grid.dy() - 300.0 * ft).abs() < 1e-9, "{}", grid.dx());
    check_projected(&grid, "ridge-ncspcs-ftus.csv", "ridge-ncspcs-ftus.tif");
    let manifest: Value = serde_json::from_slice(&fixture("dem/manifest-crs.json")).unwrap();
    let set = manifest["sets"].as_array().unwrap().iter().find(|s| s["name"] == "ridge-ncspcs-ftus").unwrap();
    for s in set["samples"].as_array().unwrap() {
        let (x, y, z) = (s["x"].as_f64().unwrap(), s["y"].as_f64().unwrap(), s["z"].as_f64().unwrap());
        let h = grid.sample(Point2::new(x * ft, y * ft)).unwrap();
        assert!((h - z * ft).abs() < 1e-3, "height at ({x}, {y}) ftUS: {h} m, expected {} m", z * ft);
    }
}

#[test]
fn geographic_dem_is_planned_in_a_transverse_mercator_about_its_centre() {
    let grid = read("ridge-wgs84.tif", None);
    assert_eq!(grid.georef.crs.as_deref(), Some("EPSG:4326"));
    let frame = grid.georef.frame.as_ref().unwrap().proj4().to_string();
    assert!(frame.starts_with("+proj=tmerc"), "{frame}");
    let projection = grid.georef.projection.as_ref().unwrap();
    assert!(projection.scale_error_ppm > 0.0 && projection.scale_error_ppm < 1.0, "{projection:?}");
    let worst = check_both_ways(&grid, &csv("ridge-wgs84.csv"), "ridge-wgs84.tif");
    eprintln!("ridge-wgs84.tif: worst {worst:.2e} m, scale error {} ppm", projection.scale_error_ppm);
}

#[test]
fn a_given_crs_must_match_the_geotiffs_own() {
    let bytes = fixture("dem/ridge-utm.tif");
    let other = TerrainCrs::parse("EPSG:32617").unwrap();
    let e = read_terrain_in(&bytes, &ReadLimits::default(), Some(&other)).unwrap_err().to_string();
    assert!(e.contains("EPSG:32617") && e.contains("EPSG:32616"), "{e}");
    let same = TerrainCrs::parse("EPSG:32616").unwrap();
    assert!(read_terrain_in(&bytes, &ReadLimits::default(), Some(&same)).is_ok());
}

#[test]
fn plan_crs_places_a_terrain_file_as_the_upload_does() {
    use uav_planner::cli::load_terrain_in;
    let asc = format!("{}/tests/fixtures/dem/ridge-utm.asc", env!("CARGO_MANIFEST_DIR"));
    let grid = load_terrain_in(&asc, 25_000_000, Some("EPSG:32616")).unwrap();
    check_projected(&grid, "ridge-utm.csv", "plan --crs EPSG:32616");
    assert!(load_terrain_in(&asc, 25_000_000, None).unwrap().georef.frame.is_none());
    let e = load_terrain_in(&asc, 25_000_000, Some("EPSG:9999")).unwrap_err();
    assert!(format!("{e:#}").contains("EPSG:9999"), "{e:#}");
    assert!(load_terrain_in("paper", 1_000_000, Some("EPSG:32616")).is_err());
}
