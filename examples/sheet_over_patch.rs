//! Two different sheets that touch, in a rapier scene: a 41 × 41 sheet of
//! chain mail over 30 mm, hung by its edges on a fixed frame, and a free
//! 21 × 21 patch of the same rings (15 mm) 1.5 mm behind it, struck at
//! their centre by a 4.4 g steel sphere at 600 m/s.
//!
//! `cargo run --release --example sheet_over_patch`
//!
//! The two are joined into one `Sheet` (`Network::join`: the patch's
//! nodes and links follow the sheet's), whose self contact keeps every
//! ring twice its contact radius from any ring it is not linked to, in
//! either part. Two sheets inserted apart into a `SheetSet` do not touch
//! each other (the pipeline warns when they can meet): join sheets that
//! can meet. The scenario file's `[[sheets]]` does the same.

use maille::coupling::rapier::{ChainMailPipeline, ChainMailSheet, SheetSet};
use maille::glam::DVec3;
use maille::material::{Material, ModelSwitches};
use maille::network::{Network, SheetPose, SquareGrid};
use maille::rapier::prelude::*;
use maille::sheet::Sheet;

pub fn main() -> Result<(), maille::MailleError> {
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::ZERO;
    world.integration_parameters.dt = 1e-6; // s; the sheet substeps inside
    ChainMailPipeline::lift_speed_cap(&mut world.integration_parameters);

    // The front sheet and the patch behind it along +z, the way the sphere
    // flies, both of 0.75 mm links.
    let front = SquareGrid {
        side: 0.03, // m
        ..SquareGrid::paper().nodes_per_side(41)
    };
    let patch = SquareGrid {
        side: 0.015, // m
        ..SquareGrid::paper().nodes_per_side(21)
    };
    let behind = SheetPose::in_plane(DVec3::new(0.0, 0.0, 1.5e-3), DVec3::Z, DVec3::X)?;
    let network = Network::join(&[front.build()?, patch.build_at(behind)?])?;
    let (front_nodes, front_links) = (41 * 41, front.build()?.links().len());
    let sheet = Sheet::new(network, Material::aluminium(), ModelSwitches::default())?;
    let frame = world.insert_body(RigidBodyBuilder::fixed());
    let mut chain_mail = ChainMailSheet::new(sheet);
    // The front sheet's edges (its node indices are the joined sheet's).
    chain_mail.attach(&front.edges(), frame, &world.bodies)?;
    let mut sheets = SheetSet::new();
    let handle = sheets.insert(chain_mail);

    let (ball, collider) = world.insert(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(0.0, 0.0, -3.35e-3)) // touching the sheet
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
    let intact = sheet.network().links().intact();
    let broken = |links: &[bool]| links.iter().filter(|ok| !**ok).count();
    let nodes = sheet.network().nodes();
    let deepest_patch = (front_nodes..nodes.len())
        .map(|i| nodes.position(i).z)
        .fold(f64::NEG_INFINITY, f64::max);
    println!(
        "sheet over patch after 60 µs: sphere at {:.1} m/s; links broken: sheet {}, patch {}; \
         the patch's farthest node at z = {:.2} mm; smallest gap between rings {}",
        world.bodies[ball].linvel().z,
        broken(&intact[..front_links]),
        broken(&intact[front_links..]),
        deepest_patch * 1e3,
        sheet
            .min_contact_gap()
            .map_or("none near".into(), |g| format!("{:.3} µm", g * 1e6)),
    );
    Ok(())
}
