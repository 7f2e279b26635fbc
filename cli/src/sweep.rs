//! `maille sweep` and `maille v50`: the library's [`Sweep`] and
//! [`ballistic_limit`] with folders, resumption, shards and tables.

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use maille::simulation::{RunStatus, Summary};
use maille::sweep::{Case, Sweep, results_row, run_cases};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

/// `I/N`: shard `I` of `N`, `0 ≤ I < N`.
pub fn parse_shard(text: &str) -> std::result::Result<(usize, usize), String> {
    let err = || {
        format!(
            "`{text}`: a shard is I/N with 0 <= I < N (e.g. 0/4, or $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT)"
        )
    };
    let (i, n) = text.split_once('/').ok_or_else(err)?;
    let (i, n): (usize, usize) = (
        i.trim().parse().map_err(|_| err())?,
        n.trim().parse().map_err(|_| err())?,
    );
    if n == 0 || i >= n {
        return Err(err());
    }
    Ok((i, n))
}

fn case_dir(out: &Path, case: &Case) -> PathBuf {
    out.join("cases").join(&case.hash)
}

/// The lock of a sweep's tree: one sweep at a time writes into it.
pub const SWEEP_LOCK: &str = "sweep.lock";

/// What a case's folder holds.
enum CaseState {
    /// Its own summary (the scenario in it hashes to the case's folder).
    Summary(Box<Summary>),
    /// Its set-up failed: `error.txt`'s text.
    SetUpFailed(String),
    /// A summary that is not this case's (copied in from another case or
    /// another plan): the case is run again.
    Foreign,
    /// Nothing yet.
    NotRun,
}

/// Whether `summary` is the run of `case`: the scenario it records is the
/// case's (the sweep runs every case on one sheet thread, so the thread
/// count is set aside).
fn is_own(summary: &Summary, case: &Case) -> bool {
    summary.scenario.as_ref().is_some_and(|s| {
        let mut s = s.clone();
        s.threads = case.scenario.threads;
        maille::sweep::scenario_hash(&s) == case.hash
    })
}

fn state_of(out: &Path, case: &Case) -> CaseState {
    let dir = case_dir(out, case);
    if let Ok(text) = std::fs::read_to_string(dir.join("summary.json")) {
        return match serde_json::from_str::<Summary>(&text) {
            Ok(s) if is_own(&s, case) => CaseState::Summary(Box::new(s)),
            _ => CaseState::Foreign,
        };
    }
    match std::fs::read_to_string(dir.join("error.txt")) {
        Ok(text) => CaseState::SetUpFailed(text),
        Err(_) => CaseState::NotRun,
    }
}

/// The summary of a case that ran to its end (not run again).
fn complete(out: &Path, case: &Case) -> Option<Summary> {
    match state_of(out, case) {
        CaseState::Summary(s) if s.status == RunStatus::Complete => Some(*s),
        _ => None,
    }
}

/// What a sweep did.
pub struct SweepEnd {
    /// Cases of the tree that failed (their summary says so, or their set-up).
    pub failed: usize,
    pub interrupted: bool,
    /// The summary of every case present, in the plan's order.
    pub summaries: Vec<Summary>,
}

