//! The predictor–corrector projection (MODEL.md §4).
//!
//! For one body and one step `Δt`, with node velocities `v_i` already kicked
//! to the half step and the body at velocities `(V₀, Ω₀)`:
//!
//! ```text
//! x*_i  = x_i + Δt·v_i                       predicted node positions
//! repeat k = 0, 1, …                         (V_0 = V₀, Ω_0 = Ω₀)
//!   P_k   = pose of the body after Δt at (V_k, Ω_k)
//!   q_i   = closest surface point of P_k to x*_i, for every x*_i inside P_k
//!   J_i   = m_i·(q_i − x*_i)/Δt              impulse that puts node i on the surface
//!   V_k+1 = V₀ − M⁻¹·Σ J_i
//!   Ω_k+1 = Ω₀ − I⁻¹·Σ (x_i − c) × J_i       (x_i, c: node and centre of mass at the start)
//! until |ΔV| + |ΔΩ|·extent ≤ tol·(|V₀| + |Ω₀|·extent)   (Newton with a line search once this stalls)
//! v_i += J_i/m_i ;  the body keeps (V, Ω) and books the impulse −Σ J_i
//! ```
//!
//! Momentum and angular momentum are conserved by construction: the body
//! takes exactly the opposite of what the nodes take, at the point where the
//! node takes it (its position at the start of the step, where its velocity
//! changes). With friction `μ` (off by default), a projected node's
//! velocity relative to the body's surface point loses its tangential part,
//! up to `μ` times the normal velocity change (Coulomb). The fixed-point map contracts by about
//! `Σm_i/M` per iteration (0.01 for the paper's sphere), and diverges past
//! 1: once an iteration contracts the residual by less than 0.05 the
//! solve switches to Newton on the residual `R(ξ) = ξ − ξ₀ + W⁻¹·Σ H·J(ξ)`
//! (Jacobian `1 + W⁻¹·Σ m·h·gᵀ`, a backtracking line search on `|R|`),
//! which converges for bodies far lighter than the nodes. The energy the
//! projection removes is booked from the actual velocity changes `Δu` of
//! nodes and bodies: `J·(u + Δu/2)`, `u` the velocity before the step's
//! first kick (see [`crate::ledger`] for why). Fixed nodes take no part in
//! contact.
//!
//! Only nodes whose predicted position lies in the body's swept, expanded
//! AABB are tested: a sheet far from every body costs one AABB test a node.
//! A body of several shapes projects a node onto the first shape it is
//! inside.

use super::Candidate;
use super::ContactBody;
use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};

/// How much heavier than the body a fixed or attached node acts in contact:
/// the body is stopped by it to `1/FIXED_MASS_RATIO` of its step's travel
/// (larger ratios leave Newton on the body's twist with roundoff amplified
/// past its tolerance).
const FIXED_MASS_RATIO: f64 = 1e3;

/// The contraction (residual over the last residual) above which the
/// projection leaves the plain fixed point for Newton on the body's twist.
const NEWTON_SWITCH: f64 = 0.05;

/// The smallest fraction of a Newton step the line search tries before it
/// accepts the step anyway.
const MIN_LINE_STEP: f64 = 1.0 / 1024.0;

/// How far the body's twist may move from its start, in multiples of the
/// speeds in play (the body's `|V₀| + |Ω₀|·extent` and the fastest node
/// near it): an inelastic capture changes a body's velocity by less than
/// the relative speeds, so the iteration never looks further.
const TWIST_BOUND: f64 = 4.0;

/// The energy a projection may create, relative to the kinetic energy in
/// play, before the step fails ([`ContactReport::energy_gained`]).
const ENERGY_GAIN_TOLERANCE: f64 = 2e-2;

/// Settings of the projection iteration.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ContactParameters {
    /// Relative tolerance on the body's velocity between two iterations,
    /// dimensionless (default: `1e-12`).
    pub tolerance: f64,
    /// Iteration cap per body and step (default: `50`). Reaching it is
    /// reported in [`ContactReport::cap_hits`], and the last iterate is used.
    pub max_iterations: u32,
    /// Test only the nodes in each body's swept AABB (default: `true`).
    /// Off, every free node is projected against every body: the same
    /// result, slower (for measuring what the filter saves).
    pub aabb_filter: bool,
}

