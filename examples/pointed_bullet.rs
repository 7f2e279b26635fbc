//! An ogive-nosed bullet — a convex hull of a tangent-ogive nose on a
//! cylindrical body, 5.56 mm across and 4 g — against the fixed-edge sheet
//! at 900 m/s.
//!
//! `cargo run --release --example pointed_bullet`

// The casts to `Real` keep the example right for the f32 build too.
#![allow(clippy::unnecessary_cast)]

use maille::coupling::rapier::{ChainMailPipeline, ChainMailSheet, SheetSet};
use maille::material::{Material, ModelSwitches};
use maille::network::{NodeSelection, SquareGrid};
use maille::rapier::prelude::*;
use maille::sheet::Sheet;

/// Points of a tangent ogive of calibre `2r` and ogive radius `rho`
/// (calibres), nose on +z at z = 0, on a cylinder of length `body`.
fn bullet(r: Real, rho_calibres: Real, body: Real) -> Vec<Vector> {
    let rho = rho_calibres * 2.0 * r;
    let length = (2.0 * rho * r - r * r).sqrt(); // nose length
    let mut pts = Vec::new();
    for i in 0..=24 {
        let z = length * i as Real / 24.0; // from the shoulder (0) to the tip
        let radius = ((rho * rho - z * z).sqrt() + r - rho).max(0.0);
        for k in 0..32 {
            let a = k as Real * std::f64::consts::TAU as Real / 32.0;
            pts.push(Vector::new(radius * a.cos(), radius * a.sin(), z - length));
        }
    }
    for k in 0..32 {
        let a = k as Real * std::f64::consts::TAU as Real / 32.0;
        pts.push(Vector::new(r * a.cos(), r * a.sin(), -length - body));
    }
    pts
}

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

    let hull = ColliderBuilder::convex_hull(&bullet(2.78e-3, 7.0, 1.2e-2))
        .expect("the profile has a hull");
    let (shot, collider) = world.insert(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(0.0, 0.0, -1e-5))
            .linvel(Vector::new(0.0, 0.0, 900.0)),
        hull.mass(4e-3),
    );
    let mut pipeline = ChainMailPipeline::new();
    pipeline.couple(collider, &world.colliders)?;
    let mut first = None;
    for step in 1..=100 {
        pipeline.step_world(&mut world, &mut sheets)?;
        if first.is_none() && sheets[sheet].sheet().totals().broken_links > 0 {
            first = Some(step as f64 * 0.5);
        }
    }
    let rb = &world.bodies[shot];
    let s = sheets[sheet].sheet().totals();
    println!(
        "ogive bullet, 4 g at 900 m/s: first link broke at {} µs; after 50 µs it flies on at {:.1} m/s, \
         {} links broken, hottest node {:.0} K",
        first.map_or("-".to_string(), |t| format!("{t:.1}")),
        rb.linvel().z,
        s.broken_links,
        s.max_temperature
    );
    Ok(())
}
