//! A y-up game scene at rapier's defaults (gravity −y, 1/60 s): a
//! chain-mail banner of the paper's aluminium hung by its two top corners,
//! a box and a ball thrown at it. Each frame: the sheet's events (ruptures,
//! pieces cut free, bodies through it, contact forces past the colliders'
//! thresholds, a failed step), a ray cast (a game's bullet) that meets the
//! sheet, and the triangles a renderer would draw. The pipeline is not
//! strict: a sheet whose step fails says so in an event and the game goes on.
//!
//! `cargo run --release --example game_scene` (`N` nodes per side, default
//! 15; `FRAMES`, default 60; `BALL_KG`, the ball's mass, default 0.05;
//! `PAPER_MASSES=1`, the paper's node mass instead of the rings' density)
//!
//! The grid is built in its own x–y plane, which is upright in a y-up
//! world; its corners are chosen by grid index (`i + n·j`, `j` along +y),
//! so the pins are the top ones whatever the pose.

use maille::coupling::rapier::{
    ChainMailPipeline, ChainMailSheet, ChannelSheetEventCollector, SheetEvent, SheetSet,
};
use maille::coupling::{StepMode, SwitchRule};
use maille::glam::DVec3;
use maille::material::{Material, ModelSwitches};
use maille::network::{NodeSelection, SheetPose, SquareGrid};
use maille::rapier::prelude::*;
use maille::sheet::Sheet;
use std::time::Instant;

/// What the scene did, for the test that runs it.
#[derive(Debug)]
pub struct Outcome {
    /// Links that ruptured, counted from the events.
    pub ruptures_from_events: usize,
    /// Links broken in the sheet at the end.
    pub broken_links: usize,
    /// Contact-force events (the ball's and box's colliders ask for them
    /// past 20 N), perforations and failed steps.
    pub contact_forces: usize,
    /// Bodies that went through the banner.
    pub perforations: usize,
    /// Frames whose sheet step failed.
    pub failed_steps: usize,
    /// The first frame's ray cast, from 2 m in front before any step: the
    /// distance to the sheet, m.
    pub first_ray: Option<f64>,
    /// Triangles to draw in the first frame and the last.
    pub triangles: (usize, usize),
    /// The slowest frame, ms, and the median.
    pub frame_ms: (f64, f64),
    /// The sheet's lowest node at the end, m (y).
    pub lowest: f64,
}

