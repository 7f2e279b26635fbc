//! The speed of a step: `cargo bench --bench step` prints the tables of
//! `maille bench` (ns per link-step by model switch, sheet size and thread
//! count; the whole paper case; compaction and rest skipping on and off;
//! rapier's soft body on the same sheet; memory; what the machine gives two
//! threads).
//!
//! A plain harness rather than criterion: every table runs its variants
//! batch after batch, round by round, and reports medians and the medians
//! of the per-round ratios, which is what holds still on a shared machine.
//! `MAILLE_BENCH_QUICK=1` runs the small sizes only.

use maille_cli::studies::bench::{BenchSettings, run_bench};

fn main() {
    let mut settings = BenchSettings::default();
    if std::env::var_os("MAILLE_BENCH_QUICK").is_some() {
        settings.sizes = vec![53, 105, 209];
        settings.rounds = 3;
        settings.paper_runs = 3;
    }
    match run_bench(&settings, |what| eprintln!("bench: {what}")) {
        Ok(report) => print!("{}", report.table()),
        Err(e) => {
            eprintln!("bench failed: {e}");
            std::process::exit(1);
        }
    }
}
