//! Shared builders for the tests.

use maille::coupling::rapier::{ChainMailPipeline, ChainMailSheet, SheetHandle, SheetSet};
use maille::glam::DVec3;
use maille::material::{Material, ModelSwitches};
use maille::network::{Links, Network, Nodes};
use maille::network::{NodeSelection, SquareGrid};
use maille::rapier::prelude::*;
use maille::sheet::Sheet;

/// The paper's node mass, kg.
pub const NODE_MASS: f64 = 7.0748e-7;
/// The paper's node spacing, m.
pub const SPACING: f64 = 0.076 / 104.0;
/// The paper's default link area t·h, m².
pub const AREA: f64 = 0.5e-3 * SPACING;

/// A straight chain of `n` nodes along x from the origin, spacing
/// `SPACING`, paper mass and area, at 300 K.
pub fn chain(n: usize) -> Network {
    let mut nodes = Nodes::default();
    for i in 0..n {
        nodes.push(DVec3::new(i as f64 * SPACING, 0.0, 0.0), NODE_MASS, 300.0);
    }
    let mut links = Links::default();
    for i in 0..n - 1 {
        links.push(i as u32, i as u32 + 1, AREA);
    }
    Network::new(nodes, links).unwrap()
}

/// One link of reference length `SPACING` between two fixed nodes, held at
/// stretch `stretch` along x.
pub fn held_link(stretch: f64, switches: ModelSwitches, material: Material) -> Sheet {
    let mut network = chain(2);
    let nodes = network.nodes_mut();
    nodes.fix(0);
    nodes.fix(1);
    nodes
        .positions_mut()
        .set(1, DVec3::new(stretch * SPACING, 0.0, 0.0));
    Sheet::new(network, material, switches).unwrap()
}

/// Lattice wave speed `L0·√(𝔼·A0/(L0·m))` of the paper's links, m/s.
pub fn lattice_speed() -> f64 {
    SPACING * (70e9 * AREA / (SPACING * NODE_MASS)).sqrt()
}

/// Relative difference `|a − b|/|b|`.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Every history row of a run, as text (to the last bit of every column).
pub fn history_rows(sim: &maille::simulation::Simulation) -> Vec<String> {
    sim.history()
        .rows
        .iter()
        .map(|r| format!("{r:?}"))
        .collect()
}

/// A world for an impact: no gravity, rapier steps of 1 µs, and rapier's
/// speed cap lifted (a projectile at hundreds of m/s).
pub fn impact_world() -> PhysicsWorld {
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::ZERO;
    world.integration_parameters.dt = 1e-6;
    ChainMailPipeline::lift_speed_cap(&mut world.integration_parameters);
    world
}

/// Every node's position, to the bit.
pub fn position_bits(sheet: &Sheet) -> Vec<[u64; 3]> {
    sheet
        .network()
        .nodes()
        .positions()
        .iter()
        .map(|p| p.to_array().map(f64::to_bits))
        .collect()
}

/// A 21² patch 15 mm wide held by its edges on a fixed frame, and the
/// paper's 4.4 g sphere at `speed` (m/s) just below it (its centre at
/// `z`, m), its collider
/// asking for contact-force events past `threshold` (N) if given; no
/// gravity, 1 µs rapier steps.
pub struct Struck {
    pub world: PhysicsWorld,
    pub sheets: SheetSet,
    pub pipeline: ChainMailPipeline,
    pub ball: RigidBodyHandle,
    /// The sheet's handle.
    pub sheet: SheetHandle,
}

pub fn struck(speed: f64, z: f64, threshold: Option<f64>) -> Struck {
    let mut world = impact_world();
    let network = SquareGrid {
        side: 0.015,
        ..SquareGrid::paper().nodes_per_side(21)
    }
    .build()
    .unwrap();
    let edges = NodeSelection::edges(&network).unwrap();
    let sheet = Sheet::new(network, Material::aluminium(), ModelSwitches::default()).unwrap();
    let frame = world.insert_body(RigidBodyBuilder::fixed());
    let mut chain_mail = ChainMailSheet::new(sheet);
    chain_mail.attach(&edges, frame, &world.bodies).unwrap();
    let mut sheets = SheetSet::new();
    let sheet = sheets.insert(chain_mail);
    let mut collider = ColliderBuilder::ball(3.35e-3).mass(4.4e-3);
    if let Some(t) = threshold {
        collider = collider
            .active_events(ActiveEvents::CONTACT_FORCE_EVENTS)
            .contact_force_event_threshold(t);
    }
    let (ball, collider) = world.insert(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(0.0, 0.0, z))
            .linvel(Vector::new(0.0, 0.0, speed)),
        collider,
    );
    let mut pipeline = ChainMailPipeline::new();
    pipeline.couple(collider, &world.colliders).unwrap();
    Struck {
        world,
        sheets,
        pipeline,
        ball,
        sheet,
    }
}
