//! A 41 × 41 sheet of the paper's aluminium (the paper's areal mass,
//! `SquareGrid::paper_at(41)`), hung by its edges on a free 200 g frame,
//! dropped 5 mm onto an open box, left to settle, and then struck at its
//! centre by the paper's sphere (4.4 g, r = 3.35 mm) at 600 m/s, in a
//! rapier scene stepped at 1/240 s. Run twice: all explicit
//! (`StepMode::Explicit`, no substep budget) and switched
//! (`StepMode::Auto`: large implicit steps through the drop and the rest,
//! explicit substeps from the step the sphere is near until the sheet is
//! calm). The last lines compare rest shape, sheet energy, the sphere's
//! residual velocity, broken links and wall time.
//!
//! `cargo run --release --example drop_then_strike` (about 2.5 minutes,
//! the all-explicit run nearly all of it; `REST=0.1` shortens the
//! settling from 0.5 s of scene time, `ONLY=switched` runs one of the two,
//! `VERBOSE=1` prints every rapier step)

// The casts to `Real` keep the example right for the f32 build too.
#![allow(clippy::unnecessary_cast)]

use maille::coupling::rapier::{ChainMailPipeline, ChainMailSheet, SheetSet};
use maille::coupling::{StepKind, StepMode, SwitchRule};
use maille::material::{Material, ModelSwitches};
use maille::network::SquareGrid;
use maille::rapier::prelude::*;
use maille::sheet::Sheet;
use std::time::Instant;

/// What one run gave.
struct Outcome {
    /// Centre node below the frame's edge nodes before the strike, m.
    sag: f64,
    /// The sheet's kinetic and elastic energy before the strike, J.
    energy: f64,
    /// The sphere's velocity along z after the strike, m/s.
    residual: f64,
    broken: usize,
    /// Rapier steps taken explicitly, of all.
    explicit_steps: usize,
    steps: usize,
    substeps: u64,
    wall: f64,
    /// Wall time of the drop and the settling, s.
    rest_wall: f64,
    /// The node heights before the strike, m.
    shape: Vec<f64>,
}

fn run(mode: StepMode, rest: f64) -> Result<Outcome, maille::MailleError> {
    let dt = 1.0 / 240.0;
    let grid = SquareGrid::paper_at(41);
    let network = grid.build()?;
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::new(0.0, 0.0, -9.81);
    world.integration_parameters.dt = dt as Real;
    ChainMailPipeline::lift_speed_cap(&mut world.integration_parameters);

    // The frame: four steel bars around the sheet, 200 g, not coupled (the
    // sheet hangs on it). The box: four fixed walls under the bars, 5 mm
    // below them, open in the middle.
    let frame = world.insert_body(RigidBodyBuilder::dynamic().can_sleep(false));
    let walls = world.insert_body(RigidBodyBuilder::fixed());
    for (x, y, hx, hy) in [
        (0.040, 0.0, 0.002, 0.042),
        (-0.040, 0.0, 0.002, 0.042),
        (0.0, 0.040, 0.042, 0.002),
        (0.0, -0.040, 0.042, 0.002),
    ] {
        world.insert_collider(
            ColliderBuilder::cuboid(hx, hy, 0.002)
                .translation(Vector::new(x, y, 0.0))
                .mass(0.05),
            Some(frame),
        );
        world.insert_collider(
            ColliderBuilder::cuboid(hx, hy, 0.0025).translation(Vector::new(x, y, -0.0095)),
            Some(walls),
        );
    }
    let mut chain_mail = ChainMailSheet::new(Sheet::new(
        network,
        Material::aluminium(),
        ModelSwitches::default(),
    )?)
    .with_mode(mode);
    chain_mail.attach(&grid.edges(), frame, &world.bodies)?;
    let mut sheets = SheetSet::new();
    let sheet = sheets.insert(chain_mail);
    let mut pipeline = ChainMailPipeline::new();
    pipeline.params.substep_budget = None;

    let centre = (41 * 41) / 2;
    let edge = 20; // the middle node of the first row, attached
    let start = Instant::now();
    let (mut explicit_steps, mut steps, mut substeps) = (0, 0, 0);
    let mut step = |world: &mut PhysicsWorld,
                    sheets: &mut SheetSet,
                    pipeline: &mut ChainMailPipeline|
     -> Result<(), maille::MailleError> {
        let report = pipeline.step_world(world, sheets)?;
        if std::env::var("VERBOSE").is_ok() {
            let r = &report.sheets[0];
            let s = sheets.iter().next().expect("one sheet").1.sheet();
            let l = s.ledger(0.0, 0.0);
            eprintln!(
                "step {steps}: {:?} {:?}, {} sheet steps, {} iterations; broken {}, kinetic {:.3e} J, elastic {:.3e} J; frame z {:.6e} vz {:.3e} angvel {:.3e}",
                r.kind,
                r.reason,
                r.steps,
                r.iterations,
                s.totals().broken_links,
                l.kinetic_nodes,
                l.elastic,
                world.bodies[frame].translation().z,
                world.bodies[frame].linvel().z,
                world.bodies[frame].angvel().length()
            );
        }
        steps += 1;
        substeps += report.sheets[0].steps as u64;
        if report.sheets[0].kind == StepKind::Explicit {
            explicit_steps += 1;
        }
        Ok(())
    };
    let rest_steps = (rest / dt).round() as usize;
    for _ in 0..rest_steps {
        step(&mut world, &mut sheets, &mut pipeline)?;
    }
    let rest_wall = start.elapsed().as_secs_f64();
    let s = sheets[sheet].sheet();
    let z = s.network().nodes().positions().components()[2].to_vec();
    let sag = z[edge] - z[centre];
    let ledger = s.ledger(0.0, 0.0);
    let energy = ledger.kinetic_nodes + ledger.elastic;

    // The strike: the sphere 1 mm above the sheet's centre, downwards.
    let top = z[centre];
    let (ball, collider) = world.insert(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(0.0, 0.0, (top + 3.35e-3 + 1e-3) as Real))
            .linvel(Vector::new(0.0, 0.0, -600.0))
            .can_sleep(false),
        ColliderBuilder::ball(3.35e-3).mass(4.4e-3),
    );
    pipeline.couple(collider, &world.colliders)?;
    for _ in 0..2 {
        step(&mut world, &mut sheets, &mut pipeline)?;
    }
    let residual = world.bodies[ball].linvel().z as f64;
    let wall = start.elapsed().as_secs_f64();
    Ok(Outcome {
        sag,
        energy,
        residual,
        broken: sheets[sheet].sheet().totals().broken_links,
        explicit_steps,
        steps,
        substeps,
        wall,
        rest_wall,
        shape: z,
    })
}