/// Runs the plan's cases (those of `shard`) into `out`, skipping complete
/// ones, then writes the results of every case present.
///
/// `out` is locked for the sweep (`sweep.lock`, or one lock a shard:
/// `sweep-shard-I-of-N.lock`): a second sweep of the same cases into it
/// is refused while the first runs. A tree holding another plan is refused
/// (its `plan.toml` differs). `--merge` runs nothing and refuses a tree
/// that does not exist.
pub fn sweep(
    plan: &Path,
    out: &Path,
    shard: Option<(usize, usize)>,
    jobs: usize,
    merge_only: bool,
    quiet: bool,
    stop: &AtomicBool,
) -> Result<SweepEnd> {
    if merge_only && !out.join("cases").is_dir() {
        anyhow::bail!(
            "nothing to merge: {} holds no sweep (no cases/ folder); run the plan into it first",
            out.display()
        );
    }
    let sweep = Sweep::load(plan)?;
    let lock = claim_tree(plan, out, shard)?;
    let (si, sn) = shard.unwrap_or((0, 1));
    let mine: Vec<&Case> = sweep.shard(si, sn).collect();
    let todo: Vec<&Case> = if merge_only {
        Vec::new()
    } else {
        mine.iter()
            .copied()
            .filter(|c| complete(out, c).is_none())
            .collect()
    };
    let ran = run_todo(out, &todo, jobs, quiet, stop)?;
    let tree = Tree::read(out, &sweep);
    let header = results_row(&sweep.keys, &sweep.cases[0], &Summary::default());
    write_results(out, &header, &tree.rows)?;
    let figure = figure(out, &sweep.keys, &tree.rows)?;
    let interrupted = stop.load(Ordering::SeqCst);
    let this_run = if merge_only {
        "merged, none run".to_string()
    } else {
        format!(
            "{} run now, {} interrupted, {} already complete",
            ran.ended,
            ran.interrupted,
            mine.len() - todo.len()
        )
    };
    let in_shard = shard.map_or(String::new(), |(i, n)| {
        format!(", {} in shard {i}/{n}", mine.len())
    });
    tree.report(&sweep, out, &in_shard, &this_run, interrupted);
    for f in &ran.failed {
        eprintln!("maille sweep: failed: {f}");
    }
    if let Some(f) = figure {
        eprintln!("maille sweep: wrote {}", f.display());
    }
    if !tree.not_run.is_empty() && tree.not_run.len() <= 20 && (shard.is_none() || merge_only) {
        for &k in &tree.not_run {
            let c = &sweep.cases[k];
            eprintln!("maille sweep: not run: case {} ({})", c.index, c.hash);
        }
    }
    lock.release()?;
    Ok(SweepEnd {
        failed: tree.failed,
        interrupted,
        summaries: tree.summaries,
    })
}

/// Locks the tree for this sweep (or shard) and holds it to one plan:
/// `plan.toml` written on the first run, another plan refused after.
fn claim_tree(
    plan: &Path,
    out: &Path,
    shard: Option<(usize, usize)>,
) -> Result<crate::folder::RunFolder> {
    let plan_text = std::fs::read(plan).with_context(|| format!("reading {}", plan.display()))?;
    // One sweep a tree, or one a shard (a job array's shards run side by
    // side into one tree, each over its own cases).
    let lock_name = match shard {
        Some((i, n)) if n > 1 => format!("sweep-shard-{i}-of-{n}.lock"),
        _ => SWEEP_LOCK.to_string(),
    };
    let lock = crate::folder::RunFolder::lock_as(out, &lock_name)?;
    let copy = out.join("plan.toml");
    match std::fs::read(&copy) {
        Ok(old) if old != plan_text => anyhow::bail!(
            "{} holds another plan ({} differs from {}): choose another --out, or remove the \
             tree to start over",
            out.display(),
            copy.display(),
            plan.display()
        ),
        Ok(_) => {}
        Err(_) => crate::write_file(&copy, &plan_text)?,
    }
    std::fs::create_dir_all(out.join("cases"))
        .with_context(|| format!("creating {}", out.join("cases").display()))?;
    Ok(lock)
}

/// What this invocation ran.
struct Ran {
    /// Cases that ran to an end (complete or failed), set-up failures
    /// included.
    ended: usize,
    /// Cases stopped by a signal.
    interrupted: usize,
    /// `hash: reason` of each case that failed now.
    failed: Vec<String>,
}

