//! Contact inside the large step: the bodies at their poses at the
//! step's end, a penalty on the nodes inside them, where Newton starts a
//! node whose move would cross a body, and how far a Newton step may take
//! a node into one.

use super::start::Start;
use crate::contact::ContactBody;
use glam::DVec3;

/// Contact inside the solve: each body at its pose at the step's end, and
/// a penalty `½κ·d²` on a node `d` deep in it (frictionless; `κ` a
/// ten times the stiffest link's, so a node sinks about
/// `load/κ`). Convex for convex shapes, so the line search's argument
/// holds.
pub(super) struct Penalty<'a> {
    bodies: &'a [ContactBody],
    /// Each body's end pose (rotation, translation) at its start velocity.
    poses: Vec<(glam::DQuat, DVec3)>,
    /// The dynamic bodies solved with the sheet: per body, its index among
    /// them (`None`: its motion is prescribed, kinematic and fixed bodies).
    /// Implicit body `j`'s end centre of mass is the unknown `x[n + 2j]`,
    /// its rotation past the one its start spin gives, `θ`, `x[n + 2j + 1]`.
    pub(super) implicit: Vec<Option<usize>>,
    /// The implicit bodies.
    pub(super) movers: Vec<Mover>,
    /// The sheet's node count `n`.
    pub(super) n: usize,
    /// The nodes whose path may meet a body.
    pub(super) nodes: Vec<u32>,
    /// κ, N/m.
    pub(super) stiffness: f64,
    /// Per body, the deepest a Newton iterate may take a node into it, m.
    max_depth: Vec<f64>,
    /// Per body, its world box at the end pose.
    boxes: Vec<(DVec3, DVec3)>,
}

/// A dynamic body inside the solve.
#[derive(Clone, Copy, Debug)]
pub(super) struct Mover {
    /// Its index among the bodies.
    pub(super) body: usize,
    /// Its mass, kg.
    pub(super) mass: f64,
    /// Its inertia tensor (world, at the step's start), kg·m².
    pub(super) inertia: glam::DMat3,
    /// Its centre of mass where its start velocity takes it, `ĉ`, m.
    pub(super) target: DVec3,
    /// Its rotation where its start spin takes it.
    pub(super) rotation: glam::DQuat,
    /// Its frame's origin from its centre of mass, in its own frame, m.
    pub(super) origin: DVec3,
}

impl<'a> Penalty<'a> {
    /// The penalty of a step `dt` from `start`: the bodies where they
    /// will be at its end, and the free nodes that may reach them (moving
    /// at their start velocity under gravity, within half the shortest
    /// link `shortest`); `None` without bodies. `stiffness` is κ, N/m.
    pub(super) fn near(
        bodies: &'a [ContactBody],
        start: &Start,
        dt: f64,
        shortest: f64,
        stiffness: f64,
    ) -> Option<Self> {
        if bodies.is_empty() {
            return None;
        }
        let dt2 = dt * dt;
        let (x0, v0, g) = (&start.x0, &start.v0, start.g);
        let poses: Vec<_> = bodies
            .iter()
            .map(|b| {
                let (r, t, _) = b.predicted_pose(b.linvel, b.angvel, dt);
                (r, t)
            })
            .collect();
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for (b, &(r, t)) in bodies.iter().zip(&poses) {
            let (l0, h0) = b.world_aabb(b.rotation, b.translation);
            let (l1, h1) = b.world_aabb(r, t);
            lo = lo.min(l0).min(l1);
            hi = hi.max(h0).max(h1);
        }
        let nodes: Vec<u32> = (0..x0.len())
            .filter(|&i| start.free[i])
            .filter(|&i| {
                let reach = DVec3::splat(dt * v0[i].length() + dt2 * g.length() + 0.5 * shortest);
                (x0[i] + reach).cmpge(lo).all() && (x0[i] - reach).cmple(hi).all()
            })
            .map(|i| i as u32)
            .collect();
        let max_depth = bodies
            .iter()
            .map(|b| 0.25 * b.thinnest_half_size())
            .collect();
        let boxes = bodies
            .iter()
            .zip(&poses)
            .map(|(b, &(r, t))| b.world_aabb(r, t))
            .collect();
        let mut implicit = vec![None; bodies.len()];
        let mut movers = Vec::new();
        for (k, b) in bodies.iter().enumerate() {
            let w = b.inv_mass;
            if w.x > 0.0 && w.x == w.y && w.y == w.z && b.inv_inertia.determinant() > 0.0 {
                implicit[k] = Some(movers.len());
                let (rotation, _, target) = b.predicted_pose(b.linvel, b.angvel, dt);
                movers.push(Mover {
                    body: k,
                    mass: 1.0 / w.x,
                    inertia: b.inv_inertia.inverse(),
                    target,
                    rotation,
                    origin: b.rotation.inverse() * (b.translation - b.center_of_mass),
                });
            }
        }
        Some(Penalty {
            bodies,
            boxes,
            poses,
            implicit,
            movers,
            n: x0.len(),
            nodes,
            stiffness,
            max_depth,
        })
    }

    /// Moves Newton's start `x` of a node whose move from `x0` would carry
    /// it through a body to where it enters the first one.
    pub(super) fn start_at_entries(&self, x0: &[DVec3], x: &mut [DVec3]) {
        for &i in &self.nodes {
            let i = i as usize;
            if let Some(entry) = self
                .bodies
                .iter()
                .filter_map(|b| b.first_inside(x0[i], x[i]))
                .min_by(|a, b| {
                    (*a - x0[i])
                        .length_squared()
                        .total_cmp(&(*b - x0[i]).length_squared())
                })
            {
                x[i] = entry;
            }
        }
    }

