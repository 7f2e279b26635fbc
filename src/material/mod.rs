//! The material law of a link (MODEL.md §2–3).
//!
//! - [`Material`]: the parameters, with the paper's aluminium as default;
//! - [`link_law`]: tension-only Green–Lagrange link (strain, PK2 and Cauchy
//!   stress, force, stored energy, tangent stiffness);
//! - [`flow_rule`]: the overstress viscoplastic flow with thermal softening
//!   (Mseis & Zohdi 2011) and its exact update at frozen stretch;
//! - [`heat`]: lumped heating and Fourier conduction along a link.

pub mod flow_rule;
pub mod heat;
pub mod link_law;
mod material;

pub use link_law::{GreenLagrange, Hookean, LinkLaw, LinkLawKind};
pub use material::{Material, ModelSwitches};
