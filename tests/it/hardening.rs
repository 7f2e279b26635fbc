//! The newer features are as hard to fool as `maille run`: a checkpoint
//! that is corrupted, foreign or no longer matches its folder is refused
//! with the folder untouched; a run stopped by its step limit goes on with
//! a higher one; sweep plans and `v50` refuse what they cannot do (before
//! they spend time or memory on it); a merge counts what is there; and
//! physics that went wrong is a failure that names the body, never a
//! `complete` run.

#![cfg(unix)]

use maille::scenario::{Scenario, parse};
use maille::simulation::{Checkpoint, RunStatus, Simulation};
use maille::sweep::Sweep;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::AtomicBool;

fn maille() -> Command {
    Command::new(env!("CARGO_BIN_EXE_maille"))
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("maille-hard-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn run(args: &[&str], paths: &[&Path]) -> Output {
    let mut c = maille();
    c.args(args);
    for p in paths {
        c.arg(p);
    }
    c.output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Every file of `dir` (recursively) with its bytes.
fn contents(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(contents(&p));
        } else {
            out.insert(p.clone(), std::fs::read(&p).unwrap());
        }
    }
    out
}

/// A 21² paper sheet at 600 m/s for 30 µs (about 600 steps), stopped by
/// `max_steps` when given.
fn scenario_file(dir: &Path, name: &str, max_steps: Option<u64>) -> PathBuf {
    let path = dir.join(format!("{name}.toml"));
    let limit = max_steps.map_or(String::new(), |m| format!("max_steps = {m}\n"));
    std::fs::write(
        &path,
        format!("name = \"{name}\"\n[sheet]\nnodes_per_side = 21\n[end]\nt_end = 3e-5\n{limit}"),
    )
    .unwrap();
    path
}

/// A run of `file` into `out`, checkpointing every 50 steps.
fn checkpointed(file: &Path, out: &Path) -> Output {
    run(
        &["run", "--quiet", "--checkpoint-every", "50"],
        &[file, Path::new("--out"), out],
    )
}

