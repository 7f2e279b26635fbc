//! A rigid body as the sheet sees it during one step.

use super::ContactShape;
use glam::{DMat3, DQuat, DVec3};
use std::sync::Arc;

/// One shape of a [`ContactBody`], placed in the body's frame.
#[derive(Clone)]
pub struct BodyShape {
    /// The shape.
    pub shape: Arc<dyn ContactShape>,
    /// Rotation of the shape's frame relative to the body's.
    pub rotation: DQuat,
    /// Origin of the shape's frame in the body's frame, m.
    pub translation: DVec3,
}

impl BodyShape {
    /// A shape at the body's origin.
    pub fn at_origin(shape: Arc<dyn ContactShape>) -> Self {
        Self {
            shape,
            rotation: DQuat::IDENTITY,
            translation: DVec3::ZERO,
        }
    }
}

/// Snapshot of one rigid body at the start of a sheet step, plus the
/// impulses the step gave it.
///
/// Dynamic bodies take the reversed contact impulses; kinematic and fixed
/// bodies have zero inverse mass and inertia, so they push the sheet and take
/// nothing back. A body has one or more shapes (a rapier body with several
/// colliders); all of them push and are pushed as one rigid body.
#[derive(Clone)]
pub struct ContactBody {
    /// The body's shapes.
    pub shapes: Vec<BodyShape>,
    /// Rotation of the body's frame at the start of the step.
    pub rotation: DQuat,
    /// Origin of the body's frame at the start of the step, m.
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
    /// Coulomb friction coefficient between the sheet and this body,
    /// dimensionless (default: `0`, frictionless as in the paper).
    pub friction: f64,
    /// Linear impulse the sheet gave the body during the step, N·s.
    pub impulse: DVec3,
    /// Angular impulse about the centre of mass (at the start of the step)
    /// the sheet gave the body, N·m·s.
    pub angular_impulse: DVec3,
    /// Nodes in contact with the body after the step's projection.
    pub nodes_in_contact: u32,
}

