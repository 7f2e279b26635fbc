//! The per-step coupling of the paper cases: rapier and the sheet on one
//! clock.

use super::convert::real_in;
use super::shape::{contact_body_of, immovable_body_at, shape_in_body};
use crate::contact::ContactBody;
use crate::coupling::CouplingManager;
use crate::error::{MailleError, Result};
use crate::rapier::prelude::{ColliderHandle, ColliderSet, IntegrationParameters, RigidBodySet};
use glam::DVec3;

/// The coupling of one step between a sheet and the rapier colliders in
/// `coupled` (borrowed for the step, as salva does). Each collider is its
/// own contact body, with its rigid body's velocities and mass.
pub struct RapierCoupling<'a> {
    /// rapier's bodies; the dynamic ones receive the sheet's impulses.
    pub bodies: &'a mut RigidBodySet,
    /// rapier's colliders.
    pub colliders: &'a ColliderSet,
    /// The colliders the sheet may touch.
    pub coupled: &'a [ColliderHandle],
}

impl CouplingManager for RapierCoupling<'_> {
    fn gather(&mut self, out: &mut Vec<ContactBody>) -> Result<()> {
        out.clear();
        for &handle in self.coupled {
            let collider = self.colliders.get(handle).ok_or_else(|| {
                MailleError::Body(format!("collider {handle:?} is not in the collider set"))
            })?;
            let mut body = match collider.parent().and_then(|h| self.bodies.get(h)) {
                Some(rb) => contact_body_of(rb),
                None => immovable_body_at(collider),
            };
            let shape = shape_in_body(collider, &body);
            body.shapes.push(shape);
            out.push(body);
        }
        Ok(())
    }

    fn scatter(&mut self, bodies: &[ContactBody]) {
        for (&handle, body) in self.coupled.iter().zip(bodies) {
            let parent = self.colliders.get(handle).and_then(|c| c.parent());
            if let Some(rb) = parent.and_then(|h| self.bodies.get_mut(h))
                && rb.is_dynamic()
                && (body.impulse != DVec3::ZERO || body.angular_impulse != DVec3::ZERO)
            {
                rb.apply_impulse(super::convert::vec_out(body.impulse), true);
                rb.apply_torque_impulse(super::convert::vec_out(body.angular_impulse), true);
            }
        }
    }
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
