//! `maille run` and `maille resume`: one case into its folder, or the continuation of one stopped early.

use super::*;

/// The arguments of `maille run`.
#[derive(clap::Args)]
pub struct RunArgs {
    /// A scenario file (TOML); without it, the paper's case.
    pub scenario: Option<PathBuf>,
    /// Support case, without a scenario file.
    #[arg(long, value_enum, conflicts_with = "scenario")]
    pub supports: Option<SupportsArg>,
    /// Impact speed, m/s, without a scenario file (default: 600).
    #[arg(long, conflicts_with = "scenario")]
    pub speed: Option<f64>,
    #[command(flatten)]
    pub overrides: Overrides,
    /// Draw the run's pictures (velocity, temperatures, temperature maps).
    #[arg(long)]
    pub pictures: bool,
    /// Print the scenario with every default filled in, and stop.
    #[arg(long)]
    pub print_resolved: bool,
    /// Print the summary as one JSON object on stdout (instead of the
    /// table); the files are written as always.
    #[arg(long)]
    pub json: bool,
    /// Write the run's full state to OUT/checkpoint.bin every N steps
    /// (atomically: a kill leaves the last whole one), for `maille
    /// resume`; removed once the run reaches its end (default: 0, none).
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub checkpoint_every: u64,
}

/// `maille run`.
pub fn run(args: RunArgs) -> Result<Ended> {
    let RunArgs {
        scenario,
        supports,
        speed,
        overrides,
        pictures,
        print_resolved,
        json,
        checkpoint_every,
    } = args;
    let (base, built) = match &scenario {
        Some(path) => {
            let (base, sim) = load_built(path)?;
            (base, Some(sim))
        }
        None => (
            Scenario::paper(SupportsArg::case(supports), speed.unwrap_or(600.0)),
            None,
        ),
    };
    let mut s = overrides.apply(base.clone())?;
    s.output.pictures |= pictures;
    s.validate()?;
    if print_resolved {
        print!("{}", maille::scenario::to_toml(&s));
        return Ok(Ended::Done);
    }
    // The default folder names the case and every override that
    // changes its results (`results/edges-650-n41-dt0.2`), so runs
    // of one scenario with different settings never share one.
    let dir = overrides
        .out
        .clone()
        .unwrap_or_else(|| Path::new("results").join(format!("{}{}", s.name, overrides.tag())));
    let options = RunOptions {
        quiet: overrides.quiet,
        vtk_every: s.output.vtk_every,
        pictures: s.output.pictures,
        checkpoint_every,
    };
    // (the simulation that checked the file, where nothing changed it:
    // a scene is built once)
    let built = built.filter(|_| s == base);
    let f = run::run_built(&s, built, &dir, options, &STOP, run::bar(&s.name))?;
    if json {
        println!("{}", serde_json::to_string(&f.summary)?);
    } else {
        print_table(std::slice::from_ref(&f.summary));
        println!("\nwrote {}", dir.display());
    }
    ended(&[f])
}

/// The arguments of `maille resume`.
#[derive(clap::Args)]
pub struct ResumeArgs {
    /// The run's folder (its --out), holding checkpoint.bin.
    pub dir: PathBuf,
    /// Checkpoint every N steps from here (default: as the run did).
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub checkpoint_every: u64,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Draw the run's pictures at its end.
    #[arg(long)]
    pub pictures: bool,
    /// A later time limit, s: go on past the run's `end.t_end`.
    #[arg(long)]
    pub t_end: Option<f64>,
    /// A higher step limit: go on past the run's `end.max_steps`.
    #[arg(long, value_name = "N")]
    pub max_steps: Option<u64>,
}

/// `maille resume`.
pub fn resume(args: ResumeArgs) -> Result<Ended> {
    let ResumeArgs {
        dir,
        checkpoint_every,
        quiet,
        pictures,
        t_end,
        max_steps,
    } = args;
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
    ended(&[f])
}
