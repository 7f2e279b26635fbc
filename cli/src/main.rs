//! `maille`: the command-line program. Parses, validates into a scenario,
//! calls the library, reports. Bad input exits with status 2, a failed run
//! or a file that cannot be written with 1, an interrupted run with 130;
//! each after saying why.

use anyhow::{Context, Result};
use bench::BenchArgs;
use check::{CheckArgs, InitArgs};
use clap::{Parser, Subcommand, ValueEnum};
use maille::integrators::{IntegratorSettings, TimeStep};
use maille::scenario::{Scenario, SupportCase, paper_cases};
use maille::simulation::{RunStatus, Simulation, Summary};
use paper::PaperArgs;
use run::{Finished, RunOptions};
use run_command::{ResumeArgs, RunArgs};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use v50::V50Args;

mod bench;
mod check;
mod folder;
mod paper;
mod reproduce;
mod run;
mod run_command;
mod study_reports;
mod sweep;
mod v50;

/// The context of an error writing a file the program makes (an output,
/// a checkpoint): a fault of the machine (a full disk, a read-only
/// folder), not of the input, so the program exits 1, not 2.
#[derive(Debug)]
pub struct WriteFault(pub PathBuf);

impl std::fmt::Display for WriteFault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "cannot write {}", self.0.display())
    }
}

impl std::error::Error for WriteFault {}

/// Writes `bytes` to `path`; an error names the file and exits 1.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    std::fs::write(path, bytes).map_err(|e| write_fault(e.into(), path))
}

/// `e`, marked as a fault writing `path`.
pub fn write_fault(e: anyhow::Error, path: &Path) -> anyhow::Error {
    e.context(WriteFault(path.to_path_buf()))
}

/// Whether `e` is a fault writing a file (exit 1) rather than bad input.
fn is_write_fault(e: &anyhow::Error) -> bool {
    e.downcast_ref::<WriteFault>().is_some()
        || e.chain().any(|c| {
            c.downcast_ref::<WriteFault>().is_some()
                || matches!(
                    c.downcast_ref::<maille::MailleError>(),
                    Some(maille::MailleError::Io { .. })
                )
        })
}

/// Raised by Ctrl-C, SIGTERM or SIGHUP: runs stop at their next step and
/// write what they have.
static STOP: AtomicBool = AtomicBool::new(false);

/// Runs now stepping (their folders claimed): a signal while none is ends
/// the process at once (set-up, a study), since nothing polls `STOP` then.
static STEPPING: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// Counts a run as stepping while it lives.
pub struct Stepping;

impl Stepping {
    /// A run enters its step loop.
    pub fn start() -> Self {
        STEPPING.fetch_add(1, Ordering::SeqCst);
        Stepping
    }
}

impl Drop for Stepping {
    fn drop(&mut self) {
        STEPPING.fetch_sub(1, Ordering::SeqCst);
    }
}

#[derive(Parser)]
#[command(
    name = "maille",
    version = concat!(env!("CARGO_PKG_VERSION"), " (commit ", env!("MAILLE_COMMIT"), ")"),
    about = "Chain-mail armor under impact (Mseis & Zohdi 2011)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Settings that override a scenario's (or the paper's) values.
#[derive(clap::Args, Clone, Default)]
struct Overrides {
    /// Output folder (default: `results` for `paper`; for `run`,
    /// `results/<name>` followed by the overrides that change results, e.g.
    /// `results/edges-650-n41-dt0.2`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Nodes per side of the square sheet (paper: 105).
    #[arg(long)]
    nodes: Option<usize>,
    /// Step as a fraction of the critical step, in (0, 1] (default: 0.4).
    #[arg(long)]
    dt_safety: Option<f64>,
    /// Time limit, s (default: 150e-6).
    #[arg(long)]
    t_end: Option<f64>,
    /// Time integrator (default: central-difference).
    #[arg(long, value_enum)]
    integrator: Option<IntegratorArg>,
    /// Write a ParaView series (`vtk/sheet.pvd`, `vtk/projectiles.pvd`)
    /// every N steps.
    #[arg(long, value_name = "N")]
    vtk: Option<u64>,
    /// Threads each sheet steps on (default: 1; same results for any count).
    #[arg(long, value_name = "N")]
    sheet_threads: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

#[derive(Clone, Copy, ValueEnum)]
enum IntegratorArg {
    /// Explicit central difference (velocity Verlet).
    CentralDifference,
    /// The paper's staggered implicit midpoint rule, adaptive step.
    ImplicitMidpoint,
}

impl Overrides {
    /// The overrides that change results, as a folder-name suffix:
    /// `-n41-dt0.2-t5e-5-implicit` (threads, VTK and the progress bar
    /// change no result and are left out).
    fn tag(&self) -> String {
        let mut t = String::new();
        if let Some(n) = self.nodes {
            t += &format!("-n{n}");
        }
        if let Some(k) = self.dt_safety {
            t += &format!("-dt{k}");
        }
        if let Some(e) = self.t_end {
            t += &format!("-t{e:e}");
        }
        if let Some(i) = self.integrator {
            t += match i {
                IntegratorArg::CentralDifference => "-central",
                IntegratorArg::ImplicitMidpoint => "-implicit",
            };
        }
        t
    }

