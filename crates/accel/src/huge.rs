//! Node and packet arrays, and in the binary every large block, on transparent huge pages.
//!
//! On a mesh larger than the caches nearly every leaf a ray reaches is a cache miss, and with
//! 4 KiB pages it is also a TLB miss: the 1.3M-triangle mesh's packets and nodes span
//! ~100 MB, some 25,000 pages, far beyond the second-level TLB (a few thousand entries,
//! ~8 MB), so each miss waits for a page walk as well. 2 MiB pages cover the same memory
//! with ~50 entries. Linux hands them out for regions advised with `MADV_HUGEPAGE` when
//! transparent huge pages are in `madvise` mode (the common default, and this machine's);
//! Embree advises its allocations the same way. The advice is only a hint: where the kernel
//! refuses it (or on other systems) the arrays are ordinary allocations, equally valid.

/// Bytes of a transparent huge page on x86-64 and aarch64 with 4 KiB base pages.
#[cfg(target_os = "linux")]
const HUGE_PAGE: usize = 2 << 20;

/// Arrays smaller than this stay as they are: they cover few pages, and advising them would
/// round their memory up to whole 2 MiB pages.
#[cfg(target_os = "linux")]
const MIN_BYTES: usize = 4 * HUGE_PAGE;

/// `items` collected into an allocation whose whole 2 MiB pages are advised as huge pages
/// before they are first written (the kernel then backs them with huge pages when it faults
/// them in, instead of collapsing 4 KiB pages later, if ever).
pub(crate) fn collect<T>(items: impl ExactSizeIterator<Item = T>) -> Vec<T> {
    let mut v = advised(items.len());
    v.extend(items);
    v
}

/// [`collect`] for a parallel iterator: the items are made on the current rayon pool's
/// workers, each written straight into its place.
pub(crate) fn par_collect<T: Send>(
    items: impl rayon::iter::IndexedParallelIterator<Item = T>,
) -> Vec<T> {
    let mut v = advised(items.len());
    rayon::iter::ParallelExtend::par_extend(&mut v, items);
    v
}

/// An empty vector with room for `len` items, its whole huge pages advised.
fn advised<T>(len: usize) -> Vec<T> {
    let mut v = Vec::with_capacity(len);
    #[cfg(target_os = "linux")]
    advise(
        v.as_mut_ptr() as usize,
        v.capacity() * std::mem::size_of::<T>(),
    );
    v
}

/// Advises the 2 MiB pages wholly inside `[start, start + bytes)`.
#[cfg(target_os = "linux")]
fn advise(start: usize, bytes: usize) {
    if let Some((first, len)) = whole_pages(start, bytes) {
        // SAFETY: the range lies inside one live allocation of ours (the Vec's buffer), and
        // MADV_HUGEPAGE changes only how the kernel backs it, never its contents. A failure
        // (e.g. THP disabled) leaves ordinary pages, which is fine: the result is ignored.
        unsafe {
            libc::madvise(first as *mut libc::c_void, len, libc::MADV_HUGEPAGE);
        }
    }
}

/// Start and length of the 2 MiB pages wholly inside `[start, start + bytes)`; `None` for a
/// range under [`MIN_BYTES`] or holding no whole page.
#[cfg(target_os = "linux")]
fn whole_pages(start: usize, bytes: usize) -> Option<(usize, usize)> {
    if bytes < MIN_BYTES {
        return None;
    }
    let first = start.next_multiple_of(HUGE_PAGE);
    let end = (start + bytes) / HUGE_PAGE * HUGE_PAGE;
    (end > first).then(|| (first, end - first))
}

/// The system allocator, with the whole 2 MiB pages of every block of at least 8 MiB
/// advised as huge pages before they are first touched: a binary's `#[global_allocator]`.
///
/// The build's temporaries (primitive boxes, obvhs's arrays, the binary tree, the collapse
/// programme's tables) and the loader's arrays are read in tree or file order, not memory
/// order, and each is first written once: huge pages cut both their TLB misses and the
/// number of page faults that back them by 512. Blocks under 8 MiB are left alone: they
/// cover few pages, and advising them would round their memory up to whole huge pages.
pub struct HugePageAllocator;

// SAFETY: every call is forwarded to `System` with its arguments unchanged and its result
// returned; the advice only changes how the kernel backs whole pages inside a block that
// `System` just handed out, never their contents.
unsafe impl std::alloc::GlobalAlloc for HugePageAllocator {
    unsafe fn alloc(&self, layout: std::alloc::Layout) -> *mut u8 {
        advised_block(unsafe { std::alloc::System.alloc(layout) }, layout.size())
    }

    unsafe fn alloc_zeroed(&self, layout: std::alloc::Layout) -> *mut u8 {
        advised_block(
            unsafe { std::alloc::System.alloc_zeroed(layout) },
            layout.size(),
        )
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: std::alloc::Layout) {
        unsafe { std::alloc::System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: std::alloc::Layout, new_size: usize) -> *mut u8 {
        advised_block(
            unsafe { std::alloc::System.realloc(ptr, layout, new_size) },
            new_size,
        )
    }
}

/// `block` (of `bytes`, or null) after advising its whole huge pages.
fn advised_block(block: *mut u8, bytes: usize) -> *mut u8 {
    #[cfg(target_os = "linux")]
    if !block.is_null() {
        advise(block as usize, bytes);
    }
    #[cfg(not(target_os = "linux"))]
    let _ = bytes;
    block
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn collect_keeps_every_item_in_order() {
        let v = collect((0..3_000_000u32).map(|i| i ^ 0x5555));
        assert_eq!(v.len(), 3_000_000);
        assert!(v.iter().enumerate().all(|(i, &x)| x == i as u32 ^ 0x5555));
    }

    /// The allocator hands out what `System` does: a large zeroed block is zero, a grown
    /// block keeps its bytes, and a small one (never advised) works the same.
    #[test]
    fn the_allocator_keeps_contents_through_growth() {
        use std::alloc::{GlobalAlloc, Layout};
        const MB: usize = 1 << 20;
        let a = HugePageAllocator;
        for size in [4096, 24 * MB] {
            let layout = Layout::from_size_align(size, 64).unwrap();
            // SAFETY: each block is used within its size and freed once with its layout.
            unsafe {
                let p = a.alloc_zeroed(layout);
                assert!(!p.is_null());
                let block = std::slice::from_raw_parts_mut(p, size);
                assert!(block.iter().all(|&b| b == 0));
                for (i, b) in block.iter_mut().enumerate() {
                    *b = (i % 251) as u8;
                }
                let q = a.realloc(p, layout, 2 * size);
                assert!(!q.is_null());
                let grown = std::slice::from_raw_parts(q, size);
                assert!(grown.iter().enumerate().all(|(i, &b)| b == (i % 251) as u8));
                a.dealloc(q, Layout::from_size_align(2 * size, 64).unwrap());
            }
        }
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn advised_pages_lie_inside_the_buffer() {
        const MB: usize = 1 << 20;
        // 16 bytes past a page boundary, 9 MiB long: the whole pages run from the next
        // boundary (base + 2 MiB) to the last one inside (base + 8 MiB), three of them.
        let base = 1000 * HUGE_PAGE;
        assert_eq!(
            whole_pages(base + 16, 9 * MB),
            Some((base + HUGE_PAGE, 3 * HUGE_PAGE))
        );
        // Aligned: every page.
        assert_eq!(whole_pages(base, 8 * MB), Some((base, 4 * HUGE_PAGE)));
        // Too small to advise.
        assert_eq!(whole_pages(base, 8 * MB - 1), None);
    }
}
