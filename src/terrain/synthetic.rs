//! Synthetic terrain from a seed: a flat or fractal base plus Gaussian peaks, and
//! the `paper` preset of the method's evaluation.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::fields::{self as b, FieldError, at_most, count_in, height, in_range, point};
use super::grid::{Grid, GridError, Point2, Xy, check_cell_geometry};
use super::peaks::{Peak, PlacedPeak, fuse_peaks};

/// The base relief.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Base {
    /// Constant height.
    Flat {
        /// Height, metres.
        height_m: f64,
    },
    /// Seeded fractal (value-noise fBm): heights in `[height_m, height_m + relief_m]`.
    Fractal {
        /// Lowest height, metres.
        height_m: f64,
        /// Difference between the highest and lowest point, metres.
        relief_m: f64,
        /// Wavelength of the coarsest octave, metres.
        wavelength_m: f64,
        /// Number of octaves (each half the wavelength, `persistence` the amplitude).
        octaves: u32,
        /// Amplitude ratio between octaves, in [0, 1].
        persistence: f64,
        /// Seed of the noise lattice.
        seed: u64,
    },
}

/// A peak fused into a synthetic terrain by `max`, as a threat mountain is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SyntheticPeak {
    /// Centre.
    pub center: Xy,
    /// Peak height, metres.
    pub height_m: f64,
    /// Spreads, metres.
    pub spread_m: Xy,
}

/// A synthetic terrain description.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SyntheticSpec {
    /// Columns.
    pub cols: usize,
    /// Rows.
    pub rows: usize,
    /// Square cell size, metres.
    pub cell_m: f64,
    /// Lower-left corner; default (0, 0).
    #[serde(default = "zero")]
    pub origin: Xy,
    /// The base relief.
    pub base: Base,
    /// Extra peaks.
    #[serde(default)]
    pub peaks: Vec<SyntheticPeak>,
}

fn zero() -> Xy {
    Xy { x: 0.0, y: 0.0 }
}

/// The method's evaluation setting: 420 x 420 cells of 30 m (12.6 km square), origin
/// (0, 0), a seeded fractal base of 0-120 m relief. The threat mountains come with
/// the mission (`examples/paper-mission.json`), not with the terrain.
pub fn paper_preset() -> SyntheticSpec {
    SyntheticSpec {
        cols: 420,
        rows: 420,
        cell_m: 30.0,
        origin: zero(),
        base: Base::Fractal {
            height_m: 0.0,
            relief_m: 120.0,
            wavelength_m: 4000.0,
            octaves: 5,
            persistence: 0.5,
            seed: 2026,
        },
        peaks: Vec::new(),
    }
}

/// The benchmarks' large terrain: `side` x `side` cells of 30 m from the origin, a
/// seeded fractal base of 0-300 m relief at a 12 km wavelength (six octaves), no
/// peaks: rolling hills on the scale of a mission of tens of kilometres.
pub fn rolling_preset(side: usize, seed: u64) -> SyntheticSpec {
    SyntheticSpec {
        cols: side,
        rows: side,
        cell_m: 30.0,
        origin: zero(),
        base: Base::Fractal {
            height_m: 0.0,
            relief_m: 300.0,
            wavelength_m: 12000.0,
            octaves: 6,
            persistence: 0.5,
            seed,
        },
        peaks: Vec::new(),
    }
}

/// Most columns or rows of a synthetic terrain.
pub const MAX_SIDE: usize = 2000;
/// Most octaves of a fractal base (each halves the wavelength: 16 take 100 km to 3 m).
pub const MAX_OCTAVES: u32 = 16;

/// Checks every field of a spec against its documented range (docs/api.md, OpenAPI),
/// naming it under `prefix` (e.g. `synthetic.base.octaves`). Bounds the work of
/// [`generate`]: cells times (octaves + peaks).
///
/// # Errors
/// The first [`FieldError`], in document order.
pub fn validate_spec(spec: &SyntheticSpec, prefix: &str) -> Result<(), FieldError> {
    let f = |name: &str| format!("{prefix}.{name}");
    count_in(&f("cols"), spec.cols, [1, MAX_SIDE])?;
    count_in(&f("rows"), spec.rows, [1, MAX_SIDE])?;
    in_range(&f("cell_m"), spec.cell_m, [0.1, 1e5])?;
    point(&f("origin"), spec.origin)?;
    match spec.base {
        Base::Flat { height_m } => height(&f("base.height_m"), height_m)?,
        Base::Fractal { height_m, relief_m, wavelength_m, octaves, persistence, seed } => {
            height(&f("base.height_m"), height_m)?;
            in_range(&f("base.relief_m"), relief_m, [0.0, 1e5])?;
            in_range(&f("base.wavelength_m"), wavelength_m, [1.0, 1e7])?;
            if !(1..=MAX_OCTAVES).contains(&octaves) {
                return Err(FieldError::new(
                    f("base.octaves"),
                    format!("must be within [1, {MAX_OCTAVES}], got {octaves}"),
                ));
            }
            in_range(&f("base.persistence"), persistence, [0.0, 1.0])?;
            b::seed(&f("base.seed"), seed)?;
        }
    }
    at_most(&f("peaks"), spec.peaks.len(), b::MAX_FEATURES)?;
    for (i, p) in spec.peaks.iter().enumerate() {
        point(&f(&format!("peaks[{i}].center")), p.center)?;
        height(&f(&format!("peaks[{i}].height_m")), p.height_m)?;
        in_range(&f(&format!("peaks[{i}].spread_m.x")), p.spread_m.x, b::RADIUS_M)?;
        in_range(&f(&format!("peaks[{i}].spread_m.y")), p.spread_m.y, b::RADIUS_M)?;
    }
    Ok(())
}

