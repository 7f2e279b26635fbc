//! The program: `maille paper` on a coarse sheet writes a summary.json with
//! every field of the six cases, parsable and finite.

use std::process::Command;

fn maille() -> Command {
    Command::new(env!("CARGO_BIN_EXE_maille"))
}

fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("maille-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn paper_writes_every_summary_field() {
    let out = temp_dir("paper");
    let status = maille()
        .args(["paper", "--nodes", "21", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let stdout = String::from_utf8_lossy(&status.stdout);
    assert!(
        stdout.contains("corners") && stdout.contains("edges"),
        "{stdout}"
    );
    let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
    let cases: Vec<serde_json::Value> = serde_json::from_str(&text).unwrap();
    assert_eq!(cases.len(), 6);
    let mut seen = Vec::new();
    for case in &cases {
        for field in [
            "impact_speed_m_s",
            "final_velocity_m_s",
            "max_temperature_k",
            "energy_balance_error",
            "wall_time_s",
        ] {
            let v = case[field]
                .as_f64()
                .unwrap_or_else(|| panic!("{field} missing: {case}"));
            assert!(v.is_finite(), "{field} = {v}");
        }
        for field in [
            "broken_links",
            "broken_links_in_contact_region",
            "broken_links_near_supports",
            "steps",
        ] {
            assert!(case[field].as_u64().is_some(), "{field} missing: {case}");
        }
        assert!(case["perforated"].is_boolean());
        let rupture = &case["first_rupture_time_s"];
        assert!(rupture.is_null() || rupture.as_f64().is_some_and(f64::is_finite));
        seen.push((
            case["supports"].as_str().unwrap().to_string(),
            case["impact_speed_m_s"].as_f64().unwrap(),
        ));
        assert!(case["steps"].as_u64().unwrap() > 10);
    }
    for supports in ["corners", "edges"] {
        for speed in [400.0, 500.0, 600.0] {
            assert!(
                seen.contains(&(supports.to_string(), speed)),
                "missing {supports} {speed}"
            );
        }
    }
    // Each case has its history.
    let csv = std::fs::read_to_string(out.join("edges-600").join("history.csv")).unwrap();
    assert!(csv.starts_with("time_s,projectile_x_m"));
    assert!(csv.lines().count() > 5);
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn bad_input_is_a_clear_error_with_status_2() {
    let out = maille()
        .args(["run", "--speed=-5", "--out"])
        .arg(temp_dir("bad"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("projectiles[0].speed") && err.contains("from 0 to 1e8"),
        "{err}"
    );
    let out = maille()
        .args(["run", "--dt-safety", "1.5"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("dt safety"));
}
