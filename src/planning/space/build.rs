//! The planning space of a mission over a terrain: the threats fused into it, the
//! minimum threat surface, the threat field and the cost weight (spec sections 2-4).

use std::sync::Arc;

use sha2::{Digest, Sha256};

use crate::planning::model::control::{Canceled, RunControl};
use crate::planning::model::error::PlanError;
use crate::planning::model::mission::Mission;
use crate::planning::space::PlanningSpace;
use crate::planning::space::surface::{FusedRows, Surface, SurfaceParams};
use crate::planning::space::threat::{Threat, ThreatField, fused_heights, fusion_key, peak_factors, peaks_top};
use crate::terrain::grid::Grid;
use crate::terrain::grid::window::Window;
use crate::terrain::peaks::PeakFactors;

/// Fuses the mission's threat mountains into the terrain and builds the minimum
/// threat surface, the threat field and the cost model (docs/spec.md §2-4).
///
/// # Errors
/// [`PlanError::Terrain`] (never for a checked grid).
///
/// Complexity: O(cells * (threats + passes)).
pub fn build_space(terrain: &Grid, mission: &Mission) -> Result<PlanningSpace, PlanError> {
    build_space_with(terrain, mission, &RunControl::unattended())
}

/// [`build_space`], polling the cancel flag of `ctl` in every pass over the cells.
///
/// # Errors
/// [`PlanError::Terrain`] (never for a checked grid), [`PlanError::Canceled`].
pub fn build_space_with(terrain: &Grid, mission: &Mission, ctl: &RunControl) -> Result<PlanningSpace, PlanError> {
    build_space_kept(terrain, mission, &NoSurfaces, ctl)
}

/// The terrain with the mission's threat mountains fused in (docs/spec.md §2): the
/// `surface.fused` of [`build_space_with`], without the surface. Polls the cancel
/// flag of `ctl` as [`fused_heights`] does.
///
/// # Errors
/// [`PlanError::Terrain`] (never for a checked grid), [`PlanError::Canceled`].
///
/// Complexity: O(cells * threat mountains).
pub fn fused_terrain(terrain: &Grid, mission: &Mission, ctl: &RunControl) -> Result<Grid, PlanError> {
    Ok(terrain.with_values(fused_heights(terrain, &Threat::all(&mission.threats), ctl)?)?)
}

/// The threat field of the mission on the lattice of `lattice` (its singularity
/// guard one cell): the `threats` of the planning space built over it. O(threats).
pub fn threat_field(mission: &Mission, lattice: &Grid) -> ThreatField {
    ThreatField::new(&Threat::all(&mission.threats), lattice.dx().min(lattice.dy()))
}

/// Where the surfaces built on one terrain are kept between plans (the service's
/// cache of a replica). The core never keeps one itself: [`NoSurfaces`] builds every
/// time. A key is [`surface_key`]'s, so one store must hold one terrain's surfaces.
pub trait SurfaceStore: Sync {
    /// The surface built under `key`, when kept.
    fn get(&self, key: &str) -> Option<Arc<Surface>>;
    /// Keeps a surface just built under `key`.
    fn keep(&self, key: &str, surface: Arc<Surface>);
}

/// No store: every plan builds its surface.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoSurfaces;

impl SurfaceStore for NoSurfaces {
    fn get(&self, _: &str) -> Option<Arc<Surface>> {
        None
    }
    fn keep(&self, _: &str, _: Arc<Surface>) {}
}

/// What shapes a mission's surface (docs/spec.md §3): its constraints' clearance,
/// climb limit (in radians), smoothing and ceiling.
pub fn surface_params(mission: &Mission) -> SurfaceParams {
    let c = &mission.constraints;
    SurfaceParams {
        clearance: c.clearance_m,
        max_climb: c.max_climb_deg.to_radians(),
        smoothing_cells: c.smoothing_cells,
        max_altitude: c.max_altitude_m,
    }
}

/// Everything a surface over a terrain is a function of besides the terrain: the
/// threat mountains fused in ([`fusion_key`]), the surface parameters (their bits),
/// the no-fly zones, and the window of the terrain it covers (`None`: all of it). A
/// SHA-256 in hex.
pub fn surface_key(mission: &Mission, window: Option<Window>) -> String {
    let p = surface_params(mission);
    let bits = [p.clearance, p.max_climb, p.max_altitude.unwrap_or(f64::NAN)].map(f64::to_bits);
    let zones = serde_json::to_string(&mission.no_fly_zones).unwrap_or_default();
    let key = format!(
        "fusion {}|params {bits:x?} {} {}|zones {zones}|window {window:?}",
        fusion_key(&Threat::all(&mission.threats)),
        p.smoothing_cells,
        p.max_altitude.is_some(),
    );
    hex::encode(Sha256::digest(key.as_bytes()))
}

