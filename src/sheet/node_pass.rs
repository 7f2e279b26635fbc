//! The node passes of a step, each one sweep over a strip of nodes in
//! lanes:
//!
//! ```text
//! kick–drift:   a = f/m + g,  v += ½Δt·a,  x += Δt·v                (+ contact candidates)
//! heat–kick:    θ += Q/(m·c),  a = f/m + g,  v += ½Δt·a,  measuring
//!               ½m(|v|² − (½Δt)²|a|²), m(θ − θ0), θ − θ0, max θ
//! ```
//!
//! A fixed node (inverse mass 0) is not kicked; its support supplies
//! `R = −f`, whose impulse and power the passes sum. Sums are kept per
//! block of [`NODE_BLOCK`] nodes, in [`LANES`] lanes by node index (a
//! node's lane is its index modulo `LANES`), so a block's sum has one
//! order whatever thread or awake range it is computed in.

use super::link_pass::{LANES, Lanes};
use crate::contact::{Candidate, DriftWatch};
use glam::DVec3;
use std::ops::Range;

/// Nodes per block of the node sums (strips of threads are cut at block
/// boundaries).
pub(crate) const NODE_BLOCK: usize = 512;

/// The blocks of `nodes` (node indices), as a range of block indices.
pub(super) fn blocks_of(nodes: &Range<usize>) -> Range<usize> {
    if nodes.is_empty() {
        return 0..0;
    }
    nodes.start / NODE_BLOCK..nodes.end.div_ceil(NODE_BLOCK)
}

/// What a kick–drift adds up over a block.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct KickSums {
    /// `Σ −f` over the supports, N.
    pub reaction: DVec3,
    /// `Σ −f·v` over the supports, W.
    pub support_power: f64,
    /// `Σ m·g·v` over the free nodes, W (gravity's power).
    pub gravity_power: f64,
}

/// What a heat–kick measures over a block.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct MeasureSums {
    /// `Σ ½m(|v|² − h²|a|²)`, J.
    pub kinetic: f64,
    /// `Σ m·(θ − θ0)`, kg·K.
    pub heat: f64,
    /// `Σ (θ − θ0)`, K.
    pub excess: f64,
    /// Highest temperature, K (−∞ for no node).
    pub max_temperature: f64,
    /// Supports, as in [`KickSums`].
    pub kick: KickSums,
}

impl MeasureSums {
    /// The sums of no node.
    pub fn empty() -> Self {
        Self {
            max_temperature: f64::NEG_INFINITY,
            ..Self::default()
        }
    }
}

