//! Terrain formats against the DEM fixtures (tests/fixtures/dem/manifest.json),
//! round trips through every writer, hostile inputs and property tests.

use std::io::Cursor;

use proptest::prelude::*;
use proptest::test_runner::{Config as ProptestConfig, RngSeed};
use serde_json::Value;
use uav_planner::planning::formats::{
    FormatError, ReadLimits, TerrainFormat, detect_format, read_terrain, write_dsaa, write_dsbb,
    write_dsrb, write_esri_ascii, write_geotiff_f32,
};
use uav_planner::planning::{EquirectangularFrame, Grid, GridError, Point2};

const DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/dem");

fn fixture(name: &str) -> Vec<u8> {
    std::fs::read(format!("{DIR}/{name}")).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn manifest() -> Value {
    serde_json::from_slice(&fixture("manifest.json")).expect("manifest.json parses")
}

fn fixture_names() -> Vec<String> {
    let m = manifest();
    let mut names = Vec::new();
    for set in m["sets"].as_array().unwrap() {
        for (_, file) in set["files"].as_object().unwrap() {
            names.push(file.as_str().unwrap().to_string());
        }
    }
    names
}

fn read(bytes: &[u8]) -> Result<(Grid, TerrainFormat), FormatError> {
    read_terrain(bytes, &ReadLimits::default())
}

fn expected_format(driver: &str) -> TerrainFormat {
    match driver {
        "AAIGrid" => TerrainFormat::EsriAscii,
        "GSAG" => TerrainFormat::SurferDsaa,
        "GSBG" => TerrainFormat::SurferDsbb,
        "GS7BG" => TerrainFormat::SurferDsrb,
        d if d.starts_with("GTiff") => TerrainFormat::GeoTiff,
        d => panic!("unknown driver {d}"),
    }
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

/// Checks a projected (`ridge-utm`) grid against its manifest entry.
fn check_planar(set: &Value, name: &str, grid: &Grid) {
    let cell = set["cell_size"].as_array().unwrap();
    assert_eq!(
        (grid.dx(), grid.dy()),
        (f(&cell[0]), f(&cell[1])),
        "{name}: cell size"
    );
    let ll = set["lower_left_corner"].as_array().unwrap();
    assert!(
        close(grid.origin().x, f(&ll[0]), 1e-12),
        "{name}: x0 {}",
        grid.origin().x
    );
    assert!(
        close(grid.origin().y, f(&ll[1]), 1e-12),
        "{name}: y0 {}",
        grid.origin().y
    );
    let int16 = name.contains("int16");
    for s in set["samples"].as_array().unwrap() {
        let (x, y, z) = (f(&s["x"]), f(&s["y"]), f(&s["z"]));
        let want = if int16 { z.round() } else { z };
        let got = grid
            .sample(Point2::new(x, y))
            .unwrap_or_else(|| panic!("{name}: no data at ({x}, {y})"));
        assert!(
            (got - want).abs() < 1e-6,
            "{name}: z({x}, {y}) = {got}, want {want}"
        );
    }
    if name.ends_with(".tif") {
        assert_eq!(
            grid.georef.crs.as_deref(),
            set["crs"].as_str(),
            "{name}: crs"
        );
    }
}

/// Checks the geographic (`ridge-wgs84`) grid: projected on load about its centre.
fn check_geographic(set: &Value, name: &str, grid: &Grid) {
    let frame = EquirectangularFrame::from_georef(&grid.georef).expect("a projection is reported");
    let proj = grid.georef.projection.as_ref().unwrap();
    let cell = set["cell_size"].as_array().unwrap();
    let ll = set["lower_left_corner"].as_array().unwrap();
    let (cols, rows) = (grid.cols() as f64, grid.rows() as f64);
    let lat0 = f(&ll[1]) + rows * f(&cell[1]) / 2.0;
    let lon0 = f(&ll[0]) + cols * f(&cell[0]) / 2.0;
    assert!(
        close(proj.lat0_deg, lat0, 1e-12) && close(proj.lon0_deg, lon0, 1e-12),
        "{proj:?}"
    );
    let origin = grid.georef.geodetic_origin.unwrap();
    assert_eq!(
        (origin.lat_deg, origin.lon_deg),
        (proj.lat0_deg, proj.lon0_deg)
    );
    assert!(
        grid.dx() > 74.0 && grid.dx() < 76.0,
        "{name}: dx {} m",
        grid.dx()
    );
    assert!(
        grid.dy() > 92.0 && grid.dy() < 93.0,
        "{name}: dy {} m",
        grid.dy()
    );
    assert!(
        proj.max_error_m > 0.0 && proj.max_error_m < 1.0,
        "{name}: max error {} m",
        proj.max_error_m
    );
    // the planar frame is centred on the terrain
    let centre = grid.origin() + (grid.far_corner() - grid.origin()) / 2.0;
    assert!(centre.norm() < 1e-6, "{centre:?}");
    for s in set["samples"].as_array().unwrap() {
        let (lon, lat, z) = (f(&s["x"]), f(&s["y"]), f(&s["z"]));
        let p = frame.forward(lon, lat);
        let got = grid
            .sample(p)
            .unwrap_or_else(|| panic!("{name}: no data at ({lon}, {lat})"));
        assert!(
            (got - z).abs() < 1e-6,
            "{name}: z({lon}, {lat}) = {got}, want {z}"
        );
    }
    assert_eq!(grid.georef.crs.as_deref(), Some("EPSG:4326"));
}

#[test]
fn every_fixture_is_detected_and_matches_the_manifest() {
    let m = manifest();
    let mut seen = 0;
    for set in m["sets"].as_array().unwrap() {
        for (driver, file) in set["files"].as_object().unwrap() {
            let name = file.as_str().unwrap();
            let bytes = fixture(name);
            assert_eq!(
                detect_format(&bytes),
                Some(expected_format(driver)),
                "{name}"
            );
            let (grid, format) = read(&bytes).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(format, expected_format(driver));
            assert_eq!(grid.cols() as u64, set["cols"].as_u64().unwrap(), "{name}");
            assert_eq!(grid.rows() as u64, set["rows"].as_u64().unwrap(), "{name}");
            assert_eq!(
                grid.nodata_count() as u64,
                set["nodata_cells"].as_u64().unwrap(),
                "{name}"
            );
            let (lo, hi) = grid.z_range();
            assert_eq!(
                (lo, hi),
                (f(&set["z_min"]), f(&set["z_max"])),
                "{name}: z range"
            );
            if set["crs"] == "EPSG:4326" {
                check_geographic(set, name, &grid);
            } else {
                check_planar(set, name, &grid);
            }
            seen += 1;
        }
    }
    assert_eq!(seen, 7);
}

#[test]
fn all_readers_agree_on_the_utm_fixture() {
    let (reference, _) = read(&fixture("ridge-utm.tif")).unwrap();
    for name in [
        "ridge-utm.asc",
        "ridge-utm-dsaa.grd",
        "ridge-utm-dsbb.grd",
        "ridge-utm-dsrb.grd",
    ] {
        let (g, _) = read(&fixture(name)).unwrap();
        assert_same(&reference, &g, Precision::Exact, name);
    }
}

#[derive(Clone, Copy, PartialEq, Debug)]
enum Precision {
    Exact,
    F32,
}

/// Same geometry (to rounding), same no-data mask, same heights.
fn assert_same(a: &Grid, b: &Grid, precision: Precision, what: &str) {
    assert_eq!((a.cols(), a.rows()), (b.cols(), b.rows()), "{what}: size");
    assert!(
        close(a.dx(), b.dx(), 1e-12) && close(a.dy(), b.dy(), 1e-12),
        "{what}: cell size"
    );
    let scale = a.dx().max(a.dy());
    for (p, q) in [(a.origin(), b.origin()), (a.far_corner(), b.far_corner())] {
        assert!(
            (p - q).norm() <= 1e-9 * (scale + p.norm()),
            "{what}: corner {p:?} vs {q:?}"
        );
    }
    for (i, (&x, &y)) in a.heights().iter().zip(b.heights()).enumerate() {
        assert_eq!(x.is_nan(), y.is_nan(), "{what}: no-data mask at {i}");
        if !x.is_nan() {
            let want = if precision == Precision::F32 {
                x as f32 as f64
            } else {
                x
            };
            assert_eq!(want, y, "{what}: height at {i}");
        }
    }
}

/// Every writer, its format and the precision it keeps.
fn write_all(g: &Grid) -> Vec<(TerrainFormat, Vec<u8>, Precision)> {
    vec![
        (
            TerrainFormat::EsriAscii,
            write_esri_ascii(g).into_bytes(),
            Precision::Exact,
        ),
        (
            TerrainFormat::SurferDsaa,
            write_dsaa(g).into_bytes(),
            Precision::Exact,
        ),
        (
            TerrainFormat::SurferDsbb,
            write_dsbb(g).expect("dsbb"),
            Precision::F32,
        ),
        (TerrainFormat::SurferDsrb, write_dsrb(g), Precision::Exact),
        (
            TerrainFormat::GeoTiff,
            write_geotiff_f32(g).expect("tiff"),
            Precision::F32,
        ),
    ]
}

fn round_trip(g: &Grid, what: &str) {
    for (format, bytes, precision) in write_all(g) {
        assert_eq!(detect_format(&bytes), Some(format), "{what} via {format}");
        let (back, got) = read(&bytes).unwrap_or_else(|e| panic!("{what} via {format}: {e}"));
        assert_eq!(got, format);
        assert_same(g, &back, precision, &format!("{what} via {format}"));
    }
}

#[test]
fn every_fixture_round_trips_through_every_writer() {
    for name in fixture_names() {
        let (g, _) = read(&fixture(&name)).unwrap();
        round_trip(&g, &name);
    }
}

#[test]
fn the_geotiff_writer_keeps_a_projected_crs() {
    let (g, _) = read(&fixture("ridge-utm.asc")).unwrap();
    let mut g2 = g.clone();
    g2.georef.crs = Some("EPSG:32616".into());
    let (back, _) = read(&write_geotiff_f32(&g2).unwrap()).unwrap();
    assert_eq!(back.georef.crs.as_deref(), Some("EPSG:32616"));
    // a grid projected from degrees is written in its metric frame, without a CRS
    let (geo, _) = read(&fixture("ridge-wgs84.tif")).unwrap();
    let (back, _) = read(&write_geotiff_f32(&geo).unwrap()).unwrap();
    assert_eq!(back.georef.crs, None);
    assert!(back.georef.projection.is_none());
}
