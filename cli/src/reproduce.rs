//! `maille reproduce`: the paper's six cases under the readings of the
//! model (the shipped plan `scenarios/sweeps/readings.toml`, built into the
//! binary), run as a sweep, then set beside the numbers the paper reports:
//! `readings.csv` (a row a case), `readings.md` (θmax and the corner case
//! at 400 m/s, a row a reading, the paper first) and `readings.png`.

use crate::sweep::{SweepEnd, sweep};
use anyhow::{Context, Result};
use maille::scenario::{PAPER_SPEEDS, SupportCase, paper_report};
use maille::simulation::{RunStatus, Summary};
use maille::sweep::summary_cells;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;
use std::sync::atomic::AtomicBool;

/// The shipped plan and its base, built in so that the command runs from
/// any folder.
const PLAN: &str = include_str!("../../scenarios/sweeps/readings.toml");
const BASE: &str = include_str!("../../scenarios/edges-600.toml");

/// The plan with its base scenario inline (`[scenario]`), standing alone;
/// with `only` not empty, the cases of those readings alone.
fn plan_text(only: &[String]) -> Result<String> {
    let mut plan: toml::Table = PLAN.parse().context("the built-in readings plan")?;
    plan.remove("base");
    let base: toml::Table = BASE.parse().context("the built-in edges-600 scenario")?;
    plan.insert("scenario".into(), toml::Value::Table(base));
    if !only.is_empty() {
        // The plan is zipped: case k is the k-th value of every axis.
        let axes = plan
            .get_mut("axes")
            .and_then(|a| a.as_array_mut())
            .context("the built-in plan has axes")?;
        let names: Vec<String> = axes
            .iter()
            .find(|a| a.get("key").and_then(|k| k.as_str()) == Some("name"))
            .and_then(|a| a.get("values"))
            .and_then(|v| v.as_array())
            .context("the built-in plan has a name axis")?
            .iter()
            .map(|v| v.as_str().unwrap_or_default().to_string())
            .collect();
        for reading in only {
            if !names.contains(reading) {
                let mut known = names.clone();
                known.dedup();
                anyhow::bail!(
                    "--reading `{reading}`: no such reading; the readings are: {}",
                    known
                        .iter()
                        .map(|n| format!("\"{n}\""))
                        .collect::<Vec<_>>()
                        .join(", ")
                );
            }
        }
        let keep: Vec<bool> = names.iter().map(|n| only.contains(n)).collect();
        for axis in axes.iter_mut() {
            if let Some(values) = axis.get_mut("values").and_then(|v| v.as_array_mut()) {
                let mut k = 0;
                values.retain(|_| {
                    k += 1;
                    keep[k - 1]
                });
            }
        }
    }
    Ok(toml::to_string(&plan)?)
}

/// Runs the readings (those named in `only`, or all) into `out`
/// (resumable, as `maille sweep`), then writes and prints the comparison
/// with the paper.
pub fn reproduce(
    out: &Path,
    only: &[String],
    jobs: usize,
    quiet: bool,
    stop: &AtomicBool,
) -> Result<SweepEnd> {
    let text = plan_text(only)?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let plan = out.join("readings-plan.toml");
    std::fs::write(&plan, text).with_context(|| format!("writing {}", plan.display()))?;
    let end = sweep(&plan, out, None, jobs, false, quiet, stop)?;
    // A case's summary is named after its reading (the plan's `name` axis).
    let summaries = &end.summaries;
    let mut readings: Vec<&str> = Vec::new();
    for s in summaries {
        if !readings.contains(&s.name.as_str()) {
            readings.push(&s.name);
        }
    }
    let find = |reading: &str, case: SupportCase, speed: f64| {
        summaries.iter().find(|s| {
            s.name == reading
                && s.supports == case.supports().label()
                && s.impact_speed_m_s == speed
        })
    };
    write_csv(out, summaries)?;
    let table = markdown(&readings, &find);
    let md = out.join("readings.md");
    std::fs::write(&md, &table).with_context(|| format!("writing {}", md.display()))?;
    figure(out, &readings, &find)?;
    print!("{table}");
    eprintln!(
        "maille reproduce: wrote {}, {} and {}",
        out.join("readings.csv").display(),
        md.display(),
        out.join("readings.png").display()
    );
    Ok(end)
}

/// The paper's two cases, in the tables' order.
const CASES: [SupportCase; 2] = [SupportCase::Edges, SupportCase::Corners];

/// The case of `summary`, if it is one of the paper's.
fn case_of(summary: &Summary) -> Option<SupportCase> {
    CASES
        .into_iter()
        .find(|c| summary.supports == c.supports().label())
}

/// A value's name as the summaries write it (`torn_off`, `complete`).
fn serde_name<T: serde::Serialize>(value: &T) -> String {
    match serde_json::to_value(value) {
        Ok(serde_json::Value::String(s)) => s,
        _ => "?".to_string(),
    }
}

