//! The grid A*'s open list: a bucket queue over quantised `f` in front of a small
//! binary heap, popping exactly what a binary heap of every entry would.
//!
//! An entry's bucket is `floor(f / width)`, a non-decreasing function of `f`. The
//! entries of the buckets up to the current one sit in a [`BinaryHeap`] (ordered by
//! `(f bits, cell)`); the later ones wait unordered, in a ring of [`RING`] buckets
//! after the current one and, beyond it, in an overflow list. Every waiting entry's
//! bucket is above the current one, so its `f` is above every heap entry's: the
//! heap's top is the smallest entry of all. When the heap runs dry, the next
//! non-empty bucket becomes the heap (heapified in O(its entries)). An entry pushed
//! below the current bucket (a heuristic not quite consistent in floats, or ties)
//! goes into the heap like any other: the order is exact, whatever the width.
//!
//! With `width` a fraction of the smallest edge cost, the heap holds a few dozen
//! entries instead of the whole frontier, and a push is a `Vec::push`.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Buckets held in the ring (the current one's slot and the `RING - 1` after it).
pub const RING: usize = 1024;

/// The highest bucket (far below `u64::MAX`: bucket arithmetic cannot overflow).
const LAST_BUCKET: u64 = 1 << 62;

/// An open-list entry: `f = g + h` and the cell. `f` is finite and non-negative
/// (edge costs and heuristics are), and for those floats the bit patterns order like
/// the values, so entries compare as integers: `(f bits, cell)`, the cell breaking
/// ties so the search is deterministic.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Open {
    /// `f`'s bits.
    pub f_bits: u64,
    /// The cell's linear index.
    pub cell: u32,
}

impl Open {
    /// The entry of `cell` at `f` (finite, non-negative).
    #[inline]
    pub fn new(f: f64, cell: u32) -> Open {
        debug_assert!(f >= 0.0 && f.is_finite(), "f = {f}");
        // `+ 0.0` turns a -0.0 into 0.0.
        Open { f_bits: (f + 0.0).to_bits(), cell }
    }
}

impl Ord for Open {
    fn cmp(&self, other: &Self) -> Ordering {
        // BinaryHeap is a max-heap: smallest f first, then lowest cell index.
        other.f_bits.cmp(&self.f_bits).then_with(|| other.cell.cmp(&self.cell))
    }
}

impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// The open list (see the module doc).
#[derive(Debug)]
pub struct OpenList {
    /// Entries of the buckets up to `current`.
    heap: BinaryHeap<Open>,
    /// Bucket `b` in `(current, current + RING)` at `ring[b % RING]` (not the
    /// current bucket's slot, which is being emptied into the heap).
    ring: Vec<Vec<Open>>,
    /// Entries in the ring.
    in_ring: usize,
    /// Entries beyond the ring (a heap: the ring takes them in order), and the
    /// smallest bucket among them.
    overflow: BinaryHeap<Open>,
    overflow_min: u64,
    current: u64,
    per_width: f64,
}

impl OpenList {
    /// An empty list with buckets `width` wide (positive; any width gives the same
    /// order, only the speed depends on it).
    pub fn new(width: f64) -> OpenList {
        assert!(width > 0.0 && width.is_finite(), "bucket width {width}");
        OpenList {
            heap: BinaryHeap::new(),
            ring: vec![Vec::new(); RING],
            in_ring: 0,
            overflow: BinaryHeap::new(),
            overflow_min: u64::MAX,
            current: 0,
            per_width: 1.0 / width,
        }
    }

    /// `floor(f / width)`, at most [`LAST_BUCKET`] (a non-decreasing function of `f`).
    #[inline]
    fn bucket(&self, e: Open) -> u64 {
        // Non-negative: the float-to-integer cast floors (and saturates).
        ((f64::from_bits(e.f_bits) * self.per_width) as u64).min(LAST_BUCKET)
    }

    /// Adds an entry.
    #[inline]
    pub fn push(&mut self, e: Open) {
        let b = self.bucket(e);
        if b <= self.current {
            self.heap.push(e);
        } else if b - self.current < RING as u64 {
            self.ring[(b % RING as u64) as usize].push(e);
            self.in_ring += 1;
        } else {
            self.overflow.push(e);
            self.overflow_min = self.overflow_min.min(b);
        }
    }

    /// Takes the smallest entry off (by `(f bits, cell)`).
    #[inline]
    pub fn pop(&mut self) -> Option<Open> {
        self.pop_announcing(|_| {})
    }

