//! Contact between a node and a link (point–segment): where the nodes'
//! rings leave gaps that another node could pass between two linked
//! nodes, or through a cell.
//!
//! Two nodes `2r` apart cover a link of length `L` only while `L < 4r`
//! (a node crossing it at its middle is `L/2` from both ends), and the
//! middle of a square cell only while `L < 2√2·r` (its corners are
//! `L/√2` away); and just above that a ring resting in a cell's middle
//! leans on the four corners at a shallow angle, `sin θ = √(1 −
//! L²/8r²)` out of the sheet's plane, so the corners' pushes are mostly
//! sideways and a squeeze resolves slowly (measured: a sheet under a
//! patch offset half a cell, `r = 0.36·L`, left a gap of −3.6 µm). Below
//! `r = L/√6 ≈ 0.408·L` (`θ = 30°`), each intact link is also a segment
//! of contact radius `r` (the ring's wire along it, a capsule): a node
//! `c` the topology does not exempt from both its ends is kept `2r` from
//! the link's closest point
//!
//! ```text
//! q = (1 − t)·x_a + t·x_b,   t = (x_c − x_a)·(x_b − x_a)/|x_b − x_a|²  in (0, 1)
//! ```
//!
//! (at `t = 0` or `1` the closest point is an end, which the nodes' own
//! contact keeps). At the default radius `r = L/2` it is off: the rings
//! already cover the links and cells, and the bits are the nodes' own
//! contact's.
//!
//! **Broad phase.** A node within `ρ` of a link is within `ρ + ℓ/2` of
//! its nearer end (`ℓ` the link's length: every point of a segment is
//! within `ℓ/2` of an end), so the node grid ([`PairGrid`]) lists its
//! pairs out to `ℓ_c/2` farther (`ℓ_c`, the *cover*: 1.5 times the longest
//! link at the start), and each (node, link) is found from the listed
//! pair of the node and the link's nearer end, once. A link longer than
//! `0.866·ℓ_c` (the check reads the links' strains: [`Self::stretch_limit_sq`])
//! has the grid built again with a cover 1.5 times its length, before a
//! step's motion could take it past `ℓ_c`.
//!
//! Exempt: a node and a link one of whose ends is exempt from it (linked,
//! or linked to a common node), so a node never meets its own links or
//! its neighbours'.

use super::PairGrid;
use super::pair_grid::{incident_links, pair_key, pair_of};
use glam::DVec3;
use std::ops::Range;

/// The radius below which links take part, a fraction of the longest
/// link: `1/√6`, where a ring resting in a square cell's middle leans on
/// its corners at 30° (module docs).
pub(crate) const LINK_CONTACT_BELOW: f64 = 0.408_248_290_463_863;

/// The node–link part of a sheet's self contact (module docs).
#[derive(Clone, Debug)]
pub(crate) struct LinkContact {
    /// Each link's end nodes.
    ends: Vec<[u32; 2]>,
    /// Each node's links (compressed rows): node `i`'s are
    /// `links[start[i]..start[i + 1]]`.
    start: Vec<u32>,
    links: Vec<u32>,
    /// The cover `ℓ_c`, m: the longest link the grid's listing covers.
    cover: f64,
    /// The longest rest length, m.
    longest_rest: f64,
    /// The (node, link) pairs within `1.25·2r` this step, in index order.
    pub(crate) near: Vec<[u32; 2]>,
    keys: Vec<u64>,
    /// (node, link) pairs the narrow phase found within `1.25·2r`, since
    /// the start.
    pub(crate) pairs_near: u64,
}

impl LinkContact {
    /// The node–link contact of `n` nodes linked by `ends` with rest
    /// lengths `rest` (m), covering links up to `cover` long (m).
    pub(crate) fn new(n: usize, ends: &[[u32; 2]], rest: &[f64], cover: f64) -> Self {
        let (start, links) = incident_links(n, ends);
        Self {
            ends: ends.to_vec(),
            start,
            links,
            cover,
            longest_rest: rest.iter().copied().fold(0.0, f64::max),
            near: Vec::new(),
            keys: Vec::new(),
            pairs_near: 0,
        }
    }

    /// The cover `ℓ_c` (m): half of it is the node grid's extra listing
    /// distance.
    pub(crate) fn cover(&self) -> f64 {
        self.cover
    }

    /// The squared stretch `λ² = ℓ²/L0²` past which a link of the longest
    /// rest length would be longer than `0.866·ℓ_c`: where the grid must
    /// be built again (a shorter link is further from it).
    pub(crate) fn stretch_limit_sq(&self) -> f64 {
        0.75 * (self.cover / self.longest_rest).powi(2)
    }

    /// Link `l`'s end nodes.
    pub(crate) fn ends(&self, l: usize) -> [u32; 2] {
        self.ends[l]
    }

    /// The links of node `i`.
    pub(crate) fn links_of(&self, i: usize) -> &[u32] {
        &self.links[self.start[i] as usize..self.start[i + 1] as usize]
    }

