//! Contact between the sheet's own nodes: between the layers of a layered
//! sheet, and between parts of one sheet that fold onto each other.
//!
//! Each node is a ring of contact radius `r`; two nodes the topology does
//! not exempt (the broad phase's [`PairGrid`]) are kept at least `2r`
//! apart. The stage runs after the bodies' projection, on the predicted
//! positions `x*` and half-step velocities `v^{n+½}`: the paper's
//! corrector generalised to two finite masses. A pair closer than `2r` is
//! pushed apart along the line `n⁰` of its start positions
//! `x^n = x* − Δt·v^{n+½}` by the `c` that brings it to `2r`, shared by
//! inverse mass,
//!
//! ```text
//! Δx_a = −c·w_a/(w_a + w_b)·n⁰,   Δx_b = c·w_b/(w_a + w_b)·n⁰,   Δv = Δx/Δt,
//! ```
//!
//! equal and opposite impulses `m·Δv` along the line of the nodes' start
//! positions, so the step keeps momentum and the kick–drift–kick's
//! angular momentum `Σ m·x^n × v^{n+½}` exactly; the pair's closing speed
//! drops to what brings it to `2r`, a perfectly inelastic capture, and the
//! kinetic energy it loses goes to the ledger's contact column. A pair that already started the step
//! closer than `2r` (a conflict an earlier step could not resolve) is
//! pushed with velocity only back to its start distance (pushing it out
//! to `2r` with velocity would create energy), and the rest of the way
//! to `2r` moves its nodes without changing their velocities. A fixed node
//! and a node a body projected this step are immovable (`w = 0`): the other node takes the whole
//! correction, and the support or the body the reaction (two nodes the
//! same or two bodies hold both move: apart along their chord, off a
//! convex surface, never into it). A free node that its push would take
//! inside a body (at the body's pose at the step's end) is held by that
//! body for the pair: the next step's projection would find it inside and
//! throw it out with the overlap's energy. A body driving nodes onto
//! immovable ones (a support of another part under the projectile) is
//! beyond these sequential projections: the pair waits, its overlap grows,
//! and the run's ledger says so. Gauss–Seidel
//! sweeps over the pairs within `1.25·2r` (all of which the broad phase
//! lists, whatever its history: a resumed run projects what the run it
//! resumes would have), in index order, until none moves (at most
//! [`SWEEPS`]).

use super::Sheet;
use super::rest::Rest;
use super::state::{ExternalTerms, Supports};
use crate::contact::{
    COVER, ContactBody, FREE, LinkContact, PairGrid, SelfContact, inner_distance2, inner_point,
};
use crate::error::{MailleError, Result};
use crate::network::{Nodes, Vec3s};
use glam::{DMat3, DQuat, DVec3};

/// Gauss–Seidel sweeps over the touching pairs at most, a step.
const SWEEPS: usize = 32;

/// What the stage books, summed over its corrections.
#[derive(Default)]
struct Sums {
    gravity_work: f64,
    /// Work of immovable bodies on the nodes, J.
    work: f64,
    /// The links' energy change from the moves without velocity,
    /// `−f·shift` (first order), J: the contact's work on them.
    heal_work: f64,
    support_work: f64,
    support_impulse: DVec3,
    /// The nodes' energy change (at `v^n`, as the bodies' stage books it)
    /// and the bodies', J.
    de: f64,
}

/// One step's corrections: what a pair's push reads and changes.
struct Push<'a> {
    nodes: &'a mut Nodes,
    force: &'a Vec3s,
    held: &'a mut [u32],
    supports: &'a mut Supports,
    bodies: &'a mut [ContactBody],
    /// Each body's pose at the step's end (rotation, translation) and its
    /// box there, as the bodies' projection left them.
    body_poses: &'a [(DQuat, DVec3, DVec3, DVec3)],
    rest: &'a mut Rest,
    gravity: DVec3,
    dt: f64,
    /// The contact distance `2r`, m.
    reach: f64,
    sums: Sums,
}

