//! Explicit central difference (velocity Verlet, kick–drift–kick).

use super::{Integrator, StepReport, TimeStep};
use crate::contact::ContactBody;
use crate::error::{MailleError, Result};
use crate::sheet::Sheet;

/// Explicit central difference: second order, symplectic for the elastic
/// part, stable for `Δt < 2/ω_max` (see [`Sheet::critical_time_step`]).
///
/// One step from `t_n` to `t_n+1 = t_n + Δt`:
///
/// ```text
/// 1 kick      v^{n+½} = v^n + ½Δt·f^n/m                 (free nodes; supports book −f)
/// 2 contact   x* = x^n + Δt·v^{n+½}; project x* out of every body's predicted
///             pose; v^{n+½} += J/m; the bodies take −J   (predictor–corrector)
/// 3 drift     x^{n+1} = x^n + Δt·v^{n+½}
/// 4 links     at x^{n+1}: flow rule Ep^n → Ep^{n+1} (mid-step stretch, θ^n),
///             rupture, plastic heat, conduction; link forces f^{n+1}
/// 5 heat      θ^{n+1} = θ^n + Q/(m·c)
/// 6 kick      v^{n+1} = v^{n+½} + ½Δt·f^{n+1}/m, measuring kinetic energy,
///             heat content and max temperature in the same pass
/// 7 check     every measured total finite
/// ```
///
/// Stages 1–6 leave out the nodes at rest, which they would not change
/// (see [`Sheet::awake_nodes`]).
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
        #[cfg(target_arch = "x86_64")]
        if crate::simd::vector_path() == crate::simd::VectorPath::Avx2 {
            // SAFETY: the CPU has AVX2 and FMA (checked by `vector_path`).
            return unsafe { step_avx2(sheet, bodies, dt) };
        }
        step_body(sheet, bodies, dt)
    }
}

/// The step compiled for AVX2 and FMA: the same code, four lanes a register.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn step_avx2(sheet: &mut Sheet, bodies: &mut [ContactBody], dt: f64) -> Result<StepReport> {
    step_body(sheet, bodies, dt)
}

/// One step (stages 1–7 above).
#[inline(always)]
fn step_body(sheet: &mut Sheet, bodies: &mut [ContactBody], dt: f64) -> Result<StepReport> {
    let broken_before = sheet.totals.broken_links;
    sheet.begin_step();
    sheet.kick::<false>(0.5 * dt);
    let contact = sheet.project_contacts(bodies, dt);
    sheet.drift(dt);
    sheet.update_links(dt);
    sheet.update_temperatures();
    sheet.kick::<true>(0.5 * dt);
    sheet.advance_clock(dt);
    if let Some(quantity) = sheet.non_finite_quantity() {
        return Err(MailleError::Unstable {
            time: sheet.totals.time,
            step: sheet.totals.steps,
            dt,
            quantity,
        });
    }
    Ok(StepReport {
        dt,
        force_evaluations: 1,
        ruptures: (sheet.totals.broken_links - broken_before) as u32,
        iterations: 1,
        staggered_passes: 1,
        rejected: 0,
        contact,
    })
}
