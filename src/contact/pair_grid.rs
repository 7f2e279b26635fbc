//! The broad phase of contact between nodes: which pairs of nodes could
//! be closer than the contact distance `2r`.
//!
//! A Verlet list with a *budget* per node. Each node is *hashed* at a
//! position `h` into a uniform grid of cells and given a budget `b`; the
//! list holds pairs the topology does not exempt, and every pair it does
//! not hold is at least `G + b_i + b_j` apart as hashed, `G = 2r + s/2`
//! (`s` the skin). A node is hashed again (moved to its new cell, its
//! budget and pairs found afresh there) only once it has drifted more than
//! `b` from its `h`, so
//!
//! ```text
//! |x_i − x_j| ≥ |h_i − h_j| − b_i − b_j ≥ G   for every pair not listed:
//! ```
//!
//! every pair closer than `G` is listed, whatever the history of the
//! hashing. A node hashed at `h_i` looks at every node `j` hashed within
//! `G + 2B` of it (`B` the largest budget: the nodes beyond ask nothing of
//! `b_i`) and takes `b_i = min(B, |h_i − h_j| − G − b_j)` over them,
//! listing the pairs that would leave it less than `b_min`. Only `b_i`
//! changes, so every other node's budget still holds.
//!
//! No global rebuild: the nodes a body sets moving are hashed again as
//! they go, the rest of the sheet costs one distance test a step, made in
//! lanes by the kick–drift where it makes each new position
//! ([`DriftWatch`]; measured 21 M fewer instructions on the paper case than
//! the same test as a scan of its own). The cells live in a table of
//! doubly linked buckets (Ten Minute Physics' dense hash), so hashing a
//! node again allocates nothing. Pairs that have drifted apart
//! (`|x_i − x_j| > G + 4B + b_min`, so `|h_i − h_j| > G + b_i + b_j +
//! b_min`) are dropped when met ([`PairGrid::drop_pair`]).
//!
//! **In the plane of a flat sheet.** A sheet that starts flat (every node
//! within `2·2r` of one plane, normal `n`: one sheet, or layers of it) is
//! hashed and its drift measured *in that plane*: `h` is the plane
//! coordinates `(x·e₁, x·e₂)`, and the drift `|P·x − h|`. Projection never
//! lengthens a distance, `|P·(x_i − x_j)| ≤ |x_i − x_j|`, so the bound
//! above holds as it is, and a pair is dropped only once apart in the
//! plane too. An impact's bulge, or a sheet swinging through its normal,
//! then moves no node in the hash: only stretching, shear and folding do.
//! The cells are squares of a two-dimensional table that wraps round (a
//! torus a few cells larger than the sheet), `(G + 2B)/2` wide, 5 × 5
//! looked at. Budgets run from `b_min = s/4` to `B = 3s/4`: on a square
//! grid at the default radius the nearest unexempt node (a knight's move,
//! `√5·L`) leaves each node about `s`, where one `s/4` for all (a plain
//! Verlet list) hashed the paper case's nodes again about 3.5 times as
//! often (README, "Layered armour and self contact"); `B = 3s/4` rather
//! than `s` keeps the cells smaller (callgrind: 6 % fewer instructions on
//! the paper case, 2 % on two layers; `B = s/2`, `5s/8`, `5s/4` and `b_min
//! = s/8`, `s/2` were each measured worse). In space the budgets are all
//! `s/4`, the cells cubes `2r + s` wide, 3 × 3 × 3 looked at: a plain
//! Verlet list.
//!
//! **By height.** In the plane, stacked layers lie on top of each other:
//! every node of one is within `G` of the nodes above it *in the plane*,
//! though a layer's spacing apart in space. Each node also keeps its
//! hashed height `z = x·n` and a height budget `β` (none, `∞`, until a
//! pair needs one), and a pair not near in the plane may instead be held
//! apart by height, `|z_i − z_j| ≥ G + β_i + β_j`: a node is hashed
//! again once its height has drifted past `β` too. Looking around, node
//! `i` takes for such a pair half its margin `|z_i − z_j| − G` from `j`
//! (lowering `β_j`, never below `j`'s present height drift, which keeps
//! `j`'s own bound) and the rest for itself, or lists the pair if that
//! leaves it less than `s/16`. A node whose height outran its budget is
//! moving out of the plane (an impact's bulge): it lends no height budget
//! again, and its pairs are listed instead. So only the bulge's pairs
//! between layers are measured each step: on two layers of the paper's
//! sheet, 1.17 pairs a node-step against 4.98 with every stacked
//! neighbour listed. A stack counts as flat up to `2 · 2r` thick (three
//! layers `2r` apart).
//!
//! Exempt: two linked nodes and two nodes linked to a common node (a
//! sheet's rings touch their neighbours through their links, and the
//! diagonal of a square cell is `√2·L`). The exemptions are the network's
//! at the start, broken links included.

use glam::DVec3;
use std::collections::HashSet;
use std::hash::{BuildHasherDefault, Hasher};
use std::ops::Range;

/// No node (an empty link of a bucket's list).
const NONE: u32 = u32::MAX;

