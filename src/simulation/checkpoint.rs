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

use super::simulation::{SheetSnapshot, StepRecord, StepTotals};
use super::summary::{Outcome, RunStatus};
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
pub const CHECKPOINT_FORMAT: u32 = 3;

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
    /// The files the program streamed, as they stood (empty from
    /// [`Simulation::checkpoint`]; the `maille` program records its
    /// `history.csv` and `steps.csv`).
    pub streamed: Vec<StreamedFile>,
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
    part_max_temperature: Vec<f64>,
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

/// The bytes of a checkpoint file before its payload: the magic, the
/// format, the payload's length, its FNV-1a checksum and the scenario's
/// fingerprint.
const HEADER: usize = 8 + 4 + 8 + 8 + 8;

/// A file the program streams as a run goes (`history.csv`, `steps.csv`)
/// as it stood when the checkpoint was taken: its length and the FNV-1a
/// hash of those bytes. A resume checks the file still starts with them
/// before it cuts the file back, so a checkpoint copied into another run's
/// folder, or a file edited since, is refused with the folder untouched.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct StreamedFile {
    /// The file's name in the run's folder.
    pub name: String,
    /// Its length, bytes.
    pub bytes: u64,
    /// FNV-1a of those bytes ([`crate::fingerprint::Fnv1a`]).
    pub hash: u64,
}

impl Checkpoint {
    /// Checks what the run's bookkeeping indexes by against `sim`, built
    /// from the checkpoint's scenario: the counts of its history, the
    /// per-node arrays of the map snapshot, the integrator's memory and
    /// the supported nodes.
    fn check_run(&self, sim: &Simulation) -> std::result::Result<(), String> {
        let n = sim.sheet.network().nodes().len();
        let m = sim.sheet.network().links().len();
        let r = &self.run;
        if r.history.rows.len() != self.history_rows {
            return Err(format!(
                "its history has {} rows, its header {}",
                r.history.rows.len(),
                self.history_rows
            ));
        }
        if r.part_max_temperature.len() != sim.parts.len() {
            return Err(format!(
                "it holds {} sheets' temperatures for {} sheets",
                r.part_max_temperature.len(),
                sim.parts.len()
            ));
        }
        if !r.supported.is_empty() && r.supported.len() != n {
            return Err(format!(
                "{} supported flags for {n} nodes",
                r.supported.len()
            ));
        }
        if let Some(s) = &r.snapshot
            && (s.positions.len() != n || s.temperatures.len() != n || s.intact.len() != m)
        {
            return Err("its temperature-map snapshot is not of this sheet".into());
        }
        let h = self.integrator.heating_rate.len();
        if h != 0 && h != n {
            return Err(format!(
                "the integrator remembers {h} heating rates for {n} nodes"
            ));
        }
        if !(self.time.is_finite() && self.time >= 0.0) {
            return Err(format!("its time {} s is not a time", self.time));
        }
        Ok(())
    }

    /// The fingerprint of the checkpoint's scenario
    /// ([`Scenario::fingerprint`]), as its header holds it.
    pub fn fingerprint(&self) -> u64 {
        self.scenario.fingerprint()
    }

    /// Writes the checkpoint to `path` atomically: to `path` with `.tmp`
    /// appended, flushed to disk, then renamed over `path`. The file is
    /// the magic `MAILLEck`, the format (u32), the payload's length (u64),
    /// its FNV-1a checksum (u64) and the scenario's fingerprint (u64), all
    /// little-endian, then the payload (bincode).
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
        let payload = bincode::serialize(self).map_err(|e| MailleError::Checkpoint {
            path: tmp.clone(),
            reason: e.to_string(),
        })?;
        let mut bytes = Vec::with_capacity(HEADER + payload.len());
        bytes.extend_from_slice(MAGIC);
        bytes.extend_from_slice(&CHECKPOINT_FORMAT.to_le_bytes());
        bytes.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        bytes.extend_from_slice(&crate::fingerprint::Fnv1a::of(&payload).to_le_bytes());
        bytes.extend_from_slice(&self.fingerprint().to_le_bytes());
        bytes.extend_from_slice(&payload);
        let mut file = std::fs::File::create(&tmp).map_err(io(&tmp))?;
        file.write_all(&bytes).map_err(io(&tmp))?;
        file.sync_all().map_err(io(&tmp))?;
        std::fs::rename(&tmp, path).map_err(io(path))
    }

    /// Reads a checkpoint written by [`Self::write`], checking its header
    /// before it decodes anything: an error names the file and what is
    /// wrong with it (not a checkpoint, another format, cut short, bytes
    /// after its end, a checksum that does not match: corrupted).
    ///
    /// # Errors
    /// [`MailleError::Checkpoint`](crate::MailleError::Checkpoint) naming the file and what is wrong.
    pub fn read(path: &Path) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|e| MailleError::Checkpoint {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        Self::from_bytes(&bytes).map_err(|reason| MailleError::Checkpoint {
            path: path.to_path_buf(),
            reason,
        })
    }

    /// Decodes the bytes of a checkpoint file (as [`Self::read`]); the
    /// error says what is wrong with them.
    ///
    /// # Errors
    /// What is wrong, in words.
    pub fn from_bytes(bytes: &[u8]) -> std::result::Result<Self, String> {
        if bytes.len() < 8 || &bytes[..8] != MAGIC {
            return Err(if bytes.len() < 8 {
                "too short to be a checkpoint".into()
            } else {
                "not a maille checkpoint".into()
            });
        }
        if bytes.len() < HEADER {
            return Err("cut short in its header".into());
        }
        let u64_at = |at: usize| u64::from_le_bytes(bytes[at..at + 8].try_into().expect("8 bytes"));
        let format = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
        if format != CHECKPOINT_FORMAT {
            return Err(format!(
                "format {format} (this maille reads format {CHECKPOINT_FORMAT})"
            ));
        }
        let (len, checksum, fingerprint) = (u64_at(12), u64_at(20), u64_at(28));
        let payload = &bytes[HEADER..];
        if (payload.len() as u64) < len {
            return Err(format!(
                "cut short: {} of its {len} bytes of state",
                payload.len()
            ));
        }
        if payload.len() as u64 > len {
            return Err(format!(
                "{} bytes after its end: not as maille wrote it",
                payload.len() as u64 - len
            ));
        }
        if crate::fingerprint::Fnv1a::of(payload) != checksum {
            return Err("its checksum does not match: the file is corrupted".into());
        }
        let c: Checkpoint = bincode::deserialize(payload)
            .map_err(|e| format!("cannot be read back ({e}): from another version of maille"))?;
        if c.format != format {
            return Err(format!("format {} inside a format {format} file", c.format));
        }
        if c.fingerprint() != fingerprint {
            return Err(
                "its scenario does not match the fingerprint in its header: not as maille wrote it"
                    .into(),
            );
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
            streamed: Vec::new(),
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
                part_max_temperature: self.part_max_temperature.clone(),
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
        let refuse = |why: String| MailleError::Checkpoint {
            path: "(memory)".into(),
            reason: format!(
                "{} steps of `{}` do not fit the run its scenario builds: {why}",
                checkpoint.steps, checkpoint.scenario.name
            ),
        };
        checkpoint.check_run(&sim).map_err(refuse)?;
        sim.sheet.restore(checkpoint.sheet).map_err(refuse)?;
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
        sim.part_max_temperature = r.part_max_temperature;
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
