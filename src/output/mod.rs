//! Files a run writes: a run's history, steps and summary
//! ([`RunOutput::write`](crate::simulation::RunOutput::write), in `run.rs`),
//! JSON, pictures and ParaView series. Above the runs: nothing below
//! `output/` writes a file through it.

#[cfg(all(feature = "plots", any(feature = "rapier-f64", feature = "rapier-f32")))]
pub mod plot;
#[cfg(any(feature = "rapier-f64", feature = "rapier-f32"))]
mod run;
#[cfg(any(feature = "rapier-f64", feature = "rapier-f32"))]
pub use run::write_sheets_csv;
#[cfg(feature = "vtk")]
pub mod vtk;

use crate::error::{MailleError, Result};
use serde::Serialize;
use std::path::Path;

/// Writes `value` as pretty JSON to `path`, creating the parent folder.
///
/// # Errors
/// [`MailleError::Io`] if the folder or file cannot be written; [`MailleError::Json`] if the value does not serialize.
pub fn write_json(path: &Path, value: &impl Serialize) -> Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|source| MailleError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
    }
    let text = serde_json::to_string_pretty(value).map_err(|source| MailleError::Json {
        path: path.to_path_buf(),
        source,
    })?;
    std::fs::write(path, text + "\n").map_err(|source| MailleError::Io {
        path: path.to_path_buf(),
        source,
    })
}
