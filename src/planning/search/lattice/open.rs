//! The lattice search's open list: a 4-ary min-heap of `u128` keys.
//!
//! A key is `(f bits) << 64 | state` ([`open_key`]): `f` finite and non-negative,
//! so its bits order like its value, and ties go to the lower state index, the
//! order the search documents. Any exact priority queue pops the same keys in the
//! same order (equal keys are the same state at the same `f`), so this one gives
//! the tracks a binary heap of `(f bits, state)` gives; it is shallower (half the
//! levels), and a node's four children are neighbours in memory.

/// Children per node.
const ARITY: usize = 4;

/// The open-list key of `state` at `f` (finite, non-negative): smaller pops first.
#[inline]
pub(super) fn open_key(f: f64, state: u64) -> u128 {
    (u128::from(f.to_bits()) << 64) | u128::from(state)
}

/// The state of an open-list key.
#[inline]
pub(super) fn key_state(key: u128) -> u64 {
    key as u64
}

/// A min-heap of keys (see the module doc).
#[derive(Debug, Default)]
pub(super) struct OpenList {
    keys: Vec<u128>,
}

impl OpenList {
    /// Adds `key`. O(log n).
    #[inline]
    pub(super) fn push(&mut self, key: u128) {
        let mut i = self.keys.len();
        self.keys.push(key);
        while i > 0 {
            let parent = (i - 1) / ARITY;
            if self.keys[parent] <= key {
                break;
            }
            self.keys[i] = self.keys[parent];
            i = parent;
        }
        self.keys[i] = key;
    }

    /// Takes the smallest key off. O(log n).
    #[inline]
    pub(super) fn pop(&mut self) -> Option<u128> {
        let last = self.keys.pop()?;
        let Some(&top) = self.keys.first() else { return Some(last) };
        let n = self.keys.len();
        let mut i = 0;
        loop {
            let first = ARITY * i + 1;
            if first >= n {
                break;
            }
            let mut least = first;
            for child in first + 1..(first + ARITY).min(n) {
                if self.keys[child] < self.keys[least] {
                    least = child;
                }
            }
            if self.keys[least] >= last {
                break;
            }
            self.keys[i] = self.keys[least];
            i = least;
        }
        self.keys[i] = last;
        Some(top)
    }
}

#[cfg(test)]
mod tests {
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;

    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;

    /// Against the standard binary heap: the same keys popped in the same order,
    /// with pushes and pops interleaved, repeated keys and ties on `f`.
    #[test]
    fn pops_the_keys_in_the_order_a_binary_heap_does() {
        let mut rng = ChaCha8Rng::seed_from_u64(30);
        for round in 0..50 {
            let (mut open, mut heap) = (OpenList::default(), BinaryHeap::new());
            for _ in 0..2000 {
                if rng.random_range(0..3) < 2 {
                    // Few distinct f values and states: many ties and repeats.
                    let f = f64::from(rng.random_range(0..40u32)) * 0.25;
                    let key = open_key(f, rng.random_range(0..(64 + round)));
                    open.push(key);
                    heap.push(Reverse(key));
                } else {
                    assert_eq!(open.pop(), heap.pop().map(|r| r.0));
                }
            }
            while let Some(Reverse(key)) = heap.pop() {
                assert_eq!(open.pop(), Some(key));
            }
            assert_eq!(open.pop(), None);
        }
    }

    /// Keys order by `f` first, then by state; the state comes back out.
    #[test]
    fn a_key_orders_by_f_then_state_and_holds_its_state() {
        assert!(open_key(1.0, 9) < open_key(1.5, 0));
        assert!(open_key(2.0, 3) < open_key(2.0, 4));
        assert!(open_key(0.0, u64::MAX) < open_key(f64::MIN_POSITIVE, 0));
        assert_eq!(key_state(open_key(123.25, 77)), 77);
        assert_eq!(key_state(open_key(5.0, u64::MAX)), u64::MAX);
        assert_eq!(open_key(5.0, 1) >> 64, u128::from(5.0f64.to_bits()));
    }
}
