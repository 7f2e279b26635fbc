//! Run time against error: the work–precision study of every integrator.

use super::smooth::SmoothImpulse;
use maille::error::{MailleError, Result};
use maille::integrators::{ImplicitMidpointSettings, IntegratorSettings, TimeStep};
use maille::scenario::{Scenario, SupportCase};
use maille::simulation::Simulation;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// The two problems of the study.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Problem {
    /// [`SmoothImpulse`]: elastic, no contact, no rupture; the probe is the
    /// centre node's transverse velocity.
    Smooth,
    /// The paper's edge-supported case at 500 m/s, to a fixed end time, with
    /// rupture; the probe is the projectile's velocity.
    PaperEdges500,
}

impl Problem {
    /// Its name in tables and files.
    pub fn label(self) -> &'static str {
        match self {
            Problem::Smooth => "smooth",
            Problem::PaperEdges500 => "paper-edges-500",
        }
    }
}

/// Which integrator family a run belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Family {
    /// Central differences at a fixed fraction of the critical step.
    CentralDifference,
    /// The implicit midpoint rule at a fixed fraction of the critical step,
    /// iterated to a tight tolerance.
    ImplicitFixed,
    /// The implicit midpoint rule with Zohdi's adaptive step, swept over its
    /// tolerance.
    ImplicitAdaptive,
}

impl Family {
    /// Its name in tables and files.
    pub fn label(self) -> &'static str {
        match self {
            Family::CentralDifference => "central-difference",
            Family::ImplicitFixed => "implicit-midpoint (fixed step)",
            Family::ImplicitAdaptive => "implicit-midpoint (adaptive)",
        }
    }
}

/// What the study runs. Defaults are the figures in README.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AccuracySettings {
    /// The smooth problem.
    pub smooth: SmoothImpulse,
    /// Run the paper problem too (default: `true`).
    pub paper: bool,
    /// End time of the paper problem, s (default: `35e-6`: every run has
    /// perforated by then).
    pub paper_t_end: f64,
    /// Steps of the fixed-step sweeps, as fractions of the critical step
    /// (default: `0.8, 0.4, 0.2, 0.1`).
    pub safeties: Vec<f64>,
    /// Tolerances of the adaptive sweep (default: `1e-5, 1e-7, 1e-9`).
    pub tolerances: Vec<f64>,
    /// The reference is central differences at the default step (0.4)
    /// divided by this (default: `16`).
    pub reference_refinement: f64,
    /// Tolerance of the fixed-step implicit runs (default: `1e-10`, near the
    /// round-off floor of the residual: the net force on a pre-tensioned node
    /// is a small difference of large link forces).
    pub fixed_tolerance: f64,
}

impl Default for AccuracySettings {
    fn default() -> Self {
        Self {
            smooth: SmoothImpulse::default(),
            paper: true,
            paper_t_end: 35e-6,
            safeties: vec![0.8, 0.4, 0.2, 0.1],
            tolerances: vec![1e-5, 1e-7, 1e-9],
            reference_refinement: 16.0,
            fixed_tolerance: 1e-10,
        }
    }
}

/// The history of one run, sampled at the record times.
#[derive(Clone, Debug, Default, PartialEq)]
struct Trace {
    probe: Vec<f64>,
    first_rupture: Option<f64>,
    max_temperature: f64,
    broken_links: usize,
    ledger_error: f64,
    wall_time: f64,
    force_evaluations: u64,
    steps: u64,
    mean_dt: f64,
}

/// One run of the study and its errors against the reference.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WorkPrecisionRow {
    /// The problem.
    pub problem: Problem,
    /// The integrator family.
    pub integrator: Family,
    /// Step as a fraction of the critical step (the initial one for the
    /// adaptive runs).
    pub safety: f64,
    /// Mean step taken, s.
    pub mean_dt_s: f64,
    /// Iteration tolerance (implicit runs).
    pub tolerance: Option<f64>,
    /// Wall time, s.
    pub wall_time_s: f64,
    /// Link-force evaluations.
    pub force_evaluations: u64,
    /// Steps taken.
    pub steps: u64,
    /// Relative L2 error of the probe's velocity history.
    pub velocity_l2_error: f64,
    /// Error of the probe's velocity at the end, relative to its largest
    /// reference value.
    pub velocity_end_error: f64,
    /// Error of the time of the first rupture, s (none for the smooth problem).
    pub first_rupture_error_s: Option<f64>,
    /// Error of the highest temperature, K (none for the smooth problem).
    pub max_temperature_error_k: Option<f64>,
    /// Difference of the final broken-link count.
    pub broken_links_error: Option<i64>,
    /// Largest relative energy-ledger error over the run.
    pub ledger_drift: f64,
}

