//! The link update: every intact link's strain, flow, heat, rupture and
//! force, evaluated at the current positions and then committed.

use super::link_kernel::LANES;
use super::link_kernel::{LaneParameters, LaneSums, SegmentData, evaluate_segment};
use super::parallel::{ranges, split_mut};
use super::{RuptureEvent, Sheet};
use crate::material::flow_rule::{mseis_zohdi2011_lanes, mseis_zohdi2011_update, yield_stress};
use crate::material::heat::{conducted_heat, plastic_heat};
use crate::material::link_law::stored_energy_density;
use crate::material::{GreenLagrange, Hookean, LinkLaw, LinkLawKind};
use crate::simd;
use glam::DVec3;
use rayon::prelude::*;
use std::ops::Range;

/// Where the flow rule takes the strain of a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum FlowStrain {
    /// `(E_prev + E)/2`, `E_prev` the strain of the last update and `E` the
    /// strain at the current positions, the end of the step; `E_prev` then
    /// becomes `E` (central differences).
    MidStep,
    /// The strain at the current positions, which are already the point of
    /// the step where the flow rule is evaluated (the implicit midpoint
    /// rule's `x_φ`); the forces there see the plastic strain
    /// `Ep_φ = (1 − φ)·Ep_old + φ·Ep_new`.
    AtPositions {
        /// φ of the generalised midpoint rule.
        phi: f64,
    },
}

/// The totals of one link evaluation, booked by [`Sheet::commit_links`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct LinkPass {
    /// Stored energy of the links at the evaluated positions, J.
    pub elastic_energy: f64,
    /// Plastic work of the step, J.
    pub plastic_work: f64,
    /// Stored energy of the links that rupture in the step, J.
    pub released: f64,
    /// Largest axial tangent stiffness, N/m.
    pub max_stiffness: f64,
    /// Links that rupture in the step.
    pub ruptures: usize,
}

impl Sheet {
    /// **Links**: evaluates every intact link at the current positions and
    /// temperatures, for a step `dt` —
    ///
    /// ```text
    /// λ² = |x_b − x_a|²/L0²,  E = strain(λ²)                 (Green–Lagrange: (λ² − 1)/2)
    /// E_f = the flow strain (see FlowStrain), κ² = λ²(E_f)   (Hookean: κ = 1)
    /// Ep ← flow rule over Δt at E_f and the node temperatures  (plasticity)
    /// Q  = V0·[W(E_f, Ep_old) − W(E_f, Ep_new)], ½Q to each end  (thermal)
    /// Ep > Ep*  ⇒  ruptures; W(E_f, Ep)·V0 is released         (rupture)
    /// S  = 𝔼·max(E − Ep, 0),  f_a = +(A0·S/L0)·g(λ)·(x_b − x_a) = −f_b   (g = 1, or 1/λ)
    /// q  = k·A0·(θ_b − θ_a)/ℓ·Δt from b to a                    (conduction)
    /// ```
    ///
    /// into the force and heat accumulators. The plastic strains and ruptures
    /// of the step are kept aside until [`Self::commit_links`], so an
    /// iterating integrator can evaluate as often as it needs.
    /// `max_temperature` (K) bounds the nodes' temperatures from above. With
    /// `dt = 0` the pass only evaluates forces, stored energy and stiffness.
    ///
    /// Three passes: the *lanes* (`link_kernel.rs`) do every link whose
    /// flow-strain stress is below the yield stress of the hottest node
    /// (most of them: no flow rule) and flag the others; the *flow rule*
    /// runs on the flagged links, heating and rupturing them and loading
    /// the ones that stay intact; the *gather* adds each link's force and
    /// conducted heat to its two end nodes, run by run, then the plastic
    /// heat of the flagged links.
    #[inline(always)]
    pub(crate) fn evaluate_links(
        &mut self,
        dt: f64,
        flow: FlowStrain,
        max_temperature: f64,
    ) -> LinkPass {
        match self.material.law {
            LinkLawKind::GreenLagrange => {
                self.evaluate_links_with::<GreenLagrange>(dt, flow, max_temperature)
            }
            LinkLawKind::Hookean => self.evaluate_links_with::<Hookean>(dt, flow, max_temperature),
        }
    }

