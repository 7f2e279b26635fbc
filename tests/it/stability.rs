//! Stability: past the stable step central differences stop with a clear
//! error naming the step, the time and the quantity; the stress set, at
//! sizes that finish in seconds, runs stable or stops clearly, never crashes.

use maille::integrators::IntegratorSettings;
use maille::scenario::{Scenario, SupportCase};
use maille_cli::studies::stress::{judge, stability_scenario, stress_cases};

#[test]
fn central_differences_past_the_stable_step_stop_clearly() {
    for safety in [2.0, 10.0] {
        let mut scenario = stability_scenario(&IntegratorSettings::CentralDifference {}, safety);
        scenario.sheet.nodes_per_side = 41;
        let outcome = judge("beyond", &scenario);
        assert!(!outcome.stable);
        let e = &outcome.outcome;
        assert!(
            e.starts_with("error: unstable at t =")
                && e.contains("step")
                && e.contains("dt =")
                && e.contains("energy balance error"),
            "{safety}: {e}"
        );
    }
    // ... while the default step is stable.
    let mut scenario = Scenario::paper(SupportCase::Edges, 600.0);
    scenario.sheet.nodes_per_side = 41;
    assert!(judge("default", &scenario).stable);
}

#[test]
fn stress_set_at_small_sizes_is_stable_or_clear() {
    let mut cases = stress_cases(31, &[21, 41]);
    // a third of the cases with the implicit scheme too
    let mut outcomes = Vec::new();
    for (k, case) in cases.iter_mut().enumerate() {
        outcomes.push(judge(&case.name, &case.scenario));
        if k % 3 == 0 {
            case.scenario.integrator = IntegratorSettings::implicit_midpoint();
            outcomes.push(judge(&case.name, &case.scenario));
        }
    }
    for o in &outcomes {
        assert!(o.stable || o.outcome.starts_with("error: "), "{o:?}");
        if o.stable {
            assert!(o.ledger_error.unwrap() <= 0.01 && o.final_velocity_m_s.unwrap().is_finite());
        }
    }
    let stable = outcomes.iter().filter(|o| o.stable).count();
    assert!(
        stable >= outcomes.len() - 1,
        "{stable} of {} stable: {outcomes:#?}",
        outcomes.len()
    );
}
