//! Terrain formats against the DEM fixtures (tests/fixtures/dem/manifest.json),
//! round trips through every writer, hostile inputs and property tests.

use proptest::prelude::*;
use proptest::test_runner::{Config as ProptestConfig, RngSeed};
use serde_json::Value;
use uav_planner::planning::{Grid, GridError, Point2};
use uav_planner::terrain::formats::{
    FormatError, ReadLimits, TerrainFormat, detect_format, read_terrain, write_dsaa, write_dsbb, write_dsrb,
    write_esri_ascii, write_geotiff_f32,
};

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
    assert_eq!((grid.dx(), grid.dy()), (f(&cell[0]), f(&cell[1])), "{name}: cell size");
    let ll = set["lower_left_corner"].as_array().unwrap();
    assert!(close(grid.origin().x, f(&ll[0]), 1e-12), "{name}: x0 {}", grid.origin().x);
    assert!(close(grid.origin().y, f(&ll[1]), 1e-12), "{name}: y0 {}", grid.origin().y);
    let int16 = name.contains("int16");
    for s in set["samples"].as_array().unwrap() {
        let (x, y, z) = (f(&s["x"]), f(&s["y"]), f(&s["z"]));
        let want = if int16 { z.round() } else { z };
        let got = grid.sample(Point2::new(x, y)).unwrap_or_else(|| panic!("{name}: no data at ({x}, {y})"));
        assert!((got - want).abs() < 1e-6, "{name}: z({x}, {y}) = {got}, want {want}");
    }
    if name.ends_with(".tif") {
        assert_eq!(grid.georef.crs.as_deref(), set["crs"].as_str(), "{name}: crs");
    }
}