/// What a sheet's self contact has done since it was built (the broad
/// and narrow phases' work, for benchmarks).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SelfContactWork {
    /// Nodes hashed again by the broad phase (each a walk of the cells
    /// around it: 25 in the plane of a flat sheet, 27 in space).
    pub rehashed: u64,
    /// Pairs the broad phase lists now.
    pub pairs_listed: usize,
    /// Listed pairs the narrow phase measured, over all steps.
    pub pairs_tested: u64,
    /// Of those, the pairs within `1.25·2r` that the stage pushed or
    /// checked, over all steps.
    pub pairs_near: u64,
    /// (node, link) pairs within `1.25·2r` that the stage pushed or
    /// checked, over all steps: zero unless the radius is below
    /// `L/√6`, `L` the longest link (the rings leave gaps there, and
    /// links take part in contact).
    pub link_pairs_near: u64,
}

impl Sheet {
    /// The self contact's work so far (`None` with it off).
    pub fn self_contact_work(&self) -> Option<SelfContactWork> {
        self.self_contact.as_ref().map(|s| SelfContactWork {
            rehashed: s.grid.rehashed(),
            pairs_listed: s.grid.pairs().len(),
            pairs_tested: s.pairs_tested,
            pairs_near: s.pairs_near,
            link_pairs_near: s.links.as_ref().map_or(0, |l| l.pairs_near),
        })
    }

    /// The self contact's broad phase (its contact distance `2r` and its
    /// exemptions), for the large step's own pairs; `None` with it off.
    #[cfg_attr(not(feature = "large-step"), allow(dead_code))]
    pub(crate) fn self_contact_grid(&self) -> Option<&PairGrid> {
        self.self_contact.as_ref().map(|s| &s.grid)
    }

    /// The self contact's links, where they take part (a contact radius
    /// below `L/√6`), for the large step's node–link pairs.
    #[cfg_attr(not(feature = "large-step"), allow(dead_code))]
    pub(crate) fn self_contact_links(&self) -> Option<&LinkContact> {
        self.self_contact.as_ref().and_then(|s| s.links.as_ref())
    }

    /// Lowers the smallest contact gap seen (see [`Self::min_contact_gap`])
    /// to `gap` (m), for an integrator that keeps the pairs apart itself.
    #[cfg_attr(not(feature = "large-step"), allow(dead_code))]
    pub(crate) fn lower_contact_gap(&mut self, gap: f64) {
        self.state.totals.lower_contact_gap(gap);
    }

    /// The contact radius `r` of every node, m, if contact between the
    /// sheet's own nodes is on ([`crate::material::ModelSwitches::self_contact`]).
    pub fn contact_radius(&self) -> Option<f64> {
        self.self_contact.as_ref().map(SelfContact::radius)
    }

    /// The smallest gap between the contact surfaces of two non-exempt
    /// nodes seen at the end of a step so far, `d − 2r` (m), over the
    /// pairs that came within `2.5r` (the pairs the stage measures, every
    /// one of which the broad phase lists, whatever its history); `None`
    /// before any pair came that near, or with self contact off. A
    /// negative gap is the deepest overlap any step left.
    pub fn min_contact_gap(&self) -> Option<f64> {
        self.state.totals.min_contact_gap
    }

    /// Gives every node the contact radius `radius` (m) of its self
    /// contact (default: half the shortest link, so two nodes are kept a
    /// link apart, the distance of neighbours, as XPBD cloth keeps
    /// `min(2r, L)`; the centre of a square cell is `0.71·L` from its
    /// corners, so a node cannot pass through a cell of another layer).
    /// Below `L/√6 ≈ 0.408·L` (`L` the longest link) the rings leave
    /// gaps, and each node is also kept `2r` from every link whose ends
    /// are not exempt from it (`contact/link_contact.rs`), in the explicit
    /// step and the large step alike.
    /// With self contact switched off this switches nothing on and only
    /// checks `radius`.
    ///
    /// # Errors
    /// [`MailleError::InvalidParameter`] naming `sheet.contact_radius`
    /// for a radius that is not a number in `(0, L]`, `L` the shortest
    /// link; naming both nodes if two nodes the topology does not exempt
    /// start closer than `2r` (overlapping layers); naming the node, the
    /// link and its ends if, with links taking part, a node starts closer
    /// than `2r` to a link's inner points.
    pub fn with_contact_radius(mut self, radius: f64) -> Result<Self> {
        self.set_contact_radius(radius)?;
        Ok(self)
    }