/// A strip's node arrays for the kick–drift (index 0: the strip's first
/// node).
pub(crate) struct KickDriftNodes<'a> {
    pub position: [&'a mut [f64]; 3],
    pub velocity: [&'a mut [f64]; 3],
    pub force: [&'a [f64]; 3],
    pub inv_mass: &'a [f64],
    /// The self contact's drift test, if it is on (index 0: the strip's
    /// first node).
    pub watch: Option<DriftWatch<'a>>,
}

/// The lane sums of a block, added in a fixed tree.
#[inline(always)]
fn lanes_sum(a: &Lanes) -> f64 {
    ((a[0] + a[4]) + (a[2] + a[6])) + ((a[1] + a[5]) + (a[3] + a[7]))
}

/// A box nodes are tested against (the union of the bodies' swept boxes).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Probe {
    pub lo: DVec3,
    pub hi: DVec3,
}

/// `LANES` values of `s` from `i`: a whole chunk, or the tail padded with
/// `pad`.
#[inline(always)]
fn load(s: &[f64], i: usize, n: usize, pad: f64) -> Lanes {
    let mut v = [pad; LANES];
    v[..n].copy_from_slice(&s[i..i + n]);
    v
}

/// Stores the first `n` lanes of `v` into `s` from `i`.
#[inline(always)]
fn store(s: &mut [f64], i: usize, n: usize, v: &Lanes) {
    s[i..i + n].copy_from_slice(&v[..n]);
}

/// The inputs and outputs of one chunk of a node pass.
#[derive(Clone, Copy)]
struct NodeChunk {
    position: [Lanes; 3],
    velocity: [Lanes; 3],
    force: [Lanes; 3],
    heat: Lanes,
    temperature: Lanes,
    mass: Lanes,
    inv_mass: Lanes,
}

impl NodeChunk {
    /// A chunk of fixed nodes of unit mass at rest at `theta0`: it adds
    /// exact zeros to every sum.
    fn padding(theta0: f64) -> Self {
        Self {
            position: [[0.0; LANES]; 3],
            velocity: [[0.0; LANES]; 3],
            force: [[0.0; LANES]; 3],
            heat: [0.0; LANES],
            temperature: [theta0; LANES],
            mass: [1.0; LANES],
            inv_mass: [0.0; LANES],
        }
    }
}

/// The kick–drift of one chunk: `v += h·a`, `x += Δt·v`; returns the
/// positions before the drift and the kicks `h·a`.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn kick_drift_lanes(
    c: &mut NodeChunk,
    h: f64,
    dt: f64,
    g: [f64; 3],
    pulled: bool,
    s: &mut KickAcc,
) -> ([Lanes; 3], [Lanes; 3]) {
    let mut free = [0.0; LANES];
    for l in 0..LANES {
        free[l] = if c.inv_mass[l] > 0.0 { 1.0 } else { 0.0 };
    }
    let mut kick = [[0.0; LANES]; 3];
    let start = c.position;
    let mut fv = [0.0; LANES];
    for j in 0..3 {
        for l in 0..LANES {
            let f = c.force[j][l];
            let a = if pulled {
                c.inv_mass[l] * f + free[l] * g[j]
            } else {
                c.inv_mass[l] * f
            };
            kick[j][l] = h * a;
            c.velocity[j][l] += kick[j][l];
            s.reaction[j][l] -= (1.0 - free[l]) * f;
            fv[l] += f * c.velocity[j][l];
            c.position[j][l] += dt * c.velocity[j][l];
        }
    }
    for l in 0..LANES {
        s.support_power[l] -= (1.0 - free[l]) * fv[l];
    }
    if pulled {
        for l in 0..LANES {
            let v = &c.velocity;
            s.gravity_power[l] +=
                free[l] * c.mass[l] * (g[0] * v[0][l] + g[1] * v[1][l] + g[2] * v[2][l]);
        }
    }
    (start, kick)
}

/// Lane accumulators of a kick.
#[derive(Clone, Copy, Default)]
struct KickAcc {
    reaction: [Lanes; 3],
    support_power: Lanes,
    gravity_power: Lanes,
}

impl KickAcc {
    fn total(&self) -> KickSums {
        KickSums {
            reaction: DVec3::new(
                lanes_sum(&self.reaction[0]),
                lanes_sum(&self.reaction[1]),
                lanes_sum(&self.reaction[2]),
            ),
            support_power: lanes_sum(&self.support_power),
            gravity_power: lanes_sum(&self.gravity_power),
        }
    }
}

