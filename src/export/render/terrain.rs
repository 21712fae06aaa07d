//! The terrain shading of the map: hypsometric tint times a hillshade, in blocks.

use std::collections::BTreeMap;
use std::fmt::Write;

use rayon::prelude::*;

use super::{MAX_BLOCKS, SHADE_EXAGGERATION, View};
use crate::terrain::grid::Grid;

pub(super) const TINT: [(f64, [f64; 3]); 5] = [
    (0.0, [0.36, 0.60, 0.35]),
    (0.3, [0.64, 0.75, 0.45]),
    (0.55, [0.87, 0.80, 0.55]),
    (0.8, [0.69, 0.52, 0.34]),
    (1.0, [0.93, 0.91, 0.89]),
];

fn tint(t: f64) -> [f64; 3] {
    let t = t.clamp(0.0, 1.0);
    for w in TINT.windows(2) {
        let ((a, ca), (b, cb)) = (w[0], w[1]);
        if t <= b {
            let u = if b > a { (t - a) / (b - a) } else { 0.0 };
            return [0, 1, 2].map(|k| ca[k] + u * (cb[k] - ca[k]));
        }
    }
    TINT[TINT.len() - 1].1
}

pub(super) fn hex(c: [f64; 3]) -> String {
    let b = c.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8);
    format!("#{:02x}{:02x}{:02x}", b[0], b[1], b[2])
}

/// The terrain summarised for shading: `k` x `k` cell block means, row 0 south
/// (`NaN` where every cell of a block is no-data), and the terrain's height range.
struct Blocks {
    cols: usize,
    rows: usize,
    means: Vec<f64>,
    z_range: (f64, f64),
}

/// [`Blocks`] of `g`, in one pass over its heights, each band of `k` rows on one of
/// rayon's threads. Each block's sum adds its cells in the same order as a pass
/// row by row, and the range folds the bands in order (as [`Grid::z_range`]), so
/// the means and the range are bit for bit those of a sequential pass.
fn blocks(g: &Grid, k: usize) -> Blocks {
    let (cols, bc) = (g.cols().max(1), g.cols().div_ceil(k));
    let bands: Vec<(Vec<f64>, (f64, f64))> = g
        .heights()
        .par_chunks(k * cols)
        .map(|band| {
            let (mut sum, mut n) = (vec![0.0; bc], vec![0usize; bc]);
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for line in band.chunks_exact(cols) {
                for (b, cells) in line.chunks(k).enumerate() {
                    for &h in cells.iter().filter(|h| !h.is_nan()) {
                        sum[b] += h;
                        n[b] += 1;
                        (lo, hi) = (lo.min(h), hi.max(h));
                    }
                }
            }
            let means = sum.iter().zip(&n).map(|(s, &n)| if n > 0 { s / n as f64 } else { f64::NAN }).collect();
            (means, (lo, hi))
        })
        .collect();
    let z_range =
        bands.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (_, (a, b))| (lo.min(*a), hi.max(*b)));
    let means: Vec<f64> = bands.into_iter().flat_map(|(m, _)| m).collect();
    Blocks { cols: bc, rows: g.rows().div_ceil(k), means, z_range }
}

