//! Stability, measured: the largest stable step of each integrator, what
//! happens beyond it, and a stress set of impacts far from the paper's.

use glam::DVec3;
use maille::error::Result;
use maille::integrators::{ImplicitMidpointSettings, IntegratorSettings, TimeStep};
use maille::scenario::{Scenario, SupportCase};
use maille::simulation::Simulation;
use serde::{Deserialize, Serialize};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// A run's ledger may drift this much and still count as stable.
pub const STABLE_LEDGER: f64 = 0.01;

/// One case of the stress set.
#[derive(Clone, Debug, PartialEq)]
pub struct StressCase {
    /// A short name.
    pub name: String,
    /// The scenario.
    pub scenario: Scenario,
}

/// What a stress case did.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StressOutcome {
    /// The case.
    pub case: String,
    /// The integrator.
    pub integrator: String,
    /// Nodes per side.
    pub nodes_per_side: usize,
    /// Ran to its end with the ledger within [`STABLE_LEDGER`].
    pub stable: bool,
    /// How the run ended (`perforated`, …), or the error it stopped with.
    pub outcome: String,
    /// Largest relative ledger error (none if it stopped with an error).
    pub ledger_error: Option<f64>,
    /// Projectile velocity along its initial direction at the end, m/s.
    pub final_velocity_m_s: Option<f64>,
    /// Ruptured links at the end.
    pub broken_links: Option<usize>,
    /// Steps taken.
    pub steps: Option<u64>,
    /// Mean step, s.
    pub mean_dt_s: Option<f64>,
    /// Wall time, s.
    pub wall_time_s: f64,
}

/// The paper's edge case at 600 m/s with `f` applied.
fn edge_600(name: &str, nodes: usize, f: impl FnOnce(&mut Scenario)) -> StressCase {
    let mut scenario = Scenario::paper(SupportCase::Edges, 600.0);
    scenario.sheet.nodes_per_side = nodes;
    f(&mut scenario);
    // The scenario's name is a folder name: the label's `/` (m/s) goes.
    scenario.name = name.replace('/', "-per-");
    StressCase {
        name: name.to_string(),
        scenario,
    }
}

/// The stress set: impact speeds from 100 to 2000 m/s, sheets from 21 × 21
/// to 209 × 209, an off-centre hit, 30° and 60° obliquity, a projectile ten
/// times heavier and ten times lighter. `nodes` is the sheet of every case
/// but the size sweep (paper: 105); `sizes` the size sweep.
pub fn stress_cases(nodes: usize, sizes: &[usize]) -> Vec<StressCase> {
    let mut cases = Vec::new();
    for speed in [100.0, 200.0, 400.0, 800.0, 1200.0, 2000.0] {
        cases.push(edge_600(&format!("speed {speed} m/s"), nodes, |s| {
            s.projectile_mut().speed = speed
        }));
    }
    for &n in sizes {
        cases.push(edge_600(&format!("sheet {n}x{n}"), n, |_| {}));
    }
    cases.push(edge_600("off-centre (15, 10) mm", nodes, |s| {
        s.projectile_mut().aim = DVec3::new(15e-3, 10e-3, 0.0)
    }));
    for angle in [30.0_f64, 60.0] {
        cases.push(edge_600(&format!("obliquity {angle}°"), nodes, |s| {
            let a = angle.to_radians();
            s.projectile_mut().direction = DVec3::new(a.sin(), 0.0, a.cos());
        }));
    }
    cases.push(edge_600("projectile 10x heavier", nodes, |s| {
        s.projectile_mut().mass *= 10.0
    }));
    cases.push(edge_600("projectile 10x lighter", nodes, |s| {
        s.projectile_mut().mass /= 10.0
    }));
    cases.push(edge_600("corners 2000 m/s", nodes, |s| {
        s.supports = vec![SupportCase::Corners.supports()];
        s.projectile_mut().speed = 2000.0;
    }));
    cases
}

