//! The link pass: everything a link needs in a step, in one pass of lanes.
//!
//! Links are evaluated [`LANES`] at a time over coordinate arrays, segment
//! by segment (see `schedule.rs`): link `l0 + k` of a segment joins nodes
//! `a0 + k` and `b0 + k`, so every input is a contiguous load. For each
//! link, in this order (MODEL.md §2–3; the law functions of
//! [`crate::material`]):
//!
//! ```text
//! d = x_b − x_a,  λ² = |d|²/L0²,  E = strain(λ²)
//! E_f = (E_prev + E)/2  (explicit; E_prev ← E)   or  E  (trial: at x_φ)
//! σy = σy0 + d·(1 − θ/θ0),  θ = (θ_a + θ_b)/2
//! yields ⇔ S_f = 𝔼(E_f − Ep) > 0  and  κ²(E_f)·S_f² > σy²
//! Ep' = Ep + (Ep∞ − Ep)·(1 − e^{−aκ𝔼Δt/σy})               (yielding lanes)
//! q_p = V0·[W(E_f, Ep) − W(E_f, Ep')],  half to each end
//! ruptures ⇔ Ep' > Ep*:  V0·W(E_f, Ep') released, no force, no conduction
//! S = 𝔼·max(E − Ep_F, 0),  f_a = (A0/L0)·S·g(λ)·d = −f_b   (Ep_F = Ep', or Ep + φ(Ep' − Ep))
//! W = V0·½·S·(E − Ep_F),   k = (A0/L0)·tangent(𝔼, max(λ², 1), S)
//! q_c = kΔt·(A0/L0)·(θ_b − θ_a)/λ  into a, out of b
//! ```
//!
//! The flow rule runs in the lanes for the chunks that have a yielding
//! link (no list of flagged links, no second pass); a chunk where every end
//! temperature is equal skips the conduction's square root and division.
//! The forces and heats of a segment go to a small scratch (in L1) and are
//! then added to the end nodes, first to every `a` end, then to every `b`
//! end: each node's sum has a fixed order (segment by segment, `a` before
//! `b`), whoever evaluates the segment.

use super::lanes::{M8, V8};
use crate::material::LinkLaw;
use crate::material::flow_rule::{Softening, plastic_strain_increment};
use crate::material::heat::plastic_heat_of_increment;
use crate::material::link_law::stored_energy_density;

pub use super::lanes::LANES;

/// One value per lane.
pub(crate) type Lanes = [f64; LANES];

/// Most links a segment holds.
pub(crate) const SEGMENT: usize = 128;

/// The loop invariants of a pass.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LinkParameters {
    /// 𝔼, Pa.
    pub youngs: f64,
    /// The yield stress's softening with temperature.
    pub softening: Softening,
    /// The square of the yield stress at the hottest node, Pa²: no link
    /// yields below it.
    pub yield_floor_sq: f64,
    /// θ0, K (the padding of a segment's tail).
    pub theta0: f64,
    /// `a·Δt`, dimensionless.
    pub flow_rate_dt: f64,
    /// The rupture limit: Ep* on the plastic strain, or the strain `E` at
    /// the rupture stretch with `rupture_on_strain` (infinite with rupture
    /// off).
    pub rupture_strain: f64,
    /// Rupture when the link's strain `E` (not its plastic strain) passes
    /// `rupture_strain`: the engineering-stretch reading.
    pub rupture_on_strain: bool,
    /// `k·Δt`, J/(m·K) (zero with conduction off).
    pub conductivity_dt: f64,
    /// φ: the weight of the new plastic strain in a trial's forces.
    pub phi: f64,
    /// The share of a link's plastic heat each end gets (0.5: half).
    pub heat_share: f64,
}

/// What a segment's links add to the totals, in lanes (the tail's links
/// go to the lane of their position, so a segment's sum has one order).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct SegmentSums {
    /// Stored energy, J.
    pub elastic_energy: f64,
    /// Largest axial tangent stiffness, N/m.
    pub max_stiffness: f64,
    /// Plastic work of the step, J.
    pub plastic_work: f64,
    /// Stored energy of the links that ruptured, J.
    pub released: f64,
    /// Links that ruptured.
    pub ruptures: u32,
}

