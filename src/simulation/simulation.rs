//! One run: a sheet and a rapier world stepped on one clock.

use super::perforation::supported_nodes;
use super::summary::{Outcome, RunStatus, SheetPartSummary, Summary};
use super::{History, HistoryRow};
use crate::coupling::rapier::convert::{quat_in, real_in, real_out, vec_in, vec_out};
use crate::coupling::rapier::track_set::TrackSet;
use crate::error::{MailleError, Result};
use crate::integrators::{Integrator, StepReport};
use crate::network::NodeSelection;
use crate::rapier::prelude::{ColliderHandle, PhysicsWorld, RigidBodyHandle};
use crate::scenario::Scenario;
use crate::sheet::{RuptureEvent, Sheet};
use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// One step of a run, as the integrator took it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepRecord {
    /// Time at the end of the step, s.
    pub time: f64,
    /// The step, s.
    pub dt: f64,
    /// Fixed-point iterations (1 for an explicit step).
    pub iterations: u32,
    /// Staggered mechanical–thermal passes (1 for an explicit step).
    pub staggered_passes: u32,
    /// Attempts rejected before this step was accepted.
    pub rejected: u32,
    /// Link-force evaluations, rejected attempts included.
    pub force_evaluations: u32,
}

/// The sums over every step of a run that its summary reports.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
pub(super) struct StepTotals {
    pub(super) steps: u64,
    pub(super) force_evaluations: u64,
    pub(super) rejected: u64,
    pub(super) iterations: u64,
}

impl StepTotals {
    fn add(&mut self, r: &StepReport) {
        self.steps += 1;
        self.force_evaluations += r.force_evaluations as u64;
        self.rejected += r.rejected as u64;
        self.iterations += r.iterations as u64;
    }
}

/// The sheet at one instant, for pictures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SheetSnapshot {
    /// Simulated time, s.
    pub time: f64,
    /// Node positions, m.
    pub positions: Vec<DVec3>,
    /// Node temperatures, K.
    pub temperatures: Vec<f64>,
    /// Link intact flags.
    pub intact: Vec<bool>,
}

/// What a finished run gives back.
#[derive(Debug)]
pub struct RunOutput {
    /// The summary.
    pub summary: Summary,
    /// The history rows.
    pub history: History,
    /// Every step taken.
    pub steps: Vec<StepRecord>,
    /// The sheet for the temperature map (see [`Simulation::snapshot`]).
    pub snapshot: Option<SheetSnapshot>,
    /// The error the run stopped with, if it failed.
    pub failure: Option<MailleError>,
    /// Every rupture, in order.
    pub ruptures: Vec<RuptureEvent>,
}

impl StepRecord {
    /// The header of `steps.csv`.
    pub const CSV_HEADER: &'static str =
        "time_s,dt_s,iterations,staggered_passes,rejected,force_evaluations";

    /// Writes the step as one row of `steps.csv`.
    ///
    /// # Errors
    /// the writer's I/O error.
    pub fn write_row(&self, w: &mut impl std::io::Write) -> std::io::Result<()> {
        writeln!(
            w,
            "{:e},{:e},{},{},{},{}",
            self.time,
            self.dt,
            self.iterations,
            self.staggered_passes,
            self.rejected,
            self.force_evaluations
        )
    }
}

/// Writes `steps.csv`: one row per step (time, step, iterations, passes,
/// rejections, force evaluations).
///
/// # Errors
/// [`MailleError::Io`] if the file cannot be written.
pub fn write_steps(path: &Path, steps: &[StepRecord]) -> Result<()> {
    use std::io::Write;
    let err = |source| MailleError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut w = std::io::BufWriter::new(std::fs::File::create(path).map_err(err)?);
    writeln!(w, "{}", StepRecord::CSV_HEADER).map_err(err)?;
    for s in steps {
        s.write_row(&mut w).map_err(err)?;
    }
    w.flush().map_err(err)
}