fn main() -> Result<(), maille::MailleError> {
    let rest: f64 = std::env::var("REST")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.5);
    let rows = [
        (
            "switched",
            StepMode::Auto(SwitchRule {
                large_step: maille::integrators::BackwardEulerSettings {
                    tolerance: std::env::var("TOL")
                        .ok()
                        .and_then(|s| s.parse().ok())
                        .unwrap_or(1e-6),
                    ..Default::default()
                },
                ..Default::default()
            }),
        ),
        ("all explicit", StepMode::Explicit),
    ];
    println!(
        "drop and {rest} s of settling at rapier 1/240 s, then the sphere at 600 m/s\n\
         run            sag µm   sheet energy J   residual m/s   broken   explicit steps   sheet steps   wall s (settling)"
    );
    let mut out = Vec::new();
    let only = std::env::var("ONLY").ok();
    for (name, mode) in rows {
        if only.as_deref().is_some_and(|o| o != name) {
            continue;
        }
        let o = run(mode, rest)?;
        println!(
            "{name:<12} {:8.2} {:16.3e} {:14.2} {:8} {:9} of {:<4} {:11} {:8.1} ({:.1})",
            o.sag * 1e6,
            o.energy,
            o.residual,
            o.broken,
            o.explicit_steps,
            o.steps,
            o.substeps,
            o.wall,
            o.rest_wall
        );
        out.push(o);
    }
    let [a, b] = &out[..] else {
        return Ok(());
    };
    let shape = a
        .shape
        .iter()
        .zip(&b.shape)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    println!(
        "switched against all explicit: residual velocity {:+.2} % ({:.2} against {:.2} m/s), broken links {:+.1} % \
         ({} against {}), rest shape within {:.2} µm, sag {:.2} against {:.2} µm, wall time {:.1} s against {:.1} s ({:.1}x less)",
        100.0 * (a.residual - b.residual) / b.residual,
        a.residual,
        b.residual,
        100.0 * (a.broken as f64 - b.broken as f64) / (b.broken as f64).max(1.0),
        a.broken,
        b.broken,
        shape * 1e6,
        a.sag * 1e6,
        b.sag * 1e6,
        a.wall,
        b.wall,
        b.wall / a.wall
    );
    Ok(())
}