/// The node arrays a segment reads: positions and temperatures, from the
/// segment's first `a` and `b` node, `len` long.
pub(crate) struct SegmentNodes<'a> {
    pub xa: [&'a [f64]; 3],
    pub xb: [&'a [f64]; 3],
    pub theta_a: &'a [f64],
    pub theta_b: &'a [f64],
}

/// A segment's links, `len` long: their reference geometry (per link, or
/// one buffer for a segment of equal links), and their state, read and
/// (explicit) updated in place. The volume is `V0 = (A0/L0)·L0²`.
pub(crate) struct SegmentLinks<'a> {
    /// `1/L0²`, 1/m².
    pub inv_rest_length_sq: &'a [f64],
    /// `L0²`, m².
    pub rest_length_sq: &'a [f64],
    /// `E` of the last explicit pass (the strain at the start of the step).
    pub strain: &'a mut [f64],
    /// `Ep`.
    pub plastic_strain: &'a mut [f64],
    /// `A0/L0`, m (zero once ruptured).
    pub area_over_length: &'a mut [f64],
}

/// A trial's outputs, `len` long: the new plastic strain and whether the
/// link ruptures (1 or 0).
pub(crate) struct SegmentTrial<'a> {
    pub plastic_strain: &'a mut [f64],
    pub ruptured: &'a mut [f64],
}

/// Per-link results of a segment, before they are added to the nodes:
/// force on `a` (`−` on `b`), heat into `a` and into `b`, J.
pub(crate) struct Scratch {
    pub force: [[f64; SEGMENT]; 3],
    pub heat_a: [f64; SEGMENT],
    pub heat_b: [f64; SEGMENT],
}

impl Default for Scratch {
    fn default() -> Self {
        Self {
            force: [[0.0; SEGMENT]; 3],
            heat_a: [0.0; SEGMENT],
            heat_b: [0.0; SEGMENT],
        }
    }
}

/// What one compiled link pass does: its link law and which of its parts
/// run. One type per case the step meets ([`Pass`]), so each case is its
/// own compiled pass with the parts that are off compiled out.
pub(crate) trait PassConfig: Send + Sync + 'static {
    /// The link law.
    type Law: LinkLaw;
    /// An explicit pass: the links' new state in place and ruptures
    /// recorded (else a trial pass of the implicit iteration).
    const EXPLICIT: bool;
    /// The flow rule (and rupture) is on and `Δt > 0`.
    const PLASTIC: bool;
    /// Heat goes to the nodes.
    const THERMAL: bool;
    /// Conduction.
    const CONDUCT: bool;
}

/// The [`PassConfig`] of law `L` with the parts `EXPLICIT`, `PLASTIC`,
/// `THERMAL` and `CONDUCT`.
pub(crate) struct Pass<
    L,
    const EXPLICIT: bool,
    const PLASTIC: bool,
    const THERMAL: bool,
    const CONDUCT: bool,
>(std::marker::PhantomData<L>);

impl<
    L: LinkLaw,
    const EXPLICIT: bool,
    const PLASTIC: bool,
    const THERMAL: bool,
    const CONDUCT: bool,
> PassConfig for Pass<L, EXPLICIT, PLASTIC, THERMAL, CONDUCT>
{
    type Law = L;
    const EXPLICIT: bool = EXPLICIT;
    const PLASTIC: bool = PLASTIC;
    const THERMAL: bool = THERMAL;
    const CONDUCT: bool = CONDUCT;
}

/// Evaluates the `len ≤ SEGMENT` links of one segment into `scratch` (and,
/// explicit, their new state in place; trial, into `trial`). Ruptures go to
/// `ruptured`: the link's offset within the segment, and the fraction of
/// the step at which its plastic strain crossed `Ep*` (linearly
/// interpolated).
///
/// `C` says which law and which parts run ([`PassConfig`]).
///
/// Compiled on its own for each vector path (not inlined into the pass
/// that calls it): its registers are then allocated for the kernel alone,
/// whatever the pass around it holds. Inlined into the fused pass, the
/// kernel's code varied with unrelated changes to the crate (callgrind,
/// the avx2 path, the paper case: 1.41 G instructions at 460101e, 1.56 G
/// with the same kernel source at 4e63adc, spills in the lane operations).
#[inline]
#[allow(clippy::too_many_arguments)]
pub(crate) fn evaluate_segment<C: PassConfig>(
    p: &LinkParameters,
    len: usize,
    nodes: &SegmentNodes<'_>,
    links: &mut SegmentLinks<'_>,
    trial: Option<&mut SegmentTrial<'_>>,
    scratch: &mut Scratch,
    ruptured: &mut Vec<(u32, f64)>,
) -> SegmentSums {
    crate::simd::call(SegmentKernel::<C> {
        p,
        len,
        nodes,
        links,
        trial,
        scratch,
        ruptured,
        _law: std::marker::PhantomData,
    })
}

