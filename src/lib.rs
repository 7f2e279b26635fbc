//! # maille
//!
//! Chain-mail armor under ballistic impact, after G. N. Mseis and T. I.
//! Zohdi, "Micromechanical modeling and numerical simulation of chain-mail
//! armor" (Int. J. Fracture 170:183–190, 2011).
//!
//! A sheet is a network of lumped masses joined by tension-only,
//! viscoplastic, thermally softening links that heat as they yield and
//! rupture past a plastic-strain limit ([`material`]). A rigid projectile —
//! a rapier body — strikes it; contact is the paper's predictor–corrector
//! projection ([`contact`]), fed by parry's point queries through the
//! [`coupling`] to rapier. SI units throughout.
//!
//! The paper's fixed-edge case at 600 m/s, on a coarser sheet of the same
//! spacing (31 × 31 nodes over 22.5 mm) for 20 µs:
//!
//! ```
//! use maille::scenario::{Scenario, SupportCase};
//! use maille::simulation::Simulation;
//!
//! let mut scenario = Scenario::paper(SupportCase::Edges, 600.0);
//! scenario.sheet.nodes_per_side = 31;
//! scenario.sheet.side = 0.0225; // m
//! scenario.end.t_end = 20e-6; // s
//! let run = Simulation::new(&scenario)?.run()?;
//! assert!(run.summary.energy_balance_error.abs() < 1e-3);
//! assert!(run.summary.final_velocity_m_s < 600.0);
//! # Ok::<(), maille::MailleError>(())
//! ```
//!
//! A sheet in a rapier scene is [`coupling::rapier::ChainMailPipeline`]'s
//! example (README's plugin section).
//!
//! Map of the crate (see ARCHITECTURE.md): [`network`] (nodes, links,
//! builders, supports), [`material`] (the link law), [`sheet`] (the state and
//! the stages of a step), [`integrators`], [`contact`], [`coupling`],
//! [`ledger`], [`scenario`], [`simulation`] (runs, histories, summaries).

// One concept per file, named after its type (rapier's rule), so `network`
// holds `network.rs`.
#![allow(clippy::module_inception)]
#![warn(missing_docs)]

pub mod contact;
pub mod coupling;
pub mod error;
pub mod fingerprint;
pub mod integrators;
pub mod ledger;
pub mod machine;
pub mod material;
/// The model maille implements (MODEL.md): the lattice, the link law, the
/// flow rule, heating and conduction, rupture, the contact projection and
/// the paper's six cases, with every parameter and its unit.
#[doc = include_str!("../MODEL.md")]
pub mod model {}
pub mod network;
pub mod output;
pub mod scenario;
pub mod sheet;
pub mod simd;
#[cfg(any(feature = "rapier-f64", feature = "rapier-f32"))]
pub mod simulation;
#[cfg(all(
    feature = "scenario-files",
    any(feature = "rapier-f64", feature = "rapier-f32")
))]
pub mod sweep;
pub mod warning;

pub use error::{MailleError, Result};
pub use glam;
/// The rapier crate the glue is built with: `rapier3d-f64` (feature
/// `rapier-f64`, the default) or `rapier3d` (feature `rapier-f32`).
#[cfg(all(feature = "rapier-f32", not(feature = "rapier-f64")))]
pub use rapier3d as rapier;
/// The rapier crate the glue is built with: `rapier3d-f64` (feature
/// `rapier-f64`, the default) or `rapier3d` (feature `rapier-f32`).
#[cfg(feature = "rapier-f64")]
pub use rapier3d_f64 as rapier;
pub use warning::Warning;
