//! The default step, chosen by accuracy: the six paper cases at a range of
//! safety factors (the step as a multiple of the critical step) against a
//! reference at a sixteenth of the old default, judged by what a user reads
//! off a run.
//!
//! Every run ends as a user's run does (perforation, tearing off, rebound,
//! or the time limit, checked every 0.5 µs), and its summary is compared
//! with the reference's. A safety passes a case when, against the
//! reference,
//!
//! ```text
//! |v_end − v_ref| ≤ 10⁻³·|v_ref|       final projectile velocity
//! |n_broken − n_ref| ≤ 2                broken links
//! |t_rupt − t_ref| ≤ Δt                 first rupture within one step (Δt: the step there)
//! |T_max − T_ref| ≤ 1 K                  highest temperature
//! ledger error ≤ 10⁻³
//! ```
//!
//! and the chosen default is the largest safety that passes every case.

use maille::error::{MailleError, Result};
use maille::integrators::TimeStep;
use maille::scenario::{Scenario, paper_cases};
use maille::simulation::{RunOutput, run_batch};
use serde::{Deserialize, Serialize};

/// The tolerances a safety must meet (defaults: the issue's, above).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StepTolerances {
    /// Final velocity, relative (default: `1e-3`).
    pub final_velocity: f64,
    /// Broken links, absolute (default: `2`).
    pub broken_links: u64,
    /// First rupture, in steps of the run (default: `1`).
    pub first_rupture_steps: f64,
    /// Highest temperature, K (default: `1`).
    pub max_temperature_k: f64,
    /// Largest energy-ledger error (default: `1e-3`).
    pub ledger: f64,
}

impl Default for StepTolerances {
    fn default() -> Self {
        Self {
            final_velocity: 1e-3,
            broken_links: 2,
            first_rupture_steps: 1.0,
            max_temperature_k: 1.0,
            ledger: 1e-3,
        }
    }
}

/// What the study runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StepChoiceSettings {
    /// The safety factors tried (default: 0.1 to 0.9 by 0.1).
    pub safeties: Vec<f64>,
    /// The safety the reference refines (default: `0.4`, the default step
    /// before this study).
    pub base_safety: f64,
    /// The reference runs at `base_safety / reference_refinement` (default:
    /// `16`).
    pub reference_refinement: f64,
    /// What a safety must meet.
    pub tolerances: StepTolerances,
}

impl Default for StepChoiceSettings {
    fn default() -> Self {
        Self {
            safeties: vec![0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9],
            base_safety: 0.4,
            reference_refinement: 16.0,
            tolerances: StepTolerances::default(),
        }
    }
}

/// One case at one safety, and its errors against the reference.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepChoiceRow {
    /// The case (`edges-600`).
    pub case: String,
    /// The step as a multiple of the critical step.
    pub safety: f64,
    /// Steps taken.
    pub steps: u64,
    /// Wall time of the run, s (the cases share the machine's cores).
    pub wall_s: f64,
    /// Final projectile velocity, m/s.
    pub final_velocity_m_s: f64,
    /// Its error relative to the reference's.
    pub final_velocity_error: f64,
    /// First rupture, s (null if none).
    pub first_rupture_s: Option<f64>,
    /// Its error, in steps of this run at the rupture (null if either run
    /// has none).
    pub first_rupture_error_steps: Option<f64>,
    /// Broken links.
    pub broken_links: usize,
    /// Broken links minus the reference's.
    pub broken_links_error: i64,
    /// Highest temperature, K.
    pub max_temperature_k: f64,
    /// Its error, K.
    pub max_temperature_error_k: f64,
    /// Largest energy-ledger error over the run.
    pub ledger_error: f64,
    /// Whether every tolerance is met.
    pub pass: bool,
    /// The quantities outside their tolerance (`final_velocity`,
    /// `first_rupture`, `broken_links`, `max_temperature`, `ledger`).
    pub outside: Vec<String>,
}

/// The study's result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepChoiceReport {
    /// The settings it ran with.
    pub settings: StepChoiceSettings,
    /// The reference runs, as rows (their errors are zero).
    pub references: Vec<StepChoiceRow>,
    /// Every case at every safety, in order of safety then case.
    pub rows: Vec<StepChoiceRow>,
    /// The largest safety that passes every case, if any.
    pub chosen: Option<f64>,
}

/// The case `s` at `safety`.
fn at_safety(s: &Scenario, safety: f64) -> Scenario {
    let mut s = s.clone();
    s.time_step = TimeStep::Stable { safety };
    s.threads = 1;
    s
}

/// The step the run took at time `t` (s): the step ending at the first
/// record at or after it.
fn step_at(run: &RunOutput, t: f64) -> f64 {
    run.steps
        .iter()
        .find(|r| r.time >= t * (1.0 - 1e-12))
        .map_or(f64::NAN, |r| r.dt)
}

