//! Queries that see sheets: a ray against each sheet's surface, a parry shape swept along a straight path
//! against the triangles of each sheet's intact cells (the surface a
//! renderer draws, `SheetSurface`), each triangle's box tested first; the
//! nodes whose rings contain a point.
//! rapier's own queries do not see sheets: ask both, take the nearer.

use super::convert::{real_in, real_out, vec_in, vec_out};
use super::sheet_set::{SheetHandle, SheetSet};
use crate::rapier::math::{Pose, Vector};
use crate::rapier::parry::query::{ShapeCastOptions, cast_shapes};
use crate::rapier::parry::shape::{Shape, Triangle};
use crate::sheet::SurfaceHit;
use glam::DVec3;

/// Where a swept shape first touches a sheet ([`SheetSet::cast_shape`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SheetShapeHit {
    /// The time of impact: the shape has moved `toi·vel` (in units of the
    /// velocity's time, s for a velocity in m/s).
    pub toi: f64,
    /// The point of the sheet it touches, m.
    pub point: DVec3,
    /// The node of the triangle touched nearest that point.
    pub node: u32,
    /// The cell touched (an index into `SheetSurface::cells`).
    pub cell: u32,
}

impl SheetSet {
    /// The first sheet the ray `origin + t·dir` (`0 ≤ t ≤ max_toi`, in
    /// units of `dir`'s length) meets, among those `filter` lets through:
    /// its handle and where it meets its surface (the triangles of its
    /// intact cells; a torn hole lets the ray through). rapier's own ray
    /// casts do not see sheets: ask both, and take the nearer.
    pub fn cast_ray(
        &self,
        origin: DVec3,
        dir: DVec3,
        max_toi: f64,
        filter: impl Fn(SheetHandle) -> bool,
    ) -> Option<(SheetHandle, SurfaceHit)> {
        let mut best: Option<(SheetHandle, SurfaceHit)> = None;
        for (handle, s) in self.iter().filter(|(h, _)| filter(*h)) {
            let limit = best.map_or(max_toi, |(_, h)| h.toi);
            if let Some(hit) = s.surface().cast_ray(s.sheet(), origin, dir, limit) {
                best = Some((handle, hit));
            }
        }
        best
    }

    /// The nodes whose ring contains `point` (m), over the sheets `filter`
    /// lets through, nearest first: each node a ball of the sheet's
    /// contact radius `r` (its self contact's; half its shortest link with
    /// self contact off), as rapier's `intersections_with_point` gives the
    /// colliders containing a point.
    pub fn intersections_with_point(
        &self,
        point: DVec3,
        filter: impl Fn(SheetHandle) -> bool,
    ) -> Vec<(SheetHandle, u32)> {
        let mut found: Vec<(f64, SheetHandle, u32)> = Vec::new();
        for (handle, s) in self.iter().filter(|(h, _)| filter(*h)) {
            let sheet = s.sheet();
            let radius = sheet
                .contact_radius()
                .unwrap_or_else(|| 0.5 * sheet.network().links().shortest_intact().unwrap_or(0.0));
            for (i, p) in sheet.network().nodes().positions().iter().enumerate() {
                let d = p.distance(point);
                if d <= radius {
                    found.push((d, handle, i as u32));
                }
            }
        }
        found.sort_by(|a, b| a.0.total_cmp(&b.0));
        found.into_iter().map(|(_, h, i)| (h, i)).collect()
    }

    /// The first sheet the shape `shape` at `pose`, moving at `vel` (m/s)
    /// for at most `max_toi` (s), touches among those `filter` lets
    /// through: its handle and the hit, or `None`. A shape already touching
    /// a sheet hits at `toi = 0`.
    pub fn cast_shape(
        &self,
        pose: &Pose,
        vel: Vector,
        shape: &dyn Shape,
        max_toi: f64,
        filter: impl Fn(SheetHandle) -> bool,
    ) -> Option<(SheetHandle, SheetShapeHit)> {
        let aabb = shape.compute_aabb(pose);
        let (mut lo, mut hi) = (vec_in(aabb.mins), vec_in(aabb.maxs));
        let sweep = vec_in(vel) * max_toi;
        (lo, hi) = (lo.min(lo + sweep), hi.max(hi + sweep));
        let mut best: Option<(SheetHandle, SheetShapeHit)> = None;
        for (handle, s) in self.iter().filter(|(h, _)| filter(*h)) {
            let p = s.sheet().network().nodes().positions();
            let cells = s.surface().drawn_cells(s.sheet());
            let triangles = cells.flat_map(|(k, [a, b, c, d])| [(k, [a, b, c]), (k, [a, c, d])]);
            for (k, t) in triangles {
                let v = t.map(|i| p.get(i as usize));
                let (tlo, thi) = (v[0].min(v[1]).min(v[2]), v[0].max(v[1]).max(v[2]));
                if !(tlo.cmple(hi).all() && lo.cmple(thi).all()) {
                    continue;
                }
                let limit = best.map_or(max_toi, |(_, h)| h.toi);
                let triangle = Triangle::new(vec_out(v[0]), vec_out(v[1]), vec_out(v[2]));
                let options = ShapeCastOptions::with_max_time_of_impact(real_out(limit));
                let Ok(Some(hit)) = cast_shapes(
                    pose,
                    vel,
                    shape,
                    &Pose::IDENTITY,
                    Vector::ZERO,
                    &triangle,
                    options,
                ) else {
                    continue;
                };
                let toi = real_in(hit.time_of_impact);
                if toi > limit {
                    continue;
                }
                // (the triangle's witness, in its own frame: the world's)
                let point = vec_in(hit.witness2);
                let node = *t
                    .iter()
                    .min_by(|&&a, &&b| {
                        p.get(a as usize)
                            .distance_squared(point)
                            .total_cmp(&p.get(b as usize).distance_squared(point))
                    })
                    .expect("three vertices");
                best = Some((
                    handle,
                    SheetShapeHit {
                        toi,
                        point,
                        node,
                        cell: k,
                    },
                ));
            }
        }
        best
    }
}