impl Default for ContactParameters {
    fn default() -> Self {
        Self {
            tolerance: 1e-12,
            max_iterations: 50,
            aabb_filter: true,
        }
    }
}

/// What the contact stage did in one step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactReport {
    /// Largest number of iterations any body needed.
    pub iterations: u32,
    /// Number of bodies whose iteration reached the cap without converging.
    pub cap_hits: u32,
    /// Nodes projected, over all bodies.
    pub nodes_in_contact: u32,
    /// Kinetic energy removed by the projection (nodes and bodies), J.
    pub dissipated: f64,
    /// Work done on the nodes by immovable (kinematic or fixed) bodies, J.
    pub external_work: f64,
    /// The impulse the supports gave their fixed and attached nodes against
    /// the bodies, N·s.
    pub support_impulse: DVec3,
    /// The work the supports did on their moving (attached) nodes against
    /// the bodies, J.
    pub support_work: f64,
    /// The largest kinetic energy one body's projection created in the
    /// step past 2 % of the energy in play, J (0 when none did: a capture
    /// dissipates; what a step books below zero within that is the
    /// half-step booking's give and take). Not 0 fails the run.
    pub energy_gained: f64,
    /// The centre of mass, at the step's start, of the body whose
    /// projection created [`Self::energy_gained`], m.
    pub energy_gained_at: DVec3,
    /// A node a body's surface swept past within the step without either end
    /// of the node's path being inside it (the first such node), if any.
    pub tunnelled: Option<u32>,
}

/// Scratch memory of the projection (no allocation per step once warm).
#[derive(Clone, Debug, Default)]
pub(crate) struct ContactSolver {
    /// The candidates in the body being solved's box.
    near: Vec<u32>,
    correction: Vec<DVec3>,
    inside: Vec<bool>,
    /// The candidates projected, body after body.
    hits: Vec<u32>,
    /// The body that projected each of `hits`.
    hit_bodies: Vec<u32>,
    /// World pose (rotation, its inverse, translation) of each shape of the
    /// body being solved, at the current iterate.
    shape_poses: Vec<(DQuat, DQuat, DVec3)>,
}

impl ContactSolver {
    /// Projects the candidate nodes out of every body over the step `dt`
    /// (s), updating their predicted positions and velocities and the
    /// bodies' velocities and impulses. Bodies are treated one after the
    /// other (Gauss–Seidel): a node one body projected is where that body
    /// left it for the next.
    ///
    /// The candidates' velocities are half-step velocities: they were
    /// kicked by `candidate.kick` since the last integer time. The energy
    /// booked as dissipated refers to the velocities before that kick,
    /// `J·(v^n + J/2m)` per node (see [`crate::ledger`]), which keeps the
    /// ledger exact for a node riding on a body.
    pub fn solve(
        &mut self,
        candidates: &mut [Candidate],
        bodies: &mut [ContactBody],
        dt: f64,
        params: &ContactParameters,
    ) -> ContactReport {
        let mut report = ContactReport::default();
        self.hits.clear();
        self.hit_bodies.clear();
        for (k, body) in bodies.iter_mut().enumerate() {
            body.nodes_in_contact = 0;
            self.solve_body(candidates, body, dt, params, &mut report);
            self.hit_bodies.resize(self.hits.len(), k as u32);
        }
        report
    }

    /// The candidates (indices into the list given to [`Self::solve`]) the
    /// last solve projected, in order (a node touching two bodies appears
    /// twice).
    pub fn hits(&self) -> &[u32] {
        &self.hits
    }

    /// The body (its index in the list given to [`Self::solve`]) that
    /// projected each of [`Self::hits`].
    pub fn hit_bodies(&self) -> &[u32] {
        &self.hit_bodies
    }

    /// One body's projection (module docs), as phases: the nodes and
    /// speeds in play, the twist's iteration, the nodes moved onto the
    /// surface, the tunnelling check, and the body's side booked.
    fn solve_body(
        &mut self,
        candidates: &mut [Candidate],
        body: &mut ContactBody,
        dt: f64,
        params: &ContactParameters,
        report: &mut ContactReport,
    ) {
        if body.shapes.is_empty() {
            return;
        }
        let Some(play) = self.in_play(candidates, body, dt, params) else {
            return;
        };
        let twist = self.iterate(candidates, body, dt, params, &play);
        if !twist.converged {
            report.cap_hits += 1;
        }
        report.iterations = report.iterations.max(twist.iterations);
        let applied = self.apply(candidates, dt, &play, &twist, report);
        self.find_tunnelled(candidates, body, dt, &twist, report);
        book_body(body, &play, &twist, &applied, report);
    }

