//! Never a wrong answer marked complete: inputs that would overflow are
//! refused before they cost, with short messages that name the key; a state
//! that is not finite can never read as balanced.

use maille::ledger::EnergyLedger;
use maille::scenario::parse;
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