    #[inline(always)]
    fn evaluate_links_with<L: LinkLaw>(
        &mut self,
        dt: f64,
        flow: FlowStrain,
        max_temperature: f64,
    ) -> LinkPass {
        let material = &self.material;
        let switches = self.switches;
        let theta0 = material.initial_temperature;
        let thermal = switches.thermal;
        let plasticity = switches.plasticity && dt > 0.0;
        let conduction = thermal && switches.conduction && material.conductivity > 0.0 && dt > 0.0;
        // No link yields below the yield stress of the hottest node.
        let yield_floor = yield_stress(
            material.yield_stress,
            material.thermal_softening,
            max_temperature.max(theta0),
            theta0,
        );
        let p = LaneParameters {
            youngs: material.youngs_modulus,
            yield_floor_sq: yield_floor * yield_floor,
            // k·Δt, zero with conduction off.
            conductivity_dt: if conduction {
                material.conductivity * dt
            } else {
                0.0
            },
        };
        let (mid_step, new_weight) = match flow {
            FlowStrain::MidStep => (true, 1.0),
            FlowStrain::AtPositions { phi } => (false, phi),
        };
        let mut pass = match (mid_step, plasticity, conduction) {
            (true, true, true) => self.link_lanes::<L, true, true, true>(p),
            (true, true, false) => self.link_lanes::<L, true, true, false>(p),
            (true, false, true) => self.link_lanes::<L, true, false, true>(p),
            (true, false, false) => self.link_lanes::<L, true, false, false>(p),
            (false, true, true) => self.link_lanes::<L, false, true, true>(p),
            (false, true, false) => self.link_lanes::<L, false, true, false>(p),
            (false, false, true) => self.link_lanes::<L, false, false, true>(p),
            (false, false, false) => self.link_lanes::<L, false, false, false>(p),
        };
        self.flow_rule::<L>(&mut pass, dt, mid_step, new_weight, conduction);
        self.gather(thermal, conduction);
        self.link_damping::<L>(dt);
        self.links_stale = false;
        self.wake_loaded();
        pass
    }

    /// Wakes the resting nodes the link pass gave a force or heat: they lie
    /// within one link's reach of the awake range.
    fn wake_loaded(&mut self) {
        if self.rest.everything_awake() {
            return;
        }
        let (awake, reach) = (self.rest.awake(), self.rest.reach());
        let (force, heat) = (&self.force, &self.heat);
        let loaded = |i: &usize| force.get(*i) != DVec3::ZERO || heat[*i] != 0.0;
        let below = (reach.start..awake.start.max(reach.start)).find(loaded);
        let above = (awake.end.max(reach.start)..reach.end).rev().find(loaded);
        if let Some(i) = below {
            self.rest.wake(i, i);
        }
        if let Some(i) = above {
            self.rest.wake(i, i);
        }
    }

