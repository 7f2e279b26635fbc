//! What a sheet keeps for contact between its own nodes: the broad phase,
//! the narrow phase's pairs, and which nodes a body holds this step. The
//! stage that uses it is the sheet's (`sheet/self_contact.rs`).

use super::PairGrid;
use super::link_contact::{LINK_CONTACT_BELOW, LinkContact};
use super::pair_grid::{pair_key, pair_of};
use glam::{DQuat, DVec3};
use std::ops::Range;

/// The longest link the node–link broad phase covers, in the longest
/// rest length, where it is built ([`LinkContact`]; built again, covering
/// this many times the longest link then, once a link passes 0.87 of it).
pub(crate) const COVER: f64 = 1.5;

/// No body holds the node.
pub(crate) const FREE: u32 = u32::MAX;

/// A sheet's contact between its own nodes (module docs).
#[derive(Clone, Debug)]
pub(crate) struct SelfContact {
    pub(crate) grid: PairGrid,
    /// Contact between nodes and links, where the radius needs it
    /// ([`LinkContact`]: `r < L/√6`, `L` the longest link).
    pub(crate) links: Option<LinkContact>,
    /// The pairs within `1.25·2r` this step, in index order.
    pub(crate) near: Vec<[u32; 2]>,
    /// The nodes that may have drifted past a budget since the last
    /// narrow phase: the kick–drift's flags ([`crate::contact::DriftWatch`])
    /// and the nodes the bodies moved.
    pub(crate) flagged: Vec<u32>,
    /// The body index holding each node this step ([`FREE`]: none); only
    /// the entries of `held_list` are set.
    pub(crate) held: Vec<u32>,
    held_list: Vec<u32>,
    /// Each body's pose at the step's end (rotation, translation) and its
    /// box there, for the stage's test of a node pushed into a body
    /// (kept between steps, so that no step allocates).
    pub(crate) body_poses: Vec<(DQuat, DVec3, DVec3, DVec3)>,
    /// What the stage's sweeps keep between steps (see [`Sweeps`]).
    pub(crate) sweeps: Sweeps,
    /// Listed pairs tested in the narrow phase, since the start.
    pub(crate) pairs_tested: u64,
    /// Pairs the narrow phase found within `1.25·2r`, since the start.
    pub(crate) pairs_near: u64,
    /// The listed pairs a narrow phase drops, and the near pairs' keys
    /// for their sort (kept, so that no step allocates).
    drops: Vec<u32>,
    near_keys: Vec<u64>,
}

impl SelfContact {
    /// The contact of `positions`, linked by `ends` of rest lengths `rest`
    /// (m), at contact radius `radius` (m): skin `r`, so every pair closer
    /// than `2.5r` is listed; with links too below `L/√6`, covering
    /// links up to [`COVER`] times the longest rest length.
    pub(crate) fn new(positions: &[DVec3], ends: &[[u32; 2]], rest: &[f64], radius: f64) -> Self {
        let longest = rest.iter().copied().fold(0.0, f64::max);
        Self::covering(positions, ends, rest, radius, COVER * longest)
    }

    /// As [`Self::new`], the node–link contact (if on) covering links up to
    /// `cover` long (m).
    pub(crate) fn covering(
        positions: &[DVec3],
        ends: &[[u32; 2]],
        rest: &[f64],
        radius: f64,
        cover: f64,
    ) -> Self {
        let longest = rest.iter().copied().fold(0.0, f64::max);
        let links = (radius < LINK_CONTACT_BELOW * longest)
            .then(|| LinkContact::new(positions.len(), ends, rest, cover));
        let extra = links.as_ref().map_or(0.0, |l| 0.5 * l.cover());
        Self {
            grid: PairGrid::new(positions, ends, 2.0 * radius, radius, extra),
            links,
            near: Vec::new(),
            flagged: Vec::new(),
            held: vec![FREE; positions.len()],
            held_list: Vec::new(),
            body_poses: Vec::new(),
            sweeps: Sweeps::default(),
            pairs_tested: 0,
            pairs_near: 0,
            drops: Vec::new(),
            near_keys: Vec::new(),
        }
    }

    /// The contact radius `r`, m.
    pub(crate) fn radius(&self) -> f64 {
        0.5 * self.grid.reach()
    }

    /// The broad phase brought up to date with the positions `x` (by
    /// component) of the `flagged` nodes (every node that has moved past a
    /// budget is: the awake ones, whose positions the kick–drift tested,
    /// and those a body moved), then the narrow phase: `near`
    /// becomes the listed pairs with an awake node within `1.25·2r`
    /// (every one of which is listed, whatever the hashing's history), in
    /// index order.
    pub(crate) fn narrow_phase(&mut self, awake: Range<usize>, x: [&[f64]; 3]) {
        self.grid.refresh(&self.flagged, x);
        self.flagged.clear();
        let near2 = (1.25 * self.grid.reach()).powi(2);
        let far2 = self.grid.far().powi(2);
        let at = |i: usize| DVec3::new(x[0][i], x[1][i], x[2][i]);
        self.near.clear();
        let seen = self.grid.seen_metric();
        let (mut tested, mut drops) = (0, std::mem::take(&mut self.drops));
        let (lo, len) = (awake.start, awake.len());
        for (k, &[a, b]) in self.grid.pairs().iter().enumerate() {
            let (a_, b_) = (a as usize, b as usize);
            let d = at(b_) - at(a_);
            let d2 = d.length_squared();
            // (either node awake, without a branch)
            let in_play = (a_.wrapping_sub(lo) < len) | (b_.wrapping_sub(lo) < len);
            tested += u64::from(in_play);
            // (dropped only once apart as the hash sees them: in the plane
            // of a flat sheet, where a pair apart in space may still be
            // near, and no drift would list it again)
            if in_play && d2 > far2 && seen(d) > far2 {
                drops.push(k as u32);
            } else if in_play && d2 < near2 {
                self.near.push([a, b]);
            }
        }
        // (from the last: a pair moved into a dropped one's place is kept)
        for &k in drops.iter().rev() {
            self.grid.drop_pair(k as usize);
        }
        drops.clear();
        self.drops = drops;
        self.pairs_tested += tested;
        // (as keys `a << 32 | b`, one comparison each: measured a third
        // fewer instructions on two layers than sorting the pairs)
        let keys = &mut self.near_keys;
        keys.clear();
        keys.extend(self.near.iter().map(|&p| pair_key(p)));
        keys.sort_unstable();
        self.near.clear();
        self.near.extend(keys.iter().map(|&k| pair_of(k)));
        self.pairs_near += self.near.len() as u64;
    }

    /// Marks `node` as held by body `body` for this step.
    pub(crate) fn hold(&mut self, node: u32, body: u32) {
        self.held[node as usize] = body;
        self.held_list.push(node);
    }

    /// Clears the step's holds.
    pub(crate) fn release(&mut self) {
        for &i in &self.held_list {
            self.held[i as usize] = FREE;
        }
        self.held_list.clear();
    }
}

/// What the self-contact stage's Gauss–Seidel sweeps read to skip the
/// pairs that cannot move: a clock of pair visits (it only grows, over
/// the whole run), each node's clock reading when a push last moved it,
/// and each near pair's when last visited this step.
#[derive(Clone, Debug, Default)]
pub(crate) struct Sweeps {
    pub(crate) clock: u64,
    pub(crate) moved_at: Vec<u64>,
    pub(crate) visited_at: Vec<u64>,
    /// Each near (node, link) pair's clock reading when last visited
    /// this step.
    pub(crate) visited_links: Vec<u64>,
}
