//! Leaving out the nodes at rest changes nothing: runs with and without it
//! agree bit for bit, while the skipped part of the sheet is large early on.

use crate::common::history_rows;
use maille::scenario::{Projectile, Scenario, SupportCase};
use maille::simulation::Simulation;
use maille_cli::studies::GridImpact;

/// History rows (every column), final positions and temperatures to the
/// bit, broken links, and the smallest fraction of nodes awake in the first
/// steps.
type Run = (Vec<String>, Vec<[u64; 4]>, usize);

fn run(s: &Scenario, steps: usize) -> (Run, f64) {
    let mut sim = Simulation::new(s).unwrap();
    let n = sim.sheet().network().nodes().len() as f64;
    let mut fewest: f64 = 1.0;
    for _ in 0..steps {
        if sim.outcome().is_some() {
            break;
        }
        sim.step().unwrap();
        fewest = fewest.min(sim.sheet().awake_nodes().len() as f64 / n);
    }
    let rows = history_rows(&sim);
    let nodes = sim.sheet().network().nodes();
    let state = nodes
        .positions()
        .iter()
        .zip(nodes.temperatures())
        .map(|(p, t)| {
            let [x, y, z] = p.to_array().map(f64::to_bits);
            [x, y, z, t.to_bits()]
        })
        .collect();
    ((rows, state, sim.sheet().totals().broken_links), fewest)
}

fn both(s: &Scenario, steps: usize) -> (Run, f64) {
    let (skipped, fewest) = run(s, steps);
    let mut full = s.clone();
    full.rest_skipping = false;
    let (all, every) = run(&full, steps);
    assert_eq!(every, 1.0, "with skipping off every node is updated");
    assert!(
        skipped == all,
        "{}: skipping resting nodes changed the run",
        s.name
    );
    (skipped, fewest)
}

#[test]
fn skipping_resting_nodes_changes_no_bit_of_the_paper_cases() {
    for support in [SupportCase::Edges, SupportCase::Corners] {
        let mut s = Scenario::paper(support, 600.0);
        s.sheet.nodes_per_side = 61;
        let ((_, _, broken), fewest) = both(&s, 4000);
        assert!(broken > 0, "{support:?}: the run breaks links");
        assert!(
            fewest < 0.2,
            "{support:?}: at first most nodes rest (awake fraction {fewest})"
        );
    }
}

#[test]
fn skipping_resting_nodes_changes_no_bit_off_centre_on_two_threads() {
    // A strike near one corner of a larger sheet, on two threads, where the
    // awake band and the thread cuts fall anywhere (229² nodes: enough for
    // the passes to be shared).
    let mut s = Scenario::paper(SupportCase::Edges, 500.0);
    s.sheet.nodes_per_side = 229;
    s.threads = 2;
    s.projectiles = vec![Projectile {
        aim: glam::DVec3::new(-0.02, -0.025, 0.0),
        ..Projectile::default()
    }];
    let (_, fewest) = both(&s, 120);
    assert!(fewest < 0.2, "awake fraction {fewest}");
}

/// A 121² sheet at the paper's spacing, edges fixed, struck at its centre at
/// 600 m/s: `steps` steps, `switch_on` (if any) turning rest skipping on
/// after that many steps of running with it off. Positions and velocities to
/// the bit, and the awake count just after the switch.
fn library_run(steps: usize, switch_on: Option<usize>) -> (Vec<[u64; 6]>, usize) {
    let mut run = GridImpact {
        rest_skipping: false,
        ..GridImpact::new(121)
    }
    .start()
    .unwrap();
    let mut awake = run.sheet.network().nodes().len();
    for k in 0..steps {
        if Some(k) == switch_on {
            run.sheet.set_rest_skipping(true);
            awake = run.sheet.awake_nodes().len();
        }
        run.step().unwrap();
    }
    let nodes = run.sheet.network().nodes();
    let state = nodes
        .positions()
        .iter()
        .zip(nodes.velocities().iter())
        .map(|(x, v)| {
            let [a, b, c] = x.to_array().map(f64::to_bits);
            let [d, e, f] = v.to_array().map(f64::to_bits);
            [a, b, c, d, e, f]
        })
        .collect();
    (state, awake)
}

#[test]
fn turning_rest_skipping_on_mid_run_sorts_the_nodes_afresh_and_changes_no_bit() {
    let (full, _) = library_run(120, None);
    let (switched, awake) = library_run(120, Some(20));
    let n = 121 * 121;
    assert!(
        awake < n / 2,
        "after 20 steps most of the sheet still rests: {awake} of {n} awake"
    );
    assert!(
        switched == full,
        "switching rest skipping on changed the run"
    );
}