    /// The candidates near `body` (in its swept box, or all with the
    /// filter off) and the speeds, energy and mass in play; `None` when
    /// no candidate is near.
    fn in_play(
        &mut self,
        candidates: &[Candidate],
        body: &ContactBody,
        dt: f64,
        params: &ContactParameters,
    ) -> Option<InPlay> {
        let (v0, w0) = (body.linvel, body.angvel);
        let (lo_now, hi_now) = body.world_aabb(body.rotation, body.translation);
        let extent = 0.5 * (hi_now - lo_now).length();
        let speed_scale = v0.length() + w0.length() * extent;
        let (box_lo, box_hi) = body.swept_box(dt);
        let (lo, hi) = if params.aabb_filter {
            (box_lo, box_hi)
        } else {
            (DVec3::splat(f64::NEG_INFINITY), DVec3::splat(f64::INFINITY))
        };
        // A fixed or attached node is an immovable point: a body that meets
        // it is pushed off it as by a node of `FIXED_MASS_RATIO` times the
        // body's mass. An immovable body cannot be pushed off: it skips them.
        let inv_inertia_max = body
            .inv_inertia
            .abs()
            .to_cols_array()
            .into_iter()
            .fold(0.0, f64::max);
        let inv_scale = body
            .inv_mass
            .max_element()
            .max(inv_inertia_max * extent * extent);
        let fixed_mass = FIXED_MASS_RATIO / inv_scale;
        self.near.clear();
        for (k, c) in candidates.iter().enumerate() {
            if c.predicted.cmpge(lo).all()
                && c.predicted.cmple(hi).all()
                && (!c.fixed || inv_scale > 0.0)
            {
                self.near.push(k as u32);
            }
        }
        if self.near.is_empty() {
            return None;
        }
        // The speeds, energy and mass in play: the nodes in the body's swept
        // box, whether or not the box filter is on (the same solve either way).
        let (mut node_speed, mut node_energy, mut near_mass) = (0.0_f64, 0.0, 0.0);
        for &k in &self.near {
            let c = &candidates[k as usize];
            if !(c.predicted.cmpge(box_lo).all() && c.predicted.cmple(box_hi).all()) {
                continue;
            }
            near_mass += if c.fixed { fixed_mass } else { c.mass };
            if !c.fixed {
                node_speed = node_speed.max(c.velocity.length());
                node_energy += 0.5 * c.mass * c.velocity.length_squared();
            }
        }
        Some(InPlay {
            v0,
            w0,
            com0: body.center_of_mass,
            extent,
            speed_scale,
            fixed_mass,
            inv_scale,
            near_mass,
            energy_scale: body.kinetic_energy() + node_energy,
            bound: TWIST_BOUND * (speed_scale + node_speed),
        })
    }

