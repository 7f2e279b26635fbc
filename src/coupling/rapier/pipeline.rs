//! Stepping chain-mail sheets against a rapier world.

use super::convert::{real_in, vec_in, vec_out};
use super::{SheetSet, check_shape};
use crate::coupling::step_mode::{FAST_BODY_SPEED, StepKind, StepMode, StepReason};
use crate::coupling::substeps::{
    SubstepScratch, SubstepSheet, Track, TrackAttachment, run_substeps,
};
use crate::error::{MailleError, Result};
use crate::rapier::geometry::Aabb;
use crate::rapier::prelude::{
    BroadPhaseBvh, ColliderHandle, ColliderSet, IntegrationParameters, NarrowPhase, PhysicsWorld,
    QueryFilter, RigidBodyHandle, RigidBodySet,
};
use glam::DVec3;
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
    /// [`StepMode::Explicit`] sheet (default: `Some(20_000_000)`, about
    /// half a second of one core at the measured ~25 ns a link update);
    /// beyond, that sheet's rapier step is taken by large implicit steps
    /// (feature `large-step`) and [`Warning::SubstepBudget`] says so once.
    /// `None`: no budget (explicit whatever it costs). Not applied while a
    /// body faster than [`FAST_BODY_SPEED`] (50 m/s)
    /// is near the sheet (an impact, which a large step would get wrong),
    /// nor to [`StepMode::Auto`]'s explicit steps through an event.
    ///
    /// [`Warning::SubstepBudget`]: crate::Warning::SubstepBudget
    pub substep_budget: Option<u64>,
}

