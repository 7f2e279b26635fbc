//! The paper's projectile through the fixed-edge sheet, in a rapier scene
//! through the plugin: rapier steps of 1 µs, the sheet substepped inside.
//!
//! `cargo run --release --example ballistic_sphere`

use maille::coupling::rapier::{ChainMailPipeline, ChainMailSheet, SheetSet};
use maille::material::{Material, ModelSwitches};
use maille::network::{NodeSelection, SquareGrid};
use maille::rapier::prelude::*;
use maille::sheet::Sheet;

fn main() -> Result<(), maille::MailleError> {
    let mut network = SquareGrid::paper().build()?;
    let edges = NodeSelection::edges(&network)?;
    network.fix(&edges);
    let mut sheets = SheetSet::new();
    let sheet = sheets.insert(ChainMailSheet::new(Sheet::new(
        network,
        Material::aluminium(),
        ModelSwitches::default(),
    )?));

    let mut world = PhysicsWorld::new();
    world.gravity = Vector::ZERO;
    world.integration_parameters.normalized_max_linear_velocity = Real::MAX; // ballistic: lift the 400 m/s cap
    world.integration_parameters.dt = 1e-6;
    let (ball, collider) = world.insert(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(0.0, 0.0, -3.35e-3))
            .linvel(Vector::new(0.0, 0.0, 600.0)),
        ColliderBuilder::ball(3.35e-3).mass(4.4e-3),
    );
    let mut pipeline = ChainMailPipeline::new();
    pipeline.couple(collider, &world.colliders)?;

    println!("  t µs   v m/s   broken   substeps");
    for step in 1..=40 {
        let report = pipeline.step_world(&mut world, &mut sheets)?;
        for w in &report.warnings {
            println!("warning: {w}");
        }
        if step % 4 == 0 {
            println!(
                "{:6.1} {:7.1} {:8} {:10}",
                step as f64,
                world.bodies[ball].linvel().z,
                sheets[sheet].sheet().totals().broken_links,
                report.substeps
            );
        }
    }
    let z = world.bodies[ball].translation().z;
    println!(
        "\nafter 40 µs the sphere is {:.1} mm past the sheet's plane at {:.1} m/s; {} links broke; hottest node {:.0} K",
        z * 1e3,
        world.bodies[ball].linvel().z,
        sheets[sheet].sheet().totals().broken_links,
        sheets[sheet].sheet().totals().max_temperature
    );
    Ok(())
}