/// The observed order of convergence of a fixed-step family.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OrderEstimate {
    /// The problem.
    pub problem: Problem,
    /// The family.
    pub integrator: Family,
    /// Least-squares slope of log(velocity L2 error) against log(step).
    pub order: f64,
    /// Runs in the fit.
    pub runs: usize,
}

/// How well the reference is converged: the same integrator at half the
/// reference's refinement against the reference.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReferenceCheck {
    /// The problem.
    pub problem: Problem,
    /// The reference's step as a fraction of the critical step.
    pub reference_safety: f64,
    /// Relative L2 difference of the probe between the run at twice the
    /// reference's step and the reference.
    pub difference_to_half_refined: f64,
    /// The reference's own error estimated from it with the observed order
    /// (`difference / (2^p − 1)`).
    pub estimated_reference_error: f64,
    /// The smallest error any run of the study showed.
    pub smallest_error_in_study: f64,
}

/// The cheapest run of each family that reaches an accuracy level.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FastestAt {
    /// The problem.
    pub problem: Problem,
    /// The accuracy level: relative L2 error of the velocity history.
    pub level: f64,
    /// Wall time of each family's cheapest run at or below the level, s
    /// (`None`: no run of the family got there).
    pub wall_time_s: Vec<(Family, Option<f64>)>,
    /// The fastest family, if any got there.
    pub fastest: Option<Family>,
}

/// Everything the study found.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AccuracyReport {
    /// One row per run.
    pub rows: Vec<WorkPrecisionRow>,
    /// Observed orders.
    pub orders: Vec<OrderEstimate>,
    /// Reference convergence checks.
    pub references: Vec<ReferenceCheck>,
    /// Fastest family by accuracy level.
    pub fastest: Vec<FastestAt>,
}

/// The accuracy levels of [`FastestAt`].
pub const LEVELS: [f64; 5] = [1e-2, 1e-3, 1e-4, 1e-5, 1e-6];

fn implicit(adaptive: bool, tolerance: f64) -> IntegratorSettings {
    IntegratorSettings::ImplicitMidpoint(ImplicitMidpointSettings {
        adaptive,
        tolerance,
        // Fixed steps up to 0.8 of critical contract slowly: let them iterate.
        max_iterations: if adaptive { 12 } else { 200 },
        target_iterations: if adaptive { 8 } else { 200 },
        ..ImplicitMidpointSettings::default()
    })
}

fn trace(
    problem: Problem,
    settings: &AccuracySettings,
    integrator: &IntegratorSettings,
    safety: f64,
) -> Result<Trace> {
    let time_step = TimeStep::Stable { safety };
    match problem {
        Problem::Smooth => trace_smooth(&settings.smooth, integrator, time_step),
        Problem::PaperEdges500 => {
            let mut scenario = Scenario::paper(SupportCase::Edges, 500.0);
            scenario.end.t_end = settings.paper_t_end;
            scenario.end.stop_on_perforation = false;
            scenario.end.stop_on_rebound = false;
            scenario.integrator = integrator.clone();
            scenario.time_step = time_step;
            let interval = scenario.record_interval;
            let run = Simulation::new(&scenario)?.run()?;
            let probe = run
                .history
                .rows
                .iter()
                .filter(|r| {
                    let k = (r.time / interval).round();
                    (r.time - k * interval).abs() < 1e-6 * interval
                })
                .map(|r| r.projectile_velocity.z)
                .collect();
            let s = &run.summary;
            Ok(Trace {
                probe,
                first_rupture: s.first_rupture_time_s,
                max_temperature: s.max_temperature_k,
                broken_links: s.broken_links,
                ledger_error: s.energy_balance_error,
                wall_time: s.wall_time_s,
                force_evaluations: s.force_evaluations,
                steps: s.steps,
                mean_dt: s.end_time_s / s.steps as f64,
            })
        }
    }
}

fn trace_smooth(
    problem: &SmoothImpulse,
    integrator: &IntegratorSettings,
    time_step: TimeStep,
) -> Result<Trace> {
    let mut sheet = problem.sheet()?;
    let probe_node = problem.probe();
    let mut stepper = integrator.build(time_step);
    let initial = sheet.ledger(0.0, 0.0).total();
    let interval = problem.record_interval;
    let mut trace = Trace {
        probe: vec![sheet.network().nodes().velocity(probe_node).z],
        ..Trace::default()
    };
    let start = Instant::now();
    let mut next = interval;
    while sheet.time() < problem.t_end * (1.0 - 1e-12) {
        let to_go = next.min(problem.t_end) - sheet.time();
        let dt = to_go / (to_go / stepper.preferred_step(&sheet)).ceil().max(1.0);
        let report = stepper.step(&mut sheet, &mut [], dt)?;
        trace.force_evaluations += report.force_evaluations as u64;
        trace.steps += 1;
        let error = sheet.ledger(0.0, initial).balance_error().abs();
        trace.ledger_error = trace.ledger_error.max(error);
        if sheet.time() >= next - 1e-9 * interval {
            trace
                .probe
                .push(sheet.network().nodes().velocity(probe_node).z);
            next += interval;
        }
    }
    trace.wall_time = start.elapsed().as_secs_f64();
    trace.mean_dt = sheet.time() / trace.steps as f64;
    trace.max_temperature = sheet.totals().max_temperature;
    Ok(trace)
}

