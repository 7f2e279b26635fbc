//! `maille paper`: the paper's six cases side by side, their summaries and figures.

use super::*;

/// The arguments of `maille paper`.
#[derive(clap::Args)]
pub struct PaperArgs {
    #[command(flatten)]
    pub overrides: Overrides,
    /// Threads running cases side by side (default: the machine's cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Skip the pictures.
    #[arg(long)]
    pub no_pictures: bool,
}

/// `maille paper`.
pub fn paper(args: PaperArgs) -> Result<Ended> {
    let PaperArgs {
        overrides,
        threads,
        no_pictures,
    } = args;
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
    ended(&finished)
}
