//! One run, written as it goes: the history streamed and flushed row by
//! row, a progress bar, the ParaView series, and — however the run ends —
//! a summary that says how it ended.

use crate::folder::RunFolder;
use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use maille::fingerprint::Fnv1a;
use maille::output::plot::{MapView, history_png, sheet_maps_png, temperature_map_png};
use maille::output::vtk::VtkSeries;
use maille::scenario::Scenario;
use maille::simulation::{
    History, HistoryRow, RunStatus, SheetSnapshot, Simulation, StepRecord, Summary,
};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

/// How a run is shown and what it writes besides history and summary.
#[derive(Clone, Copy, Debug)]
pub struct RunOptions {
    /// No progress bar.
    pub quiet: bool,
    /// Write the ParaView series every this many steps (0: none).
    pub vtk_every: u64,
    /// Draw the run's pictures.
    pub pictures: bool,
    /// Write `checkpoint.bin` every this many steps (0: none).
    pub checkpoint_every: u64,
}

/// The name of a run's checkpoint in its folder.
pub const CHECKPOINT: &str = "checkpoint.bin";

/// What a run left: its summary, history and map snapshot, and the sheet's
/// network (for pictures drawn later).
pub struct Finished {
    pub summary: Summary,
    pub history: Vec<HistoryRow>,
    pub snapshot: Option<SheetSnapshot>,
    pub network: maille::network::Network,
    pub dir: PathBuf,
    /// The error it stopped with, if it failed.
    pub error: Option<maille::MailleError>,
}

/// A progress bar that appears only once a run has lasted a second, only on
/// a terminal, and never under `--quiet`.
pub struct Progress {
    bar: ProgressBar,
    start: Instant,
    shown: bool,
    quiet: bool,
    last: Instant,
}

impl Progress {
    pub fn new(bar: ProgressBar, quiet: bool) -> Self {
        bar.set_draw_target(ProgressDrawTarget::hidden());
        Self {
            bar,
            start: Instant::now(),
            shown: false,
            quiet,
            last: Instant::now(),
        }
    }

    fn update(&mut self, sim: &Simulation) {
        if self.quiet || self.last.elapsed() < Duration::from_millis(100) {
            return;
        }
        self.last = Instant::now();
        if !self.shown && self.start.elapsed() > Duration::from_secs(1) {
            self.shown = true;
            if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
                self.bar.set_draw_target(ProgressDrawTarget::stderr());
            }
        }
        let t = sim.sheet().time();
        let t_end = sim.scenario().end.t_end;
        let steps = sim.sheet().totals().steps;
        let rate = steps as f64 / self.start.elapsed().as_secs_f64().max(1e-9);
        self.bar.set_position((1000.0 * t / t_end) as u64);
        self.bar.set_message(format!(
            "t = {:6.2}/{:.0} µs  {:6.0} steps/s  {} links broken",
            t * 1e6,
            t_end * 1e6,
            rate,
            sim.sheet().totals().broken_links
        ));
    }

    fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

/// A bar for one run, labelled `name`.
pub fn bar(name: &str) -> ProgressBar {
    let bar = ProgressBar::new(1000);
    bar.set_style(
        ProgressStyle::with_template("{prefix:>12} [{bar:30}] {msg}")
            .expect("a valid template")
            .progress_chars("=> "),
    );
    bar.set_prefix(name.to_string());
    bar
}

fn io<T>(r: std::io::Result<T>, path: &Path) -> Result<T> {
    r.map_err(|e| crate::write_fault(e.into(), path))
}

/// Runs `scenario` into `dir`. The files are written whatever happens: the
/// history row by row, then the summary (`status` complete, interrupted or
/// failed, with the reason). A run that fails returns its error in
/// [`Finished::error`] after writing them.
pub fn run_case(
    scenario: &Scenario,
    dir: &Path,
    options: RunOptions,
    stop: &AtomicBool,
    progress: ProgressBar,
) -> Result<Finished> {
    run_built(scenario, None, dir, options, stop, progress)
}