/// A sheet is hashed in its plane if its nodes lie within this many `2r`
/// of one (one sheet, or a stack of up to three layers `2r` apart).
const FLAT: f64 = 2.0;

/// A multiply–rotate hasher for the listed pairs' keys (rustc's Fx hash):
/// the keys are node indices, which no one chooses to collide.
#[derive(Default)]
struct PairHasher(u64);

impl Hasher for PairHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }
    fn write_u64(&mut self, k: u64) {
        self.0 = (self.0.rotate_left(5) ^ k).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
}

/// How a grid hashes its nodes: in space, or in the plane of a flat sheet.
#[derive(Clone, Copy, Debug)]
enum Frame {
    /// Positions as they are; cells are cubes, `3 × 3 × 3` looked at.
    Space,
    /// Positions by their plane coordinates and height `(x·e₁, x·e₂,
    /// x·n)`; cells are squares of a two-dimensional table (by plane
    /// coordinates), `5 × 5` looked at.
    Plane {
        /// The unit normal `n` of the plane.
        normal: DVec3,
        /// Two unit vectors spanning it, `e₁ × e₂ = n`.
        axes: [DVec3; 2],
        /// The table's size, `2^shift` cells along `e₁` and `mask_y + 1`
        /// along `e₂` (the cells wrap round: a torus).
        shift: u32,
        mask_x: i64,
        mask_y: i64,
    },
}

/// What a look around reads of a node: its hashed position `h` (in the
/// plane: `(u, v, z)`, its plane coordinates and height, m), its budget `b`
/// and height budget `β` (m; infinite: none), whether its height has
/// outrun a budget once (`rising`: it lends no height budget again), and
/// its neighbours in its bucket's list.
#[derive(Clone, Copy, Debug)]
struct Slot {
    h: DVec3,
    budget: f64,
    height: f64,
    rising: bool,
    next: u32,
    prev: u32,
}

/// The pairs of nodes that could touch (module docs).
#[derive(Clone, Debug)]
pub(crate) struct PairGrid {
    /// The contact distance `2r`, m.
    reach: f64,
    /// `G = 2r + s/2`: every unexempt pair closer than this is listed, m.
    listed: f64,
    /// The largest budget `B` and the smallest `b_min`, m; the smallest
    /// height budget, m.
    most: f64,
    least: f64,
    least_height: f64,
    /// The cells' width `c = (G + 2B)/k`, `k` cells looked at each side.
    cell: f64,
    span: i64,
    frame: Frame,
    /// Each node's hashed position, budget and bucket list links, in one
    /// record: what a look around reads of each node it meets.
    slots: Vec<Slot>,
    /// Each node's position where it was hashed (m, by component), and its
    /// budget and height budget squared (m²): what the drift test reads
    /// ([`DriftWatch`]).
    origin: [Vec<f64>; 3],
    budget2: Vec<f64>,
    height2: Vec<f64>,
    /// Each bucket's first node.
    head: Vec<u32>,
    /// Each node's bucket.
    bucket: Vec<u32>,
    /// The listed pairs, `i < j`.
    pairs: Vec<[u32; 2]>,
    /// The listed pairs as `i << 32 | j`.
    known: HashSet<u64, BuildHasherDefault<PairHasher>>,
    /// The exempt nodes of each node (compressed rows, each padded to a
    /// multiple of eight with [`NONE`]): node `i`'s are
    /// `exempt[start[i]..start[i + 1]]`.
    start: Vec<u32>,
    exempt: Vec<u32>,
    /// Nodes hashed again since the start.
    rehashed: u64,
}

