//! The paper's 105 × 105 aluminium sheet, held at its edges, sagging
//! under gravity in a rapier scene stepped at 1/60 s: one backward Euler
//! step of the sheet a rapier step (117 000 explicit substeps each), for
//! 1 s of scene time. Prints the centre's sag, the sheet steps and the
//! wall time per rapier step.
//!
//! `cargo run --release --example sag_paper_sheet`

// The casts to `Real` keep the example right for the f32 build too.
#![allow(clippy::unnecessary_cast)]
use maille::coupling::rapier::{ChainMailPipeline, ChainMailSheet, SheetSet};
use maille::integrators::{BackwardEulerSettings, IntegratorSettings, TimeStep};
use maille::material::{Material, ModelSwitches};
use maille::network::{NodeSelection, SquareGrid};
use maille::rapier::prelude::*;
use maille::sheet::Sheet;
use std::time::Instant;

fn main() -> Result<(), maille::MailleError> {
    let dt = 1.0 / 60.0;
    let mut network = SquareGrid::paper().build()?;
    let edges = NodeSelection::edges(&network)?;
    network.fix(&edges);
    let centre = network.nodes().len() / 2;
    let sheet = Sheet::new(network, Material::aluminium(), ModelSwitches::default())?;
    let explicit_substeps = (dt / (0.4 * sheet.critical_time_step())).ceil();
    let mut sheets = SheetSet::new();
    let handle = sheets.insert(ChainMailSheet::new(sheet).with_integrator(
        &IntegratorSettings::BackwardEuler(BackwardEulerSettings {
            max_step: dt,
            ..Default::default()
        }),
        TimeStep::default(),
    ));
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::new(0.0, 0.0, -9.81);
    world.integration_parameters.dt = dt as Real;
    let mut pipeline = ChainMailPipeline::new();
    println!("  t s   centre z µm   sheet steps   wall ms");
    let mut walls = Vec::new();
    let mut before = 0;
    for step in 1..=60 {
        let t = Instant::now();
        pipeline.step_world(&mut world, &mut sheets)?;
        walls.push(t.elapsed().as_secs_f64() * 1e3);
        let s = sheets[handle].sheet();
        if step % 6 == 0 {
            println!(
                "{:5.2} {:13.3} {:13} {:9.1}",
                step as f64 * dt,
                s.network().nodes().position(centre).z * 1e6,
                s.totals().steps - before,
                walls[walls.len() - 1]
            );
        }
        before = s.totals().steps;
    }
    let s = sheets[handle].sheet();
    let l = s.ledger(0.0, 0.0);
    let mut sorted = walls.clone();
    sorted.sort_by(f64::total_cmp);
    let settled: Vec<f64> = walls[30..].to_vec();
    let mut settled_sorted = settled.clone();
    settled_sorted.sort_by(f64::total_cmp);
    println!(
        "\nafter 1 s at 1/60 s: centre sagged {:.2} µm; {} sheet steps for 60 rapier steps (explicit: {explicit_substeps} a rapier step); \
         wall per rapier step median {:.0} ms (the last 30: {:.0} ms), slowest {:.0} ms; kinetic energy {:.1e} J; ledger error {:.1e}",
        -s.network().nodes().position(centre).z * 1e6,
        s.totals().steps,
        sorted[sorted.len() / 2],
        settled_sorted[settled_sorted.len() / 2],
        sorted[sorted.len() - 1],
        l.kinetic_nodes,
        l.balance_error(),
    );
    Ok(())
}
