//! The broad phase of contact between nodes: which pairs of nodes could
//! be closer than the contact distance `2r`.
//!
//! A Verlet list with a skin `s` kept per node. Each node is *hashed* at a
//! position `h` into a uniform grid of cells `2r + s` wide, and the list
//! holds every pair with `|h_i − h_j| < 2r + s` that the topology does not
//! exempt. A node is hashed again (moved to its new cell, its pairs looked
//! up there) only once it has moved more than `s/4` from its `h`, so
//! every node stays within `s/4` of where it was hashed, and
//!
//! ```text
//! |x_i − x_j| < 2r + s/2   ⇒   |h_i − h_j| < 2r + s   ⇒   (i, j) is listed:
//! ```
//!
//! which pairs are listed depends on the history of the hashing, which
//! pairs closer than `2r + s/2` are never does.
//!
//! No global rebuild: the nodes a body sets moving are hashed again as
//! they go, the rest of the sheet costs one distance test a step. The
//! cells live in a spatial hash table (Ten Minute Physics' dense hash:
//! `2N` buckets of doubly linked nodes, a cell's bucket the xor of its
//! coordinates times three large primes), so hashing a node again costs
//! 27 bucket walks and no allocation. Pairs
//! that have drifted apart (`|x_i − x_j| > 2r + 1.5s`, so `|h_i − h_j| >
//! 2r + s`) may be dropped when met ([`PairGrid::drop_pair`]).
//!
//! **In the plane of a flat sheet.** A sheet that starts flat (every node
//! within `2r` of one plane, normal `n`: one sheet, or layers of it) is
//! hashed and its drift measured *in that plane*: `h` is the projection
//! `P·x = x − (x·n)·n`, and a node is hashed again once `|P·x − h| >
//! s/4`. Projection never lengthens a distance, `|P·(x_i − x_j)| ≤ |x_i −
//! x_j|`, so the implication above holds as it is, and a pair is dropped
//! only once apart in the plane too. An impact's bulge, or a sheet
//! swinging through its normal, then moves no node in the hash: only
//! stretching, shear and folding do. The cells are then one layer of
//! squares in the plane's coordinates: 9 to look around, not 27. On the
//! paper case with self contact, this more than halved the nodes hashed
//! again (0.0335 to 0.0152 a node-step) and took the run from 0.325 s to
//! 0.232 s, to the same bits; on two layers, 0.0346 to 0.0142 (README,
//! "Layered armour and self contact").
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

/// The pairs of nodes that could touch (module docs).
#[derive(Clone, Debug)]
pub(crate) struct PairGrid {
    /// The contact distance `2r`, m.
    reach: f64,
    /// The skin `s`, m.
    skin: f64,
    /// Each node's hashed position `h`, m.
    hashed: Vec<DVec3>,
    /// The same by component, for [`Self::refresh`]'s vector loop.
    hashed_by_axis: [Vec<f64>; 3],
    /// Each bucket's first node.
    head: Vec<u32>,
    /// Each node's bucket, and its neighbours in the bucket's list.
    bucket: Vec<u32>,
    next: Vec<u32>,
    prev: Vec<u32>,
    /// The listed pairs, `i < j`.
    pairs: Vec<[u32; 2]>,
    /// The listed pairs as `i << 32 | j`.
    known: HashSet<u64, BuildHasherDefault<PairHasher>>,
    /// The exempt nodes of each node (compressed rows, sorted): node `i`'s
    /// are `exempt[start[i]..start[i + 1]]`.
    start: Vec<u32>,
    exempt: Vec<u32>,
    /// Nodes hashed again since the start.
    rehashed: u64,
    /// The normal `n` of a sheet that starts flat (its nodes within `2r`
    /// of one plane), unit: positions are hashed and drift projected on
    /// its plane, `P·x = x − (x·n)·n` (module docs).
    normal: Option<DVec3>,
    /// Two unit vectors spanning that plane, `e₁ × e₂ = n`.
    axes: [DVec3; 2],
}

