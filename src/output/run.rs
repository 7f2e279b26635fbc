//! A finished run's files: `history.csv`, `steps.csv`, `summary.json` and,
//! with `[[sheets]]`, `sheets.csv`.

use crate::error::{MailleError, Result};
use crate::simulation::{History, RunOutput, write_steps};
use std::path::Path;

impl RunOutput {
    /// Writes `history.csv`, `steps.csv`, `summary.json` and, with
    /// `[[sheets]]`, `sheets.csv` into `dir` (created if needed).
    ///
    /// # Errors
    /// [`MailleError::Io`] or [`MailleError::Json`] if a file cannot be written.
    pub fn write(&self, dir: &Path) -> Result<()> {
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| MailleError::Io { path, source }
        };
        std::fs::create_dir_all(dir).map_err(io(dir))?;
        let csv = dir.join("history.csv");
        let file = std::fs::File::create(&csv).map_err(io(&csv))?;
        let mut w = std::io::BufWriter::new(file);
        self.history.write_csv(&mut w).map_err(io(&csv))?;
        std::io::Write::flush(&mut w).map_err(io(&csv))?;
        write_steps(&dir.join("steps.csv"), &self.steps)?;
        write_sheets_csv(dir, &self.history)?;
        let json = dir.join("summary.json");
        super::write_json(&json, &self.summary)
    }
}

/// Writes `sheets.csv` ([`History::write_sheets_csv`]) into `dir` when the
/// history has `[[sheets]]` rows; nothing without them.
///
/// # Errors
/// [`MailleError::Io`] if the file cannot be written.
pub fn write_sheets_csv(dir: &Path, history: &History) -> Result<()> {
    if history.sheets.is_empty() {
        return Ok(());
    }
    let csv = dir.join("sheets.csv");
    let io = |source| MailleError::Io {
        path: csv.clone(),
        source,
    };
    let mut w = std::io::BufWriter::new(std::fs::File::create(&csv).map_err(io)?);
    history.write_sheets_csv(&mut w).map_err(io)?;
    std::io::Write::flush(&mut w).map_err(io)
}
