//! Skipping physics that would do nothing changes nothing: each switch of
//! the model, turned off where the physics it skips is inert, gives the
//! same run bit for bit as the full path; so does the contact's box filter.

use crate::common::position_bits;
use maille::material::ModelSwitches;
use maille::scenario::{Scenario, SupportCase};
use maille::simulation::Simulation;

/// The edge case at 600 m/s on a 41 × 41 sheet, to its end: history rows and
/// final positions, to the bit.
fn run(s: &Scenario) -> (Vec<String>, Vec<[u64; 3]>, usize) {
    let mut sim = Simulation::new(s).unwrap();
    for _ in 0..5000 {
        if sim.outcome().is_some() {
            break;
        }
        sim.step().unwrap();
    }
    let rows = sim
        .history()
        .rows
        .iter()
        .map(|r| format!("{:?}", r.projectile_velocity))
        .collect();
    (
        rows,
        position_bits(sim.sheet()),
        sim.sheet().totals().broken_links,
    )
}

fn base() -> Scenario {
    let mut s = Scenario::paper(SupportCase::Edges, 600.0);
    s.sheet.nodes_per_side = 41;
    s
}

#[test]
fn each_switch_is_free_where_its_physics_is_inert() {
    // conduction off against a zero conductivity
    let mut a = base();
    a.material.conductivity = 0.0;
    let mut b = a.clone();
    b.switches.conduction = false;
    let full = run(&a);
    assert!(
        full.2 > 0,
        "the case breaks links, so every path is exercised"
    );
    assert_eq!(full, run(&b), "conduction off vs k = 0");

    // plasticity off against a yield stress no link reaches (heat and
    // rupture then have nothing to do either)
    let mut a = base();
    a.material.yield_stress = 1e30;
    let mut b = a.clone();
    b.switches = ModelSwitches {
        plasticity: false,
        ..b.switches
    };
    let r = run(&a);
    assert_eq!(r.2, 0);
    assert_eq!(r, run(&b), "plasticity off vs an unreachable yield stress");

    // rupture off against a rupture strain no link reaches
    let mut a = base();
    a.material.rupture_plastic_strain = 1e30;
    let mut b = a.clone();
    b.switches.rupture = false;
    assert_eq!(
        run(&a),
        run(&b),
        "rupture off vs an unreachable rupture strain"
    );

    // thermal off against a sheet that makes no heat (elastic links)
    let mut a = base();
    a.switches = ModelSwitches {
        plasticity: false,
        ..ModelSwitches::default()
    };
    let mut b = a.clone();
    b.switches.thermal = false;
    b.switches.conduction = false;
    assert_eq!(run(&a), run(&b), "isothermal vs no heat source");

    // the contact's box filter only skips nodes that cannot touch
    let a = base();
    let mut b = a.clone();
    b.contact.aabb_filter = false;
    assert_eq!(run(&a), run(&b), "box filter on vs off");
}