    /// [`OpenList::pop`], calling `soon(entry)` for each entry of a bucket when
    /// the bucket becomes the heap (they are popped soon: a search fetches their
    /// cells' data ahead).
    #[inline]
    pub fn pop_announcing(&mut self, soon: impl FnMut(Open)) -> Option<Open> {
        if let Some(e) = self.heap.pop() {
            return Some(e);
        }
        self.pop_from_next_bucket(soon)
    }

    fn pop_from_next_bucket(&mut self, mut soon: impl FnMut(Open)) -> Option<Open> {
        loop {
            if !self.advance() {
                return None;
            }
            self.heap.iter().for_each(|&e| soon(e));
            if let Some(e) = self.heap.pop() {
                return Some(e);
            }
        }
    }

    /// The cell of the entry [`OpenList::pop`] gives next, when it is at hand
    /// (the current bucket is not empty).
    #[inline]
    pub fn peek_cell(&self) -> Option<u32> {
        self.heap.peek().map(|e| e.cell)
    }

    /// Makes the next non-empty bucket the heap; false when there is none.
    fn advance(&mut self) -> bool {
        if self.in_ring == 0 {
            if self.overflow.is_empty() {
                return false;
            }
            // Every bucket before the overflow's first is empty: skip them.
            self.current = self.overflow_min - 1;
        }
        loop {
            self.current += 1;
            if self.overflow_min < self.current + RING as u64 {
                self.take_overflow_into_ring();
            }
            let slot = &mut self.ring[(self.current % RING as u64) as usize];
            if !slot.is_empty() {
                self.in_ring -= slot.len();
                let entries = std::mem::take(slot);
                let emptied = std::mem::replace(&mut self.heap, BinaryHeap::from(entries));
                // Keep the old heap's allocation for the bucket.
                *slot = emptied.into_vec();
                return true;
            }
        }
    }

    /// Moves the overflow entries the ring now covers into it.
    fn take_overflow_into_ring(&mut self) {
        let last = self.current + RING as u64;
        self.overflow_min = u64::MAX;
        while let Some(&e) = self.overflow.peek() {
            let b = self.bucket(e);
            if b >= last {
                self.overflow_min = b;
                return;
            }
            self.overflow.pop();
            self.ring[(b % RING as u64) as usize].push(e);
            self.in_ring += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;

    /// Random pushes and pops, interleaved as a search does (pushes a little above
    /// the last pop, sometimes below it, sometimes far above, with ties), against a
    /// plain binary heap: the same entries in the same order.
    #[test]
    fn pops_what_a_binary_heap_pops() {
        let mut rng = ChaCha8Rng::seed_from_u64(30);
        for case in 0..300 {
            let width = [1e-9, 0.01, 0.7, 3.0, 1e6][case % 5];
            let (mut list, mut heap) = (OpenList::new(width), BinaryHeap::new());
            let mut last = 0.0f64;
            for _ in 0..rng.random_range(1..400) {
                for _ in 0..rng.random_range(0..9) {
                    let f = match rng.random_range(0..10) {
                        0 => (last - rng.random_range(0.0..2.0)).max(0.0),
                        1 => last + rng.random_range(0.0..5000.0),
                        2 => last,
                        3 => f64::from_bits(last.to_bits() + rng.random_range(0..3)),
                        _ => last + rng.random_range(0.0..30.0),
                    };
                    let e = Open::new(f, rng.random_range(0..50));
                    list.push(e);
                    heap.push(e);
                }
                for _ in 0..rng.random_range(0..6) {
                    let (a, b) = (list.pop(), heap.pop());
                    assert_eq!(a, b, "case {case}");
                    last = a.map_or(last, |e| f64::from_bits(e.f_bits));
                }
            }
            while let Some(e) = heap.pop() {
                assert_eq!(list.pop(), Some(e), "case {case}");
            }
            assert_eq!(list.pop(), None);
        }
    }

    #[test]
    fn huge_and_zero_keys_keep_their_order() {
        let mut list = OpenList::new(1e-300);
        for (f, cell) in [(f64::MAX, 1), (0.0, 2), (f64::MAX, 0), (1.0, 5), (-0.0, 1)] {
            list.push(Open::new(f, cell));
        }
        let popped: Vec<(f64, u32)> =
            std::iter::from_fn(|| list.pop()).map(|e| (f64::from_bits(e.f_bits), e.cell)).collect();
        assert_eq!(popped, [(0.0, 1), (0.0, 2), (1.0, 5), (f64::MAX, 0), (f64::MAX, 1)]);
    }
}
