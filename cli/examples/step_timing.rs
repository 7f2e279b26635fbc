//! Times steps of the paper's impact on an `n × n` sheet (default 105):
//! `cargo run --release --example step_timing -- [N] [THREADS] [STEPS]`.
use maille_cli::studies::GridImpact;
use std::time::Instant;

fn main() -> maille::Result<()> {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let n = args.first().copied().unwrap_or(105);
    let threads = args.get(1).copied().unwrap_or(1);
    let steps = args.get(2).copied().unwrap_or(300);
    let mut state = GridImpact {
        threads,
        ..GridImpact::new(n)
    }
    .start()?;
    state.steps(100)?;
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let mut s = state.clone();
        let t = Instant::now();
        s.steps(steps)?;
        best = best.min(t.elapsed().as_secs_f64() / steps as f64);
    }
    let links = state.sheet.network().links().len();
    println!(
        "{n}² on {threads} thread(s): {:.1} µs/step, {:.2} ns/link-step (best of 5 × {steps} steps)",
        best * 1e6,
        best * 1e9 / links as f64
    );
    Ok(())
}
