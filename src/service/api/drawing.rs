//! Grids decimated for drawing: a terrain's heights (`/v1/terrains/{id}/heights`)
//! and a job's fused terrain (`/v1/jobs/{id}/layers/fused.json`), every `stride`-th
//! cell of an optional window, so a page asks for about its screen's size and, on
//! a zoom, for the visible window at that size. The kept cells' values are the
//! grid's own (no averaging): the full-resolution layers (`fused.asc`) hold the
//! same numbers at those cells.
//!
//! The fused view is made from the stored result's mission and the fused terrain
//! of the replica's grid cache, as `fused.asc` is: no planning space is built.

use axum::extract::{Path, State};
use serde::{Deserialize, Serialize};
use utoipa::{IntoParams, ToSchema};

use super::extract::ApiQuery;
use crate::service::api::error::{ApiError, Code, Problem};
use crate::service::api::exports::with_job;
use crate::service::api::state::AppState;
use crate::terrain::grid::window::Window;
use crate::terrain::{Grid, Point2};

/// A grid decimated for drawing (`drawing::decimate`): `z[row][col]` at
/// `(x[col], y[row])` (cell centres, metres; row 0 south), `null` for no-data.
#[derive(Debug, Serialize, ToSchema)]
pub struct HeightsView {
    /// Every `stride`-th cell is kept along both axes.
    pub stride: u64,
    /// The grid column of `x[0]` (the window's first; then every `stride`-th).
    pub first_col: u64,
    /// The grid row of `y[0]` (row 0 south).
    pub first_row: u64,
    /// Column centres, metres east.
    pub x: Vec<f64>,
    /// Row centres, metres north.
    pub y: Vec<f64>,
    /// Heights, metres; `null` for no-data.
    pub z: Vec<Vec<Option<f64>>>,
}

/// The largest `max_cells` a drawing route answers.
pub const MAX_DRAW_CELLS: u64 = 1_000_000;
/// `max_cells` when none is asked for.
pub const DEFAULT_DRAW_CELLS: u64 = 40_000;

/// `?max_cells=&x_min=&x_max=&y_min=&y_max=` of the drawing routes.
#[derive(Debug, Clone, Default, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct DrawQuery {
    /// Largest number of samples returned (the window is decimated by the smallest
    /// whole stride that fits); 1 to 1 000 000, default 40 000.
    #[param(minimum = 1, maximum = 1000000)]
    pub max_cells: Option<u64>,
    /// West edge of the window, metres (planar frame); default the terrain's.
    pub x_min: Option<f64>,
    /// East edge of the window, metres; default the terrain's.
    pub x_max: Option<f64>,
    /// South edge of the window, metres; default the terrain's.
    pub y_min: Option<f64>,
    /// North edge of the window, metres; default the terrain's.
    pub y_max: Option<f64>,
}

impl DrawQuery {
    /// The asked `max_cells`, checked.
    ///
    /// # Errors
    /// `422 invalid_field` (`max_cells`) outside 1 to [`MAX_DRAW_CELLS`].
    pub fn max_cells(&self) -> Result<u64, ApiError> {
        let max = self.max_cells.unwrap_or(DEFAULT_DRAW_CELLS);
        if !(1..=MAX_DRAW_CELLS).contains(&max) {
            return Err(ApiError::new(Code::InvalidField, "max_cells must be 1 to 1000000").field("max_cells"));
        }
        Ok(max)
    }

    /// The edges checked on their own (finite, each below its other edge), before
    /// anything is loaded.
    ///
    /// # Errors
    /// `422 invalid_field` naming the edge.
    pub fn check(&self) -> Result<(), ApiError> {
        self.max_cells()?;
        for (name, v) in [("x_min", self.x_min), ("x_max", self.x_max), ("y_min", self.y_min), ("y_max", self.y_max)] {
            if v.is_some_and(|v| !v.is_finite()) {
                return Err(ApiError::new(Code::InvalidField, format!("{name} must be a finite number")).field(name));
            }
        }
        for (lo, hi, name, other) in
            [(self.x_min, self.x_max, "x_min", "x_max"), (self.y_min, self.y_max, "y_min", "y_max")]
        {
            if let (Some(lo), Some(hi)) = (lo, hi)
                && lo >= hi
            {
                return Err(ApiError::new(Code::InvalidField, format!("{name} must be below {other}")).field(name));
            }
        }
        Ok(())
    }