impl Default for PipelineParameters {
    fn default() -> Self {
        Self {
            pose_mode: PoseMode::Advanced,
            max_substeps: 1_000_000,
            substep_budget: Some(20_000_000),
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
}

/// How one sheet was stepped in one [`ChainMailPipeline::step`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SheetStepReport {
    /// Explicit substeps or large steps.
    pub kind: StepKind,
    /// Why ([`StepReason::Forced`] unless the mode is [`StepMode::Auto`] or
    /// the substep budget was exceeded).
    pub reason: StepReason,
    /// The sheet's integrator steps (substeps, or large steps and their cuts).
    pub steps: u32,
    /// The integrator's iterations summed over the steps (Newton's for
    /// large steps, zero for central differences).
    pub iterations: u32,
}

/// What [`ChainMailPipeline::finish`] restores after rapier's step.
struct Pending {
    handle: RigidBodyHandle,
    linvel_handed: DVec3,
    angvel_handed: DVec3,
    linvel: DVec3,
    angvel: DVec3,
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
#[doc = concat!("```\n", include_str!("../../../examples/quickstart.rs"), "```")]
#[derive(Default)]
pub struct ChainMailPipeline {
    /// The settings.
    pub params: PipelineParameters,
    coupled: Vec<ColliderHandle>,
    tracks: Vec<Track<RigidBodyHandle>>,
    pending: Vec<Pending>,
    substep_scratch: SubstepScratch,
    warned_cap: bool,
    /// The sheets whose melting warning was given.
    warned_melting: Vec<bool>,
    /// The sheets whose substep-budget warning was given.
    warned_budget: Vec<bool>,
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
        let report = self.step(
            vec_in(world.gravity),
            &world.integration_parameters,
            sheets,
            &mut world.bodies,
            &world.colliders,
            &world.broad_phase,
            &world.narrow_phase,
        )?;
        world.step();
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
        if !self.pending.is_empty() {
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

        // 1. Where the sheets are, and how far their nodes can go.
        let mut boxes = Vec::new();
        // For the switching rule: the box of the nodes slower than its fast
        // speed (a fragment carried off with a projectile is not the sheet
        // the projectile is near).
        let mut slow_boxes = Vec::new();
        for s in sheets.sheets_mut() {
            let g = s.gravity.unwrap_or(gravity);
            s.sheet_mut().set_gravity(g);
            let fast = match &s.mode {
                StepMode::Auto(rule) => rule.fast_body_speed,
                _ => f64::INFINITY,
            };
            let nodes = s.sheet().network().nodes();
            let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
            let (mut slo, mut shi) = (lo, hi);
            let (mut speed, mut slow): (f64, f64) = (0.0, 0.0);
            for (x, v) in nodes.positions().iter().zip(nodes.velocities().iter()) {
                lo = lo.min(x);
                hi = hi.max(x);
                let vi = v.length();
                speed = speed.max(vi);
                if vi <= fast {
                    slo = slo.min(x);
                    shi = shi.max(x);
                    slow = slow.max(vi);
                }
            }
            let reach = DVec3::splat(speed * dt + 0.5 * g.length() * dt * dt);
            boxes.push((lo - reach, hi + reach));
            let reach = DVec3::splat(slow * dt + 0.5 * g.length() * dt * dt);
            slow_boxes.push((slo - reach, shi + reach));
        }
        let (mut all_lo, mut all_hi) =
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for (lo, hi) in &boxes {
            all_lo = all_lo.min(*lo);
            all_hi = all_hi.max(*hi);
        }

        // 2. The coupled colliders near a sheet: through rapier's broad phase
        //    once its tree is built (after a first rapier step), else all.
        let candidates: Vec<ColliderHandle> = if self.steps == 0 || self.coupled.len() <= 8 {
            self.coupled.clone()
        } else {
            let margin = DVec3::splat(2.0 * self.fastest * dt);
            let query = broad_phase.as_query_pipeline(
                narrow_phase.query_dispatcher(),
                bodies,
                colliders,
                QueryFilter::default(),
            );
            let aabb = Aabb::new(vec_out(all_lo - margin), vec_out(all_hi + margin));
            let mut found: Vec<ColliderHandle> = query
                .intersect_aabb_conservative(aabb)
                .map(|(h, _)| h)
                .filter(|h| {
                    self.coupled
                        .binary_search_by_key(&key(*h), |c| key(*c))
                        .is_ok()
                })
                .collect();
            // In handle order, whatever order the tree gives: deterministic.
            found.sort_by_key(|h| key(*h));
            found
        };
        // Bodies inserted since rapier's last step have no mass properties yet
        // (rapier computes them at its next step): compute them now.
        let holders: Vec<RigidBodyHandle> = sheets
            .iter()
            .flat_map(|(_, s)| s.attachments.iter().map(|a| a.body))
            .chain(
                candidates
                    .iter()
                    .filter_map(|&c| colliders.get(c).and_then(|co| co.parent())),
            )
            .collect();
        for h in holders {
            if let Some(rb) = bodies.get_mut(h)
                && rb.is_dynamic()
                && vec_in(rb.mass_properties().effective_inv_mass) == DVec3::ZERO
            {
                rb.recompute_mass_properties_from_colliders(colliders);
            }
        }
        self.tracks.clear();
        self.fastest = 0.0;
        // The fastest body near each sheet, m/s (the switching rule's input).
        let mut fastest_near = vec![0.0_f64; boxes.len()];
        let cap = real_in(params.max_linear_velocity());
        for handle in candidates {
            let Some(collider) = colliders.get(handle) else {
                continue;
            };
            let parent = collider
                .parent()
                .and_then(|h| bodies.get(h).map(|rb| (h, rb)));
            let (linvel, angvel) = parent.map_or((DVec3::ZERO, DVec3::ZERO), |(_, rb)| {
                (vec_in(rb.linvel()), vec_in(rb.angvel()))
            });
            let aabb = collider.compute_aabb();
            let (lo, hi) = (vec_in(aabb.mins), vec_in(aabb.maxs));
            let radius = 0.5 * (hi - lo).length();
            let speed = linvel.length() + angvel.length() * radius;
            self.fastest = self.fastest.max(speed);
            // Rapier clips a body's speed to its cap in its step: a coupled
            // body at or past it would leave at the wrong speed. Refused.
            if let Some((_, rb)) = parent
                && rb.is_dynamic()
                && linvel.length() >= cap
            {
                return Err(MailleError::Body(format!(
                    "coupled collider {handle:?} moves at {:.1} m/s, at or past rapier's linear speed cap of \
                     {cap} m/s, which would clip it; lift the cap first with \
                     ChainMailPipeline::lift_speed_cap(&mut world.integration_parameters)",
                    linvel.length()
                )));
            }
            if let Some((_, rb)) = parent
                && rb.is_dynamic()
                && linvel.length() > 0.95 * cap
                && !self.warned_cap
            {
                self.warned_cap = true;
                let (index, generation) = handle.into_raw_parts();
                report.warnings.push(crate::Warning::SpeedCap {
                    collider: (index, generation),
                    speed: linvel.length(),
                    cap,
                });
            }
            let reach = DVec3::splat(speed * dt + 0.5 * gravity.length() * dt * dt);
            let near: Vec<usize> = boxes
                .iter()
                .enumerate()
                .filter(|(_, (slo, shi))| {
                    (lo - reach).cmple(*shi).all() && (hi + reach).cmpge(*slo).all()
                })
                .map(|(k, _)| k)
                .collect();
            if near.is_empty() {
                continue;
            }
            for &k in &near {
                let (slo, shi) = slow_boxes[k];
                if (lo - reach).cmple(shi).all() && (hi + reach).cmpge(slo).all() {
                    fastest_near[k] = fastest_near[k].max(speed);
                }
            }
            let track = match parent {
                Some((h, rb)) => {
                    let at = match self.tracks.iter().position(|t| t.handle == Some(h)) {
                        Some(at) => at,
                        None => {
                            self.tracks.push(track_of(h, rb, gravity));
                            self.tracks.len() - 1
                        }
                    };
                    &mut self.tracks[at]
                }
                None => {
                    let body = super::shape::immovable_body_at(collider);
                    self.tracks.push(Track::new(None, false, body, DVec3::ZERO));
                    self.tracks.last_mut().expect("just pushed")
                }
            };
            let shape = super::shape::shape_in_body(collider, &track.body);
            track.body.shapes.push(shape);
            for k in near {
                if !track.sheets.contains(&k) {
                    track.sheets.push(k);
                }
            }
        }
        // Bodies holding attached nodes are tracked too.
        for s in sheets.sheets_mut() {
            for a in &s.attachments {
                let Some(rb) = bodies.get(a.body) else {
                    return Err(MailleError::Body(format!(
                        "an attachment's rigid body {:?} is no longer in the body set",
                        a.body
                    )));
                };
                let at = match track_index(&self.tracks, a.body) {
                    Some(at) => at,
                    None => {
                        self.tracks.push(track_of(a.body, rb, gravity));
                        self.tracks.len() - 1
                    }
                };
                self.tracks[at].holds = true;
                // A holder resting on or pressed against other rapier bodies
                // (in contact at rapier's last step) is *supported*: the
                // substeps do not see its contacts, so moved by gravity and
                // the sheet's pull alone it would sink into its support
                // every rapier step and be put back by rapier's contact
                // solve, a sawtooth at rapier's rate that drives the sheet
                // (a 200 g frame resting on a box: the explicit sheet's
                // energy grew tenfold a rapier step after 0.2 s). A
                // supported holder keeps rapier's velocity through the
                // substeps; the sheet's impulses on it are summed and
                // handed to rapier, which solves them with its contacts
                // and applies its gravity.
                let touching = rb.colliders().iter().any(|&c| {
                    narrow_phase
                        .contact_pairs_with(c)
                        .any(|pair| pair.has_any_active_contact())
                });
                if touching && self.tracks[at].dynamic {
                    self.tracks[at].supported = true;
                }
            }
        }
        report.bodies_near = self.tracks.len();

        // 3. How each sheet steps: its mode, the switching rule, the budget.
        let mut kinds: Vec<(StepKind, StepReason)> = Vec::with_capacity(boxes.len());
        for (k, s) in sheets.sheets_mut().enumerate() {
            match &s.mode {
                StepMode::Explicit => {}
                StepMode::LargeStep(settings) => settings.validate()?,
                StepMode::Auto(rule) => rule.validate()?,
            }
            let choice = match &s.mode {
                StepMode::Explicit => (StepKind::Explicit, StepReason::Forced),
                StepMode::LargeStep(_) => (StepKind::LargeStep, StepReason::Forced),
                StepMode::Auto(_) => s.choose_step(fastest_near[k], dt),
            };
            if choice.0 == StepKind::LargeStep && !cfg!(feature = "large-step") {
                return Err(MailleError::InvalidParameter {
                    name: "mode".into(),
                    value: format!("{:?} of sheet {k}", s.mode),
                    allowed: "StepMode::Explicit: this build of maille has no large-step feature",
                });
            }
            kinds.push(choice);
        }
        // The substep: the stable step of the explicit sheets, and no body
        // near one crossing a node unseen. An explicit-mode sheet that would
        // spend more than the budget takes large steps instead.
        let (n, preferred) = loop {
            let mut preferred = f64::INFINITY;
            let mut any = false;
            for (s, (kind, _)) in sheets.sheets_mut().zip(&kinds) {
                if *kind == StepKind::Explicit {
                    any = true;
                    let (sheet, integrator) = s.parts();
                    preferred = preferred.min(integrator.preferred_step(sheet));
                }
            }
            for t in &self.tracks {
                if t.sheets.iter().any(|&k| kinds[k].0 == StepKind::Explicit) {
                    preferred = preferred.min(t.body.crossing_step());
                }
            }
            if !any {
                break (1.0, dt);
            }
            let wanted = (dt / preferred).ceil().max(1.0);
            let mut over = false;
            if let Some(budget) = self.params.substep_budget
                && wanted.is_finite()
            {
                for (k, s) in sheets.sheets_mut().enumerate() {
                    let needed = wanted * s.sheet().network().links().len() as f64;
                    // Never for an impact: a large step would be wrong
                    // there, so a sheet with a fast body near stays explicit
                    // whatever it costs.
                    let impact = fastest_near[k] > FAST_BODY_SPEED;
                    if kinds[k] == (StepKind::Explicit, StepReason::Forced)
                        && matches!(s.mode, StepMode::Explicit)
                        && !impact
                        && needed > budget as f64
                        && cfg!(feature = "large-step")
                    {
                        let needed = needed as u64;
                        kinds[k] = (StepKind::LargeStep, StepReason::Budget { needed });
                        if self.warned_budget.len() <= k {
                            self.warned_budget.resize(k + 1, false);
                        }
                        if !self.warned_budget[k] {
                            self.warned_budget[k] = true;
                            report.warnings.push(crate::Warning::SubstepBudget {
                                sheet: k,
                                needed,
                                budget,
                                substeps: wanted as u64,
                            });
                        }
                        over = true;
                    }
                }
            }
            if !over {
                break (wanted, preferred);
            }
        };
        if n.is_nan() || n > self.params.max_substeps as f64 {
            return Err(MailleError::Unstable {
                time: 0.0,
                step: self.steps,
                dt: preferred,
                quantity: format!(
                    "one rapier step of {dt:.3e} s needs {n} sheet substeps of at most {preferred:.3e} s, \
                     more than max_substeps = {}",
                    self.params.max_substeps
                ),
            });
        }
        let n = n as u32;
        let h = dt / n as f64;
        report.substeps = n;
        report.substep = h;
        let advanced = self.params.pose_mode == PoseMode::Advanced;
        // The sheets, their attachments resolved to tracks.
        let attachments: Vec<Vec<TrackAttachment>> = sheets
            .sheets_mut()
            .map(|s| {
                s.attachments
                    .iter()
                    .map(|a| TrackAttachment {
                        track: track_index(&self.tracks, a.body).expect("tracked above"),
                        nodes: a.nodes.clone(),
                        local: a.local.clone(),
                    })
                    .collect()
            })
            .collect();
        let mut views: Vec<SubstepSheet<'_>> = sheets
            .sheets_mut()
            .zip(&attachments)
            .zip(&kinds)
            .map(|((s, a), &(kind, _))| {
                let friction = s.friction;
                let (sheet, integrator) = s.parts_for(kind);
                SubstepSheet {
                    sheet,
                    integrator,
                    friction,
                    attachments: a,
                    once: kind == StepKind::LargeStep,
                    steps: 0,
                    iterations: 0,
                    ruptures: 0,
                }
            })
            .collect();
        let outcome = run_substeps(
            &mut self.tracks,
            &mut views,
            n,
            h,
            advanced,
            true,
            &mut self.substep_scratch,
        )?;
        report.sheets = views
            .iter()
            .zip(&kinds)
            .map(|(v, &(kind, reason))| SheetStepReport {
                kind,
                reason,
                steps: v.steps,
                iterations: v.iterations,
            })
            .collect();
        let ruptures: Vec<u32> = views.iter().map(|v| v.ruptures).collect();
        drop(views);
        for (s, r) in sheets.sheets_mut().zip(ruptures) {
            s.switch.last_ruptures = r;
        }
        report.ruptures = outcome.ruptures;
        report.nodes_in_contact = outcome.nodes_in_contact;

        // 4. Hand rapier the result.
        for t in &self.tracks {
            let Some(handle) = t.handle else { continue };
            let Some(rb) = bodies.get_mut(handle) else {
                continue;
            };
            if !t.dynamic {
                continue;
            }
            if t.supported {
                rb.apply_impulse(vec_out(t.impulse), true);
                rb.apply_torque_impulse(vec_out(t.angular_impulse), true);
            } else if advanced {
                // The velocity that lands rapier's body where the substeps left
                // it: rapier adds gravity before it moves the body.
                let linvel = (t.body.center_of_mass - t.start_com) / dt - t.gravity * dt;
                let turn = t.body.rotation * t.start_rotation.inverse();
                let angvel = turn.to_scaled_axis() / dt;
                rb.set_linvel(vec_out(linvel), true);
                rb.set_angvel(vec_out(angvel), true);
                self.pending.push(Pending {
                    handle,
                    linvel_handed: linvel + t.gravity * dt,
                    angvel_handed: angvel,
                    linvel: t.body.linvel,
                    angvel: t.body.angvel,
                });
            } else if t.impulse != DVec3::ZERO || t.angular_impulse != DVec3::ZERO {
                rb.apply_impulse(vec_out(t.impulse), true);
                rb.apply_torque_impulse(vec_out(t.angular_impulse), true);
            }
        }
        // A node past the melting point: said once per sheet.
        for (k, s) in sheets.sheets_mut().enumerate() {
            if self.warned_melting.len() <= k {
                self.warned_melting.resize(k + 1, false);
            }
            if !self.warned_melting[k]
                && let Some(w) = s.sheet().melting_warning(k)
            {
                self.warned_melting[k] = true;
                report.warnings.push(w);
            }
        }
        self.steps += 1;
        Ok(report)
    }