impl PairGrid {
    /// The grid of `positions` with links `ends`, contact distance `reach`
    /// (`2r`, m) and skin `skin` (m).
    pub(crate) fn new(positions: &[DVec3], ends: &[[u32; 2]], reach: f64, skin: f64) -> Self {
        let n = positions.len();
        let (start, exempt) = exemptions(n, ends);
        let buckets = (2 * n).next_power_of_two().max(1);
        let normal = flat_normal(positions, reach);
        let project = |p: DVec3| normal.map_or(p, |n| p - p.dot(n) * n);
        let hashed: Vec<DVec3> = positions.iter().map(|&p| project(p)).collect();
        let mut grid = Self {
            reach,
            skin,
            hashed_by_axis: [
                hashed.iter().map(|p| p.x).collect(),
                hashed.iter().map(|p| p.y).collect(),
                hashed.iter().map(|p| p.z).collect(),
            ],
            hashed,
            head: vec![NONE; buckets],
            bucket: vec![0; n],
            next: vec![NONE; n],
            prev: vec![NONE; n],
            pairs: Vec::new(),
            known: HashSet::default(),
            start,
            exempt,
            rehashed: 0,
            normal,
            axes: normal.map_or([DVec3::X, DVec3::Y], |n| {
                let (e1, e2) = n.any_orthonormal_pair();
                [e1, e2]
            }),
        };
        for i in 0..n {
            let b = grid.bucket_of(grid.cell(grid.hashed[i]));
            grid.insert(i, b);
        }
        for i in 0..n {
            grid.look_around(i);
        }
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

    /// The cell of a hashed position: in space, or by the plane's
    /// coordinates `(p·e₁, p·e₂)` on a flat sheet's plane (one layer of
    /// cells: 9 to look around, not 27).
    fn cell(&self, p: DVec3) -> [i64; 3] {
        let w = self.reach + self.skin;
        match self.normal {
            Some(_) => {
                let [e1, e2] = self.axes;
                [
                    (p.dot(e1) / w).floor() as i64,
                    (p.dot(e2) / w).floor() as i64,
                    0,
                ]
            }
            None => [
                (p.x / w).floor() as i64,
                (p.y / w).floor() as i64,
                (p.z / w).floor() as i64,
            ],
        }
    }

    fn bucket_of(&self, [x, y, z]: [i64; 3]) -> u32 {
        let h =
            x.wrapping_mul(92_837_111) ^ y.wrapping_mul(689_287_499) ^ z.wrapping_mul(283_923_481);
        (h as u64 & (self.head.len() as u64 - 1)) as u32
    }

    fn insert(&mut self, i: usize, b: u32) {
        let first = self.head[b as usize];
        self.bucket[i] = b;
        self.prev[i] = NONE;
        self.next[i] = first;
        if first != NONE {
            self.prev[first as usize] = i as u32;
        }
        self.head[b as usize] = i as u32;
    }

    fn remove(&mut self, i: usize) {
        let (p, n) = (self.prev[i], self.next[i]);
        if p == NONE {
            self.head[self.bucket[i] as usize] = n;
        } else {
            self.next[p as usize] = n;
        }
        if n != NONE {
            self.prev[n as usize] = p;
        }
    }

    /// Whether the topology exempts `(i, j)`: linked, or both linked to a
    /// common node.
    pub(crate) fn exempt(&self, i: usize, j: usize) -> bool {
        self.exempt[self.start[i] as usize..self.start[i + 1] as usize]
            .binary_search(&(j as u32))
            .is_ok()
    }

    /// Lists every pair of `i` with a node hashed within `2r + s` of `h_i`.
    fn look_around(&mut self, i: usize) {
        let w = self.reach + self.skin;
        let h = self.hashed[i];
        let c = self.cell(h);
        let layers = if self.normal.is_some() { 0 } else { 1 };
        for dz in -layers..=layers {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    // (two cells sharing a bucket walk it twice: `known`
                    // lists a pair once)
                    let b = self.bucket_of([c[0] + dx, c[1] + dy, c[2] + dz]);
                    let mut j = self.head[b as usize];
                    while j != NONE {
                        let k = j as usize;
                        j = self.next[k];
                        if k == i
                            || (self.hashed[k] - h).length_squared() >= w * w
                            || self.exempt(i, k)
                        {
                            continue;
                        }
                        let (a, b) = (i.min(k) as u32, i.max(k) as u32);
                        let key = (u64::from(a) << 32) | u64::from(b);
                        if !self.known.contains(&key) {
                            self.known.insert(key);
                            self.pairs.push([a, b]);
                        }
                    }
                }
            }
        }
    }

    /// Hashes again every node of `awake` that has moved more than `s/4`
    /// from where it was hashed, `x` its positions by component.
    pub(crate) fn refresh(&mut self, awake: Range<usize>, x: [&[f64]; 3]) {
        let limit = 0.0625 * self.skin * self.skin;
        let (lo, hi) = (awake.start, awake.end);
        let mut i = lo;
        while i < hi {
            // Eight at a time without a branch (a vector loop), then the
            // movers of a block that has one.
            let end = (i + 8).min(hi);
            let mut far = false;
            match self.normal {
                Some(n) => {
                    for k in i..end {
                        far |= self.drift2_in_plane(x, k, n) > limit;
                    }
                }
                None => {
                    for k in i..end {
                        far |= self.drift2(x, k) > limit;
                    }
                }
            }
            if far {
                for k in i..end {
                    let p = DVec3::new(x[0][k], x[1][k], x[2][k]);
                    let (drift2, p) = match self.normal {
                        Some(n) => (self.drift2_in_plane(x, k, n), p - p.dot(n) * n),
                        None => (self.drift2(x, k), p),
                    };
                    if drift2 > limit {
                        self.rehash(k, p);
                    }
                }
            }
            i = end;
        }
    }

    /// `|x_k − h_k|²`, m².
    #[inline(always)]
    fn drift2(&self, x: [&[f64]; 3], k: usize) -> f64 {
        let h = &self.hashed_by_axis;
        (x[0][k] - h[0][k]).powi(2) + (x[1][k] - h[1][k]).powi(2) + (x[2][k] - h[2][k]).powi(2)
    }

    /// `|P·x_k − h_k|² = |x_k − h_k|² − (x_k·n)²` (`h_k` is in the plane
    /// through the origin), m².
    #[inline(always)]
    fn drift2_in_plane(&self, x: [&[f64]; 3], k: usize, n: DVec3) -> f64 {
        let along = x[0][k] * n.x + x[1][k] * n.y + x[2][k] * n.z;
        self.drift2(x, k) - along * along
    }

    /// The square of the distance between `a` and `b` as the hash sees
    /// it: in the plane of a flat sheet, else in space, m².
    #[inline(always)]
    pub(crate) fn seen_distance2(&self, d: DVec3) -> f64 {
        match self.normal {
            Some(n) => d.length_squared() - d.dot(n).powi(2),
            None => d.length_squared(),
        }
    }

    /// Hashes node `i` again at `p`.
    fn rehash(&mut self, i: usize, p: DVec3) {
        let b = self.bucket_of(self.cell(p));
        if b != self.bucket[i] {
            self.remove(i);
            self.insert(i, b);
        }
        self.hashed[i] = p;
        for (axis, v) in self.hashed_by_axis.iter_mut().zip([p.x, p.y, p.z]) {
            axis[i] = v;
        }
        self.rehashed += 1;
        self.look_around(i);
    }

    /// Drops the listed pair `k` (its nodes have drifted apart); the last
    /// pair takes its place.
    pub(crate) fn drop_pair(&mut self, k: usize) {
        let [a, b] = self.pairs.swap_remove(k);
        self.known.remove(&((u64::from(a) << 32) | u64::from(b)));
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

/// Each node's exempt nodes (compressed rows, each row sorted): its
/// neighbours and theirs, itself left out.
fn exemptions(n: usize, ends: &[[u32; 2]]) -> (Vec<u32>, Vec<u32>) {
    let mut neighbours = vec![Vec::new(); n];
    for &[a, b] in ends {
        neighbours[a as usize].push(b);
        neighbours[b as usize].push(a);
    }
    let mut start = Vec::with_capacity(n + 1);
    let mut exempt = Vec::new();
    start.push(0);
    let mut row = Vec::new();
    for (i, ni) in neighbours.iter().enumerate() {
        row.clear();
        row.extend_from_slice(ni);
        for &k in ni {
            row.extend_from_slice(&neighbours[k as usize]);
        }
        row.sort_unstable();
        row.dedup();
        row.retain(|&k| k as usize != i);
        exempt.extend_from_slice(&row);
        start.push(exempt.len() as u32);
    }
    (start, exempt)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every unexempt pair closer than `2r + s/2` is listed after each
    /// refresh, whatever the nodes did: a flat grid (hashed in its plane)
    /// bulged far out of it, shaken in it, and two of its nodes brought
    /// together straight across it; and the same grid crumpled in space
    /// (hashed in space).
    #[test]
    fn every_near_pair_is_listed_in_the_plane_and_in_space() {
        let (n, l) = (12usize, 1e-3);
        let (reach, skin) = (0.9e-3, 0.45e-3);
        let mut seed = 11u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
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
            let mut grid = PairGrid::new(&x, &ends, reach, skin);
            assert_eq!(grid.normal.is_some(), !crumpled);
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
                let by_axis: [Vec<f64>; 3] = [
                    x.iter().map(|p| p.x).collect(),
                    x.iter().map(|p| p.y).collect(),
                    x.iter().map(|p| p.z).collect(),
                ];
                grid.refresh(0..n * n, [&by_axis[0], &by_axis[1], &by_axis[2]]);
                let listed: HashSet<[u32; 2]> = grid.pairs().iter().copied().collect();
                let mut near = 0;
                for a in 0..n * n {
                    for b in a + 1..n * n {
                        if grid.exempt(a, b) || (x[a] - x[b]).length() >= reach + 0.5 * skin {
                            continue;
                        }
                        near += 1;
                        assert!(
                            listed.contains(&[a as u32, b as u32]),
                            "round {round}, crumpled {crumpled}: ({a}, {b}) {:e} m apart, not listed",
                            (x[a] - x[b]).length()
                        );
                    }
                }
                if round == 100 && !crumpled {
                    assert!(near > 0, "the pair brought together is near");
                }
            }
        }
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
