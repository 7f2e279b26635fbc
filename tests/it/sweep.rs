//! Sweeps and the ballistic limit: plans expand into the cases they say
//! (product and zip), bad plans are refused before anything runs, naming
//! the axis and key; a case's hash is the same for any key order and
//! changes with any value; shards split the cases without overlap; three
//! shard processes merge to the one-process table; a rerun runs only the
//! missing cases; the bisection's limit lies in a brute-force scan's
//! bracket.

use maille::sweep::{Sweep, ballistic_limit, run_at};
use std::path::Path;
use std::process::Command;
use std::sync::atomic::AtomicBool;

/// The paper's sheet at 15² nodes (its areal mass): runs of a few ms.
const BASE: &str = r#"
name = "small"
[sheet]
nodes_per_side = 15
density = 2700.0
[[supports]]
kind = "edges"
[[projectiles]]
speed = 300.0
"#;

fn plan(axes: &str) -> String {
    format!(
        "[scenario]\n{}\n{axes}",
        BASE.replace("[sheet]", "[scenario.sheet]")
            .replace("[[supports]]", "[[scenario.supports]]")
            .replace("[[projectiles]]", "[[scenario.projectiles]]")
    )
}

fn parse(text: &str) -> maille::Result<Sweep> {
    Sweep::parse(text, Path::new("plan.toml"))
}

#[test]
fn a_plan_expands_to_its_product_or_its_zip() {
    let axes = r#"
[[axes]]
key = "projectiles.0.speed"
from = 100.0
to = 300.0
count = 3
[[axes]]
key = "material.rupture_plastic_strain"
values = [0.02, 0.03]
"#;
    let s = parse(&plan(axes)).unwrap();
    assert_eq!(s.cases.len(), 6);
    // the last axis fastest
    let speeds: Vec<f64> = s
        .cases
        .iter()
        .map(|c| c.scenario.projectiles[0].speed)
        .collect();
    assert_eq!(speeds, [100.0, 100.0, 200.0, 200.0, 300.0, 300.0]);
    assert_eq!(s.cases[1].scenario.material.rupture_plastic_strain, 0.03);
    let zipped = parse(&format!(
        "combine = \"zip\"\n{}",
        plan(&axes.replace("count = 3", "count = 2"))
    ))
    .unwrap();
    assert_eq!(zipped.cases.len(), 2);
    assert_eq!(zipped.cases[1].scenario.projectiles[0].speed, 300.0);
    assert_eq!(
        zipped.cases[1].scenario.material.rupture_plastic_strain,
        0.03
    );
    // a zip of unequal axes is refused, naming the axis
    let e = parse(&format!("combine = \"zip\"\n{}", plan(axes)))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("axes[1]") && e.contains("material.rupture_plastic_strain"),
        "{e}"
    );
    // seeded random samples: the same seed, the same cases
    let random = r#"
[[axes]]
key = "projectiles.0.speed"
random = { distribution = "uniform", low = 250.0, high = 350.0, samples = 4, seed = 7 }
"#;
    let a = parse(&plan(random)).unwrap();
    let b = parse(&plan(random)).unwrap();
    assert_eq!(a.cases.len(), 4);
    for (x, y) in a.cases.iter().zip(&b.cases) {
        assert_eq!(x.hash, y.hash);
        let v = x.scenario.projectiles[0].speed;
        assert!((250.0..350.0).contains(&v), "{v}");
    }
}

#[test]
fn bad_plans_are_refused_before_anything_runs() {
    let refused = |axes: &str, words: &[&str]| {
        let e = parse(&plan(axes)).unwrap_err().to_string();
        for w in words {
            assert!(e.contains(w), "`{w}` not in: {e}");
        }
    };
    refused(
        "[[axes]]\nkey = \"projectiles.0.sped\"\nvalues = [1.0]",
        &["case 0", "projectiles.0.sped", "unknown field `sped`"],
    );
    refused(
        "[[axes]]\nkey = \"projectile.0.speed\"\nvalues = [1.0]",
        &["axes[0].key", "no `projectile`"],
    );
    refused(
        "[[axes]]\nkey = \"projectiles.0.speed\"\nvalues = []",
        &["axes[0]", "at least one value"],
    );
    refused(
        "[[axes]]\nkey = \"projectiles.0.speed\"\nfrom = 3.0\nto = 1.0\nstep = 1.0",
        &["axes[0]", "from"],
    );
    refused(
        "[[axes]]\nkey = \"projectiles.0.speed\"\nvalues = [300.0, -5.0]",
        &["case 1", "projectiles.0.speed = -5.0"],
    );
    let e = parse(&plan("")).unwrap_err().to_string();
    assert!(e.contains("axes"), "{e}");
}

