//! `maille`: the command-line program. Parses, validates into a scenario,
//! calls the library, reports.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use maille::integrators::{IntegratorSettings, TimeStep};
use maille::scenario::{Scenario, SupportCase, paper_cases};
use maille::simulation::{RunOutput, Simulation, Summary, run_batch};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

mod studies;

#[derive(Parser)]
#[command(
    name = "maille",
    version,
    about = "Chain-mail armor under impact (Mseis & Zohdi 2011)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Settings shared by `paper` and `run`.
#[derive(clap::Args, Clone)]
struct Common {
    /// Output folder (default: `results` for `paper`, `results/<supports>-<speed>` for `run`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Nodes per side of the square sheet (paper: 105).
    #[arg(long, default_value_t = 105)]
    nodes: usize,
    /// Step as a fraction of the critical step, in (0, 1].
    #[arg(long, default_value_t = 0.4)]
    dt_safety: f64,
    /// Time limit, s.
    #[arg(long, default_value_t = 150e-6)]
    t_end: f64,
    /// Time integrator.
    #[arg(long, value_enum, default_value = "central-difference")]
    integrator: IntegratorArg,
}

#[derive(Clone, Copy, ValueEnum)]
enum IntegratorArg {
    /// Explicit central difference (velocity Verlet).
    CentralDifference,
    /// The paper's staggered implicit midpoint rule, adaptive step.
    ImplicitMidpoint,
}

impl Common {
    fn check(&self) -> Result<()> {
        if !(self.dt_safety > 0.0 && self.dt_safety <= 1.0) {
            anyhow::bail!(
                "invalid `dt safety` = {}: a fraction of the critical step in (0, 1] \
                 (larger steps are unstable; `maille stress` measures where)",
                self.dt_safety
            );
        }
        Ok(())
    }

    fn apply(&self, mut s: Scenario) -> Scenario {
        s.sheet.nodes_per_side = self.nodes;
        s.time_step = TimeStep::Stable {
            safety: self.dt_safety,
        };
        s.end.t_end = self.t_end;
        s.integrator = match self.integrator {
            IntegratorArg::CentralDifference => IntegratorSettings::CentralDifference,
            IntegratorArg::ImplicitMidpoint => IntegratorSettings::implicit_midpoint(),
        };
        s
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
    /// Run the paper's six cases (corners and edges at 400, 500, 600 m/s).
    Paper {
        #[command(flatten)]
        common: Common,
        /// Threads running cases side by side (default: the machine's cores).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Run one case.
    Run {
        /// Support case.
        #[arg(long, value_enum, default_value = "edges")]
        supports: SupportsArg,
        /// Impact speed, m/s.
        #[arg(long, default_value_t = 600.0)]
        speed: f64,
        #[command(flatten)]
        common: Common,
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

fn main() -> ExitCode {
    match real_main() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("maille: error: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn real_main() -> Result<()> {
    match Cli::parse().command {
        Command::Accuracy { out, smooth_only } => studies::accuracy(&out, smooth_only)?,
        Command::Substeps { out } => studies::substeps(&out)?,
        Command::Stress {
            out,
            threads,
            nodes,
            explicit_only,
        } => studies::stress(&out, threads_or_cores(threads), nodes, explicit_only)?,
        Command::Paper { common, threads } => {
            common.check()?;
            let scenarios: Vec<Scenario> =
                paper_cases().into_iter().map(|s| common.apply(s)).collect();
            for s in &scenarios {
                s.validate().with_context(|| format!("case {}", s.name))?;
            }
            let results = run_batch(&scenarios, threads_or_cores(threads));
            let mut summaries = Vec::new();
            let dir = common
                .out
                .clone()
                .unwrap_or_else(|| PathBuf::from("results"));
            for (s, r) in scenarios.iter().zip(results) {
                let out = r.with_context(|| format!("case {}", s.name))?;
                write_case(&dir.join(&s.name), &out)?;
                summaries.push(out.summary);
            }
            maille::output::write_json(&dir.join("summary.json"), &summaries)?;
            print_table(&summaries);
            println!("\nwrote {}", dir.join("summary.json").display());
        }
        Command::Run {
            supports,
            speed,
            common,
        } => {
            common.check()?;
            let case = match supports {
                SupportsArg::Edges => SupportCase::Edges,
                SupportsArg::Corners => SupportCase::Corners,
            };
            let scenario = common.apply(Scenario::paper(case, speed));
            let dir = common
                .out
                .clone()
                .unwrap_or_else(|| Path::new("results").join(&scenario.name));
            let out = Simulation::new(&scenario)?.run()?;
            write_case(&dir, &out)?;
            print_table(std::slice::from_ref(&out.summary));
            println!("\nwrote {}", dir.display());
        }
    }
    Ok(())
}

fn write_case(dir: &Path, out: &RunOutput) -> Result<()> {
    out.write(dir)
        .with_context(|| format!("writing {}", dir.display()))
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
        let outcome = s.outcome.map_or("-", |o| o.label());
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
