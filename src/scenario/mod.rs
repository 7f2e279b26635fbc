//! Scenarios: everything a run needs, as plain serialisable data, and the
//! presets of the paper's six impact cases (MODEL.md §6).

mod file;
mod paper;
mod scenario;

pub use file::{LinkEntry, NetworkFile, NodeEntry, TEMPLATE, load_network};
#[cfg(feature = "scenario-files")]
pub use file::{in_file, load, locate, parse, to_toml};
#[cfg(feature = "scenario-files")]
pub use paper::paper_cases;
pub use paper::{PAPER_FILES, PAPER_REPORTS, PAPER_SPEEDS, PaperReport, SupportCase, paper_report};
pub use scenario::{
    AttachmentSpec, BodyKind, EndConditions, OutputSettings, Projectile, ProjectileShape, Scenario,
    SceneBody, SheetPart, Supports,
};