impl PairGrid {
    /// The grid of `positions` with links `ends`, contact distance `reach`
    /// (`2r`, m) and skin `skin` (`s`, m): every unexempt pair closer than
    /// `2r + extra + s/2` is listed (`extra`, m: zero for the nodes' own
    /// contact, half the longest link covered where nodes also meet links,
    /// [`crate::contact::LinkContact`]).
    pub(crate) fn new(
        positions: &[DVec3],
        ends: &[[u32; 2]],
        reach: f64,
        skin: f64,
        extra: f64,
    ) -> Self {
        let n = positions.len();
        let (start, exempt) = exemptions(n, ends);
        let listed = reach + extra + 0.5 * skin;
        let normal = flat_normal(positions, FLAT * reach);
        // (in space the budgets are all `s/4`: every pair within `2r + s`
        // is listed, as in a plain Verlet list; in a plane a node may
        // drift up to `3s/4`, and looking two cells each side keeps the
        // cells small)
        let (most, least, span) = match normal {
            Some(_) => (0.75 * skin, 0.25 * skin, 2),
            None => (0.25 * skin, 0.25 * skin, 1),
        };
        let cell = (listed + 2.0 * most) / span as f64;
        let (frame, buckets) = match normal {
            Some(normal) => {
                let (e1, e2) = normal.any_orthonormal_pair();
                let extent = |e: DVec3| {
                    let (lo, hi) = positions.iter().fold((f64::MAX, f64::MIN), |(lo, hi), p| {
                        (lo.min(p.dot(e)), hi.max(p.dot(e)))
                    });
                    (((hi - lo) / cell).ceil() as usize + 2 * span as usize + 1)
                        .next_power_of_two()
                        .max(8)
                };
                let (mut nx, mut ny) = (extent(e1), extent(e2));
                // (no more buckets than four a node: a sparse sheet's
                // cells wrap round, which costs walks, never a pair)
                while nx * ny > 4 * n.next_power_of_two() && nx.max(ny) > 8 {
                    if nx >= ny {
                        nx /= 2;
                    } else {
                        ny /= 2;
                    }
                }
                let frame = Frame::Plane {
                    normal,
                    axes: [e1, e2],
                    shift: nx.trailing_zeros(),
                    mask_x: nx as i64 - 1,
                    mask_y: ny as i64 - 1,
                };
                (frame, nx * ny)
            }
            None => (Frame::Space, (2 * n).next_power_of_two().max(1)),
        };
        let mut grid = Self {
            reach,
            listed,
            most,
            least,
            least_height: 0.0625 * skin,
            cell,
            span,
            frame,
            slots: Vec::new(),
            origin: [
                positions.iter().map(|p| p.x).collect(),
                positions.iter().map(|p| p.y).collect(),
                positions.iter().map(|p| p.z).collect(),
            ],
            budget2: vec![most * most; n],
            height2: vec![f64::INFINITY; n],
            head: vec![NONE; buckets],
            bucket: vec![0; n],
            pairs: Vec::new(),
            known: HashSet::default(),
            start,
            exempt,
            rehashed: 0,
        };
        grid.slots = positions
            .iter()
            .map(|&p| Slot {
                h: grid.seen(p),
                budget: most,
                height: f64::INFINITY,
                rising: false,
                next: NONE,
                prev: NONE,
            })
            .collect();
        for i in 0..n {
            let b = grid.bucket_of(grid.cell_of(grid.slots[i].h));
            grid.insert(i, b);
        }
        grid.first_look();
        grid
    }

    /// The contact distance `2r`, m.
    pub(crate) fn reach(&self) -> f64 {
        self.reach
    }

    /// The listed pairs, `i < j`.
    pub(crate) fn pairs(&self) -> &[[u32; 2]] {
        &self.pairs
    }

    /// Nodes hashed again since the start (the broad phase's work).
    pub(crate) fn rehashed(&self) -> u64 {
        self.rehashed
    }

    /// A position as the hash sees it: itself in space, its plane
    /// coordinates and height `(p·e₁, p·e₂, p·n)` on a flat sheet.
    #[inline(always)]
    fn seen(&self, p: DVec3) -> DVec3 {
        match self.frame {
            Frame::Space => p,
            Frame::Plane {
                axes: [e1, e2],
                normal,
                ..
            } => DVec3::new(p.dot(e1), p.dot(e2), p.dot(normal)),
        }
    }

    /// The cell of a hashed position (in the plane, by its plane
    /// coordinates alone).
    fn cell_of(&self, h: DVec3) -> [i64; 3] {
        let c = self.cell;
        let z = match self.frame {
            Frame::Plane { .. } => 0,
            Frame::Space => floor(h.z / c),
        };
        [floor(h.x / c), floor(h.y / c), z]
    }

    fn bucket_of(&self, [x, y, z]: [i64; 3]) -> u32 {
        match self.frame {
            Frame::Plane {
                shift,
                mask_x,
                mask_y,
                ..
            } => ((x & mask_x) | ((y & mask_y) << shift)) as u32,
            Frame::Space => {
                let h = x.wrapping_mul(92_837_111)
                    ^ y.wrapping_mul(689_287_499)
                    ^ z.wrapping_mul(283_923_481);
                (h as u64 & (self.head.len() as u64 - 1)) as u32
            }
        }
    }

    fn insert(&mut self, i: usize, b: u32) {
        let first = self.head[b as usize];
        self.bucket[i] = b;
        self.slots[i].prev = NONE;
        self.slots[i].next = first;
        if first != NONE {
            self.slots[first as usize].prev = i as u32;
        }
        self.head[b as usize] = i as u32;
    }

    fn remove(&mut self, i: usize) {
        let (p, n) = (self.slots[i].prev, self.slots[i].next);
        if p == NONE {
            self.head[self.bucket[i] as usize] = n;
        } else {
            self.slots[p as usize].next = n;
        }
        if n != NONE {
            self.slots[n as usize].prev = p;
        }
    }

    /// Whether the topology exempts `(i, j)`: linked, or both linked to a
    /// common node (a scan of `i`'s row, a dozen nodes on a grid, eight at
    /// a time: no branch to mispredict within them).
    #[inline(always)]
    pub(crate) fn exempt(&self, i: usize, j: usize) -> bool {
        let row = &self.exempt[self.start[i] as usize..self.start[i + 1] as usize];
        let (eights, _) = row.as_chunks::<8>();
        eights
            .iter()
            .any(|e| e.iter().fold(false, |found, &e| found | (e == j as u32)))
    }

    /// The square of the distance between two hashed positions `d` apart
    /// as the hash measures it: by plane coordinates in a plane, m².
    #[inline(always)]
    fn hashed_distance2(&self, d: DVec3) -> f64 {
        match self.frame {
            Frame::Plane { .. } => d.x * d.x + d.y * d.y,
            Frame::Space => d.length_squared(),
        }
    }

