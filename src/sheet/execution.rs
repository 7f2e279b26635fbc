//! How a sheet's step is executed: its threads, which nodes a step
//! touches, the per-thread scratch, and the vector path — everything that
//! changes the speed of a step and never its result.
//!
//! Every phase of a step goes through [`Execution::run`]: the current
//! [`Plan`] says which threads have work, each runs its share compiled for
//! the process's vector path ([`crate::simd`]); the arrays the phase writes
//! are lent to it as [`super::parts::Parts`] cut by the plan.

use super::link_pass::{SEGMENT, Scratch};
use super::node_pass::{KickSums, MeasureSums, NODE_BLOCK};
use super::parts::MAX_MEMBERS;
use super::rest::Rest;
use super::schedule::{Plan, Segment};
use super::team::Team;
use crate::contact::Candidate;
use crate::error::{MailleError, Result};
use crate::simd::Phase;
use glam::DVec3;

/// The fewest nodes a thread's strip holds: below, fewer threads share the
/// step (a pass over fewer nodes costs less than handing it out).
pub(crate) const MIN_STRIP: usize = 2 * NODE_BLOCK;

/// One thread's scratch, kept between steps.
#[derive(Default)]
pub(crate) struct Workspace {
    /// A segment's per-link results.
    pub scratch: Box<Scratch>,
    /// A ghost segment's state, copied from the snapshot.
    pub ghost: GhostLinks,
    /// Links ruptured in this thread's segments in the last pass, with the
    /// fraction of the step where they did.
    pub ruptures: Vec<(u32, f64)>,
    /// Segment-local rupture offsets (and fractions) of the segment being
    /// evaluated.
    pub ruptured: Vec<(u32, f64)>,
    /// Contact candidates found by this thread's kick–drift.
    pub candidates: Vec<Candidate>,
    /// Nodes this thread's kick–drift moved past a self-contact budget.
    pub drifted: Vec<u32>,
    /// The lowest and highest node of this thread's strip outside the awake
    /// range that the last link pass loaded.
    pub loaded: (Option<usize>, Option<usize>),
}

/// The state of a ghost segment's links, and its trial outputs.
pub(crate) struct GhostLinks {
    pub strain: [f64; SEGMENT],
    pub plastic_strain: [f64; SEGMENT],
    pub area_over_length: [f64; SEGMENT],
    pub trial_plastic_strain: [f64; SEGMENT],
    pub trial_ruptured: [f64; SEGMENT],
}

impl Default for GhostLinks {
    fn default() -> Self {
        Self {
            strain: [0.0; SEGMENT],
            plastic_strain: [0.0; SEGMENT],
            area_over_length: [0.0; SEGMENT],
            trial_plastic_strain: [0.0; SEGMENT],
            trial_ruptured: [0.0; SEGMENT],
        }
    }
}

/// The state of the ghosted segments before a link pass, one array each.
#[derive(Clone, Debug, Default)]
pub(crate) struct Snapshot {
    pub strain: Vec<f64>,
    pub plastic_strain: Vec<f64>,
    pub area_over_length: Vec<f64>,
}

/// The threads a phase runs on.
#[derive(Default)]
pub(crate) struct Runner {
    team: Option<Team>,
}

impl Runner {
    /// Threads, the caller included.
    pub fn threads(&self) -> usize {
        self.team.as_ref().map_or(1, Team::threads)
    }

    /// Runs `phase` for each of the first `members` threads, each compiled
    /// for the vector path, and returns when all are done.
    pub fn run<P: Phase>(&self, members: usize, phase: &P) {
        let members = members.max(1);
        match &self.team {
            Some(team) if members > 1 => team.run(|m| {
                if m < members {
                    crate::simd::run(phase, m);
                }
            }),
            _ => crate::simd::run(phase, 0),
        }
    }
}