    /// The self contact's broad phase built afresh at the current
    /// positions (after a checkpoint is put back), with the same radius.
    pub(super) fn rehash_self_contact(&mut self) {
        if let Some(radius) = self.contact_radius() {
            let positions = self.state.network.nodes.position.to_vec();
            let links = &self.state.network.links;
            self.self_contact = Some(SelfContact::new(
                &positions,
                links.ends(),
                &links.rest_length,
                radius,
            ));
        }
    }

    pub(super) fn set_contact_radius(&mut self, radius: f64) -> Result<()> {
        let shortest = self
            .state
            .network
            .links
            .shortest_intact()
            .unwrap_or(f64::INFINITY);
        if !(radius > 0.0 && radius <= shortest) {
            return Err(MailleError::InvalidParameter {
                name: "sheet.contact_radius".into(),
                value: format!("{radius} m (the shortest link: {shortest} m)"),
                allowed: "a contact radius above zero and at most the shortest link's length",
            });
        }
        if !self.switches.self_contact {
            return Ok(());
        }
        let positions = self.state.network.nodes.position.to_vec();
        let links = &self.state.network.links;
        let contact = SelfContact::new(&positions, links.ends(), &links.rest_length, radius);
        if let Some((a, b, d)) = contact.grid.first_overlap(&positions) {
            return Err(MailleError::InvalidParameter {
                name: "sheet.contact_radius".into(),
                value: format!(
                    "nodes {a} and {b} start {:.4} mm apart, less than twice the contact radius \
                     ({:.4} mm)",
                    d * 1e3,
                    2e3 * radius
                ),
                allowed: "nodes not linked to each other or to a common node at least twice the \
                          contact radius apart at the start (layers farther apart, or a smaller \
                          radius)",
            });
        }
        let on_link = contact
            .links
            .as_ref()
            .and_then(|l| l.first_overlap(&contact.grid, &positions, 2.0 * radius));
        if let Some((c, l, d)) = on_link {
            let [a, b] = self.state.network.links.ends()[l as usize];
            return Err(MailleError::InvalidParameter {
                name: "sheet.contact_radius".into(),
                value: format!(
                    "node {c} starts {:.4} mm from link {l} (nodes {a} and {b}), less than twice \
                     the contact radius ({:.4} mm)",
                    d * 1e3,
                    2e3 * radius
                ),
                allowed: "nodes at least twice the contact radius from every link whose ends \
                          are neither linked to them nor to a common node (below 0.408 of the \
                          longest link the links take part in contact too: layers farther \
                          apart, or a smaller radius)",
            });
        }
        self.self_contact = Some(contact);
        Ok(())
    }