    /// The lanes over every segment, in order (on the pool, if any, a
    /// segment a task); flagged links become [`Deferred`] entries, in link
    /// order.
    #[inline(always)]
    fn link_lanes<L: LinkLaw, const MID: bool, const PLASTIC: bool, const CONDUCT: bool>(
        &mut self,
        p: LaneParameters,
    ) -> LinkPass {
        let nodes = &self.network.nodes;
        let links = &mut self.network.links;
        let [x, y, z] = nodes.position.components();
        let theta = &nodes.temperature[..];
        let c = &self.link_constants;
        let plastic = &links.plastic_strain[..];
        // The segments with an end awake (all of them, unless some nodes
        // rest: a link between two resting nodes does nothing), and their
        // links, in reused lists.
        let rest = &self.rest;
        let (live, spans) = (&mut self.live_segments, &mut self.live_spans);
        live.clear();
        spans.clear();
        for (s, g) in self.segments.iter().enumerate() {
            if rest.touches(g.a as usize, g.b as usize, g.len as usize) {
                live.push(s);
                spans.push(g.link as usize..(g.link + g.len) as usize);
            }
        }
        let (live, spans) = (&live[..], &spans[..]);
        let [fx, fy, fz] = self.link_force.components_mut();
        let segments = &self.segments;
        let data = live
            .iter()
            .map(|&s| (s, &segments[s]))
            .zip(split_mut(&mut links.strain, spans))
            .zip(split_mut(fx, spans))
            .zip(split_mut(fy, spans))
            .zip(split_mut(fz, spans))
            .zip(split_mut(&mut self.link_heat, spans))
            .map(|((((((s, seg), strain), f0), f1), f2), q)| {
                let (l, a, b, len) = (
                    seg.link as usize,
                    seg.a as usize,
                    seg.b as usize,
                    seg.len as usize,
                );
                (
                    s,
                    SegmentData {
                        link: l as u32,
                        xa: [&x[a..a + len], &y[a..a + len], &z[a..a + len]],
                        xb: [&x[b..b + len], &y[b..b + len], &z[b..b + len]],
                        theta_a: &theta[a..a + len],
                        theta_b: &theta[b..b + len],
                        inv_rest_length_sq: &c.inv_rest_length_sq[l..l + len],
                        area_over_length: &c.area_over_length[l..l + len],
                        volume: &c.volume[l..l + len],
                        plastic_strain: &plastic[l..l + len],
                        strain,
                        force: [f0, f1, f2],
                        heat: q,
                    },
                )
            });
        let segment = |(_, data): (usize, SegmentData<'_>), out: &mut Vec<Deferred>| {
            segment_pass::<L, MID, PLASTIC, CONDUCT>(p, data, out)
        };
        let deferred = &mut self.deferred;
        deferred.clear();
        let stiffness = &mut self.segment_stiffness;
        let mut pass = LinkPass::default();
        // Shared from about as many links as a node pass has nodes: on a
        // 209² sheet (87k links, 44k nodes) two threads lost to one.
        let live_links: usize = spans.iter().map(|r| r.len()).sum();
        match self.parallel.pool_for(live_links / 2) {
            None => {
                for d in data {
                    let s = d.0;
                    let (e, k) = segment(d, deferred);
                    pass.elastic_energy += e;
                    stiffness[s] = k;
                }
            }
            Some(pool) => {
                // Tasks of consecutive segments holding about the same number
                // of links (a grid's rows are far shorter than its segments
                // of y-links).
                let per_task = live_links.div_ceil(4 * pool.current_num_threads()).max(1);
                let mut tasks = vec![Vec::new()];
                let mut count = 0;
                for d in data {
                    count += d.1.strain.len();
                    tasks.last_mut().expect("one task").push(d);
                    if count >= per_task {
                        tasks.push(Vec::new());
                        count = 0;
                    }
                }
                type TaskResult = (Vec<(usize, (f64, f64))>, Vec<Deferred>);
                let results: Vec<TaskResult> = pool.install(|| {
                    tasks
                        .into_par_iter()
                        .map(|task| {
                            simd::run(|| {
                                let mut out = Vec::new();
                                let sums = task
                                    .into_iter()
                                    .map(|d| (d.0, segment(d, &mut out)))
                                    .collect();
                                (sums, out)
                            })
                        })
                        .collect()
                });
                for (sums, out) in results {
                    for (s, (e, k)) in sums {
                        pass.elastic_energy += e;
                        stiffness[s] = k;
                    }
                    deferred.extend(out);
                }
            }
        }
        // A skipped segment keeps the stiffness of its last evaluation: its
        // links have not moved since.
        pass.max_stiffness = stiffness.iter().copied().fold(0.0, f64::max);
        pass
    }