/// [`evaluate_segment`]'s arguments, as the kernel each vector path
/// compiles on its own.
struct SegmentKernel<'a, 'n, 'l, 't, C> {
    p: &'a LinkParameters,
    len: usize,
    nodes: &'a SegmentNodes<'n>,
    links: &'a mut SegmentLinks<'l>,
    trial: Option<&'a mut SegmentTrial<'t>>,
    scratch: &'a mut Scratch,
    ruptured: &'a mut Vec<(u32, f64)>,
    _law: std::marker::PhantomData<C>,
}

impl<C: PassConfig> crate::simd::Kernel for SegmentKernel<'_, '_, '_, '_, C> {
    type Output = SegmentSums;
    #[inline(always)]
    fn call(self) -> SegmentSums {
        segment_kernel::<C>(
            self.p,
            self.len,
            self.nodes,
            self.links,
            self.trial,
            self.scratch,
            self.ruptured,
        )
    }
}

/// [`evaluate_segment`]'s body, inlined into each path's copy.
///
/// It stays one function of about 140 lines: the strain, the flow rule,
/// plastic heat, rupture and the scatter of one chunk of links are one
/// pass over lanes held in registers, and split into calls the lanes
/// would go through memory between them (the link pass is the step's
/// cost; `benches/interleave.sh` against the plain spring stencil is what
/// would show it).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn segment_kernel<C: PassConfig>(
    p: &LinkParameters,
    len: usize,
    nodes: &SegmentNodes<'_>,
    links: &mut SegmentLinks<'_>,
    mut trial: Option<&mut SegmentTrial<'_>>,
    scratch: &mut Scratch,
    ruptured: &mut Vec<(u32, f64)>,
) -> SegmentSums {
    debug_assert!(len <= SEGMENT);
    let mut sums = LaneSums::new();
    let full = len / LANES * LANES;
    // Every input as whole chunks (no bounds check per load).
    fn whole(s: &[f64], full: usize) -> &[[f64; LANES]] {
        s[..full].as_chunks::<LANES>().0
    }
    let chunks = |s| whole(s, full);
    let (xa, xb) = (nodes.xa.map(chunks), nodes.xb.map(chunks));
    let (ta, tb) = (chunks(nodes.theta_a), chunks(nodes.theta_b));
    let (il, rl) = (
        chunks(links.inv_rest_length_sq),
        chunks(links.rest_length_sq),
    );
    let chunk_count = full / LANES;
    assert!(
        [
            xa[0].len(),
            xa[1].len(),
            xa[2].len(),
            xb[0].len(),
            xb[1].len(),
            xb[2].len()
        ]
        .iter()
        .chain(&[ta.len(), tb.len(), il.len(), rl.len()])
        .all(|&n| n == chunk_count)
            && links.strain.len() >= full
            && links.plastic_strain.len() >= full
            && links.area_over_length.len() >= full
    );
    let mut k = 0;
    for c in 0..chunk_count {
        let input = ChunkIn {
            xa: [V8(xa[0][c]), V8(xa[1][c]), V8(xa[2][c])],
            xb: [V8(xb[0][c]), V8(xb[1][c]), V8(xb[2][c])],
            theta_a: V8(ta[c]),
            theta_b: V8(tb[c]),
            inv_rest_length_sq: V8(il[c]),
            rest_length_sq: V8(rl[c]),
            strain: V8::load(links.strain, k),
            plastic_strain: V8::load(links.plastic_strain, k),
            area_over_length: V8::load(links.area_over_length, k),
        };
        let out = chunk::<C>(p, input, &mut sums);
        for j in 0..3 {
            out.force[j].store(&mut scratch.force[j], k);
        }
        if C::THERMAL {
            out.heat_a.store(&mut scratch.heat_a, k);
            out.heat_b.store(&mut scratch.heat_b, k);
        }
        if C::EXPLICIT {
            out.strain.store(links.strain, k);
            if C::PLASTIC {
                out.plastic_strain.store(links.plastic_strain, k);
            }
        } else if let Some(t) = trial.as_deref_mut() {
            out.plastic_strain.store(t.plastic_strain, k);
            mask_lanes(out.ruptured).store(t.ruptured, k);
        }
        if out.ruptured != 0 {
            if C::EXPLICIT {
                out.area_over_length.store(links.area_over_length, k);
            }
            let (old, new) = if p.rupture_on_strain {
                (input.strain, out.strain)
            } else {
                (input.plastic_strain, out.plastic_strain)
            };
            push_ruptures(out.ruptured, old, new, p.rupture_strain, k, ruptured);
        }
        k += LANES;
    }
    let n = len - full;
    if n > 0 {
        // The tail, padded with unit links of no area, volume or stiffness,
        // which add exact zeros.
        let load = |s: &[f64], pad: f64| V8::load_partial(s, k, n, pad);
        let input = ChunkIn {
            xa: [nodes.xa[0], nodes.xa[1], nodes.xa[2]].map(|a| load(a, 0.0)),
            xb: [
                load(nodes.xb[0], 1.0),
                load(nodes.xb[1], 0.0),
                load(nodes.xb[2], 0.0),
            ],
            theta_a: load(nodes.theta_a, p.theta0),
            theta_b: load(nodes.theta_b, p.theta0),
            inv_rest_length_sq: load(links.inv_rest_length_sq, 1.0),
            rest_length_sq: load(links.rest_length_sq, 1.0),
            strain: load(links.strain, 0.0),
            plastic_strain: load(links.plastic_strain, 0.0),
            area_over_length: load(links.area_over_length, 0.0),
        };
        let out = chunk::<C>(p, input, &mut sums);
        for j in 0..3 {
            out.force[j].store_partial(&mut scratch.force[j], k, n);
        }
        if C::THERMAL {
            out.heat_a.store_partial(&mut scratch.heat_a, k, n);
            out.heat_b.store_partial(&mut scratch.heat_b, k, n);
        }
        if C::EXPLICIT {
            out.strain.store_partial(links.strain, k, n);
            if C::PLASTIC {
                out.plastic_strain.store_partial(links.plastic_strain, k, n);
            }
        } else if let Some(t) = trial {
            out.plastic_strain.store_partial(t.plastic_strain, k, n);
            mask_lanes(out.ruptured).store_partial(t.ruptured, k, n);
        }
        if out.ruptured != 0 {
            if C::EXPLICIT {
                out.area_over_length
                    .store_partial(links.area_over_length, k, n);
            }
            let (old, new) = if p.rupture_on_strain {
                (input.strain, out.strain)
            } else {
                (input.plastic_strain, out.plastic_strain)
            };
            push_ruptures(out.ruptured, old, new, p.rupture_strain, k, ruptured);
        }
    }
    sums.total()
}

