//! A run's output folder: claimed by one run at a time, marked as in
//! progress until its summary is written, cleared of an earlier run's files.
//!
//! A run writes `in-progress.lock` (its process id) into its folder before
//! anything else and removes it once `summary.json` is written. So a folder
//! holding that file is a run still going, or one that was killed before it
//! could write its summary. A second run into a folder whose lock names a
//! live maille process is refused; a lock left by a dead one is taken over.
//! The run then removes what an earlier run left there (the files maille
//! writes, by name: nothing else), so no file of an old run sits beside the
//! new run's.

use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};

/// The lock file's name.
pub const LOCK: &str = "in-progress.lock";

/// The files and folders a run writes, which a new run into the same
/// folder removes first.
pub const OUTPUTS: &[&str] = &[
    "history.csv",
    "steps.csv",
    "summary.json",
    "sheets.csv",
    "velocity.png",
    "temperature.png",
    "map_top.png",
    "map_oblique.png",
    "vtk",
    "checkpoint.bin",
];

/// A folder claimed for one run. Dropped without [`Self::release`] (the
/// run returned an error before its summary, or panicked), it still
/// removes its lock: the folder is then an ended run's, not a live one's.
pub struct RunFolder {
    lock: PathBuf,
    released: bool,
}

impl Drop for RunFolder {
    fn drop(&mut self) {
        if !self.released {
            let _ = std::fs::remove_file(&self.lock);
        }
    }
}

impl RunFolder {
    /// Creates `dir` if needed, claims it (refusing a folder another live
    /// run holds) and removes an earlier run's outputs.
    pub fn claim(dir: &Path) -> Result<Self> {
        let folder = Self::lock(dir)?;
        for name in OUTPUTS {
            let path = dir.join(name);
            let removed = if path.is_dir() {
                std::fs::remove_dir_all(&path)
            } else {
                std::fs::remove_file(&path)
            };
            match removed {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                    return Err(e)
                        .with_context(|| format!("removing an earlier run's {}", path.display()));
                }
                _ => {}
            }
        }
        Ok(folder)
    }

    /// Creates `dir` if needed and claims it (refusing a folder another
    /// live run holds), leaving its files as they are.
    pub fn lock(dir: &Path) -> Result<Self> {
        Self::lock_as(dir, LOCK)
    }

    /// As [`Self::lock`], with the lock file named `name` (a sweep's tree
    /// has `sweep.lock`, so a case folder's lock and the tree's differ).
    pub fn lock_as(dir: &Path, name: &str) -> Result<Self> {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let lock = dir.join(name);
        let me = std::process::id();
        loop {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&lock)
            {
                Ok(mut f) => {
                    use std::io::Write;
                    writeln!(f, "{me}").with_context(|| format!("writing {}", lock.display()))?;
                    break;
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let holder = std::fs::read_to_string(&lock)
                        .ok()
                        .and_then(|s| s.trim().parse::<u32>().ok());
                    if let Some(pid) = holder
                        && pid != me
                        && is_maille(pid)
                    {
                        bail!(
                            "{} is in use by maille process {pid} (its {name}); wait for it to \
                             end or choose another --out",
                            dir.display()
                        );
                    }
                    // Left by a run that was killed: take the folder over.
                    std::fs::remove_file(&lock)
                        .with_context(|| format!("removing the stale {}", lock.display()))?;
                }
                Err(e) => {
                    return Err(e).with_context(|| format!("creating {}", lock.display()));
                }
            }
        }
        Ok(Self {
            lock,
            released: false,
        })
    }

    /// The run's summary is written: the folder is no longer in progress.
    pub fn release(mut self) -> Result<()> {
        self.released = true;
        std::fs::remove_file(&self.lock)
            .with_context(|| format!("removing {}", self.lock.display()))
    }
}

/// Whether process `pid` is alive and runs maille (Linux: `/proc`; where
/// that cannot be read, any live lock counts as held).
fn is_maille(pid: u32) -> bool {
    let proc = PathBuf::from(format!("/proc/{pid}"));
    if !Path::new("/proc/self").exists() {
        return true;
    }
    match std::fs::read(proc.join("cmdline")) {
        Ok(cmd) => String::from_utf8_lossy(&cmd).contains("maille"),
        Err(_) => false,
    }
}
