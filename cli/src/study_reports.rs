//! `maille accuracy` and `maille stress`: run the library's studies, print
//! their tables, write their files.

use anyhow::{Context, Result};
use maille::integrators::IntegratorSettings;
use maille_cli::studies::accuracy::{AccuracySettings, Family, LEVELS, run_accuracy};
use maille_cli::studies::stress::{
    STABLE_LEDGER, StabilityRow, StressOutcome, run_stress, stability_sweep, stress_cases,
};
use std::io::Write;
use std::path::Path;

fn create(path: &Path) -> Result<std::io::BufWriter<std::fs::File>> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let file =
        std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
    Ok(std::io::BufWriter::new(file))
}

pub fn step_choice(out: &Path) -> Result<()> {
    use maille_cli::studies::step_choice::{StepChoiceSettings, run_step_choice};
    let settings = StepChoiceSettings::default();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let report = run_step_choice(&settings, threads, |line| eprintln!("  {line}"))?;
    let csv = out.join("step_choice.csv");
    let mut w = create(&csv)?;
    report
        .write_csv(&mut w)
        .and_then(|_| w.flush())
        .with_context(|| format!("writing {}", csv.display()))?;
    maille::output::write_json(&out.join("step_choice.json"), &report)?;
    println!(
        "{:<12} {:>6} {:>6} {:>8} {:>10} {:>9} {:>10} {:>7} {:>8} {:>7} {:>9}  within",
        "case",
        "safety",
        "steps",
        "wall s",
        "v_end m/s",
        "v err",
        "t_rupt err",
        "broken",
        "T_max K",
        "T err",
        "ledger",
    );
    let opt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.2}"));
    for r in report.references.iter().chain(&report.rows) {
        println!(
            "{:<12} {:>6.3} {:>6} {:>8.3} {:>10.3} {:>9.1e} {:>10} {:>4} {:>+2} {:>8.1} {:>7.2} {:>9.2e}  {}",
            r.case,
            r.safety,
            r.steps,
            r.wall_s,
            r.final_velocity_m_s,
            r.final_velocity_error,
            opt(r.first_rupture_error_steps),
            r.broken_links,
            r.broken_links_error,
            r.max_temperature_k,
            r.max_temperature_error_k,
            r.ledger_error,
            if r.safety == report.settings.base_safety / report.settings.reference_refinement {
                "reference".to_string()
            } else if r.pass {
                "yes".to_string()
            } else {
                format!("no: {}", r.outside.join(", "))
            }
        );
    }
    match report.chosen {
        Some(s) => println!(
            "
largest safety within every tolerance on all six cases: {s}"
        ),
        None => println!(
            "
no safety tried is within every tolerance on all six cases"
        ),
    }
    println!("wrote {}", out.display());
    Ok(())
}

pub fn accuracy(out: &Path, smooth_only: bool) -> Result<()> {
    let settings = AccuracySettings {
        paper: !smooth_only,
        ..AccuracySettings::default()
    };
    let report = run_accuracy(&settings, &mut |line| eprintln!("  {line}"))?;
    let csv = out.join("work_precision.csv");
    let mut w = create(&csv)?;
    report
        .write_csv(&mut w)
        .and_then(|_| w.flush())
        .with_context(|| format!("writing {}", csv.display()))?;
    let json = serde_json::json!({
        "orders": report.orders,
        "references": report.references,
        "fastest": report.fastest,
    });
    maille::output::write_json(&out.join("orders.json"), &json)?;
    let png = out.join("work_precision.png");
    maille_cli::studies::work_precision::work_precision_png(&report, &png)?;

    println!(
        "{:<16} {:<31} {:>6} {:>10} {:>7} {:>9} {:>8} {:>9} {:>9} {:>9} {:>8} {:>6} {:>9}",
        "problem",
        "integrator",
        "step",
        "tolerance",
        "wall s",
        "force ev",
        "steps",
        "v L2 err",
        "v end err",
        "t_rupt s",
        "T_max K",
        "broken",
        "ledger"
    );
    for r in &report.rows {
        println!(
            "{:<16} {:<31} {:>6} {:>10} {:>7.3} {:>9} {:>8} {:>9.2e} {:>9.2e} {:>9} {:>8} {:>6} {:>9.2e}",
            r.problem.label(),
            r.integrator.label(),
            r.safety,
            r.tolerance.map_or("-".into(), |t| format!("{t:.0e}")),
            r.wall_time_s,
            r.force_evaluations,
            r.steps,
            r.velocity_l2_error,
            r.velocity_end_error,
            r.first_rupture_error_s
                .map_or("-".into(), |t| format!("{t:.1e}")),
            r.max_temperature_error_k
                .map_or("-".into(), |t| format!("{t:.2}")),
            r.broken_links_error.map_or("-".into(), |b| b.to_string()),
            r.ledger_drift
        );
    }
    println!("\nobserved order (slope of the velocity error against the step):");
    for o in &report.orders {
        println!(
            "  {:<16} {:<31} {:>5.2}  ({} runs)",
            o.problem.label(),
            o.integrator.label(),
            o.order,
            o.runs
        );
    }
    println!("\nreference (central differences at 1/16 of the default step):");
    for r in &report.references {
        println!(
            "  {:<16} vs twice its step: {:.2e}; its own error ≈ {:.1e}; smallest error in the study {:.1e}",
            r.problem.label(),
            r.difference_to_half_refined,
            r.estimated_reference_error,
            r.smallest_error_in_study
        );
    }
    println!("\nfastest to each accuracy (relative L2 error of the velocity history):");
    for f in &report.fastest {
        let times: Vec<String> = f
            .wall_time_s
            .iter()
            .map(|(family, t)| {
                format!(
                    "{} {}",
                    short(*family),
                    t.map_or("-".into(), |t| format!("{t:.3} s"))
                )
            })
            .collect();
        println!(
            "  {:<16} {:>5.0e}: {:<22} ({})",
            f.problem.label(),
            f.level,
            f.fastest.map_or("none reached it", |f| f.label()),
            times.join(", ")
        );
    }
    let _ = LEVELS;
    println!(
        "\nwrote {}, {}, {}",
        csv.display(),
        out.join("orders.json").display(),
        png.display()
    );
    Ok(())
}