/// [`run_case`] from `built`, the simulation of `scenario` already built
/// (by the check of its file), or built here if `None`.
pub fn run_built(
    scenario: &Scenario,
    built: Option<Simulation>,
    dir: &Path,
    options: RunOptions,
    stop: &AtomicBool,
    progress: ProgressBar,
) -> Result<Finished> {
    let sim = match built {
        Some(sim) => sim,
        None => Simulation::new(scenario)?,
    };
    for w in sim.warnings() {
        eprintln!("maille: warning: {}: {w}", scenario.name);
    }
    let folder = RunFolder::claim(dir)?;
    let files = Files::create(dir)?;
    let mut vtk = if options.vtk_every > 0 {
        Some(VtkSeries::new(&dir.join("vtk"))?)
    } else {
        None
    };
    if let Some(v) = vtk.as_mut() {
        v.write(sim.sheet(), &sim.projectiles())?;
    }
    drive(sim, dir, folder, files, vtk, options, stop, progress)
}

/// What `maille resume` may change of the run it continues: a later end
/// (`--t-end`) or a higher step limit (`--max-steps`).
#[derive(Clone, Copy, Debug, Default)]
pub struct Extend {
    /// A new time limit, s: later than the checkpoint's time.
    pub t_end: Option<f64>,
    /// A new step limit: more steps than the checkpoint's.
    pub max_steps: Option<u64>,
}

/// Continues the run whose checkpoint is in `dir` (`maille resume`): its
/// history and steps are cut back to the checkpoint's and carried on, so the
/// folder ends as if the run had never stopped. ParaView frames are not
/// written after a resume (a warning says so).
///
/// Everything is checked before anything in the folder changes: the
/// checkpoint's checksum and fingerprint, its state against the sheet its
/// scenario builds, that `history.csv` and `steps.csv` still begin with
/// the bytes the checkpoint vouches for, that the run can go on (a run
/// stopped by `end.max_steps` needs a higher `--max-steps`), and that no
/// live run holds the folder. A refusal leaves the folder as it was.
pub fn resume_case(
    dir: &Path,
    mut options: RunOptions,
    extend: Extend,
    stop: &AtomicBool,
    progress: ProgressBar,
) -> Result<Finished> {
    let path = dir.join(CHECKPOINT);
    if !path.exists() {
        anyhow::bail!(
            "{} holds no {CHECKPOINT}: only a run started with --checkpoint-every and stopped \
             before its end can be resumed",
            dir.display()
        );
    }
    let mut checkpoint = maille::simulation::Checkpoint::read(&path)?;
    if options.checkpoint_every == 0 {
        options.checkpoint_every = checkpoint.every;
    }
    let (steps, time) = (checkpoint.steps, checkpoint.time);
    let end = &mut checkpoint.scenario.end;
    if let Some(t) = extend.t_end {
        if !(t.is_finite() && t > time) {
            anyhow::bail!(
                "invalid `--t-end` = {t}: a time limit later than the checkpoint's t = {time:e} s"
            );
        }
        end.t_end = t;
    }
    if let Some(max) = extend.max_steps {
        if max <= steps {
            anyhow::bail!(
                "invalid `--max-steps` = {max}: more than the checkpoint's {steps} steps"
            );
        }
        end.max_steps = Some(max);
    }
    if let Some(max) = end.max_steps
        && max <= steps
    {
        anyhow::bail!(
            "{} stopped at its step limit (end.max_steps = {max}): give `--max-steps` above \
             {steps} to go on; nothing was changed",
            dir.display()
        );
    }
    if time >= end.t_end * (1.0 - 1e-12) {
        anyhow::bail!(
            "{} is at its time limit (end.t_end = {:e} s): give a later `--t-end` to go on; \
             nothing was changed",
            dir.display(),
            end.t_end
        );
    }
    checkpoint.scenario.validate()?;
    let streamed = checkpoint.streamed.clone();
    let rows = checkpoint.history_rows;
    let name = checkpoint.scenario.name.clone();
    let vtk_asked = checkpoint.scenario.output.vtk_every > 0;
    options.vtk_every = 0;
    options.pictures |= checkpoint.scenario.output.pictures;
    let sim =
        Simulation::resume(checkpoint).with_context(|| format!("resuming {}", path.display()))?;
    for name in ["history.csv", "steps.csv"] {
        if !streamed.iter().any(|f| f.name == name) {
            anyhow::bail!(
                "{} does not record {name}: it was not written by `maille run`",
                path.display()
            );
        }
    }
    for f in &streamed {
        verify_prefix(dir, f)?;
    }
    let folder = RunFolder::lock(dir)?;
    if vtk_asked {
        eprintln!("maille: warning: {name}: no ParaView frames are written after a resume");
    }
    // The interrupted run's summary and pictures are stale.
    for stale in crate::folder::OUTPUTS
        .iter()
        .filter(|f| !matches!(**f, "history.csv" | "steps.csv" | "vtk" | "checkpoint.bin"))
    {
        let p = dir.join(stale);
        if p.is_file() {
            std::fs::remove_file(&p).with_context(|| format!("removing {}", p.display()))?;
        }
    }
    let files = Files::continue_at(dir, &streamed, rows)?;
    drive(sim, dir, folder, files, None, options, stop, progress)
}

