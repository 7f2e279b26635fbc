//! `maille bench`: the speed tables.

use super::*;

/// The arguments of `maille bench`.
#[derive(clap::Args)]
pub struct BenchArgs {
    /// Print the report as JSON instead of the tables.
    #[arg(long)]
    pub json: bool,
    /// Sheet sizes of the scaling table, nodes per side, comma-separated.
    #[arg(long, value_delimiter = ',', default_values_t = [53, 105, 209, 417, 1001])]
    pub sizes: Vec<usize>,
    /// Thread counts of the scaling table and the paper case,
    /// comma-separated.
    #[arg(long, value_delimiter = ',', default_values_t = [1, 2])]
    pub threads: Vec<usize>,
    /// Rounds of each table.
    #[arg(long, default_value_t = 9)]
    pub rounds: usize,
    /// Skip rapier's soft body.
    #[arg(long)]
    pub no_rapier: bool,
}

/// `maille bench`.
pub fn bench(args: BenchArgs) -> Result<Ended> {
    let BenchArgs {
        json,
        sizes,
        threads,
        rounds,
        no_rapier,
    } = args;
    if let Some(&n) = sizes.iter().find(|&&n| !(2..=46_000).contains(&n)) {
        anyhow::bail!("invalid `--sizes` entry {n}: nodes per side from 2 to 46000");
    }
    if threads.contains(&0) {
        anyhow::bail!("invalid `--threads` entry 0: 1 or more");
    }
    let settings = maille_cli::studies::bench::BenchSettings {
        sizes,
        threads,
        rounds: rounds.max(1),
        paper_runs: 5,
        rapier: !no_rapier,
    };
    let report =
        maille_cli::studies::bench::run_bench(&settings, |what| eprintln!("maille bench: {what}"))?;
    if json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", report.table());
    }
    Ok(Ended::Done)
}
