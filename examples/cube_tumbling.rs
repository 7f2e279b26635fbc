//! A steel cube striking the sheet edge-first and off-centre: the sheet
//! pushes back harder on one side of the edge, and the cube gains spin.
//!
//! `cargo run --release --example cube_tumbling`

// The casts to `Real` keep the example right for the f32 build too.
#![allow(clippy::unnecessary_cast)]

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
    world.integration_parameters.normalized_max_linear_velocity = Real::MAX;
    world.integration_parameters.dt = 5e-7;

    let half = 2.5e-3;
    // An edge along y leads (45° about y), the cube tilted 20° about x, and
    // aimed 10 mm off the sheet's centre.
    let rotation = Rotation::from_rotation_x(0.35)
        * Rotation::from_rotation_y(std::f64::consts::FRAC_PI_4 as Real);
    // The cube's lowest corner below its centre: half its extent along z.
    let lowest = half
        * ((rotation * Vector::X).z.abs()
            + (rotation * Vector::Y).z.abs()
            + (rotation * Vector::Z).z.abs());
    let (cube, collider) = world.insert(
        RigidBodyBuilder::dynamic()
            .pose(Pose::from_parts(
                Vector::new(0.01, 0.0, -lowest - 1e-5),
                rotation,
            ))
            .linvel(Vector::new(0.0, 0.0, 400.0)),
        ColliderBuilder::cuboid(half, half, half).density(7850.0),
    );
    let mut pipeline = ChainMailPipeline::new();
    pipeline.couple(collider, &world.colliders)?;
    println!("  t µs    v_z m/s   spin rad/s  (x, y, z)");
    for step in 1..=120 {
        pipeline.step_world(&mut world, &mut sheets)?;
        if step % 20 == 0 {
            let rb = &world.bodies[cube];
            let w = rb.angvel();
            println!(
                "{:6.1} {:10.1}   ({:8.0}, {:8.0}, {:8.0})",
                step as f64 * 0.5,
                rb.linvel().z,
                w.x,
                w.y,
                w.z
            );
        }
    }
    let rb = &world.bodies[cube];
    println!(
        "\nthe {:.0} g cube leaves at {:.1} m/s spinning at {:.0} rad/s; {} links broken",
        rb.mass() * 1e3,
        rb.linvel().length(),
        rb.angvel().length(),
        sheets[sheet].sheet().totals().broken_links
    );
    Ok(())
}