/// A sheet, a rapier world holding the projectile, and the bookkeeping of a
/// run: step it with [`Simulation::step`] or run it to its end with
/// [`Simulation::run`].
///
/// The sheet and rapier share one clock: each step, the sheet's integrator
/// runs first (its contact stage predicts the projectile's pose after `Δt`
/// and gives it the reversed contact impulse), then rapier steps with the
/// same `Δt`, moving the projectile to exactly that pose.
pub struct Simulation {
    pub(super) scenario: Scenario,
    pub(super) sheet: Sheet,
    pub(super) integrator: Box<dyn Integrator + Send>,
    pub(super) world: PhysicsWorld,
    pub(super) projectile: RigidBodyHandle,
    pub(super) projectiles: Vec<RigidBodyHandle>,
    /// The scene's dynamic bodies besides the projectiles (their kinetic
    /// energy is in the ledger).
    pub(super) scene_dynamic: Vec<RigidBodyHandle>,
    /// Kinetic energy rapier's own contacts between bodies removed, J.
    pub(super) rigid_contact_loss: f64,
    /// Where the dynamic bodies' centres of mass started (projectiles, then
    /// the scene's dynamic bodies), m: gravity's work on them is
    /// `m·g·(x − x0)`.
    pub(super) body_start: Vec<DVec3>,
    /// Attached node sets: their nodes and places in their body's frame
    /// (the track filled in each step) ...
    pub(super) attachments: Vec<crate::coupling::substeps::TrackAttachment>,
    /// ... and their bodies.
    pub(super) attachment_bodies: Vec<RigidBodyHandle>,
    pub(super) coupled: Vec<ColliderHandle>,
    pub(super) tracks: TrackSet,
    pub(super) substep_scratch: crate::coupling::substeps::SubstepScratch,
    pub(super) contact_region: NodeSelection,
    pub(super) supports: Option<NodeSelection>,
    pub(super) direction: DVec3,
    pub(super) initial_energy: f64,
    pub(super) history: History,
    pub(super) next_record: f64,
    pub(super) largest_balance_error: f64,
    pub(super) supported: Vec<bool>,
    pub(super) supported_at_broken: usize,
    pub(super) first_rupture_time: Option<f64>,
    pub(super) max_temperature: f64,
    /// The node and link ranges of the scenario's `[[sheets]]` (empty
    /// without) ...
    pub(super) parts: Vec<super::setup::PartRange>,
    /// ... and the hottest each has been over the run, K.
    pub(super) part_max_temperature: Vec<f64>,
    pub(super) dt_range: (f64, f64),
    pub(super) step_log: Vec<StepRecord>,
    pub(super) step_totals: StepTotals,
    pub(super) snapshot: Option<SheetSnapshot>,
    pub(super) status: RunStatus,
    pub(super) reason: Option<String>,
    pub(super) outcome: Option<Outcome>,
    pub(super) wall: Duration,
    pub(super) warnings: Vec<crate::Warning>,
}

impl Simulation {
    /// Builds the sheet, its supports and the rapier world of `scenario`.
    ///
    /// # Errors
    /// what [`Scenario::validate`](crate::scenario::Scenario::validate) refuses; [`MailleError::TooLarge`] for a sheet the machine cannot hold; [`MailleError::InvalidParameter`] for supports, an aim or a start that select or overlap nothing they should, a fixed step above the critical step, or an initial state that is not finite; a network file's errors.
    pub fn new(scenario: &Scenario) -> Result<Self> {
        use super::setup;
        scenario.validate()?;
        let setup::BuiltSheet {
            mut sheet,
            supports,
            contact_region,
            direction,
            parts,
        } = setup::build_sheet(scenario)?;
        let mut warnings = setup::start_warnings(scenario, &sheet)?;
        let mut world = PhysicsWorld::new();
        world.gravity = vec_out(scenario.gravity);
        world.integration_parameters.normalized_max_linear_velocity =
            crate::rapier::math::Real::MAX;
        let (projectiles, mut coupled) = setup::insert_projectiles(&mut world, &sheet, scenario)?;
        let projectile = projectiles[0];
        let (scene_handles, scene_dynamic) =
            setup::insert_bodies(&mut world, &sheet, scenario, &mut coupled)?;
        setup::check_start(
            &world,
            &sheet,
            scenario,
            &coupled,
            projectiles.len(),
            &mut warnings,
        )?;
        let (attachments, attachment_bodies) =
            setup::attach(&mut sheet, &world, scenario, &scene_handles)?;

        let kinetic_body: f64 = projectiles
            .iter()
            .chain(&scene_dynamic)
            .map(|&b| real_in(world.bodies[b].kinetic_energy()))
            .sum();
        let initial_energy = sheet.ledger(kinetic_body, 0.0).total();
        let body_start = projectiles
            .iter()
            .chain(&scene_dynamic)
            .map(|&b| vec_in(world.bodies[b].center_of_mass()))
            .collect();
        let max_temperature = sheet.totals().max_temperature;
        let part_max_temperature = vec![max_temperature; parts.len()];
        let mut sim = Self {
            parts,
            part_max_temperature,
            scenario: scenario.clone(),
            sheet,
            integrator: scenario.integrator.build(scenario.time_step),
            step_log: Vec::new(),
            step_totals: StepTotals::default(),
            snapshot: None,
            status: RunStatus::Complete,
            reason: None,
            world,
            projectile,
            projectiles,
            scene_dynamic,
            rigid_contact_loss: 0.0,
            body_start,
            attachments,
            attachment_bodies,
            coupled,
            tracks: TrackSet::default(),
            substep_scratch: Default::default(),
            contact_region,
            supports,
            direction,
            initial_energy,
            history: History::default(),
            next_record: 0.0,
            largest_balance_error: 0.0,
            supported: Vec::new(),
            supported_at_broken: usize::MAX,
            first_rupture_time: None,
            max_temperature,
            dt_range: (f64::INFINITY, 0.0),
            outcome: None,
            wall: Duration::ZERO,
            warnings,
        };
        if let Some(q) = sim.non_finite_quantity() {
            return Err(MailleError::InvalidParameter {
                name: "the scenario's initial state".into(),
                value: q,
                allowed: "inputs whose sheet, projectiles and energies are finite numbers                           (a mass, speed or temperature so large that its energy overflows is not)",
            });
        }
        sim.record();
        sim.next_record = scenario.record_interval;
        Ok(sim)
    }