    /// The flow rule on the flagged links: new plastic strain, plastic heat,
    /// rupture, and for the links that stay intact force, stored energy,
    /// stiffness and conduction at the plastic strain the forces see.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    fn flow_rule<L: LinkLaw>(
        &mut self,
        pass: &mut LinkPass,
        dt: f64,
        mid_step: bool,
        new_weight: f64,
        conduction: bool,
    ) {
        if self.deferred.is_empty() {
            return;
        }
        let material = &self.material;
        let youngs = material.youngs_modulus;
        let nodes = &self.network.nodes;
        let links = &self.network.links;
        let c = &self.link_constants;
        // The new plastic strains, four links at a time (the exponential
        // is most of the cost); `entry.plastic_strain` holds the old one
        // until then.
        let (chunks, tail) = self.deferred.as_chunks_mut::<LANES>();
        for chunk in chunks {
            flow_lanes::<L>(chunk, &links.ends, &nodes.temperature, material, dt);
        }
        flow_lanes::<L>(tail, &links.ends, &nodes.temperature, material, dt);
        for entry in self.deferred.iter_mut() {
            let l = entry.link as usize;
            let [a, b] = links.ends[l].map(|i| i as usize);
            let d = nodes.position.get(b) - nodes.position.get(a);
            let stretch_sq = d.length_squared() * c.inv_rest_length_sq[l];
            let old = links.plastic_strain[l];
            let (ta, tb) = (nodes.temperature[a], nodes.temperature[b]);
            let ep = entry.plastic_strain;
            let volume = c.volume[l];
            let q = plastic_heat(youngs, volume, entry.flow_strain, old, ep);
            pass.plastic_work += q;
            entry.heat = q;
            if self.switches.rupture && ep > material.rupture_plastic_strain {
                // The energy it held when it broke. Central differences: at
                // mid-step, where the flow rule found Ep > Ep* (kick 1 has
                // applied its force for the first half step). Implicit: it
                // carries no force over the whole step, so all it held at the
                // start, less the step's plastic heat.
                entry.ruptured = true;
                pass.released += if mid_step {
                    volume * stored_energy_density(youngs, entry.flow_strain, ep)
                } else {
                    volume * stored_energy_density(youngs, links.strain[l], old) - q
                };
                pass.ruptures += 1;
                continue;
            }
            let ep_force = old + new_weight * (ep - old);
            let elastic = (L::strain(stretch_sq) - ep_force).max(0.0);
            let stress = youngs * elastic;
            let aol = c.area_over_length[l];
            self.link_force
                .set(l, (aol * stress * L::force_factor(stretch_sq)) * d);
            pass.elastic_energy += volume * (0.5 * stress * elastic);
            // Slack links count with their taut stiffness: they may be taut next step.
            let k = aol * L::tangent(youngs, stretch_sq.max(1.0), stress);
            pass.max_stiffness = pass.max_stiffness.max(k);
            if conduction && ta != tb {
                self.link_heat[l] = conducted_heat(
                    material.conductivity * dt,
                    aol,
                    stretch_sq.sqrt(),
                    ta,
                    tb,
                    1.0,
                );
            }
        }
    }

    /// **Gather**: each node's force and heat from its links, run by run —
    /// `f_a += f_l`, `f_b −= f_l`, `Q_a += q_l`, `Q_b −= q_l` — then half the
    /// plastic heat of each flagged link to each of its ends.
    #[inline(always)]
    fn gather(&mut self, thermal: bool, conduction: bool) {
        // Only nodes a link from an awake node reaches get anything; the
        // others keep their zero force and heat.
        let reach = self.rest.reach();
        let n = reach.len();
        let [fx, fy, fz] = self.force.components_mut();
        let (fx, fy, fz) = (
            &mut fx[reach.clone()],
            &mut fy[reach.clone()],
            &mut fz[reach.clone()],
        );
        let link_force = self.link_force.components();
        let (runs, link_heat) = (&self.runs[..], &self.link_heat[..]);
        if thermal && !conduction {
            self.heat[reach.clone()].fill(0.0);
        }
        let heat = if conduction {
            Some(&mut self.heat[reach.clone()])
        } else {
            None
        };
        let at = reach.start;
        let range = |r: Range<usize>, f: [&mut [f64]; 3], q: Option<&mut [f64]>| {
            gather_range(runs, link_force, link_heat, r.start + at..r.end + at, f, q)
        };
        match self.parallel.pool_for(n) {
            None => range(0..n, [fx, fy, fz], heat),
            Some(pool) => {
                let rs = ranges(n, pool.current_num_threads(), 256);
                let heats: Vec<Option<&mut [f64]>> = match heat {
                    Some(h) => split_mut(h, &rs).into_iter().map(Some).collect(),
                    None => rs.iter().map(|_| None).collect(),
                };
                let tasks: Vec<_> = rs
                    .iter()
                    .cloned()
                    .zip(split_mut(fx, &rs))
                    .zip(split_mut(fy, &rs))
                    .zip(split_mut(fz, &rs))
                    .zip(heats)
                    .collect();
                pool.install(|| {
                    tasks.into_par_iter().for_each(|((((r, fx), fy), fz), q)| {
                        simd::run(|| range(r, [fx, fy, fz], q))
                    })
                });
            }
        }
        if thermal {
            let ends = &self.network.links.ends;
            for entry in &self.deferred {
                let [a, b] = ends[entry.link as usize].map(|i| i as usize);
                self.heat[a] += 0.5 * entry.heat;
                self.heat[b] += 0.5 * entry.heat;
            }
        }
    }

    /// Link damping (Kelvin–Voigt): `S_v = η·dE/dt` on the taut links, the
    /// total stress kept ≥ 0 (a link never pushes); only when `η > 0`.
    fn link_damping<L: LinkLaw>(&mut self, dt: f64) {
        let eta = self.material.link_damping;
        let damping = &mut self.damping_force;
        if !(eta > 0.0 && dt > 0.0) {
            damping.clear();
            return;
        }
        let youngs = self.material.youngs_modulus;
        let nodes = &self.network.nodes;
        let links = &self.network.links;
        let c = &self.link_constants;
        let (x, v) = (&nodes.position, &nodes.velocity);
        damping.clear();
        damping.resize(nodes.len(), DVec3::ZERO);
        for (l, &[a, b]) in links.ends.iter().enumerate() {
            if !links.intact[l] {
                continue;
            }
            let (a, b) = (a as usize, b as usize);
            let d = x.get(b) - x.get(a);
            let stretch_sq = d.length_squared() * c.inv_rest_length_sq[l];
            let elastic = L::strain(stretch_sq) - links.plastic_strain[l];
            if elastic <= 0.0 {
                continue;
            }
            // dE/dt: (x_b − x_a)·(v_b − v_a)/L0² for Green–Lagrange, times 1/λ for Hookean
            let rate =
                d.dot(v.get(b) - v.get(a)) * c.inv_rest_length_sq[l] * L::force_factor(stretch_sq);
            let stress = youngs * elastic;
            let viscous = (stress + eta * rate).max(0.0) - stress;
            let f = (c.area_over_length[l] * viscous * L::force_factor(stretch_sq)) * d;
            self.force.add(a, f);
            self.force.add(b, -f);
            damping[a] += f;
            damping[b] -= f;
        }
    }

    /// Books an evaluation as the step's: the plastic strains and ruptures it
    /// set aside become the links' state (ruptures dated `time`, s), and its
    /// totals enter the sheet's. A ruptured link's area over length and
    /// volume become zero: from now on the lanes load, store and conduct
    /// nothing through it, until a compaction drops it from them.
    pub(crate) fn commit_links(&mut self, pass: &LinkPass, time: f64) {
        let links = &mut self.network.links;
        for entry in &self.deferred {
            let l = entry.link as usize;
            links.plastic_strain[l] = entry.plastic_strain;
            if entry.ruptured {
                links.intact[l] = false;
                self.link_constants.area_over_length[l] = 0.0;
                self.link_constants.volume[l] = 0.0;
                self.ruptures.push(RuptureEvent {
                    link: entry.link,
                    time,
                });
            }
        }
        let t = &mut self.totals;
        t.elastic_energy = pass.elastic_energy;
        t.plastic_work += pass.plastic_work;
        t.released_at_rupture += pass.released;
        t.max_tangent_stiffness = pass.max_stiffness;
        t.broken_links += pass.ruptures;
        self.ruptured_in_lanes += pass.ruptures;
        if self.compaction
            && pass.ruptures > 0
            && self.rest.everything_awake()
            && 32 * self.ruptured_in_lanes >= self.links_in_pass()
        {
            self.compact_links();
        }
    }

    /// Evaluates and commits the links for central differences: the flow rule
    /// at the mid-step strain, ruptures dated at the end of the step.
    #[inline(always)]
    pub(crate) fn update_links(&mut self, dt: f64) -> LinkPass {
        let pass = self.evaluate_links(dt, FlowStrain::MidStep, self.totals.max_temperature);
        self.commit_links(&pass, self.totals.time + dt);
        pass
    }
}

