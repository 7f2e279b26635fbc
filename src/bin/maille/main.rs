//! `maille`: the command-line program. Parses, validates into a scenario,
//! calls the library, reports. Bad input exits with status 2, a failed run
//! or a file that cannot be written with 1, an interrupted run with 130;
//! each after saying why.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use maille::integrators::{IntegratorSettings, TimeStep};
use maille::scenario::{Scenario, SupportCase, paper_cases};
use maille::simulation::{RunStatus, Simulation, Summary};
use run::{Finished, RunOptions};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

mod folder;
mod reproduce;
mod run;
mod studies;
mod sweep;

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

#[derive(Subcommand)]
enum Command {
    /// Run the paper's six cases (scenarios/*.toml) and draw their figures.
    Paper {
        #[command(flatten)]
        overrides: Overrides,
        /// Threads running cases side by side (default: the machine's cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Skip the pictures.
        #[arg(long)]
        no_pictures: bool,
    },
    /// Run one scenario: a file, or the paper's case given by --supports and --speed.
    Run {
        /// A scenario file (TOML); without it, the paper's case.
        scenario: Option<PathBuf>,
        /// Support case, without a scenario file.
        #[arg(long, value_enum, conflicts_with = "scenario")]
        supports: Option<SupportsArg>,
        /// Impact speed, m/s, without a scenario file (default: 600).
        #[arg(long, conflicts_with = "scenario")]
        speed: Option<f64>,
        #[command(flatten)]
        overrides: Overrides,
        /// Draw the run's pictures (velocity, temperatures, temperature maps).
        #[arg(long)]
        pictures: bool,
        /// Print the scenario with every default filled in, and stop.
        #[arg(long)]
        print_resolved: bool,
        /// Print the summary as one JSON object on stdout (instead of the
        /// table); the files are written as always.
        #[arg(long)]
        json: bool,
        /// Write the run's full state to OUT/checkpoint.bin every N steps
        /// (atomically: a kill leaves the last whole one), for `maille
        /// resume`; removed once the run reaches its end (default: 0, none).
        #[arg(long, value_name = "N", default_value_t = 0)]
        checkpoint_every: u64,
    },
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
    V50 {
        /// A scenario file; without it, the paper's case of --supports.
        scenario: Option<PathBuf>,
        /// Support case, without a scenario file (default: edges).
        #[arg(long, value_enum, conflicts_with = "scenario")]
        supports: Option<SupportsArg>,
        /// A speed the sheet stops, m/s.
        #[arg(long, default_value_t = 200.0)]
        from: f64,
        /// A speed that goes through, m/s.
        #[arg(long, default_value_t = 900.0)]
        to: f64,
        /// Bisect until the bracket is this narrow, m/s.
        #[arg(long, default_value_t = 1.0)]
        resolution: f64,
        /// Runs above the bracket for the fit.
        #[arg(long, default_value_t = 6)]
        fit_points: usize,
        /// Nodes per side of the sheet (default: the scenario's).
        #[arg(long)]
        nodes: Option<usize>,
        /// Print the result as one JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Print a shell's completion script for maille (e.g. `maille
    /// completions bash > ~/.local/share/bash-completion/completions/maille`).
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
    /// Continue a run stopped before its end (a signal, a kill, a crash)
    /// from the checkpoint in its folder: history, steps and summary end as
    /// if it had never stopped.
    Resume {
        /// The run's folder (its --out), holding checkpoint.bin.
        dir: PathBuf,
        /// Checkpoint every N steps from here (default: as the run did).
        #[arg(long, value_name = "N", default_value_t = 0)]
        checkpoint_every: u64,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// Draw the run's pictures at its end.
        #[arg(long)]
        pictures: bool,
        /// A later time limit, s: go on past the run's `end.t_end`.
        #[arg(long)]
        t_end: Option<f64>,
        /// A higher step limit: go on past the run's `end.max_steps`.
        #[arg(long, value_name = "N")]
        max_steps: Option<u64>,
    },
    /// Check a scenario file without running it; print it with every default filled in.
    Check {
        /// The scenario file.
        scenario: PathBuf,
    },
    /// Write a commented starting scenario (the paper's edge case at 600 m/s).
    Init {
        /// Where (`-`: standard output).
        #[arg(default_value = "scenario.toml")]
        file: PathBuf,
        /// Overwrite an existing file.
        #[arg(long)]
        force: bool,
    },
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
    Bench {
        /// Print the report as JSON instead of the tables.
        #[arg(long)]
        json: bool,
        /// Sheet sizes of the scaling table, nodes per side, comma-separated.
        #[arg(long, value_delimiter = ',', default_values_t = [53, 105, 209, 417, 1001])]
        sizes: Vec<usize>,
        /// Thread counts of the scaling table and the paper case,
        /// comma-separated.
        #[arg(long, value_delimiter = ',', default_values_t = [1, 2])]
        threads: Vec<usize>,
        /// Rounds of each table.
        #[arg(long, default_value_t = 9)]
        rounds: usize,
        /// Skip rapier's soft body.
        #[arg(long)]
        no_rapier: bool,
    },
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
    let scenario = maille::scenario::load(path)?;
    let text = std::fs::read_to_string(path).unwrap_or_default();
    Simulation::new(&scenario).map_err(|e| maille::scenario::in_file(e, &text, path))?;
    Ok(scenario)
}

fn real_main() -> Result<Ended> {
    match Cli::parse().command {
        Command::Accuracy {
            out,
            smooth_only,
            step_choice,
        } => {
            if step_choice {
                studies::step_choice(&out)?
            } else {
                studies::accuracy(&out, smooth_only)?
            }
        }
        Command::Substeps { out } => studies::substeps(&out)?,
        Command::Bench {
            json,
            sizes,
            threads,
            rounds,
            no_rapier,
        } => {
            if let Some(&n) = sizes.iter().find(|&&n| !(2..=46_000).contains(&n)) {
                anyhow::bail!("invalid `--sizes` entry {n}: nodes per side from 2 to 46000");
            }
            if threads.contains(&0) {
                anyhow::bail!("invalid `--threads` entry 0: 1 or more");
            }
            let settings = maille::studies::bench::BenchSettings {
                sizes,
                threads,
                rounds: rounds.max(1),
                paper_runs: 5,
                rapier: !no_rapier,
            };
            let report = maille::studies::bench::run_bench(&settings, |what| {
                eprintln!("maille bench: {what}")
            })?;
            if json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                print!("{}", report.table());
            }
        }
        Command::Stress {
            out,
            threads,
            nodes,
            explicit_only,
        } => studies::stress(&out, threads_or_cores(threads), nodes, explicit_only)?,
        Command::Init { file, force } => {
            if file.as_os_str() == "-" {
                print!("{}", maille::scenario::TEMPLATE);
            } else {
                if file.exists() && !force {
                    anyhow::bail!("{} exists: pass --force to overwrite it", file.display());
                }
                std::fs::write(&file, maille::scenario::TEMPLATE)
                    .with_context(|| format!("writing {}", file.display()))?;
                println!(
                    "wrote {}: edit it, check it with `maille check {0}`, run it with `maille run {0}`",
                    file.display()
                );
            }
        }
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
        Command::V50 {
            scenario,
            supports,
            from,
            to,
            resolution,
            fit_points,
            nodes,
            json,
        } => {
            let search = || -> Result<maille::sweep::BallisticLimit> {
                let mut base = match &scenario {
                    Some(path) => load(path)?,
                    None => Scenario::paper(
                        match supports.unwrap_or(SupportsArg::Edges) {
                            SupportsArg::Edges => SupportCase::Edges,
                            SupportsArg::Corners => SupportCase::Corners,
                        },
                        600.0,
                    ),
                };
                if let Some(n) = nodes {
                    base.sheet.nodes_per_side = n;
                    base.validate()?;
                }
                let _stepping = Stepping::start();
                Ok(maille::sweep::ballistic_limit(
                    &base,
                    from,
                    to,
                    resolution,
                    fit_points,
                    &STOP,
                    |r| {
                        if !json {
                            eprintln!(
                                "maille v50: {:7.2} m/s: {:<10} residual {:8.2} m/s ({:.1} s)",
                                r.speed_m_s, r.outcome, r.residual_m_s, r.wall_time_s
                            );
                        }
                    },
                )?)
            };
            let limit = match search() {
                Ok(limit) => limit,
                Err(e) if json => {
                    // A JSON reader gets an object either way.
                    println!("{}", serde_json::json!({ "error": format!("{e:#}") }));
                    return Err(e);
                }
                Err(e) => return Err(e),
            };
            if json {
                println!("{}", serde_json::to_string_pretty(&limit)?);
            } else {
                println!(
                    "V50 = {:.2} m/s (bracket {:.2} to {:.2} m/s, {} runs, {:.1} s of runs){}",
                    limit.v50_m_s,
                    limit.bracket_m_s.0,
                    limit.bracket_m_s.1,
                    limit.runs.len(),
                    limit.wall_time_s,
                    if limit.interrupted {
                        "; interrupted: the bracket so far"
                    } else {
                        ""
                    }
                );
                match limit.fit {
                    Some(f) => println!(
                        "Lambert–Jonas: v_bl = {:.2} m/s, a = {:.4}, p = {:.3}, rms residual {:.2} m/s",
                        f.v_bl_m_s, f.a, f.p, f.rms_m_s
                    ),
                    None => println!("Lambert–Jonas: fewer than three runs through, no fit"),
                }
            }
            if limit.interrupted {
                return Ok(Ended::Interrupted);
            }
        }
        Command::Check { scenario } => {
            let s = load(&scenario)?;
            let sim = Simulation::new(&s)?;
            print!("{}", maille::scenario::to_toml(&s));
            let sheet = sim.sheet();
            println!(
                "\n# {} nodes, {} links, {} fixed, {} in the contact region; critical step {:.3e} s, \
                 first step {:.3e} s; {} projectile(s)",
                sheet.network().nodes().len(),
                sheet.network().links().len(),
                sim.supports().map_or(0, |s| s.len()),
                sim.contact_region().len(),
                sheet.critical_time_step(),
                s.time_step.step_for(sheet),
                s.projectiles.len()
            );
            eprintln!("{}: ok", scenario.display());
        }
        Command::Run {
            scenario,
            supports,
            speed,
            overrides,
            pictures,
            print_resolved,
            checkpoint_every,
            json,
        } => {
            let base = match &scenario {
                Some(path) => load(path)?,
                None => {
                    let case = match supports.unwrap_or(SupportsArg::Edges) {
                        SupportsArg::Edges => SupportCase::Edges,
                        SupportsArg::Corners => SupportCase::Corners,
                    };
                    Scenario::paper(case, speed.unwrap_or(600.0))
                }
            };
            let mut s = overrides.apply(base)?;
            s.output.pictures |= pictures;
            s.validate()?;
            if print_resolved {
                print!("{}", maille::scenario::to_toml(&s));
                return Ok(Ended::Done);
            }
            // The default folder names the case and every override that
            // changes its results (`results/edges-650-n41-dt0.2`), so runs
            // of one scenario with different settings never share one.
            let dir = overrides.out.clone().unwrap_or_else(|| {
                Path::new("results").join(format!("{}{}", s.name, overrides.tag()))
            });
            let options = RunOptions {
                quiet: overrides.quiet,
                vtk_every: s.output.vtk_every,
                pictures: s.output.pictures,
                checkpoint_every,
            };
            let f = run::run_case(&s, &dir, options, &STOP, run::bar(&s.name))?;
            if json {
                println!("{}", serde_json::to_string(&f.summary)?);
            } else {
                print_table(std::slice::from_ref(&f.summary));
                println!("\nwrote {}", dir.display());
            }
            return ended(&[f]);
        }
        Command::Completions { shell } => {
            use clap::CommandFactory;
            clap_complete::generate(shell, &mut Cli::command(), "maille", &mut std::io::stdout());
            return Ok(Ended::Done);
        }
        Command::Resume {
            dir,
            checkpoint_every,
            quiet,
            pictures,
            t_end,
            max_steps,
        } => {
            let options = RunOptions {
                quiet,
                vtk_every: 0,
                pictures,
                checkpoint_every,
            };
            let extend = run::Extend { t_end, max_steps };
            let name = dir
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            let f = run::resume_case(&dir, options, extend, &STOP, run::bar(&name))?;
            print_table(std::slice::from_ref(&f.summary));
            println!("\nwrote {}", dir.display());
            return ended(&[f]);
        }
        Command::Paper {
            overrides,
            threads,
            no_pictures,
        } => {
            let scenarios: Vec<Scenario> = paper_cases()
                .into_iter()
                .map(|s| overrides.apply(s))
                .collect::<Result<_>>()?;
            for s in &scenarios {
                s.validate().with_context(|| format!("case {}", s.name))?;
            }
            let dir = overrides
                .out
                .clone()
                .unwrap_or_else(|| PathBuf::from("results"));
            let options = RunOptions {
                quiet: overrides.quiet,
                vtk_every: overrides.vtk.unwrap_or(0),
                pictures: !no_pictures,
                checkpoint_every: 0,
            };
            let finished = run_all(&scenarios, &dir, options, threads_or_cores(threads))?;
            let summaries: Vec<Summary> = finished.iter().map(|f| f.summary.clone()).collect();
            maille::output::write_json(&dir.join("summary.json"), &summaries)?;
            if !no_pictures {
                for label in ["corners", "edges"] {
                    let runs: Vec<&Finished> = finished
                        .iter()
                        .filter(|f| f.summary.supports == label)
                        .collect();
                    if !runs.is_empty() {
                        run::paper_pictures(&dir, label, &runs)?;
                    }
                }
            }
            print_table(&summaries);
            println!(
                "\nwrote {} (and a folder per case)",
                dir.join("summary.json").display()
            );
            return ended(&finished);
        }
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