    /// Builds the self contact again, covering links [`COVER`] times as long
    /// as the longest now, once an intact link has stretched past `0.866` of the
    /// longest its node–link broad phase covers (read from the links'
    /// strains of the last link pass, a step's motion before the cover;
    /// see `contact/link_contact.rs`). Only with node–link contact on.
    fn cover_long_links(&mut self) {
        let Some(sc) = self.self_contact.as_ref() else {
            return;
        };
        let Some(lc) = sc.links.as_ref() else {
            return;
        };
        let limit = self.material.law.strain(lc.stretch_limit_sq());
        let links = &self.state.network.links;
        let mut most = [f64::MIN; 8];
        let (strain, intact) = (links.strain.as_chunks::<8>(), links.intact.as_chunks::<8>());
        for (e, ok) in strain.0.iter().zip(intact.0) {
            for l in 0..8 {
                most[l] = if ok[l] { most[l].max(e[l]) } else { most[l] };
            }
        }
        let tail = strain.1.iter().zip(intact.1).filter(|(_, ok)| **ok);
        let most = tail.fold(most.into_iter().fold(f64::MIN, f64::max), |m, (e, _)| {
            m.max(*e)
        });
        if most <= limit {
            return;
        }
        let p = &self.state.network.nodes.position;
        let longest = links
            .ends()
            .iter()
            .zip(&links.intact)
            .filter(|(_, ok)| **ok)
            .map(|(&[a, b], _)| (p.get(b as usize) - p.get(a as usize)).length())
            .fold(0.0, f64::max);
        let positions = p.to_vec();
        let (radius, tested, near) = (sc.radius(), sc.pairs_tested, sc.pairs_near);
        let link_near = lc.pairs_near;
        let ends = links.ends();
        let mut fresh = SelfContact::covering(
            &positions,
            ends,
            &links.rest_length,
            radius,
            COVER * longest,
        );
        (fresh.pairs_tested, fresh.pairs_near) = (tested, near);
        if let Some(l) = fresh.links.as_mut() {
            l.pairs_near = link_near;
        }
        self.self_contact = Some(fresh);
    }

    /// The self-contact stage (module docs), after the bodies' projection:
    /// `bodies` are the step's bodies, which take the reaction of the
    /// nodes they hold.
    pub(crate) fn project_self_contact(&mut self, bodies: &mut [ContactBody], dt: f64) {
        self.cover_long_links();
        let Some(sc) = self.self_contact.as_mut() else {
            return;
        };
        let awake = self.execution.rest.awake();
        // (the kick–drift flagged the nodes it moved past a budget; the
        // bodies have moved some since)
        let moved = self
            .contact
            .hits()
            .iter()
            .map(|&c| &self.candidates[c as usize]);
        sc.flagged
            .extend(moved.filter(|c| !c.fixed).map(|c| c.node));
        let x = self.state.network.nodes.position.components();
        sc.narrow_phase(awake.clone(), x);
        let reach = sc.grid.reach();
        if let Some(links) = sc.links.as_mut() {
            let intact = &self.state.network.links.intact;
            links.narrow_phase(&sc.grid, awake, x, intact, reach);
        }
        let totals = &mut self.state.totals;
        if sc.near.is_empty() && sc.links.as_ref().is_none_or(|l| l.near.is_empty()) {
            return;
        }
        for (c, &body) in self.contact.hits().iter().zip(self.contact.hit_bodies()) {
            sc.hold(self.candidates[*c as usize].node, body);
        }
        let link_near: &[[u32; 2]] = sc.links.as_ref().map_or(&[], |l| &l.near);
        sc.body_poses.clear();
        sc.body_poses.extend(bodies.iter().map(|b| {
            let (r, t, _) = b.predicted_pose(b.linvel, b.angvel, dt);
            let (lo, hi) = b.world_aabb(r, t);
            (r, t, lo, hi)
        }));
        let mut push = Push {
            nodes: &mut self.state.network.nodes,
            force: &self.state.force,
            held: &mut sc.held,
            supports: &mut self.state.supports,
            bodies,
            body_poses: &sc.body_poses,
            rest: &mut self.execution.rest,
            gravity: self.state.gravity,
            dt,
            reach,
            sums: Sums::default(),
        };
        // (a pair neither of whose nodes has moved since its last visit
        // would not move: the sweeps after the first skip it, which pushes
        // the same and visits fewer)
        let n = push.nodes.len();
        let sweeps = &mut sc.sweeps;
        if sweeps.moved_at.len() != n {
            sweeps.moved_at = vec![0; n];
        }
        sweeps.visited_at.clear();
        sweeps.visited_at.resize(sc.near.len(), 0);
        sweeps.visited_links.clear();
        sweeps.visited_links.resize(link_near.len(), 0);
        let link_ends = |l: u32| sc.links.as_ref().map_or([0, 0], |c| c.ends(l as usize));
        for sweep in 0..SWEEPS {
            let mut moved = false;
            for (&[a, b], seen) in sc.near.iter().zip(&mut sweeps.visited_at) {
                let (a, b) = (a as usize, b as usize);
                let at = &mut sweeps.moved_at;
                if sweep > 0 && at[a] < *seen && at[b] < *seen {
                    continue;
                }
                sweeps.clock += 1;
                *seen = sweeps.clock;
                if push.pair(a, b) {
                    moved = true;
                    (at[a], at[b]) = (sweeps.clock, sweeps.clock);
                }
            }
            for (&[c, l], seen) in link_near.iter().zip(&mut sweeps.visited_links) {
                let [a, b] = link_ends(l);
                let trio = [c as usize, a as usize, b as usize];
                let at = &mut sweeps.moved_at;
                if sweep > 0 && trio.iter().all(|&i| at[i] < *seen) {
                    continue;
                }
                sweeps.clock += 1;
                *seen = sweeps.clock;
                if push.link(trio) {
                    moved = true;
                    for i in trio {
                        at[i] = sweeps.clock;
                    }
                }
            }
            if !moved {
                break;
            }
        }
        let p = &push.nodes.position;
        let on_links = link_near.iter().filter_map(|&[c, l]| {
            let [a, b] = link_ends(l).map(|i| p.get(i as usize));
            inner_distance2(p.get(c as usize), a, b).map(f64::sqrt)
        });
        let closest = sc
            .near
            .iter()
            .map(|&[a, b]| (p.get(b as usize) - p.get(a as usize)).length())
            .chain(on_links)
            .fold(f64::INFINITY, f64::min);
        totals.lower_contact_gap(closest - reach);
        let sums = push.sums;
        sc.release();
        self.state.book(ExternalTerms {
            gravity_work: sums.gravity_work,
            contact_work: sums.work + sums.heal_work,
            contact_dissipation: sums.work + sums.support_work - sums.de,
            support_impulse: sums.support_impulse,
            support_work: sums.support_work,
            ..ExternalTerms::default()
        });
    }
}

