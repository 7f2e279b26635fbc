//! Contact between the sheet's own nodes: between the layers of a layered
//! sheet, and between parts of one sheet that fold onto each other.
//!
//! Each node is a ring of contact radius `r`; two nodes the topology does
//! not exempt (the broad phase's [`PairGrid`]) are kept at least `2r`
//! apart. The stage runs after the bodies' projection, on the predicted
//! positions `x*` and half-step velocities `v^{n+½}`: the paper's
//! corrector generalised to two finite masses. A pair closer than `2r` is
//! pushed apart along its line `n` by `c = 2r − d`, shared by inverse
//! mass,
//!
//! ```text
//! Δx_a = −c·w_a/(w_a + w_b)·n,   Δx_b = c·w_b/(w_a + w_b)·n,   Δv = Δx/Δt,
//! ```
//!
//! equal and opposite impulses `m·Δv`, so momentum is kept exactly; the
//! pair's closing speed along `n` drops to what brings it to `2r`, a
//! perfectly inelastic capture, and the kinetic energy it loses goes to
//! the ledger's contact column. A pair that already started the step
//! closer than `2r` (a conflict an earlier step could not resolve) is
//! pushed with velocity only back to its start distance (pushing it out
//! to `2r` with velocity would create energy), and the rest of the way
//! to `2r` moves its nodes without changing their velocities. A fixed node and a node a body projected this
//! step are immovable (`w = 0`): the other node takes the whole
//! correction, and the support or the body the reaction. Gauss–Seidel
//! sweeps over the pairs within `1.25·2r` (all of which the broad phase
//! lists, whatever its history: a resumed run projects what the run it
//! resumes would have), in index order, until none moves (at most
//! [`SWEEPS`]).

use super::Sheet;
use super::state::ExternalTerms;
use crate::contact::{ContactBody, PairGrid};
use glam::{DMat3, DVec3};

/// Gauss–Seidel sweeps over the touching pairs at most, a step.
const SWEEPS: usize = 8;

/// A sheet's contact between its own nodes: the broad phase and what the
/// stage measured.
#[derive(Clone, Debug)]
pub(crate) struct SelfContact {
    pub(crate) grid: PairGrid,
    /// The pairs within `1.25·2r` this step, in index order (scratch).
    near: Vec<[u32; 2]>,
    /// The body index holding each node this step (`u32::MAX`: none);
    /// only the entries of `held_list` are set.
    held: Vec<u32>,
    held_list: Vec<u32>,
    /// Listed pairs tested in the narrow phase, since the start.
    pub(crate) pairs_tested: u64,
    /// Pairs found closer than `2r`, since the start.
    pub(crate) pairs_touching: u64,
}

impl SelfContact {
    /// The contact of `positions`, linked by `ends`, at contact radius
    /// `radius` (m): skin `r`, so cells `3r` wide.
    pub(crate) fn new(positions: &[DVec3], ends: &[[u32; 2]], radius: f64) -> Self {
        Self {
            grid: PairGrid::new(positions, ends, 2.0 * radius, radius),
            near: Vec::new(),
            held: vec![u32::MAX; positions.len()],
            held_list: Vec::new(),
            pairs_tested: 0,
            pairs_touching: 0,
        }
    }
}

/// What the stage books, summed over its corrections.
#[derive(Default)]
struct Sums {
    gravity_work: f64,
    /// Work of immovable bodies and supports on the nodes, J.
    work: f64,
    support_work: f64,
    support_impulse: DVec3,
    /// The nodes' energy change (at `v^n`, as the bodies' stage books it)
    /// and the bodies', J.
    de: f64,
}

impl Sheet {
    /// The contact radius `r` of every node, m, if contact between the
    /// sheet's own nodes is on ([`crate::material::ModelSwitches::self_contact`]).
    pub fn contact_radius(&self) -> Option<f64> {
        self.self_contact.as_ref().map(|s| 0.5 * s.grid.reach())
    }