/// Checks that `dir/f.name` begins with the `f.bytes` bytes whose hash is
/// `f.hash`, without changing it.
fn verify_prefix(dir: &Path, f: &maille::simulation::StreamedFile) -> Result<()> {
    use std::io::Read;
    let path = dir.join(&f.name);
    let file = std::fs::File::open(&path)
        .with_context(|| format!("reading {} to resume", path.display()))?;
    let mut hash = Fnv1a::default();
    let mut left = f.bytes;
    let mut r = std::io::BufReader::new(file).take(f.bytes);
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let k = r
            .read(&mut buf)
            .with_context(|| format!("reading {} to resume", path.display()))?;
        if k == 0 {
            break;
        }
        hash.update(&buf[..k]);
        left -= k as u64;
    }
    if left > 0 {
        anyhow::bail!(
            "{} has {} bytes, fewer than the {} the checkpoint recorded: the checkpoint is not \
             this folder's run, or the file was cut since the run stopped; nothing was changed",
            path.display(),
            f.bytes - left,
            f.bytes
        );
    }
    if hash.0 != f.hash {
        anyhow::bail!(
            "{} does not begin as it did when the checkpoint was taken: the checkpoint is not \
             this folder's run, or the file was edited; nothing was changed",
            path.display()
        );
    }
    Ok(())
}

/// A streamed file: its writer, and the length and hash of what it holds.
struct Stream {
    w: std::io::BufWriter<std::fs::File>,
    path: PathBuf,
    name: &'static str,
    bytes: u64,
    hash: Fnv1a,
    /// One row as it is made.
    buf: Vec<u8>,
}

impl Stream {
    fn create(dir: &Path, name: &'static str, header: &str) -> Result<Self> {
        let path = dir.join(name);
        let w = std::io::BufWriter::new(io(std::fs::File::create(&path), &path)?);
        let mut s = Self {
            w,
            path,
            name,
            bytes: 0,
            hash: Fnv1a::default(),
            buf: Vec::new(),
        };
        s.write(format!("{header}\n").as_bytes())?;
        Ok(s)
    }

    /// The file as the checkpoint recorded it, cut back to its `f.bytes`
    /// (checked by [`verify_prefix`] beforehand), to append to.
    fn continue_at(dir: &Path, f: &maille::simulation::StreamedFile) -> Result<Self> {
        let path = dir.join(&f.name);
        let name = match f.name.as_str() {
            "history.csv" => "history.csv",
            "steps.csv" => "steps.csv",
            other => anyhow::bail!("unknown streamed file {other}"),
        };
        let mut file = std::fs::OpenOptions::new()
            .write(true)
            .open(&path)
            .with_context(|| format!("opening {}", path.display()))?;
        file.set_len(f.bytes)
            .with_context(|| format!("cutting {} back", path.display()))?;
        std::io::Seek::seek(&mut file, std::io::SeekFrom::End(0))
            .with_context(|| format!("opening {}", path.display()))?;
        Ok(Self {
            w: std::io::BufWriter::new(file),
            path,
            name,
            bytes: f.bytes,
            hash: Fnv1a(f.hash),
            buf: Vec::new(),
        })
    }

    fn write(&mut self, bytes: &[u8]) -> Result<()> {
        io(self.w.write_all(bytes), &self.path)?;
        self.bytes += bytes.len() as u64;
        self.hash.update(bytes);
        Ok(())
    }

    /// Writes the row `make` writes (into the stream's own buffer, so
    /// the length and hash see exactly its bytes).
    fn row(&mut self, make: impl FnOnce(&mut Vec<u8>) -> std::io::Result<()>) -> Result<()> {
        let mut buf = std::mem::take(&mut self.buf);
        buf.clear();
        io(make(&mut buf), &self.path)?;
        let written = self.write(&buf);
        self.buf = buf;
        written
    }

