//! Explicit central difference (velocity Verlet, kick–drift–kick).

use super::{Integrator, StepReport, TimeStep};
use crate::contact::ContactBody;
use crate::error::{MailleError, Result};
use crate::sheet::Sheet;

/// Explicit central difference: second order, symplectic for the elastic
/// part, stable for `Δt < 2/ω_max` (see [`Sheet::critical_time_step`]).
///
/// One step from `t_n` to `t_n+1 = t_n + Δt`, the stages of the sheet:
///
/// ```text
/// 1 kick–drift  v^{n+½} = v^n + ½Δt·f^n/m,  x* = x^n + Δt·v^{n+½}   (free nodes; supports book −f)
/// 2 contact     project x* out of every body's predicted pose;
///               x^{n+1} = the projection, v^{n+½} += (x^{n+1} − x*)/Δt;
///               the bodies take −J                         (predictor–corrector)
///   self contact  pairs of the sheet's own nodes closer than 2r pushed apart by
///               equal and opposite inelastic impulses   (switches.self_contact)
/// 3 links       at x^{n+1}: flow rule Ep^n → Ep^{n+1} (mid-step strain, θ^n),
///               rupture, plastic heat, conduction; link forces f^{n+1}
/// 4 heat–kick   θ^{n+1} = θ^n + Q/(m·c),  v^{n+1} = v^{n+½} + ½Δt·f^{n+1}/m,
///               measuring kinetic energy, heat content and temperatures
///               (in the same pass as 3: each node once its links are done)
/// ```
///
/// then every measured total is checked to be finite. The stages leave out
/// the nodes at rest, which they would not change (see
/// [`Sheet::awake_nodes`]).
///
/// The rigid-body engine then moves the bodies over the same `Δt` with the
/// velocities stage 2 left them, which is the pose stage 2 predicted.
#[derive(Clone, Copy, Debug, Default)]
pub struct CentralDifference {
    time_step: TimeStep,
}

impl CentralDifference {
    /// Central differences taking the steps `time_step` gives.
    pub fn new(time_step: TimeStep) -> Self {
        Self { time_step }
    }
}

impl Integrator for CentralDifference {
    fn name(&self) -> &'static str {
        "central-difference"
    }

    fn preferred_step(&self, sheet: &Sheet) -> f64 {
        self.time_step.step_for(sheet)
    }

    /// Takes exactly `dt`.
    fn step(
        &mut self,
        sheet: &mut Sheet,
        bodies: &mut [ContactBody],
        dt: f64,
    ) -> Result<StepReport> {
        let broken_before = sheet.totals().broken_links;
        sheet.begin_step();
        sheet.kick_drift(0.5 * dt, dt, bodies);
        let contact = sheet.project_contacts(bodies, dt);
        let cap = sheet.contact_parameters().max_iterations;
        if let Some(e) =
            MailleError::from_contact(&contact, sheet.time(), sheet.totals().steps, dt, cap)
        {
            return Err(e);
        }
        sheet.project_self_contact(bodies, dt);
        sheet.links_heat_kick(dt);
        sheet.advance_clock(dt);
        if let Some(quantity) = sheet.non_finite_quantity() {
            return Err(MailleError::Unstable {
                time: sheet.time(),
                step: sheet.totals().steps,
                dt,
                quantity,
            });
        }
        Ok(StepReport {
            dt,
            force_evaluations: 1,
            ruptures: (sheet.totals().broken_links - broken_before) as u32,
            iterations: 1,
            staggered_passes: 1,
            rejected: 0,
            contact,
        })
    }
}
