//! The hot loop of the link update: links in runs, evaluated a few lanes
//! at a time over coordinate arrays.
//!
//! A *run* is a stretch of consecutive links whose end nodes are
//! consecutive too: link `l0 + k` joins nodes `a0 + k` and `b0 + k`. The
//! square grid is `n` runs along x (one per row) and one run along y (all
//! of them), so the link pass streams through the node arrays like a
//! stencil and the compiler turns the lanes into vector instructions. Any
//! other network works the same way, with shorter runs (a run of one link
//! is a scalar loop).
//!
//! A run is cut into *segments* of at most [`SEGMENT`] links: the unit of
//! work a thread takes, each with its own partial sums, added in segment
//! order — so the totals are the same whatever the number of threads.

use super::link_update::Deferred;
use crate::material::LinkLaw;

/// Lanes per chunk of the link pass.
pub(crate) const LANES: usize = 4;

/// Most links a segment holds.
pub(crate) const SEGMENT: usize = 2048;

/// Links `link .. link + len` join nodes `a + k` and `b + k`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct LinkRun {
    pub link: u32,
    pub a: u32,
    pub b: u32,
    pub len: u32,
}

/// The links of `ends` for which `keep` holds grouped into maximal runs, in
/// link order.
pub(crate) fn link_runs(ends: &[[u32; 2]], keep: impl Fn(usize) -> bool) -> Vec<LinkRun> {
    let mut runs: Vec<LinkRun> = Vec::new();
    for (l, &[a, b]) in ends.iter().enumerate() {
        if !keep(l) {
            continue;
        }
        if let Some(r) = runs.last_mut()
            && r.link + r.len == l as u32
            && r.a + r.len == a
            && r.b + r.len == b
            && a.max(b) >= r.a.max(r.b) + r.len
        {
            r.len += 1;
            continue;
        }
        runs.push(LinkRun {
            link: l as u32,
            a,
            b,
            len: 1,
        });
    }
    runs
}

/// The runs cut into segments of at most [`SEGMENT`] links.
pub(crate) fn segments(runs: &[LinkRun]) -> Vec<LinkRun> {
    let mut out = Vec::new();
    for r in runs {
        let mut k = 0;
        while k < r.len {
            let len = (r.len - k).min(SEGMENT as u32);
            out.push(LinkRun {
                link: r.link + k,
                a: r.a + k,
                b: r.b + k,
                len,
            });
            k += len;
        }
    }
    out
}

/// Loop-invariant inputs of the lanes.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LaneParameters {
    /// Young's modulus 𝔼, Pa.
    pub youngs: f64,
    /// Square of the yield stress of the hottest node, Pa².
    pub yield_floor_sq: f64,
    /// `k·Δt`, J/(m·K).
    pub conductivity_dt: f64,
}

/// Partial sums of one segment.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct LaneSums {
    pub elastic_energy: [f64; LANES],
    pub max_stiffness: [f64; LANES],
}

impl LaneSums {
    /// The lanes added (energy) and maxed (stiffness).
    pub fn total(&self) -> (f64, f64) {
        let e = (self.elastic_energy[0] + self.elastic_energy[1])
            + (self.elastic_energy[2] + self.elastic_energy[3]);
        let k = self.max_stiffness.iter().copied().fold(0.0, f64::max);
        (e, k)
    }
}