impl ContactBody {
    /// A body at rest at `translation` with no rotation, one shape at its
    /// origin, inverse mass `1/mass` (use `f64::INFINITY` for an immovable
    /// body) and inverse inertia `inv_inertia`.
    pub fn new(
        shape: Arc<dyn ContactShape>,
        translation: DVec3,
        mass: f64,
        inv_inertia: DMat3,
    ) -> Self {
        Self {
            shapes: vec![BodyShape::at_origin(shape)],
            rotation: DQuat::IDENTITY,
            translation,
            center_of_mass: translation,
            linvel: DVec3::ZERO,
            angvel: DVec3::ZERO,
            inv_mass: DVec3::splat(1.0 / mass),
            inv_inertia,
            friction: 0.0,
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

    /// Sets the angular velocity, rad/s.
    #[must_use]
    pub fn with_angvel(mut self, angvel: DVec3) -> Self {
        self.angvel = angvel;
        self
    }

    /// Sets the friction coefficient with the sheet.
    #[must_use]
    pub fn with_friction(mut self, friction: f64) -> Self {
        self.friction = friction;
        self
    }

    /// True when the body takes no impulse back (kinematic or fixed).
    pub fn is_immovable(&self) -> bool {
        self.inv_mass == DVec3::ZERO && self.inv_inertia == DMat3::ZERO
    }

    /// The pose (rotation, translation of the body frame) and centre of mass
    /// the body reaches after `dt` (s) at velocities `linvel`, `angvel`: a
    /// rotation about the centre of mass, as rapier integrates it.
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

    /// World pose `(rotation, translation)` of shape `k` when the body frame
    /// is at `(rotation, translation)`.
    pub fn shape_pose(&self, k: usize, rotation: DQuat, translation: DVec3) -> (DQuat, DVec3) {
        let s = &self.shapes[k];
        (
            rotation * s.rotation,
            rotation * s.translation + translation,
        )
    }

    /// The closest surface point (world, m) of the first of the body's
    /// shapes that `x` lies inside when the body frame is at `(rotation,
    /// translation)`, or `None` if `x` is outside every shape.
    pub fn surface_point(&self, x: DVec3, rotation: DQuat, translation: DVec3) -> Option<DVec3> {
        (0..self.shapes.len()).find_map(|k| {
            let (r, t) = self.shape_pose(k, rotation, translation);
            let p = self.shapes[k]
                .shape
                .project_local_point(r.inverse() * (x - t));
            p.is_inside.then(|| r * p.point + t)
        })
    }

    /// The surface point (world, m) nearest to `x` when the body frame is at
    /// `(rotation, translation)`: inside one of the body's shapes, that
    /// shape's nearest surface point (`is_inside`); outside all of them,
    /// the nearest of their surface points. `None` without shapes.
    pub fn nearest_surface(
        &self,
        x: DVec3,
        rotation: DQuat,
        translation: DVec3,
    ) -> Option<super::SurfacePoint> {
        let mut best: Option<super::SurfacePoint> = None;
        for k in 0..self.shapes.len() {
            let (r, t) = self.shape_pose(k, rotation, translation);
            let p = self.shapes[k]
                .shape
                .project_local_point(r.inverse() * (x - t));
            let point = r * p.point + t;
            if p.is_inside {
                return Some(super::SurfacePoint {
                    point,
                    is_inside: true,
                });
            }
            if best.is_none_or(|b| (b.point - x).length_squared() > (point - x).length_squared()) {
                best = Some(super::SurfacePoint {
                    point,
                    is_inside: false,
                });
            }
        }
        best
    }

    /// The smallest half-side of the shapes' local boxes, m (infinite
    /// without shapes).
    pub fn thinnest_half_size(&self) -> f64 {
        self.shapes
            .iter()
            .map(|s| {
                let (lo, hi) = s.shape.local_aabb();
                0.5 * (hi - lo).min_element()
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// The first point of the straight path `start → end` (world, m; the
    /// body at its current pose) inside one of its shapes, sampled at most
    /// an eighth of its thinnest half-size apart (at most 256 samples), or
    /// `None`: a node that a large step would carry through the body is
    /// stopped where it enters it.
    pub fn first_inside(&self, start: DVec3, end: DVec3) -> Option<DVec3> {
        if self.shapes.is_empty() {
            return None;
        }
        // A path whose box misses the body's is not sampled.
        let (lo, hi) = self.world_aabb(self.rotation, self.translation);
        if start.min(end).cmpgt(hi).any() || start.max(end).cmplt(lo).any() {
            return None;
        }
        let thinnest = self.thinnest_half_size();
        let length = (end - start).length();
        let samples = ((8.0 * length / thinnest).ceil() as usize).clamp(1, 256);
        (1..=samples).find_map(|k| {
            let x = start + (k as f64 / samples as f64) * (end - start);
            self.surface_point(x, self.rotation, self.translation)
                .map(|_| x)
        })
    }

    /// The longest step over which the body moves no more than a quarter of
    /// its thinnest half-size (the smallest half-side of its shapes' local
    /// boxes), at its speed `|V| + |Ω|·extent`, s: a step the contact can see
    /// every node through (`f64::INFINITY` for a body at rest or without
    /// shapes).
    pub fn crossing_step(&self) -> f64 {
        let Some(thinnest) = self
            .shapes
            .iter()
            .map(|s| {
                let (lo, hi) = s.shape.local_aabb();
                0.5 * (hi - lo).min_element()
            })
            .reduce(f64::min)
        else {
            return f64::INFINITY;
        };
        let (lo, hi) = self.world_aabb(self.rotation, self.translation);
        let extent = 0.5 * (hi - lo).length();
        let speed = self.linvel.length() + self.angvel.length() * extent;
        if speed > 0.0 {
            0.25 * thinnest / speed
        } else {
            f64::INFINITY
        }
    }

    /// Whether the surface of some shape swept past a point that moved from
    /// `start` (at the body's current pose) to `end` (at the pose `to`,
    /// rotation and translation): the point's path relative to the body
    /// passes deeper into a shape than a quarter of the shape's smallest
    /// half-size (its local box's). A node sliding on the surface cuts a
    /// chord far shallower than that; a node the step carried through the
    /// body passes deeper.
    pub fn swept_past(&self, start: DVec3, end: DVec3, to: (DQuat, DVec3)) -> bool {
        (0..self.shapes.len()).any(|k| {
            let (r0, t0) = self.shape_pose(k, self.rotation, self.translation);
            let (r1, t1) = self.shape_pose(k, to.0, to.1);
            let a = r0.inverse() * (start - t0);
            let b = r1.inverse() * (end - t1);
            let shape = &self.shapes[k].shape;
            let (lo, hi) = shape.local_aabb();
            shape.path_enters(a, b, 0.125 * (hi - lo).min_element())
        })
    }

    /// World AABB `(min, max)` of shape `k` when the body frame is at
    /// `(rotation, translation)`, m.
    pub fn shape_aabb(&self, k: usize, rotation: DQuat, translation: DVec3) -> (DVec3, DVec3) {
        let (rotation, translation) = self.shape_pose(k, rotation, translation);
        let (lo, hi) = self.shapes[k].shape.local_aabb();
        let center = rotation * (0.5 * (lo + hi)) + translation;
        let m = DMat3::from_quat(rotation);
        let half = 0.5 * (hi - lo);
        let abs = DMat3::from_cols(m.x_axis.abs(), m.y_axis.abs(), m.z_axis.abs());
        let ext = abs * half;
        (center - ext, center + ext)
    }

    /// World AABB `(min, max)` of all the body's shapes with the body frame
    /// at `(rotation, translation)`, m.
    pub fn world_aabb(&self, rotation: DQuat, translation: DVec3) -> (DVec3, DVec3) {
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        for k in 0..self.shapes.len() {
            let (a, b) = self.shape_aabb(k, rotation, translation);
            lo = lo.min(a);
            hi = hi.max(b);
        }
        (lo, hi)
    }

    /// The box the body sweeps over a step `dt` (s) at its current
    /// velocities, widened by one more step of motion on every side (m): it
    /// holds the body's predicted pose for any velocity change up to 100 %
    /// during the contact iteration. Only nodes predicted inside it are
    /// projected.
    pub fn swept_box(&self, dt: f64) -> (DVec3, DVec3) {
        let (lo_now, hi_now) = self.world_aabb(self.rotation, self.translation);
        let extent = 0.5 * (hi_now - lo_now).length();
        let speed = self.linvel.length() + self.angvel.length() * extent;
        let (r1, t1, _) = self.predicted_pose(self.linvel, self.angvel, dt);
        let (lo_next, hi_next) = self.world_aabb(r1, t1);
        let margin = DVec3::splat(dt * speed + 1e-12 * extent);
        (lo_now.min(lo_next) - margin, hi_now.max(hi_next) + margin)
    }

    /// Kinetic energy `½·m·|v|² + ½·ωᵀ·I·ω`, J, of a dynamic body (the
    /// immovable parts count zero).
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
            .field("shapes", &self.shapes.len())
            .field("translation", &self.translation)
            .field("rotation", &self.rotation)
            .field("linvel", &self.linvel)
            .field("angvel", &self.angvel)
            .field("inv_mass", &self.inv_mass)
            .field("friction", &self.friction)
            .field("nodes_in_contact", &self.nodes_in_contact)
            .finish_non_exhaustive()
    }
}