/// Where a push takes a separation `sep` (`d = |sep|`, m) that started
/// the step at `start` (m), to contact distance `reach` (m): the
/// velocity-carrying part `c` along the start line `n⁰`, to `2r` or, for a
/// pair that started closer, to its start distance; then the rest of the
/// way to `2r`, `heal`, along the `chord` of the pushed separation (`dp`
/// long), without velocity. Shared by the node pair's and the node–link
/// push; `None` when neither part moves anything.
struct PushLine {
    c: f64,
    n0: DVec3,
    chord: DVec3,
    dp: f64,
    heal: f64,
}

impl PushLine {
    fn of(sep: DVec3, d: f64, start: DVec3, reach: f64) -> Option<Self> {
        let d0 = start.length();
        let (c, n0) = if d0 > 0.0 {
            let n0 = start / d0;
            let along = sep.dot(n0);
            let target = d0.min(reach);
            let disc = along * along - d * d + target * target;
            (if disc > 0.0 { disc.sqrt() - along } else { 0.0 }, n0)
        } else {
            (0.0, DVec3::Z)
        };
        let c = c.max(0.0);
        let pushed = sep + c * n0;
        let dp = pushed.length();
        let chord = if dp > 0.0 { pushed / dp } else { n0 };
        let heal = (reach - dp.max(d0)).max(0.0);
        (c > 1e-9 * reach || heal > 1e-9 * reach).then_some(Self {
            c,
            n0,
            chord,
            dp,
            heal,
        })
    }
}