/// The new plastic strains of up to [`LANES`] flagged links, in lanes
/// when there are [`LANES`] of them; `entries[k].plastic_strain` goes from
/// the old value to the new one.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn flow_lanes<L: LinkLaw>(
    entries: &mut [Deferred],
    ends: &[[u32; 2]],
    temperature: &[f64],
    material: &crate::material::Material,
    dt: f64,
) {
    let youngs = material.youngs_modulus;
    let theta0 = material.initial_temperature;
    let mut sy = [1.0; LANES];
    let mut strain = [0.0; LANES];
    let mut kappa = [1.0; LANES];
    let mut old = [0.0; LANES];
    let m = entries.len();
    for (k, e) in entries.iter().enumerate() {
        let [a, b] = ends[e.link as usize].map(|i| i as usize);
        let theta = 0.5 * (temperature[a] + temperature[b]);
        sy[k] = yield_stress(
            material.yield_stress,
            material.thermal_softening,
            theta,
            theta0,
        );
        strain[k] = e.flow_strain;
        kappa[k] = L::cauchy_factor_sq(L::stretch_sq(e.flow_strain)).sqrt();
        old[k] = e.plastic_strain;
    }
    let ep = if m == LANES {
        mseis_zohdi2011_lanes::<LANES>(youngs, material.flow_rate, sy, strain, kappa, old, dt)
    } else {
        let mut ep = [0.0; LANES];
        for k in 0..m {
            ep[k] = mseis_zohdi2011_update(
                youngs,
                material.flow_rate,
                sy[k],
                strain[k],
                kappa[k],
                old[k],
                dt,
            );
        }
        ep
    };
    for (e, ep) in entries.iter_mut().zip(ep) {
        e.plastic_strain = ep;
    }
}

