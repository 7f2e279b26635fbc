//! The rapier glue, behind the `rapier-f64` (or `rapier-f32`) feature:
//! chain-mail sheets in any rapier scene.
//!
//! - [`SheetSet`] owns the sheets and hands out [`SheetHandle`]s;
//! - [`ChainMailPipeline`] steps them against a rapier world: it finds the
//!   coupled colliders near each sheet through rapier's broad phase,
//!   substeps the sheets inside one rapier step, gives the dynamic bodies
//!   the reversed contact impulses, moves attached nodes with their bodies,
//!   and hands rapier a consistent state;
//! - [`ChainMailSheet::builder`] makes a game's sheet in one expression
//!   ([`SheetBuilder`]: size, rings a metre, material, pins, horizontal
//!   for the world's gravity);
//! - [`SheetEvent`]s (each rupture, once) reach a [`SheetEventHandler`],
//!   or a channel through [`ChannelSheetEventCollector`];
//! - [`ParryShape`] makes a parry shape a [`crate::contact::ContactShape`];
//!   [`check_shape`] refuses the shapes the sheet cannot touch;
//! - the paper cases ([`crate::simulation`]), where rapier and the sheet
//!   share one clock, run the same substep loop with one substep.
//!
//! The sheet is always f64; rapier's scalar (f32 or f64) appears only in
//! `convert.rs`.

mod builder;
pub mod convert;
mod events;
mod perforation;
mod pipeline;
mod queries;
pub(crate) mod shape;
mod sheet_set;
pub(crate) mod track_set;

pub use builder::SheetBuilder;
pub use events::{ChannelSheetEventCollector, SheetEvent, SheetEventHandler};
pub use pipeline::{
    ChainMailPipeline, PipelineParameters, PipelineReport, PoseMode, SheetStepReport,
    check_speed_cap,
};
pub use queries::SheetShapeHit;
pub use shape::{ParryShape, check_shape};
pub use sheet_set::{Attachment, ChainMailSheet, SheetHandle, SheetSet};
