//! The one coupling to rapier both runners use: the rigid bodies a step
//! couples to the sheets, as the substep loop's tracks, and what rapier is
//! handed back and given after its step.
//!
//! ```text
//! gather:    ChainMailPipeline: the bodies of the coupled colliders near a sheet, and the holders
//!            Simulation: one track per coupled collider (follow_colliders)
//! substeps:  run_substeps over the tracks (coupling/substeps.rs)
//! hand_back: supported holder → its summed impulses; advanced poses → the velocity that
//!            lands rapier's body where the substeps left it; frozen → the impulses
//! (rapier's step)
//! finish:    each handed body's substep velocity, plus what rapier's contacts and joints added
//! ```

use super::convert::{vec_in, vec_out};
use super::shape::{contact_body_of, immovable_body_at, place_shape, refresh_body, shape_in_body};
use crate::coupling::substeps::Track;
use crate::error::{MailleError, Result};
use crate::rapier::prelude::{
    ColliderHandle, ColliderSet, RigidBody, RigidBodyHandle, RigidBodySet,
};
use glam::DVec3;

/// The tracks of one rapier step, and what was handed to rapier.
#[derive(Clone, Debug, Default)]
pub(crate) struct TrackSet {
    /// The tracks, one per rigid body (the plugin) or per coupled
    /// collider (a `Simulation`).
    pub(crate) tracks: Vec<Track<RigidBodyHandle>>,
    handed: Vec<Handed>,
}

/// A body handed a landing velocity, to be given its own after rapier's
/// step.
#[derive(Clone, Copy, Debug)]
struct Handed {
    handle: RigidBodyHandle,
    /// What rapier was handed (it adds its gravity kick), m/s and rad/s.
    linvel: DVec3,
    angvel: DVec3,
    /// Rapier's gravity kick over the step, m/s.
    kick: DVec3,
    /// The velocities the substeps left, m/s and rad/s.
    own_linvel: DVec3,
    own_angvel: DVec3,
}

impl TrackSet {
    /// The track of rigid body `handle`, if tracked.
    pub(crate) fn position(&self, handle: RigidBodyHandle) -> Option<usize> {
        self.tracks.iter().position(|t| t.handle == Some(handle))
    }

    /// The track of rigid body `handle` (made, with no shape, on first
    /// sight; a dynamic body's gravity `gravity` times its scale).
    pub(crate) fn of_body(
        &mut self,
        handle: RigidBodyHandle,
        rb: &RigidBody,
        gravity: DVec3,
    ) -> usize {
        match self.position(handle) {
            Some(at) => at,
            None => {
                let body = contact_body_of(rb);
                let dynamic = rb.is_dynamic();
                let gravity = if dynamic {
                    gravity * super::convert::real_in(rb.gravity_scale())
                } else {
                    DVec3::ZERO
                };
                self.tracks
                    .push(Track::new(Some(handle), dynamic, body, gravity));
                self.tracks.len() - 1
            }
        }
    }

    /// One track per collider of `coupled`, in its order, each near the
    /// one sheet (a `Simulation`'s): built on the first call, refreshed in
    /// place after (the same colliders every step: no allocation a step).
    ///
    /// # Errors
    /// [`MailleError::Body`] for a collider no longer in the set.
    pub(crate) fn follow_colliders(
        &mut self,
        coupled: &[ColliderHandle],
        bodies: &RigidBodySet,
        colliders: &ColliderSet,
    ) -> Result<()> {
        let built = self.tracks.len() == coupled.len();
        if !built {
            self.tracks.clear();
        }
        for (k, &handle) in coupled.iter().enumerate() {
            let collider = colliders.get(handle).ok_or_else(|| {
                MailleError::Body(format!("collider {handle:?} is not in the collider set"))
            })?;
            let parent = collider.parent().and_then(|h| bodies.get(h));
            if built {
                let t = &mut self.tracks[k];
                match parent {
                    Some(rb) => refresh_body(&mut t.body, rb),
                    None => {
                        let shapes = std::mem::take(&mut t.body.shapes);
                        t.body = immovable_body_at(collider);
                        t.body.shapes = shapes;
                    }
                }
                let mut shape = t.body.shapes.pop().expect("one shape a track");
                place_shape(&mut shape, collider, &t.body);
                t.body.shapes.push(shape);
                t.start_com = t.body.center_of_mass;
                t.start_rotation = t.body.rotation;
                t.impulse = DVec3::ZERO;
                t.angular_impulse = DVec3::ZERO;
                continue;
            }
            let mut body = match parent {
                Some(rb) => contact_body_of(rb),
                None => immovable_body_at(collider),
            };
            let shape = shape_in_body(collider, &body);
            body.shapes.push(shape);
            let mut track = Track::new(
                collider.parent(),
                parent.is_some_and(|rb| rb.is_dynamic()),
                body,
                DVec3::ZERO,
            );
            track.sheets.push(0);
            self.tracks.push(track);
        }
        Ok(())
    }