#[test]
fn a_run_stopped_at_its_step_limit_goes_on_with_a_higher_one_and_is_the_whole_run() {
    let dir = temp_dir("max-steps");
    let whole = dir.join("whole");
    let o = run(
        &["run", "--quiet"],
        &[&scenario_file(&dir, "w", None), Path::new("--out"), &whole],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let cut = dir.join("cut");
    let o = checkpointed(&scenario_file(&dir, "w", Some(120)), &cut);
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    assert!(cut.join("checkpoint.bin").exists());
    // The same limit: refused, nothing changed.
    let before = contents(&cut);
    let o = run(&["resume", "--quiet"], &[&cut]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--max-steps"), "{}", stderr(&o));
    assert_eq!(
        contents(&cut),
        before,
        "a refused resume changed the folder"
    );
    // A limit below the checkpoint's steps: refused.
    let o = run(&["resume", "--quiet", "--max-steps", "100"], &[&cut]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(contents(&cut), before);
    // A higher one: the run goes on to its end, as if it had never stopped
    // (the checkpoint was taken where it stopped).
    let o = run(&["resume", "--quiet", "--max-steps", "1000000"], &[&cut]);
    assert!(o.status.success(), "{}", stderr(&o));
    for name in ["history.csv", "steps.csv"] {
        assert!(
            std::fs::read(whole.join(name)).unwrap() == std::fs::read(cut.join(name)).unwrap(),
            "{name} differs from the uninterrupted run's"
        );
    }
    assert!(!cut.join("checkpoint.bin").exists());
    assert!(!cut.join("in-progress.lock").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_corrupted_foreign_or_mismatched_checkpoint_is_refused_with_the_folder_untouched() {
    let dir = temp_dir("corrupt");
    let a = dir.join("a");
    let o = checkpointed(&scenario_file(&dir, "a", Some(120)), &a);
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    let b = dir.join("b");
    let o = checkpointed(&scenario_file(&dir, "b", Some(170)), &b);
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    let checkpoint = std::fs::read(a.join("checkpoint.bin")).unwrap();
    let attempt = |name: &str, change: &dyn Fn(&Path), why: &str| {
        let d = dir.join(name);
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        for (p, bytes) in contents(&a) {
            std::fs::write(d.join(p.file_name().unwrap()), bytes).unwrap();
        }
        change(&d);
        let before = contents(&d);
        let o = run(&["resume", "--quiet", "--max-steps", "1000000"], &[&d]);
        assert_eq!(o.status.code(), Some(2), "{name}: {}", stderr(&o));
        assert!(stderr(&o).contains(why), "{name}: {}", stderr(&o));
        assert_eq!(contents(&d), before, "{name}: the folder changed");
    };
    // A flipped byte in the middle (a link's node index was one of these:
    // it panicked in the perforation test), and in the header's checksum.
    for (k, at) in [checkpoint.len() / 2, 25, checkpoint.len() - 1]
        .into_iter()
        .enumerate()
    {
        attempt(
            &format!("flip{k}"),
            &|d| {
                let mut c = checkpoint.clone();
                c[at] ^= 0x10;
                std::fs::write(d.join("checkpoint.bin"), c).unwrap();
            },
            "corrupted",
        );
    }
    attempt(
        "trailing",
        &|d| {
            let mut c = checkpoint.clone();
            c.extend_from_slice(b"garbage");
            std::fs::write(d.join("checkpoint.bin"), c).unwrap();
        },
        "after its end",
    );
    attempt(
        "cut",
        &|d| {
            std::fs::write(
                d.join("checkpoint.bin"),
                &checkpoint[..checkpoint.len() - 9],
            )
            .unwrap()
        },
        "cut short",
    );
    // Another run's checkpoint in this run's folder.
    attempt(
        "foreign",
        &|d| {
            std::fs::copy(b.join("checkpoint.bin"), d.join("checkpoint.bin")).unwrap();
        },
        "not this folder's run",
    );
    // history.csv cut short, or edited, since the run stopped.
    attempt(
        "history-cut",
        &|d| {
            let h = std::fs::read(d.join("history.csv")).unwrap();
            std::fs::write(d.join("history.csv"), &h[..h.len() / 2]).unwrap();
        },
        "fewer than",
    );
    attempt(
        "steps-edited",
        &|d| {
            let mut h = std::fs::read(d.join("steps.csv")).unwrap();
            let k = h.len() / 2;
            h[k] = if h[k] == b'1' { b'2' } else { b'1' };
            std::fs::write(d.join("steps.csv"), h).unwrap();
        },
        "does not begin as it did",
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The library's own check: every single-byte change to a checkpoint's
/// bytes (a sample of positions, each bit) is refused by
/// [`Checkpoint::from_bytes`], and the unchanged bytes resume.
#[test]
fn every_single_byte_change_to_a_checkpoint_is_refused() {
    let mut s = Scenario::paper(maille::scenario::SupportCase::Edges, 600.0);
    s.sheet.nodes_per_side = 11;
    s.end.t_end = 1e-5;
    let mut sim = Simulation::new(&s).unwrap();
    for _ in 0..30 {
        sim.step().unwrap();
    }
    let path = std::env::temp_dir().join(format!("maille-hard-bytes-{}.bin", std::process::id()));
    sim.checkpoint().unwrap().write(&path).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let _ = std::fs::remove_file(&path);
    assert!(Checkpoint::from_bytes(&bytes).is_ok());
    let mut refused = 0;
    for at in (0..bytes.len()).step_by(bytes.len() / 200 + 1) {
        for bit in 0..8 {
            let mut b = bytes.clone();
            b[at] ^= 1 << bit;
            assert!(
                Checkpoint::from_bytes(&b).is_err(),
                "a flip of bit {bit} of byte {at} was accepted"
            );
            refused += 1;
        }
    }
    assert!(refused > 1000);
}

/// A resumed checkpoint whose sheet no longer matches its scenario's (the
/// link ends are what an index flip would change) is refused by
/// [`Simulation::resume`], not stepped into a panic.
#[test]
fn a_checkpoint_of_another_sheet_is_refused_by_resume() {
    let mut s = Scenario::paper(maille::scenario::SupportCase::Edges, 600.0);
    s.sheet.nodes_per_side = 11;
    let sim = Simulation::new(&s).unwrap();
    let c = sim.checkpoint().unwrap();
    let mut other = s.clone();
    other.sheet.nodes_per_side = 13;
    let bytes = {
        let path =
            std::env::temp_dir().join(format!("maille-hard-other-{}.bin", std::process::id()));
        c.write(&path).unwrap();
        let b = std::fs::read(&path).unwrap();
        let _ = std::fs::remove_file(&path);
        b
    };
    let mut c = Checkpoint::from_bytes(&bytes).unwrap();
    c.scenario = other;
    let e = Simulation::resume(c).err().expect("refused");
    assert!(e.to_string().contains("do not fit"), "{e}");
}

fn plan(text: &str) -> Result<Sweep, String> {
    Sweep::parse(text, Path::new("plan.toml")).map_err(|e| e.to_string())
}

const TINY: &str = "[scenario]\nname = \"tiny\"\n[scenario.sheet]\nnodes_per_side = 9\n\
                    [scenario.end]\nt_end = 5e-6\n";

#[test]
fn sweep_plans_refuse_what_they_cannot_do_before_they_make_it() {
    let t = std::time::Instant::now();
    // A random axis of 1e10 samples: refused, not allocated.
    let e = plan(&format!(
        "{TINY}[[axes]]\nkey = \"projectiles.0.speed\"\nrandom = {{ distribution = \"uniform\", \
         low = 1.0, high = 2.0, samples = 10000000000 }}\n"
    ))
    .unwrap_err();
    assert!(e.contains("samples"), "{e}");
    // A step far below the range: refused, not "0 cases".
    let e = plan(&format!(
        "{TINY}[[axes]]\nkey = \"projectiles.0.speed\"\nfrom = 100.0\nto = 200.0\nstep = 1e-300\n"
    ))
    .unwrap_err();
    assert!(e.contains("values"), "{e}");
    // A product past the limit, each axis within it.
    let e = plan(&format!(
        "{TINY}[[axes]]\nkey = \"projectiles.0.speed\"\nfrom = 1.0\nto = 1000.0\ncount = 1000\n\
         [[axes]]\nkey = \"material.yield_stress\"\nfrom = 1e8\nto = 2e8\ncount = 1000\n"
    ))
    .unwrap_err();
    assert!(e.contains("cases"), "{e}");
    assert!(
        t.elapsed().as_secs() < 10,
        "the refusals took {:?}",
        t.elapsed()
    );
    // The same key on two axes; a value twice.
    let e = plan(&format!(
        "{TINY}[[axes]]\nkey = \"projectiles.0.speed\"\nvalues = [1.0]\n\
         [[axes]]\nkey = \"projectiles.0.speed\"\nvalues = [2.0]\n"
    ))
    .unwrap_err();
    assert!(e.contains("one axis only"), "{e}");
    let e = plan(&format!(
        "{TINY}[[axes]]\nkey = \"projectiles.0.speed\"\nvalues = [300.0, 400.0, 300.0]\n"
    ))
    .unwrap_err();
    assert!(e.contains("each value once"), "{e}");
    // A case the scenario refuses is named without a line of text the
    // plan does not have.
    let e = plan(&format!(
        "{TINY}[[axes]]\nkey = \"supports.0.kind\"\nvalues = [\"corners\"]\n"
    ))
    .unwrap_err();
    assert!(e.contains("case 0") && !e.contains("line"), "{e}");
    // And the plan that is fine.
    let ok = plan(&format!(
        "{TINY}[[axes]]\nkey = \"projectiles.0.speed\"\nfrom = 100.0\nto = 200.0\nstep = 50.0\n"
    ))
    .unwrap();
    assert_eq!(ok.cases.len(), 3);
}

fn write_plan(dir: &Path, name: &str, speeds: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(
        &p,
        format!("{TINY}[[axes]]\nkey = \"projectiles.0.speed\"\nvalues = [{speeds}]\n"),
    )
    .unwrap();
    p
}

#[test]
fn a_merge_counts_what_is_there_and_trusts_no_summary_that_is_not_its_case_s() {
    let dir = temp_dir("merge");
    let plan = write_plan(&dir, "plan.toml", "300.0, 400.0, 500.0, 600.0");
    let out = dir.join("out");
    // Into a tree that is not there: refused, nothing created.
    let o = run(
        &["sweep", "--merge", "--quiet"],
        &[&plan, Path::new("--out"), &out],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(!out.exists());
    // Half the plan (shard 0/2), then a merge: 2 complete, 2 not run.
    let o = run(
        &["sweep", "--quiet", "--shard", "0/2"],
        &[&plan, Path::new("--out"), &out],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(
        &["sweep", "--merge", "--quiet"],
        &[&plan, Path::new("--out"), &out],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("merged, none run") && e.contains("2 complete") && e.contains("2 not run"),
        "{e}"
    );
    // A summary copied from another case is not that case's.
    let cases: Vec<PathBuf> = std::fs::read_dir(out.join("cases"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.join("summary.json").exists())
        .collect();
    assert_eq!(cases.len(), 2);
    let sweep = Sweep::load(&plan).unwrap();
    let missing = sweep
        .cases
        .iter()
        .find(|c| !out.join("cases").join(&c.hash).exists())
        .unwrap();
    let forged = out.join("cases").join(&missing.hash);
    std::fs::create_dir_all(&forged).unwrap();
    std::fs::copy(cases[0].join("summary.json"), forged.join("summary.json")).unwrap();
    let o = run(
        &["sweep", "--merge", "--quiet"],
        &[&plan, Path::new("--out"), &out],
    );
    let e = stderr(&o);
    assert!(
        e.contains("another case's") && e.contains("2 complete"),
        "{e}"
    );
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
    // Another plan into the same tree: refused, its plan.toml kept.
    let other = write_plan(&dir, "other.toml", "310.0");
    let kept = std::fs::read(out.join("plan.toml")).unwrap();
    let o = run(&["sweep", "--quiet"], &[&other, Path::new("--out"), &out]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("another plan"), "{}", stderr(&o));
    assert_eq!(std::fs::read(out.join("plan.toml")).unwrap(), kept);
    // An empty shard still writes results.csv's header.
    let empty = dir.join("empty");
    let o = run(
        &["sweep", "--quiet", "--shard", "7/8"],
        &[&plan, Path::new("--out"), &empty],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(empty.join("results.csv")).unwrap();
    assert!(csv.starts_with("case,projectiles.0.speed,"), "{csv:?}");
    assert!(!out.join("sweep.lock").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_file_that_cannot_be_written_is_named_and_exits_1() {
    let dir = temp_dir("full");
    let plan = write_plan(&dir, "plan.toml", "300.0");
    let out = dir.join("out");
    let o = run(&["sweep", "--quiet"], &[&plan, Path::new("--out"), &out]);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::remove_file(out.join("results.csv")).unwrap();
    std::os::unix::fs::symlink("/dev/full", out.join("results.csv")).unwrap();
    let o = run(
        &["sweep", "--merge", "--quiet"],
        &[&plan, Path::new("--out"), &out],
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("results.csv"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn v50_refuses_what_cannot_end_and_answers_json_with_json() {
    let dir = temp_dir("v50");
    let file = scenario_file(&dir, "v", None);
    for (args, why) in [
        (vec!["--resolution", "1e-14"], "--resolution"),
        (vec!["--fit-points", "1000000000"], "--fit-points"),
        (vec!["--from", "900", "--to", "200"], "--from"),
    ] {
        let t = std::time::Instant::now();
        let mut c = maille();
        c.args(["v50", "--json"]).arg(&file).args(&args);
        let o = c.output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        let json: serde_json::Value = serde_json::from_slice(&o.stdout)
            .unwrap_or_else(|e| panic!("{args:?}: stdout is not JSON ({e}): {o:?}"));
        assert!(json["error"].as_str().unwrap().contains(why), "{json}");
        assert!(
            t.elapsed().as_secs() < 30,
            "{args:?} took {:?}",
            t.elapsed()
        );
    }
    // A projectile that misses the sheet: refused by name, before any run.
    let miss = dir.join("miss.toml");
    std::fs::write(
        &miss,
        "name = \"miss\"\n[sheet]\nnodes_per_side = 21\n[[projectiles]]\ndirection = [1.0, 0.0, 0.0]\n\
         position = [0.0, 0.0, -0.01]\n",
    )
    .unwrap();
    let o = run(&["v50"], &[&miss]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("projectiles[0]"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--fit-points N` runs N points above the bracket, and a search stopped
/// by `stop` gives what it had with `interrupted` set.
#[test]
fn v50_runs_the_fit_points_asked_and_stops_with_what_it_has() {
    let mut base = Scenario::paper(maille::scenario::SupportCase::Edges, 600.0);
    base.sheet.nodes_per_side = 9;
    base.end.t_end = 4e-5;
    let no = AtomicBool::new(false);
    let limit = maille::sweep::ballistic_limit(&base, 20.0, 900.0, 100.0, 3, &no, |_| {}).unwrap();
    // The last three runs: evenly spaced strictly between the bracket's
    // top and `to`.
    let hi = limit.bracket_m_s.1;
    let fit: Vec<f64> = limit.runs[limit.runs.len() - 3..]
        .iter()
        .map(|r| r.speed_m_s)
        .collect();
    for (k, v) in fit.iter().enumerate() {
        let want = hi + (900.0 - hi) * (k + 1) as f64 / 4.0;
        assert!((v - want).abs() < 1e-9, "{fit:?} against {want}");
    }
    assert!(!limit.interrupted);
    let stop = AtomicBool::new(false);
    let mut seen = 0;
    let partial = maille::sweep::ballistic_limit(&base, 20.0, 900.0, 1.0, 3, &stop, |_| {
        seen += 1;
        if seen == 3 {
            stop.store(true, std::sync::atomic::Ordering::SeqCst);
        }
    })
    .unwrap();
    assert!(partial.interrupted);
    assert_eq!(partial.runs.len(), 3);
    assert!(partial.bracket_m_s.1 - partial.bracket_m_s.0 < 900.0 - 20.0);
}

fn scene(text: &str) -> Result<Scenario, String> {
    parse(text, Path::new("scene.toml")).map_err(|e| e.to_string())
}

#[test]
fn start_overlaps_and_extra_vector_components_are_refused_by_name() {
    // A fixed ball around the projectile's start.
    let e = Simulation::new(
        &scene(
            "[sheet]\nnodes_per_side = 21\n[[bodies]]\nposition = [0.0, 0.0, -0.004]\n\
             [bodies.shape]\nkind = \"ball\"\nradius = 0.003\n",
        )
        .unwrap(),
    )
    .err()
    .expect("refused")
    .to_string();
    assert!(
        e.contains("bodies[0]") && e.contains("projectiles[0]"),
        "{e}"
    );
    // A fixed ball centred exactly on a node (the centre node of a 21²
    // sheet is at the origin).
    let e = Simulation::new(
        &scene(
            "[sheet]\nnodes_per_side = 21\n[[projectiles]]\nposition = [0.0, 0.0, -0.02]\n\
             [[bodies]]\nposition = [0.0, 0.0, 0.0]\n[bodies.shape]\nkind = \"ball\"\nradius = 0.001\n",
        )
        .unwrap(),
    )
    .err()
    .expect("refused")
    .to_string();
    assert!(e.contains("bodies[0]") && e.contains("inside"), "{e}");
    for (text, key) in [
        ("gravity = [0.0, 0.0, 0.0, 1.0, 2.0]\n", "gravity"),
        (
            "[[projectiles]]\ndirection = [0.0, 0.0, 1.0, 0.0]\n",
            "direction",
        ),
        ("[[projectiles]]\naim = [0.0, 0.0]\n", "aim"),
    ] {
        let e = scene(text).unwrap_err();
        assert!(
            e.contains("exactly three") && e.contains(key),
            "{text}: {e}"
        );
    }
}

#[test]
fn a_projectile_that_cannot_reach_the_sheet_is_warned_of() {
    let s = scene(
        "[sheet]\nnodes_per_side = 21\n[[projectiles]]\nposition = [0.0, 0.0, -0.01]\n\
         direction = [0.0, 1.0, 0.0]\n",
    )
    .unwrap();
    let sim = Simulation::new(&s).unwrap();
    assert!(
        sim.warnings()
            .iter()
            .any(|w| matches!(w, maille::Warning::NoContact { projectile: 0, .. })),
        "{:?}",
        sim.warnings()
    );
    // The paper's case meets the sheet: no such warning.
    let paper = Simulation::new(&Scenario::paper(
        maille::scenario::SupportCase::Edges,
        600.0,
    ))
    .unwrap();
    assert!(paper.warnings().is_empty(), "{:?}", paper.warnings());
}

/// The default ledger limit is 2 %: a run past it fails.
#[test]
fn the_default_ledger_limit_is_two_percent() {
    assert_eq!(Scenario::default().end.max_balance_error, 0.02);
}

/// A kinematic body at 10⁷ m/s through the sheet: the run does not end
/// `complete` with a negative contact loss; it fails, naming the body.
#[test]
fn energy_a_contact_creates_fails_the_run_naming_the_body() {
    let s = scene(
        "[sheet]\nnodes_per_side = 21\n[end]\nt_end = 3e-5\n[[bodies]]\nkind = \"kinematic\"\n\
         position = [0.0, 0.0, -0.02]\nvelocity = [0.0, 0.0, 1e7]\n",
    )
    .unwrap();
    let out = Simulation::new(&s)
        .unwrap()
        .run_until(&AtomicBool::new(false));
    assert_eq!(out.summary.status, RunStatus::Failed, "{:?}", out.summary);
    let why = out.summary.reason.unwrap();
    assert!(
        why.contains("energy created") && why.contains("projectiles[0]"),
        "{why}"
    );
}

/// Every node of the sheet-on-frame scene attached to its 50 g frame, the
/// ball at 400 m/s: the projection holds the struck nodes immovable, so
/// the frame recoils with `½·J²/M` the contact did not dissipate; booked
/// so, the ledger closes and momentum is the ball's.
#[test]
fn a_ball_striking_attached_nodes_recoils_their_holder_without_creating_energy() {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("..")
            .join("scenarios/scenes/sheet-on-frame.toml"),
    )
    .unwrap()
    .replace("kind = \"edges\"", "kind = \"corners\"\nradius = 1.0");
    let mut s = scene(&text).unwrap();
    s.sheet.nodes_per_side = 21;
    s.end.t_end = 3e-5;
    let out = Simulation::new(&s)
        .unwrap()
        .run_until(&AtomicBool::new(false));
    assert_eq!(
        out.summary.status,
        RunStatus::Complete,
        "{:?}",
        out.summary.reason
    );
    // (What is left, 5e-4, is the nodes' catch-up to the recoiling frame
    // in the next step: an inelastic drag of the sheet's 0.2 J, lost, not
    // created.)
    assert!(
        out.summary.energy_balance_error.abs() < 1e-3,
        "ledger {}",
        out.summary.energy_balance_error
    );
    // ½mv² in, ½μv² at most lost (μ the reduced mass of ball and frame
    // with its sheet): a strike on a free frame cannot lose the ball's all.
    let (m, v) = (s.projectiles[0].mass, s.projectiles[0].speed);
    let lost = out.summary.contact_dissipation_j;
    assert!(
        lost < 0.5 * m * v * v * 0.95,
        "lost {lost} J of {} J",
        0.5 * m * v * v
    );
    assert!(lost > 0.0);
}

/// A soak of resumes: runs stopped at random steps (checkpointing at a
/// random interval), their folders then left alone or given a flipped
/// byte in the checkpoint, the history or the steps, and resumed. Every
/// resume either ends as the uninterrupted run, byte for byte, or is
/// refused with the folder as it was (`MAILLE_RESUME_CASES`, default 12).
#[test]
fn every_resume_is_the_whole_run_or_refused_with_the_folder_untouched() {
    let cases: u64 = std::env::var("MAILLE_RESUME_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(12);
    let dir = temp_dir("soak");
    let whole = dir.join("whole");
    let o = run(
        &["run", "--quiet"],
        &[&scenario_file(&dir, "s", None), Path::new("--out"), &whole],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let steps = std::fs::read_to_string(whole.join("steps.csv"))
        .unwrap()
        .lines()
        .count() as u64;
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = move |n: u64| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state % n.max(1)
    };
    let (mut identical, mut refused) = (0, 0);
    for k in 0..cases {
        let cut = dir.join(format!("cut{k}"));
        let stop_at = 20 + next(steps.saturating_sub(40));
        let every = 5 + next(60);
        let file = scenario_file(&dir, "s", Some(stop_at));
        let o = run(
            &["run", "--quiet", "--checkpoint-every", &every.to_string()],
            &[&file, Path::new("--out"), &cut],
        );
        assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
        let victim = ["", "checkpoint.bin", "history.csv", "steps.csv"][next(4) as usize];
        if !victim.is_empty() {
            let p = cut.join(victim);
            let mut b = std::fs::read(&p).unwrap();
            let at = next(b.len() as u64) as usize;
            b[at] ^= 1 << next(8);
            std::fs::write(&p, b).unwrap();
        }
        let before = contents(&cut);
        let o = run(&["resume", "--quiet", "--max-steps", "100000000"], &[&cut]);
        if o.status.success() {
            for name in ["history.csv", "steps.csv"] {
                assert!(
                    std::fs::read(whole.join(name)).unwrap()
                        == std::fs::read(cut.join(name)).unwrap(),
                    "case {k} (stop {stop_at}, every {every}, flip in {victim:?}): {name} differs"
                );
            }
            identical += 1;
        } else {
            assert_eq!(o.status.code(), Some(2), "case {k}: {}", stderr(&o));
            assert_eq!(
                contents(&cut),
                before,
                "case {k}: a refused resume changed the folder"
            );
            refused += 1;
        }
    }
    eprintln!(
        "resume soak: {cases} cases, {identical} identical to the whole run, {refused} refused"
    );
    assert!(identical > 0);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A second sweep into a tree another is writing is refused naming the
/// first's process; the first, stopped by a signal, says what it ran.
#[test]
fn a_second_sweep_into_a_busy_tree_is_refused_and_a_stopped_one_counts_what_ran() {
    let dir = temp_dir("busy");
    let plan = dir.join("plan.toml");
    std::fs::write(
        &plan,
        "[scenario]\nname = \"long\"\n[scenario.sheet]\nnodes_per_side = 61\n[scenario.end]\n\
         t_end = 1.0\nstop_on_perforation = false\nstop_on_rebound = false\n\
         [[axes]]\nkey = \"projectiles.0.speed\"\nvalues = [300.0, 400.0, 500.0]\n",
    )
    .unwrap();
    let out = dir.join("out");
    let first = maille()
        .args(["sweep", "--quiet", "--jobs", "1"])
        .arg(&plan)
        .arg("--out")
        .arg(&out)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    while !out.join("sweep.lock").exists() {
        assert!(start.elapsed().as_secs() < 60, "no lock after a minute");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let o = run(&["sweep", "--quiet"], &[&plan, Path::new("--out"), &out]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("in use by maille process"),
        "{}",
        stderr(&o)
    );
    std::thread::sleep(std::time::Duration::from_millis(300));
    Command::new("kill")
        .args(["-INT", &first.id().to_string()])
        .status()
        .unwrap();
    let o = first.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    // One case was in flight: none ran to its end, one was interrupted.
    assert!(
        stderr(&o).contains("0 run now, 1 interrupted"),
        "{}",
        stderr(&o)
    );
    assert!(!out.join("sweep.lock").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// `v50 --json` stopped by a signal prints the search so far as JSON.
#[test]
fn v50_stopped_by_a_signal_prints_the_bracket_so_far() {
    let dir = temp_dir("v50-int");
    let file = dir.join("v.toml");
    // The paper's 105² sheet: about 0.2 s a run, some 25 runs.
    std::fs::write(&file, "name = \"v\"\n").unwrap();
    let child = maille()
        .args([
            "v50",
            "--json",
            "--from",
            "50",
            "--to",
            "900",
            "--resolution",
            "0.01",
        ])
        .arg(&file)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(json["interrupted"], true, "{json}");
    assert!(json["runs"].as_array().is_some(), "{json}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn messages_name_the_attachment_key_and_echo_no_foreign_file() {
    let dir = temp_dir("messages");
    let file = dir.join("att.toml");
    std::fs::write(
        &file,
        "name = \"att\"\nsupports = []\n[sheet]\nnodes_per_side = 11\n[[bodies]]\nkind = \"dynamic\"\n\
         position = [0.0, 0.0, -0.012]\n[bodies.shape]\nkind = \"cuboid\"\n\
         half_extents = [0.04, 0.04, 0.002]\n[[attachments]]\nbody = 0\n[attachments.nodes]\n\
         kind = \"corners\"\nradius = 0.0\n",
    )
    .unwrap();
    let o = run(&["check"], &[&file]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("attachments[0].nodes.radius") && e.contains("line 15"),
        "{e}"
    );
    let plan = dir.join("plan.toml");
    let secret = dir.join("secret.txt");
    std::fs::write(&secret, "root:x:0:0:root:/root:/bin/bash\n").unwrap();
    std::fs::write(
        &plan,
        format!(
            "base = {:?}\n[[axes]]\nkey = \"projectiles.0.speed\"\nvalues = [1.0]\n",
            secret.display().to_string()
        ),
    )
    .unwrap();
    let o = run(&["sweep"], &[&plan, Path::new("--out"), &dir.join("out")]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!stderr(&o).contains("root:x"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}
