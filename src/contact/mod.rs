//! Contact between the sheet and rigid bodies: the predictor–corrector
//! projection of MODEL.md §4.
//!
//! The sheet never sees a rigid-body engine: a body is a [`ContactBody`]
//! snapshot (pose, velocities, inverse mass and inertia) with a
//! [`ContactShape`] that answers point projections. The rapier glue
//! ([`crate::coupling`]) fills those snapshots from rapier and parry and hands
//! the resulting impulses back.

mod ball;
mod candidate;
mod contact_body;
mod contact_shape;
mod link_contact;
mod pair_grid;
mod projection;
mod self_contact;

pub use ball::Ball;
pub(crate) use candidate::Candidate;
pub use contact_body::{BodyShape, ContactBody};
pub use contact_shape::{ContactShape, SurfacePoint};
pub(crate) use link_contact::{LinkContact, inner_distance2, inner_point};
pub(crate) use pair_grid::{DriftWatch, PairGrid};
pub(crate) use projection::ContactSolver;
pub use projection::{ContactParameters, ContactReport};
pub(crate) use self_contact::{COVER, FREE, SelfContact};