    /// The body's twist `(V, Ω)` at the step's end: the plain fixed point
    /// first: it contracts by about `Σm/M`, so a body much heavier than
    /// the nodes it meets converges in a few cheap iterations. Newton (and
    /// its Jacobian) is switched on once an iteration contracts the
    /// residual by less than `NEWTON_SWITCH`. Nodes heavier than the body
    /// (fixed ones act 1000× heavier) make the fixed point diverge from
    /// its first step: Newton at once. Leaves each near node's correction
    /// and whether it is inside at the last iterate.
    fn iterate(
        &mut self,
        candidates: &[Candidate],
        body: &ContactBody,
        dt: f64,
        params: &ContactParameters,
        play: &InPlay,
    ) -> Twist {
        let n = self.near.len();
        let (v0, w0, extent) = (play.v0, play.w0, play.extent);
        self.correction.clear();
        self.correction.resize(n, DVec3::ZERO);
        self.inside.clear();
        self.inside.resize(n, false);
        let (mut vk, mut wk) = (v0, w0);
        let mut converged = false;
        let mut iterations = 0;
        let (mut j_lin, mut j_ang) = (DVec3::ZERO, DVec3::ZERO);
        let mut last_residual = f64::INFINITY;
        let (mut best, mut stalled) = (f64::INFINITY, 0);
        // The line search: the last accepted twist and its Newton
        // direction, and the fraction of that direction being tried.
        let mut accepted: Option<(DVec3, DVec3, [DVec3; 2])> = None;
        let mut alpha = 1.0;
        let mut newton = play.near_mass * play.inv_scale > 0.5;
        while iterations < params.max_iterations {
            iterations += 1;
            // Σ m·h·gᵀ: how the impulses change with the body's twist.
            let mut jacobian = [[0.0; 6]; 6];
            (j_lin, j_ang) = self.impulses_at(
                candidates,
                body,
                dt,
                play,
                (vk, wk),
                newton.then_some(&mut jacobian),
            );
            // The fixed point of the projection: ξ = ξ0 − W⁻¹·Σ H·J(ξ).
            let v_next = v0 - body.inv_mass * j_lin;
            let w_next = w0 - body.inv_inertia * j_ang;
            let residual = [v_next - vk, w_next - wk];
            let norm = residual[0].length() + residual[1].length() * extent;
            // A node that enters or leaves the set at the converged twist
            // lies on the surface: it changes the impulse by nothing. So
            // converged is the twist to the tolerance, or, once the residual
            // has stopped falling (roundoff: a light body's twist amplifies
            // the nodes' position roundoff by Σm/M), a pose pinned to a
            // billionth of the body's size.
            stalled = if norm < 0.5 * best { 0 } else { stalled + 1 };
            best = best.min(norm);
            if norm <= params.tolerance * play.speed_scale
                || (stalled >= 3 && norm * dt <= 1e-9 * extent)
            {
                (vk, wk) = (v_next, w_next);
                converged = true;
                break;
            }
            // Newton on the residual R(ξ) = ξ − ξ0 + W⁻¹·Σ H·J(ξ), with
            // ∂R/∂ξ = 1 + W⁻¹·Σ m·h·gᵀ: it converges however heavy the
            // captured nodes are against the body (the plain fixed point
            // contracts by about Σm/M, and diverges past 1). R is only
            // piecewise smooth (nodes enter and leave the set), so a full
            // step can jump across a kink and cycle; a backtracking line
            // search on |R| keeps the last accepted twist and halves the
            // step along its direction until |R| falls (Armijo, c = 1e-4).
            if !newton {
                newton = iterations > 1 && norm > NEWTON_SWITCH * last_residual;
                last_residual = norm;
                (vk, wk) = play.within(v_next, w_next);
                continue;
            }
            if let Some((va, wa, da)) = accepted
                && norm > (1.0 - 1e-4 * alpha) * last_residual
                && alpha > MIN_LINE_STEP
            {
                alpha *= 0.5;
                (vk, wk) = play.within(va + alpha * da[0], wa + alpha * da[1]);
                continue;
            }
            last_residual = norm;
            let direction = newton_direction(body, &jacobian, residual);
            accepted = Some((vk, wk, direction));
            alpha = 1.0;
            (vk, wk) = play.within(vk + direction[0], wk + direction[1]);
        }
        Twist {
            linvel: vk,
            angvel: wk,
            j_lin,
            j_ang,
            converged,
            iterations,
        }
    }