/// **Kick–drift** over `range` (strip indices; its start a multiple of
/// [`LANES`] from the block start; `mass` the masses of `range`):
/// `v += h·a`, `x += Δt·v`, the free nodes whose new position lies in
/// `probe` listed (node indices offset by `first`), and, with a drift
/// watch, the nodes whose new position is past a self-contact budget
/// pushed onto `drifted`. Returns the block's sums.
#[inline(always)]
#[allow(clippy::too_many_arguments, clippy::needless_range_loop)]
pub(crate) fn kick_drift(
    n: &mut KickDriftNodes<'_>,
    mass: &[f64],
    range: std::ops::Range<usize>,
    h: f64,
    dt: f64,
    gravity: DVec3,
    probe: Option<Probe>,
    first: usize,
    candidates: &mut Vec<Candidate>,
    drifted: &mut Vec<u32>,
) -> KickSums {
    let mut acc = KickAcc::default();
    let g = gravity.to_array();
    let pulled = gravity != DVec3::ZERO;
    let r = range.clone();
    let full = r.len() / LANES * LANES;
    let [x, y, z] = &mut n.position;
    let [vx, vy, vz] = &mut n.velocity;
    let [fx, fy, fz] = n.force;
    macro_rules! ch {
        ($s:expr) => {
            $s[r.start..r.start + full].as_chunks_mut::<LANES>().0
        };
    }
    macro_rules! chr {
        ($s:expr) => {
            $s[r.start..r.start + full].as_chunks::<LANES>().0
        };
    }
    let (cx, cy, cz) = (ch!(x), ch!(y), ch!(z));
    let (cvx, cvy, cvz) = (ch!(vx), ch!(vy), ch!(vz));
    let (cfx, cfy, cfz) = (chr!(fx), chr!(fy), chr!(fz));
    let cim = chr!(n.inv_mass);
    let cm = mass[..full].as_chunks::<LANES>().0;
    let k = cm.len();
    assert!(
        [
            cx.len(),
            cy.len(),
            cz.len(),
            cvx.len(),
            cvy.len(),
            cvz.len()
        ]
        .iter()
        .chain(&[cfx.len(), cfy.len(), cfz.len(), cim.len()])
        .all(|&l| l == k)
    );
    for c in 0..k {
        let mut chunk = NodeChunk {
            position: [cx[c], cy[c], cz[c]],
            velocity: [cvx[c], cvy[c], cvz[c]],
            force: [cfx[c], cfy[c], cfz[c]],
            heat: [0.0; LANES],
            temperature: [0.0; LANES],
            mass: cm[c],
            inv_mass: cim[c],
        };
        let (start, kick) = kick_drift_lanes(&mut chunk, h, dt, g, pulled, &mut acc);
        (cx[c], cy[c], cz[c]) = (chunk.position[0], chunk.position[1], chunk.position[2]);
        (cvx[c], cvy[c], cvz[c]) = (chunk.velocity[0], chunk.velocity[1], chunk.velocity[2]);
        let i = r.start + c * LANES;
        if let Some(p) = probe {
            probe_chunk(&chunk, &start, &kick, LANES, p, first + i, candidates);
        }
        // (read back from the stored chunk: the lanes stay in registers)
        if let Some(w) = &n.watch
            && w.any_past(i, &[cx[c], cy[c], cz[c]])
        {
            push_drifted(w, &[cx[c], cy[c], cz[c]], LANES, i, first, drifted);
        }
    }
    let tail = r.start + full..r.end;
    if !tail.is_empty() {
        let (i, m) = (tail.start, tail.len());
        let mut chunk = NodeChunk::padding(0.0);
        for j in 0..3 {
            chunk.position[j] = load(n.position[j], i, m, 0.0);
            chunk.velocity[j] = load(n.velocity[j], i, m, 0.0);
            chunk.force[j] = load(n.force[j], i, m, 0.0);
        }
        chunk.mass = load(mass, full, m, 1.0);
        chunk.inv_mass = load(n.inv_mass, i, m, 0.0);
        let (start, kick) = kick_drift_lanes(&mut chunk, h, dt, g, pulled, &mut acc);
        for j in 0..3 {
            store(n.position[j], i, m, &chunk.position[j]);
            store(n.velocity[j], i, m, &chunk.velocity[j]);
        }
        if let Some(p) = probe {
            probe_chunk(&chunk, &start, &kick, m, p, first + i, candidates);
        }
        if let Some(w) = &n.watch {
            push_drifted(w, &chunk.position, m, i, first, drifted);
        }
    }
    acc.total()
}

