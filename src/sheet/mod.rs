//! A chain-mail sheet: the network, its material, and the stages of a step.
//!
//! [`Sheet`] is three parts: its state (`state.rs`: nodes, links,
//! accumulators, supports, totals), its link schedule (`schedule.rs`: the
//! links in segments, and how a step is shared among threads) and its
//! execution (`execution.rs`: the threads of `team.rs`, the awake range of
//! `rest.rs`, the vector path). The stages of a step (`stages.rs`) are
//! passes of the kernels in `link_pass.rs` and `node_pass.rs`, shared by
//! every integrator.

#[cfg(any(feature = "rapier-f64", feature = "rapier-f32"))]
mod checkpoint;
mod execution;
mod lanes;
mod link_pass;
mod node_pass;
mod parts;
mod rest;
mod schedule;
mod sheet;
mod stages;
mod state;
mod team;

#[cfg(any(feature = "rapier-f64", feature = "rapier-f32"))]
pub(crate) use checkpoint::SheetCheckpoint;
pub use link_pass::LANES;
pub use sheet::Sheet;
pub(crate) use stages::LinkPass;
pub(crate) use state::ExternalTerms;
pub use state::{RuptureEvent, SheetTotals};