    /// The nodes' impulses `(Σ J, Σ (x − c) × J)` with the body at the end
    /// pose of the twist `(vk, wk)`, each near node's correction and
    /// whether it is inside recorded; adds `Σ m·h·gᵀ` to `jacobian` when
    /// given (Newton).
    #[inline]
    fn impulses_at(
        &mut self,
        candidates: &[Candidate],
        body: &ContactBody,
        dt: f64,
        play: &InPlay,
        (vk, wk): (DVec3, DVec3),
        mut jacobian: Option<&mut [[f64; 6]; 6]>,
    ) -> (DVec3, DVec3) {
        let (fixed_mass, com0, mu) = (play.fixed_mass, play.com0, body.friction);
        let (rot, trans, com) = body.predicted_pose(vk, wk, dt);
        // The body's motion back from the predicted pose to the start.
        let back = body.rotation * rot.inverse();
        self.shape_poses.clear();
        self.shape_poses.extend((0..body.shapes.len()).map(|k| {
            let (r, t) = body.shape_pose(k, rot, trans);
            (r, r.inverse(), t)
        }));
        let poses = &self.shape_poses;
        let sphere = match (&body.shapes[..], &poses[..]) {
            ([shape], [(_, _, centre)]) => shape.shape.sphere_radius().map(|r| (*centre, r)),
            _ => None,
        };
        let mut j_lin = DVec3::ZERO;
        let mut j_ang = DVec3::ZERO;
        for (c, &k) in self.near.iter().enumerate() {
            let cand = &candidates[k as usize];
            let xs = cand.predicted;
            let mass = if cand.fixed { fixed_mass } else { cand.mass };
            let mut corr = DVec3::ZERO;
            let mut inside = false;
            // The closest surface point of the first shape the node is in.
            let surface = match sphere {
                Some((centre, radius)) => {
                    let d = xs - centre;
                    let d2 = d.length_squared();
                    (d2 < radius * radius).then(|| {
                        let l = d2.sqrt();
                        centre + radius * if l > 0.0 { d / l } else { DVec3::Z }
                    })
                }
                None => poses.iter().enumerate().find_map(|(s, &(r, r_inv, t))| {
                    let proj = body.shapes[s].shape.project_local_point(r_inv * (xs - t));
                    proj.is_inside.then(|| r * proj.point + t)
                }),
            };
            // A fixed node already inside at the start (a node of finite
            // stand-in mass leaves a residual) is pushed out by what the
            // step adds to its depth below the same face: the surface
            // point and normal carried back to the start pose give its
            // depth there. No deeper than at the start, it takes nothing;
            // so a body resting on fixed nodes stays at rest instead of
            // being shot off by its leftover overlap, and a face that
            // becomes the closest one mid-step pushes only for the
            // motion toward it.
            let surface = surface.and_then(|q| {
                if !cand.fixed {
                    return Some((q, q - xs));
                }
                let depth = (q - xs).length();
                let normal = (q - xs) / depth;
                let start_depth = (back * (q - trans) + body.translation - xs)
                    .dot(back * normal)
                    .max(0.0);
                (depth > start_depth).then(|| (q, (depth - start_depth) * normal))
            });
            if let Some((q, c)) = surface {
                corr = c;
                let depth = corr.length();
                if let Some(jacobian) = jacobian.as_deref_mut()
                    && depth > 0.0
                {
                    let n = corr / depth;
                    let g = [n, (q - com).cross(n)];
                    let h = [n, (cand.start - com0).cross(n)];
                    for (a, ha) in h.iter().enumerate() {
                        for (b, gb) in g.iter().enumerate() {
                            for i in 0..3 {
                                for j in 0..3 {
                                    jacobian[3 * a + i][3 * b + j] += mass * ha[i] * gb[j];
                                }
                            }
                        }
                    }
                }
                if mu > 0.0 && !cand.fixed {
                    corr += dt
                        * friction_change(cand.velocity + corr / dt, q, corr / dt, vk, wk, com, mu);
                }
                inside = true;
            }
            if inside {
                let j = mass / dt * corr;
                j_lin += j;
                j_ang += (cand.start - com0).cross(j);
            }
            self.inside[c] = inside;
            self.correction[c] = corr;
        }
        (j_lin, j_ang)
    }

    /// Applies the converged twist's corrections: free nodes onto the
    /// surface; a fixed node stays and its support takes the impulse.
    fn apply(
        &mut self,
        candidates: &mut [Candidate],
        dt: f64,
        play: &InPlay,
        twist: &Twist,
        report: &mut ContactReport,
    ) -> Applied {
        let (v0, w0, com0) = (play.v0, play.w0, play.com0);
        let (vk, wk) = (twist.linvel, twist.angvel);
        let mut de_nodes = 0.0;
        let mut support_work = 0.0;
        let mut count = 0;
        for (c, &k) in self.near.iter().enumerate() {
            if self.inside[c] {
                let cand = &mut candidates[k as usize];
                if cand.fixed {
                    // The support holds the node on its path against J: it
                    // gives the node −J and works −J·u on it.
                    let j = play.fixed_mass / dt * self.correction[c];
                    cand.impulse = j;
                    report.support_impulse -= j;
                    support_work -= j.dot(cand.velocity);
                } else {
                    let dv = self.correction[c] / dt;
                    let (u, m) = (cand.velocity, cand.mass);
                    let de = 0.5 * m * (2.0 * u + dv).dot(dv) - m * dv.dot(cand.kick);
                    de_nodes += de;
                    let j = m * dv;
                    // The body's work on it at its mean velocities (an
                    // immovable body's are unchanged) less its energy change.
                    cand.dissipated += j.dot(0.5 * (v0 + vk))
                        + (cand.start - com0).cross(j).dot(0.5 * (w0 + wk))
                        - de;
                    cand.impulse = j;
                    cand.velocity = u + dv;
                    cand.predicted += self.correction[c];
                }
                self.hits.push(k);
                count += 1;
            }
        }
        Applied {
            de_nodes,
            support_work,
            count,
        }
    }

