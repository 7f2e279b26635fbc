//! A sheet hung by its edges on a heavy free frame, hit at its centre by the
//! paper's sphere at 400 m/s: the sheet stops or slows the sphere and the
//! frame recoils.
//!
//! `cargo run --release --example sheet_on_frame`

// The casts to `Real` keep the example right for the f32 build too.
#![allow(clippy::unnecessary_cast)]

use maille::coupling::rapier::{ChainMailPipeline, ChainMailSheet, SheetSet};
use maille::material::{Material, ModelSwitches};
use maille::network::{NodeSelection, SquareGrid};
use maille::rapier::prelude::*;
use maille::sheet::Sheet;

fn main() -> Result<(), maille::MailleError> {
    let network = SquareGrid::paper().build()?;
    let edges = NodeSelection::edges(&network)?;
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::ZERO;
    world.integration_parameters.normalized_max_linear_velocity = Real::MAX;
    world.integration_parameters.dt = 5e-7;

    // A square steel frame around the sheet: four bars, 50 g in all. Not
    // coupled: the sheet only hangs on it.
    let frame = world.insert_body(RigidBodyBuilder::dynamic());
    for (x, y, hx, hy) in [
        (0.040, 0.0, 0.002, 0.042),
        (-0.040, 0.0, 0.002, 0.042),
        (0.0, 0.040, 0.042, 0.002),
        (0.0, -0.040, 0.042, 0.002),
    ] {
        world.insert_collider(
            ColliderBuilder::cuboid(hx, hy, 0.002)
                .translation(Vector::new(x, y, 0.0))
                .mass(0.0125),
            Some(frame),
        );
    }
    let mut chain_mail = ChainMailSheet::new(Sheet::new(
        network,
        Material::aluminium(),
        ModelSwitches::default(),
    )?);
    chain_mail.attach(&edges, frame, &world.bodies)?;
    let mut sheets = SheetSet::new();
    let sheet = sheets.insert(chain_mail);

    let (ball, collider) = world.insert(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(0.0, 0.0, -3.35e-3))
            .linvel(Vector::new(0.0, 0.0, 400.0)),
        ColliderBuilder::ball(3.35e-3).mass(4.4e-3),
    );
    let mut pipeline = ChainMailPipeline::new();
    pipeline.couple(collider, &world.colliders)?;
    // The energy ledger of sheet and bodies (rapier's kinetic energies).
    let kinetic = |w: &PhysicsWorld| -> f64 {
        w.bodies
            .iter()
            .map(|(_, rb)| rb.kinetic_energy() as f64)
            .sum()
    };
    let initial = sheets[sheet].sheet().ledger(kinetic(&world), 0.0).total();
    println!("  t µs  sphere m/s  frame m/s   broken");
    for step in 1..=200 {
        pipeline.step_world(&mut world, &mut sheets)?;
        if step % 20 == 0 {
            println!(
                "{:6.1} {:10.1} {:10.3} {:8}",
                step as f64 * 0.5,
                world.bodies[ball].linvel().z,
                world.bodies[frame].linvel().z,
                sheets[sheet].sheet().totals().broken_links
            );
        }
    }
    let (m_ball, m_frame) = (world.bodies[ball].mass(), world.bodies[frame].mass());
    let sheet_p: Real = {
        let n = sheets[sheet].sheet().network().nodes();
        n.velocities()
            .iter()
            .zip(n.masses())
            .map(|(v, m)| m * v.z)
            .sum::<f64>() as Real
    };
    let total =
        m_ball * world.bodies[ball].linvel().z + m_frame * world.bodies[frame].linvel().z + sheet_p;
    let ledger = sheets[sheet].sheet().ledger(kinetic(&world), initial);
    println!(
        "\nafter 100 µs: sphere {:.1} m/s, frame ({:.0} g) recoiling at {:.3} m/s; momentum along z {:.6} N·s of {:.6} at the start; energy ledger error {:.1e}",
        world.bodies[ball].linvel().z,
        m_frame * 1e3,
        world.bodies[frame].linvel().z,
        total,
        m_ball * 400.0,
        ledger.balance_error()
    );
    Ok(())
}
