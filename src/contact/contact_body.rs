//! A rigid body as the sheet sees it during one step.

use super::ContactShape;
use glam::{DMat3, DQuat, DVec3};
use std::sync::Arc;

/// Snapshot of one rigid body at the start of a sheet step, plus the
/// impulses the step gave it.
///
/// Dynamic bodies take the reversed contact impulses; kinematic and fixed
/// bodies have zero inverse mass and inertia, so they push the sheet and take
/// nothing back.
#[derive(Clone)]
pub struct ContactBody {
    /// The body's shape.
    pub shape: Arc<dyn ContactShape>,
    /// Rotation of the shape's frame at the start of the step.
    pub rotation: DQuat,
    /// Origin of the shape's frame at the start of the step, m.
    pub translation: DVec3,
    /// World centre of mass at the start of the step, m.
    pub center_of_mass: DVec3,
    /// Linear velocity of the centre of mass, m/s. The contact stage updates
    /// it with the impulses it applies.
    pub linvel: DVec3,
    /// Angular velocity, rad/s. Updated by the contact stage.
    pub angvel: DVec3,
    /// Inverse mass per world axis, 1/kg (zero on a locked axis, and for
    /// kinematic or fixed bodies).
    pub inv_mass: DVec3,
    /// World-frame inverse inertia tensor, 1/(kg·m²).
    pub inv_inertia: DMat3,
    /// Linear impulse the sheet gave the body during the step, N·s.
    pub impulse: DVec3,
    /// Angular impulse about the centre of mass the sheet gave the body, N·m·s.
    pub angular_impulse: DVec3,
    /// Nodes in contact with the body after the step's projection.
    pub nodes_in_contact: u32,
}

impl ContactBody {
    /// A body at rest at `translation` with no rotation, inverse mass
    /// `1/mass` (use `f64::INFINITY` for an immovable body) and inverse
    /// inertia `inv_inertia`.
    pub fn new(
        shape: Arc<dyn ContactShape>,
        translation: DVec3,
        mass: f64,
        inv_inertia: DMat3,
    ) -> Self {
        Self {
            shape,
            rotation: DQuat::IDENTITY,
            translation,
            center_of_mass: translation,
            linvel: DVec3::ZERO,
            angvel: DVec3::ZERO,
            inv_mass: DVec3::splat(1.0 / mass),
            inv_inertia,
            impulse: DVec3::ZERO,
            angular_impulse: DVec3::ZERO,
            nodes_in_contact: 0,
        }
    }

    /// Sets the linear velocity, m/s.
    #[must_use]
    pub fn with_linvel(mut self, linvel: DVec3) -> Self {
        self.linvel = linvel;
        self
    }

    /// The pose (rotation, translation of the shape frame) and centre of mass
    /// the body reaches after `dt` (s) at velocities `linvel`, `angvel`.
    pub fn predicted_pose(&self, linvel: DVec3, angvel: DVec3, dt: f64) -> (DQuat, DVec3, DVec3) {
        let spin = DQuat::from_scaled_axis(angvel * dt);
        let com = self.center_of_mass + linvel * dt;
        let rotation = (spin * self.rotation).normalize();
        let translation = com + spin * (self.translation - self.center_of_mass);
        (rotation, translation, com)
    }

    /// Moves the body over `dt` (s) at its current velocities, as a
    /// force-free rigid body (rapier does the same for a body without
    /// forces), and clears the step's impulses. For scenes without a
    /// rigid-body engine.
    pub fn integrate(&mut self, dt: f64) {
        let (rotation, translation, com) = self.predicted_pose(self.linvel, self.angvel, dt);
        self.rotation = rotation;
        self.translation = translation;
        self.center_of_mass = com;
        self.impulse = DVec3::ZERO;
        self.angular_impulse = DVec3::ZERO;
    }

    /// World AABB `(min, max)` of the shape at pose `(rotation, translation)`, m.
    pub fn world_aabb(&self, rotation: DQuat, translation: DVec3) -> (DVec3, DVec3) {
        let (lo, hi) = self.shape.local_aabb();
        let center = rotation * (0.5 * (lo + hi)) + translation;
        let m = DMat3::from_quat(rotation);
        let half = 0.5 * (hi - lo);
        let abs = DMat3::from_cols(m.x_axis.abs(), m.y_axis.abs(), m.z_axis.abs());
        let ext = abs * half;
        (center - ext, center + ext)
    }

    /// Kinetic energy `½·m·|v|² + ½·ωᵀ·I·ω`, J, for a dynamic body
    /// (zero for an immovable one).
    pub fn kinetic_energy(&self) -> f64 {
        let mut e = 0.0;
        for k in 0..3 {
            if self.inv_mass[k] > 0.0 {
                e += 0.5 * self.linvel[k] * self.linvel[k] / self.inv_mass[k];
            }
        }
        if self.inv_inertia.determinant() > 0.0 {
            e += 0.5 * self.angvel.dot(self.inv_inertia.inverse() * self.angvel);
        }
        e
    }
}

impl std::fmt::Debug for ContactBody {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ContactBody")
            .field("translation", &self.translation)
            .field("rotation", &self.rotation)
            .field("linvel", &self.linvel)
            .field("angvel", &self.angvel)
            .field("inv_mass", &self.inv_mass)
            .field("nodes_in_contact", &self.nodes_in_contact)
            .finish_non_exhaustive()
    }
}
