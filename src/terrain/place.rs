//! Bringing a grid read in its file's CRS and units into its metric planning frame.

use proj4rs::Proj;

use super::crs::{CrsError, PlanningFrame, TerrainCrs};
use crate::terrain::grid::{GeodeticAnchor, Georef, Grid, Point2, Projection, bilinear};

/// Boundary points per edge used to find a geographic grid's extent in its frame.
const EDGE_POINTS: usize = 32;

/// Places a grid given in `crs`'s coordinates and units (as read from the file) in
/// its planning frame, in metres.
///
/// * Projected CRS: cell sizes, origin and heights are scaled to metres (a
///   linear map: the frame is the CRS itself with `+units=m`).
/// * Geographic CRS (degrees): the frame is a transverse Mercator (scale 1) about
///   the centre of the grid's outer extent; the grid is resampled onto a regular
///   lattice in it whose cell is the file's cell at the centre, bilinear in
///   longitude and latitude, no-data outside the file's extent. The frame's scale
///   error over the extent is kept in [`Georef::projection`].
///
/// Either way the georeference gets the frame, the CRS names and the file's height
/// unit, and a geodetic anchor at the centre of the extent (for display).
///
/// # Errors
/// [`CrsError::BadExtent`] when a geographic extent is not valid longitudes and
/// latitudes or cannot be projected, or the placed grid is invalid.
pub fn place(grid: &Grid, crs: &TerrainCrs) -> Result<Grid, CrsError> {
    let (mut placed, projection) = if crs.geographic {
        let (g, p) = resample_geographic(grid, crs)?;
        (g, Some(p))
    } else {
        (scale_projected(grid, crs)?, None)
    };
    let frame = match crs.projected_frame_proj4() {
        Some(proj4) => PlanningFrame::parse(&proj4)?,
        None => {
            let p = projection.as_ref().expect("a geographic placement has a projection");
            PlanningFrame::transverse_mercator(p.lat0_deg, p.lon0_deg, Point2::zeros())?
        }
    };
    let centre = (placed.origin() + placed.far_corner()) / 2.0;
    let (lat_deg, lon_deg) = frame
        .lat_lon_of(centre)
        .ok_or_else(|| CrsError::BadExtent(format!("the centre of the grid is outside {}", crs.name())))?;
    placed.georef = Georef {
        crs: Some(crs.horizontal_name()),
        geodetic_anchor: Some(GeodeticAnchor { x_m: centre.x, y_m: centre.y, lat_deg, lon_deg }),
        projection,
        frame: Some(frame),
        vertical_crs: crs.vertical_name(),
        height_unit: Some(crs.height_unit),
    };
    Ok(placed)
}

fn invalid(e: impl std::fmt::Display) -> CrsError {
    CrsError::BadExtent(format!("invalid terrain grid: {e}"))
}

/// A projected grid in feet or metres, in metres.
fn scale_projected(grid: &Grid, crs: &TerrainCrs) -> Result<Grid, CrsError> {
    let (k, vk) = (crs.linear_unit.to_metre(), crs.height_unit.to_metre());
    let heights = grid.heights().iter().map(|h| h * vk).collect();
    Grid::new(grid.cols(), grid.rows(), grid.dx() * k, grid.dy() * k, grid.origin() * k, heights).map_err(invalid)
}

/// Resamples a grid in degrees onto a regular lattice of its transverse Mercator.
fn resample_geographic(grid: &Grid, crs: &TerrainCrs) -> Result<(Grid, Projection), CrsError> {
    let (lo, hi) = (grid.origin(), grid.far_corner());
    let finite = [lo.x, lo.y, hi.x, hi.y].iter().all(|v| v.is_finite());
    if !finite || lo.y < -89.0 || hi.y > 89.0 || hi.x - lo.x > 180.0 {
        return Err(CrsError::BadExtent(format!(
            "the geographic extent ({}, {}) to ({}, {}) is not valid longitudes and latitudes within -89 to 89",
            lo.x, lo.y, hi.x, hi.y
        )));
    }
    let (lon0, lat0) = ((lo.x + hi.x) / 2.0, (lo.y + hi.y) / 2.0);
    let frame = PlanningFrame::transverse_mercator(lat0, lon0, Point2::zeros())?;
    let file = Proj::from_proj_string(crs.proj4)
        .map_err(|e| CrsError::Unsupported { code: crs.horizontal, reason: format!("its definition: {e}") })?;
    let outside = || CrsError::BadExtent(format!("the extent cannot be projected about ({lat0}, {lon0})"));
    let to_plane = |lon: f64, lat: f64| frame.planar_from_crs(&file, (lon, lat)).ok_or_else(outside);
    let (dlon, dlat) = (grid.dx(), grid.dy());
    let dx = (to_plane(lon0 + dlon / 2.0, lat0)? - to_plane(lon0 - dlon / 2.0, lat0)?).norm();
    let dy = (to_plane(lon0, lat0 + dlat / 2.0)? - to_plane(lon0, lat0 - dlat / 2.0)?).norm();
    let (mut min, mut max) = (Point2::repeat(f64::INFINITY), Point2::repeat(f64::NEG_INFINITY));
    for i in 0..=EDGE_POINTS {
        let t = i as f64 / EDGE_POINTS as f64;
        let (lon, lat) = (lo.x + t * (hi.x - lo.x), lo.y + t * (hi.y - lo.y));
        for p in [to_plane(lon, lo.y)?, to_plane(lon, hi.y)?, to_plane(lo.x, lat)?, to_plane(hi.x, lat)?] {
            min = min.inf(&p);
            max = max.sup(&p);
        }
    }
    let cols = ((max.x - min.x) / dx - 1e-9).ceil().max(1.0) as usize;
    let rows = ((max.y - min.y) / dy - 1e-9).ceil().max(1.0) as usize;
    if cols.saturating_mul(rows) > grid.len().saturating_mul(4).saturating_add(64) {
        return Err(CrsError::BadExtent(format!("resampled in metres the grid would have {cols} x {rows} cells")));
    }
    let vk = crs.height_unit.to_metre();
    let mut heights = Vec::with_capacity(cols * rows);
    for row in 0..rows {
        for col in 0..cols {
            let p = min + Point2::new((col as f64 + 0.5) * dx, (row as f64 + 0.5) * dy);
            let h = match frame.planar_to_crs(&file, p) {
                Some((lon, lat)) if lon >= lo.x && lon <= hi.x && lat >= lo.y && lat <= hi.y => {
                    let src = Point2::new(lon, lat);
                    bilinear(grid.heights(), grid.cols(), grid.rows(), dlon, dlat, lo, src).map_or(f64::NAN, |h| h * vk)
                }
                _ => f64::NAN,
            };
            heights.push(h);
        }
    }
    let placed = Grid::new(cols, rows, dx, dy, min, heights).map_err(invalid)?;
    let scale_error_ppm = frame.scale_error_ppm(placed.origin(), placed.far_corner()).ok_or_else(outside)?;
    let max_error_m =
        frame.anchor_error_m(Point2::zeros(), placed.origin(), placed.far_corner()).ok_or_else(outside)?;
    let projection =
        Projection { kind: "transverse_mercator".into(), lat0_deg: lat0, lon0_deg: lon0, max_error_m, scale_error_ppm };
    Ok((placed, projection))
}