    /// A node the body's surface swept past within the step, unseen at
    /// both ends: the step was too long for the body's speed.
    fn find_tunnelled(
        &self,
        candidates: &[Candidate],
        body: &ContactBody,
        dt: f64,
        twist: &Twist,
        report: &mut ContactReport,
    ) {
        let (rot, trans, _) = body.predicted_pose(twist.linvel, twist.angvel, dt);
        for (c, &k) in self.near.iter().enumerate() {
            if !self.inside[c] && report.tunnelled.is_none() {
                let cand = &candidates[k as usize];
                if body.swept_past(cand.start, cand.predicted, (rot, trans)) {
                    report.tunnelled = Some(cand.node);
                }
            }
        }
    }
}

/// One body's solve, before its iteration: the twist it starts from and
/// the scales in play.
struct InPlay {
    /// The body's velocities at the start, m/s and rad/s.
    v0: DVec3,
    w0: DVec3,
    /// Its centre of mass at the start, m.
    com0: DVec3,
    /// Half its box's diagonal, m.
    extent: f64,
    /// `|V₀| + |Ω₀|·extent`, m/s.
    speed_scale: f64,
    /// The mass a fixed or attached node acts with, kg.
    fixed_mass: f64,
    /// The body's largest inverse mass (or inverse inertia over
    /// `extent²`), 1/kg.
    inv_scale: f64,
    /// The nodes' mass in the swept box, kg.
    near_mass: f64,
    /// The kinetic energy in play, J.
    energy_scale: f64,
    /// How far the twist may move, `|ΔV| + |ΔΩ|·extent`, m/s.
    bound: f64,
}

impl InPlay {
    /// The twist pulled back into the ball `|ΔV| + |ΔΩ|·extent ≤ bound`.
    #[inline]
    fn within(&self, v: DVec3, w: DVec3) -> (DVec3, DVec3) {
        let (v0, w0) = (self.v0, self.w0);
        let size = (v - v0).length() + (w - w0).length() * self.extent;
        if size > self.bound {
            let f = self.bound / size;
            (v0 + f * (v - v0), w0 + f * (w - w0))
        } else {
            (v, w)
        }
    }
}

/// The body's twist at the end of its iteration, and the nodes' impulses
/// there.
struct Twist {
    /// m/s.
    linvel: DVec3,
    /// rad/s.
    angvel: DVec3,
    /// `Σ J`, N·s.
    j_lin: DVec3,
    /// `Σ (x − c) × J`, N·m·s.
    j_ang: DVec3,
    converged: bool,
    iterations: u32,
}

/// What moving the nodes did.
struct Applied {
    /// The free nodes' kinetic energy change, J.
    de_nodes: f64,
    /// The supports' work on their nodes, J.
    support_work: f64,
    /// Nodes projected.
    count: u32,
}

/// Newton's direction for the twist: `(1 + W⁻¹·Σ m·h·gᵀ)·d = R`, or the
/// residual itself when that matrix is singular.
fn newton_direction(
    body: &ContactBody,
    jacobian: &[[f64; 6]; 6],
    residual: [DVec3; 2],
) -> [DVec3; 2] {
    let mut m = [[0.0; 6]; 6];
    for (i, row) in m.iter_mut().enumerate() {
        let w = if i < 3 { body.inv_mass[i] } else { 0.0 };
        for (j, e) in row.iter_mut().enumerate() {
            let scaled = if i < 3 {
                w * jacobian[i][j]
            } else {
                let r = body.inv_inertia.row(i - 3);
                r.x * jacobian[3][j] + r.y * jacobian[4][j] + r.z * jacobian[5][j]
            };
            *e = scaled + if i == j { 1.0 } else { 0.0 };
        }
    }
    let rhs = [
        residual[0].x,
        residual[0].y,
        residual[0].z,
        residual[1].x,
        residual[1].y,
        residual[1].z,
    ];
    match solve6(m, rhs) {
        Some(d) => [DVec3::new(d[0], d[1], d[2]), DVec3::new(d[3], d[4], d[5])],
        None => residual,
    }
}

