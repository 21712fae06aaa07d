//! The terrain shading of the map: hypsometric tint times a hillshade, in blocks.

use std::collections::BTreeMap;
use std::fmt::Write;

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

/// Block means of the terrain (row 0 south), `NaN` where every cell is no-data.
fn blocks(g: &Grid, k: usize) -> (usize, usize, Vec<f64>) {
    let (bc, br) = (g.cols().div_ceil(k), g.rows().div_ceil(k));
    let mut sum = vec![0.0; bc * br];
    let mut n = vec![0usize; bc * br];
    for r in 0..g.rows() {
        for c in 0..g.cols() {
            if let Some(h) = g.get(c, r) {
                let b = (r / k) * bc + c / k;
                sum[b] += h;
                n[b] += 1;
            }
        }
    }
    let means = sum.iter().zip(&n).map(|(s, &n)| if n > 0 { s / n as f64 } else { f64::NAN }).collect();
    (bc, br, means)
}

/// The shaded terrain: one path per quantised colour, in block units, flipped and
/// scaled onto the map.
pub(super) fn terrain_layer(out: &mut String, g: &Grid, view: &View) {
    const TINT_LEVELS: f64 = 16.0;
    const SHADE_LEVELS: f64 = 10.0;
    let k = g.cols().max(g.rows()).div_ceil(MAX_BLOCKS).max(1);
    let (bc, br, h) = blocks(g, k);
    let (zmin, zmax) = g.z_range();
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
}
