//! Scenarios: everything a run needs, as plain serialisable data, and the
//! presets of the paper's six impact cases (MODEL.md §6).

mod file;
mod paper;
mod scenario;

pub use file::{
    LinkEntry, NetworkFile, NodeEntry, TEMPLATE, in_file, load, load_network, locate, parse,
    to_toml,
};
pub use paper::{PAPER_FILES, PAPER_SPEEDS, SupportCase, paper_cases};
pub use scenario::{
    EndConditions, OutputSettings, Projectile, ProjectileShape, Scenario, Supports,
};
