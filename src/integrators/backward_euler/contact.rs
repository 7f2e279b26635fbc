//! Contact inside the large step: a smooth barrier on each near node's
//! distance to each body (Li et al. 2020, *Incremental Potential
//! Contact*), the bodies at their poses at the step's end, where Newton
//! starts a node whose move would cross a body, and the longest fraction
//! of a Newton step that keeps every node outside (continuous collision
//! detection).
//!
//! ```text
//! B(x) = κ·Σ_(node, body) b(d)      b(d) = −(d − d̂)²·ln(d/d̂)  for 0 < d < d̂,  0 beyond
//! b'(d) = (d̂ − d)·(2 ln(d/d̂) − d̂/d + 1)      b''(d) = (d̂/d + 2)·d̂/d − 2 ln(d/d̂) − 3
//! ```
//!
//! `d` the distance from the node to the body's surface, `d̂` the gap
//! within which the barrier acts, `κ` its stiffness (N/m). `B` is C² at
//! `d̂` and infinite at `d = 0`: Newton sees the contact's curvature before
//! a node arrives, and no iterate reaches a surface (the line search is
//! cut to 0.9 of the first time any node would). The force on a node is
//! `−κ·b'(d)·n` (`n` the outward normal), its stiffness `κ·b''(d)·n⊗n`
//! (the curvature term `κ·b'·∇²d` is negative for a convex body and
//! dropped, IPC's projection to a positive semi-definite Hessian).

use super::start::Start;
use crate::contact::ContactBody;
use glam::DVec3;

/// IPC's barrier `b(d)` and its first two derivatives for the gap `dhat`
/// (m): `[b, b', b'']` in m², m, 1 (zero at and beyond `dhat`, `b = ∞` at
/// and below zero).
#[inline]
pub(super) fn barrier(d: f64, dhat: f64) -> [f64; 3] {
    if d >= dhat {
        return [0.0; 3];
    }
    if d <= 0.0 {
        return [f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY];
    }
    let ln = (d / dhat).ln();
    let u = dhat - d;
    let q = dhat / d;
    [
        -u * u * ln,
        u * (2.0 * ln - q + 1.0),
        (q + 2.0) * q - 2.0 * ln - 3.0,
    ]
}

/// A body placed: its rotation, translation and world box.
pub(super) type Placed = (glam::DQuat, DVec3, (DVec3, DVec3));

/// One node within the barrier's gap of one body.
#[derive(Clone, Copy, Debug)]
pub(super) struct Touch {
    /// The body's index.
    pub(super) body: usize,
    /// Its surface point nearest the node (world), m.
    pub(super) surface: DVec3,
    /// The body's outward normal there.
    pub(super) normal: DVec3,
    /// The node's distance to it, m (≤ 0: inside, which no iterate is).
    pub(super) distance: f64,
}

/// Contact inside the solve: each body at its pose at the step's end, and
/// the barrier on the nodes within `d̂` of one (frictionless). Convex for
/// convex shapes once projected (module docs), so the line search's
/// argument holds.
pub(super) struct Barrier<'a> {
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
    /// d̂, m.
    pub(super) gap: f64,
    /// Per body, its world box at the end pose.
    boxes: Vec<(DVec3, DVec3)>,
    /// Per body, where it is at the step's start.
    at_start: Vec<Placed>,
    /// The nodes in contact at the step's start with a body that has
    /// friction, their friction frozen for the step.
    pub(super) slips: Vec<Slip>,
    /// The slip `ε = ε_v·Δt` below which friction is static, m.
    slip_threshold: f64,
}

/// A node in contact with a body at the step's start, with IPC's lagged
/// friction: its normal and its normal force frozen for the step (Li et
/// al. 2020, §5), so that friction is a potential of the end positions,
///
/// ```text
/// D = μλ·f₀(|u|)      u = (I − n⊗n)·[(x − x⁰) − (s − s⁰)]
/// f₀(y) = −y³/(3ε²) + y²/ε + ε/3  (y < ε),  y  (y ≥ ε)
/// ```
///
/// (`s` the body's material point under the node, `λ` the barrier's
/// normal force at the start): Coulomb's `μλ` against any slip past `ε`,
/// a stiff spring `2μλ/ε` below it, static friction.
#[derive(Clone, Copy, Debug)]
pub(super) struct Slip {
    /// The node.
    pub(super) node: u32,
    /// The body's index.
    pub(super) body: usize,
    /// The contact point in the body's frame (from its frame's origin), m.
    local: DVec3,
    /// Where that point is at the step's start (world), m.
    start_point: DVec3,
    /// Where the node is at the step's start, m.
    node_start: DVec3,
    /// The normal, frozen.
    pub(super) normal: DVec3,
    /// `μλ`, N.
    limit: f64,
}

