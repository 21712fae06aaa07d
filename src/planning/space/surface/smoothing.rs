//! The smoothing operator of the base surface (docs/spec.md §3 step 1): the box mean of the
//! heights, raised by the diagonal chord guards.

use rayon::prelude::*;

use crate::terrain::grid::Grid;

/// The smoothing operator of `S0 = max(smooth(z), z) + clearance`: the larger of
/// the box mean (see [`box_mean`]) and the *diagonal chord guard* — for each of the
/// four diagonal moves out of a cell, the mean height of the two orthogonal cells
/// it passes between. With the guard, the straight chord between two diagonal
/// neighbours on the surface clears the bilinear terrain by `clearance` (the chord
/// minus the terrain along the diagonal is
/// `(A - z_a)(1-t)^2 + (D - z_d)t^2 + (A + D - z_b - z_c)t(1-t)`, each term >= 0).
pub fn smooth_terrain(g: &Grid, k: usize) -> Vec<f64> {
    smoothed_rows(g, k, |_, _| {})
}

/// [`smooth_terrain`], each row then passed to `finish` with its row index, in the
/// same pass (a 100 M-cell grid is 800 MB a pass: one pass, not three, over the
/// output). Each row reads the heights only: the rows go to rayon's threads, with
/// the same bytes as one thread.
pub(super) fn smoothed_rows(g: &Grid, k: usize, finish: impl Fn(&mut [f64], usize) + Sync) -> Vec<f64> {
    let (cols, rows) = (g.cols(), g.rows());
    box_mean(g, k, |line, r| {
        raise_by_chord_guards(line, g.heights(), (cols, rows), r);
        finish(line, r);
    })
}

/// Row `r` of [`smooth_terrain`]'s output (`line`, the box means) raised by the
/// diagonal chord guards over the heights `z`.
fn raise_by_chord_guards(line: &mut [f64], z: &[f64], (cols, rows): (usize, usize), r: usize) {
    let at = |c: usize, (dc, dr): (isize, isize)| {
        let (nc, nr) = (c as isize + dc, r as isize + dr);
        if nc < 0 || nr < 0 || nc as usize >= cols || nr as usize >= rows {
            return f64::NAN;
        }
        z[nr as usize * cols + nc as usize]
    };
    let edge_cell = |c: usize, o: &mut f64| *o = guarded(*o, |step| at(c, step));
    if r == 0 || r + 1 >= rows || cols < 3 {
        for (c, o) in line.iter_mut().enumerate() {
            edge_cell(c, o);
        }
        return;
    }
    edge_cell(0, &mut line[0]);
    edge_cell(cols - 1, &mut line[cols - 1]);
    // The interior cells, whose four neighbours all exist: read straight from the
    // rows (the same pairs, in order), as slices side by side, so the loop has no
    // index checks and the compiler can vectorise it.
    let (below, here, above) =
        (&z[(r - 1) * cols..r * cols], &z[r * cols..(r + 1) * cols], &z[(r + 1) * cols..][..cols]);
    let (west, east, north, south) = (&here[..cols - 2], &here[2..], &above[1..cols - 1], &below[1..cols - 1]);
    let cells = line[1..cols - 1].iter_mut().zip(east).zip(north).zip(west).zip(south);
    for ((((o, &e), &n), &w), &s) in cells {
        let mut v = *o;
        for guard in [(e + n) / 2.0, (n + w) / 2.0, (w + s) / 2.0, (s + e) / 2.0] {
            v = raised(v, guard);
        }
        *o = v;
    }
}

/// The box mean `mean` of a cell raised by its four diagonal chord guards, `at`
/// giving the height of the cell a step `(dcol, drow)` away (NaN off the grid): the
/// definition, which the interior rows of [`raise_by_chord_guards`] compute too.
#[inline]
pub(super) fn guarded(mean: f64, at: impl Fn((isize, isize)) -> f64) -> f64 {
    // Orthogonal pairs beside the diagonals NE, NW, SW, SE.
    const PAIRS: [((isize, isize), (isize, isize)); 4] =
        [((1, 0), (0, 1)), ((0, 1), (-1, 0)), ((-1, 0), (0, -1)), ((0, -1), (1, 0))];
    PAIRS.iter().fold(mean, |o, &(p, q)| raised(o, (at(p) + at(q)) / 2.0))
}

/// `o` raised to `guard`: `guard` when it is higher, or when `o` is NaN and `guard`
/// is not; `o` otherwise (a select, so the interior loop vectorises).
#[inline(always)]
fn raised(o: f64, guard: f64) -> f64 {
    if (guard > o) | (o.is_nan() & !guard.is_nan()) { guard } else { o }
}

/// Rows of [`box_mean`]'s output computed from one stretch of its table.
pub(super) const BAND: usize = 128;

/// Mean of the valid heights in the `(2k+1)^2` window around each cell (clipped at
/// the edges), by a summed-area table. O(cells) time; the table is kept as a ring
/// of the rows a band of [`BAND`] output rows spans (O((BAND + k) * cols) memory,
/// not two full-size tables), each row computed exactly as the full table's would
/// be. The rows of a band, and the row sums the table is built from, go to rayon's
/// threads; only the table's running sum down the rows is one chain. Each output
/// row is passed to `finish` (with its index) as soon as its means are in.
fn box_mean(g: &Grid, k: usize, finish: impl Fn(&mut [f64], usize) + Sync) -> Vec<f64> {
    let (cols, rows) = (g.cols(), g.rows());
    if k == 0 {
        let mut out: Vec<f64> = g.heights().par_iter().copied().collect();
        out.par_chunks_mut(cols).enumerate().for_each(|(r, line)| finish(line, r));
        return out;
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
            let rows = [table.row(r0), table.row(r1)];
            for (c, mean) in line.iter_mut().enumerate() {
                *mean = mean_at(rows, c, k, cols);
            }
            finish(line, r);
        });
    }
    out
}

