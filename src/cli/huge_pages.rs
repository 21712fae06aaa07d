//! The process's allocator: the system one, with large blocks marked for
//! transparent huge pages.
//!
//! A 100 M-cell plan holds a few full-size buffers (the fused terrain, the surface, its
//! mask: 800 MB each for `f64`) and writes every page of them once. With 4 KiB pages
//! that is a page fault per 4 KiB, and on this project's machines (virtual machines
//! whose host backs guest memory on first touch) the faults were 40 % of the wall
//! time of the 100 M-cell benchmark (`perf`, docs/performance.md). Where the kernel's
//! THP mode is `madvise` (the common default), a block of at least
//! [`HUGE_BLOCK_BYTES`] is advised `MADV_HUGEPAGE`: its pages come 2 MiB at a time.
//! Nothing else changes: the bytes, the layout and the freeing are the system
//! allocator's. Only the binary installs it (`src/main.rs`); the library and its
//! tests run on the plain system allocator.

use std::alloc::{GlobalAlloc, Layout, System};

/// Blocks from this size up are advised (the system allocator maps them on their
/// own, so the advice touches no other block).
pub const HUGE_BLOCK_BYTES: usize = 32 << 20;
const HUGE_PAGE: usize = 2 << 20;

/// [`System`], with [`advise`] on every block of at least [`HUGE_BLOCK_BYTES`].
#[derive(Debug, Default, Clone, Copy)]
pub struct HugePages;

/// Advises the 2 MiB-aligned part of the block at `ptr` of `size` bytes for huge
/// pages. Advice only: a kernel without THP, or in `never` mode, ignores it.
fn advise(ptr: *mut u8, size: usize) {
    if ptr.is_null() || size < HUGE_BLOCK_BYTES {
        return;
    }
    let start = (ptr as usize).next_multiple_of(HUGE_PAGE);
    let end = (ptr as usize + size) / HUGE_PAGE * HUGE_PAGE;
    if end > start {
        // SAFETY: the range lies inside the block just allocated; MADV_HUGEPAGE
        // changes how its pages are backed, never their contents.
        unsafe { libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE) };
    }
}

// SAFETY: every call is the system allocator's; `advise` only adds kernel advice on
// the block's own pages.
unsafe impl GlobalAlloc for HugePages {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract, passed on.
        let ptr = unsafe { System.alloc(layout) };
        advise(ptr, layout.size());
        ptr
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract, passed on.
        let ptr = unsafe { System.alloc_zeroed(layout) };
        advise(ptr, layout.size());
        ptr
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller's contract, passed on.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: the caller's contract, passed on.
        let ptr = unsafe { System.realloc(ptr, layout, new_size) };
        advise(ptr, new_size);
        ptr
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The kernel's flags of the mapping that holds `addr` (`VmFlags` in
    /// `/proc/self/smaps`: `hg` is "advised huge pages").
    fn vm_flags_at(addr: usize) -> String {
        let smaps = std::fs::read_to_string("/proc/self/smaps").expect("smaps");
        let mut inside = false;
        for line in smaps.lines() {
            if let Some((range, _)) = line.split_once(' ')
                && let Some((lo, hi)) = range.split_once('-')
                && let (Ok(lo), Ok(hi)) = (usize::from_str_radix(lo, 16), usize::from_str_radix(hi, 16))
            {
                inside = (lo..hi).contains(&addr);
            } else if inside && let Some(flags) = line.strip_prefix("VmFlags:") {
                return flags.trim().to_string();
            }
        }
        panic!("no mapping holds {addr:#x}");
    }

    #[test]
    fn large_blocks_are_advised_huge_pages_and_small_ones_are_not() {
        for (size, advised) in [(HUGE_BLOCK_BYTES, true), (HUGE_BLOCK_BYTES * 3 + 12345, true), (1 << 20, false)] {
            let layout = Layout::from_size_align(size, 8).unwrap();
            // SAFETY: a non-zero layout; the block is written, read and freed here.
            unsafe {
                let ptr = HugePages.alloc_zeroed(layout);
                assert!(!ptr.is_null());
                ptr.add(size - 1).write(7);
                assert_eq!((*ptr, *ptr.add(size - 1)), (0, 7), "the system allocator's bytes");
                let middle = (ptr as usize + size / 2).next_multiple_of(HUGE_PAGE).min(ptr as usize + size - 1);
                let flags = vm_flags_at(middle);
                assert_eq!(flags.split(' ').any(|f| f == "hg"), advised, "{size} bytes: {flags}");
                let grown = HugePages.realloc(ptr, layout, size * 2);
                assert_eq!(*grown.add(size - 1), 7, "realloc keeps the bytes");
                if advised {
                    assert!(vm_flags_at(grown as usize + size).split(' ').any(|f| f == "hg"), "{size} bytes, grown");
                }
                HugePages.dealloc(grown, Layout::from_size_align(size * 2, 8).unwrap());
            }
        }
    }
}