    /// The longest fraction (1, halved up to 40 times) of the Newton step
    /// `delta` from `x` that takes no node deeper into a body than a
    /// quarter of its thinnest half-size: the penalty is convex only near
    /// the surface (deep inside, the nearest surface point jumps).
    /// `step_of(i)` is node `i`'s Newton step (`None`: constrained), and
    /// implicit body `j`'s at `i = n + j`.
    pub(super) fn longest_step(
        &self,
        x: &[DVec3],
        step_of: impl Fn(usize) -> Option<DVec3>,
    ) -> f64 {
        let mut top = 1.0f64;
        // The implicit bodies' slots (centre, rotation) at the trial step;
        // without them the iterate itself (no copy a Newton iteration).
        let mut trial = if self.movers.is_empty() {
            Vec::new()
        } else {
            x.to_vec()
        };
        for _ in 0..40 {
            for (j, t) in trial.iter_mut().enumerate().skip(self.n) {
                *t = x[j] + top * step_of(j).unwrap_or(DVec3::ZERO);
            }
            let all = if trial.is_empty() { x } else { &trial[..] };
            let deep = self.nodes.iter().any(|&i| {
                let i = i as usize;
                let Some(step) = step_of(i) else {
                    return false;
                };
                let y = x[i] + top * step;
                self.surface_of(y, all)
                    .is_some_and(|(k, s)| (s - y).length() > self.max_depth[k])
            });
            if !deep {
                break;
            }
            top *= 0.5;
        }
        top
    }

    /// The penalty's impulses over a step `dt` at the end positions `x`:
    /// per node inside, the body's index, the surface point and the
    /// impulse on the body, N·s.
    pub(super) fn impulses(&self, x: &[DVec3], dt: f64) -> Vec<(usize, DVec3, DVec3)> {
        let mut pushes = Vec::new();
        for &i in &self.nodes {
            let i = i as usize;
            if let Some((k, surface)) = self.surface_of(x[i], x) {
                pushes.push((k, surface, -dt * self.stiffness * (surface - x[i])));
            }
        }
        pushes
    }

    /// The bodies.
    pub(super) fn bodies(&self) -> &'a [ContactBody] {
        self.bodies
    }

    /// Body `k`'s pose `(rotation, translation)` in the iterate `all` (the
    /// nodes and, after them, the implicit bodies' centres and rotations),
    /// and its box there (a prescribed body's, at its end pose, cached).
    #[inline]
    pub(super) fn pose(&self, k: usize, all: &[DVec3]) -> (glam::DQuat, DVec3, (DVec3, DVec3)) {
        match self.implicit[k] {
            Some(j) => {
                let m = &self.movers[j];
                let (c, theta) = (all[self.n + 2 * j], all[self.n + 2 * j + 1]);
                let r = (glam::DQuat::from_scaled_axis(theta) * m.rotation).normalize();
                let t = c + r * m.origin;
                (r, t, self.bodies[k].world_aabb(r, t))
            }
            None => (self.poses[k].0, self.poses[k].1, self.boxes[k]),
        }
    }

    /// Implicit body `j`'s centre of mass in the iterate `all`, m.
    pub(super) fn centre(&self, j: usize, all: &[DVec3]) -> DVec3 {
        all[self.n + 2 * j]
    }

    /// The deepest surface point of any body for the point `x`, if inside
    /// one, with the bodies where the iterate `all` has them.
    pub(super) fn surface(&self, x: DVec3, all: &[DVec3]) -> Option<DVec3> {
        self.surface_of(x, all).map(|(_, s)| s)
    }

    /// [`Self::surface`] with the body's index (a body whose end box
    /// misses `x` is not queried).
    pub(super) fn surface_of(&self, x: DVec3, all: &[DVec3]) -> Option<(usize, DVec3)> {
        (0..self.bodies.len())
            .filter_map(|k| {
                let (r, t, (lo, hi)) = self.pose(k, all);
                if !(x.cmpge(lo).all() && x.cmple(hi).all()) {
                    return None;
                }
                self.bodies[k].surface_point(x, r, t).map(|s| (k, s))
            })
            .max_by(|a, b| {
                (a.1 - x)
                    .length_squared()
                    .total_cmp(&(b.1 - x).length_squared())
            })
    }

    /// The penalty's energy at `x` with the bodies where they start, J.
    pub(super) fn energy_at_start(&self, x: &[DVec3]) -> f64 {
        self.nodes
            .iter()
            .filter_map(|&i| {
                let y = x[i as usize];
                self.bodies
                    .iter()
                    .filter_map(|b| b.surface_point(y, b.rotation, b.translation))
                    .map(|s| 0.5 * self.stiffness * (s - y).length_squared())
                    .reduce(f64::max)
            })
            .sum()
    }

    /// The penalty's energy at `x`, J.
    pub(super) fn energy(&self, x: &[DVec3]) -> f64 {
        self.nodes
            .iter()
            .filter_map(|&i| {
                self.surface(x[i as usize], x)
                    .map(|s| 0.5 * self.stiffness * (s - x[i as usize]).length_squared())
            })
            .sum()
    }
}
