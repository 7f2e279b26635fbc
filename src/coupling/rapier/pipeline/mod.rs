//! Stepping chain-mail sheets against a rapier world: one rapier step as
//! named phases, each in its file.
//!
//! ```text
//! reach::sheet_boxes → near: near_colliders → settle_mass_properties → track_colliders → track_holders
//!   → mode: choose_kinds → substeps → back_up → substep::run_sheets → sheet_events::sheet_events → TrackSet::hand_back → warnings::warn_melting → warnings::warn_meeting
//! (rapier's step)
//! finish (TrackSet::finish)
//! ```

mod mode;
mod near;
mod reach;
mod sheet_events;
mod substep;
mod warnings;

use super::convert::{real_in, vec_in};
use super::track_set::TrackSet;
use super::{SheetEvent, SheetEventHandler, SheetSet, check_shape};
use crate::coupling::step_mode::{StepKind, StepReason};
use crate::coupling::substeps::SubstepScratch;
use crate::error::{MailleError, Result};
use crate::rapier::prelude::{
    BroadPhaseBvh, ColliderHandle, ColliderSet, EventHandler, IntegrationParameters,
    InteractionGroups, NarrowPhase, PhysicsHooks, PhysicsWorld, RigidBodySet,
};
use glam::DVec3;
use mode::choose_kinds;
use near::{World, settle_mass_properties};
use reach::sheet_boxes;
use serde::{Deserialize, Serialize};

/// How the bodies touching a sheet move during the sheet's substeps inside
/// one rapier step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PoseMode {
    /// The pose stays where rapier left it; only the velocity reacts to the
    /// sheet's impulses, which rapier then integrates from the start pose.
    /// Right when a rapier step is one sheet step; wrong for a fast body
    /// over many substeps.
    Frozen,
    /// The pipeline moves each body in contact with the sheet along with the
    /// substeps (as rapier would, force-free), and hands rapier a state that
    /// lands the body where the sheet saw it, with the velocity the sheet
    /// left it (the default).
    #[default]
    Advanced,
}

/// Settings of [`ChainMailPipeline`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PipelineParameters {
    /// How bodies move during substeps (default: [`PoseMode::Advanced`]).
    pub pose_mode: PoseMode,
    /// Most substeps in one rapier step (default: `1_000_000`); beyond, the
    /// step is an error naming the substep it would need.
    pub max_substeps: u32,
    /// Most link updates (links × substeps) one rapier step may spend on a
    /// [`StepMode::Explicit`](crate::coupling::StepMode::Explicit) sheet (default: `Some(20_000_000)`, about
    /// half a second of one core at the measured ~25 ns a link update);
    /// beyond, that sheet's rapier step is taken by large implicit steps
    /// (feature `large-step`) and [`Warning::SubstepBudget`] says so once.
    /// `None`: no budget (explicit whatever it costs). Not applied while a
    /// body faster than [`FAST_BODY_SPEED`](crate::coupling::step_mode::FAST_BODY_SPEED) (50 m/s)
    /// is near the sheet (an impact, which a large step would get wrong),
    /// nor to [`StepMode::Auto`](crate::coupling::StepMode::Auto)'s explicit steps through an event.
    ///
    /// [`Warning::SubstepBudget`]: crate::Warning::SubstepBudget
    pub substep_budget: Option<u64>,
    /// Couples every collider whose collision groups interact with these
    /// (rapier's `InteractionGroups::test`) and whose shape can touch a
    /// sheet ([`check_shape`]; one that cannot is left out, not refused),
    /// besides those named with [`ChainMailPipeline::couple`] (default:
    /// `None`, only those).
    pub couple_all: Option<InteractionGroups>,
    /// Whether a sheet's failed step is the pipeline step's error
    /// (default: `true`, for analysis: nothing fails silently). `false`,
    /// for a game: the sheet goes back to where the rapier step started it
    /// (a copy of each sheet is kept every step for that), sits the rest
    /// of the step out, and [`SheetEvent::StepFailed`] says why; the other
    /// sheets and rapier step on. Errors of the scene itself (a speed cap,
    /// too many substeps, an unfinished step) stay errors.
    pub strict: bool,
    /// Contact between the sheets of the set (default: `true`): two
    /// sheets stepped explicitly, each with a contact radius (self contact
    /// on), whose boxes over the step meet take equal and opposite
    /// impulses in every substep so that no node of one comes within
    /// `r_A + r_B` of a node of the other (`coupling/sheet_contact.rs`).
    /// `false`: they pass through each other, and
    /// [`Warning::SheetsMeet`](crate::Warning::SheetsMeet) says so.
    pub sheet_contact: bool,
}