/// [`build_space_with`] on `terrain`, the surface taken from `surfaces` when it
/// holds one under the same key (and kept there when built).
fn build_space_kept(
    terrain: &Grid,
    mission: &Mission,
    surfaces: &dyn SurfaceStore,
    ctl: &RunControl,
) -> Result<PlanningSpace, PlanError> {
    let key = surface_key(mission, None);
    let field = threat_field(mission, terrain);
    if let Some(surface) = surfaces.get(&key) {
        return Ok(PlanningSpace::new(surface, field, mission.cost.threat_weight));
    }
    let fused = fused_terrain(terrain, mission, ctl)?;
    let surface = Arc::new(Surface::build_with(fused, &surface_params(mission), &mission.no_fly_zones, ctl)?);
    surfaces.keep(&key, surface.clone());
    Ok(PlanningSpace::new(surface, field, mission.cost.threat_weight))
}

/// The space over `window` of `terrain` ([`crate::planning::plan::crop`]): its
/// surface is the whole terrain's there, bit for bit ([`Surface::build_in_window`],
/// on the window grown by `halo` cells to start with). Taken from `surfaces` when
/// kept there, or cut from the whole terrain's surface when that is kept.
pub(crate) fn build_space_in(
    terrain: &Grid,
    mission: &Mission,
    (window, halo): (Window, usize),
    surfaces: &dyn SurfaceStore,
    ctl: &RunControl,
) -> Result<PlanningSpace, PlanError> {
    if window.is_whole(terrain) {
        return build_space_kept(terrain, mission, surfaces, ctl);
    }
    let key = surface_key(mission, Some(window));
    let space = |surface| PlanningSpace::new(surface, threat_field(mission, terrain), mission.cost.threat_weight);
    if let Some(kept) = surfaces.get(&key) {
        return Ok(space(kept));
    }
    // A cut is O(window cells): not kept beside the surface it is cut from.
    if let Some(whole) = surfaces.get(&surface_key(mission, None)) {
        return Ok(space(Arc::new(whole.window((window.col, window.row), (window.cols, window.rows))?)));
    }
    let fused = FusedDem::new(terrain, mission, ctl)?;
    let (params, zones) = (surface_params(mission), &mission.no_fly_zones);
    let surface = Arc::new(Surface::build_in_window(&fused, &params, zones, (window, halo), ctl)??);
    surfaces.keep(&key, surface.clone());
    Ok(space(surface))
}

/// A mission's fused terrain read a stretch of a row at a time ([`FusedRows`]): the
/// DEM and its threat mountains' factors, no fused grid.
struct FusedDem<'a> {
    dem: &'a Grid,
    factors: PeakFactors,
    highest: f64,
}

