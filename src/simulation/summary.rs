//! The summary of a run.

use crate::scenario::Scenario;
use serde::{Deserialize, Serialize};

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// The projectile went through and cleared the sheet: its rear is past
    /// every node still connected to a support, and those are at least half
    /// of the sheet.
    Perforated,
    /// The sheet tore from its supports and goes on with the projectile:
    /// the projectile's rear is past every node still connected to a support,
    /// but those are less than half of the sheet.
    TornOff,
    /// The projectile was stopped and turned back.
    Stopped,
    /// The time limit came first.
    TimeLimit,
}

impl Outcome {
    /// The outcome as written in summaries: `perforated`, `torn_off`,
    /// `stopped`, `time_limit`.
    pub fn label(self) -> &'static str {
        match self {
            Outcome::Perforated => "perforated",
            Outcome::TornOff => "torn_off",
            Outcome::Stopped => "stopped",
            Outcome::TimeLimit => "time_limit",
        }
    }
}

/// Whether a run got to its end.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RunStatus {
    /// It ran to an end condition (the default).
    #[default]
    Complete,
    /// It was stopped early (Ctrl-C, a step limit); what it wrote is valid
    /// up to there.
    Interrupted,
    /// A step failed (an instability); what it wrote is valid up to there.
    Failed,
}

/// The figures of one run, as written to `summary.json` (the default: a
/// run of nothing, whose fields name the columns of a results table).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Scenario name.
    pub name: String,
    /// Support case: `edges`, `corners` or `none`.
    pub supports: String,
    /// Impact speed, m/s.
    pub impact_speed_m_s: f64,
    /// How the run ended (`null` while it runs).
    pub outcome: Option<Outcome>,
    /// Whether the projectile went through and cleared the sheet.
    pub perforated: bool,
    /// Projectile velocity along the initial direction of flight at the end,
    /// m/s: positive still moving on, negative turned back.
    pub final_velocity_m_s: f64,
    /// Time of the first rupture, s (`null` if none).
    pub first_rupture_time_s: Option<f64>,
    /// Highest node temperature over the run, K.
    pub max_temperature_k: f64,
    /// Heat in the sheet at the end, J: `Σ m·c·(θ − θ0)` (when isothermal,
    /// the plastic work, given to a bath): the ledger's heat column.
    #[serde(default)]
    pub heat_j: f64,
    /// Kinetic energy the contact projections removed over the run, J: the
    /// ledger's contact column.
    #[serde(default)]
    pub contact_dissipation_j: f64,
    /// Ruptured links at the end.
    pub broken_links: usize,
    /// Ruptured links whose reference midpoint lies within one projectile
    /// radius of the impact axis.
    pub broken_links_in_contact_region: usize,
    /// Ruptured links whose reference midpoint lies within 5 mm of a fixed
    /// node.
    pub broken_links_near_supports: usize,
    /// Fraction of the nodes still connected to a support through intact
    /// links at the last check (1 while nothing has broken).
    pub supported_fraction: f64,
    /// Largest relative error of the energy ledger over the run (magnitude).
    pub energy_balance_error: f64,
    /// Relative error of the energy ledger at the end (signed).
    pub final_balance_error: f64,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time at the end, s.
    pub end_time_s: f64,
    /// Wall time of the stepping, s.
    pub wall_time_s: f64,
    /// The integrator used.
    pub integrator: String,
    /// Nodes in the sheet.
    pub nodes: usize,
    /// Links in the sheet.
    pub links: usize,
    /// Smallest step taken, s.
    pub dt_min_s: f64,
    /// Largest step taken, s.
    pub dt_max_s: f64,
    /// Steps whose contact iteration reached its cap without converging (a
    /// run stops at the first: always 0 in a complete run).
    pub contact_cap_hits: u64,
    /// The smallest gap `d − 2r` between the contact surfaces of two
    /// nodes the sheet's self contact keeps apart (layers, folds), m, over
    /// the run (see [`crate::sheet::Sheet::min_contact_gap`]); none with
    /// self contact off or no pair ever near.
    #[serde(default)]
    pub min_gap_m: Option<f64>,
    /// Links broken in each layer of a layered grid (`sheet.layers`), the
    /// first layer first; one entry, `broken_links`, for a single layer or
    /// a network file.
    #[serde(default)]
    pub broken_links_per_layer: Vec<usize>,
    /// Each of a scenario's `[[sheets]]`, in order (empty without them;
    /// always written, so that every results table has the column).
    #[serde(default)]
    pub sheets: Vec<SheetPartSummary>,
    /// The impulse the supports gave the sheet over the run, N·s: what held
    /// it against the links' pull and against bodies that met fixed nodes.
    #[serde(default)]
    pub support_impulse_n_s: glam::DVec3,
    /// Link-force evaluations over the run (the work of the integrator).
    pub force_evaluations: u64,
    /// Steps rejected and redone with a smaller step (adaptive integrator).
    pub rejected_steps: u64,
    /// Mean fixed-point iterations per step (1 for central differences).
    pub mean_iterations: f64,
    /// Whether the run got to its end: `complete`, `interrupted` (Ctrl-C, a
    /// step limit) or `failed` (an instability). Only a complete run's
    /// figures are final.
    pub status: RunStatus,
    /// Why an interrupted or failed run stopped.
    pub reason: Option<String>,
    /// What the run changed of what it was asked (see
    /// [`crate::simulation::Simulation::warnings`]).
    #[serde(default)]
    pub warnings: Vec<crate::Warning>,
    /// The scenario run, every default filled in.
    pub scenario: Option<Scenario>,
}

/// One of a scenario's `[[sheets]]` at the end of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SheetPartSummary {
    /// Its nodes.
    pub nodes: usize,
    /// Its links.
    pub links: usize,
    /// Its broken links.
    pub broken_links: usize,
    /// Its first rupture, s (none if no link of it broke).
    pub first_rupture_time_s: Option<f64>,
    /// Its hottest node over the run, K.
    pub max_temperature_k: f64,
}