    /// Lists the pair `(i, k)` unless it is listed.
    fn list(&mut self, i: usize, k: usize) {
        let pair = [i.min(k) as u32, i.max(k) as u32];
        if self.known.insert(pair_key(pair)) {
            self.pairs.push(pair);
        }
    }

    /// Sets node `m`'s budget to `b` (m).
    fn set_budget(&mut self, m: usize, b: f64) {
        self.slots[m].budget = b;
        self.budget2[m] = b * b;
    }

    /// Sets node `m`'s height budget to `β` (m; infinite: none).
    fn set_height(&mut self, m: usize, beta: f64) {
        self.slots[m].height = beta;
        self.height2[m] = beta * beta;
    }

    /// Node `i`'s budgets from the nodes hashed near `h_i`, and its pairs:
    /// for each unexempt `j` within `G + 2B` (in the plane of a flat sheet:
    /// by plane coordinates), either `b_i ≤ |h_i − h_j| − G − b_j`; or, in
    /// the plane, `β_i ≤ |z_i − z_j| − G − β_j` by heights (`β_j` lowered
    /// to half that margin, never below `j`'s present height drift, read
    /// from `x`: none at the start); or, where neither leaves `i` its
    /// smallest budget, the pair is listed.
    fn look_around(&mut self, i: usize, x: Option<[&[f64]; 3]>) {
        let window = self.listed + 2.0 * self.most;
        let (h, span) = (self.slots[i].h, self.span);
        let c = self.cell_of(h);
        let (layers, plane) = match self.frame {
            Frame::Plane { normal, .. } => (0, Some(normal)),
            Frame::Space => (span, None),
        };
        let lends = plane.is_some() && !self.slots[i].rising;
        let (mut budget, mut height) = (self.most, f64::INFINITY);
        for dz in -layers..=layers {
            for dy in -span..=span {
                for dx in -span..=span {
                    // (two cells sharing a bucket walk it twice: `known`
                    // lists a pair once)
                    let b = self.bucket_of([c[0] + dx, c[1] + dy, c[2] + dz]);
                    let mut j = self.head[b as usize];
                    while j != NONE {
                        let k = j as usize;
                        let slot = self.slots[k];
                        j = slot.next;
                        let d = slot.h - h;
                        let d2 = self.hashed_distance2(d);
                        if k == i || d2 >= window * window {
                            continue;
                        }
                        let clear = self.listed + slot.budget + budget;
                        if d2 >= clear * clear || self.exempt(i, k) {
                            continue;
                        }
                        let slack = d2.sqrt() - self.listed - slot.budget;
                        if slack >= self.least {
                            budget = slack;
                            continue;
                        }
                        if lends && !slot.rising {
                            let margin = d.z.abs() - self.listed;
                            let drift = match (x, plane) {
                                (Some(x), Some(n)) => {
                                    (x[0][k] * n.x + x[1][k] * n.y + x[2][k] * n.z - slot.h.z).abs()
                                }
                                _ => 0.0,
                            };
                            let lent = slot.height.min(drift.max(0.5 * margin));
                            if margin - lent >= self.least_height {
                                self.set_height(k, lent);
                                height = height.min(margin - lent);
                                continue;
                            }
                        }
                        self.list(i, k);
                    }
                }
            }
        }
        self.set_budget(i, budget);
        self.set_height(i, height);
    }

    /// The first budgets and pairs, each pair met once (from the node whose
    /// cell comes first, or the lower index in one cell): a pair not near
    /// gives each of its nodes half its margin in the plane (or space),
    /// or else, in the plane, half its margin in height; a pair for which
    /// neither leaves each node its smallest budget is listed.
    fn first_look(&mut self) {
        let window = self.listed + 2.0 * self.most;
        let span = self.span;
        let (layers, plane) = match self.frame {
            Frame::Plane { .. } => (0, true),
            Frame::Space => (span, false),
        };
        for i in 0..self.slots.len() {
            let h = self.slots[i].h;
            let c = self.cell_of(h);
            for dz in 0..=layers {
                for dy in -span..=span {
                    for dx in -span..=span {
                        // (the half of the cells around that come after
                        // this one; a bucket's nodes of other cells left)
                        if (dz, dy, dx) < (0, 0, 0) {
                            continue;
                        }
                        let cell = [c[0] + dx, c[1] + dy, c[2] + dz];
                        let mut j = self.head[self.bucket_of(cell) as usize];
                        while j != NONE {
                            let k = j as usize;
                            let slot = self.slots[k];
                            j = slot.next;
                            if self.cell_of(slot.h) != cell || ((dz, dy, dx) == (0, 0, 0) && k <= i)
                            {
                                continue;
                            }
                            let d = slot.h - h;
                            let d2 = self.hashed_distance2(d);
                            if d2 >= window * window || self.exempt(i, k) {
                                continue;
                            }
                            let half = 0.5 * (d2.sqrt() - self.listed);
                            let half_z = 0.5 * (d.z.abs() - self.listed);
                            if half >= self.least {
                                for m in [i, k] {
                                    self.set_budget(m, self.slots[m].budget.min(half));
                                }
                            } else if plane && half_z >= self.least_height {
                                for m in [i, k] {
                                    self.set_height(m, self.slots[m].height.min(half_z));
                                }
                            } else {
                                self.list(i, k);
                            }
                        }
                    }
                }
            }
        }
    }