/// The mean over columns `c - k..=c + k` (clipped to `0..cols`) between two rows
/// of a summed-area table, `[low, high]` (NaN when no height there is valid).
#[inline(always)]
pub(super) fn mean_at([(sum0, cnt0), (sum1, cnt1)]: [(&[f64], &[u32]); 2], c: usize, k: usize, cols: usize) -> f64 {
    let (c0, c1) = (c.saturating_sub(k), (c + k + 1).min(cols));
    let s = sum1[c1] - sum0[c1] - sum1[c0] + sum0[c0];
    let n = cnt1[c1] + cnt0[c0] - cnt0[c1] - cnt1[c0];
    if n > 0 { s / n as f64 } else { f64::NAN }
}

/// The rows of a summed-area table of valid heights and their counts, row `t`
/// holding the sums over rows `0..t` and columns `0..c` at `c` (`cols + 1` values),
/// kept in a ring of `span` rows.
pub(super) struct SummedRows {
    width: usize,
    /// Rows the ring holds.
    pub(super) span: usize,
    sum: Vec<f64>,
    cnt: Vec<u32>,
    /// Rows `0..done` have been computed.
    pub(super) done: usize,
    /// Running sums along the height rows the next table rows are built from.
    row_sums: Vec<f64>,
    row_cnts: Vec<u32>,
}

impl SummedRows {
    pub(super) fn new(cols: usize, span: usize) -> SummedRows {
        let width = cols + 1;
        // Row 0 (all zeros) is in slot 0.
        let (sum, cnt) = (vec![0.0; width * span], vec![0; width * span]);
        SummedRows { width, span, sum, cnt, done: 1, row_sums: Vec::new(), row_cnts: Vec::new() }
    }

    /// Computes rows up to `t` (at most `span - 1` new ones) from the heights of `g`.
    fn extend_to(&mut self, g: &Grid, t: usize) {
        if t >= self.done {
            self.extend(&g.heights()[(self.done - 1) * g.cols()..t * g.cols()]);
        }
    }

    /// Computes the next rows (at most `span - 1`) from `heights`, the height rows
    /// `done - 1..` of the table's `width - 1` columns: table row `j` is row `j - 1`
    /// plus the running sum along height row `j - 1`. The running sums are each one
    /// row's chain, computed on rayon's threads; adding them down the table is one
    /// addition per cell.
    pub(super) fn extend(&mut self, heights: &[f64]) {
        let (w, cols) = (self.width, self.width - 1);
        let new = heights.len() / cols;
        debug_assert!(new < self.span, "{new} new rows in a ring of {}", self.span);
        self.row_sums.resize(new * cols, 0.0);
        self.row_cnts.resize(new * cols, 0);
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
    pub(super) fn row(&self, t: usize) -> (&[f64], &[u32]) {
        debug_assert!(t < self.done && t + self.span >= self.done, "row {t} of {}", self.done);
        let at = (t % self.span) * self.width;
        (&self.sum[at..at + self.width], &self.cnt[at..at + self.width])
    }
}

#[cfg(test)]
mod tests {
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;

    /// The interior rows' straight read of the four neighbours against the
    /// definition at every cell: each diagonal's pair of orthogonal neighbours (NaN
    /// off the grid), in order NE, NW, SW, SE, raising the box mean where the pair's
    /// mean is higher or the mean is NaN; bit for bit, on grids 1 to 5 cells a side
    /// (no interior, one interior cell, a few) and larger, with no-data cells.
    #[test]
    fn the_chord_guards_are_the_definitions_at_every_cell_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(26);
        let sizes = [(1, 1), (1, 4), (4, 1), (2, 2), (3, 3), (3, 5), (5, 3), (37, 29)];
        for (cols, rows) in sizes {
            for k in [0, 1, 2] {
                let heights: Vec<f64> = (0..cols * rows)
                    .map(|_| if rng.random_range(0..6) == 0 { f64::NAN } else { rng.random_range(-30.0..2500.0) })
                    .collect();
                let g = Grid::new(cols, rows, 10.0, 10.0, crate::terrain::grid::Point2::new(0.0, 0.0), heights);
                let Ok(g) = g else { continue };
                let z = g.heights();
                let at = |c: isize, r: isize| {
                    if c < 0 || r < 0 || c as usize >= cols || r as usize >= rows {
                        f64::NAN
                    } else {
                        z[r as usize * cols + c as usize]
                    }
                };
                let mut expect = box_mean(&g, k, |_, _| {});
                for (i, o) in expect.iter_mut().enumerate() {
                    let (c, r) = ((i % cols) as isize, (i / cols) as isize);
                    let (e, n, w, s) = (at(c + 1, r), at(c, r + 1), at(c - 1, r), at(c, r - 1));
                    for guard in [(e + n) / 2.0, (n + w) / 2.0, (w + s) / 2.0, (s + e) / 2.0] {
                        if guard > *o || o.is_nan() && !guard.is_nan() {
                            *o = guard;
                        }
                    }
                }
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&smooth_terrain(&g, k)), bits(&expect), "{cols} x {rows}, k = {k}");
            }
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
            let got: Vec<u64> = box_mean(&g, k, |_, _| {}).iter().map(|v| v.to_bits()).collect();
            assert_eq!(got, expect, "{cols} x {rows}, k = {k}");
        }
    }
}
