//! The rapier glue: rapier bodies and colliders as [`ContactBody`]s, parry's
//! point projection as their [`ContactShape`].

use super::CouplingManager;
use crate::contact::{ContactBody, ContactShape, SurfacePoint};
use crate::error::{MailleError, Result};
use glam::{DMat3, DVec3};
use rapier3d_f64::geometry::SharedShape;
use rapier3d_f64::prelude::{ColliderHandle, ColliderSet, IntegrationParameters, RigidBodySet};
use std::sync::Arc;

/// A parry shape as a [`ContactShape`]: `project_local_point(pt, solid =
/// false)`, so that a point inside gets its closest surface point.
#[derive(Clone)]
pub struct ParryShape(pub SharedShape);

impl ContactShape for ParryShape {
    fn project_local_point(&self, point: DVec3) -> SurfacePoint {
        let p = self.0.project_local_point(point, false);
        SurfacePoint {
            point: p.point,
            is_inside: p.is_inside,
        }
    }

    fn local_aabb(&self) -> (DVec3, DVec3) {
        let aabb = self.0.compute_local_aabb();
        (aabb.mins, aabb.maxs)
    }
}

/// The coupling of one step between a sheet and the rapier colliders in
/// `coupled` (borrowed for the step, as salva does).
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
            let mut body = ContactBody::new(shape, pose.translation, f64::INFINITY, DMat3::ZERO);
            body.rotation = pose.rotation;
            if let Some(parent) = collider.parent().and_then(|h| self.bodies.get(h)) {
                body.center_of_mass = parent.center_of_mass();
                body.linvel = parent.linvel();
                body.angvel = parent.angvel();
                if parent.is_dynamic() {
                    let mp = parent.mass_properties();
                    body.inv_mass = mp.effective_inv_mass;
                    let i = mp.effective_world_inv_inertia;
                    body.inv_inertia = DMat3::from_cols(
                        DVec3::new(i.m11, i.m12, i.m13),
                        DVec3::new(i.m12, i.m22, i.m23),
                        DVec3::new(i.m13, i.m23, i.m33),
                    );
                }
            }
            out.push(body);
        }
        Ok(())
    }

    fn scatter(&mut self, bodies: &[ContactBody]) {
        for (&handle, body) in self.coupled.iter().zip(bodies) {
            let parent = self.colliders.get(handle).and_then(|c| c.parent());
            if let Some(rb) = parent.and_then(|h| self.bodies.get_mut(h)) {
                if rb.is_dynamic()
                    && (body.impulse != DVec3::ZERO || body.angular_impulse != DVec3::ZERO)
                {
                    rb.apply_impulse(body.impulse, true);
                    rb.apply_torque_impulse(body.angular_impulse, true);
                }
            }
        }
    }
}

/// Refuses a scene whose speed cap would clip a body faster than it:
/// rapier's `normalized_max_linear_velocity` (400 m/s by default) silently
/// slows a ballistic projectile. Returns an error naming the speed and cap.
pub fn check_speed_cap(params: &IntegrationParameters, speed: f64) -> Result<()> {
    let cap = params.max_linear_velocity();
    if speed >= cap {
        return Err(MailleError::Body(format!(
            "a body moves at {speed} m/s but rapier caps linear speeds at {cap} m/s; raise \
             IntegrationParameters::normalized_max_linear_velocity (e.g. to f64::MAX)"
        )));
    }
    Ok(())
}
