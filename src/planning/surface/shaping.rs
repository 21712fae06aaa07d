//! The surface's shaping steps (SPEC 3): the base surface `S0` over the smoothed
//! terrain, and the slope limit that raises it.

use rayon::prelude::*;

use super::SurfaceParams;
use crate::planning::control::{Canceled, RunControl};
use crate::terrain::grid::Grid;

/// `S0 = max(smooth(z), z) + clearance` at every cell, `-inf` under no-data (SPEC 3
/// step 1; see [`smooth_terrain`] for the smoothing operator).
///
/// Complexity: O(cells).
pub fn base_surface(fused: &Grid, params: &SurfaceParams) -> Vec<f64> {
    // In place over the smoothed heights: one full-size buffer, not two. Each cell
    // alone: the rows go to rayon's threads, with the same bytes as one thread.
    let mut values = smooth_terrain(fused, params.smoothing_cells);
    values.par_iter_mut().zip(fused.heights().par_iter()).for_each(|(v, &z)| {
        *v = if z.is_nan() { f64::NEG_INFINITY } else { z.max(*v) + params.clearance };
    });
    values
}

/// The smoothing operator of `S0 = max(smooth(z), z) + clearance`: the larger of
/// the box mean (see [`box_mean`]) and the *diagonal chord guard* — for each of the
/// four diagonal moves out of a cell, the mean height of the two orthogonal cells
/// it passes between. With the guard, the straight chord between two diagonal
/// neighbours on the surface clears the bilinear terrain by `clearance` (the chord
/// minus the terrain along the diagonal is
/// `(A - z_a)(1-t)^2 + (D - z_d)t^2 + (A + D - z_b - z_c)t(1-t)`, each term >= 0).
pub fn smooth_terrain(g: &Grid, k: usize) -> Vec<f64> {
    let mut out = box_mean(g, k);
    let (cols, rows) = (g.cols(), g.rows());
    // Each row reads the heights only: the rows go to rayon's threads, with the same
    // bytes as one thread.
    out.par_chunks_mut(cols)
        .enumerate()
        .for_each(|(r, line)| raise_by_chord_guards(line, g.heights(), (cols, rows), r));
    out
}

/// Row `r` of [`smooth_terrain`]'s output (`line`, the box means) raised by the
/// diagonal chord guards over the heights `z`.
fn raise_by_chord_guards(line: &mut [f64], z: &[f64], (cols, rows): (usize, usize), r: usize) {
    // Orthogonal pairs beside the diagonals NE, NW, SW, SE.
    const PAIRS: [((isize, isize), (isize, isize)); 4] =
        [((1, 0), (0, 1)), ((0, 1), (-1, 0)), ((-1, 0), (0, -1)), ((0, -1), (1, 0))];
    let at = |c: usize, (dc, dr): (isize, isize)| {
        let (nc, nr) = (c as isize + dc, r as isize + dr);
        if nc < 0 || nr < 0 || nc as usize >= cols || nr as usize >= rows {
            return f64::NAN;
        }
        z[nr as usize * cols + nc as usize]
    };
    let raise = |o: &mut f64, guard: f64| {
        if guard > *o || o.is_nan() && !guard.is_nan() {
            *o = guard;
        }
    };
    let interior_row = r > 0 && r + 1 < rows;
    for (c, o) in line.iter_mut().enumerate() {
        let i = r * cols + c;
        if interior_row && c > 0 && c + 1 < cols {
            // All four neighbours exist: read them directly (the same pairs, in order).
            let (e, n, w, s) = (z[i + 1], z[i + cols], z[i - 1], z[i - cols]);
            for guard in [(e + n) / 2.0, (n + w) / 2.0, (w + s) / 2.0, (s + e) / 2.0] {
                raise(o, guard);
            }
            continue;
        }
        for &(p, q) in &PAIRS {
            raise(o, (at(c, p) + at(c, q)) / 2.0);
        }
    }
}

/// Rows of [`box_mean`]'s output computed from one stretch of its table.
const BAND: usize = 128;

