//! Files mapped into memory, read where they lie: the CSV front scan parses
//! a mapped `points.csv` in place, and the Parquet reader takes its pages
//! as slices of a mapped `points.parquet` (no buffer zeroed, no copy).
//!
//! A mapped file must not change while it is read: regenopt's own result
//! files never do (they are written whole, then renamed into place).

/// A read-only private mapping of a whole regular file.
pub struct MappedFile {
    ptr: *mut libc::c_void,
    len: usize,
}

// SAFETY: the mapping is read-only and owned by this value: sharing or
// moving it between threads shares or moves immutable bytes.
unsafe impl Send for MappedFile {}
// SAFETY: as above; nothing writes through `ptr`.
unsafe impl Sync for MappedFile {}

impl MappedFile {
    /// The mapping of `file`, or None if it is empty, not a regular file or
    /// cannot be mapped (the caller then reads it another way).
    pub fn of(file: &std::fs::File) -> Option<MappedFile> {
        use std::os::unix::io::AsRawFd;
        let meta = file.metadata().ok()?;
        let len = usize::try_from(meta.len()).ok()?;
        if !meta.is_file() || len == 0 {
            return None;
        }
        // SAFETY: a fresh private read-only mapping of `len` bytes of an
        // open file; checked for failure below, unmapped on drop.
        let ptr = unsafe {
            libc::mmap(
                std::ptr::null_mut(),
                len,
                libc::PROT_READ,
                libc::MAP_PRIVATE,
                file.as_raw_fd(),
                0,
            )
        };
        (ptr != libc::MAP_FAILED).then_some(MappedFile { ptr, len })
    }

    /// The file's bytes.
    pub fn bytes(&self) -> &[u8] {
        // SAFETY: `ptr` maps `len` readable bytes for the mapping's life.
        unsafe { std::slice::from_raw_parts(self.ptr as *const u8, self.len) }
    }
}

impl AsRef<[u8]> for MappedFile {
    fn as_ref(&self) -> &[u8] {
        self.bytes()
    }
}

impl Drop for MappedFile {
    fn drop(&mut self) {
        // SAFETY: unmaps exactly the mapping made in `MappedFile::of`.
        unsafe {
            libc::munmap(self.ptr, self.len);
        }
    }
}
