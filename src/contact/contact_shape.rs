//! The one query contact needs from a shape.

use glam::DVec3;

/// The closest surface point to a query point, and whether the query point
/// was inside the shape. Coordinates in the shape's local frame, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// Closest point on the surface.
    pub point: DVec3,
    /// Whether the query point lies inside the shape.
    pub is_inside: bool,
}

/// A rigid shape the sheet can touch: anything that projects a point onto
/// its surface. Implemented for parry shapes in [`crate::coupling`], and by
/// [`crate::contact::Ball`] for rapier-free use.
pub trait ContactShape: Send + Sync {
    /// Projects `point` (local frame, m) onto the shape's surface (not onto
    /// its interior: a point inside gets the nearest boundary point).
    fn project_local_point(&self, point: DVec3) -> SurfacePoint;

    /// The shape's local axis-aligned bounding box `(min, max)`, m.
    fn local_aabb(&self) -> (DVec3, DVec3);

    /// `Some(radius)` (m) if the shape is a solid sphere about its local
    /// origin: the projection then works in world coordinates, without the
    /// shape's rotation (`q = c + r·(x − c)/|x − c|`). Default `None`.
    fn sphere_radius(&self) -> Option<f64> {
        None
    }

    /// The first time `t ∈ [0, max_time]` at which the point `origin + t·dir`
    /// (local frame, m; `origin` outside the shape) reaches the shape's
    /// surface, or `None` if it does not by `max_time`. Exact for a sphere;
    /// otherwise conservative advancement on the distance (1-Lipschitz):
    /// `t += d(t)/|dir|` until `d` is below a nanometre (at most 64 steps,
    /// the last reached time returned). parry shapes cast a ray.
    fn cast_local_ray(&self, origin: DVec3, dir: DVec3, max_time: f64) -> Option<f64> {
        let speed = dir.length();
        if speed == 0.0 {
            return None;
        }
        if let Some(r) = self.sphere_radius() {
            // |o + t·d|² = r²: the smaller root
            let (a, b, c) = (
                speed * speed,
                origin.dot(dir),
                origin.length_squared() - r * r,
            );
            let disc = b * b - a * c;
            if disc < 0.0 {
                return None;
            }
            let t = (-b - disc.sqrt()) / a;
            return (t >= 0.0 && t <= max_time)
                .then_some(t)
                .or((c <= 0.0).then_some(0.0));
        }
        let mut t = 0.0;
        for _ in 0..64 {
            let x = origin + t * dir;
            let p = self.project_local_point(x);
            let d = if p.is_inside {
                0.0
            } else {
                p.point.distance(x)
            };
            if d < 1e-9 {
                return Some(t);
            }
            t += d / speed;
            if t > max_time {
                return None;
            }
        }
        Some(t)
    }

    /// Whether the straight path from `a` to `b` (local frame, m) passes
    /// deeper than `tolerance` (m) into the shape: a point its surface swept
    /// past. Exact for a sphere; otherwise the path is tested at a quarter,
    /// half and three quarters of its length.
    fn path_enters(&self, a: DVec3, b: DVec3, tolerance: f64) -> bool {
        let d = b - a;
        if let Some(r) = self.sphere_radius() {
            let len_sq = d.length_squared();
            let t = if len_sq > 0.0 {
                (-a.dot(d) / len_sq).clamp(0.0, 1.0)
            } else {
                0.0
            };
            return (a + t * d).length() < r - tolerance;
        }
        [0.25, 0.5, 0.75].iter().any(|&t| {
            let x = a + t * d;
            let p = self.project_local_point(x);
            p.is_inside && p.point.distance(x) > tolerance
        })
    }
}
