//! Large lookup tables on 2 MiB pages: lookups that land at random in a table of tens of
//! megabytes otherwise miss the TLB at almost every point (the corner table's gain is in the
//! benchmark report; the occupancy grids, whose queries stay near the surface, showed none). A
//! hint only (Linux's transparent huge pages in `madvise` mode): no effect elsewhere or when the
//! kernel declines.

/// An empty vector with room for `n` items whose buffer, large enough, is marked for huge
/// pages before anything touches it (the pages are backed as they are first written).
pub(crate) fn with_capacity<T>(n: usize) -> Vec<T> {
    let v = Vec::with_capacity(n);
    advise(&v);
    v
}

fn advise<T>(v: &Vec<T>) {
    #[cfg(target_os = "linux")]
    {
        const HUGE: usize = 2 << 20;
        let start = v.as_ptr() as usize;
        let end = start + v.capacity() * std::mem::size_of::<T>();
        let (lo, hi) = (start.next_multiple_of(HUGE), end / HUGE * HUGE);
        if hi > lo {
            // SAFETY: [lo, hi) lies inside the vector's allocation; MADV_HUGEPAGE changes how
            // its pages are backed, never their contents, and a refusal leaves them as they are.
            unsafe { libc::madvise(lo as *mut libc::c_void, hi - lo, libc::MADV_HUGEPAGE) };
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = v;
}
