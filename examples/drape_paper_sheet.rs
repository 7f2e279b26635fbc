//! A sheet of the paper's aluminium links and node mass, 41 × 41 over the
//! paper's 76 mm (`N=105` for the paper's own grid), dropped from 5 mm
//! onto a fixed sphere in a rapier scene stepped at 1/60 s, for 1 s of
//! scene time: backward Euler steps of at most a rapier step
//! (`BackwardEulerSettings::max_step = 1/60`), halved where Newton stalls;
//! the sheet steps and the wall time per rapier step printed. The
//! explicit step would need 290 000 substeps a rapier step here.
//!
//! `cargo run --release --example drape_paper_sheet` (slow: see README,
//! "Large steps", for what it measures and why). `FRAMES` (default 60)
//! rapier steps, `TOLERANCE` Newton's (default `1e-6` of the shortest
//! link), `FRICTION` the sheet's Coulomb coefficient with the sphere
//! (default 0), `VERBOSE` a line per rapier step.

// The casts to `Real` keep the example right for the f32 build too.
#![allow(clippy::unnecessary_cast)]
use maille::coupling::rapier::{ChainMailPipeline, ChainMailSheet, SheetSet};
use maille::integrators::{BackwardEulerSettings, IntegratorSettings, TimeStep};
use maille::material::{Material, ModelSwitches};
use maille::network::SquareGrid;
use maille::rapier::prelude::*;
use maille::sheet::Sheet;
use std::time::Instant;

fn main() -> Result<(), maille::MailleError> {
    let dt = 1.0 / 60.0;
    let mut network = SquareGrid::paper()
        .nodes_per_side(
            std::env::var("N")
                .ok()
                .and_then(|s| s.parse().ok())
                .unwrap_or(41),
        )
        .build()?;
    for z in network.nodes_mut().positions_mut().components_mut()[2].iter_mut() {
        *z += 0.005;
    }
    let sheet = Sheet::new(network, Material::aluminium(), ModelSwitches::default())?;
    let explicit_substeps = (dt / (0.4 * sheet.critical_time_step())).ceil();
    let mut sheets = SheetSet::new();
    let friction: f64 = std::env::var("FRICTION")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.0);
    let handle = sheets.insert(
        ChainMailSheet::new(sheet)
            .with_friction(friction)
            .with_integrator(
                &IntegratorSettings::BackwardEuler(BackwardEulerSettings {
                    max_step: dt,
                    tolerance: std::env::var("TOLERANCE")
                        .ok()
                        .and_then(|s| s.parse().ok())
                        .unwrap_or(1e-6),
                    ..Default::default()
                }),
                TimeStep::default(),
            ),
    );
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::new(0.0, 0.0, -9.81);
    world.integration_parameters.dt = dt as Real;
    let (_, sphere) = world.insert(
        RigidBodyBuilder::fixed().translation(Vector::new(0.0, 0.0, -0.015)),
        ColliderBuilder::ball(0.015),
    );
    let mut pipeline = ChainMailPipeline::new();
    pipeline.couple(sphere, &world.colliders)?;

    println!("  t s   lowest node z mm   nodes on the sphere   sheet steps   wall ms");
    let mut walls = Vec::new();
    let (mut iterations, mut deepest, mut strain) = (Vec::new(), 0.0_f64, 0.0_f64);
    let (centre, radius) = (maille::glam::DVec3::new(0.0, 0.0, -0.015), 0.015);
    let initial = sheets[handle].sheet().ledger(0.0, 0.0).total();
    let start_steps = sheets[handle].sheet().totals().steps;
    let mut steps_before = start_steps;
    let frames: usize = std::env::var("FRAMES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(60);
    for step in 1..=frames {
        let t = Instant::now();
        let report = pipeline.step_world(&mut world, &mut sheets)?;
        let wall = t.elapsed().as_secs_f64() * 1e3;
        walls.push(wall);
        iterations.push(report.sheets[0].iterations);
        let s = sheets[handle].sheet();
        for p in s.network().nodes().positions().iter() {
            deepest = deepest.max(radius - (p - centre).length());
        }
        let links = s.network().links();
        for (e, ok) in links.strains().iter().zip(links.intact()) {
            if *ok {
                strain = strain.max(*e);
            }
        }
        let steps = s.totals().steps;
        if step % 6 == 0 {
            let lowest = s
                .network()
                .nodes()
                .positions()
                .iter()
                .map(|p| p.z)
                .fold(f64::INFINITY, f64::min);
            println!(
                "{:5.2} {:18.3} {:21} {:13} {:9.1}",
                step as f64 * dt,
                lowest * 1e3,
                report.nodes_in_contact,
                steps - steps_before,
                wall
            );
        }
        if std::env::var("VERBOSE").is_ok() {
            let r = &report.sheets[0];
            eprintln!(
                "rapier step {step}: {} sheet steps, {} Newton iterations, {} nodes in contact, {wall:.0} ms",
                r.steps, r.iterations, report.nodes_in_contact
            );
        }
        steps_before = steps;
    }
    let s = sheets[handle].sheet();
    let ledger = s.ledger(0.0, 0.0);
    walls.sort_by(f64::total_cmp);
    println!(
        "\nafter 1 s at 1/60 s: {} sheet steps for 60 rapier steps (explicit: {explicit_substeps} a rapier step); \
         wall per rapier step median {:.0} ms, slowest {:.0} ms; hottest node {:.1} K; kinetic energy {:.2e} J, \
         backward Euler dissipated {:.2e} J",
        s.totals().steps - start_steps,
        walls[walls.len() / 2],
        walls[walls.len() - 1],
        s.totals().max_temperature,
        ledger.kinetic_nodes,
        ledger.damping,
    );
    iterations.sort_unstable();
    let n = s.network().nodes().len().isqrt();
    println!(
        "drape {n}×{n} at 1/60 s: median {:.0} ms, max {:.0} ms per rapier step; Newton iterations \
         median {}; deepest in the sphere {:.1} µm; largest link strain {:.4}; ledger {:.1e}",
        walls[walls.len() / 2],
        walls[walls.len() - 1],
        iterations[iterations.len() / 2],
        deepest.max(0.0) * 1e6,
        strain,
        s.ledger(0.0, initial).balance_error(),
    );
    Ok(())
}