/// Mean of the valid heights in the `(2k+1)^2` window around each cell (clipped at
/// the edges), by a summed-area table. O(cells) time; the table is kept as a ring
/// of the rows a band of [`BAND`] output rows spans (O((BAND + k) * cols) memory,
/// not two full-size tables), each row computed exactly as the full table's would
/// be. The rows of a band, and the row sums the table is built from, go to rayon's
/// threads; only the table's running sum down the rows is one chain.
fn box_mean(g: &Grid, k: usize) -> Vec<f64> {
    let (cols, rows) = (g.cols(), g.rows());
    if k == 0 {
        return g.heights().par_iter().copied().collect();
    }
    let mut table = SummedRows::new(cols, BAND + 2 * k + 2);
    // Zeroed, so its pages are first touched by the threads that write the rows.
    let mut out = vec![0.0; cols * rows];
    for (band, lines) in out.chunks_mut(BAND * cols).enumerate() {
        let first = band * BAND;
        let last = first + lines.len() / cols - 1;
        table.extend_to(g, (last + k + 1).min(rows));
        let table = &table;
        lines.par_chunks_mut(cols).enumerate().for_each(|(i, line)| {
            let r = first + i;
            let (r0, r1) = (r.saturating_sub(k), (r + k + 1).min(rows));
            let (sum0, cnt0) = table.row(r0);
            let (sum1, cnt1) = table.row(r1);
            for (c, mean) in line.iter_mut().enumerate() {
                let (c0, c1) = (c.saturating_sub(k), (c + k + 1).min(cols));
                let s = sum1[c1] - sum0[c1] - sum1[c0] + sum0[c0];
                let n = cnt1[c1] + cnt0[c0] - cnt0[c1] - cnt1[c0];
                *mean = if n > 0 { s / n as f64 } else { f64::NAN };
            }
        });
    }
    out
}

/// The rows of a summed-area table of valid heights and their counts, row `t`
/// holding the sums over rows `0..t` and columns `0..c` at `c` (`cols + 1` values),
/// kept in a ring of `span` rows.
struct SummedRows {
    width: usize,
    span: usize,
    sum: Vec<f64>,
    cnt: Vec<u32>,
    /// Rows `0..done` have been computed.
    done: usize,
    /// Running sums along the height rows the next table rows are built from.
    row_sums: Vec<f64>,
    row_cnts: Vec<u32>,
}

impl SummedRows {
    fn new(cols: usize, span: usize) -> SummedRows {
        let width = cols + 1;
        // Row 0 (all zeros) is in slot 0.
        let (sum, cnt) = (vec![0.0; width * span], vec![0; width * span]);
        SummedRows { width, span, sum, cnt, done: 1, row_sums: Vec::new(), row_cnts: Vec::new() }
    }

    /// Computes rows up to `t` (at most `span - 1` new ones): table row `j` is row
    /// `j - 1` plus the running sum along height row `j - 1`. The running sums are
    /// each one row's chain, computed on rayon's threads; adding them down the
    /// table is one addition per cell.
    fn extend_to(&mut self, g: &Grid, t: usize) {
        let (w, cols) = (self.width, g.cols());
        if t < self.done {
            return;
        }
        let new = t + 1 - self.done;
        debug_assert!(new < self.span, "{new} new rows in a ring of {}", self.span);
        self.row_sums.resize(new * cols, 0.0);
        self.row_cnts.resize(new * cols, 0);
        let heights = &g.heights()[(self.done - 1) * cols..t * cols];
        let runs = self.row_sums.par_chunks_mut(cols).zip(self.row_cnts.par_chunks_mut(cols));
        runs.zip(heights.par_chunks(cols)).for_each(|((sums, cnts), line)| {
            let (mut run_sum, mut run_cnt) = (0.0, 0u32);
            for ((s, n), &z) in sums.iter_mut().zip(cnts.iter_mut()).zip(line) {
                let (zs, zc) = if z.is_nan() { (0.0, 0) } else { (z, 1) };
                run_sum += zs;
                run_cnt += zc;
                (*s, *n) = (run_sum, run_cnt);
            }
        });
        for j in 0..new {
            let (below, here) = (((self.done - 1) % self.span) * w, (self.done % self.span) * w);
            self.sum[here] = 0.0;
            self.cnt[here] = 0;
            for c in 0..cols {
                self.sum[here + c + 1] = self.sum[below + c + 1] + self.row_sums[j * cols + c];
                self.cnt[here + c + 1] = self.cnt[below + c + 1] + self.row_cnts[j * cols + c];
            }
            self.done += 1;
        }
    }

    /// Row `t` (computed, and not yet overwritten: within `span` of the last).
    fn row(&self, t: usize) -> (&[f64], &[u32]) {
        debug_assert!(t < self.done && t + self.span >= self.done, "row {t} of {}", self.done);
        let at = (t % self.span) * self.width;
        (&self.sum[at..at + self.width], &self.cnt[at..at + self.width])
    }
}

