//! Exclusive use of an output directory: an advisory `flock` on
//! `DIR/run.lock`, held for as long as the [`DirLock`] lives.
//!
//! The kernel releases the lock when its holder exits, however it exits
//! (kill -9 included), so a lock file left behind by a killed run never
//! blocks `--resume`. A holder that goes on to write ([`DirLock::announce`])
//! puts its pid into the file for the refusal message; a pid that is no
//! longer alive is not reported. On drop the file is removed (before the
//! lock is released) if this holder created or announced it, so a refused
//! command leaves the directory exactly as it found it; a process that
//! opened the old file meanwhile notices that the path no longer names the
//! file it locked and tries again.

use std::fs::{File, OpenOptions};
use std::io::{self, Read, Seek, SeekFrom, Write};
use std::os::unix::fs::{MetadataExt, OpenOptionsExt};
use std::path::{Path, PathBuf};

/// Name of the lock file inside a locked directory.
pub const LOCK_FILE: &str = "run.lock";

/// Why a directory could not be locked.
#[derive(Debug)]
pub enum LockError {
    /// Another process holds the lock (its pid, if it wrote one).
    InUse {
        dir: PathBuf,
        pid: Option<u32>,
    },
    Io {
        path: PathBuf,
        error: io::Error,
    },
}

impl std::fmt::Display for LockError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LockError::InUse { dir, pid: Some(pid) } => write!(
                f,
                "{} is in use by pid {pid} (another regenopt process): wait for it to finish or stop it",
                dir.display()
            ),
            LockError::InUse { dir, pid: None } => write!(
                f,
                "{} is in use by another regenopt process: wait for it to finish or stop it",
                dir.display()
            ),
            LockError::Io { path, error } => write!(f, "{}: cannot lock: {error}", path.display()),
        }
    }
}

impl std::error::Error for LockError {}

/// The exclusive lock of one directory; released (and its file removed)
/// on drop.
#[derive(Debug)]
pub struct DirLock {
    file: File,
    path: PathBuf,
    /// Whether this holder created the file or wrote its pid into it.
    owned: bool,
}

impl DirLock {
    /// Locks the existing directory `dir`, or says who holds it.
    pub fn acquire(dir: &Path) -> Result<DirLock, LockError> {
        let path = dir.join(LOCK_FILE);
        let io_error = |error| LockError::Io {
            path: path.clone(),
            error,
        };
        loop {
            let existed = path.symlink_metadata().is_ok();
            // O_NOFOLLOW: a symlink planted at the lock path is refused,
            // never followed.
            let mut file = OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .custom_flags(libc::O_NOFOLLOW | libc::O_CLOEXEC)
                .open(&path)
                .map_err(io_error)?;
            match file.try_lock() {
                Ok(()) => {}
                Err(std::fs::TryLockError::WouldBlock) => {
                    return Err(LockError::InUse {
                        dir: dir.to_path_buf(),
                        pid: read_pid(&mut file),
                    })
                }
                Err(std::fs::TryLockError::Error(e)) => return Err(io_error(e)),
            }
            if same_file(&file, &path) {
                return Ok(DirLock {
                    file,
                    path,
                    owned: !existed,
                });
            }
            // The holder removed the file between our open and our lock:
            // the lock we got is on a file nobody else will see. Retry.
        }
    }
}

impl DirLock {
    /// Writes this process's pid into the lock file (call it once the
    /// command has checked its inputs and starts writing).
    pub fn announce(&mut self) -> Result<(), LockError> {
        let io_error = |error| LockError::Io {
            path: self.path.clone(),
            error,
        };
        self.owned = true;
        self.file.set_len(0).map_err(io_error)?;
        self.file.seek(SeekFrom::Start(0)).map_err(io_error)?;
        writeln!(self.file, "{}", std::process::id()).map_err(io_error)
    }
}

impl Drop for DirLock {
    fn drop(&mut self) {
        if !self.owned {
            let _ = self.file.unlock();
            return;
        }
        // Remove while still holding the lock; whoever opened this file in
        // the meantime sees that the path is gone and retries.
        let _ = std::fs::remove_file(&self.path);
        let _ = self.file.unlock();
    }
}

/// The pid in the lock file, if it names a live process.
fn read_pid(file: &mut File) -> Option<u32> {
    let mut text = String::new();
    file.read_to_string(&mut text).ok()?;
    let pid: u32 = text.trim().parse().ok()?;
    let raw = libc::pid_t::try_from(pid).ok().filter(|&p| p > 0)?;
    // SAFETY: kill with signal 0 only checks that the process exists.
    let alive = unsafe { libc::kill(raw, 0) } == 0
        || io::Error::last_os_error().raw_os_error() == Some(libc::EPERM);
    alive.then_some(pid)
}

/// Whether `path` still names the open `file` (same device and inode).
fn same_file(file: &File, path: &Path) -> bool {
    match (file.metadata(), std::fs::symlink_metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_is_refused_with_the_holders_pid_and_released_on_drop() {
        let dir = tempfile::tempdir().unwrap();
        let mut held = DirLock::acquire(dir.path()).unwrap();
        held.announce().unwrap();
        let refused = DirLock::acquire(dir.path()).unwrap_err();
        let text = refused.to_string();
        assert!(
            text.contains(&format!("in use by pid {}", std::process::id())),
            "{text}"
        );
        drop(held);
        assert!(!dir.path().join(LOCK_FILE).exists(), "lock file left");
        DirLock::acquire(dir.path()).expect("free after drop");
    }

    #[test]
    fn a_stale_lock_file_does_not_block() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join(LOCK_FILE), "4242\n").unwrap();
        let lock = DirLock::acquire(dir.path()).expect("stale file, no holder");
        drop(lock);
        // Not announced: the stale file is left as it was.
        assert_eq!(
            std::fs::read_to_string(dir.path().join(LOCK_FILE)).unwrap(),
            "4242\n"
        );
    }

    #[test]
    fn a_planted_symlink_is_not_followed() {
        let dir = tempfile::tempdir().unwrap();
        let victim = dir.path().join("victim.txt");
        std::fs::write(&victim, "precious").unwrap();
        std::os::unix::fs::symlink(&victim, dir.path().join(LOCK_FILE)).unwrap();
        assert!(DirLock::acquire(dir.path()).is_err());
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    }
}