impl<'a> FusedDem<'a> {
    /// O(cells) (the DEM's highest cell) + O((cols + rows) * peaks).
    fn new(dem: &'a Grid, mission: &Mission, ctl: &RunControl) -> Result<FusedDem<'a>, Canceled> {
        let threats = Threat::all(&mission.threats);
        let factors = peak_factors(dem, &threats, ctl)?;
        Ok(FusedDem { dem, factors, highest: dem.z_range().1.max(peaks_top(&threats)) })
    }
}

impl FusedRows for FusedDem<'_> {
    fn lattice(&self) -> &Grid {
        self.dem
    }
    fn highest(&self) -> f64 {
        self.highest
    }
    fn fuse_row(&self, (col, row): (usize, usize), out: &mut [f64]) {
        let dem_line = &self.dem.heights()[self.dem.index(col, row)..][..out.len()];
        self.factors.fuse(dem_line, (col, row), out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::grid::Point2;

    /// The export's parts are the planning space's: the fused terrain bit for bit
    /// (threat mountains, a no-data cell, a no-fly zone), the threat field at every
    /// cell centre.
    #[test]
    fn the_fused_terrain_and_the_threat_field_are_the_spaces() {
        let (cols, rows) = (60, 50);
        let mut z: Vec<f64> = (0..cols * rows).map(|i| 100.0 + ((i % 13) as f64).sin() * 30.0).collect();
        z[77] = f64::NAN;
        let grid = Grid::new(cols, rows, 30.0, 25.0, Point2::new(-400.0, 300.0), z).unwrap();
        let mission: Mission = serde_json::from_value(serde_json::json!({
            "target": {"x": 1200.0, "y": 1400.0},
            "uavs": [{"id": "a", "start": {"x": -300.0, "y": 400.0}}],
            "threats": [
                {"center": {"x": 500.0, "y": 800.0}, "peak": {"height_m": 300.0, "spread_m": {"x": 200.0, "y": 150.0}}},
                {"center": {"x": 900.0, "y": 500.0}, "radius_m": 300.0, "weight": 2.0},
                {"center": {"x": 0.0, "y": 1000.0}, "radius_m": 250.0,
                 "peak": {"height_m": 120.0, "spread_m": {"x": 100.0, "y": 100.0}}}
            ],
            "no_fly_zones": [{"center": {"x": 200.0, "y": 600.0}, "radius_m": 100.0}]
        }))
        .unwrap();
        let ctl = RunControl::unattended();
        let space = build_space(&grid, &mission).unwrap();
        let fused = fused_terrain(&grid, &mission, &ctl).unwrap();
        let bits = |g: &Grid| g.heights().iter().map(|h| h.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&fused), bits(&space.surface.fused));
        assert_eq!((fused.origin(), fused.dx(), fused.dy()), (grid.origin(), grid.dx(), grid.dy()));
        assert_ne!(bits(&fused), bits(&grid), "the mountains raise the terrain");
        let field = threat_field(&mission, &grid);
        for i in 0..grid.len() {
            let (c, r) = grid.col_row(i);
            let p = grid.cell_center(c, r);
            assert_eq!(field.point_cost(p).to_bits(), space.threats.point_cost(p).to_bits(), "cell {i}");
        }
        assert_eq!(field.len(), 3, "each threat adds a cost, a mountain's range its spread");
    }

    /// The crop's space: its surface over a window (the DEM and the mountains read a
    /// row at a time, the mountains' sum above the DEM's top) is the whole space's
    /// cut to the window, bit for bit; the same when cut from a kept whole surface.
    #[test]
    fn the_space_in_a_window_has_the_whole_spaces_surface_bit_for_bit() {
        let (cols, rows) = (70, 55);
        let z: Vec<f64> =
            (0..cols * rows).map(|i| if i % 97 == 5 { f64::NAN } else { 100.0 + (i % 7) as f64 }).collect();
        let grid = Grid::new(cols, rows, 30.0, 25.0, Point2::new(-400.0, 300.0), z).unwrap();
        let mission: Mission = serde_json::from_value(serde_json::json!({
            "target": {"x": 1200.0, "y": 1000.0},
            "uavs": [{"id": "a", "start": {"x": -300.0, "y": 400.0}}],
            "threats": [
                {"center": {"x": 500.0, "y": 800.0}, "peak": {"height_m": 300.0, "spread_m": {"x": 200.0, "y": 150.0}}},
                {"center": {"x": 0.0, "y": 1000.0}, "peak": {"height_m": 250.0, "spread_m": {"x": 90.0, "y": 120.0}}}
            ],
            "constraints": {"smoothing_cells": 2, "max_climb_deg": 25.0},
            "no_fly_zones": [{"center": {"x": 200.0, "y": 600.0}, "radius_m": 100.0}]
        }))
        .unwrap();
        let whole = build_space(&grid, &mission).unwrap();
        let parts = |s: &Surface| {
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            (bits(s.values()), bits(s.fused.heights()), s.passable().to_vec(), s.fused.origin())
        };
        let ctl = RunControl::unattended();
        for (window, halo) in
            [(Window { col: 20, row: 10, cols: 30, rows: 25 }, 0), (Window { col: 0, row: 30, cols: 9, rows: 25 }, 3)]
        {
            let want = whole.surface.window((window.col, window.row), (window.cols, window.rows)).unwrap();
            let built = build_space_in(&grid, &mission, (window, halo), &NoSurfaces, &ctl).unwrap();
            assert_eq!(parts(&built.surface), parts(&want), "{window:?}");
            assert!(built.surface.passable().iter().any(|p| !p), "the zone and the no-data cells");
            let kept = KeptWhole(surface_key(&mission, None), whole.surface.clone(), 0.into());
            let cut = build_space_in(&grid, &mission, (window, halo), &kept, &ctl).unwrap();
            assert_eq!(parts(&cut.surface), parts(&want), "{window:?}, cut from the kept surface");
            assert_eq!(kept.2.into_inner(), 0, "a cut is not kept");
        }
    }

    /// A store holding the whole terrain's surface alone.
    struct KeptWhole(String, Arc<Surface>, std::sync::atomic::AtomicUsize);

    impl SurfaceStore for KeptWhole {
        fn get(&self, key: &str) -> Option<Arc<Surface>> {
            (key == self.0).then(|| self.1.clone())
        }
        fn keep(&self, _: &str, _: Arc<Surface>) {
            self.2.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        }
    }
}
