//! parry shapes as [`ContactShape`]s, and which of them the sheet can touch.

use super::convert::{real_in, real_out, vec_in, vec_out};
use crate::contact::{ContactShape, SurfacePoint};
use crate::error::{MailleError, Result};
use crate::rapier::geometry::{SharedShape, TriMeshFlags};
use crate::rapier::parry::shape::{Shape, ShapeType};
use glam::DVec3;

/// A parry shape as a [`ContactShape`]: `project_local_point(pt, solid =
/// false)`, so that a point inside gets its closest surface point.
#[derive(Clone)]
pub struct ParryShape(pub SharedShape);

impl ContactShape for ParryShape {
    fn project_local_point(&self, point: DVec3) -> SurfacePoint {
        let p = self.0.project_local_point(vec_out(point), false);
        SurfacePoint {
            point: vec_in(p.point),
            is_inside: p.is_inside,
        }
    }

    fn local_aabb(&self) -> (DVec3, DVec3) {
        let aabb = self.0.compute_local_aabb();
        (vec_in(aabb.mins), vec_in(aabb.maxs))
    }

    fn sphere_radius(&self) -> Option<f64> {
        self.0.as_ball().map(|b| real_in(b.radius))
    }

    fn cast_local_ray(&self, origin: DVec3, dir: DVec3, max_time: f64) -> Option<f64> {
        let ray = crate::rapier::parry::query::Ray::new(vec_out(origin), vec_out(dir));
        self.0
            .cast_local_ray(&ray, real_out(max_time), true)
            .map(real_in)
    }
}

/// Checks that the sheet can touch `shape`: it must have an inside that
/// parry's point projection reports. Refused, with the reason: height fields
/// (no inside; parry's location query on them panics), triangle meshes not
/// built with `TriMeshFlags::ORIENTED` (parry then never reports a point
/// inside), and the shapes without volume (segments, triangles, polylines).
/// A compound is checked part by part.
///
/// # Errors
/// [`MailleError::Body`] for a shape the projection cannot use (a height field, an unoriented mesh, a shape without volume), saying why.
pub fn check_shape(shape: &dyn Shape) -> Result<()> {
    let refuse = |what: &str, how: &str| {
        Err(MailleError::Body(format!(
            "a {what} cannot touch a chain-mail sheet: {how}. Supported: ball, cuboid, capsule, \
             cylinder, cone, convex polyhedron, oriented triangle mesh, half-space, voxels, their \
             rounded versions, and compounds of them"
        )))
    };
    match shape.shape_type() {
        ShapeType::HeightField => refuse(
            "height field",
            "it has no inside for the projection to push nodes out of (and parry's location query on it panics); \
             model the ground as a cuboid or an oriented triangle mesh",
        ),
        ShapeType::Segment
        | ShapeType::Triangle
        | ShapeType::Polyline
        | ShapeType::RoundTriangle => refuse(
            "shape without volume",
            "no node is ever inside it, so the sheet would pass through",
        ),
        ShapeType::TriMesh => {
            let mesh = shape
                .as_trimesh()
                .expect("a TriMesh shape type is a TriMesh");
            if mesh.flags().contains(TriMeshFlags::ORIENTED) {
                Ok(())
            } else {
                refuse(
                    "triangle mesh without TriMeshFlags::ORIENTED",
                    "parry reports no point inside an unoriented mesh; build it with TriMeshFlags::ORIENTED",
                )
            }
        }
        ShapeType::Compound => {
            let compound = shape
                .as_compound()
                .expect("a Compound shape type is a Compound");
            for (_, part) in compound.shapes() {
                check_shape(part.as_ref())?;
            }
            Ok(())
        }
        _ => Ok(()),
    }
}

/// The contact body a rigid body is to the sheets, without shapes: its
/// pose, centre of mass and velocities and, dynamic, its mass properties;
/// immovable (infinite mass) otherwise. With [`immovable_body_at`] and
/// [`shape_in_body`], the one conversion of rapier bodies for the sheets
/// (the pipeline and [`crate::simulation::Simulation`] both use it).
pub(crate) fn contact_body_of(
    rb: &crate::rapier::prelude::RigidBody,
) -> crate::contact::ContactBody {
    let mut body = shapeless(glam::DVec3::ZERO, glam::DQuat::IDENTITY);
    refresh_body(&mut body, rb);
    body
}

/// Brings `body` (shapes kept) to `rb`'s pose, velocities and mass
/// properties now: a track refreshed each step without allocating.
pub(crate) fn refresh_body(
    body: &mut crate::contact::ContactBody,
    rb: &crate::rapier::prelude::RigidBody,
) {
    use super::convert::{quat_in, sdp_in, vec_in};
    let pose = rb.position();
    body.translation = vec_in(pose.translation);
    body.rotation = quat_in(pose.rotation);
    body.center_of_mass = vec_in(rb.center_of_mass());
    body.linvel = vec_in(rb.linvel());
    body.angvel = vec_in(rb.angvel());
    if rb.is_dynamic() {
        let mp = rb.mass_properties();
        body.inv_mass = vec_in(mp.effective_inv_mass);
        body.inv_inertia = sdp_in(mp.effective_world_inv_inertia);
    } else {
        body.inv_mass = glam::DVec3::ZERO;
        body.inv_inertia = glam::DMat3::ZERO;
    }
}

/// The immovable contact body of a collider without a rigid body, at the
/// collider's pose, without shapes.
pub(crate) fn immovable_body_at(
    collider: &crate::rapier::prelude::Collider,
) -> crate::contact::ContactBody {
    use super::convert::{quat_in, vec_in};
    let pose = collider.position();
    shapeless(vec_in(pose.translation), quat_in(pose.rotation))
}

/// An immovable body at rest at `(translation, rotation)`, no shapes.
fn shapeless(translation: glam::DVec3, rotation: glam::DQuat) -> crate::contact::ContactBody {
    use glam::{DMat3, DVec3};
    crate::contact::ContactBody {
        shapes: Vec::with_capacity(1),
        rotation,
        translation,
        center_of_mass: translation,
        linvel: DVec3::ZERO,
        angvel: DVec3::ZERO,
        inv_mass: DVec3::ZERO,
        inv_inertia: DMat3::ZERO,
        friction: 0.0,
        impulse: DVec3::ZERO,
        angular_impulse: DVec3::ZERO,
        nodes_in_contact: 0,
    }
}

/// `collider`'s shape placed in `body`'s frame.
pub(crate) fn shape_in_body(
    collider: &crate::rapier::prelude::Collider,
    body: &crate::contact::ContactBody,
) -> crate::contact::BodyShape {
    let mut shape = crate::contact::BodyShape::at_origin(std::sync::Arc::new(ParryShape(
        collider.shared_shape().clone(),
    )));
    place_shape(&mut shape, collider, body);
    shape
}

/// Puts `shape` where `collider` is in `body`'s frame now.
pub(crate) fn place_shape(
    shape: &mut crate::contact::BodyShape,
    collider: &crate::rapier::prelude::Collider,
    body: &crate::contact::ContactBody,
) {
    use super::convert::{quat_in, vec_in};
    let pose = collider.position();
    let inverse = body.rotation.inverse();
    shape.rotation = inverse * quat_in(pose.rotation);
    shape.translation = inverse * (vec_in(pose.translation) - body.translation);
}