/// Relative L2 difference of two probe histories over their common samples.
fn l2(a: &[f64], reference: &[f64]) -> f64 {
    let n = a.len().min(reference.len());
    let num: f64 = (0..n).map(|i| (a[i] - reference[i]).powi(2)).sum();
    let den: f64 = reference[..n].iter().map(|r| r * r).sum();
    (num / den).sqrt()
}

fn errors(
    problem: Problem,
    family: Family,
    safety: f64,
    tolerance: Option<f64>,
    t: &Trace,
    r: &Trace,
) -> WorkPrecisionRow {
    let n = t.probe.len().min(r.probe.len());
    let scale = r.probe.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let paper = problem == Problem::PaperEdges500;
    WorkPrecisionRow {
        problem,
        integrator: family,
        safety,
        mean_dt_s: t.mean_dt,
        tolerance,
        wall_time_s: t.wall_time,
        force_evaluations: t.force_evaluations,
        steps: t.steps,
        velocity_l2_error: l2(&t.probe, &r.probe),
        velocity_end_error: (t.probe[n - 1] - r.probe[n - 1]).abs() / scale,
        first_rupture_error_s: if paper {
            match (t.first_rupture, r.first_rupture) {
                (Some(a), Some(b)) => Some((a - b).abs()),
                _ => Some(f64::INFINITY),
            }
        } else {
            None
        },
        max_temperature_error_k: paper.then(|| (t.max_temperature - r.max_temperature).abs()),
        broken_links_error: paper.then(|| t.broken_links as i64 - r.broken_links as i64),
        ledger_drift: t.ledger_error,
    }
}

/// Least-squares slope of `log y` against `log x`.
fn slope(points: &[(f64, f64)]) -> f64 {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| p.1 > 0.0)
        .map(|p| (p.0.ln(), p.1.ln()))
        .collect();
    let n = pts.len() as f64;
    let (sx, sy): (f64, f64) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    let (sxx, sxy): (f64, f64) = pts
        .iter()
        .fold((0.0, 0.0), |a, p| (a.0 + p.0 * p.0, a.1 + p.0 * p.1));
    (n * sxy - sx * sy) / (n * sxx - sx * sx)
}

/// Runs the study. `progress` hears a line before each run (the library
/// never prints).
///
/// # Errors
/// what a run of the study refuses or fails with.
pub fn run_accuracy(
    settings: &AccuracySettings,
    progress: &mut dyn FnMut(&str),
) -> Result<AccuracyReport> {
    if settings.safeties.is_empty() || settings.tolerances.is_empty() {
        return Err(MailleError::InvalidParameter {
            name: "accuracy sweep".into(),
            value: "empty".into(),
            allowed: "at least one step and one tolerance",
        });
    }
    let mut report = AccuracyReport {
        rows: Vec::new(),
        orders: Vec::new(),
        references: Vec::new(),
        fastest: Vec::new(),
    };
    let problems: &[Problem] = if settings.paper {
        &[Problem::Smooth, Problem::PaperEdges500]
    } else {
        &[Problem::Smooth]
    };
    let cd = IntegratorSettings::CentralDifference {};
    for &problem in problems {
        let reference_safety = 0.4 / settings.reference_refinement;
        progress(&format!(
            "{}: reference, central differences at {reference_safety} of the critical step",
            problem.label()
        ));
        let reference = trace(problem, settings, &cd, reference_safety)?;
        progress(&format!(
            "{}: reference check at {}",
            problem.label(),
            2.0 * reference_safety
        ));
        let half = trace(problem, settings, &cd, 2.0 * reference_safety)?;
        let start = report.rows.len();
        run_families(problem, settings, &reference, &mut report.rows, progress)?;
        let rows = &report.rows[start..];
        let order_cd = orders_of(problem, rows, &mut report.orders);
        let difference = l2(&half.probe, &reference.probe);
        report.references.push(ReferenceCheck {
            problem,
            reference_safety,
            difference_to_half_refined: difference,
            estimated_reference_error: difference / (2f64.powf(order_cd.max(0.5)) - 1.0),
            smallest_error_in_study: rows
                .iter()
                .map(|r| r.velocity_l2_error)
                .fold(f64::INFINITY, f64::min),
        });
        fastest_at_levels(problem, rows, &mut report.fastest);
    }
    Ok(report)
}

