//! Several runs at once.

use super::{RunOutput, Simulation};
use crate::error::Result;
use crate::scenario::Scenario;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Runs every scenario to its end on up to `threads` threads (at least
/// one); results come back in the order of `scenarios`. Each run is
/// single-threaded and deterministic, so the thread count never changes a
/// result.
///
/// # Errors
/// per case, as [`Simulation::run`](crate::simulation::Simulation::run).
pub fn run_batch(scenarios: &[Scenario], threads: usize) -> Vec<Result<RunOutput>> {
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Result<RunOutput>>>> =
        Mutex::new((0..scenarios.len()).map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..threads.clamp(1, scenarios.len().max(1)) {
            scope.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(scenario) = scenarios.get(k) else {
                        break;
                    };
                    let result = Simulation::new(scenario).and_then(Simulation::run);
                    results.lock().expect("a run panicked")[k] = Some(result);
                }
            });
        }
    });
    results
        .into_inner()
        .expect("a run panicked")
        .into_iter()
        .map(|r| r.expect("every scenario is run"))
        .collect()
}
