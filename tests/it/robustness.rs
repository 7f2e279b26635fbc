//! Never a wrong answer marked complete: inputs that would overflow, or
//! cost more than the machine has, are refused before they cost, with short
//! messages that name the key; every table refuses keys it does not take;
//! network files are checked; a state that is not finite can never read as
//! balanced.

use maille::MailleError;
use maille::ledger::EnergyLedger;
use maille::network::SquareGrid;
use maille::scenario::{Scenario, SupportCase, parse};
use maille::simulation::Simulation;
use std::path::Path;

/// The paper's edge case on a 21² sheet, `projectile` added to its
/// projectile's keys (its speed 600 m/s unless given), `tables` to the
/// sheet's table (and after it).
fn scenario_text(projectile: &str, tables: &str) -> String {
    let speed = if projectile.contains("speed") {
        ""
    } else {
        "speed = 600.0\n"
    };
    format!(
        "name = \"t\"\n[sheet]\nnodes_per_side = 21\n{tables}\n[[supports]]\nkind = \"edges\"\n\
         [[projectiles]]\n{speed}{projectile}\n"
    )
}

fn refusal(text: &str) -> String {
    match parse(text, Path::new("s.toml")) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn values_that_would_overflow_are_refused_by_key_in_short_messages() {
    let cases = [
        (
            scenario_text("mass = 1e308", ""),
            "projectiles[0].mass",
            "1e308",
        ),
        (
            scenario_text("orientation = [0, 0, 1e308]", ""),
            "projectiles[0].orientation",
            "1e308",
        ),
        (
            scenario_text("speed = 1e9", ""),
            "projectiles[0].speed",
            "1000000000",
        ),
        (
            scenario_text("", "[material]\ninitial_temperature = 1e308"),
            "material.initial_temperature",
            "1e308",
        ),
        (
            scenario_text("", "node_mass = 1e308"),
            "sheet.node_mass",
            "1e308",
        ),
    ];
    for (text, key, value) in cases {
        let message = refusal(&text);
        assert!(message.contains(key), "{key}: {message}");
        assert!(message.contains(value), "{key}: {message}");
        assert!(
            message.len() < 250,
            "{key}: {} chars: {message}",
            message.len()
        );
        assert!(
            !message.contains("0000000000"),
            "{key}: a number written out: {message}"
        );
    }
}

#[test]
fn a_long_or_unprintable_key_is_not_echoed_as_it_stands() {
    let long = "k".repeat(10_000);
    let message = refusal(&format!("{long} = 1\n"));
    assert!(message.len() < 400, "{} chars", message.len());
    let message = refusal("na\u{0}me = 1\n");
    assert!(!message.contains('\u{0}'), "{message:?}");
}

#[test]
fn a_ledger_with_a_term_that_is_not_finite_is_never_balanced() {
    let ledger = EnergyLedger {
        initial: 550.0,
        kinetic_bodies: f64::INFINITY,
        ..EnergyLedger::default()
    };
    assert!(ledger.balance_error().is_nan());
    let t = ledger.non_finite_term().unwrap();
    assert!(t.contains("bodies"), "{t}");
    let nan = EnergyLedger {
        initial: f64::NAN,
        ..EnergyLedger::default()
    };
    // A NaN scale used to read as "no energy, no error": 0.
    assert!(nan.balance_error().is_nan());
    let fine = EnergyLedger {
        initial: 550.0,
        kinetic_nodes: 550.0,
        ..EnergyLedger::default()
    };
    assert_eq!(fine.balance_error(), 0.0);
}

#[test]
fn a_sheet_larger_than_the_memory_is_refused_before_allocation() {
    let grid = SquareGrid {
        nodes_per_side: 46_000,
        ..SquareGrid::paper()
    };
    let start = std::time::Instant::now();
    match grid.build() {
        Err(e @ MailleError::TooLarge { .. }) => {
            let m = e.to_string();
            assert!(
                m.contains("46000 × 46000") && m.contains("GB") && m.contains("available"),
                "{m}"
            );
        }
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("a 46000² sheet was built"),
    }
    assert!(start.elapsed().as_secs_f64() < 1.0, "it allocated first");
}

#[test]
fn lists_and_counts_are_bounded() {
    let many = "[[projectiles]]\nspeed = 600.0\n".repeat(65);
    let m = refusal(&format!("name = \"t\"\n{many}"));
    assert!(m.contains("projectiles") && m.contains("at most 64"), "{m}");
    let m = refusal("threads = 100000\n");
    assert!(m.contains("threads") && m.contains("256"), "{m}");
    let m = refusal("record_interval = 1e-15\n");
    assert!(
        m.contains("record_interval") && m.contains("1e7 history rows"),
        "{m}"
    );
}

#[test]
fn more_threads_than_cores_run_as_many_as_there_are_with_a_warning() {
    let mut s = Scenario::paper(SupportCase::Edges, 600.0);
    s.sheet.nodes_per_side = 21;
    s.threads = 256;
    let sim = Simulation::new(&s).unwrap();
    assert_eq!(sim.sheet().threads(), maille::machine::cores().min(256));
    if maille::machine::cores() < 256 {
        assert!(
            sim.warnings().iter().any(|w| matches!(
                w,
                maille::Warning::ThreadsClamped { asked: 256, used, .. } if *used == maille::machine::cores()
            )),
            "{:?}",
            sim.warnings()
        );
    }
}

#[test]
fn a_key_beside_a_kind_that_does_not_take_it_is_refused() {
    for (text, key) in [
        ("[[supports]]\nkind = \"edges\"\nradius = 0.003\n", "radius"),
        ("[[supports]]\nkind = \"edges\"\nfoo = 1\n", "foo"),
        (
            "[integrator]\nkind = \"central-difference\"\nphi = 0.5\n",
            "phi",
        ),
        (
            "[integrator]\nkind = \"implicit-midpoint\"\nfoo = 0.5\n",
            "foo",
        ),
    ] {
        let m = refusal(text);
        assert!(m.contains(&format!("unknown field `{key}`")), "{text}: {m}");
    }
}

#[test]
fn names_are_plain_folder_names() {
    for name in ["", "../../escape", "/abs", "a/b", ".", ".."] {
        let m = refusal(&format!("name = {name:?}\n"));
        assert!(
            m.contains("`name`") && m.contains("plain folder name"),
            "{name}: {m}"
        );
    }
    assert!(parse("name = \"edges-600 (2)\"\n", Path::new("s.toml")).is_ok());
}

/// `network_file` = a JSON network with `nodes` and `links`, checked.
fn network_refusal(dir: &Path, name: &str, json: &str) -> String {
    let path = dir.join(format!("{name}.json"));
    std::fs::write(&path, json).unwrap();
    let scenario = parse(
        &format!("name = \"n\"\nnetwork_file = {:?}\n[[supports]]\nkind = \"nodes\"\nname = \"p\"\nindices = [0]\n", path.display().to_string()),
        &dir.join("s.toml"),
    )
    .unwrap();
    match Simulation::new(&scenario) {
        Ok(_) => panic!("{name}: accepted"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn network_files_refuse_duplicates_self_links_too_few_and_huge_values() {
    let dir = std::env::temp_dir().join(format!("maille-net-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let node = |x: f64| format!("{{\"position\": [{x}, 0, 0]}}");
    let two = format!("[{}, {}]", node(0.0), node(0.001));
    let cases = [
        (
            "duplicate",
            format!(
                "{{\"nodes\": {two}, \"links\": [{{\"a\": 0, \"b\": 1}}, {{\"a\": 1, \"b\": 0}}]}}"
            ),
            "one link at most",
        ),
        (
            "self",
            format!("{{\"nodes\": {two}, \"links\": [{{\"a\": 1, \"b\": 1}}]}}"),
            "distinct nodes",
        ),
        (
            "lonely",
            format!("{{\"nodes\": [{}], \"links\": []}}", node(0.0)),
            "at least two nodes and one link",
        ),
        (
            "heavy",
            format!(
                "{{\"nodes\": [{{\"position\": [0, 0, 0], \"mass\": 1e308}}, {}], \"links\": [{{\"a\": 0, \"b\": 1}}]}}",
                node(0.001)
            ),
            "at most 1e9 kg",
        ),
    ];
    for (name, json, words) in cases {
        let m = network_refusal(&dir, name, &json);
        assert!(m.contains(words), "{name}: {m}");
        assert!(m.len() < 300, "{name}: {m}");
    }
    // A system file named by mistake: refused, its contents not echoed.
    if Path::new("/etc/passwd").exists() {
        let scenario = parse(
            "name = \"n\"\nnetwork_file = \"/etc/passwd\"\n",
            &dir.join("s.toml"),
        )
        .unwrap();
        let m = Simulation::new(&scenario).err().unwrap().to_string();
        assert!(!m.contains("root:") && !m.contains("/bin/"), "{m}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