impl Default for PipelineParameters {
    fn default() -> Self {
        Self {
            pose_mode: PoseMode::Advanced,
            max_substeps: 1_000_000,
            substep_budget: Some(20_000_000),
            couple_all: None,
            strict: true,
            sheet_contact: true,
        }
    }
}

/// What one [`ChainMailPipeline::step`] did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PipelineReport {
    /// Sheet substeps in the rapier step.
    pub substeps: u32,
    /// The substep, s.
    pub substep: f64,
    /// Rigid bodies near a sheet during the step.
    pub bodies_near: usize,
    /// Largest number of nodes in contact in one substep.
    pub nodes_in_contact: u32,
    /// Links that ruptured.
    pub ruptures: u32,
    /// Warnings, each given once per pipeline (a speed cap that clips a fast
    /// coupled body, …). The library never prints: show them.
    pub warnings: Vec<crate::Warning>,
    /// How each sheet (in the set's order) was stepped, and why.
    pub sheets: Vec<SheetStepReport>,
    /// What happened to the sheets, in order: each rupture once.
    pub events: Vec<SheetEvent>,
}

/// How one sheet was stepped in one [`ChainMailPipeline::step`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SheetStepReport {
    /// Explicit substeps or large steps.
    pub kind: StepKind,
    /// Why ([`StepReason::Forced`] unless the mode is [`StepMode::Auto`](crate::coupling::StepMode::Auto) or
    /// the substep budget was exceeded).
    pub reason: StepReason,
    /// The sheet's integrator steps (substeps, or large steps and their cuts).
    pub steps: u32,
    /// The integrator's iterations summed over the steps: Newton's for
    /// large steps, one a step for central differences.
    pub iterations: u32,
}

/// Steps the sheets of a [`SheetSet`] against a rapier world, in the manner
/// of salva's `FluidsPipeline`.
///
/// One rapier step `Δt_r`:
///
/// ```text
/// step():   find the coupled colliders near each sheet (rapier's broad phase)
///           substep every sheet n = ⌈Δt_r / stable substep⌉ times:
///             gravity on the tracked dynamic bodies
///             attached nodes aimed at their body's pose at the substep's end
///             each sheet's integrator step, contact against the tracked bodies
///             the attached nodes' link pull on their bodies
///             the bodies moved over the substep (PoseMode::Advanced)
///           hand rapier the result: impulses (Frozen), or a velocity that
///           lands each body where the substeps left it (Advanced)
/// (rapier's PhysicsPipeline::step)
/// finish(): the velocities the substeps left, plus whatever rapier's own
///           contacts and joints added
/// ```
///
/// [`Self::step_world`] does all three for a [`PhysicsWorld`]. Only the
/// colliders registered with [`Self::couple`] touch the sheets; dynamic
/// bodies take the reversed contact impulses at the contact points (so
/// off-centre hits spin them), kinematic and fixed ones push and take
/// nothing back.
///
/// # Example
///
/// README's scene, `examples/quickstart.rs` as it is: a 41 × 41 sheet hung
/// by its edges on a fixed frame, a 4.4 g sphere at 600 m/s.
///
#[doc = concat!("```\n", include_str!("../../../../examples/quickstart.rs"), "```")]
#[derive(Default)]
pub struct ChainMailPipeline {
    /// The settings.
    pub params: PipelineParameters,
    coupled: Vec<ColliderHandle>,
    tracks: TrackSet,
    substep_scratch: SubstepScratch,
    warned_cap: bool,
    /// The sheets whose melting warning was given.
    warned_melting: Vec<bool>,
    /// The sheets whose substep-budget warning was given.
    warned_budget: Vec<bool>,
    /// The pairs of sheets whose meeting was said.
    warned_meeting: Vec<[usize; 2]>,
    steps: u64,
    fastest: f64,
}

impl ChainMailPipeline {
    /// A pipeline with default settings and no coupled collider.
    pub fn new() -> Self {
        Self::default()
    }

