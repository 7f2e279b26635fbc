//! Coupling between a sheet and a rigid-body engine.
//!
//! One path: the substep loop of `substeps.rs` (rapier-free) advances the
//! sheets over one step of the rigid-body engine against the bodies near
//! them, as tracked [`ContactBody`](crate::contact::ContactBody) snapshots,
//! and leaves in the tracks the impulses the sheets gave. The rapier
//! plugin ([`rapier::ChainMailPipeline`]) gathers the tracks from rapier's
//! broad phase and hands their results back; a
//! [`Simulation`](crate::simulation::Simulation) runs the same loop with
//! one substep on its shared clock. The rapier glue lives in [`rapier`],
//! behind the `rapier-f64` feature; nothing else in the crate names rapier.

#[cfg(any(feature = "rapier-f64", feature = "rapier-f32"))]
pub mod rapier;
#[cfg(any(feature = "rapier-f64", feature = "rapier-f32"))]
pub mod step_mode;
// Rapier-free: built in every configuration (a build without rapier has
// no caller yet, hence the allowance).
#[cfg_attr(
    not(any(feature = "rapier-f64", feature = "rapier-f32")),
    allow(dead_code)
)]
pub(crate) mod sheet_contact;
#[cfg_attr(
    not(any(feature = "rapier-f64", feature = "rapier-f32")),
    allow(dead_code)
)]
pub(crate) mod substeps;

#[cfg(any(feature = "rapier-f64", feature = "rapier-f32"))]
pub use step_mode::{StepKind, StepMode, StepReason, SwitchRule};