#[test]
fn a_case_hash_ignores_key_order_and_follows_every_value() {
    let axes = "[[axes]]\nkey = \"projectiles.0.speed\"\nvalues = [300.0, 301.0]";
    let a = parse(&plan(axes)).unwrap();
    // the same scenario with its keys in another order
    let reordered = "[[axes]]\nkey = \"projectiles.0.speed\"\nvalues = [300.0, 301.0]\n[[scenario.projectiles]]\nspeed = 1.0\n\
         [[scenario.supports]]\nkind = \"edges\"\n[scenario.sheet]\ndensity = 2700.0\nnodes_per_side = 15\n[scenario]\nname = \"small\"\n".to_string();
    let b = parse(&reordered).unwrap();
    assert_eq!(a.cases[0].hash, b.cases[0].hash);
    assert_eq!(a.cases[1].hash, b.cases[1].hash);
    assert_ne!(a.cases[0].hash, a.cases[1].hash);
    assert_eq!(a.cases[0].hash.len(), 16);
}

#[test]
fn shards_split_the_cases_without_overlap() {
    let s = parse(&plan(
        "[[axes]]\nkey = \"projectiles.0.speed\"\nfrom = 100.0\nto = 1100.0\nstep = 100.0",
    ))
    .unwrap();
    assert_eq!(s.cases.len(), 11);
    let mut seen: Vec<usize> = (0..3)
        .flat_map(|i| s.shard(i, 3).map(|c| c.index).collect::<Vec<_>>())
        .collect();
    seen.sort();
    assert_eq!(seen, (0..11).collect::<Vec<_>>());
    assert_eq!(s.shard(1, 3).count(), 4);
}

fn maille() -> Command {
    Command::new(env!("CARGO_BIN_EXE_maille"))
}

/// The results without the wall time (the one field that may differ).
fn table(dir: &Path) -> Vec<Vec<String>> {
    let mut r = csv::Reader::from_path(dir.join("results.csv")).unwrap();
    let headers = r.headers().unwrap().clone();
    let wall = headers.iter().position(|h| h == "wall_time_s").unwrap();
    r.records()
        .map(|rec| {
            rec.unwrap()
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != wall)
                .map(|(_, v)| v.to_string())
                .collect()
        })
        .collect()
}