/// The problem's runs of every family against `reference`: central
/// differences and the fixed-step implicit midpoint at each step safety,
/// the adaptive implicit midpoint at each tolerance.
fn run_families(
    problem: Problem,
    settings: &AccuracySettings,
    reference: &Trace,
    rows: &mut Vec<WorkPrecisionRow>,
    progress: &mut dyn FnMut(&str),
) -> Result<()> {
    let cd = IntegratorSettings::CentralDifference {};
    for &safety in &settings.safeties {
        progress(&format!(
            "{}: central differences at {safety}",
            problem.label()
        ));
        let t = trace(problem, settings, &cd, safety)?;
        rows.push(errors(
            problem,
            Family::CentralDifference,
            safety,
            None,
            &t,
            reference,
        ));
    }
    for &safety in &settings.safeties {
        progress(&format!(
            "{}: implicit midpoint, fixed step {safety}",
            problem.label()
        ));
        let t = trace(
            problem,
            settings,
            &implicit(false, settings.fixed_tolerance),
            safety,
        )?;
        let row = errors(
            problem,
            Family::ImplicitFixed,
            safety,
            Some(settings.fixed_tolerance),
            &t,
            reference,
        );
        rows.push(row);
    }
    for &tolerance in &settings.tolerances {
        progress(&format!(
            "{}: implicit midpoint, adaptive, tolerance {tolerance:e}",
            problem.label()
        ));
        let t = trace(problem, settings, &implicit(true, tolerance), 0.4)?;
        rows.push(errors(
            problem,
            Family::ImplicitAdaptive,
            0.4,
            Some(tolerance),
            &t,
            reference,
        ));
    }
    Ok(())
}

/// The observed orders of the fixed-step families from `rows` (one
/// problem's); returns central differences' order.
fn orders_of(problem: Problem, rows: &[WorkPrecisionRow], orders: &mut Vec<OrderEstimate>) -> f64 {
    let mut order_cd = 2.0;
    for family in [Family::CentralDifference, Family::ImplicitFixed] {
        let pts: Vec<(f64, f64)> = rows
            .iter()
            .filter(|r| r.integrator == family)
            .map(|r| (r.mean_dt_s, r.velocity_l2_error))
            .collect();
        let order = slope(&pts);
        if family == Family::CentralDifference {
            order_cd = order;
        }
        orders.push(OrderEstimate {
            problem,
            integrator: family,
            order,
            runs: pts.len(),
        });
    }
    order_cd
}

/// At each error level, each family's fastest run within it and the
/// fastest family.
fn fastest_at_levels(problem: Problem, rows: &[WorkPrecisionRow], out: &mut Vec<FastestAt>) {
    for level in LEVELS {
        let mut times = Vec::new();
        for family in [
            Family::CentralDifference,
            Family::ImplicitFixed,
            Family::ImplicitAdaptive,
        ] {
            let best = rows
                .iter()
                .filter(|r| r.integrator == family && r.velocity_l2_error <= level)
                .map(|r| r.wall_time_s)
                .fold(None, |m: Option<f64>, t| Some(m.map_or(t, |m| m.min(t))));
            times.push((family, best));
        }
        let fastest = times
            .iter()
            .filter_map(|(f, t)| t.map(|t| (*f, t)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(f, _)| f);
        out.push(FastestAt {
            problem,
            level,
            wall_time_s: times,
            fastest,
        });
    }
}

impl AccuracyReport {
    /// `work_precision.csv`: one row per run, header with units.
    ///
    /// # Errors
    /// the writer's I/O error.
    pub fn write_csv(&self, out: impl std::io::Write) -> std::io::Result<()> {
        let mut w = csv::Writer::from_writer(out);
        w.write_record([
            "problem",
            "integrator",
            "safety",
            "mean_dt_s",
            "tolerance",
            "wall_time_s",
            "force_evaluations",
            "steps",
            "velocity_l2_error",
            "velocity_end_error",
            "first_rupture_error_s",
            "max_temperature_error_k",
            "broken_links_error",
            "ledger_drift",
        ])?;
        let opt = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:e}"));
        for r in &self.rows {
            w.write_record([
                r.problem.label().to_string(),
                r.integrator.label().to_string(),
                r.safety.to_string(),
                format!("{:e}", r.mean_dt_s),
                opt(r.tolerance),
                format!("{:e}", r.wall_time_s),
                r.force_evaluations.to_string(),
                r.steps.to_string(),
                format!("{:e}", r.velocity_l2_error),
                format!("{:e}", r.velocity_end_error),
                opt(r.first_rupture_error_s),
                opt(r.max_temperature_error_k),
                r.broken_links_error
                    .map_or(String::new(), |v| v.to_string()),
                format!("{:e}", r.ledger_drift),
            ])?;
        }
        w.flush()
    }
}