    /// What the drift test reads (see [`DriftWatch`]): the pass that moves
    /// the nodes flags those past a budget, and [`Self::refresh`] hashes
    /// them again.
    pub(crate) fn watch(&self) -> DriftWatch<'_> {
        let normal = match self.frame {
            Frame::Plane { normal, .. } => normal,
            Frame::Space => DVec3::ZERO,
        };
        DriftWatch {
            origin: [&self.origin[0], &self.origin[1], &self.origin[2]],
            budget2: &self.budget2,
            height2: &self.height2,
            normal,
        }
    }

    /// Hashes again every node of `flagged` that has drifted past a budget
    /// from where it was hashed (a node not past, or met twice, is
    /// skipped), `x` the positions by component. Every node that moved
    /// since the last refresh must be in `flagged` if past: the
    /// kick–drift's flags (nodes it moved past a budget) and the nodes a
    /// body moved since.
    pub(crate) fn refresh(&mut self, flagged: &[u32], x: [&[f64]; 3]) {
        for &k in flagged {
            let k = k as usize;
            let p = DVec3::new(x[0][k], x[1][k], x[2][k]);
            if !self.watch().past(k, p) {
                continue;
            }
            let seen = self.seen(p);
            // (a node whose height outran its budget lends none again: it
            // is moving out of the plane, and its pairs are listed)
            if (seen.z - self.slots[k].h.z).powi(2) > self.height2[k] {
                self.slots[k].rising = true;
            }
            self.rehash(k, seen, x);
        }
    }

    /// The nodes of `nodes` past a budget at `x` (by component), pushed
    /// onto `out` in order: the drift test over a range, where no pass
    /// flagged them.
    #[cfg(test)]
    pub(crate) fn drifted(&self, nodes: Range<usize>, x: [&[f64]; 3], out: &mut Vec<u32>) {
        let watch = self.watch();
        out.extend(
            nodes
                .filter(|&k| watch.past(k, DVec3::new(x[0][k], x[1][k], x[2][k])))
                .map(|k| k as u32),
        );
    }

    /// The square of a distance as the hash sees it, m², as a function of
    /// the distance: in the plane of a flat sheet, else in space.
    pub(crate) fn seen_metric(&self) -> impl Fn(DVec3) -> f64 + use<> {
        let normal = match self.frame {
            Frame::Plane { normal, .. } => normal,
            Frame::Space => DVec3::ZERO,
        };
        move |d: DVec3| d.length_squared() - d.dot(normal).powi(2)
    }

    /// The distance (m) past which a listed pair may be dropped, in space
    /// and as the hash sees it: then `|h_a − h_b| ≥ G + b_a + b_b + b_min`,
    /// so the pair is not needed until one of its nodes is hashed again.
    pub(crate) fn far(&self) -> f64 {
        self.listed + 4.0 * self.most + self.least
    }

    /// Hashes node `i` again at `h` (as [`Self::seen`] gives it), `x` the
    /// positions by component.
    fn rehash(&mut self, i: usize, h: DVec3, x: [&[f64]; 3]) {
        let b = self.bucket_of(self.cell_of(h));
        if b != self.bucket[i] {
            self.remove(i);
            self.insert(i, b);
        }
        self.slots[i].h = h;
        for (axis, v) in self.origin.iter_mut().zip([x[0][i], x[1][i], x[2][i]]) {
            axis[i] = v;
        }
        self.rehashed += 1;
        self.look_around(i, Some(x));
    }

    /// Drops the listed pair `k` (its nodes have drifted apart); the last
    /// pair takes its place.
    pub(crate) fn drop_pair(&mut self, k: usize) {
        let pair = self.pairs.swap_remove(k);
        self.known.remove(&pair_key(pair));
    }

    /// The first listed pair closer than `2r` at `positions`, with its
    /// distance (m), the pairs in index order.
    pub(crate) fn first_overlap(&self, positions: &[DVec3]) -> Option<(u32, u32, f64)> {
        let mut pairs = self.pairs.clone();
        pairs.sort_unstable();
        pairs.into_iter().find_map(|[a, b]| {
            let d = (positions[b as usize] - positions[a as usize]).length();
            (d < self.reach).then_some((a, b, d))
        })
    }
}

/// The broad phase's drift test, for the pass that moves the nodes (the
/// kick–drift reads every awake node's new position anyway, so the test
/// costs a few lane operations there rather than a scan of its own): node
/// `k` at `x` has drifted `d = x − x_h` from where it was hashed, and is
/// *past* a budget when
///
/// ```text
/// |d|² − (d·n)² > b²   or   (d·n)² > β²
/// ```
///
/// (in the plane of a flat sheet, normal `n`: the drift in the plane and
/// in height; in space `n = 0`, and `β = ∞`).
#[derive(Clone, Copy, Debug)]
pub(crate) struct DriftWatch<'a> {
    /// Each node's position where hashed, by component, m.
    origin: [&'a [f64]; 3],
    /// Each node's budget and height budget squared, m².
    budget2: &'a [f64],
    height2: &'a [f64],
    /// The plane's unit normal; zero in space.
    normal: DVec3,
}