impl Push<'_> {
    /// The inverse mass node `i` moves with in a pair with `other`.
    fn weight(&self, i: usize, other: usize) -> f64 {
        if self.held[i] == FREE || self.held[other] != FREE {
            self.nodes.inv_mass[i]
        } else {
            0.0
        }
    }

    /// Pushes the pair `(a, b)` to `2r` if it is closer (module docs);
    /// whether it moved.
    fn pair(&mut self, a: usize, b: usize) -> bool {
        let reach = self.reach;
        let p = &self.nodes.position;
        let (xa, xb) = (p.get(a), p.get(b));
        let d = (xb - xa).length();
        // (a pair pushed to 2r reads a hair inside it from rounding: left
        // alone, or every sweep would push it again by nothing)
        if d >= reach * (1.0 - 1e-9) {
            return false;
        }
        let (wa, wb) = (self.weight(a, b), self.weight(b, a));
        if wa + wb == 0.0 {
            return false;
        }
        // A free node the push would take into a body is held by it for
        // this pair (the body's projection put it outside; the next step's
        // would find it inside and throw it out with the energy of the
        // overlap): the other node takes the whole correction and the body
        // the reaction, or the pair waits for the next step.
        let away = (xb - xa) / d.max(f64::MIN_POSITIVE);
        let gap = reach - d;
        let into = [
            (a, self.body_at(xa - gap * wa / (wa + wb) * away)),
            (b, self.body_at(xb + gap * wb / (wa + wb) * away)),
        ];
        let held = into.map(|(i, k)| match k {
            Some(k) if self.held[i] == FREE => {
                self.held[i] = k;
                true
            }
            _ => false,
        });
        let moved = self.push_pair(a, b, d);
        for ((i, _), h) in into.into_iter().zip(held) {
            if h {
                self.held[i] = FREE;
            }
        }
        moved
    }

    /// [`Self::pair`]'s push of `(a, b)`, `d` apart, the holds set.
    fn push_pair(&mut self, a: usize, b: usize, d: f64) -> bool {
        let (reach, dt) = (self.reach, self.dt);
        let p = &self.nodes.position;
        let (xa, xb) = (p.get(a), p.get(b));
        let (wa, wb) = (self.weight(a, b), self.weight(b, a));
        if wa + wb == 0.0 {
            return false;
        }
        let v = &self.nodes.velocity;
        let start = (xb - dt * v.get(b)) - (xa - dt * v.get(a));
        let Some(PushLine {
            c,
            n0,
            chord,
            dp,
            heal,
        }) = PushLine::of(xb - xa, d, start, reach)
        else {
            return false;
        };
        let mut j_b = DVec3::ZERO;
        for (i, share, sign) in [(a, -wa / (wa + wb), -1.0), (b, wb / (wa + wb), 1.0)] {
            if share != 0.0 {
                j_b += sign * self.move_node(i, c * share * n0, heal * share * chord);
            }
        }
        if heal > 0.0 && wa > 0.0 && wb > 0.0 {
            // The shift turned the pair's angular momentum by
            // μ·s·n × v_rel; equal and opposite tangential impulses
            // q = μ·s/(d + s)·v_rel⊥ turn it back exactly (and slow the
            // pair's sliding: they dissipate).
            let v = &self.nodes.velocity;
            let rel = v.get(b) - v.get(a);
            let tangential = rel - rel.dot(chord) * chord;
            let mu = 1.0 / (wa + wb);
            let q = mu * heal / (dp + heal) * tangential;
            self.kick_node(a, q * wa);
            self.kick_node(b, -q * wb);
        } else if heal > 0.0 {
            // One end immovable: the free one's shift turned
            // `m·s·n × v`; a tangential impulse `q = −m·s/(d + s)·v⊥`
            // between it and the body holding the other turns it back
            // (a support takes it as it takes any impulse).
            let (free, fixed) = if wa > 0.0 { (a, b) } else { (b, a) };
            let v = self.nodes.velocity.get(free);
            let m = self.nodes.mass[free];
            let q = -m * heal / (dp + heal) * (v - v.dot(chord) * chord);
            self.kick_node(free, q / m);
            let at = self.nodes.position.get(fixed);
            self.react_at(fixed, -q, at);
        }
        // The reaction on an immovable end, `j` the impulse the pair's
        // other node gave it.
        for (i, other, j) in [(a, b, -j_b), (b, a, j_b)] {
            if self.weight(i, other) == 0.0 {
                self.react(i, j);
            }
        }
        true
    }

    /// The inverse masses node `c` and the ends `a`, `b` of a link move
    /// with in a node–link push: as [`Self::weight`], the link held when
    /// both its ends are.
    fn link_weights(&self, [c, a, b]: [usize; 3]) -> [f64; 3] {
        let link_held = self.held[a] != FREE && self.held[b] != FREE;
        let w = |i: usize, other_held: bool| {
            if self.held[i] == FREE || other_held {
                self.nodes.inv_mass[i]
            } else {
                0.0
            }
        };
        let c_held = self.held[c] != FREE;
        [w(c, link_held), w(a, c_held), w(b, c_held)]
    }

    /// Pushes node `c` off the link `a–b` to `2r` from its closest point
    /// `q = (1 − t)·x_a + t·x_b` if it is closer there (`0 < t < 1`);
    /// whether it moved. The node pair's push ([`Self::pair`]) for the
    /// separation `D = x_c − q = Σ g_k·x_k`, `g = (1, −(1 − t), −t)` at
    /// `t` held fixed: each node moves by `g_k·w_k/W` of the change of `D`,
    /// `W = Σ g_k²·w_k` (the inverse mass of the pair's separation), so the
    /// impulses `g_k·Λ` sum to zero and their moment about the start
    /// positions, `D⁰ × Λ`, vanishes along `n⁰ = D⁰/|D⁰|`: momentum and
    /// angular momentum are kept as in a node pair.
    fn link(&mut self, trio: [usize; 3]) -> bool {
        let [c, a, b] = trio;
        let reach = self.reach;
        let p = &self.nodes.position;
        let Some((t, sep)) = inner_point(p.get(c), p.get(a), p.get(b)) else {
            return false;
        };
        let g = [1.0, t - 1.0, -t];
        let d = sep.length();
        if d >= reach * (1.0 - 1e-9) {
            return false;
        }
        let w = self.link_weights(trio);
        let total: f64 = (0..3).map(|k| g[k] * g[k] * w[k]).sum();
        if total == 0.0 {
            return false;
        }
        // (a free node the push would take into a body is held by it for
        // this pair, as in a node pair)
        let away = sep / d.max(f64::MIN_POSITIVE);
        let gap = reach - d;
        let mut held = [false; 3];
        for k in 0..3 {
            let i = trio[k];
            let to = p.get(i) + gap * g[k] * w[k] / total * away;
            if self.held[i] == FREE
                && let Some(body) = self.body_at(to)
            {
                held[k] = true;
                self.held[i] = body;
            }
        }
        let moved = self.push_link(trio, g, d);
        for (&i, h) in trio.iter().zip(held) {
            if h {
                self.held[i] = FREE;
            }
        }
        moved
    }

    /// [`Self::link`]'s push of `trio` with coefficients `g` (the
    /// separation `d` long), the holds set.
    fn push_link(&mut self, trio: [usize; 3], g: [f64; 3], d: f64) -> bool {
        let (reach, dt) = (self.reach, self.dt);
        let w = self.link_weights(trio);
        let total: f64 = (0..3).map(|k| g[k] * g[k] * w[k]).sum();
        if total == 0.0 {
            return false;
        }
        let (p, v) = (&self.nodes.position, &self.nodes.velocity);
        let sum = |f: &dyn Fn(usize) -> DVec3| (0..3).map(|k| g[k] * f(trio[k])).sum::<DVec3>();
        let sep = sum(&|i| p.get(i));
        let start = sum(&|i| p.get(i) - dt * v.get(i));
        let Some(PushLine {
            c,
            n0,
            chord,
            dp,
            heal,
        }) = PushLine::of(sep, d, start, reach)
        else {
            return false;
        };
        for k in 0..3 {
            let share = g[k] * w[k] / total;
            if share != 0.0 {
                self.move_node(trio[k], c * share * n0, heal * share * chord);
            }
        }
        // The shift turned the trio's angular momentum by
        // `(s/W)·chord × Σ g_k·v_k` (the movable nodes'); the impulses
        // `g_k·J`, `J = −s/(W·(d + s))·v_rel⊥`, turn it back (a held end's
        // share taken by its body or support).
        let v = &self.nodes.velocity;
        let rel: DVec3 = (0..3)
            .filter(|&k| w[k] > 0.0)
            .map(|k| g[k] * v.get(trio[k]))
            .sum();
        let turn = if heal > 0.0 {
            -heal / (total * (dp + heal)) * (rel - rel.dot(chord) * chord)
        } else {
            DVec3::ZERO
        };
        let push = c / (total * dt) * n0;
        for k in 0..3 {
            let i = trio[k];
            if w[k] > 0.0 {
                if heal > 0.0 {
                    self.kick_node(i, w[k] * g[k] * turn);
                }
            } else {
                // (the immovable node's share of both: its holder takes it)
                self.react(i, g[k] * push);
                if heal > 0.0 {
                    let at = self.nodes.position.get(i);
                    self.react_at(i, g[k] * turn, at);
                }
            }
        }
        true
    }

    /// The first body `x` lies inside at its pose at the step's end.
    fn body_at(&self, x: DVec3) -> Option<u32> {
        (0..self.bodies.len())
            .find(|&k| {
                let (r, t, lo, hi) = self.body_poses[k];
                x.cmpge(lo).all()
                    && x.cmple(hi).all()
                    && self.bodies[k].surface_point(x, r, t).is_some()
            })
            .map(|k| k as u32)
    }

    /// Moves node `i` by `dx` with velocity `dx/Δt` and by `shift`
    /// without; returns the impulse it took, N·s.
    fn move_node(&mut self, i: usize, dx: DVec3, shift: DVec3) -> DVec3 {
        let nodes = &mut *self.nodes;
        let m = nodes.mass[i];
        let (u, dv) = (nodes.velocity.get(i), dx / self.dt);
        let kick = 0.5 * self.dt * (nodes.inv_mass[i] * self.force.get(i) + self.gravity);
        self.sums.de += 0.5 * m * (2.0 * u + dv).dot(dv) - m * dv.dot(kick);
        self.sums.gravity_work += m * self.gravity.dot(dx + shift);
        self.sums.heal_work -= self.force.get(i).dot(shift);
        nodes.position.add(i, dx + shift);
        nodes.velocity.add(i, dv);
        self.rest.wake(i, i);
        m * dv
    }

    /// Changes node `i`'s velocity by `dv` where it is.
    fn kick_node(&mut self, i: usize, dv: DVec3) {
        let nodes = &mut *self.nodes;
        let m = nodes.mass[i];
        let u = nodes.velocity.get(i);
        let kick = 0.5 * self.dt * (nodes.inv_mass[i] * self.force.get(i) + self.gravity);
        self.sums.de += 0.5 * m * (2.0 * u + dv).dot(dv) - m * dv.dot(kick);
        nodes.velocity.add(i, dv);
    }

    /// The immovable node `i` got the impulse `j` from its pair: the body
    /// holding it, or its support, cancels it.
    fn react(&mut self, i: usize, j: DVec3) {
        // (about its start position, as the bodies' stage takes a node's
        // lever arm: the discrete angular momentum is kept)
        let at = self.nodes.position.get(i) - self.dt * self.nodes.velocity.get(i);
        self.react_at(i, j, at);
    }

    /// As [`Self::react`], the body's lever arm to `at`.
    fn react_at(&mut self, i: usize, j: DVec3, at: DVec3) {
        if self.held[i] != FREE {
            react_body(
                &mut self.bodies[self.held[i] as usize],
                at,
                j,
                &mut self.sums,
            );
            return;
        }
        // A support holds it: it gives the node −j.
        let u = self.nodes.velocity.get(i);
        self.sums.support_impulse -= j;
        self.sums.support_work -= j.dot(u);
        let supports = &mut *self.supports;
        if supports.track_impulses
            && let Ok(s) = supports.nodes.binary_search(&(i as u32))
        {
            supports.step_impulse[s] -= j;
            supports.contact_impulse[s] -= j;
        }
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
