//! The energy ledger closes: kinetic + stored + heat + released + contact
//! dissipation = initial energy, with every term booked.

use maille::material::ModelSwitches;
use maille::scenario::{Scenario, SupportCase};
use maille::simulation::Simulation;

#[test]
fn elastic_impact_keeps_the_ledger_within_1e_4() {
    let mut scenario = Scenario::paper(SupportCase::Edges, 300.0);
    scenario.sheet.nodes_per_side = 41;
    scenario.switches = ModelSwitches::elastic();
    scenario.end.t_end = 40e-6;
    let run = Simulation::new(&scenario).unwrap().run().unwrap();
    let s = &run.summary;
    assert_eq!(s.broken_links, 0);
    assert!(
        s.energy_balance_error < 1e-4,
        "ledger error {:e}",
        s.energy_balance_error
    );
    // The sheet took a real share of the energy, so the ledger was tested.
    let last = run.history.rows.last().unwrap().ledger;
    assert!(
        last.kinetic_nodes + last.elastic > 0.1 * last.initial,
        "{last:?}"
    );
    assert_eq!(last.heat, 0.0);
}

#[test]
fn paper_case_keeps_the_ledger_within_1e_3() {
    let scenario = Scenario::paper(SupportCase::Edges, 600.0);
    let run = Simulation::new(&scenario).unwrap().run().unwrap();
    let s = &run.summary;
    assert!(s.broken_links > 0 && s.max_temperature_k > 310.0);
    assert!(
        s.energy_balance_error < 1e-3,
        "ledger error {:e}",
        s.energy_balance_error
    );
    let last = run.history.rows.last().unwrap().ledger;
    assert!(last.heat > 0.0 && last.released_at_rupture > 0.0 && last.contact_dissipation > 0.0);
}

#[test]
fn ledger_error_falls_with_the_step() {
    // Second order: halving the step divides the drift by about four.
    let error = |safety: f64| {
        let mut scenario = Scenario::paper(SupportCase::Edges, 300.0);
        scenario.sheet.nodes_per_side = 41;
        scenario.switches = ModelSwitches::elastic();
        scenario.end.t_end = 20e-6;
        scenario.time_step = maille::integrators::TimeStep::Stable { safety };
        Simulation::new(&scenario)
            .unwrap()
            .run()
            .unwrap()
            .summary
            .energy_balance_error
    };
    let (coarse, fine) = (error(0.8), error(0.4));
    assert!(
        coarse / fine > 2.5,
        "ledger error {coarse:e} at safety 0.8, {fine:e} at 0.4"
    );
}

#[test]
fn link_damping_is_booked_in_the_ledger() {
    use crate::common::{AREA, NODE_MASS, SPACING, chain};
    use maille::contact::ContactBody;
    use maille::glam::DVec3;
    use maille::integrators::{CentralDifference, Integrator};
    use maille::material::Material;
    use maille::sheet::Sheet;
    // A pre-stretched chain between fixed ends, its middle node struck along
    // the chain, links damped with ratio 0.2: the motion dies out and what it
    // lost is in the damping column.
    let mut network = chain(5);
    network.nodes_mut().fix(0);
    network.nodes_mut().fix(4);
    for c in network.nodes_mut().positions_mut().components_mut()[0].iter_mut() {
        *c *= 1.01;
    }
    network
        .nodes_mut()
        .velocities_mut()
        .set(2, DVec3::new(2.0, 0.0, 0.0));
    let youngs = 70e9;
    let material = Material {
        link_damping: 2.0 * 0.2 * (youngs * NODE_MASS * SPACING / AREA).sqrt(),
        ..Material::aluminium()
    };
    let mut sheet = Sheet::new(network, material, ModelSwitches::elastic()).unwrap();
    let initial = sheet.ledger(0.0, 0.0).total();
    let dt = 0.2 * sheet.critical_time_step();
    let mut none: [ContactBody; 0] = [];
    let mut worst: f64 = 0.0;
    for _ in 0..4000 {
        CentralDifference::default()
            .step(&mut sheet, &mut none, dt)
            .unwrap();
        worst = worst.max(sheet.ledger(0.0, initial).balance_error().abs());
    }
    let l = sheet.ledger(0.0, initial);
    let kinetic0 = 0.5 * NODE_MASS * 4.0;
    assert!(
        l.kinetic_nodes < 0.01 * kinetic0,
        "still moving: {:e} J",
        l.kinetic_nodes
    );
    assert!(
        l.damping > 0.9 * kinetic0,
        "damping took {:e} of {kinetic0:e} J",
        l.damping
    );
    assert!(worst < 2e-3, "ledger error {worst:e}");
}
