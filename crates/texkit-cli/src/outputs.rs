//! All-or-nothing output folders, for the commands that write several
//! files into one (`mipmap`, `compare --out`, `gallery`). Every file is
//! written into a temporary folder inside the output folder first and
//! moved into place only once all are written, so a failed run leaves the
//! folder's files as they were. Then the files an earlier run of the same
//! command wrote that this one did not (a skipped storage.png, a level or
//! a filter no longer made) are removed, each named on stdout, so that the
//! folder describes one run. A command says which names are its outputs;
//! other files (the user's) are never touched.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

/// An output folder being written.
pub struct Outputs {
    dir: PathBuf,
    staging: PathBuf,
    written: Vec<String>,
    is_output: Box<dyn Fn(&str) -> bool>,
}

impl Outputs {
    /// Starts writing `command`'s files into `dir` (created if missing);
    /// `is_output(name)` says whether a file there is one of the command's.
    pub fn new(
        dir: &Path,
        command: &str,
        is_output: impl Fn(&str) -> bool + 'static,
    ) -> Result<Self> {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create the output folder {}", dir.display()))?;
        let staging = dir.join(format!(".texkit-{command}.tmp-{}", std::process::id()));
        std::fs::create_dir_all(&staging)
            .with_context(|| format!("cannot create the temporary folder {}", staging.display()))?;
        Ok(Outputs {
            dir: dir.to_path_buf(),
            staging,
            written: Vec::new(),
            is_output: Box::new(is_output),
        })
    }

    /// Where to write the file `name` now (in the temporary folder).
    pub fn file(&mut self, name: &str) -> PathBuf {
        self.written.push(name.to_string());
        self.staging.join(name)
    }

    /// Where `name` will be once the run is committed.
    pub fn final_path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Moves every file into place, then removes the command's other files
    /// in the folder (from earlier runs), saying so. The number of files
    /// written.
    pub fn commit(self) -> Result<usize> {
        for name in &self.written {
            let to = self.dir.join(name);
            std::fs::rename(self.staging.join(name), &to)
                .with_context(|| format!("cannot move {} into place", to.display()))?;
        }
        let entries = std::fs::read_dir(&self.dir)
            .with_context(|| format!("cannot list {}", self.dir.display()))?;
        let mut stale: Vec<String> = entries
            .filter_map(|e| e.ok())
            .filter(|e| e.file_type().is_ok_and(|t| t.is_file()))
            .filter_map(|e| e.file_name().into_string().ok())
            .filter(|n| (self.is_output)(n) && !self.written.contains(n))
            .collect();
        stale.sort();
        for name in stale {
            let path = self.dir.join(&name);
            std::fs::remove_file(&path)
                .with_context(|| format!("cannot remove the stale {}", path.display()))?;
            println!(
                "  removed {} (from an earlier run; not part of this one)",
                path.display()
            );
        }
        Ok(self.written.len())
    }
}

impl Drop for Outputs {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.staging);
    }
}
