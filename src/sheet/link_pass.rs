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

use crate::material::LinkLaw;
use crate::material::flow_rule::{Softening, plastic_strain_after};
use crate::material::heat::plastic_heat;
use crate::material::link_law::stored_energy_density;

/// Links a chunk of the link pass holds (the same for every vector path:
/// two AVX-512, four AVX2 or eight SSE2 registers an array).
pub const LANES: usize = 8;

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
    /// Ep* (infinite with rupture off).
    pub rupture_strain: f64,
    /// `k·Δt`, J/(m·K) (zero with conduction off).
    pub conductivity_dt: f64,
    /// φ: the weight of the new plastic strain in a trial's forces.
    pub phi: f64,
}

/// What a segment's links add to the totals, in lanes (the tail's links
/// go to the lane of their position, so a segment's sum has one order).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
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

#[derive(Default)]
struct LaneSums {
    elastic: Lanes,
    stiffness: Lanes,
    plastic: Lanes,
    released: Lanes,
    ruptures: u32,
}

impl LaneSums {
    fn total(&self) -> SegmentSums {
        let sum = |a: &Lanes| {
            let mut h = [0.0; LANES / 2];
            for l in 0..LANES / 2 {
                h[l] = a[l] + a[l + LANES / 2];
            }
            (h[0] + h[2]) + (h[1] + h[3])
        };
        SegmentSums {
            elastic_energy: sum(&self.elastic),
            max_stiffness: self.stiffness.iter().copied().fold(0.0, f64::max),
            plastic_work: sum(&self.plastic),
            released: sum(&self.released),
            ruptures: self.ruptures,
        }
    }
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
    /// `L0`, m.
    pub rest_length: &'a [f64],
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

/// Evaluates the `len ≤ SEGMENT` links of one segment into `scratch` (and,
/// explicit, their new state in place; trial, into `trial`). Ruptures go to
/// `ruptured`: the link's offset within the segment, and the fraction of
/// the step at which its plastic strain crossed `Ep*` (linearly
/// interpolated).
///
/// `PLASTIC`: the flow rule (and rupture) is on and `Δt > 0`. `THERMAL`:
/// heat goes to the nodes. `CONDUCT`: conduction.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn evaluate_segment<
    L: LinkLaw,
    const EXPLICIT: bool,
    const PLASTIC: bool,
    const THERMAL: bool,
    const CONDUCT: bool,
>(
    p: &LinkParameters,
    len: usize,
    nodes: &SegmentNodes<'_>,
    links: &mut SegmentLinks<'_>,
    mut trial: Option<&mut SegmentTrial<'_>>,
    scratch: &mut Scratch,
    ruptured: &mut Vec<(u32, f64)>,
) -> SegmentSums {
    debug_assert!(len <= SEGMENT);
    let mut sums = LaneSums::default();
    let full = len / LANES;
    macro_rules! ch {
        ($s:expr) => {
            $s[..full * LANES].as_chunks::<LANES>().0
        };
    }
    macro_rules! chm {
        ($s:expr) => {
            $s[..full * LANES].as_chunks_mut::<LANES>().0
        };
    }
    {
        let (xa, ya, za) = (ch!(nodes.xa[0]), ch!(nodes.xa[1]), ch!(nodes.xa[2]));
        let (xb, yb, zb) = (ch!(nodes.xb[0]), ch!(nodes.xb[1]), ch!(nodes.xb[2]));
        let (ta, tb) = (ch!(nodes.theta_a), ch!(nodes.theta_b));
        let (il, rl) = (ch!(links.inv_rest_length_sq), ch!(links.rest_length));
        let (st, ep) = (chm!(links.strain), chm!(links.plastic_strain));
        let ao = chm!(links.area_over_length);
        let (f0, f1, f2) = {
            let [f0, f1, f2] = &mut scratch.force;
            (chm!(f0), chm!(f1), chm!(f2))
        };
        let (qa, qb) = (chm!(scratch.heat_a), chm!(scratch.heat_b));
        let (tep, tr) = match trial.as_deref_mut() {
            Some(t) => (chm!(t.plastic_strain), chm!(t.ruptured)),
            None => (&mut [][..], &mut [][..]),
        };
        for c in 0..full {
            let input = ChunkIn {
                xa: [xa[c], ya[c], za[c]],
                xb: [xb[c], yb[c], zb[c]],
                theta_a: ta[c],
                theta_b: tb[c],
                inv_rest_length_sq: il[c],
                rest_length: rl[c],
                strain: st[c],
                plastic_strain: ep[c],
                area_over_length: ao[c],
            };
            let out = chunk::<L, EXPLICIT, PLASTIC, THERMAL, CONDUCT>(p, &input, &mut sums);
            (f0[c], f1[c], f2[c]) = (out.force[0], out.force[1], out.force[2]);
            if THERMAL {
                (qa[c], qb[c]) = (out.heat_a, out.heat_b);
            }
            if EXPLICIT {
                st[c] = out.strain;
                if PLASTIC {
                    ep[c] = out.plastic_strain;
                }
            } else if !tep.is_empty() {
                tep[c] = out.plastic_strain;
                tr[c] = mask_lanes(out.ruptured);
            }
            if out.ruptured != 0 {
                if EXPLICIT {
                    ao[c] = out.area_over_length;
                }
                let limit = p.rupture_strain;
                push_ruptures(
                    out.ruptured,
                    input.plastic_strain,
                    out.plastic_strain,
                    limit,
                    c * LANES,
                    ruptured,
                );
            }
        }
    }
    let k = full * LANES;
    let n = len - k;
    if n > 0 {
        // The tail, padded with unit links of no area, volume or stiffness,
        // which add exact zeros.
        let load = |s: &[f64], pad: f64| -> Lanes {
            let mut v = [pad; LANES];
            v[..n].copy_from_slice(&s[k..len]);
            v
        };
        let input = ChunkIn {
            xa: [
                load(nodes.xa[0], 0.0),
                load(nodes.xa[1], 0.0),
                load(nodes.xa[2], 0.0),
            ],
            xb: [
                load(nodes.xb[0], 1.0),
                load(nodes.xb[1], 0.0),
                load(nodes.xb[2], 0.0),
            ],
            theta_a: load(nodes.theta_a, p.theta0),
            theta_b: load(nodes.theta_b, p.theta0),
            inv_rest_length_sq: load(links.inv_rest_length_sq, 1.0),
            rest_length: load(links.rest_length, 1.0),
            strain: load(links.strain, 0.0),
            plastic_strain: load(links.plastic_strain, 0.0),
            area_over_length: load(links.area_over_length, 0.0),
        };
        let out = chunk::<L, EXPLICIT, PLASTIC, THERMAL, CONDUCT>(p, &input, &mut sums);
        let store = |d: &mut [f64], v: &Lanes| d[k..len].copy_from_slice(&v[..n]);
        for j in 0..3 {
            store(&mut scratch.force[j], &out.force[j]);
        }
        if THERMAL {
            store(&mut scratch.heat_a, &out.heat_a);
            store(&mut scratch.heat_b, &out.heat_b);
        }
        if EXPLICIT {
            store(links.strain, &out.strain);
            if PLASTIC {
                store(links.plastic_strain, &out.plastic_strain);
            }
        } else if let Some(t) = trial.as_deref_mut() {
            store(t.plastic_strain, &out.plastic_strain);
            store(t.ruptured, &mask_lanes(out.ruptured));
        }
        if out.ruptured != 0 {
            if EXPLICIT {
                store(links.area_over_length, &out.area_over_length);
            }
            let limit = p.rupture_strain;
            push_ruptures(
                out.ruptured,
                input.plastic_strain,
                out.plastic_strain,
                limit,
                k,
                ruptured,
            );
        }
    }
    sums.total()
}

/// `1.0` in the lanes whose bit is set in `mask`, else `0.0`.
#[inline(always)]
fn mask_lanes(mask: u32) -> Lanes {
    let mut v = [0.0; LANES];
    for (l, v) in v.iter_mut().enumerate() {
        *v = if mask & (1 << l) != 0 { 1.0 } else { 0.0 };
    }
    v
}

/// The links of a chunk (offsets from `k`) whose bit is set in `mask`,
/// with the fraction of the step at which their plastic strain went from
/// `old` past `limit` to `new` (linearly): rare, out of line.
#[cold]
#[inline(never)]
fn push_ruptures(
    mask: u32,
    old: Lanes,
    new: Lanes,
    limit: f64,
    k: usize,
    ruptured: &mut Vec<(u32, f64)>,
) {
    for l in (0..LANES).filter(|l| mask & (1 << l) != 0) {
        let fraction = ((limit - old[l]) / (new[l] - old[l])).clamp(0.0, 1.0);
        ruptured.push(((k + l) as u32, fraction));
    }
}

/// One chunk's inputs.
#[derive(Clone, Copy)]
struct ChunkIn {
    xa: [Lanes; 3],
    xb: [Lanes; 3],
    theta_a: Lanes,
    theta_b: Lanes,
    inv_rest_length_sq: Lanes,
    rest_length: Lanes,
    /// `E_prev`.
    strain: Lanes,
    plastic_strain: Lanes,
    area_over_length: Lanes,
}

/// One chunk's outputs.
struct ChunkOut {
    force: [Lanes; 3],
    heat_a: Lanes,
    heat_b: Lanes,
    /// `E` at the positions.
    strain: Lanes,
    /// The new plastic strain.
    plastic_strain: Lanes,
    /// With zeros where a link ruptured.
    area_over_length: Lanes,
    /// Bit `l` set: lane `l` ruptured.
    ruptured: u32,
}

/// The link law of the module comment on one chunk.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn chunk<
    L: LinkLaw,
    const EXPLICIT: bool,
    const PLASTIC: bool,
    const THERMAL: bool,
    const CONDUCT: bool,
>(
    p: &LinkParameters,
    c: &ChunkIn,
    sums: &mut LaneSums,
) -> ChunkOut {
    let youngs = p.youngs;
    let (mut d, mut stretch_sq, mut strain, mut flow) =
        ([[0.0; LANES]; 3], [0.0; LANES], [0.0; LANES], [0.0; LANES]);
    for l in 0..LANES {
        for j in 0..3 {
            d[j][l] = c.xb[j][l] - c.xa[j][l];
        }
        stretch_sq[l] =
            (d[0][l] * d[0][l] + d[1][l] * d[1][l] + d[2][l] * d[2][l]) * c.inv_rest_length_sq[l];
        strain[l] = L::strain(stretch_sq[l]);
        flow[l] = if EXPLICIT {
            0.5 * (c.strain[l] + strain[l])
        } else {
            strain[l]
        };
    }
    let mut volume = [0.0; LANES];
    for l in 0..LANES {
        volume[l] = c.area_over_length[l] * (c.rest_length[l] * c.rest_length[l]);
    }
    let old = c.plastic_strain;
    let mut new = old;
    let mut heat = [0.0; LANES];
    // 1 where the link ruptures, else 0 (masks as numbers, not bools, so
    // that they stay vector registers).
    let mut ruptured = [0.0; LANES];
    let mut any_rupture = false;
    if PLASTIC {
        // No link yields below the yield stress of the hottest node: most
        // chunks stop at this test.
        let mut over = 0u32;
        for l in 0..LANES {
            let s = youngs * (flow[l] - old[l]);
            let sigma_sq = L::cauchy_factor_sq(L::stretch_sq(flow[l])) * s * s;
            over |= (((s > 0.0) & (sigma_sq > p.yield_floor_sq)) as u32) << l;
        }
        let candidate = over != 0;
        let (mut sy, mut kappa_sq, mut flows) = ([0.0; LANES], [0.0; LANES], [0.0; LANES]);
        let mut yielding = 0u32;
        if candidate {
            for l in 0..LANES {
                let theta = 0.5 * (c.theta_a[l] + c.theta_b[l]);
                sy[l] = p.softening.yield_stress(theta);
                let s = youngs * (flow[l] - old[l]);
                kappa_sq[l] = L::cauchy_factor_sq(L::stretch_sq(flow[l]));
                // `&`, not `&&`: no branch per lane.
                let yields = (c.area_over_length[l] > 0.0)
                    & (s > 0.0)
                    & (kappa_sq[l] * s * s > sy[l] * sy[l]);
                flows[l] = if yields { 1.0 } else { 0.0 };
                yielding |= (yields as u32) << l;
            }
        }
        if yielding != 0 {
            let mut kappa = [0.0; LANES];
            for l in 0..LANES {
                kappa[l] = kappa_sq[l].sqrt();
            }
            let ep = plastic_strain_after(youngs, p.flow_rate_dt, sy, flow, kappa, old);
            let mut breaking = 0u32;
            for l in 0..LANES {
                new[l] = if flows[l] > 0.0 { ep[l] } else { old[l] };
                // exactly zero where nothing flows (new = old)
                heat[l] = plastic_heat(youngs, volume[l], flow[l], old[l], new[l]);
                let breaks = (flows[l] > 0.0) & (new[l] > p.rupture_strain);
                ruptured[l] = if breaks { 1.0 } else { 0.0 };
                breaking |= (breaks as u32) << l;
                sums.plastic[l] += heat[l];
            }
            any_rupture = breaking != 0;
            if any_rupture {
                for l in 0..LANES {
                    if ruptured[l] > 0.0 {
                        sums.released[l] += if EXPLICIT {
                            volume[l] * stored_energy_density(youngs, flow[l], new[l])
                        } else {
                            volume[l] * stored_energy_density(youngs, c.strain[l], old[l]) - heat[l]
                        };
                        sums.ruptures += 1;
                    }
                }
            }
        }
    }
    let mut keep = [1.0; LANES];
    if any_rupture {
        for l in 0..LANES {
            keep[l] = 1.0 - ruptured[l];
        }
    }
    let mut coef = [0.0; LANES];
    for l in 0..LANES {
        let ep_force = if EXPLICIT {
            new[l]
        } else {
            old[l] + p.phi * (new[l] - old[l])
        };
        let elastic = (strain[l] - ep_force).max(0.0);
        let stress = youngs * elastic;
        let aol = keep[l] * c.area_over_length[l];
        coef[l] = aol * stress * L::force_factor(stretch_sq[l]);
        sums.elastic[l] += keep[l] * (volume[l] * (0.5 * stress * elastic));
        let k = aol * L::tangent(youngs, stretch_sq[l].max(1.0), stress);
        sums.stiffness[l] = sums.stiffness[l].max(k);
    }
    let mut force = [[0.0; LANES]; 3];
    for j in 0..3 {
        for l in 0..LANES {
            force[j][l] = coef[l] * d[j][l];
        }
    }
    let (mut heat_a, mut heat_b) = ([0.0; LANES], [0.0; LANES]);
    if THERMAL {
        let mut conducted = [0.0; LANES];
        if CONDUCT {
            let mut differ = 0u32;
            for l in 0..LANES {
                differ |= ((c.theta_b[l] != c.theta_a[l]) as u32) << l;
            }
            // Equal end temperatures conduct nothing: most of a cold sheet.
            if differ != 0 {
                for l in 0..LANES {
                    conducted[l] = keep[l]
                        * (p.conductivity_dt
                            * c.area_over_length[l]
                            * (c.theta_b[l] - c.theta_a[l])
                            / stretch_sq[l].sqrt());
                }
            }
        }
        for l in 0..LANES {
            let half = 0.5 * heat[l];
            heat_a[l] = conducted[l] + half;
            heat_b[l] = half - conducted[l];
        }
    }
    let mut area_over_length = c.area_over_length;
    let mut mask = 0;
    if any_rupture {
        for l in 0..LANES {
            area_over_length[l] *= keep[l];
            mask |= ((ruptured[l] > 0.0) as u32) << l;
        }
    }
    ChunkOut {
        force,
        heat_a,
        heat_b,
        strain,
        plastic_strain: new,
        area_over_length,
        ruptured: mask,
    }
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
