use super::*;
use crate::terrain::grid::Point2;

/// `utm-zone.csv`: `crs,lon,lat,x,y` from pyproj (x, y in the CRS's own unit).
const UTM_ZONE: &str = include_str!("../../../tests/fixtures/crs/utm-zone.csv");

fn frame_of(crs: &TerrainCrs) -> PlanningFrame {
    PlanningFrame::parse(&crs.projected_frame_proj4().unwrap()).unwrap()
}

#[test]
fn whole_zones_agree_with_proj_to_well_under_a_millimetre() {
    let mut worst: std::collections::BTreeMap<String, (f64, f64)> = Default::default();
    for line in UTM_ZONE.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let crs = TerrainCrs::parse(f[0]).unwrap();
        let frame = frame_of(&crs);
        let v: Vec<f64> = f[1..].iter().map(|s| s.parse().unwrap()).collect();
        let (lon, lat, k) = (v[0], v[1], crs.linear_unit.to_metre());
        let truth = Point2::new(v[2] * k, v[3] * k);
        let forward = (frame.planar_of(lat, lon).unwrap() - truth).norm();
        let (lat2, lon2) = frame.lat_lon_of(truth).unwrap();
        let inverse = crate::terrain::geo::vincenty_distance_m(lat, lon, lat2, lon2);
        let w = worst.entry(f[0].to_string()).or_default();
        *w = (w.0.max(forward), w.1.max(inverse));
    }
    assert_eq!(worst.len(), 3, "{worst:?}");
    for (crs, (forward, inverse)) in &worst {
        eprintln!("{crs}: worst forward {forward:.3e} m, inverse {inverse:.3e} m");
        assert!(*forward < 1e-6 && *inverse < 1e-6, "{crs}: {forward} {inverse}");
    }
}

#[test]
fn codes_parse_and_name_what_is_wrong() {
    let nc = TerrainCrs::parse("epsg:2264+6360").unwrap();
    assert_eq!(
        (nc.linear_unit, nc.height_unit, nc.name()),
        (LengthUnit::UsSurveyFoot, LengthUnit::UsSurveyFoot, "EPSG:2264+6360".to_string())
    );
    let frame = nc.projected_frame_proj4().unwrap();
    assert!(frame.contains("+units=m") && !frame.contains("us-ft"), "{frame}");
    assert_eq!(TerrainCrs::parse("EPSG:2264 6360").unwrap(), nc, "a `+` decoded from a query is a space");
    assert!(TerrainCrs::parse("EPSG:4326").unwrap().geographic);
    assert_eq!(TerrainCrs::parse("EPSG:32616").unwrap().linear_unit, LengthUnit::Metre);
    for bad in ["32616", "EPSG:", "EPSG:abc", "EPSG:0", "EPSG:32616+", "EPSG:70000"] {
        assert!(matches!(TerrainCrs::parse(bad), Err(CrsError::Syntax(_))), "{bad}");
    }
    let unknown = TerrainCrs::parse("EPSG:9999").unwrap_err();
    assert_eq!(unknown, CrsError::UnknownCode(9999));
    assert!(unknown.to_string().contains("EPSG:9999"));
    assert_eq!(TerrainCrs::parse("EPSG:32616+1234").unwrap_err(), CrsError::UnknownVertical(1234));
    assert!(matches!(TerrainCrs::from_epsg(4272, None), Err(CrsError::Unsupported { code: 4272, .. })));
}

#[test]
fn an_anchored_frame_puts_the_anchor_where_it_was_given() {
    let at = Point2::new(1234.5, -678.0);
    let f = PlanningFrame::transverse_mercator(36.3, -84.2, at).unwrap();
    let (lat, lon) = f.lat_lon_of(at).unwrap();
    assert!((lat - 36.3).abs() < 1e-12 && (lon + 84.2).abs() < 1e-12, "{lat} {lon}");
    // north-up and true-scale on the meridian: 1 km north is 1 km on the ellipsoid
    let (lat2, lon2) = f.lat_lon_of(at + Point2::new(0.0, 1000.0)).unwrap();
    let d = crate::terrain::geo::vincenty_distance_m(lat, lon, lat2, lon2);
    assert!((d - 1000.0).abs() < 1e-6 && (lon2 - lon).abs() < 1e-12, "{d}");
    let small = f.anchor_error_m(at, at, at + Point2::new(6570.0, 4590.0)).unwrap();
    let large = f.anchor_error_m(at, at, at + Point2::new(60_000.0, 60_000.0)).unwrap();
    assert!(small > 0.0 && small < 0.01 && large > 100.0 * small, "{small} {large}");
    assert!(f.scale_error_ppm(at, at + Point2::new(6570.0, 4590.0)).unwrap() < 1.0);
}