/// A slip's state at some positions: the body's material point under the
/// node, the tangential slip `u`, and `[μλ·f₀, μλ·f₁/|u|]` (J, N/m).
#[derive(Clone, Copy, Debug)]
pub(super) struct SlipState {
    /// The body's material point (world), m.
    pub(super) point: DVec3,
    /// The tangential slip over the step, m.
    pub(super) slip: DVec3,
    /// The friction energy, J.
    pub(super) energy: f64,
    /// `μλ·f₁(|u|)/|u|`, N/m: the friction force is `−this·u`, its
    /// stiffness (projected) `this·(I − n⊗n)`.
    pub(super) stiffness: f64,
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

/// The barrier's stiffness κ (N/m) for a step `dt` (s) and gap `gap` (m):
/// the load the contact may have to carry, `F = |g|·(m_sheet + Σ M) +
/// Σ M·|v|/Δt` (the sheet's and the implicit bodies' weight, and the
/// momentum of the bodies over the step; a prescribed body's speed
/// against the sheet's mass), over `d̂`, so that one node carrying all of
/// it rests at about 0.6 `d̂` (`|b'(d)| = d̂` there) and a node carrying its
/// share rests near `d̂`. The log barrier holds any load at some distance
/// above zero; κ sets how far, and how much energy a node that starts
/// close to a body holds.
fn barrier_stiffness(
    bodies: &[ContactBody],
    movers: &[Mover],
    start: &Start,
    dt: f64,
    gap: f64,
) -> f64 {
    let sheet: f64 = start
        .mass
        .iter()
        .zip(&start.free)
        .filter(|(_, free)| **free)
        .map(|(m, _)| m)
        .sum();
    let g = start.g.length();
    let mut load = g * sheet;
    for m in movers {
        load += m.mass * (g + bodies[m.body].linvel.length() / dt);
    }
    for b in bodies.iter().filter(|b| b.inv_mass == DVec3::ZERO) {
        load += sheet * b.linvel.length() / dt;
    }
    load.max(f64::MIN_POSITIVE) / gap
}

/// The distance from `x` to the box `(lo, hi)`, m (zero inside).
fn box_distance(x: DVec3, (lo, hi): (DVec3, DVec3)) -> f64 {
    (lo - x).max(x - hi).max(DVec3::ZERO).length()
}

impl<'a> Barrier<'a> {
    /// The barrier of a step `dt` from `start`: the bodies where they
    /// will be at its end, and the free nodes that may reach them (moving
    /// at their start velocity under gravity, within half the shortest
    /// link `shortest`); `None` without bodies. `gap` is d̂, m; the
    /// stiffness κ is [`barrier_stiffness`]'s.
    pub(super) fn near(
        bodies: &'a [ContactBody],
        start: &Start,
        dt: f64,
        shortest: f64,
        gap: f64,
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
                let reach =
                    DVec3::splat(dt * v0[i].length() + dt2 * g.length() + 0.5 * shortest + gap);
                (x0[i] + reach).cmpge(lo).all() && (x0[i] - reach).cmple(hi).all()
            })
            .map(|i| i as u32)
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
        let stiffness = barrier_stiffness(bodies, &movers, start, dt, gap);
        let at_start = bodies
            .iter()
            .map(|b| {
                let bx = b.world_aabb(b.rotation, b.translation);
                (b.rotation, b.translation, bx)
            })
            .collect();
        let mut barrier = Barrier {
            bodies,
            boxes,
            at_start,
            poses,
            implicit,
            movers,
            n: x0.len(),
            nodes,
            stiffness,
            gap,
            slips: Vec::new(),
            // IPC's ε_v: 10⁻³ of the scene's size a second; d̂ is that size's 10⁻³
            slip_threshold: gap * dt,
        };
        barrier.slips = barrier.slips_at_start(x0);
        Some(barrier)
    }

    /// Moves Newton's start `x` (nodes, then the implicit bodies' slots)
    /// of a node whose move from `x0` would carry it through a body back
    /// to `x0`, and of a node then inside a body (one moved onto it) out
    /// to half the gap above its surface: every iterate is outside.
    pub(super) fn start_outside(&self, x0: &[DVec3], x: &mut [DVec3]) {
        // (the bodies' slots stay as they are: placed once)
        let placed = self.placed(x);
        for &i in &self.nodes {
            let i = i as usize;
            if self
                .bodies
                .iter()
                .any(|b| b.first_inside(x0[i], x[i]).is_some())
            {
                x[i] = x0[i];
            }
            for (k, &(r, t, bx)) in placed.iter().enumerate() {
                if box_distance(x[i], bx) > 0.0 {
                    continue;
                }
                let Some(s) = self.bodies[k].nearest_surface(x[i], r, t) else {
                    continue;
                };
                let out = s.point - x[i];
                if !s.is_inside && out.length() >= 1e-3 * self.gap {
                    continue;
                }
                // inside, or on the surface: out along the surface normal
                // (on it, away from the body's box centre)
                let normal = if s.is_inside && out.length() > 0.0 {
                    out.normalize()
                } else if out.length() > 0.0 {
                    -out.normalize()
                } else {
                    (x[i] - 0.5 * (bx.0 + bx.1))
                        .try_normalize()
                        .unwrap_or(DVec3::Z)
                };
                x[i] = s.point + 0.5 * self.gap * normal;
            }
        }
    }

    /// Each body where the iterate `all` has it (see [`Self::pose`]), for
    /// [`Self::touches`] and [`Self::slip_state`]: placed once an
    /// iterate, not once a node.
    pub(super) fn placed(&self, all: &[DVec3]) -> Vec<Placed> {
        (0..self.bodies.len()).map(|k| self.pose(k, all)).collect()
    }

    /// Calls `f` with each body within the gap of the point `y`, the
    /// bodies where `placed` has them (a body whose box is farther than
    /// the gap is not queried).
    #[inline]
    pub(super) fn touches(&self, y: DVec3, placed: &[Placed], mut f: impl FnMut(Touch)) {
        for (k, &(r, t, bx)) in placed.iter().enumerate() {
            if box_distance(y, bx) >= self.gap {
                continue;
            }
            let Some(s) = self.bodies[k].nearest_surface(y, r, t) else {
                continue;
            };
            let to = y - s.point;
            let d = to.length();
            if s.is_inside {
                f(Touch {
                    body: k,
                    surface: s.point,
                    normal: if d > 0.0 { -to / d } else { DVec3::Z },
                    distance: -d,
                });
            } else if d < self.gap && d > 0.0 {
                f(Touch {
                    body: k,
                    surface: s.point,
                    normal: to / d,
                    distance: d,
                });
            }
        }
    }

    /// `[κ·b, −κ·b', κ·b'']` of `touch`: its energy (J), the force on the
    /// node along the normal (N) and the stiffness (N/m). Energy infinite
    /// for a node inside (the line search then refuses the iterate); the
    /// force and stiffness there those at a millionth of the gap, finite.
    #[inline]
    pub(super) fn of(&self, touch: &Touch) -> [f64; 3] {
        let floor = 1e-6 * self.gap;
        let [b, mut b1, mut b2] = barrier(touch.distance, self.gap);
        if touch.distance < floor {
            [_, b1, b2] = barrier(floor, self.gap);
        }
        [
            self.stiffness * b,
            -self.stiffness * b1,
            self.stiffness * b2,
        ]
    }

    /// The longest fraction (at most 1) of the Newton step from `x` that
    /// keeps every node outside every body: 0.9 of the first time a node
    /// would reach a surface, by a ray cast against a body whose motion is
    /// prescribed and by conservative advancement (additive CCD) against
    /// an implicit body, which moves with the step. `step_of(i)` is node
    /// `i`'s Newton step (`None`: constrained), and implicit body `j`'s
    /// centre's and rotation's at `i = n + 2j`, `n + 2j + 1`.
    pub(super) fn longest_step(
        &self,
        x: &[DVec3],
        step_of: impl Fn(usize) -> Option<DVec3>,
    ) -> f64 {
        let mut top = 1.0f64;
        let placed = if self.movers.is_empty() {
            Vec::new()
        } else {
            self.placed(x)
        };
        for &i in &self.nodes {
            let i = i as usize;
            let Some(step) = step_of(i) else {
                continue;
            };
            for k in 0..self.bodies.len() {
                let t = match self.implicit[k] {
                    None => self.ray_time(k, x[i], step, top),
                    Some(j) => {
                        let dc = step_of(self.n + 2 * j).unwrap_or(DVec3::ZERO);
                        let dth = step_of(self.n + 2 * j + 1).unwrap_or(DVec3::ZERO);
                        self.advance_time(k, j, x, i, step, (dc, dth), placed[k].2, top)
                    }
                };
                if let Some(t) = t {
                    top = top.min(0.9 * t);
                }
            }
        }
        top
    }

    /// When the node at `y` moving by `step` reaches prescribed body `k`'s
    /// surface, before `top`.
    fn ray_time(&self, k: usize, y: DVec3, step: DVec3, top: f64) -> Option<f64> {
        let (r, t) = self.poses[k];
        let reach = top * step.length();
        if box_distance(y, self.boxes[k]) > reach {
            return None;
        }
        let b = &self.bodies[k];
        (0..b.shapes.len())
            .filter_map(|s| {
                let (rs, ts) = b.shape_pose(s, r, t);
                let inv = rs.inverse();
                b.shapes[s]
                    .shape
                    .cast_local_ray(inv * (y - ts), inv * step, top)
            })
            .reduce(f64::min)
    }

    /// When node `i` of `x`, moving by `step` while implicit body `j`
    /// (body `k`) moves by `(δc, δθ)`, first comes within a tenth of its
    /// distance now of the body, before `top`: conservative advancement
    /// on the distance, which the relative motion changes at most at
    /// `|δx − δc| + |δθ|·ρ` (ρ the node's greatest distance from the
    /// centre, with a half more for the rotation vector's bend). `bx` is
    /// the body's box at `x`.
    #[allow(clippy::too_many_arguments)]
    fn advance_time(
        &self,
        k: usize,
        j: usize,
        x: &[DVec3],
        i: usize,
        step: DVec3,
        (dc, dth): (DVec3, DVec3),
        bx: (DVec3, DVec3),
        top: f64,
    ) -> Option<f64> {
        let (c, theta) = (x[self.n + 2 * j], x[self.n + 2 * j + 1]);
        let relative = (step - dc).length();
        let rho = (x[i] - c).length() + relative;
        let rate = relative + 1.5 * dth.length() * rho;
        if rate == 0.0 {
            return None;
        }
        let distance_at = |t: f64| {
            let (r, tr) = self.pose_from(j, c + t * dc, theta + t * dth);
            let y = x[i] + t * step;
            let s = self.bodies[k].nearest_surface(y, r, tr)?;
            Some(if s.is_inside {
                0.0
            } else {
                (y - s.point).length()
            })
        };
        if box_distance(x[i], bx) > top * rate {
            return None;
        }
        let d0 = distance_at(0.0)?;
        let goal = 0.1 * d0;
        let (mut t, mut d) = (0.0, d0);
        for _ in 0..64 {
            let advance = (d - goal) / rate;
            if t + advance >= top {
                return None;
            }
            t += advance;
            d = distance_at(t)?;
            if d - goal <= 1e-3 * (d0 - goal) {
                break;
            }
        }
        Some(t / 0.9)
    }

    /// The barrier's impulses over a step `dt` at the end positions `x`:
    /// per node within the gap of a body, the body's index, the surface
    /// point and the impulse on the body, N·s.
    pub(super) fn impulses(&self, x: &[DVec3], dt: f64) -> Vec<(usize, DVec3, DVec3)> {
        let mut pushes = Vec::new();
        let placed = self.placed(x);
        for &i in &self.nodes {
            self.touches(x[i as usize], &placed, |t| {
                let [_, force, _] = self.of(&t);
                pushes.push((t.body, t.surface, -dt * force * t.normal));
            });
        }
        pushes
    }

    /// The nodes of `x0` within the gap of a body with friction where the
    /// body starts, and their frozen normal force `λ = −κ·b'(d)`.
    fn slips_at_start(&self, x0: &[DVec3]) -> Vec<Slip> {
        let mut slips = Vec::new();
        if self.bodies.iter().all(|b| b.friction <= 0.0) {
            return slips;
        }
        for &i in &self.nodes {
            self.touches(x0[i as usize], &self.at_start, |t| {
                let b = &self.bodies[t.body];
                if t.distance <= 0.0 || b.friction <= 0.0 {
                    return;
                }
                let [_, push, _] = self.of(&t);
                slips.push(Slip {
                    node: i,
                    body: t.body,
                    local: b.rotation.inverse() * (t.surface - b.translation),
                    start_point: t.surface,
                    node_start: x0[i as usize],
                    normal: t.normal,
                    limit: b.friction * push,
                });
            });
        }
        slips
    }

    /// Takes each slip's normal and normal force `λ` again at the iterate
    /// `x` (a node no longer within the gap of its body has none) if `μλ`
    /// changes there by more than `threshold` of the largest `μλ` before;
    /// returns whether it did (else the slips are as they were, those the
    /// solve at `x` had).
    pub(super) fn update_slips(&mut self, x: &[DVec3], threshold: f64) -> bool {
        let before = self.slips.iter().map(|c| c.limit).fold(0.0, f64::max);
        if before == 0.0 {
            return false;
        }
        let mut change = 0.0f64;
        let mut updated = self.slips.clone();
        let placed = self.placed(x);
        for c in &mut updated {
            let mu = self.bodies[c.body].friction;
            let (mut limit, mut normal) = (0.0, c.normal);
            self.touches(x[c.node as usize], &placed, |t| {
                if t.body == c.body {
                    limit = mu * self.of(&t)[1];
                    normal = t.normal;
                }
            });
            change = change.max((limit - c.limit).abs());
            c.limit = limit;
            c.normal = normal;
        }
        if change <= threshold * before {
            return false;
        }
        self.slips = updated;
        true
    }

    /// Slip `c`'s state with the nodes where the iterate `all` has them
    /// and the bodies where `placed` has them.
    #[inline]
    pub(super) fn slip_state(&self, c: &Slip, all: &[DVec3], placed: &[Placed]) -> SlipState {
        let (r, t, _) = placed[c.body];
        let point = r * c.local + t;
        let moved = (all[c.node as usize] - c.node_start) - (point - c.start_point);
        let slip = moved - c.normal * c.normal.dot(moved);
        let (y, eps) = (slip.length(), self.slip_threshold);
        let (f0, f1_over_y) = if y < eps {
            (
                -y * y * y / (3.0 * eps * eps) + y * y / eps + eps / 3.0,
                -y / (eps * eps) + 2.0 / eps,
            )
        } else {
            (y, 1.0 / y)
        };
        SlipState {
            point,
            slip,
            energy: c.limit * f0,
            stiffness: c.limit * f1_over_y,
        }
    }

    /// The friction's energy at `x`, J.
    pub(super) fn friction_energy(&self, x: &[DVec3]) -> f64 {
        let placed = self.placed(x);
        self.slips
            .iter()
            .map(|c| self.slip_state(c, x, &placed).energy)
            .sum()
    }

    /// What friction dissipates over the step to `x`, `Σ μλ·f₁(|u|)·|u|`, J.
    pub(super) fn friction_work(&self, x: &[DVec3]) -> f64 {
        let placed = self.placed(x);
        self.slips
            .iter()
            .map(|c| {
                let s = self.slip_state(c, x, &placed);
                s.stiffness * s.slip.length_squared()
            })
            .sum()
    }

    /// The friction's impulses over a step `dt` at the end positions `x`:
    /// per slip, the body's index, its material point and the impulse on
    /// the body, N·s.
    pub(super) fn friction_impulses(&self, x: &[DVec3], dt: f64) -> Vec<(usize, DVec3, DVec3)> {
        let placed = self.placed(x);
        self.slips
            .iter()
            .map(|c| {
                let s = self.slip_state(c, x, &placed);
                (c.body, s.point, dt * s.stiffness * s.slip)
            })
            .collect()
    }

    /// The bodies.
    pub(super) fn bodies(&self) -> &'a [ContactBody] {
        self.bodies
    }

    /// Implicit body `j`'s pose `(rotation, translation)` at the centre
    /// `c` and rotation `θ`.
    #[inline]
    fn pose_from(&self, j: usize, c: DVec3, theta: DVec3) -> (glam::DQuat, DVec3) {
        let m = &self.movers[j];
        let r = (glam::DQuat::from_scaled_axis(theta) * m.rotation).normalize();
        (r, c + r * m.origin)
    }

    /// Body `k`'s pose `(rotation, translation)` in the iterate `all` (the
    /// nodes and, after them, the implicit bodies' centres and rotations),
    /// and its box there (a prescribed body's, at its end pose, cached).
    #[inline]
    pub(super) fn pose(&self, k: usize, all: &[DVec3]) -> (glam::DQuat, DVec3, (DVec3, DVec3)) {
        match self.implicit[k] {
            Some(j) => {
                let (r, t) = self.pose_from(j, all[self.n + 2 * j], all[self.n + 2 * j + 1]);
                (r, t, self.bodies[k].world_aabb(r, t))
            }
            None => (self.poses[k].0, self.poses[k].1, self.boxes[k]),
        }
    }

    /// Implicit body `j`'s centre of mass in the iterate `all`, m.
    pub(super) fn centre(&self, j: usize, all: &[DVec3]) -> DVec3 {
        all[self.n + 2 * j]
    }

    /// The barrier's energy at `x` with the bodies where they start, J. A
    /// node that starts on or inside a body (a scene set up touching, or a
    /// body rapier moved differently from its predicted pose) holds none:
    /// Newton starts it half the gap out, a correction of its position,
    /// and what the barrier holds after is booked as the contact's.
    pub(super) fn energy_at_start(&self, x: &[DVec3]) -> f64 {
        self.energy_with(x, &self.at_start, true)
    }

    /// The barrier's energy at `x`, J (infinite if a node is inside).
    pub(super) fn energy(&self, x: &[DVec3]) -> f64 {
        self.energy_with(x, &self.placed(x), false)
    }

    /// The barrier's energy of the nodes of `x` with the bodies where
    /// `placed` has them, J: a node on or inside a body holds none with
    /// `skip_inside` ([`Self::energy_at_start`]), an infinite energy
    /// without.
    fn energy_with(&self, x: &[DVec3], placed: &[Placed], skip_inside: bool) -> f64 {
        let mut energy = 0.0;
        for &i in &self.nodes {
            self.touches(x[i as usize], placed, |t| {
                if !(skip_inside && t.distance <= 0.0) {
                    energy += self.of(&t)[0];
                }
            });
        }
        energy
    }
}

