//! A run's full state on disk, and the run resumed from it.
//!
//! A [`Checkpoint`] holds what changes as a run steps: the sheet's state,
//! the rapier world (bodies, colliders, contact state), the integrator's
//! memory, the ledger's start, the history so far and the run's clock and
//! bookkeeping. What a run derives from its scenario (the network's
//! supports, the contact region, the threads) is rebuilt from the scenario
//! it carries, so a resumed run steps on bit for bit as if it had never
//! stopped (`tests/it/checkpoint.rs`).
//!
//! The file is bincode (exact `f64` bits, infinities included), written to
//! a temporary name and renamed over the old one, so a checkpoint on disk
//! is always whole: a run killed while writing leaves the previous one.

use super::simulation::{Outcome, RunStatus, SheetSnapshot, StepRecord, StepTotals};
use super::{History, Simulation};
use crate::error::{MailleError, Result};
use crate::integrators::IntegratorMemory;
use crate::rapier::prelude::PhysicsWorld;
use crate::scenario::Scenario;
use crate::sheet::SheetCheckpoint;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Duration;

/// The format of [`Checkpoint`] files this build reads and writes.
pub const CHECKPOINT_FORMAT: u32 = 1;

/// What starts every checkpoint file.
const MAGIC: &[u8; 8] = b"MAILLEck";

/// A run's full state, to write to disk and resume from
/// ([`Simulation::checkpoint`], [`Simulation::resume`]).
#[derive(Serialize, Deserialize)]
pub struct Checkpoint {
    /// The format of the file ([`CHECKPOINT_FORMAT`]).
    pub format: u32,
    /// The scenario the run was made from.
    #[serde(with = "scenario_as_json")]
    pub scenario: Scenario,
    /// Steps taken when the checkpoint was made.
    pub steps: u64,
    /// Simulated time when the checkpoint was made, s.
    pub time: f64,
    /// History rows recorded when the checkpoint was made.
    pub history_rows: usize,
    /// The interval, in steps, its writer checkpoints at (0 from
    /// [`Simulation::checkpoint`]; the `maille` program sets its own, so a
    /// resumed run goes on checkpointing).
    pub every: u64,
    sheet: SheetCheckpoint,
    /// The rapier world, bincode (rapier's world is not `Clone`).
    world: Vec<u8>,
    integrator: IntegratorMemory,
    run: RunState,
}

/// The run's bookkeeping.
#[derive(Clone, Serialize, Deserialize)]
struct RunState {
    initial_energy: f64,
    rigid_contact_loss: f64,
    history: History,
    next_record: f64,
    largest_balance_error: f64,
    supported: Vec<bool>,
    supported_at_broken: usize,
    first_rupture_time: Option<f64>,
    max_temperature: f64,
    dt_range: (f64, f64),
    step_log: Vec<StepRecord>,
    step_totals: StepTotals,
    snapshot: Option<SheetSnapshot>,
    status: RunStatus,
    reason: Option<String>,
    outcome: Option<Outcome>,
    wall: Duration,
    warnings: Vec<crate::Warning>,
}

/// The scenario as JSON text inside the bincode file: its tagged enums need
/// a self-describing format (JSON keeps every `f64` exactly, with
/// `float_roundtrip`, and a scenario's numbers are finite).
mod scenario_as_json {
    use crate::scenario::Scenario;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(s: &Scenario, out: S) -> Result<S::Ok, S::Error> {
        let text = serde_json::to_string(s).map_err(serde::ser::Error::custom)?;
        out.serialize_str(&text)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(input: D) -> Result<Scenario, D::Error> {
        let text = String::deserialize(input)?;
        serde_json::from_str(&text).map_err(serde::de::Error::custom)
    }
}

impl Checkpoint {
    /// Writes the checkpoint to `path` atomically: to `path` with `.tmp`
    /// appended, flushed to disk, then renamed over `path`.
    ///
    /// # Errors
    /// [`MailleError::Io`] if the file cannot be written or renamed; [`MailleError::Checkpoint`] if the state does not serialize.
    pub fn write(&self, path: &Path) -> Result<()> {
        use std::io::Write;
        let tmp = path.with_extension("tmp");
        let io = |p: &Path| {
            let p = p.to_path_buf();
            move |source| MailleError::Io { path: p, source }
        };
        let file = std::fs::File::create(&tmp).map_err(io(&tmp))?;
        let mut w = std::io::BufWriter::new(file);
        w.write_all(MAGIC).map_err(io(&tmp))?;
        bincode::serialize_into(&mut w, self).map_err(|e| MailleError::Checkpoint {
            path: tmp.clone(),
            reason: e.to_string(),
        })?;
        let file = w.into_inner().map_err(|e| MailleError::Io {
            path: tmp.clone(),
            source: e.into_error(),
        })?;
        file.sync_all().map_err(io(&tmp))?;
        std::fs::rename(&tmp, path).map_err(io(path))
    }