/// `1.0` in the lanes whose bit is set in `mask`, else `0.0`.
#[inline(always)]
fn mask_lanes(mask: u32) -> V8 {
    V8(std::array::from_fn(|l| {
        if mask & (1 << l) != 0 { 1.0 } else { 0.0 }
    }))
}

/// The links of a chunk (offsets from `k`) whose bit is set in `mask`,
/// with the fraction of the step at which their rupture measure (plastic
/// strain or strain) went from `old` past `limit` to `new` (linearly):
/// rare, out of line.
#[cold]
#[inline(never)]
fn push_ruptures(
    mask: u32,
    old: V8,
    new: V8,
    limit: f64,
    k: usize,
    ruptured: &mut Vec<(u32, f64)>,
) {
    for l in (0..LANES).filter(|l| mask & (1 << l) != 0) {
        let fraction = ((limit - old.0[l]) / (new.0[l] - old.0[l])).clamp(0.0, 1.0);
        ruptured.push(((k + l) as u32, fraction));
    }
}

/// One chunk's inputs.
#[derive(Clone, Copy)]
struct ChunkIn {
    xa: [V8; 3],
    xb: [V8; 3],
    theta_a: V8,
    theta_b: V8,
    inv_rest_length_sq: V8,
    rest_length_sq: V8,
    /// `E_prev`.
    strain: V8,
    plastic_strain: V8,
    area_over_length: V8,
}