/// Runs one scenario and judges it.
pub fn judge(case: &str, scenario: &Scenario) -> StressOutcome {
    let start = std::time::Instant::now();
    let result = Simulation::new(scenario).and_then(Simulation::run);
    let wall_time_s = start.elapsed().as_secs_f64();
    let integrator = scenario.integrator.name().to_string();
    let nodes_per_side = scenario.sheet.nodes_per_side;
    match result {
        Ok(run) => {
            let s = run.summary;
            let stable = s.energy_balance_error <= STABLE_LEDGER;
            StressOutcome {
                case: case.to_string(),
                integrator,
                nodes_per_side,
                stable,
                outcome: if stable {
                    s.outcome.map_or("running", |o| o.label()).to_string()
                } else {
                    format!(
                        "ledger error {:.2e} above the stable limit {STABLE_LEDGER:.0e}",
                        s.energy_balance_error
                    )
                },
                ledger_error: Some(s.energy_balance_error),
                final_velocity_m_s: Some(s.final_velocity_m_s),
                broken_links: Some(s.broken_links),
                steps: Some(s.steps),
                mean_dt_s: Some(s.end_time_s / s.steps.max(1) as f64),
                wall_time_s,
            }
        }
        Err(e) => StressOutcome {
            case: case.to_string(),
            integrator,
            nodes_per_side,
            stable: false,
            outcome: format!("error: {e}"),
            ledger_error: None,
            final_velocity_m_s: None,
            broken_links: None,
            steps: None,
            mean_dt_s: None,
            wall_time_s,
        },
    }
}

/// Runs every case with every integrator, on up to `threads` threads;
/// results in the order cases × integrators.
pub fn run_stress(
    cases: &[StressCase],
    integrators: &[IntegratorSettings],
    threads: usize,
) -> Vec<StressOutcome> {
    let jobs: Vec<(String, Scenario)> = cases
        .iter()
        .flat_map(|c| {
            integrators.iter().map(move |i| {
                let mut s = c.scenario.clone();
                s.integrator = i.clone();
                (c.name.clone(), s)
            })
        })
        .collect();
    let next = AtomicUsize::new(0);
    let results = Mutex::new(vec![None; jobs.len()]);
    std::thread::scope(|scope| {
        for _ in 0..threads.clamp(1, jobs.len().max(1)) {
            scope.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some((name, scenario)) = jobs.get(k) else {
                        break;
                    };
                    let outcome = judge(name, scenario);
                    results.lock().expect("a stress run panicked")[k] = Some(outcome);
                }
            });
        }
    });
    results
        .into_inner()
        .expect("a stress run panicked")
        .into_iter()
        .map(|r| r.expect("every job ran"))
        .collect()
}

/// One step size of the stability sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StabilityRow {
    /// The integrator.
    pub integrator: String,
    /// Step as a multiple of the critical step of the sheet at rest.
    pub safety: f64,
    /// The step, s.
    pub dt_s: f64,
    /// The judgement of the run.
    pub outcome: StressOutcome,
}

/// The paper case at 600 m/s (edges) with a fixed multiple `safety` of the
/// critical step, for `integrator` (an implicit one with adaptivity off and
/// up to 200 iterations a step).
pub fn stability_scenario(integrator: &IntegratorSettings, safety: f64) -> Scenario {
    let mut s = Scenario::paper(SupportCase::Edges, 600.0);
    s.time_step = TimeStep::Stable { safety };
    // Rows far apart, so that landing on them never shortens the step.
    s.record_interval = 5e-6;
    // The implicit scheme at a fixed step, allowed to iterate as long as its
    // fixed point still contracts: the limit measured is the scheme's, not
    // the iteration budget's.
    s.integrator = match integrator {
        IntegratorSettings::ImplicitMidpoint(m) => {
            IntegratorSettings::ImplicitMidpoint(ImplicitMidpointSettings {
                adaptive: false,
                max_iterations: 200,
                target_iterations: 200,
                ..m.clone()
            })
        }
        other => other.clone(),
    };
    s
}

/// Runs the stability sweep of `integrator` over `safeties`.
///
/// # Errors
/// what a case's set-up refuses (a run that goes unstable is a row of the sweep, not an error).
pub fn stability_sweep(
    integrator: &IntegratorSettings,
    safeties: &[f64],
    threads: usize,
) -> Result<Vec<StabilityRow>> {
    let critical = {
        let s = stability_scenario(integrator, 0.4);
        Simulation::new(&s)?.sheet().critical_time_step()
    };
    let cases: Vec<StressCase> = safeties
        .iter()
        .map(|&k| StressCase {
            name: format!("dt = {k} x critical"),
            scenario: stability_scenario(integrator, k),
        })
        .collect();
    let outcomes = run_stress(&cases, &[cases[0].scenario.integrator.clone()], threads);
    Ok(safeties
        .iter()
        .zip(outcomes)
        .map(|(&safety, outcome)| StabilityRow {
            integrator: integrator.name().to_string(),
            safety,
            dt_s: safety * critical,
            outcome,
        })
        .collect())
}
