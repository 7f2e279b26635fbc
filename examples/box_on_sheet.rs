//! A game scene (issue 24's): y-up, rapier's default 1/60 s, the paper's
//! aluminium sheet at `SquareGrid::paper_at(41)` posed flat (normal +y), its
//! four edges pinned (fixed nodes), stepped in `StepMode::LargeStep`, and a
//! 2 cm dynamic box dropped onto its centre from 5 cm, 300 frames.
//!
//! `cargo run --release --example box_on_sheet` (`N=21`, `MASS=0.005`,
//! `PIN=corners`, `FRAMES=…`, `VERBOSE=1`). The last line gives the median and max frame time, the
//! box's fastest upward speed, its final height above the sheet, and the
//! scene's largest energy above its start (gravity's potential included).
//! The box is solved with the sheet (its centre and rotation are unknowns
//! of the large step's Newton solve, `integrators/backward_euler/bodies.rs`),
//! so it is caught and rests; before, its velocity lagged its impulse by
//! the step and it was thrown (+15.4 m/s for the 0.5 kg box on 21²).

// The casts to `Real` keep the example right for the f32 build too.
#![allow(clippy::unnecessary_cast)]

use maille::coupling::StepMode;
use maille::coupling::rapier::{ChainMailPipeline, ChainMailSheet, SheetSet};
use maille::glam::DVec3;
use maille::integrators::BackwardEulerSettings;
use maille::material::{Material, ModelSwitches};
use maille::network::{SheetPose, SquareGrid};
use maille::rapier::prelude::*;
use maille::sheet::Sheet;
use std::time::Instant;

fn env<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

fn main() -> Result<(), maille::MailleError> {
    let n: usize = env("N", 41);
    let mass: f64 = env("MASS", 0.5);
    let frames: usize = env("FRAMES", 300);
    let dt = 1.0 / 60.0;
    let grid = SquareGrid::paper_at(n);
    let pose = SheetPose::in_plane(DVec3::ZERO, DVec3::Y, DVec3::X)?;
    let mut network = grid.build_at(pose)?;
    // `PIN=corners`: two corners of one side pinned, the sheet hanging
    // from them; else its four edges.
    if std::env::var("PIN").is_ok_and(|p| p == "corners") {
        let two =
            maille::network::NodeSelection::from_indices("two corners", vec![0, n as u32 - 1])?;
        network.fix(&two);
    } else {
        network.fix(&grid.edges());
    }
    let sheet = Sheet::new(network, Material::aluminium(), ModelSwitches::default())?;
    let mut sheets = SheetSet::new();
    let handle = sheets.insert(
        ChainMailSheet::new(sheet)
            .with_friction(
                std::env::var("FRICTION")
                    .ok()
                    .and_then(|s| s.parse().ok())
                    .unwrap_or(0.0),
            )
            .with_mode(StepMode::LargeStep(BackwardEulerSettings {
                max_step: dt,
                ..Default::default()
            }))
            .with_gravity(DVec3::new(0.0, -9.81, 0.0)),
    );
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::new(0.0, -9.81, 0.0);
    let half = 0.01;
    let (body, collider) = world.insert(
        RigidBodyBuilder::dynamic().translation(Vector::new(0.0, 0.05 + half, 0.0)),
        ColliderBuilder::cuboid(half as Real, half as Real, half as Real).mass(mass as Real),
    );
    let mut pipeline = ChainMailPipeline::new();
    pipeline.couple(collider, &world.colliders)?;
    // The scene's energy: the box's kinetic and gravity's potential, the
    // sheet's kinetic, elastic, heat and gravity's potential (J).
    let energy = |world: &PhysicsWorld, sheets: &SheetSet| -> f64 {
        let rb = &world.bodies[body];
        let v = rb.linvel();
        let y = rb.translation().y as f64;
        let kinetic = 0.5 * mass * (v.x * v.x + v.y * v.y + v.z * v.z) as f64;
        let sheet = sheets[handle].sheet();
        let t = sheet.totals();
        let nodes = sheet.network().nodes();
        let potential: f64 = nodes
            .positions()
            .iter()
            .zip(nodes.masses())
            .map(|(x, m)| m * 9.81 * x.y)
            .sum();
        kinetic + mass * 9.81 * y + t.kinetic_energy + t.elastic_energy + t.heat_content + potential
    };
    let start_energy = energy(&world, &sheets);
    let (mut walls, mut fastest_up, mut excess) = (Vec::new(), 0.0_f64, f64::NEG_INFINITY);
    let mut stopped = None;
    for frame in 0..frames {
        let t0 = Instant::now();
        let report = match pipeline.step_world(&mut world, &mut sheets) {
            Ok(r) => r,
            Err(e) => {
                println!("frame {frame}: {e}");
                stopped = Some(frame);
                break;
            }
        };
        walls.push(t0.elapsed().as_secs_f64() * 1e3);
        let vy = world.bodies[body].linvel().y as f64;
        fastest_up = fastest_up.max(vy);
        excess = excess.max(energy(&world, &sheets) - start_energy);
        if std::env::var("VERBOSE").is_ok() {
            println!(
                "frame {frame}: box y {:.4} m, vy {vy:+.3} m/s; {} sheet steps, {} Newton iterations, {} nodes in contact; the sheet's contact column {:.3e} J, damping column {:.3e} J",
                world.bodies[body].translation().y,
                report.sheets[0].steps,
                report.sheets[0].iterations,
                report.nodes_in_contact,
                sheets[handle].sheet().totals().contact_dissipation,
                sheets[handle].sheet().totals().damping_dissipation,
            );
        }
    }
    walls.sort_by(f64::total_cmp);
    let ran = stopped.map_or(format!("{frames} frames"), |f| {
        format!("stopped at frame {f} of {frames}")
    });
    let sheet_top = sheets[handle]
        .sheet()
        .network()
        .nodes()
        .positions()
        .iter()
        .map(|x| x.y)
        .fold(f64::NEG_INFINITY, f64::max);
    let height = world.bodies[body].translation().y as f64 - half - sheet_top;
    println!(
        "box on sheet {n}×{n}, {mass} kg, {ran} at 1/60 s: median {:.1} ms, max {:.1} ms a frame; fastest upward {fastest_up:.3} m/s; final height above the sheet {:.1} mm; energy above start {excess:.3e} J",
        walls.get(walls.len() / 2).copied().unwrap_or(f64::NAN),
        walls.last().copied().unwrap_or(f64::NAN),
        height * 1e3
    );
    Ok(())
}