/// One chunk's outputs.
struct ChunkOut {
    force: [V8; 3],
    heat_a: V8,
    heat_b: V8,
    /// `E` at the positions.
    strain: V8,
    /// The new plastic strain.
    plastic_strain: V8,
    /// With zeros where a link ruptured.
    area_over_length: V8,
    /// Bit `l` set: lane `l` ruptured.
    ruptured: u32,
}

/// The lane sums of a segment.
struct LaneSums {
    elastic: V8,
    stiffness: V8,
    plastic: V8,
    released: V8,
    ruptures: u32,
}

impl LaneSums {
    fn new() -> Self {
        let zero = V8::splat(0.0);
        Self {
            elastic: zero,
            stiffness: zero,
            plastic: zero,
            released: zero,
            ruptures: 0,
        }
    }

    fn total(&self) -> SegmentSums {
        SegmentSums {
            elastic_energy: self.elastic.sum(),
            max_stiffness: self.stiffness.max_lane().max(0.0),
            plastic_work: self.plastic.sum(),
            released: self.released.sum(),
            ruptures: self.ruptures,
        }
    }
}

/// The link law of the module comment on one chunk.
#[inline(always)]
fn chunk<C: PassConfig>(p: &LinkParameters, c: ChunkIn, sums: &mut LaneSums) -> ChunkOut {
    let youngs = p.youngs;
    let zero = V8::splat(0.0);
    let d = [c.xb[0] - c.xa[0], c.xb[1] - c.xa[1], c.xb[2] - c.xa[2]];
    let stretch_sq = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) * c.inv_rest_length_sq;
    let strain = stretch_sq.map(C::Law::strain);
    let flow = if C::EXPLICIT {
        0.5 * (c.strain + strain)
    } else {
        strain
    };
    let volume = c.area_over_length * c.rest_length_sq;
    let old = c.plastic_strain;
    let mut new = old;
    let mut heat = zero;
    let mut ruptured = M8::none();
    if C::PLASTIC {
        // No link yields below the yield stress of the hottest node: most
        // chunks stop at this test.
        let s_flow = youngs * (flow - old);
        let kappa_sq = flow.map(|e| C::Law::cauchy_factor_sq(C::Law::stretch_sq(e)));
        let sigma_sq = kappa_sq * s_flow * s_flow;
        let stressed = s_flow.gt(zero);
        if stressed.and(sigma_sq.gt(V8::splat(p.yield_floor_sq))).any() {
            let theta = 0.5 * (c.theta_a + c.theta_b);
            let sy = theta.map(|t| p.softening.yield_stress(t));
            let flows = c
                .area_over_length
                .gt(zero)
                .and(stressed)
                .and(sigma_sq.gt(sy * sy));
            if flows.any() {
                let kappa = kappa_sq.sqrt();
                let step =
                    plastic_strain_increment(youngs, p.flow_rate_dt, sy.0, s_flow.0, kappa.0);
                let dep = flows.select(V8(step), zero);
                new = old + dep;
                // zero where nothing flows
                heat = V8(std::array::from_fn(|l| {
                    plastic_heat_of_increment(volume.0[l], s_flow.0[l], youngs, dep.0[l])
                }));
                sums.plastic = sums.plastic + heat;
                let measure = if p.rupture_on_strain { strain } else { new };
                ruptured = flows.and(measure.gt(V8::splat(p.rupture_strain)));
                if ruptured.any() {
                    sums.released = sums.released
                        + released::<C>(
                            ruptured,
                            volume,
                            youngs,
                            [flow, new, c.strain, c.plastic_strain],
                            heat,
                        );
                    sums.ruptures += ruptured.bits().count_ones();
                }
            }
        }
    }
    let ep_force = if C::EXPLICIT {
        new
    } else {
        old + p.phi * (new - old)
    };
    let elastic = (strain - ep_force).max(zero);
    let stress = youngs * elastic;
    let aol = c.area_over_length;
    let mut coef = aol * stress * stretch_sq.map(C::Law::force_factor);
    let mut energy = volume * (0.5 * stress * elastic);
    // Slack links count with their taut stiffness: they may be taut next step.
    let taut = stretch_sq.max(V8::splat(1.0));
    let tangent = V8(std::array::from_fn(|l| {
        C::Law::tangent(youngs, taut.0[l], stress.0[l])
    }));
    let mut stiffness = aol * tangent;
    // A link that ruptures carries, stores and conducts nothing from now on.
    let mut keep = V8::splat(1.0);
    let broke = ruptured.any();
    if broke {
        keep = ruptured.select(zero, keep);
        coef = coef * keep;
        energy = energy * keep;
        stiffness = stiffness * keep;
    }
    sums.elastic = sums.elastic + energy;
    sums.stiffness = sums.stiffness.max(stiffness);
    let force = [coef * d[0], coef * d[1], coef * d[2]];
    let (mut heat_a, mut heat_b) = (zero, zero);
    if C::THERMAL {
        let mut conducted = zero;
        // Equal end temperatures conduct nothing: most of a cold sheet.
        // The length is held above a thousandth of L0: a link crushed to
        // nothing (its rings pressed together by their neighbours' contact)
        // would conduct without bound and the explicit update blow up;
        // above it the conduction step limit, `m·c·ℓ/(2kA)`, stays far
        // above the elastic one.
        if C::CONDUCT && c.theta_b.ne(c.theta_a).any() {
            conducted = keep
                * (p.conductivity_dt * c.area_over_length * (c.theta_b - c.theta_a)
                    / stretch_sq.max(V8::splat(1e-6)).sqrt());
        }
        let share = p.heat_share * heat;
        heat_a = conducted + share;
        heat_b = share - conducted;
    }
    ChunkOut {
        force,
        heat_a,
        heat_b,
        strain,
        plastic_strain: new,
        area_over_length: if broke { aol * keep } else { aol },
        ruptured: if broke { ruptured.bits() } else { 0 },
    }
}