/// The body's side: its end twist and impulses, and the step's energy.
/// A dynamic body's kinetic energy changes by `½·(u_old + u_new)·Δp`; an
/// immovable (kinematic, fixed or locked) one does work `u·J` on the
/// nodes. The projection is a perfectly inelastic capture: a solve that
/// created energy found a spurious root (a far twist whose deep overlaps
/// balance it), never the capture.
fn book_body(
    body: &mut ContactBody,
    play: &InPlay,
    twist: &Twist,
    applied: &Applied,
    report: &mut ContactReport,
) {
    let (v0, w0) = (play.v0, play.w0);
    let (vk, wk, j_lin, j_ang) = (twist.linvel, twist.angvel, twist.j_lin, twist.j_ang);
    let mut de_body = 0.0;
    let mut work = 0.0;
    for k in 0..3 {
        if body.inv_mass[k] > 0.0 {
            de_body -= 0.5 * (v0[k] + vk[k]) * j_lin[k];
        } else {
            work += v0[k] * j_lin[k];
        }
    }
    if body.inv_inertia == glam::DMat3::ZERO {
        work += w0.dot(j_ang);
    } else {
        de_body -= 0.5 * (w0 + wk).dot(j_ang);
    }
    body.linvel = vk;
    body.angvel = wk;
    body.impulse -= j_lin;
    body.angular_impulse -= j_ang;
    body.nodes_in_contact += applied.count;
    report.nodes_in_contact += applied.count;
    report.external_work += work;
    report.support_work += applied.support_work;
    let dissipated = work + applied.support_work - (applied.de_nodes + de_body);
    report.dissipated += dissipated;
    // (an immovable body's work on the nodes is energy in play too)
    let energy_scale = play.energy_scale + work.abs() + applied.support_work.abs();
    if -dissipated > ENERGY_GAIN_TOLERANCE * energy_scale && -dissipated > report.energy_gained {
        report.energy_gained = -dissipated;
        report.energy_gained_at = play.com0;
    }
}

/// `x` with `m·x = b`, by Gaussian elimination with partial pivoting;
/// `None` if `m` is singular.
fn solve6(mut m: [[f64; 6]; 6], mut b: [f64; 6]) -> Option<[f64; 6]> {
    for c in 0..6 {
        let p = (c..6).max_by(|&i, &j| m[i][c].abs().total_cmp(&m[j][c].abs()))?;
        // Also refuses a NaN pivot.
        if m[p][c].abs().partial_cmp(&1e-300) != Some(std::cmp::Ordering::Greater) {
            return None;
        }
        m.swap(c, p);
        b.swap(c, p);
        let pivot_row = m[c];
        for r in c + 1..6 {
            let f = m[r][c] / pivot_row[c];
            for (e, &pe) in m[r][c..].iter_mut().zip(&pivot_row[c..]) {
                *e -= f * pe;
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = [0.0; 6];
    for c in (0..6).rev() {
        let s: f64 = (c + 1..6).map(|k| m[c][k] * x[k]).sum();
        x[c] = (b[c] - s) / m[c][c];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// The Coulomb friction velocity change of a node whose velocity after the
/// normal projection is `v`, projected to the surface point `q` by the
/// normal velocity change `dv_normal`, against a body at velocities
/// `(linvel, angvel)` about `com`: the tangential relative velocity is
/// removed, up to `μ·|Δv_n|`.
fn friction_change(
    v: DVec3,
    q: DVec3,
    dv_normal: DVec3,
    linvel: DVec3,
    angvel: DVec3,
    com: DVec3,
    mu: f64,
) -> DVec3 {
    let dn = dv_normal.length();
    if dn == 0.0 {
        return DVec3::ZERO;
    }
    let n = dv_normal / dn;
    let relative = v - (linvel + angvel.cross(q - com));
    let tangential = relative - relative.dot(n) * n;
    let t = tangential.length();
    if t == 0.0 {
        return DVec3::ZERO;
    }
    -(t.min(mu * dn) / t) * tangential
}
