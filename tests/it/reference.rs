//! Regression: the six paper cases against summaries stored before the
//! solver was optimised (`tests/reference/paper.json`). The fast paths
//! reorder floating-point sums, so results need not be bit-identical: the
//! final velocity must agree to 1e-9 relative, the broken links must be the
//! same set, and the step count and first-rupture time must match.
//!
//! `MAILLE_WRITE_REFERENCE=1 cargo test --release reference` rewrites the
//! file from the current solver (only ever from a commit whose results are
//! trusted).

use maille::scenario::paper_cases;
use maille::simulation::Simulation;
use serde::{Deserialize, Serialize};

#[derive(Debug, Serialize, Deserialize, PartialEq)]
struct Reference {
    name: String,
    final_velocity_m_s: f64,
    first_rupture_time_s: Option<f64>,
    max_temperature_k: f64,
    steps: u64,
    /// Broken links as their end nodes `[a, b]`, `a < b`, sorted: the same
    /// whatever order the links are stored in.
    broken: Vec<[u32; 2]>,
}

fn run_all() -> Vec<Reference> {
    let cases = paper_cases();
    std::thread::scope(|scope| {
        let handles: Vec<_> = cases
            .iter()
            .map(|s| {
                scope.spawn(move || {
                    let run = Simulation::new(s).unwrap().run().unwrap();
                    let network = s.sheet.build().unwrap();
                    let ends = network.links().ends();
                    let mut broken: Vec<[u32; 2]> = run
                        .ruptures
                        .iter()
                        .map(|r| {
                            let [a, b] = ends[r.link as usize];
                            [a.min(b), a.max(b)]
                        })
                        .collect();
                    broken.sort_unstable();
                    Reference {
                        name: s.name.clone(),
                        final_velocity_m_s: run.summary.final_velocity_m_s,
                        first_rupture_time_s: run.summary.first_rupture_time_s,
                        max_temperature_k: run.summary.max_temperature_k,
                        steps: run.summary.steps,
                        broken,
                    }
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    })
}

#[test]
fn paper_cases_match_the_stored_reference() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/reference/paper.json");
    let now = run_all();
    if std::env::var_os("MAILLE_WRITE_REFERENCE").is_some() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, serde_json::to_string_pretty(&now).unwrap() + "\n").unwrap();
        return;
    }
    let stored: Vec<Reference> =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(stored.len(), 6);
    for (want, got) in stored.iter().zip(&now) {
        assert_eq!(want.name, got.name);
        let rel = (got.final_velocity_m_s - want.final_velocity_m_s).abs()
            / want.final_velocity_m_s.abs();
        assert!(
            rel <= 1e-9,
            "{}: final velocity {} against {} (relative {rel:.1e})",
            want.name,
            got.final_velocity_m_s,
            want.final_velocity_m_s
        );
        assert_eq!(want.broken, got.broken, "{}: broken links", want.name);
        assert_eq!(want.steps, got.steps, "{}: steps", want.name);
        assert_eq!(
            want.first_rupture_time_s, got.first_rupture_time_s,
            "{}: first rupture",
            want.name
        );
        let dt = (got.max_temperature_k - want.max_temperature_k).abs();
        assert!(
            dt <= 1e-6 * want.max_temperature_k,
            "{}: T_max {} against {}",
            want.name,
            got.max_temperature_k,
            want.max_temperature_k
        );
    }
}