/// The stored energy the rupturing lanes of `ruptured` release, J: at the
/// flow strain (explicit), or all they held at the step's start less the
/// step's plastic heat (a trial, which carries no force over the step).
#[cold]
#[inline(never)]
fn released<C: PassConfig>(
    ruptured: M8,
    volume: V8,
    youngs: f64,
    [flow, new, start, old]: [V8; 4],
    heat: V8,
) -> V8 {
    let r = V8(std::array::from_fn(|l| {
        if C::EXPLICIT {
            volume.0[l] * stored_energy_density(youngs, flow.0[l], new.0[l])
        } else {
            volume.0[l] * stored_energy_density(youngs, start.0[l], old.0[l]) - heat.0[l]
        }
    }));
    ruptured.select(r, V8::splat(0.0))
}

/// Adds a segment's scratch to its end nodes that lie in `strip` (node
/// indices): `f_a += f`, `Q_a += q_a` for every link, then `f_b −= f`,
/// `Q_b += q_b`. `force` and `heat` are the strip's own arrays (index
/// `i − strip.start`).
#[inline(always)]
pub(crate) fn scatter(
    scratch: &Scratch,
    a0: usize,
    b0: usize,
    len: usize,
    strip: std::ops::Range<usize>,
    force: [&mut [f64]; 3],
    heat: Option<&mut [f64]>,
) {
    let clip = |end0: usize| {
        let k0 = strip.start.saturating_sub(end0).min(len);
        let k1 = strip.end.saturating_sub(end0).min(len);
        (k0, k1.max(k0))
    };
    let [fx, fy, fz] = force;
    let mut heat = heat;
    for (end0, sign) in [(a0, true), (b0, false)] {
        let (k0, k1) = clip(end0);
        if k0 == k1 {
            continue;
        }
        let n0 = end0 + k0 - strip.start;
        let n1 = n0 + (k1 - k0);
        for (f, s) in [&mut *fx, &mut *fy, &mut *fz]
            .into_iter()
            .zip(&scratch.force)
        {
            let (f, s) = (&mut f[n0..n1], &s[k0..k1]);
            if sign {
                for (f, s) in f.iter_mut().zip(s) {
                    *f += s;
                }
            } else {
                for (f, s) in f.iter_mut().zip(s) {
                    *f -= s;
                }
            }
        }
        if let Some(q) = heat.as_deref_mut() {
            let s = if sign {
                &scratch.heat_a
            } else {
                &scratch.heat_b
            };
            for (q, s) in q[n0..n1].iter_mut().zip(&s[k0..k1]) {
                *q += s;
            }
        }
    }
}