    fn apply(&self, mut s: Scenario) -> Result<Scenario> {
        if let Some(k) = self.dt_safety {
            if !(k > 0.0 && k <= 1.0) {
                anyhow::bail!(
                    "invalid `dt safety` = {k}: a fraction of the critical step in (0, 1] \
                     (larger steps are unstable; `maille stress` measures where)"
                );
            }
            s.time_step = TimeStep::Stable { safety: k };
        }
        if let Some(n) = self.nodes {
            s.sheet.nodes_per_side = n;
        }
        if let Some(t) = self.t_end {
            s.end.t_end = t;
        }
        if let Some(i) = self.integrator {
            s.integrator = match i {
                IntegratorArg::CentralDifference => IntegratorSettings::CentralDifference {},
                IntegratorArg::ImplicitMidpoint => IntegratorSettings::implicit_midpoint(),
            };
        }
        if let Some(n) = self.vtk {
            s.output.vtk_every = n;
        }
        if let Some(n) = self.sheet_threads {
            s.threads = n;
        }
        Ok(s)
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum SupportsArg {
    /// Nodes on the four edges fixed.
    Edges,
    /// Nodes within 2.7 mm of a corner fixed.
    Corners,
}

impl SupportsArg {
    /// The paper's support case of `arg`, edges when none is given.
    fn case(arg: Option<SupportsArg>) -> SupportCase {
        match arg.unwrap_or(SupportsArg::Edges) {
            SupportsArg::Edges => SupportCase::Edges,
            SupportsArg::Corners => SupportCase::Corners,
        }
    }
}

#[derive(Subcommand)]
enum Command {
    /// Run the paper's six cases (scenarios/*.toml) and draw their figures.
    Paper(PaperArgs),
    /// Run one scenario: a file, or the paper's case given by --supports and --speed.
    Run(RunArgs),
    /// Run a sweep plan: its cases on the machine's cores, each in
    /// OUT/cases/<hash>/, resumable (complete cases are not run again), then
    /// OUT/results.csv and results.json over every case present.
    Sweep {
        /// The plan (TOML: `base` or `[scenario]`, `[[axes]]`, `combine`).
        plan: PathBuf,
        /// The result tree.
        #[arg(long)]
        out: PathBuf,
        /// Run only shard I of N (`--shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT`):
        /// every N-th case from the I-th, the same split on any machine.
        #[arg(long, value_name = "I/N", value_parser = sweep::parse_shard)]
        shard: Option<(usize, usize)>,
        /// Cases run side by side (default: the machine's cores).
        #[arg(long)]
        jobs: Option<usize>,
        /// Run nothing: gather the summaries already in OUT into the results
        /// and list the missing cases (after a job array's shards).
        #[arg(long)]
        merge: bool,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// The paper's six cases under readings of the model (one choice changed
    /// at a time from MODEL.md's: link area, heat share, contact heat,
    /// conduction, θ0, thermal mass, rupture strain, step), run side by side
    /// and resumable as a sweep into OUT, then set beside the paper's
    /// reported numbers: OUT/readings.md (printed), readings.csv, readings.png.
    Reproduce {
        /// The result tree (default: results/readings).
        #[arg(long, default_value = "results/readings")]
        out: PathBuf,
        /// Run only this reading (repeatable; by its name in the table, e.g.
        /// "default" or "contact heat returned"; default: all twelve).
        #[arg(long = "reading", value_name = "NAME")]
        readings: Vec<String>,
        /// Cases run side by side (default: the machine's cores).
        #[arg(long)]
        jobs: Option<usize>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// The ballistic limit (V50) of a scenario's first projectile: bisection
    /// on its speed between --from (stopped) and --to (through), then a
    /// Lambert–Jonas fit v_r = a·(v^p − v_bl^p)^(1/p) over runs above it.
    V50(V50Args),
    /// Print a shell's completion script for maille (e.g. `maille
    /// completions bash > ~/.local/share/bash-completion/completions/maille`).
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
    /// Continue a run stopped before its end (a signal, a kill, a crash)
    /// from the checkpoint in its folder: history, steps and summary end as
    /// if it had never stopped.
    Resume(ResumeArgs),
    /// Check a scenario file without running it; print it with every default filled in.
    Check(CheckArgs),
    /// Write a commented starting scenario (the paper's edge case at 600 m/s).
    Init(InitArgs),
    /// Work–precision study of every integrator (writes work_precision.csv,
    /// orders.json, work_precision.png).
    Accuracy {
        /// Output folder.
        #[arg(long, default_value = "results/accuracy")]
        out: PathBuf,
        /// Only the smooth problem (skips the paper case, about a minute).
        #[arg(long)]
        smooth_only: bool,
        /// Instead: the six paper cases at safety factors 0.3 to 0.9 against
        /// a reference at 1/16 of 0.4, and the default step they justify
        /// (writes step_choice.csv and step_choice.json).
        #[arg(long, conflicts_with = "smooth_only")]
        step_choice: bool,
    },
    /// Speed: ns per link-step by model switch, sheet size and threads, the
    /// whole paper case, rest skipping on and off, rapier's soft body on the
    /// same sheet, memory.
    Bench(BenchArgs),
    /// The rapier plugin's substepping: the paper case at 600 m/s with rapier
    /// steps of 1, 10, 100 and 1000 sheet steps, against the shared clock.
    Substeps {
        /// Output folder.
        #[arg(long, default_value = "results/substeps")]
        out: PathBuf,
    },
    /// Stability of each integrator and the stress set (writes stress.csv,
    /// stability.csv).
    Stress {
        /// Output folder.
        #[arg(long, default_value = "results/stress")]
        out: PathBuf,
        /// Threads running cases side by side (default: the machine's cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Nodes per side of the stress set's sheets (paper: 105).
        #[arg(long, default_value_t = 105)]
        nodes: usize,
        /// Central differences only (the implicit runs take most of the time).
        #[arg(long)]
        explicit_only: bool,
    },
}

fn threads_or_cores(threads: Option<usize>) -> usize {
    threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

/// What `main` turns into an exit status.
enum Ended {
    Done,
    /// A run was stopped early (a signal, `end.max_steps`): exit 130.
    Interrupted,
    /// A run failed (its summary says why): exit 1.
    Failed,
}

/// How a sweep that ran to its end (or was stopped) ends the program, if
/// not done: interrupted, or failed when a case failed.
fn sweep_ended(end: &sweep::SweepEnd) -> Option<Ended> {
    if end.interrupted {
        Some(Ended::Interrupted)
    } else if end.failed > 0 {
        Some(Ended::Failed)
    } else {
        None
    }
}

fn main() -> ExitCode {
    let _ = ctrlc::set_handler(|| {
        STOP.store(true, Ordering::SeqCst);
        if STEPPING.load(Ordering::SeqCst) == 0 {
            eprintln!("maille: interrupted before any run started stepping: nothing written");
            std::process::exit(130);
        }
    });
    match real_main() {
        Ok(Ended::Done) => ExitCode::SUCCESS,
        Ok(Ended::Interrupted) => ExitCode::from(130),
        Ok(Ended::Failed) => ExitCode::from(1),
        Err(e) => {
            eprintln!("maille: error: {e:#}");
            if is_write_fault(&e) {
                ExitCode::from(1)
            } else {
                ExitCode::from(2)
            }
        }
    }
}

/// A scenario file, read and checked (the network it names included), its
/// errors naming the file, key and line.
fn load(path: &Path) -> Result<Scenario> {
    Ok(load_built(path)?.0)
}

/// A scenario file, read and checked as [`load`] does, with the
/// simulation that checked it (a caller running the scenario as read
/// need not build it again).
fn load_built(path: &Path) -> Result<(Scenario, Simulation)> {
    let scenario = maille::scenario::load(path)?;
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let sim = Simulation::new(&scenario).map_err(|e| maille::scenario::in_file(e, &text, path))?;
    Ok((scenario, sim))
}

fn real_main() -> Result<Ended> {
    match Cli::parse().command {
        Command::Accuracy {
            out,
            smooth_only,
            step_choice,
        } => {
            if step_choice {
                study_reports::step_choice(&out)?
            } else {
                study_reports::accuracy(&out, smooth_only)?
            }
        }
        Command::Substeps { out } => study_reports::substeps(&out)?,
        Command::Bench(args) => return bench::bench(args),
        Command::Stress {
            out,
            threads,
            nodes,
            explicit_only,
        } => study_reports::stress(&out, threads_or_cores(threads), nodes, explicit_only)?,
        Command::Init(args) => return check::init(args),
        Command::Sweep {
            plan,
            out,
            shard,
            jobs,
            merge,
            quiet,
        } => {
            let end = sweep::sweep(
                &plan,
                &out,
                shard,
                threads_or_cores(jobs),
                merge,
                quiet,
                &STOP,
            )?;
            if let Some(ended) = sweep_ended(&end) {
                return Ok(ended);
            }
        }
        Command::Reproduce {
            out,
            readings,
            jobs,
            quiet,
        } => {
            let end = reproduce::reproduce(&out, &readings, threads_or_cores(jobs), quiet, &STOP)?;
            if let Some(ended) = sweep_ended(&end) {
                return Ok(ended);
            }
        }
        Command::V50(args) => return v50::v50(args),
        Command::Check(args) => return check::check(args),
        Command::Run(args) => return run_command::run(args),
        Command::Completions { shell } => {
            use clap::CommandFactory;
            clap_complete::generate(shell, &mut Cli::command(), "maille", &mut std::io::stdout());
            return Ok(Ended::Done);
        }
        Command::Resume(args) => return run_command::resume(args),
        Command::Paper(args) => return paper::paper(args),
    }
    Ok(Ended::Done)
}

/// Runs the cases on up to `threads` threads, a progress bar each.
fn run_all(
    scenarios: &[Scenario],
    dir: &Path,
    options: RunOptions,
    threads: usize,
) -> Result<Vec<Finished>> {
    let bars = indicatif::MultiProgress::new();
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results: std::sync::Mutex<Vec<Option<Result<Finished>>>> =
        std::sync::Mutex::new((0..scenarios.len()).map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..threads.clamp(1, scenarios.len().max(1)) {
            scope.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(s) = scenarios.get(k) else { break };
                    if STOP.load(Ordering::SeqCst) {
                        // Interrupted: the cases not started are not run.
                        continue;
                    }
                    let bar = bars.add(run::bar(&s.name));
                    let r = run::run_case(s, &dir.join(&s.name), options, &STOP, bar);
                    results.lock().expect("a run panicked")[k] = Some(r);
                }
            });
        }
    });
    results
        .into_inner()
        .expect("a run panicked")
        .into_iter()
        .zip(scenarios)
        // A case left out after an interruption has no result.
        .filter_map(|(r, s)| r.map(|r| r.with_context(|| format!("case {}", s.name))))
        .collect()
}

/// The exit of a set of finished runs: an error if one failed, interrupted
/// if one was stopped (their files are written either way).
fn ended(finished: &[Finished]) -> Result<Ended> {
    if let Some(f) = finished.iter().find(|f| f.error.is_some()) {
        eprintln!(
            "maille: error: case {} stopped: {}; its history and summary (status \"failed\") are in {}",
            f.summary.name,
            f.error.as_ref().expect("found above"),
            f.dir.display()
        );
        return Ok(Ended::Failed);
    }
    if let Some(f) = finished.iter().find(|f| run::incomplete(f)) {
        eprintln!(
            "maille: {}: {}; the history and summary so far (status \"{}\") are in {}",
            f.summary.name,
            f.summary.reason.as_deref().unwrap_or("stopped"),
            match f.summary.status {
                RunStatus::Interrupted => "interrupted",
                _ => "failed",
            },
            f.dir.display()
        );
        return Ok(Ended::Interrupted);
    }
    Ok(Ended::Done)
}

fn print_table(rows: &[Summary]) {
    println!(
        "{:<8} {:>6} {:>11} {:>10} {:>10} {:>8} {:>7} {:>7} {:>7} {:>9} {:>6} {:>7}",
        "supports",
        "v0",
        "outcome",
        "v_end",
        "t_rupt",
        "T_max",
        "broken",
        "contact",
        "support",
        "ledger",
        "steps",
        "wall"
    );
    println!(
        "{:<8} {:>6} {:>11} {:>10} {:>10} {:>8} {:>7} {:>7} {:>7} {:>9} {:>6} {:>7}",
        "", "m/s", "", "m/s", "µs", "K", "links", "region", "5 mm", "error", "", "s"
    );
    for s in rows {
        let outcome = match s.status {
            RunStatus::Complete => s.outcome.map_or("-", |o| o.label()),
            RunStatus::Interrupted => "interrupted",
            RunStatus::Failed => "failed",
        };
        let rupture = s
            .first_rupture_time_s
            .map_or("-".to_string(), |t| format!("{:.2}", t * 1e6));
        println!(
            "{:<8} {:>6.0} {:>11} {:>10.1} {:>10} {:>8.1} {:>7} {:>7} {:>7} {:>9.2e} {:>6} {:>7.3}",
            s.supports,
            s.impact_speed_m_s,
            outcome,
            s.final_velocity_m_s,
            rupture,
            s.max_temperature_k,
            s.broken_links,
            s.broken_links_in_contact_region,
            s.broken_links_near_supports,
            s.energy_balance_error,
            s.steps,
            s.wall_time_s
        );
    }
}