/// One segment through the lanes: its energy and stiffness, and its
/// flagged links, as [`Deferred`] entries, into `out`. A function, not a
/// closure, so that it is always inlined into the vector path.
#[inline(always)]
fn segment_pass<L: LinkLaw, const MID: bool, const PLASTIC: bool, const CONDUCT: bool>(
    p: LaneParameters,
    data: SegmentData<'_>,
    out: &mut Vec<Deferred>,
) -> (f64, f64) {
    let mut sums = LaneSums::default();
    evaluate_segment::<L, MID, PLASTIC, CONDUCT>(p, data, &mut sums, out);
    sums.total()
}

/// The gather for the nodes `r`: every run in run order, so that a node
/// gets the same additions in the same order whichever range it falls in.
#[inline(always)]
fn gather_range(
    runs: &[super::link_kernel::LinkRun],
    link_force: [&[f64]; 3],
    link_heat: &[f64],
    r: Range<usize>,
    f: [&mut [f64]; 3],
    mut q: Option<&mut [f64]>,
) {
    let [fx, fy, fz] = f;
    fx.fill(0.0);
    fy.fill(0.0);
    fz.fill(0.0);
    if let Some(q) = q.as_deref_mut() {
        q.fill(0.0);
    }
    for run in runs {
        let (l, len) = (run.link as usize, run.len as usize);
        for (end, sign) in [(run.a as usize, 1.0), (run.b as usize, -1.0)] {
            // The links of the run whose end falls in `r`.
            let k0 = r.start.saturating_sub(end).min(len);
            let k1 = r.end.saturating_sub(end).min(len);
            if k0 >= k1 {
                continue;
            }
            let (n0, n1) = (end + k0 - r.start, end + k1 - r.start);
            let links = l + k0..l + k1;
            for (f, t) in [&mut *fx, &mut *fy, &mut *fz].into_iter().zip(link_force) {
                accumulate(&mut f[n0..n1], &t[links.clone()], sign);
            }
            if let Some(q) = q.as_deref_mut() {
                accumulate(&mut q[n0..n1], &link_heat[links], sign);
            }
        }
    }
}

/// `a += sign·b`, element by element (`sign` ±1: an addition or a
/// subtraction, exactly).
#[inline(always)]
fn accumulate(a: &mut [f64], b: &[f64], sign: f64) {
    if sign > 0.0 {
        for (a, b) in a.iter_mut().zip(b) {
            *a += b;
        }
    } else {
        for (a, b) in a.iter_mut().zip(b) {
            *a -= b;
        }
    }
}

/// A link set aside for the flow rule, and what the rule made of it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Deferred {
    pub link: u32,
    pub flow_strain: f64,
    pub plastic_strain: f64,
    /// Plastic heat of the step, J (half to each end).
    pub heat: f64,
    pub ruptured: bool,
}

/// Per-link constants derived from the reference geometry, one array each.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct LinkConstants {
    /// `1/L0²`, 1/m².
    pub inv_rest_length_sq: Vec<f64>,
    /// `A0/L0`, m (zero once ruptured).
    pub area_over_length: Vec<f64>,
    /// `V0 = A0·L0`, m³ (zero once ruptured).
    pub volume: Vec<f64>,
}

impl LinkConstants {
    /// The constants of `links`; ruptured links get zero area and volume.
    pub fn new(links: &crate::network::Links) -> Self {
        let mut c = Self::default();
        for l in 0..links.len() {
            let (area, length) = (links.area[l], links.rest_length[l]);
            let alive = if links.intact[l] { 1.0 } else { 0.0 };
            c.inv_rest_length_sq.push(1.0 / (length * length));
            c.area_over_length.push(alive * area / length);
            c.volume.push(alive * area * length);
        }
        c
    }
}
