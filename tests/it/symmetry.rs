//! The edge-supported sheet struck at its centre is symmetric under the
//! eight symmetries of the square, and so is the set of links that break
//! first.

use maille::scenario::{Scenario, SupportCase};
use maille::simulation::Simulation;
use std::collections::BTreeSet;

type Node = (usize, usize);
type Link = (Node, Node);
type Symmetry = fn(Node, usize) -> Node;

fn canonical(a: Node, b: Node) -> Link {
    if a <= b { (a, b) } else { (b, a) }
}

#[test]
fn first_ruptures_keep_the_four_fold_symmetry() {
    let scenario = Scenario::paper(SupportCase::Edges, 600.0);
    let n = scenario.sheet.nodes_per_side;
    let mut sim = Simulation::new(&scenario).unwrap();
    while sim.sheet().ruptures().is_empty() {
        sim.step().unwrap();
        assert!(sim.outcome().is_none(), "ended before any rupture");
    }
    let links = sim.sheet().network().links();
    let ij = |k: u32| (k as usize % n, k as usize / n);
    let broken: BTreeSet<Link> = sim
        .sheet()
        .ruptures()
        .iter()
        .map(|r| {
            canonical(
                ij(links.ends()[r.link as usize][0]),
                ij(links.ends()[r.link as usize][1]),
            )
        })
        .collect();
    assert!(
        broken.len() >= 4 && broken.len().is_multiple_of(4),
        "{} links broke first",
        broken.len()
    );
    let maps: [Symmetry; 3] = [
        |(i, j), n| (n - 1 - i, j),
        |(i, j), n| (i, n - 1 - j),
        |(i, j), _| (j, i),
    ];
    for map in maps {
        let image: BTreeSet<Link> = broken
            .iter()
            .map(|&(a, b)| canonical(map(a, n), map(b, n)))
            .collect();
        assert_eq!(image, broken, "the first broken links are not symmetric");
    }
    // They break in the contact region in one step, at the same instant
    // (their crossing of Ep*, interpolated within the step, agrees to
    // roundoff: the symmetric nodes add their links' forces in other
    // orders).
    let t = sim.sheet().ruptures()[0].time;
    assert!(
        sim.sheet()
            .ruptures()
            .iter()
            .all(|r| (r.time - t).abs() < 1e-6 * sim.steps().last().unwrap().dt),
        "{:?}",
        sim.sheet().ruptures()
    );
}