    /// Lets the collider `handle` touch the sheets. Errors if it does not
    /// exist, or if its shape cannot touch a sheet ([`check_shape`]: height
    /// fields, unoriented meshes, shapes without volume) — here, at
    /// insertion, never mid-run.
    ///
    /// # Errors
    /// [`MailleError::Body`](crate::MailleError::Body) if the collider is not in the set or its shape cannot touch a sheet.
    pub fn couple(&mut self, handle: ColliderHandle, colliders: &ColliderSet) -> Result<()> {
        let collider = colliders.get(handle).ok_or_else(|| {
            MailleError::Body(format!("collider {handle:?} is not in the collider set"))
        })?;
        check_shape(collider.shape())
            .map_err(|e| MailleError::Body(format!("collider {handle:?}: {e}")))?;
        if let Err(at) = self.coupled.binary_search_by_key(&key(handle), |h| key(*h)) {
            self.coupled.insert(at, handle);
        }
        Ok(())
    }

    /// Lifts rapier's linear speed cap (`normalized_max_linear_velocity`,
    /// 400 m/s at rapier's default length unit) so that fast bodies keep
    /// their speed. A step with a coupled dynamic body at or past the cap
    /// is an error; one within 5 % of it a [`crate::Warning::SpeedCap`].
    pub fn lift_speed_cap(params: &mut crate::rapier::prelude::IntegrationParameters) {
        params.normalized_max_linear_velocity = crate::rapier::math::Real::MAX;
    }

    /// Stops the collider `handle` touching the sheets.
    pub fn decouple(&mut self, handle: ColliderHandle) {
        if let Ok(at) = self.coupled.binary_search_by_key(&key(handle), |h| key(*h)) {
            self.coupled.remove(at);
        }
    }

    /// The coupled colliders.
    pub fn coupled(&self) -> &[ColliderHandle] {
        &self.coupled
    }

    /// [`Self::step`], rapier's step, and [`Self::finish`], for a
    /// [`PhysicsWorld`].
    ///
    /// # Errors
    /// as [`Self::step`].
    pub fn step_world(
        &mut self,
        world: &mut PhysicsWorld,
        sheets: &mut SheetSet,
    ) -> Result<PipelineReport> {
        self.step_world_with_events(world, sheets, &(), &(), &())
    }

    /// [`Self::step_world`] with rapier's physics hooks and event handler
    /// for rapier's step, and the sheets' events handed to `sheet_events`
    /// (also in the report).
    ///
    /// # Errors
    /// as [`Self::step`].
    pub fn step_world_with_events(
        &mut self,
        world: &mut PhysicsWorld,
        sheets: &mut SheetSet,
        hooks: &dyn PhysicsHooks,
        events: &dyn EventHandler,
        sheet_events: &dyn SheetEventHandler,
    ) -> Result<PipelineReport> {
        let report = self.step(
            vec_in(world.gravity),
            &world.integration_parameters,
            sheets,
            &mut world.bodies,
            &world.colliders,
            &world.broad_phase,
            &world.narrow_phase,
        )?;
        for event in &report.events {
            sheet_events.handle_sheet_event(event.clone());
        }
        world.step_with_events(hooks, events);
        self.finish(&mut world.bodies);
        Ok(report)
    }

