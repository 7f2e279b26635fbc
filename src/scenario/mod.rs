//! Scenarios: everything a run needs, as plain serialisable data, and the
//! presets of the paper's six impact cases (MODEL.md §6).

mod paper;
mod scenario;

pub use paper::{PAPER_SPEEDS, SupportCase, paper_cases};
pub use scenario::{EndConditions, Projectile, Scenario, Supports};
