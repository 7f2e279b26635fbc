//! Sweeps: many runs of one scenario with some of its keys varied, and the
//! ballistic limit. Rapier-free in the binary's sense: a [`Sweep`] is its
//! cases as [`Scenario`](crate::scenario::Scenario)s, each with a stable
//! hash; [`run_cases`] runs them on threads and hands each
//! [`Summary`] back; [`results_row`] is a case's row of the results table.
//! The `maille sweep` command writes the folders, resumes and shards on
//! top of these.

mod ballistic_limit;
mod plan;

pub use ballistic_limit::{
    BallisticLimit, LambertJonas, LimitRun, MAX_FIT_POINTS, MIN_RELATIVE_RESOLUTION,
    ballistic_limit, fit_lambert_jonas, run_at, through,
};
pub use plan::{
    AxisSpec, Case, Combine, Distribution, MAX_CASES, RandomAxis, Sweep, scenario_hash,
};

use crate::simulation::{RunOutput, Simulation, Summary};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Runs `cases` on `jobs` threads, one case a thread (each case's own
/// sheet threads set to 1), until all are done or `stop` is raised (the
/// runs in flight then end as interrupted); `done` sees each case with its
/// output as it ends, on the thread that ran it.
pub fn run_cases(
    cases: &[&Case],
    jobs: usize,
    stop: &AtomicBool,
    done: &(dyn Fn(&Case, crate::Result<RunOutput>) + Sync),
) {
    let next = AtomicUsize::new(0);
    std::thread::scope(|scope| {
        for _ in 0..jobs.max(1).min(cases.len().max(1)) {
            scope.spawn(|| {
                loop {
                    if stop.load(Ordering::Relaxed) {
                        break;
                    }
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(case) = cases.get(i) else { break };
                    let mut scenario = case.scenario.clone();
                    scenario.threads = 1;
                    let out = Simulation::new(&scenario).map(|sim| sim.run_until(stop));
                    done(case, out);
                }
            });
        }
    });
}

/// A case's row of the results table: `case` (the hash), each axis's value
/// under its key, then every scalar field of the summary (vectors and
/// lists as JSON; the scenario left out: it is in the case's folder).
pub fn results_row(keys: &[String], case: &Case, summary: &Summary) -> Vec<(String, String)> {
    let mut row = vec![("case".to_string(), case.hash.clone())];
    for (k, v) in keys.iter().zip(&case.values) {
        let text = match v {
            toml::Value::String(s) => s.clone(),
            other => other.to_string(),
        };
        row.push((k.clone(), text));
    }
    row.extend(summary_cells(summary));
    row
}

/// Every scalar field of `summary` by name, as a results table writes it
/// (null as empty, strings bare, numbers and lists as JSON; the scenario
/// left out).
pub fn summary_cells(summary: &Summary) -> Vec<(String, String)> {
    let Ok(serde_json::Value::Object(map)) = serde_json::to_value(summary) else {
        return Vec::new();
    };
    map.into_iter()
        .filter(|(k, _)| k != "scenario")
        .map(|(k, v)| {
            let text = match v {
                serde_json::Value::Null => String::new(),
                serde_json::Value::String(s) => s,
                other => other.to_string(),
            };
            (k, text)
        })
        .collect()
}
