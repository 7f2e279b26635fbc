//! Warnings: what a run or a pipeline step changed of what it was asked, or
//! went past, without failing. The library never prints them; the `maille`
//! program does, the summary keeps them, and [`PipelineReport`] hands them
//! to a rapier user, each once.
//!
//! [`PipelineReport`]: crate::coupling::rapier::PipelineReport

use serde::{Deserialize, Serialize};

/// One warning, with the body, sheet or node it concerns.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
#[non_exhaustive]
pub enum Warning {
    /// A coupled dynamic body moves at rapier's linear speed cap
    /// (`IntegrationParameters::max_linear_velocity`, 400 m/s by default),
    /// so rapier clips its speed: raise
    /// `IntegrationParameters::normalized_max_linear_velocity`.
    SpeedCap {
        /// The collider's handle, as `ColliderHandle::into_raw_parts`.
        collider: (u32, u32),
        /// Its speed, m/s.
        speed: f64,
        /// The cap, m/s.
        cap: f64,
    },
    /// A node got hotter than the material's melting point
    /// ([`Material::melting_point`](crate::material::Material::melting_point)):
    /// past what the model describes.
    AboveMeltingPoint {
        /// The sheet (its index in the `SheetSet`; 0 in a `Simulation`).
        sheet: usize,
        /// The hottest node when first seen.
        node: u32,
        /// Its temperature, K.
        temperature: f64,
        /// The material's melting point, K.
        melting_point: f64,
        /// Simulated time, s.
        time: f64,
    },
    /// A sheet's explicit substeps in one rapier step would have needed more
    /// link updates than the pipeline's `substep_budget`: the sheet takes
    /// large implicit steps instead (dissipative: right for a sheet at
    /// rest or moving slowly, wrong for an impact; for an impact, use
    /// `StepMode::Auto` or raise the budget).
    SubstepBudget {
        /// The sheet (its index in the `SheetSet`).
        sheet: usize,
        /// Substeps the rapier step would have needed.
        substeps: u64,
        /// Link updates they would have needed.
        needed: u64,
        /// The budget, link updates.
        budget: u64,
    },
    /// A projectile's path cannot come near the sheet before the run's
    /// time limit: it flies past (or away), and the run will only show the
    /// sheet at rest. Checked at the start, against the sheet's box widened
    /// by the projectile's bounding radius, gravity's drop and the nodes'
    /// own motion over the run, so a path that could touch is never
    /// flagged.
    NoContact {
        /// The projectile (its index in the scenario's `projectiles`).
        projectile: usize,
        /// The run's time limit, s.
        t_end: f64,
    },
    /// More sheet threads were asked than the machine has cores: the sheet
    /// steps on the cores (the results are the same).
    ThreadsClamped {
        /// Threads asked.
        asked: usize,
        /// Cores of the machine.
        cores: usize,
        /// Threads used.
        used: usize,
    },
    /// The boxes of two sheets of a `SheetSet` came within a link of each
    /// other (so may the sheets) where the sheets do not touch: contact
    /// between them is off (`PipelineParameters::sheet_contact`), one has
    /// no contact radius (self contact off), or one takes large steps
    /// (the contact between sheets is the explicit substeps'). Their rings
    /// can then pass through each other; layers can also be one sheet
    /// (`SquareGrid::layers`), whose self contact keeps them apart.
    SheetsMeet {
        /// The two sheets (their indices in the `SheetSet`).
        sheets: [usize; 2],
        /// Simulated time, s.
        time: f64,
    },
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Warning::NoContact { projectile, t_end } => write!(
                f,
                "projectiles[{projectile}] cannot reach the sheet within end.t_end = {t_end:e} s: \
                 its path misses the sheet (check its `aim`, `direction`, `position` and speed)"
            ),
            Warning::SpeedCap {
                collider,
                speed,
                cap,
            } => write!(
                f,
                "collider {collider:?} moves at {speed:.1} m/s, at rapier's speed cap of {cap} m/s \
                 (IntegrationParameters::normalized_max_linear_velocity): rapier clips it; raise the cap"
            ),
            Warning::AboveMeltingPoint {
                sheet,
                node,
                temperature,
                melting_point,
                time,
            } => write!(
                f,
                "sheet {sheet}: node {node} reached {temperature:.0} K at t = {time:.3e} s, above the \
                 material's melting point of {melting_point} K: past what the model describes"
            ),
            Warning::SubstepBudget {
                sheet,
                substeps,
                needed,
                budget,
            } => write!(
                f,
                "sheet {sheet}: one rapier step needs {substeps} explicit substeps ({needed} link updates, \
                 more than substep_budget = {budget}): the sheet takes large implicit steps instead \
                 (StepMode::Auto switches back to explicit for impacts; substep_budget = None keeps it explicit)"
            ),
            Warning::SheetsMeet { sheets, time } => write!(
                f,
                "the boxes of sheets {} and {} came within a link of each other at t = {time:.3e} s \
                 where they do not touch (contact between sheets off, a sheet without self contact, or \
                 one taking large steps), so their rings can pass through; turn sheet contact and self \
                 contact on and step both explicitly, or put them in one sheet (SquareGrid::layers)",
                sheets[0], sheets[1]
            ),
            Warning::ThreadsClamped { asked, cores, used } => write!(
                f,
                "threads = {asked} asks for more than the machine's {cores} cores: the sheet steps on \
                 {used} (the same results)"
            ),
        }
    }
}
