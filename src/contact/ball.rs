//! A sphere, for rapier-free scenes and tests.

use super::{ContactShape, SurfacePoint};
use glam::DVec3;

/// A solid sphere of the given radius (m), centred on its local origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ball {
    /// Radius, m.
    pub radius: f64,
}

impl ContactShape for Ball {
    fn project_local_point(&self, point: DVec3) -> SurfacePoint {
        let r = point.length();
        let is_inside = r < self.radius;
        let dir = if r > 0.0 { point / r } else { DVec3::Z };
        SurfacePoint {
            point: dir * self.radius,
            is_inside,
        }
    }

    fn local_aabb(&self) -> (DVec3, DVec3) {
        (DVec3::splat(-self.radius), DVec3::splat(self.radius))
    }

    fn sphere_radius(&self) -> Option<f64> {
        Some(self.radius)
    }
}