/// Checks the geographic (`ridge-wgs84`) grid: resampled on load onto a transverse
/// Mercator about the centre of its extent (positions are checked against PROJ in
/// `tests/terrain/crs_positions.rs`).
fn check_geographic(set: &Value, name: &str, grid: &Grid) {
    let proj = grid.georef.projection.as_ref().expect("a projection is reported");
    assert_eq!(proj.kind, "transverse_mercator");
    let cell = set["cell_size"].as_array().unwrap();
    let ll = set["lower_left_corner"].as_array().unwrap();
    let (cols, rows) = (set["cols"].as_f64().unwrap(), set["rows"].as_f64().unwrap());
    let lat0 = f(&ll[1]) + rows * f(&cell[1]) / 2.0;
    let lon0 = f(&ll[0]) + cols * f(&cell[0]) / 2.0;
    assert!(close(proj.lat0_deg, lat0, 1e-12) && close(proj.lon0_deg, lon0, 1e-12), "{proj:?}");
    assert!(grid.georef.planar_of(lat0, lon0).unwrap().norm() < 1e-6, "the frame's origin is the centre");
    assert!(grid.dx() > 74.0 && grid.dx() < 76.0, "{name}: dx {} m", grid.dx());
    assert!(grid.dy() > 92.0 && grid.dy() < 93.0, "{name}: dy {} m", grid.dy());
    let cells = (grid.cols() * grid.rows()) as f64;
    assert!((cells / (cols * rows) - 1.0).abs() < 0.1, "{name}: {} x {}", grid.cols(), grid.rows());
    assert!(proj.scale_error_ppm > 0.0 && proj.scale_error_ppm < 1.0, "{name}: {proj:?}");
    // bilinear resampling stays within the file's heights and close to its samples
    let (lo, hi) = grid.z_range();
    let (z_min, z_max) = (f(&set["z_min"]), f(&set["z_max"]));
    assert!(lo >= z_min && hi <= z_max, "{name}: z range {lo}..{hi}");
    for s in set["samples"].as_array().unwrap() {
        let (lon, lat, z) = (f(&s["x"]), f(&s["y"]), f(&s["z"]));
        let p = grid.georef.planar_of(lat, lon).unwrap();
        let got = grid.sample(p).unwrap_or_else(|| panic!("{name}: no data at ({lon}, {lat})"));
        assert!((got - z).abs() < 0.05 * (z_max - z_min), "{name}: z({lon}, {lat}) = {got}, want {z}");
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
            assert_eq!(detect_format(&bytes), Some(expected_format(driver)), "{name}");
            let (grid, format) = read(&bytes).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(format, expected_format(driver));
            if set["crs"] == "EPSG:4326" {
                check_geographic(set, name, &grid);
            } else {
                assert_eq!(grid.cols() as u64, set["cols"].as_u64().unwrap(), "{name}");
                assert_eq!(grid.rows() as u64, set["rows"].as_u64().unwrap(), "{name}");
                assert_eq!(grid.nodata_count() as u64, set["nodata_cells"].as_u64().unwrap(), "{name}");
                let (lo, hi) = grid.z_range();
                assert_eq!((lo, hi), (f(&set["z_min"]), f(&set["z_max"])), "{name}: z range");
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
    for name in ["ridge-utm.asc", "ridge-utm-dsaa.grd", "ridge-utm-dsbb.grd", "ridge-utm-dsrb.grd"] {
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
    assert!(close(a.dx(), b.dx(), 1e-7) && close(a.dy(), b.dy(), 1e-7), "{what}: cell size");
    let scale = a.dx().max(a.dy());
    for (p, q) in [(a.origin(), b.origin()), (a.far_corner(), b.far_corner())] {
        assert!((p - q).norm() <= 1e-9 * (scale + p.norm()), "{what}: corner {p:?} vs {q:?}");
    }
    for (i, (&x, &y)) in a.heights().iter().zip(b.heights()).enumerate() {
        assert_eq!(x.is_nan(), y.is_nan(), "{what}: no-data mask at {i}");
        if !x.is_nan() {
            let want = if precision == Precision::F32 { x as f32 as f64 } else { x };
            assert_eq!(want, y, "{what}: height at {i}");
        }
    }
}

/// Every writer, its format and the precision it keeps.
fn write_all(g: &Grid) -> Vec<(TerrainFormat, Vec<u8>, Precision)> {
    vec![
        (TerrainFormat::EsriAscii, write_esri_ascii(g).into_bytes(), Precision::Exact),
        (TerrainFormat::SurferDsaa, write_dsaa(g).into_bytes(), Precision::Exact),
        (TerrainFormat::SurferDsbb, write_dsbb(g).expect("dsbb"), Precision::F32),
        (TerrainFormat::SurferDsrb, write_dsrb(g), Precision::Exact),
        (TerrainFormat::GeoTiff, write_geotiff_f32(g).expect("tiff"), Precision::F32),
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

// ---------------------------------------------------------------- hostile input

fn small_grid() -> Grid {
    let h = vec![1.0, 2.0, f64::NAN, 4.0, 5.5, 6.0];
    Grid::new(3, 2, 10.0, 20.0, Point2::new(100.0, 200.0), h).unwrap()
}

/// Overwrites a classic little-endian TIFF's first-directory tag value.
fn patch_tiff_tag(bytes: &mut [u8], tag: u16, value: u32) {
    let ifd = u32::from_le_bytes(bytes[4..8].try_into().unwrap()) as usize;
    let n = u16::from_le_bytes(bytes[ifd..ifd + 2].try_into().unwrap()) as usize;
    for i in 0..n {
        let e = ifd + 2 + 12 * i;
        if u16::from_le_bytes(bytes[e..e + 2].try_into().unwrap()) == tag {
            match u16::from_le_bytes(bytes[e + 2..e + 4].try_into().unwrap()) {
                3 => bytes[e + 8..e + 10].copy_from_slice(&(value as u16).to_le_bytes()),
                4 => bytes[e + 8..e + 12].copy_from_slice(&value.to_le_bytes()),
                t => panic!("tag {tag} has type {t}"),
            }
            return;
        }
    }
    panic!("tag {tag} not found");
}

fn dsbb(nx: i16, ny: i16, values: &[f32]) -> Vec<u8> {
    let mut b = b"DSBB".to_vec();
    b.extend_from_slice(&nx.to_le_bytes());
    b.extend_from_slice(&ny.to_le_bytes());
    for v in [0.0f64, 10.0, 0.0, 10.0, 0.0, 1.0] {
        b.extend_from_slice(&v.to_le_bytes());
    }
    values.iter().for_each(|v| b.extend_from_slice(&v.to_le_bytes()));
    b
}

/// DSRB bytes of `small_grid()` with nRow, nCol replaced and the body cut to `keep`.
fn dsrb_with_size(rows: i32, cols: i32, keep: usize) -> Vec<u8> {
    let mut b = write_dsrb(&small_grid());
    b[20..24].copy_from_slice(&rows.to_le_bytes());
    b[24..28].copy_from_slice(&cols.to_le_bytes());
    b.truncate(keep);
    b
}

/// A float32 TIFF built with the `tiff` encoder directly, with georeference tags.
fn raw_tiff(w: u32, h: u32, data: &[f32], transform: Option<[f64; 16]>) -> Vec<u8> {
    use tiff::encoder::{TiffEncoder, colortype::Gray32Float};
    use tiff::tags::Tag;
    let mut out = std::io::Cursor::new(Vec::new());
    let mut enc = TiffEncoder::new(&mut out).unwrap();
    let mut img = enc.new_image::<Gray32Float>(w, h).unwrap();
    match transform {
        Some(t) => img.encoder().write_tag(Tag::ModelTransformationTag, &t[..]).unwrap(),
        None => {
            img.encoder().write_tag(Tag::ModelPixelScaleTag, &[1.0, 1.0, 0.0][..]).unwrap();
            img.encoder().write_tag(Tag::ModelTiepointTag, &[0.0, 0.0, 0.0, 0.0, 10.0, 0.0][..]).unwrap();
        }
    }
    img.write_data(data).unwrap();
    out.into_inner()
}

fn grid_err(r: Result<(Grid, TerrainFormat), FormatError>) -> GridError {
    match r {
        Err(FormatError::Grid(e)) => e,
        other => panic!("expected a grid error, got {other:?}"),
    }
}

/// Headers declaring a huge grid over a tiny body, one per format.
fn huge_headers() -> Vec<(&'static str, Vec<u8>)> {
    let mut tif = write_geotiff_f32(&small_grid()).unwrap();
    patch_tiff_tag(&mut tif, 256, 1_000_000);
    patch_tiff_tag(&mut tif, 257, 1_000_000);
    vec![
        ("asc", b"ncols 1000000\nnrows 1000000\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n".to_vec()),
        ("dsaa", b"DSAA\n1000000 1000000\n0 1\n0 1\n0 1\n1 2\n".to_vec()),
        ("dsbb (i16 maximum)", dsbb(i16::MAX, i16::MAX, &[1.0, 2.0])),
        ("dsrb", dsrb_with_size(1_000_000, 1_000_000, 120)),
        ("tiff", tif),
    ]
}

#[test]
fn a_huge_declared_size_is_refused_before_allocating() {
    for (what, bytes) in huge_headers() {
        match grid_err(read(&bytes)) {
            GridError::TooManyCells { cells, limit } => {
                assert!(cells > limit && limit == uav_planner::terrain::DEFAULT_MAX_CELLS, "{what}: {cells} {limit}")
            }
            e => panic!("{what}: {e}"),
        }
    }
    // a lower limit applies to every fixture
    for name in fixture_names() {
        let r = read_terrain(&fixture(&name), &ReadLimits { max_cells: 1000 });
        assert!(matches!(grid_err(r), GridError::TooManyCells { cells: 3723, limit: 1000 }), "{name}");
    }
}

#[test]
fn zero_sized_grids_are_refused() {
    let mut tif = write_geotiff_f32(&small_grid()).unwrap();
    patch_tiff_tag(&mut tif, 256, 0);
    let inputs: Vec<(&str, Vec<u8>)> = vec![
        ("asc", b"ncols 0\nnrows 3\nxllcorner 0\nyllcorner 0\ncellsize 1\n1\n".to_vec()),
        ("dsaa", b"DSAA\n0 3\n0 1\n0 1\n0 1\n".to_vec()),
        ("dsbb", dsbb(0, 3, &[])),
        ("dsrb", dsrb_with_size(2, 0, 1000)),
        ("tiff", tif),
    ];
    for (what, bytes) in inputs {
        assert!(matches!(grid_err(read(&bytes)), GridError::Empty { .. }), "{what}");
    }
}

#[test]
fn all_no_data_and_infinite_heights_are_refused() {
    let blank = 1.70141e38f32;
    let mut dsrb_blank = write_dsrb(&small_grid());
    let n = dsrb_blank.len();
    for i in 0..6 {
        dsrb_blank[n - 8 * (i + 1)..n - 8 * i].copy_from_slice(&f64::NAN.to_le_bytes());
    }
    let all_nan: Vec<(&str, Vec<u8>)> = vec![
        ("asc", b"ncols 2\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1\nNODATA_value -9999\n-9999 nan\n".to_vec()),
        ("dsaa", b"DSAA\n2 2\n0 1\n0 1\n0 1\n1.70141e38 1.70141e38 2e38 NaN\n".to_vec()),
        ("dsbb", dsbb(2, 2, &[blank; 4])),
        ("dsrb", dsrb_blank),
        ("tiff", raw_tiff(2, 2, &[f32::NAN; 4], None)),
    ];
    for (what, bytes) in all_nan {
        assert_eq!(grid_err(read(&bytes)), GridError::AllNoData, "{what}");
    }
    let infinite: Vec<(&str, Vec<u8>)> = vec![
        ("asc", b"ncols 2\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 inf\n".to_vec()),
        ("dsaa", b"DSAA\n2 2\n0 1\n0 1\n0 1\n1 -inf 2 3\n".to_vec()),
        ("dsbb", dsbb(2, 2, &[1.0, f32::INFINITY, 2.0, 3.0])),
        ("tiff", raw_tiff(2, 2, &[1.0, 2.0, f32::NEG_INFINITY, 3.0], None)),
    ];
    for (what, bytes) in infinite {
        assert!(matches!(grid_err(read(&bytes)), GridError::InfiniteHeight { .. }), "{what}");
    }
}

#[test]
fn garbage_gives_typed_errors_with_useful_messages() {
    assert_eq!(read(b"").unwrap_err(), FormatError::UnknownFormat);
    assert_eq!(read(b"hello, world").unwrap_err(), FormatError::UnknownFormat);
    assert_eq!(read(&[0u8; 64]).unwrap_err(), FormatError::UnknownFormat);
    let e = read(b"DSAA\n3 3\n0 1\n0 1\n0 1\n1 2 3\n4 five 6\n7 8 9\n").unwrap_err();
    assert!(matches!(e, FormatError::Syntax { line: 7, .. }), "{e:?}");
    assert_eq!(e.to_string(), "Surfer 6 text grid (DSAA), line 7: `five` is not a number (height 5 of 9)");
    let e = read(b"ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n").unwrap_err();
    assert_eq!(e.to_string(), "ESRI ASCII grid: the header declares 4 heights but the file holds 3");
    let e = read(b"DSBB\x02\x00\x02\x00").unwrap_err();
    assert!(matches!(e, FormatError::Truncated { offset: 8, needed: 8, available: 0, .. }), "{e:?}");
    assert!(e.to_string().contains("truncated"), "{e}");
    let mut short = write_dsbb(&small_grid()).unwrap();
    short.truncate(60);
    let e = read(&short).unwrap_err();
    assert!(e.to_string().contains("the heights at byte 56 needs 24 bytes, but only 4 remain"), "{e}");
    assert!(matches!(read(b"II*\0\xff\xff\xff\xff"), Err(FormatError::Malformed { .. })));
    assert!(matches!(read(b"DSRB"), Err(FormatError::Truncated { .. })));
    let e = read(b"ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\nbogus 1\n").unwrap_err();
    assert!(matches!(e, FormatError::Syntax { line: 5, .. }), "{e:?}");
}

#[test]
fn unsupported_tiffs_are_named() {
    use tiff::encoder::{TiffEncoder, colortype::RGB8};
    let mut out = std::io::Cursor::new(Vec::new());
    TiffEncoder::new(&mut out).unwrap().write_image::<RGB8>(2, 2, &[0u8; 12]).unwrap();
    let e = read(out.get_ref()).unwrap_err();
    assert!(matches!(e, FormatError::Unsupported { .. }), "{e:?}");
    assert!(e.to_string().contains("single grey band"), "{e}");
    let mut t = [0.0; 16];
    (t[0], t[1], t[3], t[4], t[5], t[7], t[15]) = (1.0, 0.5, 100.0, 0.5, -1.0, 200.0, 1.0);
    let e = read(&raw_tiff(2, 2, &[1.0; 4], Some(t))).unwrap_err();
    assert!(e.to_string().contains("rotated"), "{e}");
    // an unrotated ModelTransformation is a valid georeference
    (t[1], t[4]) = (0.0, 0.0);
    let (g, _) = read(&raw_tiff(2, 2, &[1.0, 2.0, 3.0, 4.0], Some(t))).unwrap();
    assert_eq!((g.origin(), g.dx(), g.dy(), g.get(0, 0)), (Point2::new(100.0, 198.0), 1.0, 1.0, Some(3.0)));
    // no georeference at all
    use tiff::encoder::colortype::Gray32Float;
    let mut out = std::io::Cursor::new(Vec::new());
    TiffEncoder::new(&mut out).unwrap().write_image::<Gray32Float>(2, 2, &[1.0f32; 4]).unwrap();
    assert!(matches!(read(out.get_ref()), Err(FormatError::BadHeader { .. })));
}

// ---------------------------------------------------------------- property tests

fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        rng_seed: RngSeed::Fixed(0x7E55_A11A),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

prop_compose! {
    fn arb_grid()(cols in 2usize..7, rows in 2usize..7)
        (heights in proptest::collection::vec(prop_oneof![1 => Just(f64::NAN), 4 => -500.0f64..9000.0], cols * rows),
         cols in Just(cols), rows in Just(rows),
         dx in 0.02f64..500.0, aspect in 0.1f64..10.0,
         x0 in -1e6f64..1e6, y0 in -1e7f64..1e7) -> Grid {
        let mut heights = heights;
        if heights.iter().all(|h| h.is_nan()) {
            heights[0] = 1.0;
        }
        // within the cell-geometry bounds every reader applies (aspect at most 100)
        let dy = (dx * aspect).max(0.02);
        Grid::new(cols, rows, dx, dy, Point2::new(x0, y0), heights).unwrap()
    }
}

/// Files to damage: every fixture and every writer's output for one grid.
fn corpus() -> Vec<Vec<u8>> {
    let mut files: Vec<Vec<u8>> = fixture_names().iter().map(|n| fixture(n)).collect();
    files.extend(write_all(&small_grid()).into_iter().map(|(_, b, _)| b));
    files.extend(huge_headers().into_iter().map(|(_, b)| b));
    files
}

/// Reads under a modest limit; any result is fine, a panic fails the test.
fn survive(bytes: &[u8]) {
    let _ = read_terrain(bytes, &ReadLimits { max_cells: 200_000 });
}

proptest! {
    #![proptest_config(config(96))]

    #[test]
    fn random_grids_round_trip_through_every_format(g in arb_grid()) {
        round_trip(&g, "random grid");
    }
}

proptest! {
    #![proptest_config(config(256))]

    #[test]
    fn truncated_files_never_panic(file in 0usize..17, cut in 0.0f64..1.0) {
        let files = corpus();
        let bytes = &files[file % files.len()];
        survive(&bytes[..(cut * bytes.len() as f64) as usize]);
    }

    #[test]
    fn mutated_files_never_panic(
        file in 0usize..17,
        edits in proptest::collection::vec((0.0f64..1.0, any::<u8>()), 1..8),
        head in any::<bool>(),
    ) {
        let files = corpus();
        let mut bytes = files[file % files.len()].clone();
        // half the time aim at the first 128 bytes, where the headers are
        let span = if head { bytes.len().min(128) } else { bytes.len() };
        for (at, b) in edits {
            let i = ((at * span as f64) as usize).min(span.saturating_sub(1));
            if let Some(x) = bytes.get_mut(i) {
                *x = b;
            }
        }
        survive(&bytes);
    }

    #[test]
    fn random_bytes_never_panic(prefix in 0usize..6, tail in proptest::collection::vec(any::<u8>(), 0..200)) {
        let magic: [&[u8]; 6] = [b"II*\0", b"MM\0*", b"DSAA\n", b"DSBB", b"DSRB", b"ncols "];
        let mut bytes = magic[prefix].to_vec();
        bytes.extend(tail);
        survive(&bytes);
    }
}