/// The shaded terrain: one path per quantised colour, in block units, flipped and
/// scaled onto the map. Returns the terrain's height range ([`Grid::z_range`]).
pub(super) fn terrain_layer(out: &mut String, g: &Grid, view: &View) -> (f64, f64) {
    const TINT_LEVELS: f64 = 16.0;
    const SHADE_LEVELS: f64 = 10.0;
    let k = g.cols().max(g.rows()).div_ceil(MAX_BLOCKS).max(1);
    let Blocks { cols: bc, rows: br, means: h, z_range: (zmin, zmax) } = blocks(g, k);
    let span = (zmax - zmin).max(1e-9);
    let (bdx, bdy) = (k as f64 * g.dx(), k as f64 * g.dy());
    let at = |c: isize, r: isize, fallback: f64| {
        if c < 0 || r < 0 || c as usize >= bc || r as usize >= br {
            return fallback;
        }
        let v = h[r as usize * bc + c as usize];
        if v.is_nan() { fallback } else { v }
    };
    // Light from azimuth 315 (north-west), 45 degrees up.
    let (alt, az) = (45f64.to_radians(), 315f64.to_radians());
    let light = [alt.cos() * az.sin(), alt.cos() * az.cos(), alt.sin()];
    let mut runs: BTreeMap<(u8, u8), String> = BTreeMap::new();
    for r in 0..br {
        let mut c = 0;
        while c < bc {
            let z = h[r * bc + c];
            if z.is_nan() {
                c += 1;
                continue;
            }
            let key = |c: usize| -> (u8, u8) {
                let z = h[r * bc + c];
                let (ci, ri) = (c as isize, r as isize);
                let gx = (at(ci + 1, ri, z) - at(ci - 1, ri, z)) / (2.0 * bdx) * SHADE_EXAGGERATION;
                let gy = (at(ci, ri + 1, z) - at(ci, ri - 1, z)) / (2.0 * bdy) * SHADE_EXAGGERATION;
                let norm = (gx * gx + gy * gy + 1.0).sqrt();
                let shade = ((-gx * light[0] - gy * light[1] + light[2]) / norm).clamp(0.0, 1.0);
                let t = ((z - zmin) / span * (TINT_LEVELS - 1.0)).round() as u8;
                let s = (shade * (SHADE_LEVELS - 1.0)).round() as u8;
                (t, s)
            };
            let k0 = key(c);
            let start = c;
            c += 1;
            while c < bc && !h[r * bc + c].is_nan() && key(c) == k0 {
                c += 1;
            }
            let d = runs.entry(k0).or_default();
            let _ = write!(d, "M{start} {r}h{}v1h-{}z", c - start, c - start);
        }
    }
    let (sx, sy) = (bdx * view.scale, bdy * view.scale);
    let (x0, y0) = view.px(g.origin().x, g.origin().y);
    let _ = writeln!(
        out,
        "<g id=\"terrain\" clip-path=\"url(#map-clip)\"><g shape-rendering=\"crispEdges\" \
         transform=\"translate({x0:.2} {y0:.2}) scale({sx:.5} {:.5})\">",
        -sy
    );
    for ((t, s), d) in runs {
        let base = tint(t as f64 / (TINT_LEVELS - 1.0));
        let f = 0.45 + 0.55 * s as f64 / (SHADE_LEVELS - 1.0);
        let _ = writeln!(out, "<path fill=\"{}\" d=\"{d}\"/>", hex(base.map(|v| v * f)));
    }
    // The clip sits on the outer group: a clip path is read in the user space of the
    // element it is on, which for the inner group is block units.
    out.push_str("</g></g>\n");
    (zmin, zmax)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::grid::Point2;

    /// The pass row by row the parallel one replaced.
    fn sequential(g: &Grid, k: usize) -> (Vec<f64>, (f64, f64)) {
        let (bc, br) = (g.cols().div_ceil(k), g.rows().div_ceil(k));
        let (mut sum, mut n) = (vec![0.0; bc * br], vec![0usize; bc * br]);
        for r in 0..g.rows() {
            for c in 0..g.cols() {
                if let Some(h) = g.get(c, r) {
                    sum[(r / k) * bc + c / k] += h;
                    n[(r / k) * bc + c / k] += 1;
                }
            }
        }
        (sum.iter().zip(&n).map(|(s, &n)| if n > 0 { s / n as f64 } else { f64::NAN }).collect(), g.z_range())
    }

    #[test]
    fn the_parallel_block_means_and_range_are_those_of_a_sequential_pass_bit_for_bit() {
        for (cols, rows, k) in [(250, 130, 3), (7, 5, 4), (120, 120, 1), (301, 97, 17), (1, 9, 2)] {
            let values: Vec<f64> = (0..cols * rows)
                .map(|i| match i % 37 {
                    0 => f64::NAN,
                    j => (i as f64 * 0.731).sin() * 1234.567 + j as f64 * 1e-7,
                })
                .collect();
            let g = Grid::new(cols, rows, 10.0, 10.0, Point2::new(0.0, 0.0), values).unwrap();
            let b = blocks(&g, k);
            let (means, range) = sequential(&g, k);
            assert_eq!((b.cols, b.rows), (cols.div_ceil(k), rows.div_ceil(k)));
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&b.means), bits(&means), "{cols} x {rows}, k {k}");
            assert_eq!((b.z_range.0.to_bits(), b.z_range.1.to_bits()), (range.0.to_bits(), range.1.to_bits()));
        }
    }
}