fn short(f: Family) -> &'static str {
    match f {
        Family::CentralDifference => "CD",
        Family::ImplicitFixed => "IM fixed",
        Family::ImplicitAdaptive => "IM adaptive",
    }
}

fn write_outcomes(path: &Path, rows: &[(Option<f64>, &StressOutcome)]) -> Result<()> {
    let w = create(path)?;
    (|| -> std::io::Result<()> {
        let mut w = csv::Writer::from_writer(w);
        w.write_record([
            "case",
            "integrator",
            "nodes_per_side",
            "dt_safety",
            "stable",
            "outcome",
            "ledger_error",
            "final_velocity_m_s",
            "broken_links",
            "steps",
            "wall_time_s",
        ])?;
        for (safety, o) in rows {
            let opt = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:e}"));
            w.write_record([
                o.case.to_string(),
                o.integrator.to_string(),
                o.nodes_per_side.to_string(),
                safety.map_or(String::new(), |s| s.to_string()),
                o.stable.to_string(),
                o.outcome.to_string(),
                opt(o.ledger_error),
                opt(o.final_velocity_m_s),
                o.broken_links.map_or(String::new(), |b| b.to_string()),
                o.steps.map_or(String::new(), |s| s.to_string()),
                format!("{:e}", o.wall_time_s),
            ])?;
        }
        w.flush()
    })()
    .with_context(|| format!("writing {}", path.display()))
}

fn print_outcome(label: &str, o: &StressOutcome) {
    println!(
        "  {:<28} {:<19} {:>4} {:>7} {:>9} {:>8} {:>6} {:>7.2}  {}",
        label,
        o.integrator,
        o.nodes_per_side,
        if o.stable { "stable" } else { "-" },
        o.ledger_error.map_or("-".into(), |e| format!("{e:.2e}")),
        o.final_velocity_m_s
            .map_or("-".into(), |v| format!("{v:.1}")),
        o.steps.map_or("-".into(), |s| s.to_string()),
        o.wall_time_s,
        o.outcome
    );
}