/// Runs `todo` side by side, each case's files written as it ends, with a
/// progress bar of cases.
fn run_todo(
    out: &Path,
    todo: &[&Case],
    jobs: usize,
    quiet: bool,
    stop: &AtomicBool,
) -> Result<Ran> {
    let bar = if quiet || todo.is_empty() {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(todo.len() as u64)
    };
    bar.set_style(
        ProgressStyle::with_template("{prefix:>12} [{bar:30}] {pos}/{len} cases, {msg} eta {eta}")
            .expect("a valid template")
            .progress_chars("=> "),
    );
    bar.set_prefix("sweep");
    bar.set_message("0 failed,");
    let failed = Mutex::new(Vec::<String>::new());
    let ended = std::sync::atomic::AtomicUsize::new(0);
    let interrupted = std::sync::atomic::AtomicUsize::new(0);
    let write_error = Mutex::new(None::<anyhow::Error>);
    let _stepping = crate::Stepping::start();
    run_cases(todo, jobs, stop, &|case, out_run| {
        let result = write_case(out, case, out_run, &failed, &ended, &interrupted);
        if let Err(e) = result {
            *write_error.lock().expect("not poisoned") = Some(e);
        }
        bar.inc(1);
        bar.set_message(format!(
            "{} failed,",
            failed.lock().expect("not poisoned").len()
        ));
    });
    bar.finish_and_clear();
    if let Some(e) = write_error.into_inner().expect("not poisoned") {
        return Err(e);
    }
    Ok(Ran {
        ended: ended.into_inner(),
        interrupted: interrupted.into_inner(),
        failed: failed.into_inner().expect("not poisoned"),
    })
}

/// A finished case's folder: its scenario, and its summary (or, for a
/// case whose set-up failed, `error.txt`); the counts of how it ended.
fn write_case(
    out: &Path,
    case: &Case,
    out_run: maille::Result<maille::simulation::RunOutput>,
    failed: &Mutex<Vec<String>>,
    ended: &std::sync::atomic::AtomicUsize,
    interrupted: &std::sync::atomic::AtomicUsize,
) -> Result<()> {
    let dir = case_dir(out, case);
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    crate::write_file(
        &dir.join("scenario.toml"),
        maille::scenario::to_toml(&case.scenario).as_bytes(),
    )?;
    match out_run {
        Ok(run) => {
            match run.summary.status {
                RunStatus::Failed => failed.lock().expect("not poisoned").push(format!(
                    "{}: {}",
                    case.hash,
                    run.summary.reason.clone().unwrap_or_default()
                )),
                RunStatus::Interrupted => {
                    interrupted.fetch_add(1, Ordering::Relaxed);
                }
                RunStatus::Complete => {}
            }
            if run.summary.status != RunStatus::Interrupted {
                ended.fetch_add(1, Ordering::Relaxed);
            }
            crate::write_file(
                &dir.join("summary.json"),
                serde_json::to_string_pretty(&run.summary)?.as_bytes(),
            )?;
            let _ = std::fs::remove_file(dir.join("error.txt"));
        }
        Err(e) => {
            ended.fetch_add(1, Ordering::Relaxed);
            failed
                .lock()
                .expect("not poisoned")
                .push(format!("{}: {e}", case.hash));
            crate::write_file(&dir.join("error.txt"), e.to_string().as_bytes())?;
            let _ = std::fs::remove_file(dir.join("summary.json"));
        }
    }
    Ok(())
}

/// What the tree holds, case by case in the plan's order: the results
/// table of every case with a summary (failed and interrupted ones too:
/// their `status` says so; a rerun redoes them), and the counts.
struct Tree {
    rows: Vec<Vec<(String, String)>>,
    summaries: Vec<Summary>,
    complete: usize,
    /// Failed runs and failed set-ups.
    failed: usize,
    interrupted: usize,
    /// Cases whose set-up failed, with `error.txt`'s text.
    set_up_failed: Vec<(usize, String)>,
    /// Cases with no summary of their own (a foreign one included).
    not_run: Vec<usize>,
    /// Cases holding another case's summary.
    foreign: Vec<usize>,
}

impl Tree {
    fn read(out: &Path, sweep: &Sweep) -> Self {
        let mut t = Tree {
            rows: Vec::new(),
            summaries: Vec::new(),
            complete: 0,
            failed: 0,
            interrupted: 0,
            set_up_failed: Vec::new(),
            not_run: Vec::new(),
            foreign: Vec::new(),
        };
        for (k, case) in sweep.cases.iter().enumerate() {
            match state_of(out, case) {
                CaseState::Summary(s) => {
                    match s.status {
                        RunStatus::Complete => t.complete += 1,
                        RunStatus::Failed => t.failed += 1,
                        RunStatus::Interrupted => t.interrupted += 1,
                    }
                    t.rows.push(results_row(&sweep.keys, case, &s));
                    t.summaries.push(*s);
                }
                CaseState::SetUpFailed(why) => {
                    t.failed += 1;
                    t.set_up_failed.push((k, why));
                }
                CaseState::Foreign => {
                    t.foreign.push(k);
                    t.not_run.push(k);
                }
                CaseState::NotRun => t.not_run.push(k),
            }
        }
        t
    }

