//! The projection leaves no node inside the body, and reports when its
//! iteration cap is hit.

use maille::scenario::{Scenario, SupportCase};
use maille::simulation::Simulation;

#[test]
fn no_node_is_left_inside_the_projectile() {
    let mut scenario = Scenario::paper(SupportCase::Edges, 200.0);
    scenario.sheet.nodes_per_side = 61;
    scenario.end.t_end = 20e-6;
    let r = scenario.projectile().shape.radius();
    let mut sim = Simulation::new(&scenario).unwrap();
    let mut touched = 0;
    while sim.outcome().is_none() {
        sim.step().unwrap();
        let c = sim.projectile_position();
        let x = sim.sheet().network().nodes().positions().to_vec();
        let deepest = x
            .iter()
            .map(|p| p.distance(c))
            .fold(f64::INFINITY, f64::min);
        assert!(
            deepest > r * (1.0 - 1e-9),
            "a node is {:e} m inside",
            r - deepest
        );
        touched = touched.max(sim.sheet().totals().nodes_in_contact);
    }
    assert!(touched >= 9, "only {touched} nodes ever touched");
}

#[test]
fn iteration_cap_is_reported() {
    let mut scenario = Scenario::paper(SupportCase::Edges, 600.0);
    scenario.sheet.nodes_per_side = 31;
    scenario.end.t_end = 5e-6;
    scenario.contact.max_iterations = 1;
    let capped = Simulation::new(&scenario).unwrap().run().unwrap().summary;
    assert!(
        capped.contact_cap_hits > 10,
        "{} cap hits",
        capped.contact_cap_hits
    );
    scenario.contact.max_iterations = 50;
    let free = Simulation::new(&scenario).unwrap().run().unwrap().summary;
    assert_eq!(free.contact_cap_hits, 0);
}