pub fn stress(out: &Path, threads: usize, nodes: usize, explicit_only: bool) -> Result<()> {
    let mut integrators = vec![IntegratorSettings::CentralDifference {}];
    if !explicit_only {
        integrators.push(IntegratorSettings::implicit_midpoint());
    }

    // 1. Stability: the largest stable fixed step, and 2× and 10× it.
    println!(
        "stability on the paper case, edges, 600 m/s (stable: no error, ledger within {STABLE_LEDGER:.0e}):"
    );
    let mut stability: Vec<StabilityRow> = Vec::new();
    for integrator in &integrators {
        let sweep = [0.4, 0.6, 0.8, 0.9, 1.0, 1.1, 1.25, 1.5];
        eprintln!("  sweeping the step of {}", integrator.name());
        let rows = stability_sweep(integrator, &sweep, threads)?;
        let largest = rows
            .iter()
            .filter(|r| r.outcome.stable)
            .map(|r| r.safety)
            .fold(0.0, f64::max);
        eprintln!(
            "  {}: 2x and 10x the largest stable step",
            integrator.name()
        );
        let beyond = stability_sweep(integrator, &[2.0 * largest, 10.0 * largest], threads)?;
        for r in rows.iter().chain(&beyond) {
            print_outcome(
                &format!("dt = {:.2} x critical ({:.2e} s)", r.safety, r.dt_s),
                &r.outcome,
            );
        }
        let chosen = match integrator {
            IntegratorSettings::CentralDifference {} => "0.4 x critical".to_string(),
            IntegratorSettings::ImplicitMidpoint(_) => {
                let mut s =
                    maille::scenario::Scenario::paper(maille::scenario::SupportCase::Edges, 600.0);
                s.integrator = integrator.clone();
                let o = maille_cli::studies::stress::judge("adaptive", &s);
                let critical = rows[0].dt_s / rows[0].safety;
                o.mean_dt_s
                    .map_or("- (the adaptive run failed)".into(), |dt| {
                        format!("{:.2} x critical on average (adaptive)", dt / critical)
                    })
            }
            IntegratorSettings::BackwardEuler(b) => format!("its max_step, {:e} s", b.max_step),
        };
        println!(
            "  => {}: largest stable step {largest} x critical; the program chooses {chosen} by itself\n",
            integrator.name()
        );
        stability.extend(rows);
        stability.extend(beyond);
    }
    let rows: Vec<(Option<f64>, &StressOutcome)> = stability
        .iter()
        .map(|r| (Some(r.safety), &r.outcome))
        .collect();
    write_outcomes(&out.join("stability.csv"), &rows)?;

    // 2. The stress set, at the default steps.
    let sizes = [21, 53, 105, 209];
    let cases = stress_cases(nodes, &sizes);
    eprintln!(
        "  the stress set: {} cases x {} integrators",
        cases.len(),
        integrators.len()
    );
    let outcomes = run_stress(&cases, &integrators, threads);
    println!(
        "stress set (default steps; central differences at 0.4 x critical, implicit adaptive):"
    );
    println!(
        "  {:<28} {:<19} {:>4} {:>7} {:>9} {:>8} {:>6} {:>7}  outcome",
        "case", "integrator", "n", "", "ledger", "v_end", "steps", "wall s"
    );
    for o in &outcomes {
        print_outcome(&o.case, o);
    }
    let rows: Vec<(Option<f64>, &StressOutcome)> = outcomes.iter().map(|o| (None, o)).collect();
    write_outcomes(&out.join("stress.csv"), &rows)?;
    let unstable = outcomes.iter().filter(|o| !o.stable).count();
    println!(
        "\n{} of {} runs stable; the others stopped with the error shown. wrote {}, {}",
        outcomes.len() - unstable,
        outcomes.len(),
        out.join("stress.csv").display(),
        out.join("stability.csv").display()
    );
    Ok(())
}

pub fn substeps(out: &Path) -> Result<()> {
    use maille::coupling::rapier::PoseMode;
    let study = maille_cli::studies::substeps::substep_study(
        &[1, 10, 100, 1000],
        &[PoseMode::Frozen, PoseMode::Advanced],
        60e-6,
    )?;
    println!(
        "paper case, edges, 600 m/s, to 60 µs; shared clock: final velocity {:.2} m/s, {} links broken\n",
        study.reference_final_velocity_m_s, study.reference_broken_links
    );
    println!(
        "{:>9} {:>11} {:>9} {:>10} {:>10} {:>10} {:>7} {:>7}",
        "substeps", "rapier dt", "poses", "v L2 err", "v_end m/s", "v_end err", "broken", "wall s"
    );
    for r in &study.rows {
        println!(
            "{:>9} {:>11.3e} {:>9} {:>10.2e} {:>10.2} {:>+10.2} {:>7} {:>7.3}",
            r.substeps,
            r.rapier_dt_s,
            match r.mode {
                PoseMode::Frozen => "frozen",
                PoseMode::Advanced => "advanced",
            },
            r.velocity_l2_error,
            r.final_velocity_m_s,
            r.final_velocity_error_m_s,
            r.broken_links,
            r.wall_time_s
        );
    }
    maille::output::write_json(&out.join("substeps.json"), &study)?;
    println!("\nwrote {}", out.join("substeps.json").display());
    Ok(())
}
