//! What happened to the sheets in a pipeline step, as events in the manner
//! of rapier's `EventHandler` and `ChannelEventCollector`: each rupture
//! once, with its sheet, link, time and place, and each piece the ruptures
//! cut free.

use super::SheetHandle;
use glam::DVec3;
use std::sync::mpsc::Sender;

/// Something that happened to a sheet during one
/// [`ChainMailPipeline::step`](super::ChainMailPipeline::step).
#[derive(Clone, Debug, PartialEq)]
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
