//! The part of a sheet that changes as it steps, to write and read back
//! (a run's checkpoint): the state, the link schedule's sums and the awake
//! range. What the sheet derives from them (the threads' plan, the
//! scratch) is rebuilt, so a restored sheet steps on bit for bit.

use super::node_pass::{KickSums, MeasureSums};
use super::rest::Rest;
use super::schedule::LinkSchedule;
use super::sheet::Sheet;
use super::state::SheetState;
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// A sheet's changing state, serializable.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct SheetCheckpoint {
    state: SheetState,
    schedule: LinkSchedule,
    rest: Rest,
    kick_sums: Vec<KickSums>,
    measure_sums: Vec<MeasureSums>,
    block_boxes: Vec<(DVec3, DVec3)>,
    step_dt: f64,
    links_stale: bool,
}

impl Sheet {
    /// The sheet's changing state.
    pub(crate) fn checkpoint(&self) -> SheetCheckpoint {
        let e = &self.execution;
        SheetCheckpoint {
            state: self.state.clone(),
            schedule: self.schedule.clone(),
            rest: e.rest.clone(),
            kick_sums: e.kick_sums.clone(),
            measure_sums: e.measure_sums.clone(),
            block_boxes: e.block_boxes.clone(),
            step_dt: self.step_dt,
            links_stale: self.links_stale,
        }
    }

    /// Puts back a state taken by [`Self::checkpoint`] from a sheet built
    /// the same way (same network, material and settings); `false` if its
    /// sizes do not match this sheet's.
    pub(crate) fn restore(&mut self, c: SheetCheckpoint) -> bool {
        let fits = c.state.network.nodes.len() == self.state.network.nodes.len()
            && c.state.network.links.len() == self.state.network.links.len()
            && c.kick_sums.len() == self.execution.kick_sums.len()
            && c.measure_sums.len() == self.execution.measure_sums.len();
        if !fits {
            return false;
        }
        self.state = c.state;
        self.schedule = c.schedule;
        let e = &mut self.execution;
        e.rest = c.rest;
        e.kick_sums = c.kick_sums;
        e.measure_sums = c.measure_sums;
        e.block_boxes = c.block_boxes;
        e.plan = Default::default();
        self.step_dt = c.step_dt;
        self.links_stale = c.links_stale;
        true
    }
}
