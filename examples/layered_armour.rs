//! Layered armour in a rapier scene: two layers of 41 × 41 chain mail over
//! 30 mm, 1.5 mm apart, hung by their edges on a fixed frame and struck at
//! their centre by a 4.4 g steel sphere at 600 m/s.
//!
//! `cargo run --release --example layered_armour`
//!
//! The layers are one `Sheet` (`SquareGrid::layers`): they touch through
//! the sheet's self contact, each ring kept twice its contact radius (half
//! the 0.75 mm link spacing) from any ring it is not linked to. Two sheets
//! inserted apart into a `SheetSet` touch too, through the pipeline's
//! contact between sheets (`PipelineParameters::sheet_contact`), which can
//! give each its own material; one sheet is the cheaper. `LAYERS` (default
//! 2) sets the count.

use maille::coupling::rapier::{ChainMailPipeline, ChainMailSheet, SheetSet};
use maille::material::{Material, ModelSwitches};
use maille::network::SquareGrid;
use maille::rapier::prelude::*;
use maille::sheet::Sheet;

pub fn main() -> Result<(), maille::MailleError> {
    let layers: usize = std::env::var("LAYERS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2);
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::ZERO;
    world.integration_parameters.dt = 1e-6; // s; the sheet substeps inside
    ChainMailPipeline::lift_speed_cap(&mut world.integration_parameters);

    // The layers: the same grid repeated 1.5 mm behind the first along +z,
    // the way the sphere flies; `edges()` selects every layer's edges by
    // grid index.
    let grid = SquareGrid {
        side: 0.03, // m
        layers,
        layer_spacing: 1.5e-3, // m, at least twice the contact radius
        ..SquareGrid::paper().nodes_per_side(41)
    };
    let sheet = Sheet::new(
        grid.build()?,
        Material::aluminium(),
        ModelSwitches::default(),
    )?;
    let frame = world.insert_body(RigidBodyBuilder::fixed());
    let mut chain_mail = ChainMailSheet::new(sheet);
    chain_mail.attach(&grid.edges(), frame, &world.bodies)?;
    let mut sheets = SheetSet::new();
    let handle = sheets.insert(chain_mail);

    let (ball, collider) = world.insert(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(0.0, 0.0, -3.35e-3)) // touching the first layer
            .linvel(Vector::new(0.0, 0.0, 600.0)),
        ColliderBuilder::ball(3.35e-3).mass(4.4e-3),
    );
    let mut pipeline = ChainMailPipeline::new();
    pipeline.couple(collider, &world.colliders)?;

    for _ in 0..60 {
        let report = pipeline.step_world(&mut world, &mut sheets)?;
        for warning in &report.warnings {
            println!("warning: {warning}");
        }
    }
    let sheet = sheets[handle].sheet();
    let broken = sheet.network().links().broken_counts(layers);
    println!(
        "{layers} layer(s) after 60 µs: sphere at {:.1} m/s; links broken per layer {broken:?}; \
         smallest gap between rings {}",
        world.bodies[ball].linvel().z,
        sheet
            .min_contact_gap()
            .map_or("none near".into(), |g| format!("{:.3} µm", g * 1e6)),
    );
    Ok(())
}