impl<'a> DriftWatch<'a> {
    /// The watch of the nodes `nodes` (index 0 its first).
    pub(crate) fn slice(&self, nodes: Range<usize>) -> Self {
        let o = self.origin;
        Self {
            origin: [
                &o[0][nodes.clone()],
                &o[1][nodes.clone()],
                &o[2][nodes.clone()],
            ],
            budget2: &self.budget2[nodes.clone()],
            height2: &self.height2[nodes],
            normal: self.normal,
        }
    }

    /// Whether node `k` at `x` is past a budget.
    #[inline(always)]
    pub(crate) fn past(&self, k: usize, x: DVec3) -> bool {
        let o = self.origin;
        let n = self.normal;
        past(
            [x.x - o[0][k], x.y - o[1][k], x.z - o[2][k]],
            n,
            self.budget2[k],
            self.height2[k],
        )
    }

    /// Whether any of the nodes `k..k + L` at `x` (by component, lane `l`
    /// node `k + l`) is past a budget: the test of [`Self::past`] in lanes,
    /// without a branch.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    pub(crate) fn any_past<const L: usize>(&self, k: usize, x: &[[f64; L]; 3]) -> bool {
        let lane = |s: &'a [f64]| -> &'a [f64; L] { s[k..k + L].try_into().expect("L lanes") };
        let (o0, o1, o2) = (
            lane(self.origin[0]),
            lane(self.origin[1]),
            lane(self.origin[2]),
        );
        let (b2, z2) = (lane(self.budget2), lane(self.height2));
        let mut far = false;
        for l in 0..L {
            let d = [x[0][l] - o0[l], x[1][l] - o1[l], x[2][l] - o2[l]];
            far |= past(d, self.normal, b2[l], z2[l]);
        }
        far
    }
}

/// The drift test of [`DriftWatch`] on one drift `d` (m), the budgets
/// squared `b2`, `z2` (m²): one expression for the lanes and one node.
#[inline(always)]
fn past(d: [f64; 3], n: DVec3, b2: f64, z2: f64) -> bool {
    let dn = d[0] * n.x + d[1] * n.y + d[2] * n.z;
    let dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    (dd - dn * dn > b2) | (dn * dn > z2)
}

/// A pair `[i, j]` as one key `i << 32 | j` (pairs in index order are
/// keys in order), and back.
#[inline(always)]
pub(crate) fn pair_key([i, j]: [u32; 2]) -> u64 {
    (u64::from(i) << 32) | u64::from(j)
}

/// See [`pair_key`].
#[inline(always)]
pub(crate) fn pair_of(key: u64) -> [u32; 2] {
    [(key >> 32) as u32, key as u32]
}

/// `⌊q⌋` as an integer, without a call (the baseline target has no
/// rounding instruction, and `f64::floor` calls the library's).
#[inline(always)]
fn floor(q: f64) -> i64 {
    let t = q as i64;
    t - i64::from((t as f64) > q)
}

/// The unit normal of the plane `positions` lie within `reach` (m) of,
/// if they do (a sheet, or layers of one, that starts flat), else `None`:
/// the best-fit plane's, the eigenvector of the smallest eigenvalue of the
/// scatter `C = Σ (x − c)(x − c)ᵀ` about the centroid `c`, by inverse
/// iteration from `(a − c) × (b − c)` (`a` the node furthest from `c`,
/// `b` the one furthest from the line `c–a`). (That first guess alone
/// tilts by the layers' spacing over the sheet's width between layers.)
fn flat_normal(positions: &[DVec3], reach: f64) -> Option<DVec3> {
    if positions.len() < 3 {
        return None;
    }
    let c = positions.iter().copied().sum::<DVec3>() / positions.len() as f64;
    let a = positions.iter().copied().max_by(|p, q| {
        (*p - c)
            .length_squared()
            .total_cmp(&(*q - c).length_squared())
    })? - c;
    let b = positions.iter().copied().max_by(|p, q| {
        ((*p - c).cross(a).length_squared()).total_cmp(&(*q - c).cross(a).length_squared())
    })? - c;
    let mut n = a.cross(b).try_normalize()?;
    let mut scatter = glam::DMat3::ZERO;
    for p in positions {
        let d = *p - c;
        scatter += glam::DMat3::from_cols(d * d.x, d * d.y, d * d.z);
    }
    // (a multiple of the identity moves no eigenvector, and keeps a flat
    // sheet's singular scatter invertible)
    let trace = scatter.x_axis.x + scatter.y_axis.y + scatter.z_axis.z;
    let inverse = (scatter + glam::DMat3::from_diagonal(DVec3::splat(1e-12 * trace))).inverse();
    if inverse.is_finite() {
        for _ in 0..8 {
            n = (inverse * n).try_normalize().unwrap_or(n);
        }
    }
    let thickness = positions
        .iter()
        .map(|p| (*p - c).dot(n).abs())
        .fold(0.0, f64::max);
    (thickness <= reach).then_some(n)
}

