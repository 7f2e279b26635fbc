//! The projection leaves no node inside the body, and reports when its
//! iteration cap is hit; the sphere's shortcut is the general path; a body
//! as light as a node converges.

use glam::{DMat3, DVec3};
use maille::contact::{Ball, ContactBody, ContactShape, SurfacePoint};
use maille::scenario::{Scenario, SupportCase};
use maille::simulation::Simulation;
use maille::studies::GridImpact;
use std::sync::Arc;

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

/// A sphere that does not say it is one: the projection takes its general
/// path (the shape's frame, parry-style projection) instead of the sphere's.
struct UnnamedSphere(Ball);

impl ContactShape for UnnamedSphere {
    fn project_local_point(&self, point: DVec3) -> SurfacePoint {
        self.0.project_local_point(point)
    }
    fn local_aabb(&self) -> (DVec3, DVec3) {
        self.0.local_aabb()
    }
}

#[test]
fn the_sphere_shortcut_is_the_general_projection() {
    let mut fast = GridImpact::new(31).start().unwrap();
    let mut general = fast.clone();
    general.ball.shapes[0].shape = Arc::new(UnnamedSphere(Ball { radius: 3.35e-3 }));
    fast.steps(150).unwrap();
    general.steps(150).unwrap();
    let (a, b) = (fast.ball.linvel.z, general.ball.linvel.z);
    assert!(a < 599.0, "the ball has not slowed: {a}");
    assert!((a - b).abs() < 1e-9 * a.abs(), "{a} against {b}");
    let xa = fast.sheet.network().nodes().positions();
    let xb = general.sheet.network().nodes().positions();
    let worst = xa
        .iter()
        .zip(xb.iter())
        .map(|(p, q)| p.distance(q))
        .fold(0.0, f64::max);
    assert!(worst < 1e-12, "positions differ by {worst:e} m");
}

#[test]
fn a_body_as_light_as_one_node_converges() {
    // The plain fixed point contracts by Σm/M and diverges past 1: here the
    // ball weighs a thousandth of the sheet, about one node.
    let mut state = GridImpact {
        speed: 50.0,
        ..GridImpact::new(31)
    }
    .start()
    .unwrap();
    let sheet_mass = state.sheet.network().total_mass();
    let light = 1e-3 * sheet_mass;
    let r = 3.35e-3;
    state.ball = ContactBody::new(
        Arc::new(Ball { radius: r }),
        DVec3::new(0.0, 0.0, -r),
        light,
        DMat3::from_diagonal(DVec3::splat(1.0 / (0.4 * light * r * r))),
    )
    .with_linvel(DVec3::new(0.0, 0.0, 50.0));
    let mut touched = 0;
    for _ in 0..60 {
        state.step().unwrap();
        touched = touched.max(state.sheet.totals().nodes_in_contact);
        let c = state.ball.translation;
        let deepest = state
            .sheet
            .network()
            .nodes()
            .positions()
            .iter()
            .map(|p| p.distance(c))
            .fold(f64::INFINITY, f64::min);
        assert!(
            deepest > r * (1.0 - 1e-9),
            "a node is {:e} m inside",
            r - deepest
        );
    }
    assert!(touched >= 1, "no node touched");
    assert_eq!(state.sheet.totals().contact_cap_hits, 0);
    // The ball weighs about one node: it shares its momentum with the node
    // it meets (25 m/s each) and the sheet's tension slows both.
    assert!(state.ball.linvel.z < 26.0, "{}", state.ball.linvel.z);
}
