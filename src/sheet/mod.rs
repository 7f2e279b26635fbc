//! A chain-mail sheet: the network, its material, and the stages of a step.
//!
//! [`Sheet`] owns the state; the stages (kick, contact, drift, link update,
//! heat update) are its methods in `stages.rs`, shared by every integrator.

mod link_kernel;
mod link_update;
mod parallel;
mod rest;
mod sheet;
mod stages;

pub(crate) use link_update::{FlowStrain, LinkPass};

pub(crate) use parallel::{MIN_PARALLEL, node_ranges};
pub use sheet::{RuptureEvent, Sheet, SheetTotals};
