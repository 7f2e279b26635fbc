//! Leaving out the nodes at rest changes nothing: runs with and without it
//! agree bit for bit, while the skipped part of the sheet is large early on.

use maille::scenario::{Projectile, Scenario, SupportCase};
use maille::simulation::Simulation;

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
    let rows = sim
        .history()
        .rows
        .iter()
        .map(|r| format!("{r:?}"))
        .collect();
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
