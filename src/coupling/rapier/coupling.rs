//! The per-step coupling of the paper cases: rapier and the sheet on one
//! clock.

use super::ParryShape;
use super::convert::{quat_in, real_in, sdp_in, vec_in};
use crate::contact::{BodyShape, ContactBody, ContactShape};
use crate::coupling::CouplingManager;
use crate::error::{MailleError, Result};
use crate::rapier::prelude::{ColliderHandle, ColliderSet, IntegrationParameters, RigidBodySet};
use glam::{DMat3, DVec3};
use std::sync::Arc;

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
            let pose = collider.position();
            let shape: Arc<dyn ContactShape> =
                Arc::new(ParryShape(collider.shared_shape().clone()));
            let mut body =
                ContactBody::new(shape, vec_in(pose.translation), f64::INFINITY, DMat3::ZERO);
            body.shapes = vec![BodyShape::at_origin(body.shapes[0].shape.clone())];
            body.rotation = quat_in(pose.rotation);
            if let Some(parent) = collider.parent().and_then(|h| self.bodies.get(h)) {
                body.center_of_mass = vec_in(parent.center_of_mass());
                body.linvel = vec_in(parent.linvel());
                body.angvel = vec_in(parent.angvel());
                if parent.is_dynamic() {
                    let mp = parent.mass_properties();
                    body.inv_mass = vec_in(mp.effective_inv_mass);
                    body.inv_inertia = sdp_in(mp.effective_world_inv_inertia);
                }
            } else {
                body.inv_mass = DVec3::ZERO;
            }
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
