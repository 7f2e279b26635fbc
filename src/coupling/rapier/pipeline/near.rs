//! Phase 2 of a pipeline step: the coupled colliders near a sheet, and
//! the tracks of their bodies and of the bodies holding attached nodes.

use super::reach::SheetBoxes;
use super::{ChainMailPipeline, key};
use crate::coupling::rapier::convert::{real_in, vec_in, vec_out};
use crate::coupling::rapier::shape::{check_shape, immovable_body_at, shape_in_body};
use crate::coupling::rapier::sheet_set::SheetSet;
use crate::coupling::substeps::Track;
use crate::error::{MailleError, Result};
use crate::rapier::geometry::Aabb;
use crate::rapier::prelude::{
    BroadPhaseBvh, Collider, ColliderHandle, ColliderSet, IntegrationParameters, NarrowPhase,
    QueryFilter, RigidBody, RigidBodyHandle, RigidBodySet,
};
use crate::warning::Warning;
use glam::DVec3;

/// What phase 2 reads of the rapier world.
pub(super) struct World<'a> {
    pub(super) params: &'a IntegrationParameters,
    pub(super) colliders: &'a ColliderSet,
    pub(super) broad_phase: &'a BroadPhaseBvh,
    pub(super) narrow_phase: &'a NarrowPhase,
    /// The scene's gravity, m/s².
    pub(super) gravity: DVec3,
    /// The rapier step, s.
    pub(super) dt: f64,
}

impl ChainMailPipeline {
    /// The coupled colliders near a sheet, in handle order: through
    /// rapier's broad phase once its tree is built (after a first rapier
    /// step), else all.
    pub(super) fn near_colliders(
        &self,
        reach: &SheetBoxes,
        bodies: &RigidBodySet,
        world: &World,
    ) -> Vec<ColliderHandle> {
        let dt = world.dt;
        let coupled = self.coupled_in(world.colliders);
        if self.steps == 0 || coupled.len() <= 8 {
            return coupled;
        }
        let (all_lo, all_hi) = reach.all;
        let margin = DVec3::splat(2.0 * self.fastest * dt);
        let query = world.broad_phase.as_query_pipeline(
            world.narrow_phase.query_dispatcher(),
            bodies,
            world.colliders,
            QueryFilter::default(),
        );
        let aabb = Aabb::new(vec_out(all_lo - margin), vec_out(all_hi + margin));
        let mut found: Vec<ColliderHandle> = query
            .intersect_aabb_conservative(aabb)
            .map(|(h, _)| h)
            .filter(|h| coupled.binary_search_by_key(&key(*h), |c| key(*c)).is_ok())
            .collect();
        // In handle order, whatever order the tree gives: deterministic.
        found.sort_by_key(|h| key(*h));
        found
    }

    /// The coupled colliders in handle order: those named with `couple`
    /// and, with [`super::PipelineParameters::couple_all`], every collider
    /// of `colliders` its groups let through whose shape can touch a sheet.
    fn coupled_in(&self, colliders: &ColliderSet) -> Vec<ColliderHandle> {
        let Some(groups) = self.params.couple_all else {
            return self.coupled.clone();
        };
        let mut all: Vec<ColliderHandle> = colliders
            .iter()
            .filter(|(_, c)| c.collision_groups().test(groups) && check_shape(c.shape()).is_ok())
            .map(|(h, _)| h)
            .chain(self.coupled.iter().copied())
            .collect();
        all.sort_by_key(|h| key(*h));
        all.dedup();
        all
    }