    /// The cells of `g` the window covers: those whose centres lie in it, with the
    /// cells holding its corners (so never empty), clipped to `g`.
    ///
    /// # Errors
    /// As [`DrawQuery::check`], and `422 invalid_field` (`x_min`) for a window
    /// that misses the terrain.
    pub fn window(&self, g: &Grid) -> Result<Window, ApiError> {
        self.check()?;
        let (lo, hi) = (g.origin(), g.far_corner());
        let (x0, x1) = (self.x_min.unwrap_or(lo.x), self.x_max.unwrap_or(hi.x));
        let (y0, y1) = (self.y_min.unwrap_or(lo.y), self.y_max.unwrap_or(hi.y));
        if x0 >= hi.x || x1 <= lo.x || y0 >= hi.y || y1 <= lo.y || x0 >= x1 || y0 >= y1 {
            let detail = format!(
                "the window x {x0}..{x1}, y {y0}..{y1} misses the terrain (x {}..{}, y {}..{})",
                lo.x, hi.x, lo.y, hi.y
            );
            return Err(ApiError::new(Code::InvalidField, detail).field("x_min"));
        }
        Ok(Window::covering(g, Point2::new(x0.max(lo.x), y0.max(lo.y)), Point2::new(x1.min(hi.x), y1.min(hi.y))))
    }
}

/// The smallest whole stride `s` with `ceil(cols / s) * ceil(rows / s) <= max`.
pub fn stride(cols: usize, rows: usize, max: u64) -> usize {
    let mut s = (((cols * rows) as f64 / max as f64).sqrt().floor() as usize).max(1);
    while (cols.div_ceil(s) * rows.div_ceil(s)) as u64 > max {
        s += 1;
    }
    s
}

/// Every `stride`-th cell of the asked window of `g`, from its south-west cell.
/// O(kept cells).
///
/// # Errors
/// As [`DrawQuery::window`].
pub fn decimate(g: &Grid, q: &DrawQuery) -> Result<HeightsView, ApiError> {
    let w = q.window(g)?;
    let s = stride(w.cols, w.rows, q.max_cells()?);
    let cols: Vec<usize> = (w.col..w.col + w.cols).step_by(s).collect();
    let rows: Vec<usize> = (w.row..w.row + w.rows).step_by(s).collect();
    Ok(HeightsView {
        stride: s as u64,
        first_col: w.col as u64,
        first_row: w.row as u64,
        x: cols.iter().map(|&c| g.cell_center(c, 0).x).collect(),
        y: rows.iter().map(|&r| g.cell_center(0, r).y).collect(),
        z: rows.iter().map(|&r| cols.iter().map(|&c| g.get(c, r)).collect()).collect(),
    })
}

/// A job's fused terrain (the DEM with its threat mountains, what `fused.asc`
/// holds), decimated for drawing.
#[utoipa::path(get, path = "/v1/jobs/{id}/layers/fused.json", tag = "exports",
    params(("id" = String, Path, description = "Job id"), DrawQuery),
    responses(
        (status = 200, description = "Decimated fused terrain", body = HeightsView),
        (status = 400, description = "Malformed query", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "API key missing or wrong", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "The job has no result", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "max_cells out of range or a window off the terrain (`invalid_field`), or past --export-timeout (`export_timeout`)", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn fused_view(
    State(state): State<AppState>,
    Path(id): Path<String>,
    ApiQuery(q): ApiQuery<DrawQuery>,
) -> Result<axum::Json<HeightsView>, ApiError> {
    q.check()?;
    let view = with_job(&state, &id, move |f, ctl| decimate(&*f.fused(ctl)?, &q)).await?;
    Ok(axum::Json(view))
}