    /// Advances every sheet over the rapier step `params.dt`, before rapier's
    /// own step; call [`Self::finish`] after it.
    #[allow(clippy::too_many_arguments)]
    ///
    /// # Errors
    /// [`MailleError::Body`] for a coupled dynamic body at or past rapier's speed cap; [`MailleError::Unstable`] if one rapier step needs more than `max_substeps` substeps or a sheet goes unstable; the contact errors of a substep ([`MailleError::ContactNotConverged`], [`MailleError::ContactGainedEnergy`], [`MailleError::Tunnelled`]).
    pub fn step(
        &mut self,
        gravity: DVec3,
        params: &IntegrationParameters,
        sheets: &mut SheetSet,
        bodies: &mut RigidBodySet,
        colliders: &ColliderSet,
        broad_phase: &BroadPhaseBvh,
        narrow_phase: &NarrowPhase,
    ) -> Result<PipelineReport> {
        let mut report = PipelineReport::default();
        if self.tracks.handed() {
            return Err(MailleError::Body(
                "the last rapier step was not finished: call ChainMailPipeline::finish(&mut bodies) \
                 after rapier's step (or use step_world, which does all three)"
                    .into(),
            ));
        }
        let dt = real_in(params.dt);
        if dt.is_nan() || dt <= 0.0 || sheets.is_empty() {
            return Ok(report);
        }

        let reach = sheet_boxes(sheets, gravity, dt);
        let world = World {
            params,
            colliders,
            broad_phase,
            narrow_phase,
            gravity,
            dt,
        };
        let candidates = self.near_colliders(&reach, bodies, &world);
        settle_mass_properties(sheets, &candidates, bodies, colliders);
        let fastest_near =
            self.track_colliders(candidates, &reach, bodies, &world, &mut report.warnings)?;
        self.track_holders(sheets, bodies, narrow_phase, gravity)?;
        report.bodies_near = self.tracks.tracks.len();
        let mut kinds = choose_kinds(sheets, &fastest_near, dt)?;
        let n = self.substeps(sheets, &mut kinds, &fastest_near, dt, &mut report.warnings)?;
        for s in sheets.sheets_mut() {
            s.prime_detached();
        }
        let ruptures_before: Vec<usize> = sheets
            .iter()
            .map(|(_, s)| s.sheet().ruptures().len())
            .collect();
        if !self.params.strict {
            for s in sheets.sheets_mut() {
                s.back_up();
            }
        }
        self.substep_scratch.sheet_pairs = if self.params.sheet_contact {
            meeting_pairs(sheets, &reach.boxes)
        } else {
            Vec::new()
        };
        let outcomes = self.run_sheets(sheets, &kinds, n, dt / n as f64, &mut report)?;
        let scene = sheet_events::EventScene {
            tracks: &self.tracks.tracks,
            bodies,
            colliders,
            dt,
        };
        report.events = sheet_events::sheet_events(sheets, outcomes, &ruptures_before, &scene);
        let advanced = self.params.pose_mode == PoseMode::Advanced;
        self.tracks
            .hand_back(bodies, dt, advanced, params.num_solver_iterations);
        self.warn_melting(sheets, &mut report.warnings);
        let explicit: Vec<bool> = kinds.iter().map(|k| k.0 == StepKind::Explicit).collect();
        let touching = std::mem::take(&mut self.substep_scratch.sheet_pairs);
        self.warn_meeting(
            sheets,
            &reach.boxes,
            &touching,
            &explicit,
            &mut report.warnings,
        );
        self.substep_scratch.sheet_pairs = touching;
        self.steps += 1;
        Ok(report)
    }

    /// After rapier's step: gives each body the velocity the sheets' substeps
    /// left it, plus what rapier's own contacts and joints changed.
    pub fn finish(&mut self, bodies: &mut RigidBodySet) {
        self.tracks.finish(bodies);
    }
}

/// The pairs of sheets (positions, lower first) whose boxes over the step
/// (`reach::sheet_boxes`), each grown by its contact radius, meet.
fn meeting_pairs(sheets: &SheetSet, boxes: &[reach::Aabb3]) -> Vec<[usize; 2]> {
    let radius: Vec<Option<f64>> = sheets
        .iter()
        .map(|(_, s)| s.sheet().contact_radius())
        .collect();
    let mut pairs = Vec::new();
    for b in 1..boxes.len().min(radius.len()) {
        for a in 0..b {
            let (Some(ra), Some(rb)) = (radius[a], radius[b]) else {
                continue;
            };
            let ((la, ha), (lb, hb)) = (boxes[a], boxes[b]);
            let g = DVec3::splat(ra + rb);
            if (la - g).cmple(hb).all() && (lb - g).cmple(ha).all() {
                pairs.push([a, b]);
            }
        }
    }
    pairs
}

/// A collider handle as a sortable key.
fn key(handle: ColliderHandle) -> (u32, u32) {
    handle.into_raw_parts()
}

/// Refuses a scene whose speed cap would clip a body faster than it:
/// rapier's `normalized_max_linear_velocity` (400 m/s by default) silently
/// slows a ballistic projectile. Returns an error naming the speed and cap.
///
/// # Errors
/// [`MailleError::Body`](crate::MailleError::Body) if `speed` reaches the cap.
pub fn check_speed_cap(params: &IntegrationParameters, speed: f64) -> Result<()> {
    let cap = real_in(params.max_linear_velocity());
    if speed >= cap {
        return Err(MailleError::Body(format!(
            "a body moves at {speed} m/s but rapier caps linear speeds at {cap} m/s; raise \
             IntegrationParameters::normalized_max_linear_velocity (e.g. to Real::MAX)"
        )));
    }
    Ok(())
}