/// The slices of one segment: node arrays from its first `a` and `b` node,
/// link arrays from its first link, all `len` long.
pub(crate) struct SegmentData<'a> {
    /// Index of the segment's first link.
    pub link: u32,
    pub xa: [&'a [f64]; 3],
    pub xb: [&'a [f64]; 3],
    pub theta_a: &'a [f64],
    pub theta_b: &'a [f64],
    pub inv_rest_length_sq: &'a [f64],
    pub area_over_length: &'a [f64],
    pub volume: &'a [f64],
    pub plastic_strain: &'a [f64],
    pub strain: &'a mut [f64],
    pub force: [&'a mut [f64]; 3],
    pub heat: &'a mut [f64],
}

/// Evaluates a segment: every link whose stress at the flow strain stays
/// below the yield stress of the hottest node gets its force on end `a`
/// (`−` that on `b`), conducted heat (into `a`, out of `b`), stored energy
/// and stiffness; the others are flagged for the flow rule, with zero force
/// and heat until it has run. A ruptured link has zero area over length and
/// volume, so it carries, stores and conducts nothing and is never flagged.
///
/// `MID`: the flow strain is the mid-step strain `(E_prev + E)/2` and `E`
/// becomes `E_prev`; else the strain at the positions. `PLASTIC`: flag links
/// above the floor. `CONDUCT`: conduct heat.
#[inline(always)]
pub(crate) fn evaluate_segment<
    L: LinkLaw,
    const MID: bool,
    const PLASTIC: bool,
    const CONDUCT: bool,
>(
    p: LaneParameters,
    s: SegmentData<'_>,
    sums: &mut LaneSums,
    flagged: &mut Vec<Deferred>,
) {
    let m = s.strain.len();
    let link0 = s.link;
    let [fx, fy, fz] = s.force;
    // Every array viewed as whole chunks of LANES links plus a tail.
    macro_rules! chunks {
        ($($v:expr),*) => { ($( $v[..m].as_chunks::<LANES>() ),*) };
    }
    let ((xa, xa_), (ya, ya_), (za, za_)) = chunks!(s.xa[0], s.xa[1], s.xa[2]);
    let ((xb, xb_), (yb, yb_), (zb, zb_)) = chunks!(s.xb[0], s.xb[1], s.xb[2]);
    let ((ta, ta_), (tb, tb_)) = chunks!(s.theta_a, s.theta_b);
    let ((il, il_), (ao, ao_), (vo, vo_), (ep, ep_)) = chunks!(
        s.inv_rest_length_sq,
        s.area_over_length,
        s.volume,
        s.plastic_strain
    );
    let (st, st_) = s.strain[..m].as_chunks_mut::<LANES>();
    let (f0, f0_) = fx[..m].as_chunks_mut::<LANES>();
    let (f1, f1_) = fy[..m].as_chunks_mut::<LANES>();
    let (f2, f2_) = fz[..m].as_chunks_mut::<LANES>();
    let (q, q_) = s.heat[..m].as_chunks_mut::<LANES>();
    let n = xa.len();
    for c in 0..n {
        let input = LaneInput {
            xa: [xa[c], ya[c], za[c]],
            xb: [xb[c], yb[c], zb[c]],
            theta: [ta[c], tb[c]],
            inv_rest_length_sq: il[c],
            area_over_length: ao[c],
            volume: vo[c],
            plastic_strain: ep[c],
        };
        let out = LaneOutput {
            strain: &mut st[c],
            force: [&mut f0[c], &mut f1[c], &mut f2[c]],
            heat: &mut q[c],
        };
        lanes::<L, MID, PLASTIC, CONDUCT, LANES>(
            p,
            input,
            out,
            link0 + (c * LANES) as u32,
            sums,
            flagged,
        );
    }
    for k in 0..xa_.len() {
        let input = LaneInput {
            xa: [[xa_[k]], [ya_[k]], [za_[k]]],
            xb: [[xb_[k]], [yb_[k]], [zb_[k]]],
            theta: [[ta_[k]], [tb_[k]]],
            inv_rest_length_sq: [il_[k]],
            area_over_length: [ao_[k]],
            volume: [vo_[k]],
            plastic_strain: [ep_[k]],
        };
        let out = LaneOutput {
            strain: (&mut st_[k..k + 1]).try_into().expect("one lane"),
            force: [
                (&mut f0_[k..k + 1]).try_into().expect("one lane"),
                (&mut f1_[k..k + 1]).try_into().expect("one lane"),
                (&mut f2_[k..k + 1]).try_into().expect("one lane"),
            ],
            heat: (&mut q_[k..k + 1]).try_into().expect("one lane"),
        };
        lanes::<L, MID, PLASTIC, CONDUCT, 1>(
            p,
            input,
            out,
            link0 + (n * LANES + k) as u32,
            sums,
            flagged,
        );
    }
}

/// The inputs of `M` links.
struct LaneInput<const M: usize> {
    xa: [[f64; M]; 3],
    xb: [[f64; M]; 3],
    theta: [[f64; M]; 2],
    inv_rest_length_sq: [f64; M],
    area_over_length: [f64; M],
    volume: [f64; M],
    plastic_strain: [f64; M],
}

/// The outputs of `M` links.
struct LaneOutput<'a, const M: usize> {
    strain: &'a mut [f64; M],
    force: [&'a mut [f64; M]; 3],
    heat: &'a mut [f64; M],
}

/// `M` links, the first the segment's link `k`: the link law written lane
/// by lane over arrays, so that the compiler keeps each line one vector
/// instruction.
///
/// ```text
/// d = x_b − x_a,  λ² = |d|²/L0²,  E = strain(λ²),  E_f = (E_prev + E)/2 or E
/// flagged ⇔ 𝔼(E_f − Ep) > 0 and κ²(E_f)·(𝔼(E_f − Ep))² > σy(θ_max)²
/// S = 𝔼·max(E − Ep, 0),  f_a = (A0/L0)·S·g(λ)·d,  W = V0·½·S·(E − Ep)
/// k = (A0/L0)·tangent(𝔼, max(λ², 1), S)
/// q_a = k_θ·Δt·(A0/L0)·(θ_b − θ_a)/λ
/// ```
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn lanes<L: LinkLaw, const MID: bool, const PLASTIC: bool, const CONDUCT: bool, const M: usize>(
    p: LaneParameters,
    i: LaneInput<M>,
    o: LaneOutput<'_, M>,
    k: u32,
    sums: &mut LaneSums,
    flagged: &mut Vec<Deferred>,
) {
    let [xa, ya, za] = i.xa;
    let [xb, yb, zb] = i.xb;
    let (inv_l2, aol, vol, ep) = (
        i.inv_rest_length_sq,
        i.area_over_length,
        i.volume,
        i.plastic_strain,
    );
    let (mut dx, mut dy, mut dz) = ([0.0; M], [0.0; M], [0.0; M]);
    let mut stretch_sq = [0.0; M];
    let mut strain = [0.0; M];
    for l in 0..M {
        dx[l] = xb[l] - xa[l];
        dy[l] = yb[l] - ya[l];
        dz[l] = zb[l] - za[l];
        stretch_sq[l] = (dx[l] * dx[l] + dy[l] * dy[l] + dz[l] * dz[l]) * inv_l2[l];
        strain[l] = L::strain(stretch_sq[l]);
    }
    let mut flag = [false; M];
    let mut flow = strain;
    let mut any = false;
    if PLASTIC || MID {
        if MID {
            let prev = o.strain;
            for l in 0..M {
                flow[l] = 0.5 * (prev[l] + strain[l]);
                prev[l] = strain[l];
            }
        }
        if PLASTIC {
            for l in 0..M {
                let sf = p.youngs * (flow[l] - ep[l]);
                // `&`, not `&&`: no branch per lane.
                flag[l] = (aol[l] > 0.0)
                    & (sf > 0.0)
                    & (L::cauchy_factor_sq(L::stretch_sq(flow[l])) * sf * sf > p.yield_floor_sq);
                any |= flag[l];
            }
        }
    }
    let mut coef = [0.0; M];
    for l in 0..M {
        let elastic = (strain[l] - ep[l]).max(0.0);
        let stress = p.youngs * elastic;
        let keep = if flag[l] { 0.0 } else { 1.0 };
        coef[l] = keep * (aol[l] * stress * L::force_factor(stretch_sq[l]));
        let energy = keep * (vol[l] * (0.5 * stress * elastic));
        let stiffness = keep * (aol[l] * L::tangent(p.youngs, stretch_sq[l].max(1.0), stress));
        let lane = l % LANES;
        sums.elastic_energy[lane] += energy;
        sums.max_stiffness[lane] = sums.max_stiffness[lane].max(stiffness);
    }
    let [fx, fy, fz] = o.force;
    for l in 0..M {
        fx[l] = coef[l] * dx[l];
        fy[l] = coef[l] * dy[l];
        fz[l] = coef[l] * dz[l];
    }
    if CONDUCT {
        let [ta, tb] = i.theta;
        let q = o.heat;
        // Equal end temperatures conduct nothing: most of a cold sheet.
        if ta != tb {
            for l in 0..M {
                let keep = if flag[l] { 0.0 } else { 1.0 };
                q[l] = keep * (p.conductivity_dt * aol[l] * (tb[l] - ta[l]) / stretch_sq[l].sqrt());
            }
        } else {
            *q = [0.0; M];
        }
    }
    // Last, so that little is live across the (rare) pushes.
    if any {
        for l in 0..M {
            if flag[l] {
                flagged.push(Deferred {
                    link: k + l as u32,
                    flow_strain: flow[l],
                    plastic_strain: ep[l],
                    heat: 0.0,
                    ruptured: false,
                });
            }
        }
    }
}
