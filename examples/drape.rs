//! A soft chain-mail sheet dropped under gravity onto a box, in a rapier
//! scene that also holds other bodies, at rapier's usual 1/240 s step: the
//! sheet drapes over the box and comes to rest, while rapier's own bodies
//! fall and settle beside it.
//!
//! The model has no damping of its own; this scene sets the link damping
//! (damping ratio 0.3), and the ledger books what it dissipates.
//!
//! `cargo run --release --example drape`

use maille::coupling::rapier::{ChainMailPipeline, ChainMailSheet, SheetSet};
use maille::material::{Material, ModelSwitches};
use maille::network::{LinkArea, SquareGrid};
use maille::rapier::prelude::*;
use maille::sheet::Sheet;

fn main() -> Result<(), maille::MailleError> {
    // 21 × 21 nodes over 0.3 m, 1 g a node, links of 1 kN/m.
    let grid = SquareGrid {
        nodes_per_side: 21,
        side: 0.3,
        node_mass: 1e-3,
        link_area: LinkArea::Explicit(1e-5),
        ..SquareGrid::paper()
    };
    let h = grid.spacing();
    let youngs = 1e3 * h / 1e-5;
    let zeta = 0.3;
    let material = Material {
        youngs_modulus: youngs,
        link_damping: 2.0 * zeta * (youngs * 1e-3 * h / 1e-5).sqrt(),
        ..Material::aluminium()
    };
    let mut network = grid.build()?;
    for c in network.nodes_mut().positions_mut().components_mut()[2].iter_mut() {
        *c += 0.15; // 15 cm above the box
    }
    let sheet = Sheet::new(network, material, ModelSwitches::elastic())?;
    let mut sheets = SheetSet::new();
    let handle = sheets.insert(ChainMailSheet::new(sheet).with_friction(0.5));

    let mut world = PhysicsWorld::new(); // gravity −9.81 along y by default: use z
    world.gravity = Vector::new(0.0, 0.0, -9.81);
    world.integration_parameters.dt = 1.0 / 240.0;
    let ground = world.insert_body(RigidBodyBuilder::fixed());
    let ground_collider = world.insert_collider(
        ColliderBuilder::cuboid(1.0, 1.0, 0.05).translation(Vector::new(0.0, 0.0, -0.15)),
        Some(ground),
    );
    let boxed = world.insert_body(RigidBodyBuilder::fixed());
    let box_collider = world.insert_collider(
        ColliderBuilder::cuboid(0.06, 0.06, 0.05).translation(Vector::new(0.0, 0.0, -0.05)),
        Some(boxed),
    );
    // Other bodies, rapier's own: balls falling onto the ground beside the box.
    let mut balls = Vec::new();
    for k in 0..4 {
        let x = -0.3 + 0.2 * k as Real;
        let (b, _) = world.insert(
            RigidBodyBuilder::dynamic().translation(Vector::new(x, 0.4, 0.2 + 0.05 * k as Real)),
            ColliderBuilder::ball(0.03).restitution(0.3),
        );
        balls.push(b);
    }
    let mut pipeline = ChainMailPipeline::new();
    pipeline.couple(box_collider, &world.colliders)?;
    pipeline.couple(ground_collider, &world.colliders)?;

    println!("  t s   sheet KE J   lowest node z m   nodes on the box   ball heights m   substeps");
    for step in 1..=720 {
        let report = pipeline.step_world(&mut world, &mut sheets)?;
        if step % 60 == 0 {
            let s = sheets[handle].sheet();
            let lowest = s
                .network()
                .nodes()
                .positions()
                .iter()
                .map(|p| p.z)
                .fold(f64::INFINITY, f64::min);
            let heights: Vec<String> = balls
                .iter()
                .map(|b| format!("{:.3}", world.bodies[*b].translation().z))
                .collect();
            println!(
                "{:5.2} {:11.2e} {:16.4} {:18} {:>16} {:10}",
                step as f64 / 240.0,
                s.totals().kinetic_energy,
                lowest,
                report.nodes_in_contact,
                heights.join(" "),
                report.substeps
            );
        }
    }
    let s = sheets[handle].sheet();
    let l = s.ledger(0.0, 0.0);
    let centre = s.network().nodes().position(10 + 21 * 10);
    println!(
        "\nafter 3 s the sheet rests on the box (centre at z = {:.4} m, the box top at 0); kinetic energy {:.1e} J; \
         damping dissipated {:.3} J, contact {:.3} J, stored {:.3} J, gravity did {:.3} J: the ledger closes to {:.1} %",
        centre.z,
        l.kinetic_nodes,
        l.damping,
        l.contact_dissipation,
        l.elastic,
        l.external_work,
        100.0 * l.imbalance() / l.external_work
    );
    Ok(())
}