    /// The smallest gap between the contact surfaces of two non-exempt
    /// nodes seen so far, `d − 2r` (m), over the pairs the broad phase
    /// listed; `None` before any pair was listed, or with self contact off.
    /// Every pair closer than `2r` is listed, so a negative gap is the
    /// deepest overlap at the end of any step.
    pub fn min_contact_gap(&self) -> Option<f64> {
        self.state.totals.min_contact_gap
    }

    /// The self-contact stage (module docs), after the bodies' projection:
    /// `bodies` are the step's bodies, which take the reaction of the
    /// nodes they hold.
    pub(crate) fn project_self_contact(&mut self, bodies: &mut [ContactBody], dt: f64) {
        let Some(sc) = self.self_contact.as_mut() else {
            return;
        };
        let awake = self.execution.rest.awake();
        let nodes = &mut self.state.network.nodes;
        sc.grid.refresh(awake.clone(), nodes.position.components());
        // The narrow phase: every listed pair with an awake node.
        let reach = sc.grid.reach();
        // (skin r: every pair within 2.5r is listed; one beyond 3.5r is not needed)
        let (near2, far2) = ((1.25 * reach).powi(2), (2.0 * reach).powi(2));
        sc.near.clear();
        let mut closest2 = f64::INFINITY;
        let mut k = 0;
        while k < sc.grid.pairs().len() {
            let [a, b] = sc.grid.pairs()[k];
            let (a_, b_) = (a as usize, b as usize);
            if !(awake.contains(&a_) || awake.contains(&b_)) {
                k += 1;
                continue;
            }
            let d2 = (nodes.position.get(b_) - nodes.position.get(a_)).length_squared();
            sc.pairs_tested += 1;
            if d2 > far2 {
                sc.grid.drop_pair(k);
                continue;
            }
            if d2 < near2 {
                sc.near.push([a, b]);
            } else {
                closest2 = closest2.min(d2);
            }
            k += 1;
        }
        let totals = &mut self.state.totals;
        if closest2.is_finite() {
            totals.lower_contact_gap(closest2.sqrt() - reach);
        }
        if sc.near.is_empty() {
            return;
        }
        sc.near.sort_unstable();
        for (c, &body) in self.contact.hits().iter().zip(self.contact.hit_bodies()) {
            let i = self.candidates[*c as usize].node;
            sc.held[i as usize] = body;
            sc.held_list.push(i);
        }
        let g = self.state.gravity;
        let force = &self.state.force;
        let supports = &mut self.state.supports;
        let mut sums = Sums::default();
        for _ in 0..SWEEPS {
            let mut moved = false;
            for &[a, b] in &sc.near {
                let (a, b) = (a as usize, b as usize);
                let (xa, xb) = (nodes.position.get(a), nodes.position.get(b));
                let d = (xb - xa).length();
                if d >= reach {
                    continue;
                }
                // (two nodes a body holds both move: apart along their
                // chord, off a convex surface, never into it)
                let both_held = sc.held[a] != u32::MAX && sc.held[b] != u32::MAX;
                let weight = |i: usize| {
                    if sc.held[i] == u32::MAX || both_held {
                        nodes.inv_mass[i]
                    } else {
                        0.0
                    }
                };
                let (wa, wb) = (weight(a), weight(b));
                if wa + wb == 0.0 {
                    continue;
                }
                let (va, vb) = (nodes.velocity.get(a), nodes.velocity.get(b));
                let start = (xb - dt * vb) - (xa - dt * va);
                let d0 = start.length();
                // The part of the push that carries velocity: to `2r`, or
                // for a pair that started closer only to its start
                // distance; the rest moves the nodes without it.
                let c = d0.min(reach) - d;
                let heal = reach - d.max(d0);
                if c <= 0.0 && heal <= 0.0 {
                    continue;
                }
                let n = if d > 0.0 {
                    (xb - xa) / d
                } else if d0 > 0.0 {
                    start / d0
                } else {
                    DVec3::Z
                };
                moved = true;
                // The impulse node b takes from a (a takes its opposite).
                let mut j_b = DVec3::ZERO;
                let (c, heal) = (c.max(0.0), heal.max(0.0));
                for (i, share, sign) in [(a, -wa / (wa + wb), -1.0), (b, wb / (wa + wb), 1.0)] {
                    if share == 0.0 {
                        continue;
                    }
                    let (dx, shift) = (c * share * n, heal * share * n);
                    let m = nodes.mass[i];
                    let (u, dv) = (nodes.velocity.get(i), dx / dt);
                    let kick = 0.5 * dt * (nodes.inv_mass[i] * force.get(i) + g);
                    sums.de += 0.5 * m * (2.0 * u + dv).dot(dv) - m * dv.dot(kick);
                    sums.gravity_work += m * g.dot(dx + shift);
                    nodes.position.add(i, dx + shift);
                    nodes.velocity.add(i, dv);
                    j_b += sign * m * dv;
                    self.execution.rest.wake(i, i);
                }
                // The reaction on an immovable end, with `j` the impulse
                // the pair's other node gave it.
                for (i, j) in [(a, -j_b), (b, j_b)] {
                    if weight(i) > 0.0 {
                        continue;
                    }
                    let at = nodes.position.get(i);
                    if sc.held[i] != u32::MAX {
                        react_body(&mut bodies[sc.held[i] as usize], at, j, &mut sums);
                    } else {
                        // A support holds it: it gives the node −j.
                        let u = nodes.velocity.get(i);
                        sums.support_impulse -= j;
                        sums.support_work -= j.dot(u);
                        if supports.track_impulses
                            && let Ok(s) = supports.nodes.binary_search(&(i as u32))
                        {
                            supports.step_impulse[s] -= j;
                            supports.contact_impulse[s] -= j;
                        }
                    }
                }
            }
            if !moved {
                break;
            }
        }
        let mut closest2 = f64::INFINITY;
        for &[a, b] in &sc.near {
            closest2 = closest2
                .min((nodes.position.get(b as usize) - nodes.position.get(a as usize)).length_squared());
        }
        let touching = sc.near.len() as u64;
        sc.pairs_touching += touching;
        totals.lower_contact_gap(closest2.sqrt() - reach);
        for &i in &sc.held_list {
            sc.held[i as usize] = u32::MAX;
        }
        sc.held_list.clear();
        self.state.book(ExternalTerms {
            gravity_work: sums.gravity_work,
            contact_work: sums.work,
            contact_dissipation: sums.work + sums.support_work - sums.de,
            support_impulse: sums.support_impulse,
            support_work: sums.support_work,
            ..ExternalTerms::default()
        });
    }
}

/// `body`, holding a node at `at` that got the impulse `j` from its
/// pair, cancels it: it gives the node `−j` and takes `j`. Its velocities
/// change (an immovable axis instead does work `−v·j` on the node), and
/// its energy change joins `sums.de`.
fn react_body(body: &mut ContactBody, at: DVec3, j: DVec3, sums: &mut Sums) {
    let (v0, w0) = (body.linvel, body.angvel);
    let dv = body.inv_mass * j;
    let r = at - body.center_of_mass;
    let dw = body.inv_inertia * r.cross(j);
    for k in 0..3 {
        if body.inv_mass[k] > 0.0 {
            sums.de += 0.5 * (2.0 * v0[k] + dv[k]) * j[k];
        } else {
            sums.work -= v0[k] * j[k];
        }
    }
    if body.inv_inertia == DMat3::ZERO {
        sums.work -= w0.dot(r.cross(j));
    } else {
        sums.de += 0.5 * (2.0 * w0 + dw).dot(r.cross(j));
    }
    body.linvel += dv;
    body.angvel += dw;
    body.impulse += j;
    body.angular_impulse += r.cross(j);
}