fn row(
    case: &str,
    safety: f64,
    run: &RunOutput,
    reference: Option<&RunOutput>,
    tol: &StepTolerances,
) -> StepChoiceRow {
    let s = &run.summary;
    let (v, t_r, broken, hot) = (
        s.final_velocity_m_s,
        s.first_rupture_time_s,
        s.broken_links,
        s.max_temperature_k,
    );
    let (dv, dr, db, dt_k) = match reference.map(|r| &r.summary) {
        Some(r) => (
            ((v - r.final_velocity_m_s) / r.final_velocity_m_s).abs(),
            match (t_r, r.first_rupture_time_s) {
                (Some(a), Some(b)) => Some((a - b).abs() / step_at(run, a)),
                (None, None) => Some(0.0),
                _ => None,
            },
            broken as i64 - r.broken_links as i64,
            (hot - r.max_temperature_k).abs(),
        ),
        None => (0.0, Some(0.0), 0, 0.0),
    };
    let outside: Vec<String> = [
        ("final_velocity", dv <= tol.final_velocity),
        (
            "first_rupture",
            dr.is_some_and(|d| d <= tol.first_rupture_steps),
        ),
        ("broken_links", db.unsigned_abs() <= tol.broken_links),
        ("max_temperature", dt_k <= tol.max_temperature_k),
        ("ledger", s.energy_balance_error <= tol.ledger),
    ]
    .iter()
    .filter(|(_, ok)| !ok)
    .map(|(name, _)| name.to_string())
    .collect();
    let pass = outside.is_empty();
    StepChoiceRow {
        case: case.to_string(),
        safety,
        steps: s.steps,
        wall_s: s.wall_time_s,
        final_velocity_m_s: v,
        final_velocity_error: dv,
        first_rupture_s: t_r,
        first_rupture_error_steps: dr,
        broken_links: broken,
        broken_links_error: db,
        max_temperature_k: hot,
        max_temperature_error_k: dt_k,
        ledger_error: s.energy_balance_error,
        pass,
        outside,
    }
}

fn runs(scenarios: &[Scenario], threads: usize) -> Result<Vec<RunOutput>> {
    run_batch(scenarios, threads).into_iter().collect()
}

/// Runs the study on `threads` cores (one case a core); `progress` hears
/// what is being run.
///
/// # Errors
/// The first run that fails ([`MailleError::Unstable`] at a step past the
/// stable limit is a result, not an error: such a safety fails; other
/// errors are returned).
pub fn run_step_choice(
    settings: &StepChoiceSettings,
    threads: usize,
    mut progress: impl FnMut(&str),
) -> Result<StepChoiceReport> {
    let cases = paper_cases();
    let reference_safety = settings.base_safety / settings.reference_refinement;
    progress(&format!(
        "references: the six cases at {reference_safety} of the critical step"
    ));
    let refs: Vec<Scenario> = cases
        .iter()
        .map(|s| at_safety(s, reference_safety))
        .collect();
    let references = runs(&refs, threads)?;
    let tol = &settings.tolerances;
    let mut report = StepChoiceReport {
        settings: settings.clone(),
        references: cases
            .iter()
            .zip(&references)
            .map(|(s, r)| row(&s.name, reference_safety, r, None, tol))
            .collect(),
        rows: Vec::new(),
        chosen: None,
    };
    for &safety in &settings.safeties {
        progress(&format!("the six cases at {safety} of the critical step"));
        let sweep: Vec<Scenario> = cases.iter().map(|s| at_safety(s, safety)).collect();
        let mut all = true;
        for ((s, result), reference) in cases
            .iter()
            .zip(run_batch(&sweep, threads))
            .zip(&references)
        {
            let r = match result {
                Ok(run) => row(&s.name, safety, &run, Some(reference), tol),
                Err(MailleError::Unstable { .. }) => StepChoiceRow {
                    case: s.name.clone(),
                    safety,
                    steps: 0,
                    wall_s: 0.0,
                    final_velocity_m_s: f64::NAN,
                    final_velocity_error: f64::INFINITY,
                    first_rupture_s: None,
                    first_rupture_error_steps: None,
                    broken_links: 0,
                    broken_links_error: 0,
                    max_temperature_k: f64::NAN,
                    max_temperature_error_k: f64::INFINITY,
                    ledger_error: f64::INFINITY,
                    pass: false,
                    outside: vec!["unstable".to_string()],
                },
                Err(e) => return Err(e),
            };
            all &= r.pass;
            report.rows.push(r);
        }
        if all {
            report.chosen = Some(report.chosen.map_or(safety, |c: f64| c.max(safety)));
        }
    }
    Ok(report)
}

impl StepChoiceReport {
    /// The rows as CSV: a header, then one line per run (references first).
    ///
    /// # Errors
    /// Writing fails.
    pub fn write_csv(&self, out: impl std::io::Write) -> std::io::Result<()> {
        let mut w = csv::Writer::from_writer(out);
        w.write_record([
            "case",
            "safety",
            "steps",
            "wall_s",
            "final_velocity_m_s",
            "final_velocity_error",
            "first_rupture_s",
            "first_rupture_error_steps",
            "broken_links",
            "broken_links_error",
            "max_temperature_k",
            "max_temperature_error_k",
            "ledger_error",
            "pass",
        ])?;
        let opt = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:e}"));
        for r in self.references.iter().chain(&self.rows) {
            w.write_record([
                r.case.to_string(),
                r.safety.to_string(),
                r.steps.to_string(),
                format!("{:e}", r.wall_s),
                format!("{:e}", r.final_velocity_m_s),
                format!("{:e}", r.final_velocity_error),
                opt(r.first_rupture_s),
                opt(r.first_rupture_error_steps),
                r.broken_links.to_string(),
                r.broken_links_error.to_string(),
                format!("{:e}", r.max_temperature_k),
                format!("{:e}", r.max_temperature_error_k),
                format!("{:e}", r.ledger_error),
                r.pass.to_string(),
            ])?;
        }
        w.flush()
    }
}
