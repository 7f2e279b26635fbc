//! A chain-mail sheet: the network, its material, and the stages of a step.
//!
//! [`Sheet`] is three parts: its state (`state.rs`: nodes, links,
//! accumulators, supports, totals), its link schedule (`schedule.rs`: the
//! links in segments, and how a step is shared among threads) and its
//! execution (`execution.rs`: the threads of `team.rs`, the awake range of
//! `rest.rs`, the vector path). The stages of a step (`stages.rs`) run the
//! phases that live beside their kernels (`LinkPhase` in `link_phase.rs` beside `link_pass.rs`,
//! `KickDriftPhase` and `HeatKickPhase` in `node_phase.rs` beside
//! `node_pass.rs`), shared by
//! every integrator; what they add to the totals and the ledger is booked
//! in `booking.rs`. What a renderer draws of it (vertices, the triangles
//! of its intact cells, normals, debug lines) is `surface.rs`'s.

mod booking;
#[cfg(any(feature = "rapier-f64", feature = "rapier-f32"))]
mod checkpoint;
mod execution;
mod lanes;
mod link_pass;
mod link_phase;
mod node_pass;
mod node_phase;
mod parts;
mod rest;
mod schedule;
mod self_contact;
mod sheet;
mod stages;
mod state;
mod surface;
mod team;

pub(crate) use booking::LinkPass;
#[cfg(any(feature = "rapier-f64", feature = "rapier-f32"))]
pub(crate) use checkpoint::SheetCheckpoint;
pub use link_pass::LANES;
pub use self_contact::SelfContactWork;
pub use sheet::Sheet;
pub(crate) use state::ExternalTerms;
pub use state::{RuptureEvent, SheetTotals};
pub use surface::{SheetSurface, SurfaceHit};