    fn flush(&mut self) -> Result<()> {
        io(self.w.flush(), &self.path)
    }

    fn record(&self) -> maille::simulation::StreamedFile {
        maille::simulation::StreamedFile {
            name: self.name.into(),
            bytes: self.bytes,
            hash: self.hash.0,
        }
    }
}

/// The streamed files of a run: the history and the steps.
struct Files {
    csv: Stream,
    steps: Stream,
    /// History rows written.
    written: usize,
}

impl Files {
    fn create(dir: &Path) -> Result<Self> {
        Ok(Self {
            csv: Stream::create(dir, "history.csv", History::CSV_HEADER)?,
            steps: Stream::create(dir, "steps.csv", StepRecord::CSV_HEADER)?,
            written: 0,
        })
    }

    /// The files of an interrupted run, cut back to what the checkpoint
    /// recorded, to append to.
    fn continue_at(
        dir: &Path,
        streamed: &[maille::simulation::StreamedFile],
        rows: usize,
    ) -> Result<Self> {
        let find = |name: &str| {
            streamed
                .iter()
                .find(|f| f.name == name)
                .ok_or_else(|| anyhow::anyhow!("the checkpoint does not record {name}"))
        };
        Ok(Self {
            csv: Stream::continue_at(dir, find("history.csv")?)?,
            steps: Stream::continue_at(dir, find("steps.csv")?)?,
            written: rows,
        })
    }

    /// Writes the rows and steps not yet written, and flushes both.
    fn catch_up(&mut self, sim: &mut Simulation) -> Result<()> {
        let rows = &sim.history().rows;
        for r in &rows[self.written..] {
            self.csv.row(|w| History::write_row(w, r))?;
        }
        self.written = rows.len();
        self.csv.flush()?;
        for step in sim.drain_steps() {
            self.steps.row(|w| step.write_row(w))?;
        }
        self.steps.flush()
    }

    /// What the checkpoint records of the files.
    fn record(&self) -> Vec<maille::simulation::StreamedFile> {
        vec![self.csv.record(), self.steps.record()]
    }
}

/// Steps `sim` to its end, streaming its files, writing its checkpoints,
/// then its summary and pictures.
#[allow(clippy::too_many_arguments)]
fn drive(
    mut sim: Simulation,
    dir: &Path,
    folder: RunFolder,
    mut files: Files,
    mut vtk: Option<VtkSeries>,
    options: RunOptions,
    stop: &AtomicBool,
    progress: ProgressBar,
) -> Result<Finished> {
    let _stepping = crate::Stepping::start();
    let mut progress = Progress::new(progress, options.quiet);
    let mut error = None;
    let checkpoint_path = dir.join(CHECKPOINT);
    loop {
        if let Some(reason) = sim.interruption(stop) {
            // Where it stopped is where a resume goes on from.
            if options.checkpoint_every > 0 && sim.outcome().is_none() {
                files.catch_up(&mut sim)?;
                let mut c = sim.checkpoint()?;
                c.every = options.checkpoint_every;
                c.streamed = files.record();
                c.write(&checkpoint_path)?;
            }
            sim.interrupt(reason);
            break;
        }
        if let Err(e) = sim.step() {
            sim.fail(&e);
            error = Some(e);
            break;
        }
        if sim.history().rows.len() > files.written {
            files.catch_up(&mut sim)?;
        }
        let steps = sim.sheet().totals().steps;
        if let Some(v) = vtk.as_mut()
            && steps.is_multiple_of(options.vtk_every)
        {
            v.write(sim.sheet(), &sim.projectiles())?;
        }
        if options.checkpoint_every > 0
            && steps.is_multiple_of(options.checkpoint_every)
            && sim.outcome().is_none()
        {
            // The files first: a checkpoint never runs ahead of them.
            files.catch_up(&mut sim)?;
            let mut c = sim.checkpoint()?;
            c.every = options.checkpoint_every;
            c.streamed = files.record();
            c.write(&checkpoint_path)?;
        }
        progress.update(&sim);
        if sim.outcome().is_some() {
            break;
        }
    }
    progress.finish();
    files.catch_up(&mut sim)?;
    if let Some(v) = vtk.as_mut() {
        v.write(sim.sheet(), &sim.projectiles())?;
    }
    let summary = sim.summary();
    maille::output::write_json(&dir.join("summary.json"), &summary)?;
    maille::output::write_sheets_csv(dir, sim.history())?;
    // A run that reached its end needs no checkpoint; an interrupted one
    // keeps its last, for `maille resume`.
    if summary.status != RunStatus::Interrupted && checkpoint_path.exists() {
        std::fs::remove_file(&checkpoint_path)
            .with_context(|| format!("removing {}", checkpoint_path.display()))?;
    }
    folder.release()?;
    let finished = Finished {
        summary,
        history: sim.history().rows.clone(),
        snapshot: sim.snapshot().cloned(),
        network: sim.sheet().network().clone(),
        dir: dir.to_path_buf(),
        error,
    };
    if options.pictures {
        case_pictures(&finished)?;
    }
    Ok(finished)
}

