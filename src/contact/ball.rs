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

#[cfg(test)]
mod tests {
    use super::{Ball, ContactShape, SurfacePoint};
    use glam::DVec3;

    /// A ball that hides that it is one: the trait's conservative
    /// advancement instead of the sphere's closed form.
    struct Hidden(Ball);

    impl ContactShape for Hidden {
        fn project_local_point(&self, point: DVec3) -> SurfacePoint {
            self.0.project_local_point(point)
        }
        fn local_aabb(&self) -> (DVec3, DVec3) {
            self.0.local_aabb()
        }
    }

    /// The closed form and conservative advancement find the same first
    /// time a ray reaches a unit ball (`1 − √(1 − 0.6²)/…`), and a ray
    /// that misses it, or stops short, has none.
    #[test]
    fn a_ray_cast_meets_a_ball_where_its_surface_is() {
        let ball = Ball { radius: 1.0 };
        let origin = DVec3::new(-3.0, 0.6, 0.0);
        let dir = DVec3::new(2.0, 0.0, 0.0);
        // x(t) = −3 + 2t reaches −0.8 (√(1 − 0.36)) at t = 1.1
        let exact = ball.cast_local_ray(origin, dir, 10.0).unwrap();
        assert!((exact - 1.1).abs() < 1e-12, "{exact}");
        let advanced = Hidden(ball).cast_local_ray(origin, dir, 10.0).unwrap();
        assert!((advanced - 1.1).abs() < 1e-6, "{advanced}");
        assert_eq!(ball.cast_local_ray(origin, dir, 1.0), None);
        assert_eq!(Hidden(ball).cast_local_ray(origin, dir, 1.0), None);
        let miss = DVec3::new(-3.0, 1.2, 0.0);
        assert_eq!(ball.cast_local_ray(miss, dir, 10.0), None);
        assert_eq!(Hidden(ball).cast_local_ray(miss, dir, 10.0), None);
    }
}
