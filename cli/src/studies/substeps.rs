//! What substepping the sheet inside one rapier step costs in accuracy.

use maille::coupling::rapier::convert::{real_out, vec_in, vec_out};
use maille::coupling::rapier::{ChainMailPipeline, ChainMailSheet, PoseMode, SheetSet};
use maille::error::Result;
use maille::network::NodeSelection;
use maille::rapier::prelude::{PhysicsWorld, Real};
use maille::scenario::{Scenario, SupportCase};
use maille::sheet::Sheet;
use maille::simulation::Simulation;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// One run of the study: the paper case at 600 m/s (edges) through the
/// rapier plugin, with rapier's step `substeps` sheet steps long.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SubstepRow {
    /// Sheet steps per rapier step (of the sheet at rest; the pipeline takes
    /// more when the links stiffen).
    pub substeps: u32,
    /// rapier's step, s.
    pub rapier_dt_s: f64,
    /// How bodies moved during the substeps.
    pub mode: PoseMode,
    /// Relative L2 error of the projectile's velocity at the ends of rapier's
    /// steps against the shared-clock run.
    pub velocity_l2_error: f64,
    /// Projectile velocity at the end, m/s.
    pub final_velocity_m_s: f64,
    /// Its error against the shared-clock run, m/s.
    pub final_velocity_error_m_s: f64,
    /// Ruptured links at the end.
    pub broken_links: usize,
    /// Wall time, s.
    pub wall_time_s: f64,
}

/// The shared-clock reference and the rows of the study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SubstepStudy {
    /// Final velocity of the shared-clock run, m/s.
    pub reference_final_velocity_m_s: f64,
    /// Ruptured links of the shared-clock run.
    pub reference_broken_links: usize,
    /// The runs.
    pub rows: Vec<SubstepRow>,
}

/// Runs the paper case at 600 m/s (edges) to `t_end` (s) on the shared clock
/// and through the plugin with each substep count and pose mode.
///
/// # Errors
/// what the reference run or a pipeline step refuses (e.g. more substeps than allowed).
pub fn substep_study(counts: &[u32], modes: &[PoseMode], t_end: f64) -> Result<SubstepStudy> {
    let mut scenario = Scenario::paper(SupportCase::Edges, 600.0);
    scenario.end.t_end = t_end;
    scenario.end.stop_on_perforation = false;
    let reference = Simulation::new(&scenario)?.run()?;
    let times: Vec<f64> = reference.history.rows.iter().map(|r| r.time).collect();
    let speeds: Vec<f64> = reference
        .history
        .rows
        .iter()
        .map(|r| r.projectile_velocity.z)
        .collect();
    let at = |t: f64| -> f64 {
        let k = times.partition_point(|&x| x < t).clamp(1, times.len() - 1);
        let (t0, t1) = (times[k - 1], times[k]);
        let s = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
        speeds[k - 1] + s * (speeds[k] - speeds[k - 1])
    };
    let mut rows = Vec::new();
    for &mode in modes {
        for &n in counts {
            let mut network = scenario.sheet.build()?;
            let edges = NodeSelection::edges(&network)?;
            network.fix(&edges);
            let sheet = Sheet::new(network, scenario.material.clone(), scenario.switches)?;
            let h = 0.4 * sheet.critical_time_step();
            let mut sheets = SheetSet::new();
            sheets.insert(ChainMailSheet::new(sheet));
            let mut world = PhysicsWorld::new();
            world.gravity = vec_out(glam::DVec3::ZERO);
            world.integration_parameters.normalized_max_linear_velocity = Real::MAX;
            let dt = n as f64 * h;
            world.integration_parameters.dt = real_out(dt);
            let (body, collider) = maille::simulation::projectile_body(scenario.projectile());
            let (ball, collider) = world.insert(body, collider);
            let mut pipeline = ChainMailPipeline::new();
            pipeline.params.pose_mode = mode;
            // explicit substeps however many (the study measures them)
            pipeline.params.substep_budget = None;
            pipeline.couple(collider, &world.colliders)?;
            let start = Instant::now();
            let (mut num, mut den, mut t) = (0.0, 0.0, 0.0);
            while t < t_end * (1.0 - 1e-12) {
                pipeline.step_world(&mut world, &mut sheets)?;
                t += dt;
                let v = vec_in(world.bodies[ball].linvel()).z;
                let r = at(t.min(t_end));
                num += (v - r) * (v - r);
                den += r * r;
            }
            let v = vec_in(world.bodies[ball].linvel()).z;
            let broken = sheets
                .iter()
                .map(|(_, s)| s.sheet().totals().broken_links)
                .sum();
            rows.push(SubstepRow {
                substeps: n,
                rapier_dt_s: dt,
                mode,
                velocity_l2_error: (num / den).sqrt(),
                final_velocity_m_s: v,
                final_velocity_error_m_s: v - reference.summary.final_velocity_m_s,
                broken_links: broken,
                wall_time_s: start.elapsed().as_secs_f64(),
            });
        }
    }
    Ok(SubstepStudy {
        reference_final_velocity_m_s: reference.summary.final_velocity_m_s,
        reference_broken_links: reference.summary.broken_links,
        rows,
    })
}
