//! What happened to the sheets in a pipeline step, as events in the manner
//! of rapier's `EventHandler` and `ChannelEventCollector`: each rupture
//! once, with its sheet, link, time and place, and each piece the ruptures
//! cut free.

use super::SheetHandle;
use crate::rapier::prelude::RigidBodyHandle;
use glam::DVec3;
use std::sync::mpsc::Sender;

/// Something that happened to a sheet during one
/// [`ChainMailPipeline::step`](super::ChainMailPipeline::step).
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum SheetEvent {
    /// A link ruptured: its plastic strain passed the rupture strain.
    LinkRuptured {
        /// The sheet.
        sheet: SheetHandle,
        /// The link's index in the sheet's network.
        link: u32,
        /// When, s (the sheet's clock, interpolated within the step that
        /// broke it; see [`crate::sheet::RuptureEvent`]).
        time: f64,
        /// The link's midpoint at the end of the pipeline step, m.
        position: DVec3,
    },
    /// The step's ruptures cut a piece of the sheet off from every support
    /// and attachment: it now flies free. (A sheet with none, free from
    /// the start, never gives this.)
    Detached {
        /// The sheet.
        sheet: SheetHandle,
        /// The piece's nodes, in order.
        nodes: Vec<u32>,
    },
    /// A body that struck the sheet has gone through it: every point of
    /// its colliders' boxes lies past the nodes still standing, along the
    /// way it came, after links broke (`perforation.rs` has the
    /// criterion). Said once a body and sheet, within a rapier step of
    /// the crossing (the boxes are the colliders' as the step starts).
    Perforated {
        /// The sheet.
        sheet: SheetHandle,
        /// The body.
        body: RigidBodyHandle,
    },
    /// The sheet's contact pushed a body harder than the contact-force
    /// threshold of one of the body's colliders with
    /// `ActiveEvents::CONTACT_FORCE_EVENTS` (rapier's
    /// `ContactForceEvent`, one a body, sheet and rapier step).
    ContactForce {
        /// The sheet.
        sheet: SheetHandle,
        /// The body.
        body: RigidBodyHandle,
        /// The contact impulse over the rapier step over its length, N.
        total_force: DVec3,
        /// `|total_force|`, N: the value compared with the threshold.
        total_force_magnitude: f64,
        /// The largest force of one sheet step (its impulse over the
        /// step), N.
        max_force: DVec3,
    },
    /// In a non-strict pipeline ([`PipelineParameters::strict`]), the
    /// sheet's step failed: the sheet went back to where the rapier step
    /// started it, standing still, and took no part in the rest of it. A
    /// strict pipeline returns the error instead.
    ///
    /// [`PipelineParameters::strict`]: super::PipelineParameters::strict
    StepFailed {
        /// The sheet.
        sheet: SheetHandle,
        /// The error, as [`crate::MailleError`] displays it.
        error: String,
    },
}

/// Receives the pipeline's [`SheetEvent`]s (rapier's `EventHandler` for
/// sheets).
pub trait SheetEventHandler {
    /// Handles one event.
    fn handle_sheet_event(&self, event: SheetEvent);
}

/// Takes no events.
impl SheetEventHandler for () {
    fn handle_sheet_event(&self, _event: SheetEvent) {}
}

/// Sends every event down a channel (rapier's `ChannelEventCollector`).
#[derive(Clone, Debug)]
pub struct ChannelSheetEventCollector {
    sender: Sender<SheetEvent>,
}

impl ChannelSheetEventCollector {
    /// A collector sending to `sender`; a closed channel drops the events.
    pub fn new(sender: Sender<SheetEvent>) -> Self {
        Self { sender }
    }
}

impl SheetEventHandler for ChannelSheetEventCollector {
    fn handle_sheet_event(&self, event: SheetEvent) {
        // (a receiver that has gone away wants no more events)
        let _ = self.sender.send(event);
    }
}
