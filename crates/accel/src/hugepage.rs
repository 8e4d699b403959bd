//! Large read-only arrays on transparent huge pages (Linux).
//!
//! Incoherent rays through a million-triangle BVH touch nodes and triangles all over ~100 MB;
//! with 4 KiB pages nearly every such access also misses the TLB. Where the kernel's
//! transparent huge pages are in `madvise` mode (a common default), memory gets 2 MiB pages
//! only if asked: [`with_capacity_on_huge_pages`] allocates and advises `MADV_HUGEPAGE` on the
//! 2 MiB-aligned interior of the allocation *before* anything touches it (so the page faults
//! themselves allocate huge pages); the caller then fills it. Elsewhere, or for arrays too small
//! to hold a huge page, it is a plain allocation. The contents are the same either way: only
//! the page size differs.
//!
//! Measured (the 1M-triangle sphere of the throughput bench, 10⁶ closest-hit rays, one thread,
//! 2-core AMD EPYC at load ≈ 1, 3 interleaved runs each): 0.953 / 0.957 / 0.955 Mrays/s with huge
//! pages (48 MiB of them) against 0.864 / 0.924 / 0.919 without, about +4 %.

/// Arrays smaller than this gain nothing from huge pages.
const MIN_BYTES: usize = 4 << 20;

/// An empty vector with room for `len` elements whose buffer is advised to use transparent huge
/// pages; fill it (the first touch) with `extend`.
pub(crate) fn with_capacity_on_huge_pages<T>(len: usize) -> Vec<T> {
    let mut v = Vec::with_capacity(len);
    let bytes = len * std::mem::size_of::<T>();
    if bytes >= MIN_BYTES {
        advise_huge(v.as_mut_ptr() as *mut u8, bytes);
    }
    v
}

/// `src` copied into a vector on huge pages ([`with_capacity_on_huge_pages`]).
pub(crate) fn copy_to_huge_pages<T: Copy>(src: &[T]) -> Vec<T> {
    let mut v = with_capacity_on_huge_pages(src.len());
    v.extend_from_slice(src);
    v
}

#[cfg(target_os = "linux")]
fn advise_huge(ptr: *mut u8, bytes: usize) {
    const HUGE: usize = 2 << 20;
    let start = (ptr as usize).div_ceil(HUGE) * HUGE;
    let end = (ptr as usize + bytes) / HUGE * HUGE;
    if end > start {
        // SAFETY: [start, end) lies inside the vector's own (uninitialised, unshared)
        // allocation; madvise only changes how its pages are backed, never its contents, and a
        // failure (e.g. THP disabled) leaves ordinary pages.
        unsafe {
            libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE);
        }
    }
}

#[cfg(not(target_os = "linux"))]
fn advise_huge(_ptr: *mut u8, _bytes: usize) {}
