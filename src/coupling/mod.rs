//! Coupling between a sheet and a rigid-body engine.
//!
//! The sheet's step takes rigid bodies as [`ContactBody`] snapshots and
//! leaves in them the impulses it gave; a [`CouplingManager`] fills the
//! snapshots from the engine before the step and hands the impulses back
//! after it. `()` is the coupling of a sheet alone. The rapier glue lives in
//! [`rapier`], behind the `rapier-f64` feature; nothing else in the crate
//! names rapier.

#[cfg(any(feature = "rapier-f64", feature = "rapier-f32"))]
pub mod rapier;

use crate::contact::ContactBody;
use crate::error::Result;

/// What a rigid-body engine provides to the sheet, in two calls a step.
pub trait CouplingManager {
    /// Clears `bodies` and fills it with a snapshot of every body that may
    /// touch the sheet during the next step.
    fn gather(&mut self, bodies: &mut Vec<ContactBody>) -> Result<()>;

    /// Applies to the engine's bodies the impulses the step left in
    /// `bodies` (the same order as [`Self::gather`] gave them).
    fn scatter(&mut self, bodies: &[ContactBody]);
}

/// No rigid body: a sheet on its own.
impl CouplingManager for () {
    fn gather(&mut self, bodies: &mut Vec<ContactBody>) -> Result<()> {
        bodies.clear();
        Ok(())
    }

    fn scatter(&mut self, _bodies: &[ContactBody]) {}
}
