//! Studies of the solver itself: run time against error, and stability.

pub mod accuracy;
pub mod bench;
pub mod impact;
pub mod smooth;
pub mod step_choice;
pub mod stress;
pub mod substeps;
pub mod work_precision;

pub use accuracy::{AccuracyReport, AccuracySettings, run_accuracy};
pub use impact::{GridImpact, ImpactState};
pub use smooth::SmoothImpulse;