/// Raises `values` to the smallest surface whose slope between 8-neighbours is at
/// most `slope`: `v(p) = max(v(p), v(q) - slope * |pq|)`, forward then backward
/// raster passes until a pass pair changes nothing. The cancel flag of `ctl` is
/// polled once per row of every pass (how many passes depends on the terrain).
///
/// The passes are chains (each row reads the one before it), but whether the next
/// pair would change anything is a question each row answers alone ([`settled`]):
/// after each pair that raised a value, that is checked on rayon's threads, and the
/// pair is run only when some cell would rise. The values are those of the passes
/// run until nothing changes, bit for bit.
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

    #[test]
    fn the_slope_limit_is_the_passes_run_until_nothing_changes_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        for case in 0..40 {
            let (cols, rows) = (rng.random_range(1..40), rng.random_range(1..40));
            let mut values: Vec<f64> = (0..cols * rows)
                .map(|_| if rng.random_range(0..20) == 0 { f64::NEG_INFINITY } else { rng.random_range(-50.0..900.0) })
                .collect();
            let (dx, dy, slope) =
                (rng.random_range(1.0..60.0), rng.random_range(1.0..60.0), rng.random_range(0.05..2.0));
            let mut passes = values.clone();
            let drop =
                SlopeDrops { along: slope * dx, diagonal: slope * (dx * dx + dy * dy).sqrt(), across: slope * dy };
            let mut candidates = vec![0.0; cols];
            let mut changed = true;
            while changed {
                changed = false;
                for r in 0..rows {
                    changed |= relax_row(&mut passes, cols, r, r.checked_sub(1), &drop, &mut candidates, false);
                }
                for r in (0..rows).rev() {
                    let done = (r + 1 < rows).then_some(r + 1);
                    changed |= relax_row(&mut passes, cols, r, done, &drop, &mut candidates, true);
                }
            }
            limit_slope(&mut values, (cols, rows), (dx, dy), slope, &RunControl::unattended()).unwrap();
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&values), bits(&passes), "case {case}: {cols} x {rows}");
        }
    }

    /// Against the full summed-area table, built row by row in one thread: the
    /// banded, threaded table gives the same means bit for bit, across bands.
    #[test]
    fn the_box_mean_is_the_full_tables_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for (cols, rows, k) in [(37, 300, 1), (5, 2 * BAND + 1, 3), (20, BAND, 50), (1, 1, 2), (9, BAND + 1, 0)] {
            let heights: Vec<f64> = (0..cols * rows)
                .map(|i| if i > 0 && rng.random_range(0..9) == 0 { f64::NAN } else { rng.random_range(-30.0..2500.0) })
                .collect();
            let g = Grid::new(cols, rows, 10.0, 10.0, crate::terrain::grid::Point2::new(0.0, 0.0), heights).unwrap();
            let (w, z) = (cols + 1, g.heights());
            let (mut sum, mut cnt) = (vec![0.0; w * (rows + 1)], vec![0u32; w * (rows + 1)]);
            for t in 1..=rows {
                let (mut run_sum, mut run_cnt) = (0.0, 0);
                for c in 0..cols {
                    let v = z[(t - 1) * cols + c];
                    if !v.is_nan() {
                        (run_sum, run_cnt) = (run_sum + v, run_cnt + 1);
                    } else {
                        run_sum += 0.0;
                    }
                    sum[t * w + c + 1] = sum[(t - 1) * w + c + 1] + run_sum;
                    cnt[t * w + c + 1] = cnt[(t - 1) * w + c + 1] + run_cnt;
                }
            }
            let expect: Vec<u64> = (0..cols * rows)
                .map(|i| {
                    let (c, r) = (i % cols, i / cols);
                    let (r0, r1) = (r.saturating_sub(k), (r + k + 1).min(rows));
                    let (c0, c1) = (c.saturating_sub(k), (c + k + 1).min(cols));
                    let s = sum[r1 * w + c1] - sum[r0 * w + c1] - sum[r1 * w + c0] + sum[r0 * w + c0];
                    let n = cnt[r1 * w + c1] + cnt[r0 * w + c0] - cnt[r0 * w + c1] - cnt[r1 * w + c0];
                    if k == 0 {
                        z[i]
                    } else if n > 0 {
                        s / n as f64
                    } else {
                        f64::NAN
                    }
                    .to_bits()
                })
                .collect();
            let got: Vec<u64> = box_mean(&g, k).iter().map(|v| v.to_bits()).collect();
            assert_eq!(got, expect, "{cols} x {rows}, k = {k}");
        }
    }

    #[test]
    fn a_set_cancel_flag_stops_the_settled_check() {
        let flag = std::sync::atomic::AtomicBool::new(true);
        let ctl = RunControl::new(&flag, &|_| {});
        assert_eq!(settled(&[0.0; 4], (2, 2), &DROPS, &ctl), Err(Canceled));
    }
}
