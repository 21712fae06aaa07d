//! The surface's shaping steps (docs/spec.md §3): the base surface `S0` over the smoothed
//! terrain, and the slope limit that raises it.

use rayon::prelude::*;

use super::SurfaceParams;
use super::smoothing::smoothed_rows;
use crate::planning::model::control::{Canceled, RunControl};
use crate::terrain::grid::Grid;

/// `S0 = max(smooth(z), z) + clearance` at every cell, `-inf` under no-data (docs/spec.md §3
/// step 1; see [`smooth_terrain`](super::smooth_terrain) for the smoothing operator).
///
/// Complexity: O(cells).
pub fn base_surface(fused: &Grid, params: &SurfaceParams) -> Vec<f64> {
    // In place over the smoothed heights, each row as soon as it is smoothed: one
    // full-size buffer and one pass over it, not two of each.
    let cols = fused.cols();
    smoothed_rows(fused, params.smoothing_cells, |line, r| {
        for (v, &z) in line.iter_mut().zip(&fused.heights()[r * cols..(r + 1) * cols]) {
            *v = base_value(z, *v, params.clearance);
        }
    })
}

/// `S0` of one cell: `max(smoothed, z) + clearance`, `-inf` under no-data.
#[inline]
pub(super) fn base_value(z: f64, smoothed: f64, clearance: f64) -> f64 {
    if z.is_nan() { f64::NEG_INFINITY } else { z.max(smoothed) + clearance }
}

/// Raises `values` to the smallest surface whose slope between 8-neighbours is at
/// most `slope`: `v(p) = max(v(p), v(q) - slope * |pq|)`, forward then backward
/// raster passes until a pass pair changes nothing. The cancel flag of `ctl` is
/// polled once per row of every pass (how many passes depends on the terrain).
///
/// The passes are chains (each row reads the one before it), but whether the next
/// pair would change anything is a question each row answers alone ([`settled`]):
/// before the first pair and after each pair that raised a value, that is checked
/// on rayon's threads, and the pair is run only when some cell would rise. The
/// values are those of the passes run until nothing changes, bit for bit.
///
/// # Errors
/// [`Canceled`] when the flag is set; `values` are then partly raised.
pub fn limit_slope(
    values: &mut [f64],
    (cols, rows): (usize, usize),
    (dx, dy): (f64, f64),
    slope: f64,
    ctl: &RunControl,
) -> Result<(), Canceled> {
    let drop = SlopeDrops { along: slope * dx, diagonal: slope * (dx * dx + dy * dy).sqrt(), across: slope * dy };
    // On real terrain at the usual climb limits, the smoothed surface often needs no
    // raising at all: then one parallel check replaces a pass pair that changes
    // nothing.
    if settled(values, (cols, rows), &drop, ctl)? {
        return Ok(());
    }
    let mut candidates = vec![0.0; cols];
    loop {
        let mut changed = false;
        for r in 0..rows {
            ctl.checkpoint()?;
            changed |= relax_row(values, cols, r, r.checked_sub(1), &drop, &mut candidates, false);
        }
        for r in (0..rows).rev() {
            ctl.checkpoint()?;
            changed |= relax_row(values, cols, r, (r + 1 < rows).then_some(r + 1), &drop, &mut candidates, true);
        }
        if !changed || settled(values, (cols, rows), &drop, ctl)? {
            return Ok(());
        }
    }
}

/// Whether a forward and a backward pass of [`relax_row`] would raise no value:
/// no cell is below a neighbour's value minus the drop to it (computed as the
/// passes compute it). Each row is checked alone, on rayon's threads; `ctl` is
/// polled once per row.
///
/// # Errors
/// [`Canceled`] when the flag is set.
fn settled(
    values: &[f64],
    (cols, rows): (usize, usize),
    drop: &SlopeDrops,
    ctl: &RunControl,
) -> Result<bool, Canceled> {
    let row = |r: usize| &values[r * cols..(r + 1) * cols];
    let settled = (0..rows).into_par_iter().all(|r| {
        if ctl.is_canceled() {
            return true;
        }
        let here = row(r);
        let below = r.checked_sub(1).map(row);
        let above = (r + 1 < rows).then(|| row(r + 1));
        [below, above].into_iter().flatten().all(|other| !rises_from(here, other, drop))
            && here.windows(2).all(|w| w[0] - drop.along <= w[1] && w[1] - drop.along <= w[0])
    });
    ctl.checkpoint()?;
    Ok(settled)
}