#[test]
fn three_shards_merge_to_the_one_process_table_and_a_rerun_runs_only_what_is_missing() {
    let tmp = std::env::temp_dir().join(format!("maille-sweep-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).unwrap();
    let plan_path = tmp.join("plan.toml");
    std::fs::write(
        &plan_path,
        plan("[[axes]]\nkey = \"projectiles.0.speed\"\nvalues = [150.0, 250.0, 350.0, 450.0, 550.0]\n[[axes]]\nkey = \"supports.0\"\nvalues = [{ kind = \"edges\" }, { kind = \"corners\", radius = 2.7e-3 }]"),
    )
    .unwrap();
    // `maille sweep PLAN --out DIR ARGS…`
    let sweep = |out: &Path, args: &[&str]| {
        maille()
            .arg("sweep")
            .arg(&plan_path)
            .arg("--out")
            .arg(out)
            .args(args)
            .output()
            .unwrap()
    };
    let one = tmp.join("one");
    assert!(sweep(&one, &["--quiet"]).status.success());
    let sharded = tmp.join("sharded");
    for i in 0..3 {
        let shard = format!("{i}/3");
        let ok = sweep(&sharded, &["--quiet", "--jobs", "1", "--shard", &shard]);
        assert!(ok.status.success());
    }
    assert!(sweep(&sharded, &["--merge", "--quiet"]).status.success());
    let a = table(&one);
    assert_eq!(a.len(), 10);
    assert_eq!(
        a,
        table(&sharded),
        "the merged shards differ from the one-process run"
    );

    // Resumption: one case's summary gone, a rerun runs that one only.
    let case = std::fs::read_dir(one.join("cases"))
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    std::fs::remove_file(case.join("summary.json")).unwrap();
    let rerun = sweep(&one, &["--quiet"]);
    let said = String::from_utf8_lossy(&rerun.stderr);
    assert!(
        said.contains("1 run now, 0 interrupted, 9 already complete"),
        "{said}"
    );
    assert_eq!(table(&one), a);

    // A bad shard is refused with exit 2.
    let bad = sweep(&one, &["--shard", "3/3"]);
    assert_eq!(bad.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&tmp);
}

/// The bisection's limit (to 2 m/s) lies inside the bracket of a
/// brute-force scan of the same scenario at 5 m/s steps: the slowest
/// speed through and the fastest below it not through.
#[test]
fn the_bisection_s_limit_lies_in_a_brute_force_scan_s_bracket() {
    let base = maille::scenario::parse(BASE, Path::new("base.toml")).unwrap();
    let scan: Vec<(f64, bool)> = (0..=16)
        .map(|k| {
            let v = 130.0 + 5.0 * k as f64;
            (
                v,
                run_at(&base, v, &AtomicBool::new(false)).unwrap().through,
            )
        })
        .collect();
    let first = scan
        .iter()
        .position(|s| s.1)
        .expect("the scan never went through");
    assert!(
        first > 0,
        "the scan went through at its lowest speed: {scan:?}"
    );
    let (lo, hi) = (scan[first - 1].0, scan[first].0);
    let limit =
        ballistic_limit(&base, 40.0, 600.0, 2.0, 4, &AtomicBool::new(false), |_| {}).unwrap();
    assert!(!limit.interrupted);
    assert!(
        lo <= limit.v50_m_s && limit.v50_m_s <= hi,
        "bisection {} m/s, scan bracket {lo}..{hi} m/s: {scan:?}",
        limit.v50_m_s
    );
    assert!(limit.bracket_m_s.1 - limit.bracket_m_s.0 <= 2.0);
    // the fit over the runs through: its limit near the bisection's
    let fit = limit.fit.expect("a fit");
    assert!((fit.v_bl_m_s - limit.v50_m_s).abs() < 10.0, "{fit:?}");
    eprintln!(
        "15² sheet: V50 {:.2} m/s by bisection ({} runs), scan bracket {lo}..{hi} m/s",
        limit.v50_m_s,
        limit.runs.len()
    );
}

/// The shipped plans read; the readings plan is what README says: the
/// six paper cases under each reading, every reading one choice away from
/// the default case.
#[test]
fn the_shipped_plans_read_and_each_reading_changes_one_choice() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("scenarios/sweeps");
    let speeds = Sweep::load(&root.join("speed-by-support.toml")).unwrap();
    assert_eq!(speeds.cases.len(), 16);
    let readings = Sweep::load(&root.join("readings.toml")).unwrap();
    assert_eq!(readings.cases.len(), 72);
    let json = |s: &maille::scenario::Scenario| serde_json::to_value(s).unwrap();
    for case in &readings.cases {
        let s = &case.scenario;
        let default = maille::scenario::Scenario::paper(
            if s.supports[0].label() == "edges" {
                maille::scenario::SupportCase::Edges
            } else {
                maille::scenario::SupportCase::Corners
            },
            s.projectiles[0].speed,
        );
        let (a, b) = (json(s), json(&default));
        let mut changed = Vec::new();
        for (section, value) in a.as_object().unwrap() {
            if section == "name" {
                continue;
            }
            if let (Some(x), Some(y)) = (value.as_object(), b[section].as_object()) {
                for (k, v) in x {
                    if y.get(k) != Some(v) {
                        changed.push(format!("{section}.{k}"));
                    }
                }
            } else if *value != b[section] {
                changed.push(section.clone());
            }
        }
        // θ0 is one choice written in two keys: the nodes' start and the
        // material's reference.
        if changed == ["material.initial_temperature", "sheet.temperature"] {
            assert_eq!(s.name, "theta0 = 293.15 K");
            changed.truncate(1);
        }
        assert!(changed.len() <= 1, "{}: {changed:?}", s.name);
        assert_eq!(
            changed.is_empty(),
            s.name == "default",
            "{}: {changed:?}",
            s.name
        );
    }
}

/// A sweep over a key of the second of two `[[sheets]]`: every case
/// writes its row (the summary's `sheets` column is always there), each
/// with both sheets' entries, and the patch's place changes the impact
/// (the sphere's end speed differs).
#[test]
fn a_sweep_over_one_of_several_sheets_writes_every_row() {
    let tmp = std::env::temp_dir().join(format!("maille-sweep-sheets-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).unwrap();
    let plan_path = tmp.join("plan.toml");
    std::fs::write(
        &plan_path,
        r#"
[scenario]
name = "sheets"
[[scenario.sheets]]
grid = { nodes_per_side = 15, side = 0.0105 }
[[scenario.sheets]]
grid = { nodes_per_side = 9, side = 0.006 }
supports = []
[[scenario.projectiles]]
speed = 300.0
[scenario.end]
t_end = 20e-6
stop_on_perforation = false
[[axes]]
key = "sheets.1.centre"
values = [[0.0, 0.0, 1e-3], [0.0, 0.0, 2e-3]]
"#,
    )
    .unwrap();
    let out = tmp.join("out");
    let run = maille()
        .arg("sweep")
        .arg(&plan_path)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let rows = table(&out);
    assert_eq!(rows.len(), 2);
    let mut r = csv::Reader::from_path(out.join("results.csv")).unwrap();
    let headers = r.headers().unwrap().clone();
    let at = |name: &str| headers.iter().position(|h| h == name).unwrap();
    let (sheets, speed) = (at("sheets"), at("final_velocity_m_s"));
    let records: Vec<csv::StringRecord> = r.records().map(|rec| rec.unwrap()).collect();
    let parts: Vec<serde_json::Value> = records
        .iter()
        .map(|rec| serde_json::from_str(&rec[sheets]).unwrap())
        .collect();
    for p in &parts {
        let p = p.as_array().unwrap();
        assert_eq!(p.len(), 2);
        assert_eq!(p[1]["nodes"], 81);
    }
    assert_ne!(records[0][speed], records[1][speed]);
    let _ = std::fs::remove_dir_all(&tmp);
}
