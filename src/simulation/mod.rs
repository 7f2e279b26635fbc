//! Running a scenario: the sheet and a rapier world on one clock, the
//! history and the end conditions, and the summary of the run.

mod batch;
mod history;
mod perforation;
mod simulation;
mod summary;

pub use batch::run_batch;
pub use history::{History, HistoryRow};
pub use simulation::{Outcome, RunOutput, Simulation, StepRecord};
pub use summary::Summary;