    /// What the run changed of what it was asked, in words (a thread count
    /// above the machine's cores): the binary prints these, the summary
    /// keeps them.
    pub fn warnings(&self) -> &[crate::Warning] {
        &self.warnings
    }

    /// The sheet.
    pub fn sheet(&self) -> &Sheet {
        &self.sheet
    }

    /// The rapier world.
    pub fn world(&self) -> &PhysicsWorld {
        &self.world
    }

    /// The scenario being run.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The history so far.
    pub fn history(&self) -> &History {
        &self.history
    }

    /// The contact region (nodes within one projectile radius of the axis).
    pub fn contact_region(&self) -> &NodeSelection {
        &self.contact_region
    }

    /// The steps taken since the last [`Self::drain_steps`] (every step,
    /// if it was never called).
    pub fn steps(&self) -> &[StepRecord] {
        &self.step_log
    }

    /// Takes the steps recorded since the last call, so that a long run
    /// streams `steps.csv` instead of holding it (the summary's step totals
    /// are kept apart and do not change).
    pub fn drain_steps(&mut self) -> std::vec::Drain<'_, StepRecord> {
        self.step_log.drain(..)
    }

    /// The projectiles: centre of mass, velocity (m, m/s) and radius across
    /// the flight (m), the first being *the* projectile.
    pub fn projectiles(&self) -> Vec<(DVec3, DVec3, f64)> {
        self.projectiles
            .iter()
            .zip(&self.scenario.projectiles)
            .map(|(&h, p)| {
                let rb = &self.world.bodies[h];
                (
                    vec_in(rb.center_of_mass()),
                    vec_in(rb.linvel()),
                    p.shape.radius(),
                )
            })
            .collect()
    }

    /// The fixed nodes, if any.
    pub fn supports(&self) -> Option<&NodeSelection> {
        self.supports.as_ref()
    }

    /// Projectile velocity, m/s.
    pub fn projectile_velocity(&self) -> DVec3 {
        vec_in(self.world.bodies[self.projectile].linvel())
    }

    /// Projectile centre of mass, m.
    pub fn projectile_position(&self) -> DVec3 {
        vec_in(self.world.bodies[self.projectile].center_of_mass())
    }

    /// Projectile momentum, kg·m/s.
    pub fn projectile_momentum(&self) -> DVec3 {
        let rb = &self.world.bodies[self.projectile];
        real_in(rb.mass()) * vec_in(rb.linvel())
    }

    /// The energy ledger now.
    pub fn ledger(&self) -> crate::ledger::EnergyLedger {
        let kinetic_body: f64 = self
            .projectiles
            .iter()
            .chain(&self.scene_dynamic)
            .map(|&b| real_in(self.world.bodies[b].kinetic_energy()))
            .sum();
        let mut ledger = self.sheet.ledger(kinetic_body, self.initial_energy);
        ledger.contact_dissipation += self.rigid_contact_loss;
        // Gravity's work on the dynamic bodies (exact for a uniform field).
        let g = self.scenario.gravity;
        if g != DVec3::ZERO {
            ledger.external_work += self
                .projectiles
                .iter()
                .chain(&self.scene_dynamic)
                .zip(&self.body_start)
                .map(|(&b, x0)| {
                    let rb = &self.world.bodies[b];
                    real_in(rb.mass()) * g.dot(vec_in(rb.center_of_mass()) - *x0)
                })
                .sum::<f64>();
        }
        ledger
    }

    /// The first quantity of the run that is not a finite number, named
    /// with its value: the sheet's totals, a projectile's pose and
    /// velocities, the ledger's terms.
    pub fn non_finite_quantity(&self) -> Option<String> {
        if let Some(q) = self.sheet.non_finite_quantity() {
            return Some(q);
        }
        for (k, &h) in self.projectiles.iter().enumerate() {
            let rb = &self.world.bodies[h];
            let q = quat_in(*rb.rotation());
            let checks = [
                ("position", vec_in(rb.center_of_mass())),
                ("velocity", vec_in(rb.linvel())),
                ("angular velocity", vec_in(rb.angvel())),
                ("rotation", glam::DVec3::new(q.x, q.y, q.z + q.w)),
            ];
            if let Some((name, v)) = checks.into_iter().find(|(_, v)| !v.is_finite()) {
                return Some(format!("projectiles[{k}] {name} is {v}"));
            }
        }
        self.ledger()
            .non_finite_term()
            .map(|t| format!("the energy ledger's {t}"))
    }

    /// How the run ended, once it has.
    pub fn outcome(&self) -> Option<Outcome> {
        self.outcome
    }

    /// The coupled colliders as the substep loop's tracks (one per
    /// collider, in the order they were coupled).
    /// Hands the substep's result to rapier and steps it: each dynamic
    /// body's impulse (or, with advanced poses, the velocity that lands it
    /// where the sheet saw it, its own velocity restored after), rapier's
    /// step of `taken` (the integrator may have taken less than `dt`), and
    /// the energy rapier's own contacts between the bodies changed, booked
    /// as contact dissipation (a gain past a millionth of the energy in
    /// play is an error naming the body). Returns the step taken, s.
    fn hand_back_and_step(&mut self, dt: f64, taken: f64, advanced: bool, t: f64) -> Result<f64> {
        // What rapier is handed, to restore after its step (advanced poses:
        // the velocity that lands each body where the sheet saw it, then
        // the body's own velocity back).
        let iterations = self.world.integration_parameters.num_solver_iterations;
        self.tracks
            .hand_back(&mut self.world.bodies, dt, advanced, iterations);
        // The integrator may have taken less than asked (an adaptive one
        // cuts): rapier follows. (With attached nodes the sheet fills the
        // step instead: their bodies were moved over all of it.)
        let dt = taken;
        self.world.integration_parameters.dt = real_out(dt);
        // Rapier's own contacts between the bodies (a projectile meeting a
        // backing plate) change their kinetic energy inside its step: booked
        // as contact dissipation (free flight changes nothing: the energy
        // measured is kinetic plus gravity's potential, `−m·g·x`).
        let g = self.scenario.gravity;
        let body_energy = |sim: &Self| -> f64 {
            sim.projectiles
                .iter()
                .chain(&sim.scene_dynamic)
                .map(|&b| {
                    let rb = &sim.world.bodies[b];
                    real_in(rb.kinetic_energy())
                        - real_in(rb.mass()) * g.dot(vec_in(rb.center_of_mass()))
                })
                .sum()
        };
        // (With advanced poses the bodies' own velocities are the ones
        // restored after rapier's step: measured with those.)
        let before = if self.scenario.bodies.is_empty() && self.projectiles.len() == 1 {
            None
        } else if !self.tracks.handed() {
            Some(body_energy(self))
        } else {
            self.tracks
                .show_own_velocities(&mut self.world.bodies, true);
            let e = body_energy(self);
            self.tracks
                .show_own_velocities(&mut self.world.bodies, false);
            Some(e)
        };
        self.world.step();
        self.tracks.finish(&mut self.world.bodies);
        if let Some(before) = before {
            let loss = before - body_energy(self);
            self.rigid_contact_loss += loss;
            // rapier's contacts between bodies dissipate, or exchange
            // nothing to roundoff; a kinematic body driving a dynamic one
            // does work maille's ledger cannot book. Either way a run
            // whose bodies gained energy in rapier's contacts past a
            // millionth of the energy in play is not one to trust.
            let scale = self.initial_energy.abs() + self.sheet.totals().external_work.abs();
            if loss < -1e-6 * scale {
                let gained = self
                    .projectiles
                    .iter()
                    .chain(&self.scene_dynamic)
                    .max_by(|&&a, &&b| {
                        let speed =
                            |h: RigidBodyHandle| vec_in(self.world.bodies[h].linvel()).length();
                        speed(a).total_cmp(&speed(b))
                    })
                    .and_then(|&h| self.track_name(h))
                    .unwrap_or_else(|| "a body".into());
                return Err(MailleError::EnergyCreated {
                    time: t,
                    step: self.sheet.totals().steps,
                    dt,
                    energy: -loss,
                    by: format!("{gained} in rapier's contacts between the bodies"),
                });
            }
        }
        Ok(dt)
    }

    /// The scenario's name of the body of `handle`: `projectiles[k]` or
    /// `bodies[k]`.
    fn track_name(&self, handle: RigidBodyHandle) -> Option<String> {
        let k = self.tracks.position(handle)?;
        Some(self.body_name(k))
    }

    /// The scenario's name of the `k`-th coupled body (the projectiles,
    /// then the scene's bodies).
    fn body_name(&self, k: usize) -> String {
        let p = self.scenario.projectiles.len();
        if k < p {
            format!("projectiles[{k}]")
        } else {
            format!("bodies[{}]", k - p)
        }
    }

    /// `e` with the body it concerns named as the scenario names it.
    fn name_body(&self, mut e: MailleError) -> MailleError {
        if let MailleError::ContactGainedEnergy { body, body_at, .. }
        | MailleError::LargeStepThrewBody { body, body_at, .. } = &mut e
        {
            *body = self.name_near(std::mem::take(body), *body_at);
        }
        e
    }

    /// The scenario's name of the tracked body whose centre of mass started
    /// the step nearest `at` (`fallback` when nothing is tracked).
    fn name_near(&self, fallback: String, at: DVec3) -> String {
        self.tracks
            .tracks
            .iter()
            .enumerate()
            .min_by(|a, b| {
                a.1.start_com
                    .distance(at)
                    .total_cmp(&b.1.start_com.distance(at))
            })
            .map_or(fallback, |(k, _)| self.body_name(k))
    }

    /// One step of sheet and rapier on the shared clock; also checks the end
    /// conditions. Errors when the run goes unstable.
    ///
    /// # Errors
    /// [`MailleError::Unstable`](crate::MailleError::Unstable) for a step size or a state that is not finite; the contact errors ([`MailleError::ContactNotConverged`](crate::MailleError::ContactNotConverged), [`MailleError::ContactGainedEnergy`](crate::MailleError::ContactGainedEnergy), [`MailleError::Tunnelled`](crate::MailleError::Tunnelled)); the ledger limit.
    pub fn step(&mut self) -> Result<StepReport> {
        let start = Instant::now();
        let t = self.sheet.time();
        self.tracks
            .follow_colliders(&self.coupled, &self.world.bodies, &self.world.colliders)?;
        let dt = self.choose_step(t)?;
        let (report, taken) = self.substep(dt)?;
        let dt = self.hand_back_and_step(dt, taken, !self.attachments.is_empty(), t)?;
        self.log_step(&report, dt);
        self.check_step(&report, dt)?;
        self.record_and_end(&report);
        self.wall += start.elapsed();
        Ok(report)
    }

    /// Equal steps up to the next record time, none above the rule's step
    /// nor long enough for a body to cross a node unseen: rows land on
    /// exact times and the step never jumps. Returns the step, s.
    fn choose_step(&self, t: f64) -> Result<f64> {
        let end = &self.scenario.end;
        let dt_rule = self
            .tracks
            .tracks
            .iter()
            .map(|t| t.body.crossing_step())
            .fold(self.integrator.preferred_step(&self.sheet), f64::min);
        let to_record = self.next_record.min(end.t_end) - t;
        let dt = to_record / (to_record / dt_rule).ceil().max(1.0);
        if !(dt.is_finite() && dt > 0.0) {
            return Err(MailleError::Unstable {
                time: t,
                step: self.sheet.totals().steps,
                dt,
                quantity: "the step size is not a positive number".into(),
            });
        }
        Ok(dt)
    }

    /// The coupling loop every scene runs (`coupling/substeps.rs`), here
    /// with one substep `dt` (s) on the shared clock and the bodies where
    /// rapier has them; rapier then takes the impulses and moves them.
    /// Attached nodes are aimed where their body will be (advanced poses,
    /// gravity on the dynamic bodies within the loop); without
    /// attachments the bodies stay where rapier has them (rapier then
    /// applies gravity). Returns the sheet's step report and the time it
    /// took, s.
    fn substep(&mut self, dt: f64) -> Result<(StepReport, f64)> {
        for (held, handle) in self.attachments.iter_mut().zip(&self.attachment_bodies) {
            let track = self
                .tracks
                .position(*handle)
                .expect("scene bodies are coupled");
            self.tracks.tracks[track].holds = true;
            held.track = track;
        }
        let mut sheets = [crate::coupling::substeps::SubstepSheet {
            sheet: &mut self.sheet,
            integrator: self.integrator.as_mut(),
            friction: 0.0,
            attachments: &self.attachments,
            once: false,
            steps: 0,
            iterations: 0,
            ruptures: 0,
            record_touches: false,
            touches: Vec::new(),
            failed: None,
        }];
        let advanced = !self.attachments.is_empty();
        let g = self.scenario.gravity;
        for t in &mut self.tracks.tracks {
            t.gravity = if advanced && t.dynamic {
                g
            } else {
                DVec3::ZERO
            };
        }
        let outcome = crate::coupling::substeps::run_substeps(
            &mut self.tracks.tracks,
            &mut sheets,
            1,
            dt,
            advanced,
            advanced,
            true,
            &mut self.substep_scratch,
        )
        .map_err(|e| self.name_body(e))?;
        let report = outcome.last.expect("one substep was taken");
        Ok((report, outcome.taken))
    }

    /// The step's row of `steps.csv` and the step range.
    fn log_step(&mut self, report: &StepReport, dt: f64) {
        self.step_totals.add(report);
        self.step_log.push(StepRecord {
            time: self.sheet.time(),
            dt,
            iterations: report.iterations,
            staggered_passes: report.staggered_passes,
            rejected: report.rejected,
            force_evaluations: report.force_evaluations,
        });
        self.dt_range = (self.dt_range.0.min(dt), self.dt_range.1.max(dt));
    }

    /// After the step: every quantity finite, the hottest node and first
    /// rupture noted, the melting warning once, and the ledger within its
    /// limit.
    fn check_step(&mut self, report: &StepReport, dt: f64) -> Result<()> {
        if let Some(quantity) = self.non_finite_quantity() {
            return Err(MailleError::Unstable {
                time: self.sheet.time(),
                step: self.sheet.totals().steps,
                dt,
                quantity,
            });
        }
        let totals = *self.sheet.totals();
        self.max_temperature = self.max_temperature.max(totals.max_temperature);
        if self
            .part_max_temperature
            .iter()
            .any(|&t| totals.max_temperature > t)
        {
            let theta = self.sheet.network().nodes().temperatures();
            for (part, t) in self.parts.iter().zip(&mut self.part_max_temperature) {
                *t = theta[part.nodes.clone()].iter().fold(*t, |m, &x| m.max(x));
            }
        }
        if !self
            .warnings
            .iter()
            .any(|w| matches!(w, crate::Warning::AboveMeltingPoint { .. }))
            && let Some(w) = self.sheet.melting_warning(0)
        {
            self.warnings.push(w);
        }
        if report.ruptures > 0 && self.first_rupture_time.is_none() {
            self.first_rupture_time = self.sheet.ruptures().first().map(|r| r.time);
        }
        let ledger = self.ledger();
        let error = ledger.balance_error();
        if error.abs() > self.largest_balance_error.abs() {
            self.largest_balance_error = error;
        }
        let limit = self.scenario.end.max_balance_error;
        if error.is_nan() || error.abs() > limit {
            return Err(MailleError::Unstable {
                time: totals.time,
                step: totals.steps,
                dt,
                quantity: format!(
                    "energy balance error {:.3e} exceeds the limit {:.1e} (total {:.6e} J against {:.6e} J in)",
                    error,
                    limit,
                    ledger.total(),
                    ledger.initial + ledger.external_work
                ),
            });
        }
        Ok(())
    }

    /// A history row at each record time and at each rupture; the end
    /// conditions at record times and the time limit at every step.
    fn record_and_end(&mut self, report: &StepReport) {
        let totals = *self.sheet.totals();
        let interval = self.scenario.record_interval;
        let at_record = totals.time >= self.next_record - 1e-9 * interval;
        if at_record {
            while self.next_record <= totals.time + 1e-9 * interval {
                self.next_record += interval;
            }
        }
        if at_record || report.ruptures > 0 {
            self.record();
        }
        if at_record {
            self.check_end();
        }
        if self.outcome.is_none() && totals.time >= self.scenario.end.t_end * (1.0 - 1e-12) {
            self.outcome = Some(Outcome::TimeLimit);
        }
        if self.outcome.is_some() && !at_record && report.ruptures == 0 {
            self.record();
        }
    }

    /// Steps until an end condition holds, then summarises.
    ///
    /// # Errors
    /// the error that stopped the run (a step gone unstable, a contact failure, the ledger limit); [`Self::run_until`] gives the output up to it instead.
    pub fn run(self) -> Result<RunOutput> {
        let mut out = self.run_until(&AtomicBool::new(false));
        match out.failure.take() {
            Some(e) => Err(e),
            None => Ok(out),
        }
    }

    /// Steps until an end condition holds, `stop` is raised (Ctrl-C), the
    /// step limit `end.max_steps` is reached, or a step fails; then
    /// summarises what there is. The summary's `status` says which
    /// (`complete`, `interrupted`, `failed`) and `reason` why.
    pub fn run_until(mut self, stop: &AtomicBool) -> RunOutput {
        let mut failure = None;
        while self.outcome.is_none() {
            if let Some(reason) = self.interruption(stop) {
                self.interrupt(reason);
                break;
            }
            if let Err(e) = self.step() {
                failure = Some(e);
                break;
            }
        }
        if let Some(e) = &failure {
            self.status = RunStatus::Failed;
            self.reason = Some(e.to_string());
            if self.non_finite_quantity().is_none() {
                self.record();
            }
        }
        let mut out = self.finish();
        out.failure = failure;
        out
    }

    /// Why the run should stop now, if it should: `stop` raised, or the
    /// step limit reached.
    pub fn interruption(&self, stop: &AtomicBool) -> Option<String> {
        if stop.load(Ordering::Relaxed) {
            return Some("interrupted by a signal (Ctrl-C, SIGTERM or SIGHUP)".into());
        }
        match self.scenario.end.max_steps {
            Some(max) if self.sheet.totals().steps >= max => {
                Some(format!("stopped after {max} steps (end.max_steps)"))
            }
            _ => None,
        }
    }

    /// Ends the run early, for `reason`: the summary says so.
    pub fn interrupt(&mut self, reason: String) {
        self.status = RunStatus::Interrupted;
        self.reason = Some(reason);
        self.record();
    }

    /// Marks the run as failed with `error` (its history stays as it is).
    pub fn fail(&mut self, error: &MailleError) {
        self.status = RunStatus::Failed;
        self.reason = Some(error.to_string());
    }

    /// The summary of the run so far (complete once [`Self::outcome`] is set).
    pub fn summary(&self) -> Summary {
        let network = self.sheet.network();
        let links = network.links();
        let radius = self.scenario.projectile().shape.radius();
        let aim = self.scenario.projectile().aim;
        let d = self.direction;
        let fixed: Vec<DVec3> = self
            .supports
            .iter()
            .flat_map(|s| s.indices())
            .map(|&i| network.nodes().reference_positions()[i as usize])
            .collect();
        let (mut in_contact, mut near_supports) = (0, 0);
        for l in (0..links.len()).filter(|&l| !links.intact()[l]) {
            let m = network.link_reference_midpoint(l);
            let r = m - aim;
            if (r - r.dot(d) * d).length() <= radius {
                in_contact += 1;
            }
            if fixed.iter().any(|f| f.distance(m) <= 5e-3) {
                near_supports += 1;
            }
        }
        let t = self.sheet.totals();
        let ledger = self.ledger();
        Summary {
            name: self.scenario.name.clone(),
            supports: self.scenario.supports_label(),
            impact_speed_m_s: self.scenario.projectile().speed,
            outcome: self.outcome,
            perforated: self.outcome == Some(Outcome::Perforated),
            final_velocity_m_s: self.projectile_velocity().dot(d),
            first_rupture_time_s: self.first_rupture_time,
            max_temperature_k: self.max_temperature,
            heat_j: ledger.heat,
            contact_dissipation_j: ledger.contact_dissipation,
            broken_links: t.broken_links,
            broken_links_in_contact_region: in_contact,
            broken_links_near_supports: near_supports,
            energy_balance_error: self.largest_balance_error.abs(),
            supported_fraction: {
                let mut supported = Vec::new();
                supported_nodes(network, &mut supported);
                fraction(&supported)
            },
            final_balance_error: ledger.balance_error(),
            steps: t.steps,
            end_time_s: t.time,
            wall_time_s: self.wall.as_secs_f64(),
            integrator: self.integrator.name().to_string(),
            nodes: network.nodes().len(),
            links: links.len(),
            dt_min_s: self.dt_range.0,
            dt_max_s: self.dt_range.1,
            contact_cap_hits: t.contact_cap_hits,
            min_gap_m: t.min_contact_gap,
            broken_links_per_layer: {
                let layers = match self.scenario.network_file {
                    None => self.scenario.sheet.layers.max(1),
                    Some(_) => 1,
                };
                links.broken_counts(layers)
            },
            sheets: self
                .parts
                .iter()
                .zip(&self.part_max_temperature)
                .map(|(part, &max_temperature_k)| SheetPartSummary {
                    nodes: part.nodes.len(),
                    links: part.links.len(),
                    broken_links: links.broken_in(part.links.clone()),
                    first_rupture_time_s: self
                        .sheet
                        .ruptures()
                        .iter()
                        .find(|r| part.links.contains(&(r.link as usize)))
                        .map(|r| r.time),
                    max_temperature_k,
                })
                .collect(),
            support_impulse_n_s: t.support_impulse,
            warnings: self.warnings.clone(),
            status: self.status,
            reason: self.reason.clone(),
            scenario: Some(self.scenario.clone()),
            force_evaluations: self.step_totals.force_evaluations,
            rejected_steps: self.step_totals.rejected,
            mean_iterations: self.step_totals.iterations as f64
                / self.step_totals.steps.max(1) as f64,
        }
    }

    /// Fraction of the nodes connected to a support through intact links,
    /// as of the last perforation check (all of them before any rupture).
    fn supported_fraction(&self) -> f64 {
        fraction(&self.supported)
    }

    fn finish(self) -> RunOutput {
        RunOutput {
            summary: self.summary(),
            ruptures: self.sheet.ruptures().to_vec(),
            snapshot: self.snapshot,
            history: self.history,
            steps: self.step_log,
            failure: None,
        }
    }

    /// The state of the sheet for the temperature map: just before the first
    /// rupture (the last record time without one), or at `output.map_time`.
    pub fn snapshot(&self) -> Option<&SheetSnapshot> {
        self.snapshot.as_ref()
    }

    fn take_snapshot(&mut self) {
        let t = self.sheet.time();
        let wanted = match self.scenario.output.map_time {
            Some(at) => self.snapshot.is_none() && t >= at - 1e-9 * self.scenario.record_interval,
            None => self.sheet.ruptures().is_empty(),
        };
        if wanted {
            // The buffers of the last snapshot are reused: no allocation.
            let network = self.sheet.network();
            let snap = self.snapshot.get_or_insert_with(|| SheetSnapshot {
                time: t,
                positions: Vec::new(),
                temperatures: Vec::new(),
                intact: Vec::new(),
            });
            snap.time = t;
            snap.positions.clear();
            snap.positions.extend(network.nodes().positions().iter());
            snap.temperatures.clear();
            snap.temperatures
                .extend_from_slice(network.nodes().temperatures());
            snap.intact.clear();
            snap.intact.extend_from_slice(network.links().intact());
        }
    }

    fn record(&mut self) {
        let totals = self.sheet.totals();
        let row = HistoryRow {
            time: totals.time,
            projectile_position: self.projectile_position(),
            projectile_velocity: self.projectile_velocity(),
            broken_links: totals.broken_links,
            max_temperature: totals.max_temperature,
            mean_temperature: self.sheet.mean_temperature(),
            mean_temperature_contact: self
                .sheet
                .mean_temperature_of(self.contact_region.indices()),
            ledger: self.ledger(),
        };
        if self.history.rows.last().is_some_and(|r| r.time == row.time) {
            self.history.rows.pop();
            let keep = self.history.sheets.len().saturating_sub(self.parts.len());
            self.history.sheets.truncate(keep);
        }
        self.history.rows.push(row);
        let network = self.sheet.network();
        let theta = network.nodes().temperatures();
        for (k, part) in self.parts.iter().enumerate() {
            let t = &theta[part.nodes.clone()];
            self.history.sheets.push(super::history::SheetHistoryRow {
                time: row.time,
                sheet: k,
                broken_links: network.links().broken_in(part.links.clone()),
                max_temperature: t.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                mean_temperature: t.iter().sum::<f64>() / t.len().max(1) as f64,
            });
        }
        self.take_snapshot();
    }

    /// End conditions checked at each record time: turned back, or gone
    /// through (rear of the projectile past every supported node).
    fn check_end(&mut self) {
        let end = &self.scenario.end;
        let d = self.direction;
        if end.stop_on_rebound && self.projectile_velocity().dot(d) < 0.0 {
            self.outcome = Some(Outcome::Stopped);
            return;
        }
        let broken = self.sheet.totals().broken_links;
        if !end.stop_on_perforation || broken == 0 {
            return;
        }
        if self.supported_at_broken != broken {
            supported_nodes(self.sheet.network(), &mut self.supported);
            self.supported_at_broken = broken;
        }
        let collider = &self.world.colliders[self.coupled[0]];
        let aabb = collider.compute_aabb();
        let (mins, maxs) = (vec_in(aabb.mins), vec_in(aabb.maxs));
        let rear = (0..8)
            .map(|k| {
                let c = DVec3::new(
                    if k & 1 == 0 { mins.x } else { maxs.x },
                    if k & 2 == 0 { mins.y } else { maxs.y },
                    if k & 4 == 0 { mins.z } else { maxs.z },
                );
                c.dot(d)
            })
            .fold(f64::INFINITY, f64::min);
        let x = self.sheet.network().nodes().positions();
        let front = (0..x.len())
            .filter(|&i| self.supported[i])
            .map(|i| x.get(i).dot(d))
            .fold(f64::NEG_INFINITY, f64::max);
        if rear > front {
            self.outcome = Some(if self.supported_fraction() >= 0.5 {
                Outcome::Perforated
            } else {
                Outcome::TornOff
            });
        }
    }
}

fn fraction(flags: &[bool]) -> f64 {
    if flags.is_empty() {
        return 1.0;
    }
    flags.iter().filter(|&&s| s).count() as f64 / flags.len() as f64
}
