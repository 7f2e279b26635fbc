//! Contact between the sheet's own nodes inside the large step: IPC's
//! barrier (`contact.rs`'s `b`) on the gap of every pair of nodes the
//! topology does not exempt (the explicit step's [`PairGrid`] exemptions:
//! linked, or linked to a common node),
//!
//! ```text
//! B(x) = κ·Σ_(i,j) b(g_ij)      g_ij = |x_i − x_j| − ρ_ij      ρ_ij = 2r
//! f_i = −κ·b'(g)·n      f_j = −f_i      n = (x_i − x_j)/|x_i − x_j|
//! K = κ·b''(g)·[n⊗n, −n⊗n; −n⊗n, n⊗n]
//! ```
//!
//! (the curvature term `κ·b'·(I − n⊗n)/|x_i − x_j|` is negative and dropped,
//! IPC's projection to a positive semi-definite Hessian), with IPC's
//! CCD-filtered line search: no Newton step goes past the first time any
//! pair's gap would fall to a tenth of what it is, so no iterate takes a
//! node through another part of the sheet, or through another sheet
//! joined to it. Equal and opposite forces: momentum is kept.
//!
//! The pairs are found afresh on each Newton step's line `x + α·δ`,
//! `α ∈ [0, 1]`: a spatial hash of the nodes' swept boxes, then each
//! pair's exact closest approach along the line (the relative motion is
//! linear in `α`), so the energy the line search reads is `B`'s wherever
//! it looks. A pair that starts the step closer than `2r` (an overlap an
//! explicit step left, or a scene set up so) gets `ρ_ij` a gap `d̂` below
//! its start distance (at least half of it): it holds no energy at the
//! start and comes no closer.
//!
//! **Nodes and links.** Where the explicit step's links take part (a
//! radius below `L/√6`, `contact/link_contact.rs`), a node `c` and an
//! intact link `a–b` neither of whose ends is exempt from it are a pair
//! too, of gap `g = |D| − ρ`, `D = x_c − q`, `q = (1 − t)·x_a + t·x_b` the
//! link's closest point (`t` clamped to `[0, 1]`: the distance to the
//! segment, smooth outside it). With `g_k = (1, −(1 − t), −t)` its force
//! on node `k` is `g_k·(−κ·b'·n)` (`t` minimises the distance, so this is
//! the gradient) and its stiffness `κ·b''·g gᵀ ⊗ n⊗n` (the terms of `t`'s
//! and `n`'s change dropped, as the pairs' curvature). Its swept box is
//! the union of its ends'; its first time along a line is found by
//! conservative advancement (the distance changes no faster than
//! `max(|u_c − u_a|, |u_c − u_b|)` per unit `α`, the relative step of `c`
//! to either end: each point of the link moves by a mix of its ends'
//! steps), so no iterate takes a node through a link.

use super::contact::barrier;
use super::start::Start;
use crate::contact::{LinkContact, PairGrid};
use glam::DVec3;
use std::cell::RefCell;

/// A swept box spanning more cells than this is paired by a scan of
/// every node instead.
const MAX_CELLS: usize = 512;

/// No link: a pair of two nodes.
const NO_LINK: u32 = u32::MAX;

/// One pair that the line in hand may bring within the gap.
#[derive(Clone, Copy, Debug)]
pub(super) struct Pair {
    /// Its nodes, `a < b`; or a node `a` and a link `link` (`b` unused).
    pub(super) a: u32,
    pub(super) b: u32,
    link: u32,
    /// Its contact distance `ρ`, m.
    reach: f64,
}

/// One pair within the gap at some positions.
#[derive(Clone, Copy, Debug)]
pub(super) struct PairTouch {
    /// Its nodes: two, or a node and a link's ends (`len` of them), with
    /// the coefficients `g_k` of their separation `D = Σ g_k·x_k`.
    pub(super) nodes: [usize; 3],
    pub(super) coef: [f64; 3],
    pub(super) len: usize,
    /// The link of a node–link pair, for its ends' block.
    pub(super) link: Option<usize>,
    /// Along `D`, unit.
    pub(super) normal: DVec3,
    /// `[κ·b, −κ·b', κ·b'']`: energy (J), the push on `a` along the
    /// normal (N), the stiffness (N/m).
    pub(super) terms: [f64; 3],
}