    /// Whether a hand-back waits for [`Self::finish`].
    pub(crate) fn handed(&self) -> bool {
        !self.handed.is_empty()
    }

    /// Gives each tracked dynamic body what the substeps did to it over
    /// the rapier step `dt` (s): a supported holder its summed impulses
    /// (rapier solves them with its contacts); with `advanced` poses the
    /// velocity that lands rapier's body where the substeps left it, the
    /// substeps' own velocity kept for [`Self::finish`]; with frozen poses
    /// the impulses.
    ///
    /// rapier steps a body in `n` substeps of `h = dt/n` (`n` its
    /// `num_solver_iterations` plus the body's additional ones), each
    /// adding gravity's `g·h` before it moves the body, so a body handed
    /// `v` lands at `x + v·dt + g·dt²·(n + 1)/(2n)`; the handed velocity is
    /// `Δx/dt − g·dt·(n + 1)/(2n)`. (Taking rapier for one symplectic step,
    /// `g·dt²`, left a body resting on a large-step sheet 0.375·g·dt² —
    /// 1.0 mm at 1/60 s — above where the sheet held it every frame.)
    pub(crate) fn hand_back(
        &mut self,
        bodies: &mut RigidBodySet,
        dt: f64,
        advanced: bool,
        solver_iterations: usize,
    ) {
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
                let n = (solver_iterations + rb.additional_solver_iterations()).max(1) as f64;
                let linvel = (t.body.center_of_mass - t.start_com) / dt
                    - t.gravity * dt * (n + 1.0) / (2.0 * n);
                let turn = t.body.rotation * t.start_rotation.inverse();
                let angvel = turn.to_scaled_axis() / dt;
                rb.set_linvel(vec_out(linvel), true);
                rb.set_angvel(vec_out(angvel), true);
                self.handed.push(Handed {
                    handle,
                    linvel,
                    angvel,
                    kick: t.gravity * dt,
                    own_linvel: t.body.linvel,
                    own_angvel: t.body.angvel,
                });
            } else if t.impulse != DVec3::ZERO || t.angular_impulse != DVec3::ZERO {
                rb.apply_impulse(vec_out(t.impulse), true);
                rb.apply_torque_impulse(vec_out(t.angular_impulse), true);
            }
        }
    }

    /// Sets the handed bodies' velocities to the substeps' own (`own`) or
    /// back to those handed to rapier: a `Simulation` measures the bodies'
    /// energy with their own before rapier's step.
    pub(crate) fn show_own_velocities(&self, bodies: &mut RigidBodySet, own: bool) {
        for p in &self.handed {
            if let Some(rb) = bodies.get_mut(p.handle) {
                let (v, w) = if own {
                    (p.own_linvel, p.own_angvel)
                } else {
                    (p.linvel, p.angvel)
                };
                rb.set_linvel(vec_out(v), true);
                rb.set_angvel(vec_out(w), true);
            }
        }
    }

    /// After rapier's step: gives each handed body the velocity the
    /// substeps left it, plus what rapier's own contacts and joints
    /// changed beyond its gravity kick.
    pub(crate) fn finish(&mut self, bodies: &mut RigidBodySet) {
        for p in self.handed.drain(..) {
            if let Some(rb) = bodies.get_mut(p.handle) {
                let extra = vec_in(rb.linvel()) - p.linvel - p.kick;
                let extra_spin = vec_in(rb.angvel()) - p.angvel;
                rb.set_linvel(vec_out(p.own_linvel + extra), true);
                rb.set_angvel(vec_out(p.own_angvel + extra_spin), true);
            }
        }
    }
}
