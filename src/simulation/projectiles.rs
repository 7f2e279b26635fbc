//! Projectiles as rapier bodies.

use crate::coupling::rapier::convert::{real_out, vec_in, vec_out};
use crate::rapier::math::Pose;
use crate::rapier::prelude::{ColliderBuilder, RigidBodyBuilder, SharedShape};
use crate::scenario::{Projectile, ProjectileShape};
use glam::{DQuat, DVec3};

/// The parry shape of a projectile, in its own frame (axis along z).
pub fn projectile_shape(p: &Projectile) -> SharedShape {
    body_shape(&p.shape)
}

/// The parry shape of a scenario shape (a cylinder's and a cone's axis
/// along z, as in the scenario).
pub fn body_shape(shape: &ProjectileShape) -> SharedShape {
    let r = real_out;
    match *shape {
        ProjectileShape::Ball { radius } => SharedShape::ball(r(radius)),
        ProjectileShape::Cuboid { half_extents } => {
            SharedShape::cuboid(r(half_extents.x), r(half_extents.y), r(half_extents.z))
        }
        ProjectileShape::Cylinder {
            radius,
            half_length,
        } => {
            // parry's cylinder lies along y: turn it onto z.
            SharedShape::compound(vec![(
                y_to_z(),
                SharedShape::cylinder(r(half_length), r(radius)),
            )])
        }
        ProjectileShape::Capsule {
            radius,
            half_length,
        } => SharedShape::capsule_z(r(half_length), r(radius)),
        ProjectileShape::Cone {
            radius,
            half_height,
        } => SharedShape::compound(vec![(
            y_to_z(),
            SharedShape::cone(r(half_height), r(radius)),
        )]),
    }
}

fn y_to_z() -> Pose {
    let q = DQuat::from_rotation_arc(DVec3::Y, DVec3::Z);
    Pose::from_parts(
        vec_out(DVec3::ZERO),
        crate::coupling::rapier::convert::quat_out(q),
    )
}

/// The projectile's starting centre and rotation: `position` if given, else
/// touching the sheet's plane `z = 0` at `aim` from the side it comes from.
pub fn initial_pose(p: &Projectile) -> (DVec3, DQuat) {
    let rotation = p.initial_rotation();
    if let Some(x) = p.position {
        return (x, rotation);
    }
    let shape = projectile_shape(p);
    let pose = Pose::from_parts(
        vec_out(DVec3::ZERO),
        crate::coupling::rapier::convert::quat_out(rotation),
    );
    let aabb = shape.compute_aabb(&pose);
    let (lo, hi) = (vec_in(aabb.mins), vec_in(aabb.maxs));
    let z = if p.unit_direction().z >= 0.0 {
        -hi.z
    } else {
        -lo.z
    };
    (p.aim + DVec3::new(0.0, 0.0, z), rotation)
}

/// The rigid body and collider of a projectile, ready to insert.
pub fn projectile_body(p: &Projectile) -> (RigidBodyBuilder, ColliderBuilder) {
    let (x, q) = initial_pose(p);
    let body = RigidBodyBuilder::dynamic()
        .pose(Pose::from_parts(
            vec_out(x),
            crate::coupling::rapier::convert::quat_out(q),
        ))
        .linvel(vec_out(p.initial_velocity()))
        .angvel(vec_out(p.angular_velocity))
        .can_sleep(false);
    let collider = ColliderBuilder::new(projectile_shape(p)).mass(real_out(p.mass));
    (body, collider)
}

/// The rigid body and collider of a scene body, ready to insert.
pub fn scene_body(b: &crate::scenario::SceneBody) -> (RigidBodyBuilder, ColliderBuilder) {
    use crate::scenario::BodyKind;
    let rotation = DQuat::from_scaled_axis(b.orientation);
    let builder = match b.kind {
        BodyKind::Fixed => RigidBodyBuilder::fixed(),
        BodyKind::Kinematic => RigidBodyBuilder::kinematic_velocity_based(),
        BodyKind::Dynamic => RigidBodyBuilder::dynamic().can_sleep(false),
    };
    let moving = b.kind != BodyKind::Fixed;
    let body = builder
        .pose(Pose::from_parts(
            vec_out(b.position),
            crate::coupling::rapier::convert::quat_out(rotation),
        ))
        .linvel(vec_out(if moving { b.velocity } else { DVec3::ZERO }))
        .angvel(vec_out(if moving {
            b.angular_velocity
        } else {
            DVec3::ZERO
        }));
    let mut collider = ColliderBuilder::new(body_shape(&b.shape));
    if b.kind == BodyKind::Dynamic {
        collider = collider.mass(real_out(b.mass));
    }
    (body, collider)
}