    /// Reads a checkpoint written by [`Self::write`]; an error names the
    /// file and what is wrong with it (not a checkpoint, another format,
    /// cut short).
    ///
    /// # Errors
    /// [`MailleError::Checkpoint`](crate::MailleError::Checkpoint) naming the file and what is wrong: unreadable, not a checkpoint, cut short, another format.
    pub fn read(path: &Path) -> Result<Self> {
        use std::io::Read;
        let bad = |reason: String| MailleError::Checkpoint {
            path: path.to_path_buf(),
            reason,
        };
        let file = std::fs::File::open(path).map_err(|e| bad(e.to_string()))?;
        let mut r = std::io::BufReader::new(file);
        let mut magic = [0u8; 8];
        r.read_exact(&mut magic)
            .map_err(|_| bad("too short to be a checkpoint".into()))?;
        if &magic != MAGIC {
            return Err(bad("not a maille checkpoint".into()));
        }
        let c: Checkpoint = bincode::deserialize_from(r).map_err(|e| {
            bad(format!(
                "cannot be read back ({e}): cut short, or from another version of maille"
            ))
        })?;
        if c.format != CHECKPOINT_FORMAT {
            return Err(bad(format!(
                "format {} (this maille reads format {CHECKPOINT_FORMAT})",
                c.format
            )));
        }
        Ok(c)
    }
}

impl Simulation {
    /// The run's full state now, to resume from later.
    ///
    /// # Errors
    /// [`MailleError::Checkpoint`] if the rapier world does not serialize.
    pub fn checkpoint(&self) -> Result<Checkpoint> {
        let world = bincode::serialize(&self.world).map_err(|e| MailleError::Checkpoint {
            path: "(memory)".into(),
            reason: format!("the rapier world cannot be serialized: {e}"),
        })?;
        Ok(Checkpoint {
            format: CHECKPOINT_FORMAT,
            scenario: self.scenario.clone(),
            steps: self.sheet.totals().steps,
            time: self.sheet.time(),
            history_rows: self.history.rows.len(),
            every: 0,
            sheet: self.sheet.checkpoint(),
            world,
            integrator: self.integrator.memory(),
            run: RunState {
                initial_energy: self.initial_energy,
                rigid_contact_loss: self.rigid_contact_loss,
                history: self.history.clone(),
                next_record: self.next_record,
                largest_balance_error: self.largest_balance_error,
                supported: self.supported.clone(),
                supported_at_broken: self.supported_at_broken,
                first_rupture_time: self.first_rupture_time,
                max_temperature: self.max_temperature,
                dt_range: self.dt_range,
                step_log: self.step_log.clone(),
                step_totals: self.step_totals,
                snapshot: self.snapshot.clone(),
                status: self.status,
                reason: self.reason.clone(),
                outcome: self.outcome,
                wall: self.wall,
                warnings: self.warnings.clone(),
            },
        })
    }

    /// The run a checkpoint was taken from, ready to step on: rebuilt from
    /// the checkpoint's scenario (its network file, if any, is read again),
    /// then given the checkpoint's state. Errors when the scenario no
    /// longer builds the sheet the checkpoint holds.
    ///
    /// # Errors
    /// what [`Simulation::new`] refuses of the checkpoint's scenario; [`MailleError::InvalidParameter`](crate::MailleError::InvalidParameter) if it no longer builds the checkpoint's sheet; [`MailleError::Checkpoint`](crate::MailleError::Checkpoint) if its rapier world cannot be read back.
    pub fn resume(checkpoint: Checkpoint) -> Result<Self> {
        let mut sim = Simulation::new(&checkpoint.scenario)?;
        if !sim.sheet.restore(checkpoint.sheet) {
            return Err(MailleError::InvalidParameter {
                name: "checkpoint".into(),
                value: format!(
                    "{} steps of `{}`",
                    checkpoint.steps, checkpoint.scenario.name
                ),
                allowed: "a checkpoint whose scenario still builds the same sheet (its network file unchanged)",
            });
        }
        sim.world = bincode::deserialize::<PhysicsWorld>(&checkpoint.world).map_err(|e| {
            MailleError::Checkpoint {
                path: "(memory)".into(),
                reason: format!("its rapier world cannot be read back: {e}"),
            }
        })?;
        sim.integrator.restore_memory(checkpoint.integrator);
        let r = checkpoint.run;
        sim.initial_energy = r.initial_energy;
        sim.rigid_contact_loss = r.rigid_contact_loss;
        sim.history = r.history;
        sim.next_record = r.next_record;
        sim.largest_balance_error = r.largest_balance_error;
        sim.supported = r.supported;
        sim.supported_at_broken = r.supported_at_broken;
        sim.first_rupture_time = r.first_rupture_time;
        sim.max_temperature = r.max_temperature;
        sim.dt_range = r.dt_range;
        sim.step_log = r.step_log;
        sim.step_totals = r.step_totals;
        sim.snapshot = r.snapshot;
        sim.status = r.status;
        sim.reason = r.reason;
        sim.outcome = r.outcome;
        sim.wall = r.wall;
        sim.warnings = r.warnings;
        Ok(sim)
    }
}
