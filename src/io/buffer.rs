//! Output buffers that grow to tens of megabytes (a listing of a million holes).

/// From this size on, a buffer is worth backing with huge pages.
const LARGE: usize = 4 << 20;

/// An empty buffer with room for `cap` bytes. Where it is large, Linux is advised to back
/// it with transparent huge pages, so filling it takes a page fault per 2 MiB instead of
/// per 4 KiB (where huge pages are off or the advice is refused, nothing changes).
pub(crate) fn large_buffer(cap: usize) -> Vec<u8> {
    let v = Vec::with_capacity(cap);
    #[cfg(target_os = "linux")]
    if v.capacity() >= LARGE {
        const PAGE: usize = 4096;
        let start = v.as_ptr() as usize;
        let first = start.next_multiple_of(PAGE);
        let end = (start + v.capacity()) / PAGE * PAGE;
        if end > first {
            // SAFETY: `madvise` with MADV_HUGEPAGE only advises the kernel how to back
            // the pages of [first, end), which lie inside the buffer's own allocation
            // (page-aligned inward); it neither reads, writes nor unmaps them.
            unsafe {
                libc::madvise(first as *mut libc::c_void, end - first, libc::MADV_HUGEPAGE);
            }
        }
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_large_buffer_holds_what_is_written() {
        for cap in [0, 100, LARGE - 1, LARGE, 3 * LARGE + 17] {
            let mut v = large_buffer(cap);
            assert!(v.capacity() >= cap && v.is_empty());
            v.extend((0..cap).map(|i| i as u8));
            assert!(v.iter().enumerate().all(|(i, &b)| b == i as u8));
        }
    }
}
