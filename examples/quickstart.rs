//! README's plugin section, whole: a 41 × 41 chain-mail sheet of the
//! paper's aluminium hung by its edges on a fixed frame, struck at its
//! centre by a 4.4 g steel sphere at 600 m/s, in a rapier world.
//!
//! `cargo run --release --example quickstart`
//!
//! The sheet lies in the x–y plane, centred on the origin; the sphere flies
//! along +z. README shows this file as it is, and a test runs it.

use maille::coupling::rapier::{ChainMailPipeline, ChainMailSheet, SheetSet};
use maille::material::{Material, ModelSwitches};
use maille::network::{NodeSelection, SquareGrid};
use maille::rapier::prelude::*;
use maille::sheet::Sheet;

pub fn main() -> Result<(), maille::MailleError> {
    // The world: no gravity over the 60 µs of an impact, and rapier's
    // 400 m/s speed cap lifted (a coupled body at the cap is an error).
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::ZERO;
    world.integration_parameters.dt = 1e-6; // s; the sheet substeps inside
    ChainMailPipeline::lift_speed_cap(&mut world.integration_parameters);

    // The sheet: 41 × 41 nodes over 30 mm, the paper's node mass and links.
    let grid = SquareGrid {
        side: 0.03, // m
        ..SquareGrid::paper().nodes_per_side(41)
    };
    let network = grid.build()?;
    let edges = NodeSelection::edges(&network)?; // select before the sheet takes the network
    let sheet = Sheet::new(network, Material::aluminium(), ModelSwitches::default())?;

    // A fixed frame the edges hang on (attached nodes follow their body).
    let frame = world.insert_body(RigidBodyBuilder::fixed());
    let mut chain_mail = ChainMailSheet::new(sheet);
    chain_mail.attach(&edges, frame, &world.bodies)?;
    let mut sheets = SheetSet::new();
    let handle = sheets.insert(chain_mail);

    // The projectile: a rapier body like any other, coupled to the sheets.
    let (ball, collider) = world.insert(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(0.0, 0.0, -3.35e-3)) // touching the sheet
            .linvel(Vector::new(0.0, 0.0, 600.0)),
        ColliderBuilder::ball(3.35e-3).mass(4.4e-3),
    );
    let mut pipeline = ChainMailPipeline::new();
    pipeline.couple(collider, &world.colliders)?; // refuses shapes it cannot touch

    // One call per rapier step: sheet substeps, rapier's step, hand-back.
    for _ in 0..60 {
        let report = pipeline.step_world(&mut world, &mut sheets)?;
        for warning in &report.warnings {
            println!("warning: {warning}"); // typed: maille::Warning
        }
    }
    let totals = sheets[handle].sheet().totals();
    println!(
        "after 60 µs: sphere at {:.1} m/s, {} links broken, hottest node {:.0} K",
        world.bodies[ball].linvel().z,
        totals.broken_links,
        totals.max_temperature
    );
    Ok(())
}
