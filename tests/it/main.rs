//! maille's integration tests, in one binary so they link once.
//!
//! Each module opens with the invariant it checks, in plain words; every
//! test asserts a number a wrong solver would miss.

mod checkpoint;
mod cli;
mod common;
mod contact;
mod drawing;
mod energy;
mod files;
mod folders;
mod fuzz;
mod hardening;
mod implicit;
mod large_step;
mod layers;
mod link_contact;
mod link_law;
mod momentum;
mod parallel;
// Written against rapier3d-f64; the f32 build compiles the same library code.
#[cfg(feature = "rapier-f64")]
mod plugin;
// The stored reference is the f64 build's.
mod readings;
#[cfg(feature = "rapier-f64")]
mod readme;
mod reference;
mod resolution;
mod rest;
mod robustness;
mod self_contact;
#[cfg(feature = "rapier-f64")]
mod sheet_contact;
#[cfg(feature = "rapier-f64")]
mod sheet_events;
mod smith1958;
mod stability;
mod supports;
#[cfg(feature = "rapier-f64")]
mod sweep;
mod switches;
#[cfg(feature = "rapier-f64")]
mod switching;
mod symmetry;
mod waves;
