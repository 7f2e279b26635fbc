//! Regression: the six paper cases against summaries stored before the
//! solver was optimised (`tests/reference/paper.json`). The fast paths
//! reorder floating-point sums, so results need not be bit-identical.
//!
//! The edge cases are well conditioned: their final velocity must agree to
//! 1e-9 relative, the broken links must be the same set, the step count and
//! the first-rupture time the same. The corner cases are not: once the
//! sheet tears from its corners, which link goes next hangs on roundoff.
//! Measured: swapping the order of the two additions of one link's force
//! in the gather (nothing else) moves their final velocity by 3e-5 and
//! their broken-link count by one; storing the links in another order, by
//! up to 1.7e-4 and two links; the speed work as a whole, by 2.1e-4 and two
//! links (corners at 600 m/s), while the edge cases moved by 1e-13. They are held to what a correct solver can
//! promise: the same first rupture time, final velocity within 1e-3, the
//! broken links the same but for at most four, steps within five.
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
                    // At the step the stored summaries were made with, whatever
                    // the default.
                    let mut s = s.clone();
                    s.time_step = maille::integrators::TimeStep::Stable { safety: 0.4 };
                    let s = &s;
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

/// The stored first rupture is the end of the step that broke the link;
/// the solver now interpolates where, within that step, the plastic strain
/// crossed Ep*: it must lie inside that step (0.4 of the critical step,
/// at most 5.7e-8 s), and not at its start.
fn same_step(stored: Option<f64>, now: Option<f64>) -> bool {
    match (stored, now) {
        (Some(end), Some(t)) => t <= end && t > end - 5.7e-8,
        (None, None) => true,
        _ => false,
    }
}

#[test]
fn paper_cases_match_the_stored_reference() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("tests/reference/paper.json");
    let now = run_all();
    if std::env::var_os("MAILLE_WRITE_REFERENCE").is_some() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, serde_json::to_string_pretty(&now).unwrap() + "\n").unwrap();
        return;
    }
    let stored: Vec<Reference> =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(stored.len(), 6);
    let mut failures = Vec::new();
    for (want, got) in stored.iter().zip(&now) {
        assert_eq!(want.name, got.name);
        let strict = want.name.starts_with("edges");
        let rel = (got.final_velocity_m_s - want.final_velocity_m_s).abs()
            / want.final_velocity_m_s.abs();
        let differing = want
            .broken
            .iter()
            .filter(|l| !got.broken.contains(l))
            .count()
            + got
                .broken
                .iter()
                .filter(|l| !want.broken.contains(l))
                .count();
        if !strict {
            if rel > 1e-3 || differing > 4 || want.steps.abs_diff(got.steps) > 5 {
                failures.push(format!(
                    "{}: final velocity {} against {} (relative {rel:.1e}), {differing} broken links differ, {} steps against {}",
                    want.name, got.final_velocity_m_s, want.final_velocity_m_s, got.steps, want.steps
                ));
            }
            if !same_step(want.first_rupture_time_s, got.first_rupture_time_s) {
                failures.push(format!(
                    "{}: first rupture {:?} against {:?}",
                    want.name, got.first_rupture_time_s, want.first_rupture_time_s
                ));
            }
            continue;
        }
        if rel > 1e-9 {
            failures.push(format!(
                "{}: final velocity {} against {} (relative {rel:.1e})",
                want.name, got.final_velocity_m_s, want.final_velocity_m_s
            ));
        }
        if want.broken != got.broken {
            failures.push(format!(
                "{}: {} broken links against {}",
                want.name,
                got.broken.len(),
                want.broken.len()
            ));
        }
        if want.steps != got.steps {
            failures.push(format!(
                "{}: {} steps against {}",
                want.name, got.steps, want.steps
            ));
        }
        if !same_step(want.first_rupture_time_s, got.first_rupture_time_s) {
            failures.push(format!(
                "{}: first rupture {:?} against {:?}",
                want.name, got.first_rupture_time_s, want.first_rupture_time_s
            ));
        }
        let dt = (got.max_temperature_k - want.max_temperature_k).abs();
        if dt > 1e-6 * want.max_temperature_k {
            failures.push(format!(
                "{}: T_max {} against {}",
                want.name, got.max_temperature_k, want.max_temperature_k
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