/// The first `m` nodes of a drifted chunk at `x` (its first node strip
/// node `i`, node `first + i`) past a self-contact budget, pushed onto
/// `drifted`: rare, so out of line.
#[cold]
#[inline(never)]
#[allow(clippy::needless_range_loop)]
fn push_drifted(
    w: &DriftWatch<'_>,
    x: &[Lanes; 3],
    m: usize,
    i: usize,
    first: usize,
    drifted: &mut Vec<u32>,
) {
    for l in 0..m {
        let at = DVec3::new(x[0][l], x[1][l], x[2][l]);
        if w.past(i + l, at) {
            drifted.push((first + i + l) as u32);
        }
    }
}

/// The first `m` nodes of a drifted chunk that are inside `p`,
/// as candidates (the chunk's first node is node `first`): a test of the
/// x and y coordinates in lanes (nearly every chunk is out on them), the
/// rest out of line.
#[inline(always)]
fn probe_chunk(
    c: &NodeChunk,
    start: &[Lanes; 3],
    kick: &[Lanes; 3],
    m: usize,
    p: Probe,
    first: usize,
    candidates: &mut Vec<Candidate>,
) {
    let [x, y, _] = &c.position;
    let mut any = 0u32;
    for l in 0..LANES {
        let inside = (x[l] >= p.lo.x) & (x[l] <= p.hi.x) & (y[l] >= p.lo.y) & (y[l] <= p.hi.y);
        any |= (inside as u32) << l;
    }
    if any != 0 {
        let (x, v, mass, inv_mass) = (c.position, c.velocity, c.mass, c.inv_mass);
        push_candidates(
            m,
            p,
            [x, v, *start, *kick],
            [mass, inv_mass],
            first,
            candidates,
        );
    }
}

/// The pushes of [`probe_chunk`]: rare, so out of line and by value.
#[cold]
#[inline(never)]
fn push_candidates(
    m: usize,
    p: Probe,
    [x, v, start, kick]: [[Lanes; 3]; 4],
    [mass, inv_mass]: [Lanes; 2],
    first: usize,
    candidates: &mut Vec<Candidate>,
) {
    for l in 0..m {
        let at = DVec3::new(x[0][l], x[1][l], x[2][l]);
        if at.cmpge(p.lo).all() && at.cmple(p.hi).all() {
            let start_l = DVec3::new(start[0][l], start[1][l], start[2][l]);
            let v_l = DVec3::new(v[0][l], v[1][l], v[2][l]);
            let kick_l = DVec3::new(kick[0][l], kick[1][l], kick[2][l]);
            candidates.push(Candidate::new(
                (first + l) as u32,
                [start_l, at, v_l, kick_l],
                mass[l],
                inv_mass[l] == 0.0,
            ));
        }
    }
}

