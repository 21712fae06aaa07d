//! A state's search record of the lattice search, packed in a `u128`.

/// A state's search record: best cost so far, the primitive it came by
/// ([`Node::START`] for a start state), whether it was expanded. Kept packed in a
/// `u128` ([`Node::pack`]) that is 0 for a state not reached: a new tile of records
/// is zeroed memory (taken from the allocator zeroed, its pages touched only where
/// the search writes) instead of a pattern copied into all of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Node {
    pub(super) g: f64,
    pub(super) via: u8,
    pub(super) closed: bool,
}

/// The bits of an unreached state's `g`.
const UNREACHED_G: u64 = f64::INFINITY.to_bits();

impl Node {
    pub(super) const START: u8 = u8::MAX;

    /// `g`'s bits xor those of infinity in bits 0-63, `via` xor [`Node::START`] in
    /// bits 64-71, `closed` in bit 72: `(inf, START, false)` is 0. Exact both ways.
    #[inline]
    pub(super) fn pack(self) -> u128 {
        u128::from(self.g.to_bits() ^ UNREACHED_G)
            | (u128::from(self.via ^ Node::START) << 64)
            | (u128::from(self.closed) << 72)
    }

    #[inline]
    pub(super) fn unpack(bits: u128) -> Node {
        Node {
            g: f64::from_bits(bits as u64 ^ UNREACHED_G),
            via: (bits >> 64) as u8 ^ Node::START,
            closed: (bits >> 72) & 1 == 1,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A record packs and unpacks exactly, an unreached one is 0, and a zeroed
    /// record is an unreached state.
    #[test]
    fn a_packed_record_is_exact_and_zero_when_unreached() {
        let unreached = Node { g: f64::INFINITY, via: Node::START, closed: false };
        assert_eq!(unreached.pack(), 0);
        assert_eq!(Node::unpack(0), unreached);
        for g in [0.0, -0.0, 1.5, 64_703.123_456_789, f64::MIN_POSITIVE, f64::MAX, f64::INFINITY] {
            for via in [0, 1, 47, 200, Node::START] {
                for closed in [false, true] {
                    let n = Node { g, via, closed };
                    let back = Node::unpack(n.pack());
                    assert_eq!((back.g.to_bits(), back.via, back.closed), (g.to_bits(), via, closed));
                }
            }
        }
        assert!(Node::unpack(Node { g: 3.0, via: 2, closed: true }.pack()).closed);
        assert!(!Node::unpack(Node { g: 3.0, via: 2, closed: false }.pack()).closed);
    }
}
