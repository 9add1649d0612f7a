//! The lock that keeps two bakes of one output folder from interleaving: `<out>/.kiln.lock`,
//! held with `File::try_lock` (an advisory `flock` on Unix) while an asset's staged outputs are
//! renamed into place and its stamp last. The kernel releases it when the process dies, so a
//! killed bake never leaves the folder locked.
//!
//! A bake that finds the lock held waits for it, polling, for at most [`WAIT`], then refuses.
//! The holder removes the file as it lets go; a waiter that then locks the removed file (its
//! inode no longer at the path) starts over on the new one, so two bakes never both hold it.

use crate::error::Error;
use std::fs::{File, TryLockError};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// File name of the lock inside an output folder.
pub const LOCK_FILE: &str = ".kiln.lock";
/// How long a bake waits for another to finish writing the same folder before refusing. Writing
/// is renames only (every byte is staged first), so this is far beyond any real hold.
pub const WAIT: Duration = Duration::from_secs(60);
/// Time between two attempts while waiting.
const POLL: Duration = Duration::from_millis(20);

/// The held lock of an output folder; released (and its file removed) when dropped.
pub struct OutputLock {
    file: File,
    path: PathBuf,
}

impl OutputLock {
    /// Takes the lock of `out_dir` (which must exist), waiting up to [`WAIT`] for another bake.
    pub fn acquire(out_dir: &Path) -> Result<OutputLock, Error> {
        let path = out_dir.join(LOCK_FILE);
        let start = Instant::now();
        loop {
            let file = std::fs::OpenOptions::new()
                .create(true)
                .truncate(false)
                .write(true)
                .open(&path)
                .map_err(|e| Error::file(&path, e))?;
            match file.try_lock() {
                Ok(()) if is_at(&file, &path) => return Ok(OutputLock { file, path }),
                Ok(()) => continue,
                Err(TryLockError::WouldBlock) => {}
                Err(TryLockError::Error(e)) => return Err(Error::file(&path, e)),
            }
            if start.elapsed() >= WAIT {
                return Err(Error::file(
                    &path,
                    format!(
                        "another kiln bake is writing this folder and has not finished in {} s; try again when it has",
                        WAIT.as_secs()
                    ),
                ));
            }
            std::thread::sleep(POLL);
        }
    }
}

impl Drop for OutputLock {
    fn drop(&mut self) {
        // Removed while still held, so no one can lock this file after the unlock below.
        let _ = std::fs::remove_file(&self.path);
        let _ = self.file.unlock();
    }
}

/// Whether `path` still names the open `file` (not removed or replaced since it was opened).
fn is_at(file: &File, path: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        match (file.metadata(), std::fs::metadata(path)) {
            (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
            _ => false,
        }
    }
    #[cfg(not(unix))]
    {
        let _ = (file, path);
        true
    }
}