/// The pictures of one run: velocity and temperature histories, and the
/// temperature map from above and in 3-D.
pub fn case_pictures(f: &Finished) -> Result<()> {
    let name = f.summary.name.as_str();
    let rows = &f.history;
    history_png(
        &f.dir.join("velocity.png"),
        &format!("projectile velocity, {name}"),
        "velocity along the flight, m/s",
        &[(
            name,
            rows.iter()
                .map(|r| (r.time, r.projectile_velocity.z))
                .collect(),
        )],
        (800, 500),
    )?;
    history_png(
        &f.dir.join("temperature.png"),
        &format!("mean temperature, {name}"),
        "temperature, K",
        &[
            (
                "contact region",
                rows.iter()
                    .map(|r| (r.time, r.mean_temperature_contact))
                    .collect(),
            ),
            (
                "~whole sheet",
                rows.iter().map(|r| (r.time, r.mean_temperature)).collect(),
            ),
        ],
        (800, 500),
    )?;
    if let Some(s) = &f.snapshot {
        temperature_map_png(
            &f.dir.join("map_top.png"),
            name,
            &f.network,
            s,
            MapView::Top,
            (760, 640),
        )?;
        temperature_map_png(
            &f.dir.join("map_oblique.png"),
            name,
            &f.network,
            s,
            MapView::Oblique,
            (760, 640),
        )?;
        if f.summary.sheets.len() > 1 {
            let counts: Vec<usize> = f.summary.sheets.iter().map(|p| p.nodes).collect();
            sheet_maps_png(&f.dir, name, &f.network, s, &counts)?;
        }
    }
    Ok(())
}

/// The paper's figures for a set of runs of one support case: the
/// projectiles' velocities on one axis (figures 4 and 6, right) and the mean
/// temperatures of the contact region and of the sheet (figures 5 and 7).
pub fn paper_pictures(dir: &Path, label: &str, runs: &[&Finished]) -> Result<()> {
    let names: Vec<String> = runs
        .iter()
        .map(|f| format!("{:.0} m/s", f.summary.impact_speed_m_s))
        .collect();
    let velocity: Vec<(&str, Vec<(f64, f64)>)> = runs
        .iter()
        .zip(&names)
        .map(|(f, n)| {
            (
                n.as_str(),
                f.history
                    .iter()
                    .map(|r| (r.time, r.projectile_velocity.z))
                    .collect(),
            )
        })
        .collect();
    history_png(
        &dir.join(format!("velocity-{label}.png")),
        &format!("projectile velocity, fixed {label}"),
        "velocity along the flight, m/s",
        &velocity,
        (800, 500),
    )?;
    let contact: Vec<String> = names
        .iter()
        .map(|n| format!("{n}, contact region"))
        .collect();
    let sheet: Vec<String> = names.iter().map(|n| format!("~{n}, whole sheet")).collect();
    let mut temperature = Vec::new();
    for (k, f) in runs.iter().enumerate() {
        temperature.push((
            contact[k].as_str(),
            f.history
                .iter()
                .map(|r| (r.time, r.mean_temperature_contact))
                .collect(),
        ));
        temperature.push((
            sheet[k].as_str(),
            f.history
                .iter()
                .map(|r| (r.time, r.mean_temperature))
                .collect(),
        ));
    }
    history_png(
        &dir.join(format!("temperature-{label}.png")),
        &format!("mean temperature, fixed {label}"),
        "temperature, K",
        &temperature,
        (800, 500),
    )?;
    Ok(())
}

/// `true` when a finished run did not run to its end.
pub fn incomplete(f: &Finished) -> bool {
    f.summary.status != RunStatus::Complete
}