/// An upper bound of the memory [`generate`] allocates for `spec`: the heights and
/// the copy the peaks are fused into, 8 bytes a cell each; zero when it refuses the
/// spec before allocating (more than `max_cells` cells).
pub fn generate_footprint(spec: &SyntheticSpec, max_cells: u64) -> u64 {
    let cells = (spec.cols as u64).saturating_mul(spec.rows as u64);
    if cells > max_cells { 0 } else { cells.saturating_mul(16) }
}

/// Builds the grid of a synthetic spec, refusing more than `max_cells` cells, or a
/// cell size out of the bounds of [`check_cell_geometry`], before allocating.
///
/// # Errors
/// [`GridError`] for a bad size, cell size or origin, or non-finite parameters.
///
/// Complexity: O(cells * (octaves + peaks)).
pub fn generate(spec: &SyntheticSpec, max_cells: u64) -> Result<Grid, GridError> {
    Grid::check_size(spec.cols as u64, spec.rows as u64, max_cells)?;
    check_cell_geometry(spec.cols, spec.rows, spec.cell_m, spec.cell_m)?;
    let origin = spec.origin.point();
    let mut heights = vec![0.0; spec.cols * spec.rows];
    // Row by row on rayon's threads: each height a function of its cell alone.
    heights.par_chunks_mut(spec.cols).enumerate().for_each(|(r, row)| {
        for (c, h) in row.iter_mut().enumerate() {
            let p = origin + Point2::new((c as f64 + 0.5) * spec.cell_m, (r as f64 + 0.5) * spec.cell_m);
            *h = base_height(&spec.base, p);
        }
    });
    if let Base::Fractal { height_m, relief_m, .. } = spec.base {
        normalise(&mut heights, height_m, relief_m);
    }
    let mut grid = Grid::new(spec.cols, spec.rows, spec.cell_m, spec.cell_m, origin, heights)?;
    if !spec.peaks.is_empty() {
        let peaks: Vec<PlacedPeak> = spec
            .peaks
            .iter()
            .map(|p| (p.center.point(), Peak { height: p.height_m, sx: p.spread_m.x, sy: p.spread_m.y }))
            .collect();
        grid = fuse_peaks(&grid, &peaks)?;
    }
    Ok(grid)
}

fn base_height(base: &Base, p: Point2) -> f64 {
    match *base {
        Base::Flat { height_m } => height_m,
        Base::Fractal { wavelength_m, octaves, persistence, seed, .. } => {
            let mut amplitude = 1.0;
            let mut frequency = 1.0 / wavelength_m.max(1e-9);
            let mut z = 0.0;
            for o in 0..octaves {
                z += amplitude * value_noise(p.x * frequency, p.y * frequency, seed.wrapping_add(o as u64));
                amplitude *= persistence;
                frequency *= 2.0;
            }
            z
        }
    }
}

fn normalise(h: &mut [f64], low: f64, relief: f64) {
    let (lo, hi) = h.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    let span = hi - lo;
    for v in h.iter_mut() {
        *v = if span > 0.0 { low + (*v - lo) / span * relief } else { low };
    }
}

/// Smoothly interpolated lattice noise in [0, 1): a hash per integer lattice point,
/// blended with the smoothstep of the fractional position.
fn value_noise(x: f64, y: f64, seed: u64) -> f64 {
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let (sx, sy) = (fx * fx * (3.0 - 2.0 * fx), fy * fy * (3.0 - 2.0 * fy));
    let (ix, iy) = (x0 as i64, y0 as i64);
    let h = |i: i64, j: i64| lattice(i, j, seed);
    let top = h(ix, iy) * (1.0 - sx) + h(ix + 1, iy) * sx;
    let bottom = h(ix, iy + 1) * (1.0 - sx) + h(ix + 1, iy + 1) * sx;
    top * (1.0 - sy) + bottom * sy
}

fn lattice(i: i64, j: i64, seed: u64) -> f64 {
    let mut z = seed ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The rows are made on rayon's threads: the heights are the same bits on one
    /// thread and on several, and each base height is its cell's alone (the serial
    /// loop's, before the normalisation and the peaks).
    #[test]
    fn the_heights_are_the_same_bits_whatever_the_threads() {
        let on = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| generate(&paper_preset(), u64::MAX).unwrap())
        };
        let bits = |g: &Grid| g.heights().iter().map(|h| h.to_bits()).collect::<Vec<_>>();
        let one = on(1);
        assert_eq!(bits(&one), bits(&on(3)));
        let spec = SyntheticSpec { cols: 37, rows: 5, peaks: Vec::new(), ..paper_preset() };
        let mut serial = Vec::new();
        for r in 0..spec.rows {
            for c in 0..spec.cols {
                let p = Point2::new((c as f64 + 0.5) * spec.cell_m, (r as f64 + 0.5) * spec.cell_m);
                serial.push(base_height(&spec.base, p));
            }
        }
        let Base::Fractal { height_m, relief_m, .. } = spec.base else { panic!("the preset is fractal") };
        normalise(&mut serial, height_m, relief_m);
        let small = generate(&spec, u64::MAX).unwrap();
        assert_eq!(bits(&small), serial.iter().map(|h| h.to_bits()).collect::<Vec<_>>());
    }
}