/// Whether a cell of the row `here` is below the value of a cell of the adjacent
/// row `other` (straight across or diagonal) minus the drop to it.
fn rises_from(here: &[f64], other: &[f64], drop: &SlopeDrops) -> bool {
    let cols = here.len();
    (0..cols).any(|c| {
        other[c] - drop.across > here[c]
            || c > 0 && other[c - 1] - drop.diagonal > here[c]
            || c + 1 < cols && other[c + 1] - drop.diagonal > here[c]
    })
}

/// The surface's drop per move: east-west, diagonal, north-south.
struct SlopeDrops {
    along: f64,
    diagonal: f64,
    across: f64,
}

/// One row of a raster pass: each cell takes the max of itself, the three cells of
/// the row already passed (`done`, below in the forward pass, above in the
/// backward one) and its neighbour already visited in this row (west going
/// forward, east going backward), each minus its drop. The three from `done` do not
/// depend on this row and are gathered first; only the in-row neighbour is a chain.
/// Returns whether a value rose.
fn relax_row(
    values: &mut [f64],
    cols: usize,
    r: usize,
    done: Option<usize>,
    drop: &SlopeDrops,
    candidates: &mut [f64],
    backward: bool,
) -> bool {
    let row = r * cols;
    candidates.copy_from_slice(&values[row..row + cols]);
    if let Some(d) = done {
        let other = &values[d * cols..d * cols + cols];
        for (c, cand) in candidates.iter_mut().enumerate() {
            let mut best = *cand;
            best = best.max(other[c] - drop.across);
            if c > 0 {
                best = best.max(other[c - 1] - drop.diagonal);
            }
            if c + 1 < cols {
                best = best.max(other[c + 1] - drop.diagonal);
            }
            *cand = best;
        }
    }
    let mut changed = false;
    let mut visit = |c: usize, previous: f64| {
        let best = candidates[c].max(previous - drop.along);
        if best > values[row + c] {
            values[row + c] = best;
            changed = true;
        }
        values[row + c]
    };
    let mut previous = f64::NEG_INFINITY;
    if backward {
        for c in (0..cols).rev() {
            previous = visit(c, previous);
        }
    } else {
        for c in 0..cols {
            previous = visit(c, previous);
        }
    }
    changed
}

#[cfg(test)]
mod tests {
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;

    const DROPS: SlopeDrops = SlopeDrops { along: 10.0, diagonal: 22.360679774997898, across: 20.0 };

    /// A 2 x 2 grid whose corner `high` is at `h` and the corner opposite it at 0;
    /// each of the other two is `h` less the drop from `high` to it. Below
    /// `along + across`, only the diagonal from `high` can be steeper than its drop.
    fn corners(high: usize, h: f64) -> Vec<f64> {
        let (hc, hr) = (high % 2, high / 2);
        (0..4)
            .map(|i| match ((i % 2 == hc), (i / 2 == hr)) {
                (true, true) => h,
                (false, false) => 0.0,
                (false, true) => h - DROPS.along,
                (true, false) => h - DROPS.across,
            })
            .collect()
    }

    #[test]
    fn settled_sees_a_diagonal_from_every_corner() {
        let ctl = RunControl::unattended();
        for high in 0..4 {
            assert!(!settled(&corners(high, 22.5), (2, 2), &DROPS, &ctl).unwrap(), "corner {high}, above the drop");
            assert!(settled(&corners(high, 22.3), (2, 2), &DROPS, &ctl).unwrap(), "corner {high}, within the drop");
        }
    }

