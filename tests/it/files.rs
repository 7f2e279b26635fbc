//! Files in and out: every bad scenario is refused with status 2 and a
//! message naming the key (and its line); every shipped scenario reads back
//! to itself; pictures and ParaView series decode to what was simulated; a
//! stopped run leaves a readable history and a summary that says so.

use maille::material::ModelSwitches;
use maille::output::plot::{MapView, heat_colour, temperature_map_png};
use maille::output::vtk::VtkSeries;
use maille::scenario::{
    PAPER_FILES, Scenario, SupportCase, Supports, TEMPLATE, paper_cases, parse, to_toml,
};
use maille::simulation::Simulation;
use std::path::{Path, PathBuf};
use std::process::Command;

fn maille() -> Command {
    Command::new(env!("CARGO_BIN_EXE_maille"))
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("maille-files-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `maille check` on `text`, written to `dir/name.toml`: its exit status
/// and standard error.
fn check(dir: &Path, name: &str, text: &str) -> (Option<i32>, String) {
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    let out = maille().arg("check").arg(&path).output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn every_bad_scenario_is_refused_naming_its_key_and_line() {
    let dir = temp_dir("bad");
    std::fs::write(dir.join("empty.json"), r#"{"nodes": [], "links": []}"#).unwrap();
    std::fs::write(
        dir.join("missing.json"),
        r#"{"nodes": [{"position": [0, 0, 0]}, {"position": [0.001, 0, 0]}], "links": [{"a": 0, "b": 5}]}"#,
    )
    .unwrap();
    // (file name, text, words the message must hold, line it must name)
    let cases: &[(&str, &str, &[&str], Option<usize>)] = &[
        (
            "unknown_key",
            "name = \"x\"\n[sheet]\nnodes_per_sidee = 5\n",
            &["nodes_per_sidee", "unknown field", "nodes_per_side"],
            Some(3),
        ),
        (
            "unknown_top",
            "nme = \"x\"\n",
            &["nme", "unknown field"],
            Some(1),
        ),
        (
            "wrong_type",
            "[sheet]\nnodes_per_side = \"many\"\n",
            &["nodes_per_side", "invalid type"],
            Some(2),
        ),
        ("syntax", "[sheet\n", &["sheet"], Some(1)),
        (
            "negative_mass",
            "[sheet]\nnode_mass = -1.0\n",
            &["sheet.node_mass", "above 0"],
            Some(2),
        ),
        (
            "zero_side",
            "[sheet]\nside = 0.0\n",
            &["sheet.side", "from 1e-9 to 1e3"],
            Some(2),
        ),
        (
            "one_node",
            "[sheet]\nnodes_per_side = 1\n",
            &["sheet.nodes_per_side", "from 2"],
            Some(2),
        ),
        (
            "nan",
            "[sheet]\nthickness = nan\n",
            &["sheet.thickness", "NaN"],
            Some(2),
        ),
        (
            "infinite",
            "[material]\nyield_stress = inf\n",
            &["material.yield_stress", "finite"],
            Some(2),
        ),
        (
            "modulus",
            "[material]\nyoungs_modulus = -70e9\n",
            &["material.youngs_modulus", "greater than zero"],
            Some(2),
        ),
        (
            "rupture_strain",
            "[material]\nrupture_plastic_strain = 0.0\n",
            &["material.rupture_plastic_strain"],
            Some(2),
        ),
        (
            "projectile_mass",
            "[[projectiles]]\nmass = 0.0\n",
            &["projectiles[0].mass"],
            Some(2),
        ),
        (
            "speed",
            "[[projectiles]]\nspeed = 0.0\n",
            &["projectiles[0].speed", "greater than zero"],
            Some(2),
        ),
        (
            "radius",
            "[[projectiles]]\n[projectiles.shape]\nkind = \"ball\"\nradius = -1e-3\n",
            &["projectiles[0].shape.radius"],
            Some(4),
        ),
        (
            "second_projectile",
            "[[projectiles]]\n[[projectiles]]\nmass = -2.0\n",
            &["projectiles[1].mass"],
            Some(3),
        ),
        (
            "inside",
            "[[projectiles]]\nposition = [0.0, 0.0, 0.0]\n",
            &["projectiles[0].position", "inside the projectile"],
            Some(2),
        ),
        (
            "corner_radius",
            "[[supports]]\nkind = \"corners\"\nradius = 0.0\n",
            &["supports[0].radius"],
            Some(3),
        ),
        (
            "empty_selection",
            "[[supports]]\nkind = \"nodes\"\nname = \"pins\"\nindices = []\n",
            &["supports", "pins", "picks no node"],
            Some(1),
        ),
        (
            "missing_node",
            "[[supports]]\nkind = \"nodes\"\nname = \"pins\"\nindices = [1000000]\n",
            &["supports[0].indices", "1000000"],
            Some(4),
        ),
        (
            "unknown_integrator",
            "[integrator]\nkind = \"rk4\"\n",
            &["rk4", "central-difference"],
            Some(2),
        ),
        (
            "safety",
            "[time_step.stable]\nsafety = -1\n",
            &["time_step.stable.safety", "(0, 100]"],
            Some(2),
        ),
        (
            "fixed_too_large",
            "time_step = { fixed = 1e-5 }\n",
            &["time_step.fixed", "critical step"],
            Some(1),
        ),
        ("t_end", "[end]\nt_end = 0.0\n", &["end.t_end"], Some(2)),
        (
            "contact",
            "[contact]\nmax_iterations = 0\n",
            &["contact.max_iterations"],
            Some(2),
        ),
        (
            "empty_network",
            "network_file = \"empty.json\"\n",
            &["empty.json", "no nodes"],
            None,
        ),
        (
            "missing_node_file",
            "network_file = \"missing.json\"\n",
            &["missing.json", "node 5", "only 2 nodes"],
            None,
        ),
        (
            "no_network_file",
            "network_file = \"nothere.json\"\n",
            &["nothere.json", "cannot read"],
            None,
        ),
    ];
    for (name, text, words, line) in cases {
        let (code, err) = check(&dir, name, text);
        assert_eq!(code, Some(2), "{name}: exit status; stderr: {err}");
        assert!(err.starts_with("maille: error: "), "{name}: {err}");
        assert!(!err.contains("panicked"), "{name}: {err}");
        for w in *words {
            assert!(err.contains(w), "{name}: message lacks `{w}`: {err}");
        }
        if let Some(l) = line {
            assert!(
                err.contains(&format!("line {l},")),
                "{name}: message lacks line {l}: {err}"
            );
        }
    }
    // A file that does not exist, and a good one.
    let out = maille()
        .arg("check")
        .arg(dir.join("absent.toml"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("absent.toml"));
    let (code, err) = check(&dir, "good", "[sheet]\nnodes_per_side = 11\n");
    assert_eq!(code, Some(0), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn shipped_scenarios_and_the_template_read_back_to_themselves() {
    let mut texts: Vec<(&str, &str)> = PAPER_FILES.to_vec();
    texts.push(("template.toml", TEMPLATE));
    for (name, text) in texts {
        let s = parse(text, Path::new(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        let again = parse(&to_toml(&s), Path::new(name))
            .unwrap_or_else(|e| panic!("{name} written out: {e}"));
        assert_eq!(s, again, "{name} does not survive a round trip");
    }
    // `--print-resolved` writes what `check` resolved, and it reads back.
    let file = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("scenarios/corners-400.toml");
    let out = maille()
        .arg("run")
        .arg(&file)
        .args(["--nodes", "31", "--print-resolved"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let printed = parse(
        &String::from_utf8(out.stdout).unwrap(),
        Path::new("printed.toml"),
    )
    .unwrap();
    let mut expected = maille::scenario::load(&file).unwrap();
    expected.sheet.nodes_per_side = 31;
    assert_eq!(printed, expected);
    // The template is the defaults, and the defaults are the paper's edge
    // case at 600 m/s with the sheet's self contact on, which the paper's
    // model leaves out.
    let template = parse(TEMPLATE, Path::new("template.toml")).unwrap();
    assert_eq!(template, Scenario::default());
    assert_eq!(
        Scenario {
            switches: ModelSwitches::paper(),
            ..template
        },
        Scenario::paper(SupportCase::Edges, 600.0)
    );
    // The six files on disk are the six presets, and each is the default
    // scenario with only its supports, speed and name changed.
    let cases = paper_cases();
    assert_eq!(cases.len(), 6);
    for (case, (file, _)) in cases.iter().zip(PAPER_FILES) {
        let disk = maille::scenario::load(
            &Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("..")
                .join("scenarios")
                .join(file),
        )
        .unwrap();
        assert_eq!(&disk, case, "{file}");
        let mut expected = Scenario {
            name: file.trim_end_matches(".toml").to_string(),
            switches: ModelSwitches::paper(),
            ..Scenario::default()
        };
        let (supports, speed) = expected.name.split_once('-').unwrap();
        expected.supports = vec![match supports {
            "corners" => Supports::Corners { radius: 2.7e-3 },
            _ => Supports::Edges {},
        }];
        expected.projectiles[0].speed = speed.parse().unwrap();
        assert_eq!(case, &expected, "{file}");
        // The files and the presets built in code (no TOML needed) agree.
        let case_kind = if supports == "corners" {
            SupportCase::Corners
        } else {
            SupportCase::Edges
        };
        assert_eq!(
            case,
            &Scenario::paper(case_kind, speed.parse().unwrap()),
            "{file}"
        );
    }
}

/// A small edge-supported sheet run until its first rupture.
fn small_run(nodes: usize) -> Simulation {
    let mut s = Scenario::paper(SupportCase::Edges, 600.0);
    s.sheet.nodes_per_side = nodes;
    let mut sim = Simulation::new(&s).unwrap();
    while sim.sheet().totals().broken_links == 0 && sim.outcome().is_none() {
        sim.step().unwrap();
    }
    sim
}

#[test]
fn temperature_map_colours_the_hottest_node_at_the_top_of_the_scale() {
    let sim = small_run(21);
    let snapshot = sim
        .snapshot()
        .expect("a snapshot before the first rupture")
        .clone();
    assert!(
        snapshot.intact.iter().all(|&ok| ok),
        "taken before the first rupture"
    );
    let (t_min, t_max) = snapshot
        .temperatures
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    assert!(
        t_max > t_min + 1.0,
        "the sheet has heated: {t_min}..{t_max}"
    );
    let dir = temp_dir("map");
    for (view, file) in [(MapView::Top, "top.png"), (MapView::Oblique, "oblique.png")] {
        let path = dir.join(file);
        let info = temperature_map_png(
            &path,
            "test",
            sim.sheet().network(),
            &snapshot,
            view,
            (500, 400),
        )
        .unwrap();
        assert_eq!((info.min_k, info.max_k), (t_min, t_max));
        let decoder =
            png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap()));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let frame = reader.next_frame(&mut buf).unwrap();
        assert_eq!((frame.width, frame.height), (500, 400));
        let channels = frame.line_size / frame.width as usize;
        let pixel = |x: i32, y: i32| {
            let at = y as usize * frame.line_size + x as usize * channels;
            (buf[at], buf[at + 1], buf[at + 2])
        };
        if view == MapView::Top {
            let (x, y) = info.hottest_pixel;
            let hot = heat_colour(1.0);
            assert_eq!(
                pixel(x, y),
                (hot.0, hot.1, hot.2),
                "hottest cell at {x},{y}"
            );
        }
        // Not blank: many colours of the scale are drawn.
        let mut colours = std::collections::HashSet::new();
        for y in 0..frame.height as i32 {
            for x in 0..frame.width as i32 {
                colours.insert(pixel(x, y));
            }
        }
        assert!(colours.len() > 20, "{file}: {} colours", colours.len());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn vtk_series_reads_back_as_the_simulated_sheet() {
    use vtkio::model::{Attribute, DataSet, IOBuffer, Piece, VertexNumbers};
    let mut sim = small_run(11);
    for _ in 0..5 {
        sim.step().unwrap();
    }
    let dir = temp_dir("vtk");
    let mut series = VtkSeries::new(&dir).unwrap();
    series.write(sim.sheet(), &sim.projectiles()).unwrap();
    sim.step().unwrap();
    series.write(sim.sheet(), &sim.projectiles()).unwrap();
    assert_eq!(series.len(), 2);
    let vtk = vtkio::Vtk::import(dir.join("sheet_000001.vtp")).unwrap();
    let DataSet::PolyData { pieces, .. } = vtk.data else {
        panic!("PolyData")
    };
    let Piece::Inline(piece) = &pieces[0] else {
        panic!("inline piece")
    };
    let nodes = sim.sheet().network().nodes();
    let links = sim.sheet().network().links();
    let IOBuffer::F64(points) = &piece.points else {
        panic!("f64 points")
    };
    assert_eq!(points.len(), 3 * nodes.len());
    for (i, p) in nodes.positions().iter().enumerate() {
        assert_eq!(&points[3 * i..3 * i + 3], &p.to_array()[..]);
    }
    let Some(VertexNumbers::XML { connectivity, .. }) = &piece.lines else {
        panic!("lines")
    };
    assert_eq!(connectivity.len(), 2 * links.len());
    let scalars = |list: &[Attribute], name: &str| -> Vec<f64> {
        let a = list
            .iter()
            .find(|a| matches!(a, Attribute::DataArray(d) if d.name == name))
            .unwrap_or_else(|| panic!("{name}"));
        let Attribute::DataArray(d) = a else {
            unreachable!()
        };
        d.data.clone().cast_into::<f64>().unwrap()
    };
    assert_eq!(
        scalars(&piece.data.point, "temperature"),
        nodes.temperatures()
    );
    assert_eq!(
        scalars(&piece.data.cell, "plastic_strain"),
        links.plastic_strains()
    );
    let intact = scalars(&piece.data.cell, "intact");
    let broken = intact.iter().filter(|&&v| v == 0.0).count();
    assert_eq!(broken, links.broken_count());
    assert!(broken > 0, "run past the first rupture");
    // A stressed link's Cauchy stress is positive, a broken link's zero.
    let stress = scalars(&piece.data.cell, "stress");
    assert!(
        stress
            .iter()
            .zip(&intact)
            .all(|(s, &ok)| ok == 1.0 || *s == 0.0)
    );
    assert!(stress.iter().any(|&s| s > 1e8), "some link above 100 MPa");
    // The collection lists both files with increasing times.
    let pvd = std::fs::read_to_string(dir.join("sheet.pvd")).unwrap();
    assert!(pvd.starts_with("<?xml") && pvd.trim_end().ends_with("</VTKFile>"));
    assert_eq!(pvd.matches("<DataSet ").count(), 2);
    let times: Vec<f64> = pvd
        .split("timestep=\"")
        .skip(1)
        .map(|s| s.split('"').next().unwrap().parse().unwrap())
        .collect();
    assert!(times[1] > times[0], "{times:?}");
    assert!(
        std::fs::metadata(dir.join("projectiles_000001.vtp"))
            .unwrap()
            .len()
            > 0
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every row of a history CSV has the header's number of fields, all numbers.
fn assert_readable_csv(path: &Path) -> usize {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let fields = lines.next().unwrap().split(',').count();
    let mut rows = 0;
    for line in lines {
        let values: Vec<&str> = line.split(',').collect();
        assert_eq!(values.len(), fields, "{line}");
        for v in values {
            assert!(v.parse::<f64>().is_ok(), "`{v}` in {line}");
        }
        rows += 1;
    }
    rows
}

#[test]
fn a_step_limit_stops_the_run_leaving_its_files() {
    let dir = temp_dir("limit");
    let file = dir.join("short.toml");
    std::fs::write(&file, "name = \"short\"\n[sheet]\nnodes_per_side = 21\n[end]\nmax_steps = 40\n[output]\nvtk_every = 10\npictures = true\n").unwrap();
    let out = maille()
        .arg("run")
        .arg(&file)
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("end.max_steps") && err.contains("interrupted"),
        "{err}"
    );
    let run = dir.join("out");
    assert!(assert_readable_csv(&run.join("history.csv")) > 3);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "interrupted");
    assert_eq!(summary["steps"], 40);
    assert!(summary["reason"].as_str().unwrap().contains("40 steps"));
    // Steps 0, 10, 20, 30, 40 and the final state.
    let pvd = std::fs::read_to_string(run.join("vtk").join("sheet.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet ").count(), 6, "{pvd}");
    for picture in [
        "velocity.png",
        "temperature.png",
        "map_top.png",
        "map_oblique.png",
    ] {
        assert!(
            std::fs::metadata(run.join(picture)).unwrap().len() > 1000,
            "{picture}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[cfg(unix)]
#[test]
fn ctrl_c_stops_the_run_leaving_a_readable_history() {
    let dir = temp_dir("sigint");
    let file = dir.join("long.toml");
    // A run that would take hours: nothing stops it but the signal.
    std::fs::write(
        &file,
        "name = \"long\"\n[sheet]\nnodes_per_side = 41\n[end]\nt_end = 1.0\nstop_on_perforation = false\nstop_on_rebound = false\n",
    )
    .unwrap();
    let run = dir.join("out");
    let mut child = maille()
        .arg("run")
        .arg(&file)
        .arg("--out")
        .arg(&run)
        .arg("--quiet")
        .spawn()
        .unwrap();
    let history = run.join("history.csv");
    let start = std::time::Instant::now();
    while std::fs::read_to_string(&history).map_or(0, |t| t.lines().count()) < 5 {
        assert!(start.elapsed().as_secs() < 60, "no history after a minute");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let killed = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130));
    assert!(assert_readable_csv(&history) >= 4);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "interrupted");
    assert!(summary["reason"].as_str().unwrap().contains("Ctrl-C"));
    assert!(
        !run.join("in-progress.lock").exists(),
        "the lock outlived the run"
    );
    assert!(summary["final_velocity_m_s"].as_f64().unwrap().is_finite());
    let _ = std::fs::remove_dir_all(&dir);
}

/// The key is found where toml says it is: a dotted key at the top level,
/// a quoted key, a key inside a multi-line inline table.
#[test]
fn errors_point_at_dotted_quoted_and_inline_keys() {
    for (text, at) in [
        ("name = \"d\"\nsheet.node_mass = -1\n", "line 2, column 19"),
        (
            "name = \"d\"\n[sheet]\n\"node_mass\" = -1\n",
            "line 3, column 15",
        ),
        (
            "name = \"d\"\n[[projectiles]]\nshape = {\n  kind = \"ball\",\n  radius = -3.0,\n}\n",
            "line 5, column 12",
        ),
    ] {
        let e = parse(text, Path::new("d.toml")).unwrap_err().to_string();
        assert!(e.contains(at), "{text}: {e}");
    }
}

/// The shipped scene files (`scenarios/scenes/`) read and build.
#[test]
fn the_shipped_scenes_build() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("scenarios/scenes");
    let mut count = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let scenario = maille::scenario::load(&path).unwrap();
        Simulation::new(&scenario).unwrap();
        count += 1;
    }
    assert!(count >= 1);
}

/// The studies' tables are CSV by the `csv` crate: a case name holding a
/// comma and a quote reads back as one field, every row as long as the
/// header.
#[test]
fn study_tables_are_csv_that_reads_back() {
    use maille_cli::studies::step_choice::{StepChoiceReport, StepChoiceRow, StepChoiceSettings};
    let row = StepChoiceRow {
        case: "edges, \"600\"".into(),
        safety: 0.4,
        steps: 12,
        wall_s: 0.5,
        final_velocity_m_s: 440.1,
        final_velocity_error: 1e-5,
        first_rupture_s: None,
        first_rupture_error_steps: Some(0.5),
        broken_links: 44,
        broken_links_error: -1,
        max_temperature_k: 480.2,
        max_temperature_error_k: 0.1,
        ledger_error: 1e-4,
        pass: true,
        outside: Vec::new(),
    };
    let report = StepChoiceReport {
        settings: StepChoiceSettings::default(),
        references: vec![row.clone()],
        rows: vec![row],
        chosen: Some(0.4),
    };
    let mut out = Vec::new();
    report.write_csv(&mut out).unwrap();
    let text = String::from_utf8(out).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.len(), 14, "{text}");
    // The quoted case keeps its comma and its quotes (doubled).
    let first = lines.next().unwrap();
    assert!(
        first.starts_with("\"edges, \"\"600\"\"\",0.4,12,"),
        "{first}"
    );
    assert_eq!(text.lines().count(), 3);
}
