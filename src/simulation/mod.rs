//! Running a scenario: the sheet and a rapier world on one clock, the
//! history and the end conditions, and the summary of the run.

mod batch;
mod checkpoint;
mod history;
mod perforation;
mod projectiles;
mod setup;
mod simulation;
mod summary;

pub use batch::run_batch;
pub use checkpoint::{CHECKPOINT_FORMAT, Checkpoint, StreamedFile};
pub use history::{History, HistoryRow, SheetHistoryRow};
pub use projectiles::{body_shape, initial_pose, projectile_body, projectile_shape, scene_body};
pub use simulation::{RunOutput, SheetSnapshot, Simulation, StepRecord, write_steps};
pub use summary::{Outcome, RunStatus, SheetPartSummary, Summary};
