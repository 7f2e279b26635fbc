//! Time integrators. Each one is a file; all of them drive the same
//! [`crate::sheet::Sheet`] stages, so the physics exists once.

mod central_difference;
mod time_step;

pub use central_difference::CentralDifference;
pub use time_step::TimeStep;

use crate::contact::{ContactBody, ContactReport};
use crate::error::Result;
use crate::sheet::Sheet;

/// What one step did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepReport {
    /// The step taken, s.
    pub dt: f64,
    /// Link-force evaluations done (one per link update).
    pub force_evaluations: u32,
    /// Links that ruptured during the step.
    pub ruptures: u32,
    /// The contact stage's report.
    pub contact: ContactReport,
}

/// Advances a sheet and the bodies touching it by one step.
///
/// `bodies` are snapshots at the start of the step; on return they hold the
/// velocities and the impulses the sheet gave them, for the coupling to
/// hand back to the rigid-body engine, which then moves them by the same
/// `dt`.
pub trait Integrator {
    /// A short name, as on the command line.
    fn name(&self) -> &'static str;

    /// Advances by `dt` (s). Errors with [`crate::MailleError::Unstable`]
    /// when the state stops being finite.
    fn step(
        &mut self,
        sheet: &mut Sheet,
        bodies: &mut [ContactBody],
        dt: f64,
    ) -> Result<StepReport>;
}