/// Each node's exempt nodes (compressed rows, each padded with [`NONE`] to
/// a multiple of eight, for [`PairGrid::exempt`]'s lanes): its neighbours
/// and theirs, itself left out, each once (in the order met). The neighbours are
/// gathered into compressed rows first (counted, then filled), and a row's
/// repeats are caught by a stamp per node: no row is sorted, and nothing
/// is allocated per node.
fn exemptions(n: usize, ends: &[[u32; 2]]) -> (Vec<u32>, Vec<u32>) {
    let (first, links) = incident_links(n, ends);
    let neighbours: Vec<u32> = (0..n)
        .flat_map(|i| {
            let row = &links[first[i] as usize..first[i + 1] as usize];
            row.iter().map(move |&l| {
                let [a, b] = ends[l as usize];
                if a as usize == i { b } else { a }
            })
        })
        .collect();
    let row = |i: usize| &neighbours[first[i] as usize..first[i + 1] as usize];
    let mut stamp = vec![u32::MAX; n];
    let mut start = Vec::with_capacity(n + 1);
    let mut exempt = Vec::with_capacity(8 * n);
    start.push(0);
    for i in 0..n {
        stamp[i] = i as u32;
        for &k in row(i) {
            for &m in std::iter::once(&k).chain(row(k as usize)) {
                if stamp[m as usize] != i as u32 {
                    stamp[m as usize] = i as u32;
                    exempt.push(m);
                }
            }
        }
        exempt.resize(exempt.len().next_multiple_of(8), NONE);
        start.push(exempt.len() as u32);
    }
    (start, exempt)
}

