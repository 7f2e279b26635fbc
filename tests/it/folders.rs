//! A run's folder cannot be mixed up: one run at a time holds it (a second
//! is refused naming the first's process), it is marked in progress until
//! its summary is written, an earlier run's files are cleared first, any
//! signal ends a run with its summary, and `steps.csv` streams.

#![cfg(unix)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use std::time::{Duration, Instant};

fn maille() -> Command {
    Command::new(env!("CARGO_BIN_EXE_maille"))
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("maille-folders-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A run into `out` that would take hours, started in the background, once
/// its history has a few rows.
fn long_run(dir: &Path, out: &Path) -> Child {
    let file = dir.join("long.toml");
    std::fs::write(
        &file,
        "name = \"long\"\n[sheet]\nnodes_per_side = 41\n[end]\nt_end = 1.0\n\
         stop_on_perforation = false\nstop_on_rebound = false\n",
    )
    .unwrap();
    let child = maille()
        .arg("run")
        .arg(&file)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let history = out.join("history.csv");
    let start = Instant::now();
    // Its own history: the folder claimed (and an earlier run's cleared).
    while !out.join("in-progress.lock").exists()
        || std::fs::read_to_string(&history).map_or(0, |t| t.lines().count()) < 5
    {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no history after a minute"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    child
}

fn signal(child: &Child, name: &str) {
    let ok = Command::new("kill")
        .args([&format!("-{name}"), &child.id().to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn a_second_run_into_a_busy_folder_is_refused_naming_the_first() {
    let dir = temp_dir("busy");
    let out = dir.join("out");
    let mut first = long_run(&dir, &out);
    let second = maille()
        .args([
            "run",
            "--supports",
            "edges",
            "--nodes",
            "21",
            "--quiet",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(second.status.code(), Some(2));
    let err = String::from_utf8_lossy(&second.stderr);
    assert!(
        err.contains(&first.id().to_string()) && err.contains("in use"),
        "{err}"
    );
    // The first run goes on, its history untouched by the second.
    assert!(out.join("in-progress.lock").exists());
    signal(&first, "INT");
    assert_eq!(first.wait().unwrap().code(), Some(130));
    assert_eq!(summary(&out)["name"], "long");
    assert!(!out.join("in-progress.lock").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sigterm_and_sighup_end_a_run_with_its_summary_and_steps_stream() {
    for name in ["TERM", "HUP"] {
        let dir = temp_dir(&format!("sig{name}"));
        let out = dir.join("out");
        let mut child = long_run(&dir, &out);
        // steps.csv is written as the run goes, not held to the end.
        let steps = std::fs::read_to_string(out.join("steps.csv")).unwrap();
        assert!(steps.lines().count() > 5, "{name}: steps.csv not streamed");
        signal(&child, name);
        assert_eq!(child.wait().unwrap().code(), Some(130), "{name}");
        let s = summary(&out);
        assert_eq!(s["status"], "interrupted", "{name}");
        assert!(!out.join("in-progress.lock").exists(), "{name}");
        let rows = std::fs::read_to_string(out.join("steps.csv"))
            .unwrap()
            .lines()
            .count()
            - 1;
        assert_eq!(
            rows as u64,
            s["steps"].as_u64().unwrap(),
            "{name}: one row a step"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn a_killed_run_leaves_its_folder_marked_and_a_rerun_clears_it() {
    let dir = temp_dir("killed");
    let out = dir.join("out");
    // A finished run's files, then a re-run killed outright.
    let done = maille()
        .args([
            "run",
            "--supports",
            "edges",
            "--nodes",
            "21",
            "--t-end",
            "2e-6",
            "--quiet",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(
        done.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let mut child = long_run(&dir, &out);
    signal(&child, "KILL");
    let _ = child.wait();
    // The old summary is gone, the folder says it is incomplete.
    assert!(out.join("in-progress.lock").exists());
    assert!(
        !out.join("summary.json").exists(),
        "an old summary beside a new history"
    );
    // A re-run takes the stale lock over and clears the old outputs only.
    let again = maille()
        .args([
            "run",
            "--supports",
            "edges",
            "--nodes",
            "21",
            "--t-end",
            "2e-6",
            "--quiet",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(
        again.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    assert!(!out.join("in-progress.lock").exists());
    assert_eq!(summary(&out)["status"], "complete");
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_signal_during_set_up_ends_the_process_at_once() {
    // `maille accuracy` runs about 20 s of studies and never claims a run
    // folder: Ctrl-C must still end it, now. (Not `--smooth-only`: that
    // takes 0.3 s now, and finished before the signal came.)
    let dir = temp_dir("setup");
    let mut child = maille()
        .args(["accuracy", "--out"])
        .arg(dir.join("acc"))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(300));
    signal(&child, "INT");
    let start = Instant::now();
    let status = child.wait().unwrap();
    assert!(start.elapsed() < Duration::from_secs(5));
    assert_eq!(status.code(), Some(130));
    let _ = std::fs::remove_dir_all(&dir);
}

/// A run killed with SIGKILL mid-way and resumed from its checkpoint
/// leaves the folder the uninterrupted run leaves: history and steps equal
/// byte for byte, the summary equal in every field but the wall time.
#[test]
fn a_killed_run_resumed_from_its_checkpoint_ends_as_if_never_stopped() {
    let dir = temp_dir("resume");
    let file = dir.join("resume.toml");
    std::fs::write(
        &file,
        "name = \"resume\"\n[sheet]\nnodes_per_side = 41\nside = 0.03\n[end]\nt_end = 2e-3\n\
         stop_on_perforation = false\nstop_on_rebound = false\n",
    )
    .unwrap();
    let (whole, cut) = (dir.join("whole"), dir.join("cut"));
    let status = maille()
        .args(["run", "--quiet", "--checkpoint-every", "500"])
        .arg(&file)
        .arg("--out")
        .arg(&whole)
        .stdout(std::process::Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    assert!(
        !whole.join("checkpoint.bin").exists(),
        "a finished run keeps no checkpoint"
    );

    let mut child = maille()
        .args(["run", "--quiet", "--checkpoint-every", "500"])
        .arg(&file)
        .arg("--out")
        .arg(&cut)
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while !cut.join("checkpoint.bin").exists() {
        assert!(start.elapsed() < Duration::from_secs(60), "no checkpoint");
        std::thread::sleep(Duration::from_millis(5));
    }
    // Past the first checkpoint, by a little.
    std::thread::sleep(Duration::from_millis(30));
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(
        !cut.join("summary.json").exists(),
        "the killed run ended on its own; make it longer"
    );

    let out = maille()
        .args(["resume", "--quiet"])
        .arg(&cut)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for name in ["history.csv", "steps.csv"] {
        let (a, b) = (
            std::fs::read(whole.join(name)).unwrap(),
            std::fs::read(cut.join(name)).unwrap(),
        );
        assert!(
            a == b,
            "{name} differs ({} against {} bytes)",
            a.len(),
            b.len()
        );
    }
    let summary = |d: &Path| {
        let mut v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap())
                .unwrap();
        v["wall_time_s"] = serde_json::Value::Null;
        v
    };
    assert_eq!(summary(&whole), summary(&cut));
    assert!(!cut.join("checkpoint.bin").exists());
    assert!(!cut.join("in-progress.lock").exists());

    // Nothing to resume in a finished run's folder.
    let out = maille().arg("resume").arg(&whole).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    assert!(String::from_utf8_lossy(&out.stderr).contains("checkpoint.bin"));
    let _ = std::fs::remove_dir_all(&dir);
}