/// Runs the scene on an `n × n` banner for `frames` frames, the ball of
/// `ball_kg` (kg); with `paper_masses`, the paper's node mass instead of
/// the rings' density (a 2 g banner).
pub fn run(
    n: usize,
    frames: usize,
    ball_kg: f64,
    paper_masses: bool,
) -> Result<Outcome, maille::MailleError> {
    let mut world = PhysicsWorld::new(); // gravity (0, −9.81, 0), dt 1/60 s
    let side = 0.3; // m
    // Aluminium rings 1 mm thick: each node carries its share of the
    // sheet's 2.7 kg/m² (0.24 kg in all), whatever `n` is.
    let grid = SquareGrid {
        side,
        thickness: 1e-3,
        density: (!paper_masses).then_some(2700.0),
        ..SquareGrid::paper().nodes_per_side(n)
    };
    let network = grid.build_at(SheetPose {
        centre: DVec3::new(0.0, 1.0, 0.0),
        ..Default::default()
    })?;
    let top = NodeSelection::from_indices(
        "top corners",
        vec![(n * (n - 1)) as u32, (n * n - 1) as u32],
    )?;
    let sheet = Sheet::new(network, Material::aluminium(), ModelSwitches::default())?;
    let pin = world.insert_body(RigidBodyBuilder::fixed());
    let mut banner = ChainMailSheet::new(sheet).with_mode(StepMode::Auto(SwitchRule::default()));
    banner.attach(&top, pin, &world.bodies)?;
    let mut sheets = SheetSet::new();
    let handle = sheets.insert(banner);

    // A 0.2 kg box thrown at the banner at 8 m/s and a 50 g ball shot at it at
    // 60 m/s, from half a metre in front.
    let (_, box_collider) = world.insert(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(-0.05, 1.0, 0.5))
            .linvel(Vector::new(0.0, 0.0, -8.0)),
        ColliderBuilder::cuboid(0.05, 0.05, 0.05)
            .mass(0.2)
            .active_events(ActiveEvents::CONTACT_FORCE_EVENTS)
            .contact_force_event_threshold(20.0),
    );
    let (_, ball_collider) = world.insert(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(0.06, 0.95, 0.6))
            .linvel(Vector::new(0.0, 0.0, -60.0)),
        ColliderBuilder::ball(0.04)
            .mass(ball_kg)
            .active_events(ActiveEvents::CONTACT_FORCE_EVENTS)
            .contact_force_event_threshold(20.0),
    );
    let mut pipeline = ChainMailPipeline::new();
    pipeline.params.strict = false; // a failed sheet step is an event, not an error
    pipeline.couple(box_collider, &world.colliders)?;
    pipeline.couple(ball_collider, &world.colliders)?;
    let (sender, receiver) = std::sync::mpsc::channel();
    let events = ChannelSheetEventCollector::new(sender);

    let (mut triangles, mut vertices, mut normals) = (Vec::new(), Vec::new(), Vec::new());
    let (mut ruptures, mut first_ray, mut first_triangles) = (0, None, 0);
    let (mut contact_forces, mut perforations, mut failed_steps) = (0, 0, 0);
    let mut times = Vec::new();
    for frame in 0..frames {
        // A bullet from the camera at the banner, before the frame's step.
        let hit = sheets.cast_ray(DVec3::new(0.013, 1.007, 2.0), -DVec3::Z, 10.0, |_| true);
        if frame == 0 {
            first_ray = hit.map(|(_, h)| h.toi);
        }
        let start = Instant::now();
        pipeline.step_world_with_events(&mut world, &mut sheets, &(), &(), &events)?;
        times.push(start.elapsed().as_secs_f64() * 1e3);
        for event in receiver.try_iter() {
            match event {
                SheetEvent::LinkRuptured {
                    link,
                    time,
                    position,
                    ..
                } => {
                    ruptures += 1;
                    println!(
                        "frame {frame}: link {link} ruptured at {time:.4} s, at ({:.3}, {:.3}, {:.3}) m",
                        position.x, position.y, position.z
                    );
                }
                SheetEvent::Detached { nodes, .. } => {
                    println!("frame {frame}: a piece of {} nodes flies free", nodes.len());
                }
                SheetEvent::ContactForce {
                    body,
                    total_force_magnitude,
                    ..
                } => {
                    contact_forces += 1;
                    let name = if Some(body) == world.colliders[ball_collider].parent() {
                        "ball"
                    } else {
                        "box"
                    };
                    println!(
                        "frame {frame}: the banner pushes the {name} with {total_force_magnitude:.1} N"
                    );
                }
                SheetEvent::Perforated { .. } => {
                    perforations += 1;
                    println!("frame {frame}: a body went through the banner");
                }
                SheetEvent::StepFailed { error, .. } => {
                    failed_steps += 1;
                    println!("frame {frame}: the banner's step failed, put back: {error}");
                }
                _ => {}
            }
        }
        let s = &sheets[handle];
        s.surface().triangles_into(s.sheet(), &mut triangles);
        s.surface().normals_into(s.sheet(), &mut normals);
        s.sheet().positions_into(&mut vertices);
        if frame == 0 {
            first_triangles = triangles.len();
        }
    }
    let sheet = sheets[handle].sheet();
    let lowest = sheet
        .network()
        .nodes()
        .positions()
        .iter()
        .map(|p| p.y)
        .fold(f64::INFINITY, f64::min);
    let slowest = times.iter().copied().fold(0.0, f64::max);
    times.sort_by(f64::total_cmp);
    Ok(Outcome {
        ruptures_from_events: ruptures,
        broken_links: sheet.totals().broken_links,
        contact_forces,
        perforations,
        failed_steps,
        first_ray,
        triangles: (first_triangles, triangles.len()),
        frame_ms: (slowest, times.get(times.len() / 2).copied().unwrap_or(0.0)),
        lowest,
    })
}

pub fn main() -> Result<(), maille::MailleError> {
    let env = |k: &str, d: usize| {
        std::env::var(k)
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(d)
    };
    let (n, frames) = (env("N", 15), env("FRAMES", 60));
    let ball_kg = std::env::var("BALL_KG")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0.05);
    let o = run(n, frames, ball_kg, std::env::var("PAPER_MASSES").is_ok())?;
    println!(
        "banner {n}×{n}, {frames} frames at 1/60 s: median {:.1} ms, slowest {:.1} ms a frame; \
         {} ruptures (events), {} links broken, {} contact-force events, {} perforations, \
         {} failed steps; first ray met the sheet at {} m; triangles {} → {}; \
         lowest node y = {:.3} m",
        o.frame_ms.1,
        o.frame_ms.0,
        o.ruptures_from_events,
        o.broken_links,
        o.contact_forces,
        o.perforations,
        o.failed_steps,
        o.first_ray.map_or("none".into(), |t| format!("{t:.4}")),
        o.triangles.0,
        o.triangles.1,
        o.lowest
    );
    Ok(())
}