    /// How many links.
    pub(crate) fn len(&self) -> usize {
        self.ends.len()
    }

    /// Calls `f(l, d²)` for each link `l` of node `end` that `skip(l,
    /// other end)` lets through, whose closest point to `xc` (m) is inside
    /// it, `d` from it (m), and of which `end` is the nearer end to `xc`
    /// (the lower index on a tie): so each (node, link) pair is met from
    /// one node pair only. `at` gives the positions (m).
    pub(crate) fn each_link_from_nearer_end(
        &self,
        xc: DVec3,
        end: usize,
        at: impl Fn(usize) -> DVec3,
        skip: impl Fn(usize, usize) -> bool,
        mut f: impl FnMut(u32, f64),
    ) {
        let xe = at(end);
        let de2 = (xc - xe).length_squared();
        for &l in self.links_of(end) {
            let [p, q] = self.ends[l as usize];
            let other = if p as usize == end { q } else { p } as usize;
            if skip(l as usize, other) {
                continue;
            }
            let xo = at(other);
            let do2 = (xc - xo).length_squared();
            if do2 < de2 || (do2 == de2 && other < end) {
                continue;
            }
            if let Some(d2) = inner_distance2(xc, xe, xo) {
                f(l, d2);
            }
        }
    }

    /// The near (node, link) pairs at `x` (by component): those of the
    /// listed pairs of `grid` with an awake node whose node is within
    /// `1.25·2r` of an intact link's inner points (`intact`), in index
    /// order (module docs). `reach` is `2r`, m.
    pub(crate) fn narrow_phase(
        &mut self,
        grid: &PairGrid,
        awake: Range<usize>,
        x: [&[f64]; 3],
        intact: &[bool],
        reach: f64,
    ) {
        let near2 = (1.25 * reach).powi(2);
        let filter = 1.25 * reach + 0.5 * self.cover;
        let at = |i: usize| DVec3::new(x[0][i], x[1][i], x[2][i]);
        let mut keys = std::mem::take(&mut self.keys);
        keys.clear();
        let (lo, len) = (awake.start, awake.len());
        for &[a, b] in grid.pairs() {
            let (a, b) = (a as usize, b as usize);
            let in_play = (a.wrapping_sub(lo) < len) | (b.wrapping_sub(lo) < len);
            if !in_play || (at(b) - at(a)).length_squared() >= filter * filter {
                continue;
            }
            for (c, end) in [(a, b), (b, a)] {
                let skip = |l: usize, o: usize| !intact[l] || o == c || grid.exempt(c, o);
                self.each_link_from_nearer_end(at(c), end, at, skip, |l, d2| {
                    if d2 < near2 {
                        keys.push(pair_key([c as u32, l]));
                    }
                });
            }
        }
        keys.sort_unstable();
        self.near.clear();
        self.near.extend(keys.iter().map(|&k| pair_of(k)));
        self.keys = keys;
        self.pairs_near += self.near.len() as u64;
    }

    /// The first (node, link) pair closer than `reach` (m) at `positions`
    /// whose closest point is inside the link, with its distance (m), in
    /// index order: an overlap at the start.
    pub(crate) fn first_overlap(
        &self,
        grid: &PairGrid,
        positions: &[DVec3],
        reach: f64,
    ) -> Option<(u32, u32, f64)> {
        let mut found: Option<(u32, u32, f64)> = None;
        for &[a, b] in grid.pairs() {
            for (c, end) in [(a as usize, b as usize), (b as usize, a as usize)] {
                let skip = |_: usize, o: usize| o == c || grid.exempt(c, o);
                self.each_link_from_nearer_end(
                    positions[c],
                    end,
                    |i| positions[i],
                    skip,
                    |l, d2| {
                        let key = (c as u32, l);
                        if d2 < reach * reach && found.is_none_or(|(fc, fl, _)| key < (fc, fl)) {
                            found = Some((key.0, key.1, d2.sqrt()));
                        }
                    },
                );
            }
        }
        found
    }
}

/// The square of the distance (m²) from `c` to the segment `a–b` where
/// its closest point is inside it (`0 < t < 1`); `None` where it is an
/// end (or the segment has no length).
#[inline]
pub(crate) fn inner_distance2(c: DVec3, a: DVec3, b: DVec3) -> Option<f64> {
    inner_point(c, a, b).map(|(_, sep)| sep.length_squared())
}

/// The closest point of the segment `a–b` to `c` where it is inside the
/// segment: its place `t` in `(0, 1)` and the separation `c − q`, `q =
/// a + t·(b − a)` (m); `None` where it is an end (or the segment has no
/// length).
#[inline]
pub(crate) fn inner_point(c: DVec3, a: DVec3, b: DVec3) -> Option<(f64, DVec3)> {
    let e = b - a;
    let t = (c - a).dot(e) / e.length_squared();
    (t > 0.0 && t < 1.0).then(|| (t, c - a - t * e))
}