/// The barrier between the sheet's own nodes over one attempt (module
/// docs).
pub(super) struct PairBarrier<'a> {
    grid: &'a PairGrid,
    /// The links, where they take part, and which are intact.
    links: Option<(&'a LinkContact, Vec<bool>)>,
    /// `2r`, m.
    reach: f64,
    /// d̂, m.
    gap: f64,
    /// κ, N/m.
    stiffness: f64,
    x0: Vec<DVec3>,
    free: Vec<bool>,
    /// The listed pairs (a Verlet list, see [`Self::set_line`]).
    listed: RefCell<Vec<Pair>>,
    /// The pairs of the line in hand: the listed pairs it may bring within
    /// the gap.
    line: RefCell<Vec<Pair>>,
    /// Each node's core when they were listed (see [`Self::set_line`]).
    core: RefCell<Vec<(DVec3, DVec3)>>,
}

impl<'a> PairBarrier<'a> {
    /// The barrier of a step `dt` (s) from `start` with gap `gap` (m), if
    /// `grid` (the sheet's self contact) is on. κ carries the sheet's
    /// weight and its fastest node's momentum over the step, `F = m·(|g| +
    /// |v|max/Δt)`, over `d̂`: one pair carrying all of it rests at about
    /// 0.6 `d̂` (as `contact.rs`'s body barrier).
    pub(super) fn of(
        grid: Option<&'a PairGrid>,
        links: Option<(&'a LinkContact, &[bool])>,
        start: &Start,
        dt: f64,
        gap: f64,
    ) -> Option<Self> {
        let grid = grid?;
        let (mut mass, mut fastest) = (0.0, 0.0f64);
        for i in (0..start.x0.len()).filter(|&i| start.free[i]) {
            mass += start.mass[i];
            fastest = fastest.max(start.v0[i].length());
        }
        let load = mass * (start.g.length() + fastest / dt);
        Some(Self {
            grid,
            links: links.map(|(l, intact)| (l, intact.to_vec())),
            reach: grid.reach(),
            gap,
            stiffness: load.max(f64::MIN_POSITIVE) / gap,
            x0: start.x0.clone(),
            free: start.free.clone(),
            line: RefCell::new(Vec::new()),
            listed: RefCell::new(Vec::new()),
            core: RefCell::new(Vec::new()),
        })
    }

    /// Pair `(a, b)`'s contact distance `ρ` (module docs), m.
    fn reach_of(&self, a: usize, b: usize) -> f64 {
        self.reach_at((self.x0[a] - self.x0[b]).length())
    }

    /// The contact distance `ρ` of a pair `d0` apart at the start, m.
    fn reach_at(&self, d0: f64) -> f64 {
        if d0 > self.reach {
            self.reach
        } else {
            (d0 - self.gap).max(0.5 * d0)
        }
    }

    /// Pair `c`'s nodes, coefficients `g_k` and separation `D = Σ g_k·x_k`
    /// at `x` (module docs).
    fn geometry(&self, c: &Pair, x: &[DVec3]) -> ([usize; 3], [f64; 3], usize, DVec3) {
        let (a, b) = (c.a as usize, c.b as usize);
        match self.link_ends(c) {
            None => ([a, b, b], [1.0, -1.0, 0.0], 2, x[a] - x[b]),
            Some([p, q]) => {
                let (t, sep) = segment_closest(x[a], x[p], x[q]);
                ([a, p, q], [1.0, t - 1.0, -t], 3, sep)
            }
        }
    }

    /// The ends of pair `c`'s link, if it is a node–link pair.
    fn link_ends(&self, c: &Pair) -> Option<[usize; 2]> {
        let (links, _) = self.links.as_ref()?;
        (c.link != NO_LINK).then(|| links.ends(c.link as usize).map(|i| i as usize))
    }

    /// The distance of pair `c` at `x` (between its nodes, or from its
    /// node to its link), m.
    fn distance(&self, c: &Pair, x: &[DVec3]) -> f64 {
        self.geometry(c, x).3.length()
    }

    /// The first `α ≥ 0` at which pair `c`, at `x` and moving by
    /// `step_of`, comes within a tenth of its gap there (as
    /// [`first_time`]), if it does for some `α ≤ 1`: exact for two nodes,
    /// by conservative advancement for a node and a link (module docs;
    /// after 64 advances, the `α` reached: no contact before it).
    fn first_time_of(
        &self,
        c: &Pair,
        x: &[DVec3],
        step_of: &impl Fn(usize) -> Option<DVec3>,
    ) -> Option<f64> {
        let u = |i: usize| step_of(i).unwrap_or(DVec3::ZERO);
        let Some([p, q]) = self.link_ends(c) else {
            let (a, b) = (c.a as usize, c.b as usize);
            return first_time(c.reach, x[a] - x[b], u(a) - u(b));
        };
        let a = c.a as usize;
        let speed = (u(a) - u(p)).length().max((u(a) - u(q)).length());
        let d = self.distance(c, x);
        let goal = c.reach + 0.1 * (d - c.reach).max(0.0);
        if speed == 0.0 {
            return None;
        }
        let mut alpha = 0.0;
        for _ in 0..64 {
            let at = |i: usize| x[i] + alpha * u(i);
            let left = segment_distance(at(a), at(p), at(q)) - goal;
            if left <= 1e-9 * c.reach {
                return Some(alpha);
            }
            alpha += left / speed;
            if alpha > 1.0 {
                return None;
            }
        }
        Some(alpha)
    }

    /// Makes the line in hand the line from `x` along `step_of` (`None`:
    /// the node does not move), `α ∈ [0, 1]`: the listed pairs whose
    /// closest approach on it (exact: the relative motion is linear in
    /// `α`) is within the gap of their contact distance. Every pair that
    /// comes that near is listed: the list is kept while each node's move stays inside its
    /// *core*, the box of its move when the list was made grown by a
    /// margin `r/2` on each side: two nodes within `ρ + d̂` of each other
    /// there have cores within `ρ + d̂`, so boxes grown by half that
    /// more overlap. Else it is made again there (a Verlet list over the
    /// Newton steps of one attempt, which shrink as Newton converges).
    pub(super) fn set_line(&self, x: &[DVec3], step_of: impl Fn(usize) -> Option<DVec3>) {
        let n = self.x0.len();
        let ends = |i: usize| {
            let q = x[i] + step_of(i).unwrap_or(DVec3::ZERO);
            (x[i].min(q), x[i].max(q))
        };
        let mut core = self.core.borrow_mut();
        let inside = |i: usize, c: &(DVec3, DVec3)| {
            let (lo, hi) = ends(i);
            lo.cmpge(c.0).all() && hi.cmple(c.1).all()
        };
        if !(core.len() == n && (0..n).all(|i| inside(i, &core[i]))) {
            self.list_again(&ends, &mut core);
        }
        // the listed pairs whose closest approach on the line is within
        // the gap (the relative motion is linear in α)
        let mut line = self.line.borrow_mut();
        line.clear();
        for c in self.listed.borrow().iter() {
            if let Some([p, q]) = self.link_ends(c) {
                // (within the gap somewhere on the line only if within it
                // plus the fastest relative step now: module docs)
                let a = c.a as usize;
                let u = |i: usize| step_of(i).unwrap_or(DVec3::ZERO);
                let speed = (u(a) - u(p)).length().max((u(a) - u(q)).length());
                if self.distance(c, x) - speed < c.reach + self.gap {
                    line.push(*c);
                }
                continue;
            }
            let (a, b) = (c.a as usize, c.b as usize);
            let p = x[a] - x[b];
            let u = step_of(a).unwrap_or(DVec3::ZERO) - step_of(b).unwrap_or(DVec3::ZERO);
            let uu = u.length_squared();
            let t = if uu > 0.0 {
                (-p.dot(u) / uu).clamp(0.0, 1.0)
            } else {
                0.0
            };
            if (p + t * u).length() < c.reach + self.gap {
                line.push(*c);
            }
        }
    }

    /// Lists the pairs again around the moves `ends` (each node's box),
    /// setting each node's core (see [`Self::set_line`]).
    fn list_again(&self, ends: &impl Fn(usize) -> (DVec3, DVec3), core: &mut Vec<(DVec3, DVec3)>) {
        let n = self.x0.len();
        let margin = 0.25 * self.reach;
        core.clear();
        core.extend((0..n).map(|i| {
            let (lo, hi) = ends(i);
            (lo - margin, hi + margin)
        }));
        let half = 0.5 * (self.reach + self.gap);
        let boxes: Vec<(DVec3, DVec3)> = core
            .iter()
            .map(|(lo, hi)| (*lo - half, *hi + half))
            .collect();
        let mut listed = self.listed.borrow_mut();
        listed.clear();
        let Some((links, intact)) = &self.links else {
            for [a, b] in overlapping(&boxes, 2.0 * (half + margin)) {
                self.list_nodes(a, b, &mut listed);
            }
            return;
        };
        // (with links: each intact link's box, its ends' boxes' union,
        // after the nodes' boxes)
        let mut boxes = boxes;
        let mut link_of = Vec::new();
        for l in (0..links.len()).filter(|&l| intact[l]) {
            let [p, q] = links.ends(l).map(|i| boxes[i as usize]);
            boxes.push((p.0.min(q.0), p.1.max(q.1)));
            link_of.push(l as u32);
        }
        for [a, b] in overlapping(&boxes, 2.0 * (half + margin)) {
            let (a_, b_) = (a as usize, b as usize);
            if b_ < n {
                self.list_nodes(a, b, &mut listed);
            } else if a_ < n {
                let link = link_of[b_ - n];
                let [p, q] = links.ends(link as usize).map(|i| i as usize);
                let exempt =
                    a_ == p || a_ == q || self.grid.exempt(a_, p) || self.grid.exempt(a_, q);
                if exempt || !(self.free[a_] || self.free[p] || self.free[q]) {
                    continue;
                }
                let d0 = segment_distance(self.x0[a_], self.x0[p], self.x0[q]);
                listed.push(Pair {
                    a,
                    b: a,
                    link,
                    reach: self.reach_at(d0),
                });
            }
        }
    }

    /// Lists the pair of nodes `a < b` unless exempt or both held.
    fn list_nodes(&self, a: u32, b: u32, listed: &mut Vec<Pair>) {
        let (a_, b_) = (a as usize, b as usize);
        if !(self.free[a_] || self.free[b_]) || self.grid.exempt(a_, b_) {
            return;
        }
        listed.push(Pair {
            a,
            b,
            link: NO_LINK,
            reach: self.reach_of(a_, b_),
        });
    }

    /// The longest fraction (at most 1) of the step `step_of` from `x` on
    /// the line in hand that keeps every pair's gap above a tenth of what
    /// it is at `x`: the first root of `|p + α·u| = ρ + g/10` (`p`, `u` the
    /// pair's separation and relative step).
    pub(super) fn longest_step(
        &self,
        x: &[DVec3],
        step_of: impl Fn(usize) -> Option<DVec3>,
    ) -> f64 {
        let mut top = 1.0f64;
        for c in self.line.borrow().iter() {
            if let Some(t) = self.first_time_of(c, x, &step_of) {
                top = top.min(t);
            }
        }
        top
    }

    /// Moves Newton's start `x` of each node of a pair that its move from
    /// the step's start would bring within a tenth of its start gap
    /// (or through its partner) back to where it was, until no pair does
    /// (at worst every node where it was, which is clear): no iterate
    /// starts on the far side of another part.
    pub(super) fn start_clear(&self, x: &mut [DVec3]) {
        for _ in 0..8 {
            let steps: Vec<DVec3> = x.iter().zip(&self.x0).map(|(x, x0)| *x - *x0).collect();
            self.set_line(&self.x0, |i| Some(steps[i]));
            let mut moved = false;
            for c in self.line.borrow().iter() {
                let step = |i: usize| Some(steps[i]);
                if self
                    .first_time_of(c, &self.x0, &step)
                    .is_some_and(|t| t < 1.0)
                {
                    let (nodes, _, len, _) = self.geometry(c, &self.x0);
                    for &i in &nodes[..len] {
                        x[i] = self.x0[i];
                    }
                    moved = true;
                }
            }
            if !moved {
                return;
            }
        }
        x.copy_from_slice(&self.x0);
    }

    /// Calls `f` with each pair of the line in hand within the gap at `x`.
    pub(super) fn touches(&self, x: &[DVec3], mut f: impl FnMut(PairTouch)) {
        for c in self.line.borrow().iter() {
            if let Some(t) = self.touch(c, x) {
                f(t);
            }
        }
    }

    fn touch(&self, c: &Pair, x: &[DVec3]) -> Option<PairTouch> {
        let (nodes, coef, len, to) = self.geometry(c, x);
        let d = to.length();
        let g = d - c.reach;
        if g >= self.gap {
            return None;
        }
        let floor = 1e-6 * self.gap;
        let [e, mut b1, mut b2] = barrier(g, self.gap);
        if g < floor {
            [_, b1, b2] = barrier(floor, self.gap);
        }
        Some(PairTouch {
            nodes,
            coef,
            len,
            link: (c.link != NO_LINK).then_some(c.link as usize),
            normal: if d > 0.0 { to / d } else { DVec3::Z },
            terms: [
                self.stiffness * e,
                -self.stiffness * b1,
                self.stiffness * b2,
            ],
        })
    }

    /// The barrier's energy at `x` on the line in hand, J (infinite if a
    /// pair is at or inside its contact distance).
    pub(super) fn energy(&self, x: &[DVec3]) -> f64 {
        let mut energy = 0.0;
        self.touches(x, |t| energy += t.terms[0]);
        energy
    }

    /// The barrier's energy at the step's start, J; then the line in hand
    /// becomes `x` standing still (the pairs within the gap there).
    pub(super) fn energy_at_start_then_at(&self, x: &[DVec3]) -> f64 {
        self.set_line(&self.x0, |_| None);
        let energy = self.energy(&self.x0);
        self.set_line(x, |_| None);
        energy
    }

    /// The unlinked node pairs (`a < b`) whose blocks the pairs of the
    /// line in hand within the gap at `x` need.
    pub(super) fn touching(&self, x: &[DVec3]) -> Vec<[u32; 2]> {
        let mut pairs = Vec::new();
        self.touches(x, |t| {
            push_blocks(&t.nodes[..t.len], t.link.is_some(), &mut pairs)
        });
        pairs
    }

    /// As [`Self::touching`], for the pairs within twice the gap at `x`
    /// (those a Newton step may bring within it).
    pub(super) fn nearly_touching(&self, x: &[DVec3]) -> Vec<[u32; 2]> {
        let mut pairs = Vec::new();
        for c in self.line.borrow().iter() {
            let (nodes, _, len, to) = self.geometry(c, x);
            if to.length() < c.reach + 2.0 * self.gap {
                push_blocks(&nodes[..len], len == 3, &mut pairs);
            }
        }
        pairs
    }

    /// The smallest distance less `2r` of the line in hand's pairs at
    /// `x`, m.
    pub(super) fn closest_gap(&self, x: &[DVec3]) -> Option<f64> {
        self.line
            .borrow()
            .iter()
            .map(|c| self.distance(c, x) - self.reach)
            .reduce(f64::min)
    }
}

/// The blocks (`a < b`) a pair of `nodes` needs beyond its links': both
/// of a node pair's; of a node and a link (`with_link`), the node's with
/// each end (the ends' is the link's own).
fn push_blocks(nodes: &[usize], with_link: bool, pairs: &mut Vec<[u32; 2]>) {
    let c = nodes[0] as u32;
    let others = if with_link {
        &nodes[1..3]
    } else {
        &nodes[1..2]
    };
    for &o in others {
        let o = o as u32;
        pairs.push([c.min(o), c.max(o)]);
    }
}

/// The distance from `c` to the segment `a–b`, m.
fn segment_distance(c: DVec3, a: DVec3, b: DVec3) -> f64 {
    segment_closest(c, a, b).1.length()
}

/// The closest point of the segment `a–b` to `c`: its place `t` in `[0,
/// 1]` (0 for a segment of no length) and the separation `c − q`, `q = a +
/// t·(b − a)` (m).
fn segment_closest(c: DVec3, a: DVec3, b: DVec3) -> (f64, DVec3) {
    let e = b - a;
    let ee = e.length_squared();
    let t = if ee > 0.0 {
        ((c - a).dot(e) / ee).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (t, c - a - t * e)
}

/// When the separation `p + α·u` of a pair with contact distance `reach`
/// (m) first comes within a tenth of its gap now, `|p + α·u| = ρ + g/10`,
/// if it does for some `α ≥ 0`.
fn first_time(reach: f64, p: DVec3, u: DVec3) -> Option<f64> {
    let d = p.length();
    let goal = reach + 0.1 * (d - reach).max(0.0);
    // |p + αu|² = goal²: uu·α² + 2pu·α + (pp − goal²) = 0
    let (uu, pu, cc) = (u.length_squared(), p.dot(u), d * d - goal * goal);
    if uu == 0.0 || pu >= 0.0 {
        return None;
    }
    let disc = pu * pu - uu * cc;
    if disc < 0.0 {
        return None;
    }
    let t = (-pu - disc.sqrt()) / uu;
    (t >= 0.0).then_some(t)
}

/// Every pair `a < b` of `boxes` that overlap, in order, by a cell list
/// of cells `cell` wide or the median box's size if larger: each box
/// listed in every cell it spans, sorted by cell, a pair taken in the one
/// cell that holds the low corner of the two boxes' overlap (so once,
/// without a set). A box spanning more than [`MAX_CELLS`] cells is tested
/// against every box instead.
fn overlapping(boxes: &[(DVec3, DVec3)], cell: f64) -> Vec<[u32; 2]> {
    let mut extents: Vec<f64> = boxes
        .iter()
        .map(|(lo, hi)| (*hi - *lo).max_element())
        .collect();
    if extents.is_empty() {
        return Vec::new();
    }
    let mid = extents.len() / 2;
    let median = *extents.select_nth_unstable_by(mid, f64::total_cmp).1;
    let w = cell.max(median);
    let index = |p: DVec3| {
        [
            (p.x / w).floor() as i64,
            (p.y / w).floor() as i64,
            (p.z / w).floor() as i64,
        ]
    };
    let mut listed: Vec<([i64; 3], u32)> = Vec::with_capacity(8 * boxes.len());
    let mut wide = Vec::new();
    for (i, (lo, hi)) in boxes.iter().enumerate() {
        let (l, h) = (index(*lo), index(*hi));
        let count: usize = (0..3).map(|k| (h[k] - l[k] + 1) as usize).product();
        if count > MAX_CELLS {
            wide.push(i as u32);
            continue;
        }
        for z in l[2]..=h[2] {
            for y in l[1]..=h[1] {
                for x in l[0]..=h[0] {
                    listed.push(([x, y, z], i as u32));
                }
            }
        }
    }
    listed.sort_unstable();
    let overlap = |a: usize, b: usize| {
        let ((la, ha), (lb, hb)) = (boxes[a], boxes[b]);
        la.cmple(hb).all() && lb.cmple(ha).all()
    };
    let mut pairs = Vec::new();
    let mut run = 0;
    while run < listed.len() {
        let key = listed[run].0;
        let end = run + listed[run..].partition_point(|e| e.0 == key);
        for k in run..end {
            let a = listed[k].1;
            for e in &listed[k + 1..end] {
                let b = e.1;
                let (a_, b_) = (a as usize, b as usize);
                if overlap(a_, b_) && index(boxes[a_].0.max(boxes[b_].0)) == key {
                    pairs.push([a.min(b), a.max(b)]);
                }
            }
        }
        run = end;
    }
    let narrow = pairs.len();
    for &a in &wide {
        for b in 0..boxes.len() as u32 {
            // (two wide boxes: once, from the lower)
            if a != b && overlap(a as usize, b as usize) && !(wide.contains(&b) && b < a) {
                pairs.push([a.min(b), a.max(b)]);
            }
        }
    }
    pairs.sort_unstable();
    if pairs.len() > narrow {
        pairs.dedup();
    }
    pairs
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The spatial hash finds exactly the overlapping pairs a scan of
    /// every pair finds, a box wider than the cell limit included.
    #[test]
    fn the_swept_boxes_hash_finds_every_overlap() {
        let mut seed = 7u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut boxes: Vec<(DVec3, DVec3)> = (0..300)
            .map(|_| {
                let lo = DVec3::new(next(), next(), next()) * 10.0;
                (lo, lo + DVec3::new(next(), next(), next()))
            })
            .collect();
        boxes.push((DVec3::splat(-50.0), DVec3::splat(50.0)));
        let found = overlapping(&boxes, 0.1);
        let mut all = Vec::new();
        for a in 0..boxes.len() {
            for b in a + 1..boxes.len() {
                let ((la, ha), (lb, hb)) = (boxes[a], boxes[b]);
                if la.cmple(hb).all() && lb.cmple(ha).all() {
                    all.push([a as u32, b as u32]);
                }
            }
        }
        assert!(all.len() > 300, "{}", all.len());
        assert_eq!(found, all);
    }

    /// Head on, `|d − α·s| = ρ + (d − ρ)/10` at `α = 0.9·(d − ρ)/s`; apart
    /// or sideways past the goal, never.
    #[test]
    fn a_pair_s_first_time_is_the_closed_form() {
        let (rho, d, s) = (1e-3, 1.5e-3, 2e-3);
        let t = first_time(rho, DVec3::new(d, 0.0, 0.0), DVec3::new(-s, 0.0, 0.0)).unwrap();
        assert!((t - 0.9 * (d - rho) / s).abs() < 1e-12, "{t}");
        assert_eq!(first_time(rho, DVec3::X * d, DVec3::X * s), None);
        assert_eq!(
            first_time(rho, DVec3::X * d, DVec3::new(-1e-4, 1.0, 0.0)),
            None
        );
    }

    /// The forces are minus the energy's gradient (central differences,
    /// to 1e-6 relative) and sum to zero; the stiffness along the normal
    /// is the push's derivative.
    /// A start at rest at `positions`, every node free and of 1 g, under
    /// gravity (which gives the barrier its stiffness).
    fn at_rest(positions: &[DVec3]) -> Start {
        let n = positions.len();
        Start {
            x0: positions.to_vec(),
            v0: vec![DVec3::ZERO; n],
            mass: vec![1e-3; n],
            free: vec![true; n],
            g: DVec3::new(0.0, 0.0, -9.81),
        }
    }

    #[test]
    fn the_pair_barrier_s_forces_are_its_energy_s_gradient() {
        let l = 1e-3;
        // two nodes of a line of three, and a far one the line does not exempt
        let positions = [
            DVec3::ZERO,
            DVec3::X * l,
            DVec3::X * 2.0 * l,
            DVec3::new(0.3e-3, 0.0, 1.02e-3),
        ];
        let grid = PairGrid::new(&positions, &[[0, 1], [1, 2]], l, 0.5 * l, 0.0);
        let start = at_rest(&positions);
        let gap = 1e-4;
        let p = PairBarrier::of(Some(&grid), None, &start, 1e-3, gap).unwrap();
        let x = positions.to_vec();
        p.set_line(&x, |_| None);
        let touching = p.touching(&x);
        assert_eq!(
            touching,
            vec![[0, 3]],
            "only the unexempt pair within the gap"
        );
        let mut force = [DVec3::ZERO; 4];
        let mut k = 0.0;
        p.touches(&x, |t| {
            force[t.nodes[0]] += t.terms[1] * t.normal;
            force[t.nodes[1]] -= t.terms[1] * t.normal;
            k = t.terms[2];
        });
        assert!((force[0] + force[3]).length() < 1e-12 * force[0].length());
        assert!(force[3].z > 0.0, "pushed apart");
        for axis in 0..3 {
            let h = 1e-9;
            let mut xp = x.clone();
            let mut xm = x.clone();
            xp[3][axis] += h;
            xm[3][axis] -= h;
            let fd = -(p.energy(&xp) - p.energy(&xm)) / (2.0 * h);
            assert!(
                (fd - force[3][axis]).abs() < 1e-6 * force[3].length(),
                "axis {axis}: {fd} against {}",
                force[3][axis]
            );
        }
        // along the normal: d(push)/dd = −κb'' (the push falls as the gap opens)
        let n = (x[3] - x[0]).normalize();
        let h = 1e-9;
        let push_at = |y: DVec3| {
            let mut xs = x.clone();
            xs[3] = y;
            let mut push = 0.0;
            p.touches(&xs, |t| push = t.terms[1]);
            push
        };
        let dk = -(push_at(x[3] + h * n) - push_at(x[3] - h * n)) / (2.0 * h);
        assert!((dk - k).abs() < 1e-6 * k, "{dk} against {k}");
    }

    /// A node over a link, not exempt from it: the forces `g_k·(−κb'·n)`
    /// are minus the energy's gradient for each of the three nodes
    /// (central differences, to 1e-6 relative), sum to zero and have no
    /// moment; a Newton step that would carry the node through the link
    /// is cut short of it.
    #[test]
    fn a_node_and_a_link_s_barrier_forces_are_its_energy_s_gradient() {
        use crate::contact::LinkContact;
        let l = 1e-3;
        // a link 0–1 and, far along a chain, a node 3 over the link's
        // inner point t = 0.3, 0.21 mm from it (2r = 0.2 mm)
        let positions = [
            DVec3::ZERO,
            DVec3::X * l,
            DVec3::new(5.0 * l, 0.0, 0.0),
            DVec3::new(0.3 * l, 0.0, 0.21e-3),
        ];
        let ends = [[0, 1], [2, 3]];
        let (reach, cover) = (0.2e-3, 2.0 * 5.0 * l);
        let grid = PairGrid::new(&positions, &ends, reach, 0.5 * reach, 0.5 * cover);
        let rest = [l, (positions[3] - positions[2]).length()];
        let links = LinkContact::new(4, &ends, &rest, cover);
        let intact = [true, true];
        let start = at_rest(&positions);
        let gap = 0.05e-3;
        let p = PairBarrier::of(Some(&grid), Some((&links, &intact)), &start, 1e-3, gap).unwrap();
        let x = positions.to_vec();
        p.set_line(&x, |_| None);
        assert_eq!(
            p.touching(&x),
            vec![[0, 3], [1, 3]],
            "the node's blocks with both ends"
        );
        let mut force = [DVec3::ZERO; 4];
        p.touches(&x, |t| {
            assert_eq!(t.len, 3);
            for k in 0..3 {
                force[t.nodes[k]] += t.coef[k] * t.terms[1] * t.normal;
            }
        });
        let total: DVec3 = force.iter().copied().sum();
        assert!(total.length() < 1e-12 * force[3].length(), "{force:?}");
        let moment: DVec3 = (0..4).map(|i| x[i].cross(force[i])).sum();
        assert!(
            moment.length() < 1e-12 * force[3].length() * l,
            "{moment:?}"
        );
        assert!(force[3].z > 0.0 && force[0].z < force[1].z, "{force:?}");
        for node in [0, 1, 3] {
            for axis in 0..3 {
                let h = 1e-10;
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[node][axis] += h;
                xm[node][axis] -= h;
                let fd = -(p.energy(&xp) - p.energy(&xm)) / (2.0 * h);
                assert!(
                    (fd - force[node][axis]).abs() < 1e-6 * force[3].length(),
                    "node {node} axis {axis}: {fd} against {}",
                    force[node][axis]
                );
            }
        }
        // a step carrying the node 0.5 mm down, through the link: cut
        // where the gap is a tenth of what it is
        let down = |i: usize| (i == 3).then_some(DVec3::new(0.0, 0.0, -0.5e-3));
        p.set_line(&x, down);
        let alpha = p.longest_step(&x, down);
        let z = 0.21e-3 - alpha * 0.5e-3;
        let goal = reach + 0.1 * (0.21e-3 - reach);
        assert!(
            z >= goal * (1.0 - 1e-6) && z < goal * 1.01,
            "stopped at {z:e}, goal {goal:e}"
        );
    }
}