    /// After rapier's step: gives each body the velocity the sheets' substeps
    /// left it, plus what rapier's own contacts and joints changed.
    pub fn finish(&mut self, bodies: &mut RigidBodySet) {
        for p in self.pending.drain(..) {
            if let Some(rb) = bodies.get_mut(p.handle) {
                let extra = vec_in(rb.linvel()) - p.linvel_handed;
                let extra_spin = vec_in(rb.angvel()) - p.angvel_handed;
                rb.set_linvel(vec_out(p.linvel + extra), true);
                rb.set_angvel(vec_out(p.angvel + extra_spin), true);
            }
        }
    }
}

/// A collider handle as a sortable key.
fn key(handle: ColliderHandle) -> (u32, u32) {
    handle.into_raw_parts()
}

/// Which of `tracks` follows `body`.
fn track_index(tracks: &[Track<RigidBodyHandle>], body: RigidBodyHandle) -> Option<usize> {
    tracks.iter().position(|t| t.handle == Some(body))
}

/// The track of rigid body `handle`, with no shape yet.
fn track_of(
    handle: RigidBodyHandle,
    rb: &crate::rapier::prelude::RigidBody,
    gravity: DVec3,
) -> Track<RigidBodyHandle> {
    let body = super::shape::contact_body_of(rb);
    let dynamic = rb.is_dynamic();
    let gravity = if dynamic {
        gravity * real_in(rb.gravity_scale())
    } else {
        DVec3::ZERO
    };
    Track::new(Some(handle), dynamic, body, gravity)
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