    #[test]
    fn settled_sees_along_and_across_both_ways() {
        let ctl = RunControl::unattended();
        for (size, drop) in [((2, 1), DROPS.along), ((1, 2), DROPS.across)] {
            for (a, b) in [(0.0, drop + 0.01), (drop + 0.01, 0.0)] {
                assert!(!settled(&[a, b], size, &DROPS, &ctl).unwrap(), "{size:?}: {a} beside {b}");
            }
            assert!(
                settled(&[0.0, drop], size, &DROPS, &ctl).unwrap()
                    && settled(&[drop, 0.0], size, &DROPS, &ctl).unwrap()
            );
        }
    }

    /// The definition: whole-grid raster passes, one cell at a time (each the max of
    /// itself and its four neighbours already passed, each less its drop), forward
    /// then backward, until a pair raises nothing.
    fn passes_until_nothing_changes(v: &mut [f64], (cols, rows): (usize, usize), drop: &SlopeDrops) {
        let at = |v: &[f64], c: isize, r: isize| {
            let inside = c >= 0 && r >= 0 && (c as usize) < cols && (r as usize) < rows;
            if inside { v[r as usize * cols + c as usize] } else { f64::NEG_INFINITY }
        };
        let mut changed = true;
        while changed {
            changed = false;
            for backward in [false, true] {
                let s: isize = if backward { -1 } else { 1 };
                for k in 0..rows * cols {
                    let k = if backward { rows * cols - 1 - k } else { k };
                    let (c, r) = ((k % cols) as isize, (k / cols) as isize);
                    let best = [
                        at(v, c, r - s) - drop.across,
                        at(v, c - 1, r - s) - drop.diagonal,
                        at(v, c + 1, r - s) - drop.diagonal,
                        at(v, c - s, r) - drop.along,
                    ]
                    .into_iter()
                    .fold(v[k], f64::max);
                    if best > v[k] {
                        (v[k], changed) = (best, true);
                    }
                }
            }
        }
    }

    #[test]
    fn the_slope_limit_is_the_passes_run_until_nothing_changes_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        let mut already_settled = 0;
        for case in 0..60 {
            let (cols, rows) = (rng.random_range(1..40), rng.random_range(1..40));
            let (dx, dy, slope) =
                (rng.random_range(1.0..60.0), rng.random_range(1.0..60.0), rng.random_range(0.05..2.0));
            let drop =
                SlopeDrops { along: slope * dx, diagonal: slope * (dx * dx + dy * dy).sqrt(), across: slope * dy };
            // Every fourth grid is gentle (its relief below the least drop, no
            // no-data): nothing to raise, so no pass runs at all.
            let gentle = case % 4 == 0;
            let relief = if gentle { drop.along.min(drop.across) } else { 950.0 };
            let mut values: Vec<f64> = (0..cols * rows)
                .map(|_| match gentle || rng.random_range(0..20) != 0 {
                    true => rng.random_range(0.0..relief),
                    false => f64::NEG_INFINITY,
                })
                .collect();
            let mut passes = values.clone();
            passes_until_nothing_changes(&mut passes, (cols, rows), &drop);
            let ctl = RunControl::unattended();
            already_settled += usize::from(settled(&values, (cols, rows), &drop, &ctl).unwrap());
            limit_slope(&mut values, (cols, rows), (dx, dy), slope, &ctl).unwrap();
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&values), bits(&passes), "case {case}: {cols} x {rows}");
        }
        assert!((15..45).contains(&already_settled), "{already_settled} of 60 grids needed no raising");
    }

    #[test]
    fn a_set_cancel_flag_stops_the_settled_check() {
        let flag = std::sync::atomic::AtomicBool::new(true);
        let ctl = RunControl::new(&flag, &|_| {});
        assert_eq!(settled(&[0.0; 4], (2, 2), &DROPS, &ctl), Err(Canceled));
    }
}