    /// The sweep's last line and what it lists.
    fn report(&self, sweep: &Sweep, out: &Path, in_shard: &str, this_run: &str, interrupted: bool) {
        eprintln!(
            "maille sweep: {} cases in the plan{in_shard}; {this_run}; in {}: {} complete, {} \
             failed, {} interrupted, {} not run; results.csv has {} rows{}",
            sweep.cases.len(),
            out.display(),
            self.complete,
            self.failed,
            self.interrupted,
            self.not_run.len(),
            self.rows.len(),
            if interrupted {
                " (interrupted: rerun to finish)"
            } else {
                ""
            }
        );
        for (k, why) in &self.set_up_failed {
            let c = &sweep.cases[*k];
            eprintln!(
                "maille sweep: case {} ({}) failed to set up: {}",
                c.index,
                c.hash,
                why.trim()
            );
        }
        for &k in &self.foreign {
            let c = &sweep.cases[k];
            eprintln!(
                "maille sweep: case {} ({}): its summary.json is another case's: not counted, run \
                 again",
                c.index, c.hash
            );
        }
    }
}

/// `results.csv` (its header always, even with no row) and `results.json`.
fn write_results(
    out: &Path,
    header: &[(String, String)],
    rows: &[Vec<(String, String)>],
) -> Result<()> {
    let path = out.join("results.csv");
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header.iter().map(|(k, _)| k.as_str()))?;
    for r in rows {
        w.write_record(r.iter().map(|(_, v)| v.as_str()))?;
    }
    let bytes = w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))?;
    crate::write_file(&path, &bytes)?;
    let json: Vec<serde_json::Map<String, serde_json::Value>> = rows
        .iter()
        .map(|r| {
            r.iter()
                .map(|(k, v)| (k.clone(), serde_json::Value::String(v.clone())))
                .collect()
        })
        .collect();
    maille::output::write_json(&out.join("results.json"), &json)?;
    Ok(())
}

/// `residual_velocity.png`: each case's final velocity against the first
/// axis (when its values are numbers), one curve per value of the other
/// axes together.
fn figure(out: &Path, keys: &[String], rows: &[Vec<(String, String)>]) -> Result<Option<PathBuf>> {
    let Some(first) = keys.first() else {
        return Ok(None);
    };
    // The other axes that take more than one value name the curves.
    let value =
        |r: &Vec<(String, String)>, k: &str| r.iter().find(|(n, _)| n == k).map(|(_, v)| v.clone());
    let varied: Vec<&String> = keys[1..]
        .iter()
        .filter(|k| {
            let mut seen: Vec<Option<String>> = rows.iter().map(|r| value(r, k)).collect();
            seen.sort();
            seen.dedup();
            seen.len() > 1
        })
        .collect();
    let mut curves: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    for r in rows {
        let get = |k: &str| r.iter().find(|(n, _)| n == k).map(|(_, v)| v.as_str());
        let (Some(x), Some(y)) = (
            get(first).and_then(|v| v.parse::<f64>().ok()),
            get("final_velocity_m_s").and_then(|v| v.parse::<f64>().ok()),
        ) else {
            return Ok(None);
        };
        let label = varied
            .iter()
            .map(|k| format!("{k} = {}", get(k).unwrap_or("")))
            .collect::<Vec<_>>()
            .join(", ");
        match curves.iter_mut().find(|(l, _)| *l == label) {
            Some((_, pts)) => pts.push((x, y)),
            None => curves.push((label, vec![(x, y)])),
        }
    }
    if curves.is_empty() {
        return Ok(None);
    }
    let path = out.join("residual_velocity.png");
    maille::output::plot::xy_png(
        &path,
        "final velocity against the first axis",
        first,
        "final velocity, m/s",
        &curves,
        (900, 600),
    )?;
    Ok(Some(path))
}
