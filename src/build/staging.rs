//! Staged writing of one asset's outputs: every file — outputs, `report.json`, `report.html` and
//! the stamp — is first written whole (and fsynced) into a hidden folder inside the output
//! folder, `.kiln-staging-<pid>`; only when all of them are there are they renamed into place,
//! the stamp last, under the folder's [`super::lock::OutputLock`]. A write that fails (a full
//! disk, a file-size limit) therefore leaves the previous outputs and stamp exactly as they were,
//! and the staging folder is removed either way.

use crate::error::Error;
use std::io::Write;
use std::path::{Path, PathBuf};

/// A staging folder inside an output folder; removed with everything in it when dropped.
pub struct Staging {
    dir: PathBuf,
    out_dir: PathBuf,
    names: Vec<String>,
}

impl Staging {
    /// Creates the staging folder of `out_dir` (which must exist) for this process.
    pub fn new(out_dir: &Path) -> Result<Staging, Error> {
        let dir = out_dir.join(format!(".kiln-staging-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir(&dir)
            .map_err(|e| Error::file(out_dir, format!("cannot create {}: {e}", dir.display())))?;
        Ok(Staging { dir, out_dir: out_dir.to_path_buf(), names: Vec::new() })
    }

    /// The staging folder: the files staged so far, under their final names.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Stages `bytes` as `name`; an error names the output file it was for.
    pub fn write(&mut self, name: &str, bytes: &[u8]) -> Result<(), Error> {
        let target = self.out_dir.join(name);
        let written = std::fs::File::create(self.dir.join(name)).and_then(|mut f| {
            f.write_all(bytes)?;
            f.sync_all()
        });
        written.map_err(|e| Error::file(&target, format!("cannot write: {e}")))?;
        self.names.push(name.to_string());
        Ok(())
    }

    /// Renames every staged file into the output folder, in the order staged (so the stamp,
    /// staged last, lands last), holding the folder's lock.
    pub fn commit(self) -> Result<(), Error> {
        let _lock = super::lock::OutputLock::acquire(&self.out_dir)?;
        for name in &self.names {
            let target = self.out_dir.join(name);
            std::fs::rename(self.dir.join(name), &target)
                .map_err(|e| Error::file(&target, format!("cannot move into place: {e}")))?;
        }
        Ok(())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}