/// A summary's highest temperature, if its run got to its end.
fn max_temperature(summary: &Summary) -> Option<f64> {
    (summary.status == RunStatus::Complete).then_some(summary.max_temperature_k)
}

/// `readings.csv`: a row a case, maille's figures beside the paper's θmax.
fn write_csv(out: &Path, summaries: &[Summary]) -> Result<()> {
    let path = out.join("readings.csv");
    let mut w =
        csv::Writer::from_path(&path).with_context(|| format!("writing {}", path.display()))?;
    let columns = [
        "max_temperature_k",
        "first_rupture_time_s",
        "outcome",
        "final_velocity_m_s",
        "broken_links_in_contact_region",
        "broken_links_near_supports",
        "heat_j",
        "contact_dissipation_j",
        "energy_balance_error",
        "status",
    ];
    let mut head = vec![
        "reading",
        "supports",
        "speed_m_s",
        "paper_max_temperature_k",
    ];
    head.extend(columns);
    w.write_record(&head)?;
    for s in summaries {
        let Some(case) = case_of(s) else {
            continue;
        };
        let speed = s.impact_speed_m_s;
        let paper =
            paper_report(case, speed).map_or(String::new(), |p| p.max_temperature_k.to_string());
        let cells: HashMap<String, String> = summary_cells(s).into_iter().collect();
        let mut record = vec![s.name.clone(), s.supports.clone(), speed.to_string(), paper];
        record.extend(
            columns
                .iter()
                .map(|c| cells.get(*c).cloned().unwrap_or_default()),
        );
        w.write_record(&record)?;
    }
    w.flush()?;
    Ok(())
}

/// The table of θmax (K) for each reading and case, and how the corner case
/// at 400 m/s ends, the paper's row first.
fn markdown<'a>(
    readings: &[&str],
    find: &dyn Fn(&str, SupportCase, f64) -> Option<&'a Summary>,
) -> String {
    let mut t = String::from("| reading |");
    for c in CASES {
        for s in PAPER_SPEEDS {
            write!(t, " {} {s} |", c.supports().label()).expect("a String");
        }
    }
    t.push_str(" corners at 400 m/s |\n|---|");
    t.push_str(&"---|".repeat(7));
    t.push_str("\n| **the paper** |");
    for c in CASES {
        for s in PAPER_SPEEDS {
            let p = paper_report(c, s).map_or(f64::NAN, |p| p.max_temperature_k);
            write!(t, " {p:.0} |").expect("a String");
        }
    }
    let corner = paper_report(SupportCase::Corners, 400.0).map_or("", |p| p.outcome);
    writeln!(t, " {corner} |").expect("a String");
    for reading in readings {
        write!(t, "| {reading} |").expect("a String");
        for c in CASES {
            for s in PAPER_SPEEDS {
                match find(reading, c, s) {
                    Some(r) => match max_temperature(r) {
                        Some(v) => write!(t, " {v:.0} |"),
                        None => write!(t, " ({}) |", serde_name(&r.status)),
                    }
                    .expect("a String"),
                    None => t.push_str(" (missing) |"),
                }
            }
        }
        match find(reading, SupportCase::Corners, 400.0) {
            Some(r) => {
                let outcome = r.outcome.map_or("?".to_string(), |o| serde_name(&o));
                let v = r.final_velocity_m_s;
                writeln!(t, " {}, {v:.0} m/s |", outcome.replace('_', " ")).expect("a String");
            }
            None => t.push_str(" (missing) |\n"),
        }
    }
    t
}

/// `readings.png`: θmax against the impact speed, edges and corners side by
/// side, a curve per reading and the paper's in black.
fn figure<'a>(
    out: &Path,
    readings: &[&str],
    find: &dyn Fn(&str, SupportCase, f64) -> Option<&'a Summary>,
) -> Result<()> {
    let panels: Vec<maille::output::plot::Panel> = CASES
        .into_iter()
        .map(|c| {
            let mut curves = vec![(
                PAPER.to_string(),
                PAPER_SPEEDS
                    .into_iter()
                    .filter_map(|s| paper_report(c, s).map(|p| (s, p.max_temperature_k)))
                    .collect(),
            )];
            for reading in readings {
                let pts: Vec<(f64, f64)> = PAPER_SPEEDS
                    .into_iter()
                    .filter_map(|s| {
                        find(reading, c, s)
                            .and_then(max_temperature)
                            .map(|t| (s, t))
                    })
                    .collect();
                curves.push((reading.to_string(), pts));
            }
            (
                format!("fixed {}: highest temperature", c.supports().label()),
                curves,
            )
        })
        .collect();
    maille::output::plot::xy_panels_png(
        &out.join("readings.png"),
        "impact speed, m/s",
        "θmax, K",
        &panels,
        Some(PAPER),
        (1500, 700),
    )?;
    Ok(())
}

/// The paper's curve's label in the figure (drawn as the reference).
const PAPER: &str = "the paper";