    /// The tracks of the bodies of `candidates` that come near a sheet,
    /// each with the shapes of its colliders there and the sheets it is
    /// near. Returns the fastest body near each sheet, m/s (the switching
    /// rule's input).
    ///
    /// # Errors
    /// [`MailleError::Body`] for a dynamic body at or past rapier's speed
    /// cap.
    pub(super) fn track_colliders(
        &mut self,
        candidates: Vec<ColliderHandle>,
        reach: &SheetBoxes,
        bodies: &RigidBodySet,
        world: &World,
        warnings: &mut Vec<Warning>,
    ) -> Result<Vec<f64>> {
        let (gravity, dt) = (world.gravity, world.dt);
        self.tracks.tracks.clear();
        self.fastest = 0.0;
        let mut fastest_near = vec![0.0_f64; reach.boxes.len()];
        let cap = real_in(world.params.max_linear_velocity());
        for handle in candidates {
            let Some(collider) = world.colliders.get(handle) else {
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
            if let Some((_, rb)) = parent {
                self.check_cap(handle, rb, linvel, cap, warnings)?;
            }
            let reach_of = DVec3::splat(speed * dt + 0.5 * gravity.length() * dt * dt);
            let meets = |(slo, shi): &(DVec3, DVec3)| {
                (lo - reach_of).cmple(*shi).all() && (hi + reach_of).cmpge(*slo).all()
            };
            let near: Vec<usize> = reach
                .boxes
                .iter()
                .enumerate()
                .filter(|(_, b)| meets(b))
                .map(|(k, _)| k)
                .collect();
            if near.is_empty() {
                continue;
            }
            for &k in &near {
                if meets(&reach.slow[k]) {
                    fastest_near[k] = fastest_near[k].max(speed);
                }
            }
            self.add_collider(collider, parent, gravity, near);
        }
        Ok(fastest_near)
    }

    /// Rapier clips a body's speed to its cap in its step: a coupled
    /// dynamic body at or past it would leave at the wrong speed, refused;
    /// within 5 % of it, a warning once.
    fn check_cap(
        &mut self,
        handle: ColliderHandle,
        rb: &RigidBody,
        linvel: DVec3,
        cap: f64,
        warnings: &mut Vec<Warning>,
    ) -> Result<()> {
        if rb.is_dynamic() && linvel.length() >= cap {
            return Err(MailleError::Body(format!(
                "coupled collider {handle:?} moves at {:.1} m/s, at or past rapier's linear speed cap of \
                 {cap} m/s, which would clip it; lift the cap first with \
                 ChainMailPipeline::lift_speed_cap(&mut world.integration_parameters)",
                linvel.length()
            )));
        }
        if rb.is_dynamic() && linvel.length() > 0.95 * cap && !self.warned_cap {
            self.warned_cap = true;
            let (index, generation) = handle.into_raw_parts();
            warnings.push(Warning::SpeedCap {
                collider: (index, generation),
                speed: linvel.length(),
                cap,
            });
        }
        Ok(())
    }

    /// Adds `collider`'s shape to its body's track (made on first sight),
    /// or to a track of its own when it has no body, near the sheets `near`.
    fn add_collider(
        &mut self,
        collider: &Collider,
        parent: Option<(RigidBodyHandle, &RigidBody)>,
        gravity: DVec3,
        near: Vec<usize>,
    ) {
        let tracks = &mut self.tracks;
        let track = match parent {
            Some((h, rb)) => {
                let at = tracks.of_body(h, rb, gravity);
                &mut tracks.tracks[at]
            }
            None => {
                let body = immovable_body_at(collider);
                tracks
                    .tracks
                    .push(Track::new(None, false, body, DVec3::ZERO));
                tracks.tracks.last_mut().expect("just pushed")
            }
        };
        let shape = shape_in_body(collider, &track.body);
        track.body.shapes.push(shape);
        for k in near {
            if !track.sheets.contains(&k) {
                track.sheets.push(k);
            }
        }
    }

    /// Tracks the bodies holding attached nodes too, each marked as a
    /// holder, and as supported when it touches another rapier body.
    ///
    /// A holder resting on or pressed against other rapier bodies (in
    /// contact at rapier's last step) is *supported*: the substeps do not
    /// see its contacts, so moved by gravity and the sheet's pull alone it
    /// would sink into its support every rapier step and be put back by
    /// rapier's contact solve, a sawtooth at rapier's rate that drives the
    /// sheet (a 200 g frame resting on a box: the explicit sheet's energy
    /// grew tenfold a rapier step after 0.2 s). A supported holder keeps
    /// rapier's velocity through the substeps; the sheet's impulses on it
    /// are summed and handed to rapier, which solves them with its
    /// contacts and applies its gravity.
    ///
    /// # Errors
    /// [`MailleError::Body`] for an attachment whose body is gone.
    pub(super) fn track_holders(
        &mut self,
        sheets: &SheetSet,
        bodies: &RigidBodySet,
        narrow_phase: &NarrowPhase,
        gravity: DVec3,
    ) -> Result<()> {
        for (_, s) in sheets.iter() {
            for a in &s.attachments {
                let Some(rb) = bodies.get(a.body) else {
                    return Err(MailleError::Body(format!(
                        "an attachment's rigid body {:?} is no longer in the body set",
                        a.body
                    )));
                };
                let at = self.tracks.of_body(a.body, rb, gravity);
                let track = &mut self.tracks.tracks[at];
                track.holds = true;
                let touching = rb.colliders().iter().any(|&c| {
                    narrow_phase
                        .contact_pairs_with(c)
                        .any(|pair| pair.has_any_active_contact())
                });
                if touching && track.dynamic {
                    track.supported = true;
                }
            }
        }
        Ok(())
    }
}

/// Bodies inserted since rapier's last step have no mass properties yet
/// (rapier computes them at its next step): computes them now for the
/// holders and the candidates' bodies.
pub(super) fn settle_mass_properties(
    sheets: &SheetSet,
    candidates: &[ColliderHandle],
    bodies: &mut RigidBodySet,
    colliders: &ColliderSet,
) {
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
}
