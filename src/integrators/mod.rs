//! Time integrators. Each one is a file; all of them drive the same
//! [`crate::sheet::Sheet`] stages, so the physics exists once.
//!
//! - [`CentralDifference`]: explicit, kick–drift–kick, the default;
//! - [`ImplicitMidpoint`]: the paper's staggered generalised-midpoint scheme,
//!   fixed-point iterated, with Zohdi's adaptive step;
//! - [`BackwardEuler`]: large steps (a rigid-body engine's 1/60–1/240 s)
//!   for slow scenes, Newton on the step's incremental potential with a
//!   sparse Cholesky factorisation.

#[cfg(feature = "large-step")]
mod backward_euler;
mod central_difference;
mod implicit_midpoint;
mod large_step_settings;
mod time_step;

#[cfg(feature = "large-step")]
pub use backward_euler::BackwardEuler;
pub use central_difference::CentralDifference;
pub use implicit_midpoint::{ImplicitMidpoint, ImplicitMidpointSettings};
pub use large_step_settings::BackwardEulerSettings;
pub use time_step::TimeStep;

use crate::contact::{ContactBody, ContactReport};
use crate::error::Result;
use crate::sheet::Sheet;
use serde::{Deserialize, Serialize};

/// What one step did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepReport {
    /// The step taken, s.
    pub dt: f64,
    /// Link-force evaluations done (one per link update), rejected attempts
    /// included.
    pub force_evaluations: u32,
    /// Links that ruptured during the step.
    pub ruptures: u32,
    /// Fixed-point iterations of the accepted attempt (1 for an explicit
    /// step).
    pub iterations: u32,
    /// Staggered mechanical–thermal passes of the accepted attempt (1 for an
    /// explicit step).
    pub staggered_passes: u32,
    /// Attempts rejected (and redone with a smaller step) before this one.
    pub rejected: u32,
    /// The contact stage's report (of the accepted attempt's last iterate).
    pub contact: ContactReport,
}

/// Advances a sheet and the bodies touching it by one step.
///
/// `bodies` are snapshots at the start of the step; on return they hold the
/// velocities and the impulses the sheet gave them, for the coupling to
/// hand back to the rigid-body engine, which then moves them by the step
/// taken.
pub trait Integrator {
    /// A short name, as on the command line.
    fn name(&self) -> &'static str;

    /// The step the integrator would take next from the sheet's state, s.
    fn preferred_step(&self, sheet: &Sheet) -> f64;

    /// Advances by a step of at most `dt_max` (s) and reports the step taken.
    /// Errors with [`crate::MailleError::Unstable`] when the state stops
    /// being finite or an implicit iteration cannot converge.
    fn step(
        &mut self,
        sheet: &mut Sheet,
        bodies: &mut [ContactBody],
        dt_max: f64,
    ) -> Result<StepReport>;

    /// What the integrator carries from one step to the next (an adaptive
    /// step's next size and bounds), for a checkpoint. None by default.
    fn memory(&self) -> IntegratorMemory {
        IntegratorMemory::default()
    }

    /// Puts back what [`Self::memory`] gave.
    fn restore_memory(&mut self, _memory: IntegratorMemory) {}
}

/// What an integrator carries between steps, for a checkpoint.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct IntegratorMemory {
    /// The step an adaptive integrator will try next, s.
    pub next_dt: Option<f64>,
    /// The bounds it keeps that step within, s.
    pub bounds: Option<(f64, f64)>,
    /// Per node, the heating rate of the last step (an implicit
    /// integrator's thermal predictor), K/s.
    pub heating_rate: Vec<f64>,
}

/// Which integrator a run uses, with its settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum IntegratorSettings {
    /// Explicit central difference (the default). (An empty struct, so that
    /// a key beside its `kind` is refused rather than ignored.)
    CentralDifference {},
    /// The paper's staggered implicit midpoint rule.
    ImplicitMidpoint(ImplicitMidpointSettings),
    /// Backward Euler at large steps, for slow scenes (drapes, sheets at
    /// rest); dissipative, so not for impacts.
    BackwardEuler(BackwardEulerSettings),
}

impl Default for IntegratorSettings {
    fn default() -> Self {
        IntegratorSettings::CentralDifference {}
    }
}

impl IntegratorSettings {
    /// The implicit midpoint rule with its default settings.
    pub fn implicit_midpoint() -> Self {
        IntegratorSettings::ImplicitMidpoint(ImplicitMidpointSettings::default())
    }

    /// The name, as on the command line.
    pub fn name(&self) -> &'static str {
        match self {
            IntegratorSettings::CentralDifference {} => "central-difference",
            IntegratorSettings::ImplicitMidpoint(_) => "implicit-midpoint",
            IntegratorSettings::BackwardEuler(_) => "backward-euler",
        }
    }

    /// Checks the settings.
    ///
    /// # Errors
    /// [`MailleError::InvalidParameter`](crate::MailleError::InvalidParameter) naming the first setting out of its range.
    pub fn validate(&self) -> Result<()> {
        match self {
            IntegratorSettings::CentralDifference {} => Ok(()),
            IntegratorSettings::ImplicitMidpoint(s) => s.validate(),
            IntegratorSettings::BackwardEuler(s) => {
                if cfg!(feature = "large-step") {
                    s.validate()
                } else {
                    Err(crate::MailleError::InvalidParameter {
                        name: "kind".into(),
                        value: "backward-euler".into(),
                        allowed: "central-difference or implicit-midpoint: this build of maille \
                                  has no large-step feature (add it to use backward-euler)",
                    })
                }
            }
        }
    }

    /// The integrator these settings describe, taking its steps by
    /// `time_step` (the initial step of an adaptive one).
    pub fn build(&self, time_step: TimeStep) -> Box<dyn Integrator + Send> {
        match self {
            IntegratorSettings::CentralDifference {} => Box::new(CentralDifference::new(time_step)),
            IntegratorSettings::ImplicitMidpoint(s) => {
                Box::new(ImplicitMidpoint::new(s.clone(), time_step))
            }
            // (its step is its own `max_step`, not the stable-step rule)
            #[cfg(feature = "large-step")]
            IntegratorSettings::BackwardEuler(s) => Box::new(BackwardEuler::new(s.clone())),
            // Refused by `validate` without the feature; built anyway, the
            // explicit step at least does not go wrong.
            #[cfg(not(feature = "large-step"))]
            IntegratorSettings::BackwardEuler(_) => Box::new(CentralDifference::new(time_step)),
        }
    }
}
