//! A fragment-simulating projectile — the flat-nosed cylinder armor tests
//! use (.22 calibre: 5.46 mm across, 1.1 g) — against the fixed-edge sheet
//! at 600 m/s, at normal incidence and at 30° obliquity.
//!
//! `cargo run --release --example fragment_simulating_projectile`

use maille::coupling::rapier::{ChainMailPipeline, ChainMailSheet, SheetSet};
use maille::material::{Material, ModelSwitches};
use maille::network::{NodeSelection, SquareGrid};
use maille::rapier::prelude::*;
use maille::sheet::Sheet;

fn shot(obliquity_deg: Real) -> Result<(), maille::MailleError> {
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

    let (radius, half_length, mass) = (2.73e-3, 3.0e-3, 1.1e-3);
    let a = obliquity_deg.to_radians();
    let direction = Vector::new(a.sin(), 0.0, a.cos());
    // rapier's cylinder lies along y: turn it onto the flight direction.
    let rotation = Rotation::from_rotation_arc(Vector::Y, direction);
    // start with the flat nose just short of the sheet
    let reach = half_length * a.cos() + radius * a.sin();
    let start = -direction * (reach + 1e-5) / direction.z;
    let (fsp, collider) = world.insert(
        RigidBodyBuilder::dynamic()
            .pose(Pose::from_parts(start, rotation))
            .linvel(600.0 * direction),
        ColliderBuilder::cylinder(half_length, radius).mass(mass),
    );
    let mut pipeline = ChainMailPipeline::new();
    pipeline.couple(collider, &world.colliders)?;
    for _ in 0..120 {
        pipeline.step_world(&mut world, &mut sheets)?;
    }
    let rb = &world.bodies[fsp];
    let s = sheets[sheet].sheet().totals();
    println!(
        "obliquity {:>2}°: residual speed along the line of flight {:6.1} m/s (of 600), {:4} links broken, \
         spin {:7.0} rad/s, hottest node {:.0} K",
        obliquity_deg,
        rb.linvel().dot(direction),
        s.broken_links,
        rb.angvel().length(),
        s.max_temperature
    );
    Ok(())
}

fn main() -> Result<(), maille::MailleError> {
    println!(
        "fragment-simulating projectile, 1.1 g, 5.46 mm, 600 m/s, on the fixed-edge sheet, 60 µs"
    );
    shot(0.0)?;
    shot(30.0)?;
    Ok(())
}
