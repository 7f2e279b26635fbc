//! Momentum: what the sheet gains the projectile loses, except for what the
//! supports give; the support impulse is measured from the reactions of the
//! fixed nodes (`−f` on each), so the balance closes to rounding.

use maille::scenario::{Scenario, SupportCase};
use maille::simulation::Simulation;

#[test]
fn momentum_changes_only_by_the_support_reactions() {
    for case in [SupportCase::Corners, SupportCase::Edges] {
        let mut scenario = Scenario::paper(case, 600.0);
        scenario.sheet.nodes_per_side = 41;
        scenario.end.t_end = 40e-6;
        let mut sim = Simulation::new(&scenario).unwrap();
        let p0 = sim.sheet().momentum() + sim.projectile_momentum();
        let mut worst: f64 = 0.0;
        let mut largest_support: f64 = 0.0;
        while sim.outcome().is_none() {
            sim.step().unwrap();
            let support = sim.sheet().totals().support_impulse;
            let p = sim.sheet().momentum() + sim.projectile_momentum();
            worst = worst.max((p - p0 - support).length() / p0.length());
            largest_support = largest_support.max(support.length() / p0.length());
        }
        assert!(
            worst < 1e-12,
            "{case:?}: momentum balance off by {worst:e} of the initial momentum"
        );
        // The supports did take a share, far above the tolerance, so the
        // test saw them.
        assert!(
            largest_support > 1e-6,
            "{case:?}: support impulse only {largest_support:e}"
        );
    }
}