/// Threads, awake range, plan and scratch of a sheet.
pub(crate) struct Execution {
    /// The threads.
    pub runner: Runner,
    /// The nodes a step updates.
    pub rest: Rest,
    /// How the current phase is shared.
    pub plan: Plan,
    /// One per thread.
    pub workspaces: Vec<Workspace>,
    /// `0, 1, …, threads`: the cuts of `workspaces`.
    pub member_cuts: Vec<usize>,
    /// `threads + 1` zeros: the cuts of an empty array.
    pub zero_cuts: Vec<usize>,
    /// Per node block: the last kick–drift's sums.
    pub kick_sums: Vec<KickSums>,
    /// Per node block: the last heat–kick's sums.
    pub measure_sums: Vec<MeasureSums>,
    /// Ghosted segments' state.
    pub snapshot: Snapshot,
    /// Per node block, the box of its positions when the resting nodes
    /// were last sorted (resting nodes do not move).
    pub block_boxes: Vec<(DVec3, DVec3)>,
}

impl Clone for Execution {
    fn clone(&self) -> Self {
        let threads = self.threads();
        let mut e = Self::new(self.rest.clone(), self.kick_sums.len());
        e.plan = self.plan.clone();
        e.kick_sums = self.kick_sums.clone();
        e.measure_sums = self.measure_sums.clone();
        e.block_boxes = self.block_boxes.clone();
        // A clone gets threads of its own (or, if the system refuses, one).
        let _ = e.set_threads(threads);
        e
    }
}

impl std::fmt::Debug for Execution {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Execution")
            .field("threads", &self.threads())
            .field("awake", &self.rest.awake())
            .finish_non_exhaustive()
    }
}

impl Execution {
    /// One thread, every node of `rest` awake, `blocks` node blocks.
    pub fn new(rest: Rest, blocks: usize) -> Self {
        Self {
            runner: Runner::default(),
            rest,
            plan: Plan::default(),
            workspaces: vec![Workspace::default()],
            member_cuts: vec![0, 1],
            zero_cuts: vec![0, 0],
            kick_sums: vec![KickSums::default(); blocks],
            measure_sums: vec![MeasureSums::empty(); blocks],
            snapshot: Snapshot::default(),
            block_boxes: Vec::new(),
        }
    }

    /// Threads the sheet steps on.
    pub fn threads(&self) -> usize {
        self.runner.threads()
    }

    /// Sets the threads (1 to [`MAX_MEMBERS`]; no more than the machine's
    /// cores are started). Errors if the count is out of range or the
    /// system cannot start them.
    ///
    /// # Errors
    /// [`MailleError::InvalidParameter`](crate::MailleError::InvalidParameter) for 0 or more than 256 threads, or a count the system cannot start.
    pub fn set_threads(&mut self, threads: usize) -> Result<()> {
        if !(1..=MAX_MEMBERS).contains(&threads) {
            return Err(MailleError::InvalidParameter {
                name: "threads".into(),
                value: threads.to_string(),
                allowed: "from 1 to 256 threads for the sheet",
            });
        }
        // Threads spin between phases: more of them than cores would take
        // turns on a core and only slow the step (the result is the same).
        let threads = threads.min(crate::machine::cores());
        if threads == self.threads() {
            return Ok(());
        }
        self.runner.team = None;
        if threads > 1 {
            let team = Team::new(threads).map_err(|e| MailleError::InvalidParameter {
                name: "threads".into(),
                value: format!("{threads} ({e})"),
                allowed: "a thread count the system can start",
            })?;
            self.runner.team = Some(team);
        }
        self.workspaces.resize_with(threads, Workspace::default);
        self.member_cuts = (0..=threads).collect();
        self.zero_cuts = vec![0; threads + 1];
        self.plan = Plan::default();
        Ok(())
    }

    /// Brings the plan up to date with the awake range, for a sheet of
    /// `nodes` nodes and `links` links in `segments`.
    pub fn plan(&mut self, nodes: usize, links: usize, segments: &[Segment]) {
        let threads = self.threads();
        self.plan.make(
            threads,
            nodes,
            links,
            segments,
            self.rest.awake(),
            self.rest.reach(),
            MIN_STRIP,
        );
    }
}