/// A strip's node arrays for the heat–kick.
pub(crate) struct HeatKickNodes<'a> {
    pub velocity: [&'a mut [f64]; 3],
    /// `θ^n`, read.
    pub temperature: &'a [f64],
    /// `θ^{n+1}`, written (thermal field on).
    pub temperature_out: &'a mut [f64],
    pub force: [&'a [f64]; 3],
    pub heat: &'a [f64],
    pub inv_mass: &'a [f64],
}

/// Lane accumulators of a heat–kick.
#[derive(Clone, Copy)]
pub(crate) struct MeasureAcc {
    kinetic: Lanes,
    heat: Lanes,
    excess: Lanes,
    hot: Lanes,
    kick: KickAcc,
}

impl MeasureAcc {
    /// No node yet.
    pub fn new() -> Self {
        Self {
            kinetic: [0.0; LANES],
            heat: [0.0; LANES],
            excess: [0.0; LANES],
            hot: [f64::NEG_INFINITY; LANES],
            kick: KickAcc::default(),
        }
    }

    /// The lanes added in their fixed tree.
    pub fn total(&self) -> MeasureSums {
        MeasureSums {
            kinetic: lanes_sum(&self.kinetic),
            heat: lanes_sum(&self.heat),
            excess: lanes_sum(&self.excess),
            max_temperature: self.hot.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            kick: self.kick.total(),
        }
    }
}

/// The constants of a heat–kick.
#[derive(Clone, Copy, Debug)]
pub(crate) struct HeatKick {
    /// The half step, s.
    pub h: f64,
    /// m/s².
    pub gravity: DVec3,
    /// Update the temperatures.
    pub thermal: bool,
    /// J/(kg·K).
    pub specific_heat: f64,
    /// K.
    pub theta0: f64,
}

/// The heat–kick of one chunk, its first `m` lanes real.
#[inline(always)]
#[allow(clippy::too_many_arguments, clippy::needless_range_loop)]
fn heat_kick_lanes(
    c: &mut NodeChunk,
    m: usize,
    h: f64,
    g: [f64; 3],
    pulled: bool,
    thermal: bool,
    specific_heat: f64,
    theta0: f64,
    s: &mut MeasureAcc,
) {
    let mut free = [0.0; LANES];
    for l in 0..LANES {
        free[l] = if c.inv_mass[l] > 0.0 { 1.0 } else { 0.0 };
    }
    if thermal {
        for l in 0..LANES {
            c.temperature[l] += c.heat[l] / (c.mass[l] * specific_heat);
        }
    }
    let (mut a2, mut v2, mut fv) = ([0.0; LANES], [0.0; LANES], [0.0; LANES]);
    let h2 = h * h;
    for j in 0..3 {
        for l in 0..LANES {
            let f = c.force[j][l];
            let a = if pulled {
                c.inv_mass[l] * f + free[l] * g[j]
            } else {
                c.inv_mass[l] * f
            };
            c.velocity[j][l] += h * a;
            let v = c.velocity[j][l];
            a2[l] += a * a;
            v2[l] += v * v;
            fv[l] += f * v;
            s.kick.reaction[j][l] -= (1.0 - free[l]) * f;
        }
    }
    let theta = c.temperature;
    for l in 0..LANES {
        s.kinetic[l] += 0.5 * c.mass[l] * (v2[l] - h2 * a2[l]);
        s.heat[l] += c.mass[l] * (theta[l] - theta0);
        s.excess[l] += theta[l] - theta0;
        s.kick.support_power[l] -= (1.0 - free[l]) * fv[l];
    }
    for l in 0..LANES {
        // The tail's padding lanes leave the maximum alone.
        let t = if l < m { theta[l] } else { f64::NEG_INFINITY };
        s.hot[l] = s.hot[l].max(t);
    }
}

/// **Heat–kick** over `range` (strip indices; its start a multiple of
/// [`LANES`] from the block start, all of it in one block; `mass` the
/// masses of `range`): `θ^{n+1} = θ^n + Q/(m·c)` (thermal field on),
/// `v += h·a`, the block's sums added to `acc`.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
pub(crate) fn heat_kick(
    n: &mut HeatKickNodes<'_>,
    mass: &[f64],
    range: std::ops::Range<usize>,
    k: &HeatKick,
    acc: &mut MeasureAcc,
) {
    let (h, thermal, specific_heat, theta0) = (k.h, k.thermal, k.specific_heat, k.theta0);
    let g = k.gravity.to_array();
    let pulled = k.gravity != DVec3::ZERO;
    let r = range.clone();
    let full = r.len() / LANES * LANES;
    macro_rules! ch {
        ($s:expr) => {
            $s[r.start..r.start + full].as_chunks_mut::<LANES>().0
        };
    }
    macro_rules! chr {
        ($s:expr) => {
            $s[r.start..r.start + full].as_chunks::<LANES>().0
        };
    }
    {
        let [vx, vy, vz] = &mut n.velocity;
        let (cvx, cvy, cvz) = (ch!(vx), ch!(vy), ch!(vz));
        let ct = chr!(n.temperature);
        let cto = if thermal {
            ch!(n.temperature_out)
        } else {
            &mut [][..]
        };
        let [fx, fy, fz] = n.force;
        let (cfx, cfy, cfz) = (chr!(fx), chr!(fy), chr!(fz));
        let (cq, cim) = (chr!(n.heat), chr!(n.inv_mass));
        let cm = mass[..full].as_chunks::<LANES>().0;
        let k = cm.len();
        assert!(
            [
                cvx.len(),
                cvy.len(),
                cvz.len(),
                ct.len(),
                cfx.len(),
                cfy.len(),
                cfz.len()
            ]
            .iter()
            .chain(&[cq.len(), cim.len()])
            .all(|&l| l == k)
                && (!thermal || cto.len() == k)
        );
        for c in 0..k {
            let mut chunk = NodeChunk {
                position: [[0.0; LANES]; 3],
                velocity: [cvx[c], cvy[c], cvz[c]],
                force: [cfx[c], cfy[c], cfz[c]],
                heat: cq[c],
                temperature: ct[c],
                mass: cm[c],
                inv_mass: cim[c],
            };
            heat_kick_lanes(
                &mut chunk,
                LANES,
                h,
                g,
                pulled,
                thermal,
                specific_heat,
                theta0,
                acc,
            );
            (cvx[c], cvy[c], cvz[c]) = (chunk.velocity[0], chunk.velocity[1], chunk.velocity[2]);
            if thermal {
                cto[c] = chunk.temperature;
            }
        }
    }
    let tail = r.start + full..r.end;
    if !tail.is_empty() {
        let (i, m) = (tail.start, tail.len());
        let mut chunk = NodeChunk::padding(theta0);
        for j in 0..3 {
            chunk.velocity[j] = load(n.velocity[j], i, m, 0.0);
            chunk.force[j] = load(n.force[j], i, m, 0.0);
        }
        chunk.heat = load(n.heat, i, m, 0.0);
        chunk.temperature = load(n.temperature, i, m, theta0);
        chunk.mass = load(mass, full, m, 1.0);
        chunk.inv_mass = load(n.inv_mass, i, m, 0.0);
        heat_kick_lanes(
            &mut chunk,
            m,
            h,
            g,
            pulled,
            thermal,
            specific_heat,
            theta0,
            acc,
        );
        for j in 0..3 {
            store(n.velocity[j], i, m, &chunk.velocity[j]);
        }
        if thermal {
            store(n.temperature_out, i, m, &chunk.temperature);
        }
    }
}

/// The heat–kick of the nodes of a strip as they become ready, block by
/// block: each block's sums go to its slot when the block is done.
pub(crate) struct BlockedHeatKick {
    /// The block being summed.
    block: Option<usize>,
    acc: MeasureAcc,
}

impl BlockedHeatKick {
    /// Nothing done yet.
    pub fn new() -> Self {
        Self {
            block: None,
            acc: MeasureAcc::new(),
        }
    }

    /// Heat–kicks the nodes `nodes` (node indices, the start a multiple of
    /// [`LANES`]) of the strip starting at node `strip_start`, whose first
    /// block is `block0`, with `mass(b, r)` the masses of the nodes `r` of
    /// block `b`; finished blocks' sums go to `sums`.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn advance<'m>(
        &mut self,
        n: &mut HeatKickNodes<'_>,
        mass: impl Fn(usize, std::ops::Range<usize>) -> &'m [f64],
        nodes: std::ops::Range<usize>,
        strip_start: usize,
        block0: usize,
        k: &HeatKick,
        sums: &mut [MeasureSums],
    ) {
        let mut i = nodes.start;
        while i < nodes.end {
            let b = i / NODE_BLOCK;
            let end = nodes.end.min((b + 1) * NODE_BLOCK);
            if self.block != Some(b) {
                self.finish(block0, sums);
                self.block = Some(b);
            }
            let local = i - strip_start..end - strip_start;
            heat_kick(n, mass(b, i..end), local, k, &mut self.acc);
            i = end;
        }
    }

    /// Books the block being summed.
    pub fn finish(&mut self, block0: usize, sums: &mut [MeasureSums]) {
        if let Some(b) = self.block.take() {
            sums[b - block0] = self.acc.total();
            self.acc = MeasureAcc::new();
        }
    }
}