/// Each node's links, in index order, as compressed rows (counted, then
/// filled): node `i`'s are `links[start[i]..start[i + 1]]`. Returns
/// `(start, links)`.
pub(crate) fn incident_links(n: usize, ends: &[[u32; 2]]) -> (Vec<u32>, Vec<u32>) {
    let mut start = vec![0u32; n + 1];
    for &[a, b] in ends {
        start[a as usize + 1] += 1;
        start[b as usize + 1] += 1;
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut links = vec![0u32; start[n] as usize];
    for (l, &[a, b]) in ends.iter().enumerate() {
        for e in [a, b] {
            links[fill[e as usize] as usize] = l as u32;
            fill[e as usize] += 1;
        }
    }
    (start, links)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Uniform numbers in `[−½, ½)` from `seed` (a 64-bit LCG).
    fn uniform(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        }
    }

    /// Refreshes `grid` at `x`, then checks against every pair that each
    /// unexempt pair closer than `listed` (m) is listed, naming `when` if
    /// not; returns how many such pairs there are.
    fn refresh_and_check(grid: &mut PairGrid, x: &[DVec3], listed: f64, when: &str) -> usize {
        let by_axis: [Vec<f64>; 3] = [
            x.iter().map(|p| p.x).collect(),
            x.iter().map(|p| p.y).collect(),
            x.iter().map(|p| p.z).collect(),
        ];
        let x3 = [&by_axis[0][..], &by_axis[1], &by_axis[2]];
        // (the lanes' test, as the kick–drift makes it, is the one node
        // test's)
        let mut flagged = Vec::new();
        let full = x.len() / 8 * 8;
        for k in (0..full).step_by(8) {
            let lanes = x3.map(|a| -> [f64; 8] { a[k..k + 8].try_into().expect("8") });
            if grid.watch().any_past(k, &lanes) {
                grid.drifted(k..k + 8, x3, &mut flagged);
            } else {
                let mut none = Vec::new();
                grid.drifted(k..k + 8, x3, &mut none);
                assert!(none.is_empty(), "{when}: the lanes miss {none:?}");
            }
        }
        grid.drifted(full..x.len(), x3, &mut flagged);
        grid.refresh(&flagged, x3);
        let known: HashSet<[u32; 2]> = grid.pairs().iter().copied().collect();
        let mut near = 0;
        for a in 0..x.len() {
            for b in a + 1..x.len() {
                if grid.exempt(a, b) || (x[a] - x[b]).length() >= listed {
                    continue;
                }
                near += 1;
                assert!(
                    known.contains(&[a as u32, b as u32]),
                    "{when}: ({a}, {b}) {:e} m apart, not listed",
                    (x[a] - x[b]).length()
                );
            }
        }
        near
    }

    /// Every unexempt pair closer than `2r + s/2` is listed after each
    /// refresh, whatever the nodes did: a flat grid (hashed in its plane)
    /// bulged far out of it, shaken in it, and two of its nodes brought
    /// together straight across it; and the same grid crumpled in space
    /// (hashed in space).
    #[test]
    fn every_near_pair_is_listed_in_the_plane_and_in_space() {
        let (n, l) = (12usize, 1e-3);
        let (reach, skin) = (0.9e-3, 0.45e-3);
        let mut next = uniform(11);
        let tilt = glam::DQuat::from_rotation_x(0.4) * glam::DQuat::from_rotation_y(-0.3);
        let start: Vec<DVec3> = (0..n * n)
            .map(|k| tilt * DVec3::new((k % n) as f64 * l, (k / n) as f64 * l, 0.0))
            .collect();
        let mut ends = Vec::new();
        for k in 0..n * n {
            if k % n + 1 < n {
                ends.push([k as u32, k as u32 + 1]);
            }
            if k / n + 1 < n {
                ends.push([k as u32, (k + n) as u32]);
            }
        }
        for crumpled in [false, true] {
            let mut x = start.clone();
            if crumpled {
                for p in &mut x {
                    *p += DVec3::new(next(), next(), next()) * 6.0 * reach;
                }
            }
            let mut grid = PairGrid::new(&x, &ends, reach, skin, 0.0);
            assert_eq!(matches!(grid.frame, Frame::Plane { .. }), !crumpled);
            let up = tilt * DVec3::Z;
            for round in 0..200 {
                for (k, p) in x.iter_mut().enumerate() {
                    let (i, j) = ((k % n) as f64 - 5.5, (k / n) as f64 - 5.5);
                    // a bulge that grows out of the plane, and a shake in it
                    let bulge = 2e-4 * (-(i * i + j * j) / 8.0).exp();
                    *p += bulge * up + DVec3::new(next(), next(), next()) * 0.05 * skin;
                }
                if round == 100 {
                    // node 0 straight across onto node 30, out of the plane
                    x[0] = x[30] + 0.5 * reach * up;
                }
                let near = refresh_and_check(
                    &mut grid,
                    &x,
                    reach + 0.5 * skin,
                    &format!("round {round}, crumpled {crumpled}"),
                );
                if round == 100 && !crumpled {
                    assert!(near > 0, "the pair brought together is near");
                }
            }
        }
    }

    /// Two stacked layers of a tilted grid, 1.3 mm apart (`G = 1.125` mm):
    /// kept apart at the start by their heights, so nothing is listed;
    /// then both bulge together, shake in the plane, and the top one is
    /// pressed down into the bottom one's middle. After each refresh every
    /// unexempt pair closer than `G` is listed.
    #[test]
    fn pressed_layers_are_listed_where_they_meet() {
        let (n, l, gap) = (12usize, 1e-3, 1.3e-3);
        let (reach, skin) = (0.9e-3, 0.45e-3);
        let mut next = uniform(5);
        let tilt = glam::DQuat::from_rotation_x(-0.2) * glam::DQuat::from_rotation_y(0.5);
        let up = tilt * DVec3::Z;
        let mut x: Vec<DVec3> = (0..2 * n * n)
            .map(|k| {
                let (i, j, layer) = (k % n, (k / n) % n, k / (n * n));
                tilt * DVec3::new(i as f64 * l, j as f64 * l, layer as f64 * gap)
            })
            .collect();
        let mut ends = Vec::new();
        for layer in 0..2 {
            for k in 0..n * n {
                let o = (layer * n * n) as u32;
                if k % n + 1 < n {
                    ends.push([o + k as u32, o + k as u32 + 1]);
                }
                if k / n + 1 < n {
                    ends.push([o + k as u32, o + (k + n) as u32]);
                }
            }
        }
        let mut grid = PairGrid::new(&x, &ends, reach, skin, 0.0);
        assert!(matches!(grid.frame, Frame::Plane { .. }));
        assert!(grid.pairs().is_empty(), "{} pairs", grid.pairs().len());
        for round in 0..160 {
            for (k, p) in x.iter_mut().enumerate() {
                let (i, j, layer) = (
                    (k % n) as f64 - 5.5,
                    ((k / n) % n) as f64 - 5.5,
                    k / (n * n),
                );
                let bulge = 3e-5 * (-(i * i + j * j) / 10.0).exp();
                // both layers bulge; from round 60 the top one's middle is
                // pressed down through the gap
                let press = if layer == 1 && round >= 60 && i * i + j * j < 9.0 {
                    -1.2e-5
                } else {
                    0.0
                };
                *p += (bulge + press) * up + DVec3::new(next(), next(), next()) * 0.02 * skin;
            }
            refresh_and_check(&mut grid, &x, reach + 0.5 * skin, &format!("round {round}"));
        }
        assert!(!grid.pairs().is_empty(), "the pressed layers met");
    }

    /// Two layers of a tilted grid 1 mm apart (within `2r = 1.2` mm of their
    /// mid-plane) are hashed in their plane, its normal the tilt's; the
    /// cross product of two far corners alone tilts by the spacing over
    /// the width and would miss it.
    #[test]
    fn stacked_layers_are_hashed_in_their_plane() {
        let (n, l) = (21usize, 1e-3);
        let tilt = glam::DQuat::from_rotation_x(0.3) * glam::DQuat::from_rotation_z(0.2);
        let positions: Vec<DVec3> = (0..2 * n * n)
            .map(|k| {
                let (i, j, layer) = (k % n, (k / n) % n, k / (n * n));
                tilt * DVec3::new(i as f64 * l, j as f64 * l, layer as f64 * 1e-3)
            })
            .collect();
        let normal = flat_normal(&positions, 1.2e-3).expect("flat within 2r");
        assert!(
            normal.cross(tilt * DVec3::Z).length() < 1e-9,
            "{normal} against {}",
            tilt * DVec3::Z
        );
        assert_eq!(flat_normal(&positions, 0.4e-3), None, "thicker than 2r");
    }
}