#[cfg(test)]
mod tests {
    use super::barrier;

    /// `b` is C² at `d̂` (zero with both derivatives) and its derivatives
    /// are the formulas' (central differences, to 1e-6 relative).
    #[test]
    fn the_barrier_s_derivatives_are_its_own() {
        let dhat = 1e-4;
        let [b, b1, b2] = barrier(dhat * (1.0 - 1e-12), dhat);
        assert!(
            b.abs() < 1e-30 && b1.abs() < 1e-18 && b2.abs() < 1e-9,
            "{b} {b1} {b2}"
        );
        for d in [1e-7, 1e-6, 1e-5, 5e-5, 9e-5] {
            let h = 1e-6 * d;
            let [b, b1, b2] = barrier(d, dhat);
            let [bp, b1p, _] = barrier(d + h, dhat);
            let [bm, b1m, _] = barrier(d - h, dhat);
            let fd1 = (bp - bm) / (2.0 * h);
            let fd2 = (b1p - b1m) / (2.0 * h);
            assert!(b > 0.0 && b1 < 0.0 && b2 > 0.0, "d {d}: {b} {b1} {b2}");
            assert!(
                (fd1 - b1).abs() < 1e-6 * b1.abs(),
                "d {d}: b' {b1} against {fd1}"
            );
            assert!(
                (fd2 - b2).abs() < 1e-6 * b2.abs(),
                "d {d}: b'' {b2} against {fd2}"
            );
        }
        assert_eq!(barrier(0.0, dhat)[0], f64::INFINITY);
        assert_eq!(barrier(2.0 * dhat, dhat), [0.0; 3]);
    }
}
