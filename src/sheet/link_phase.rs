//! The link pass's phase: each thread's share of the fused link pass
//! (`link_pass.rs`'s segment kernel over its segments, ghosts from the
//! snapshot, the scatter into its strip) with the heat–kick of the nodes
//! whose links are done (`node_pass.rs`) fused in behind it.

use super::execution::Workspace;
use super::link_pass::{
    LANES, LinkParameters, PassConfig, SegmentLinks, SegmentNodes, SegmentSums, SegmentTrial,
    evaluate_segment, scatter,
};
use super::node_pass::{BlockedHeatKick, HeatKick, HeatKickNodes, MeasureSums};
use super::parts::Parts;
use super::rest::intersect;
use crate::simd::Phase;
use std::ops::Range;

/// Sets `r` of each array to zero.
#[inline(always)]
fn clear(arrays: &mut [&mut [f64]; 4], r: Range<usize>) {
    for a in arrays.iter_mut() {
        a[r.clone()].fill(0.0);
    }
}

/// The link pass's share of a thread (see `link_pass.rs`).
pub(super) struct LinkPhase<'a, C> {
    pub(super) p: &'a LinkParameters,
    pub(super) plan: &'a super::schedule::Plan,
    pub(super) segments: &'a [super::schedule::Segment],
    pub(super) awake: Range<usize>,
    pub(super) reach: Range<usize>,
    pub(super) position: [&'a [f64]; 3],
    pub(super) theta: &'a [f64],
    pub(super) inv_rest_length_sq: &'a [f64],
    pub(super) rest_length_sq: &'a [f64],
    pub(super) geometry: &'a [Option<u32>],
    pub(super) geometries: &'a [super::schedule::Geometry],
    pub(super) snapshot: &'a super::execution::Snapshot,
    pub(super) force: [Parts<'a, f64>; 3],
    pub(super) heat: Parts<'a, f64>,
    pub(super) strain: Parts<'a, f64>,
    pub(super) plastic: Parts<'a, f64>,
    pub(super) area_over_length: Parts<'a, f64>,
    pub(super) trial_plastic_strain: Parts<'a, f64>,
    pub(super) trial_ruptured: Parts<'a, f64>,
    pub(super) sums: Parts<'a, SegmentSums>,
    pub(super) work: Parts<'a, Workspace>,
    /// The heat–kick of the nodes whose links are done, if fused.
    pub(super) kick: Option<HeatKick>,
    pub(super) velocity: [Parts<'a, f64>; 3],
    pub(super) temperature_next: Parts<'a, f64>,
    pub(super) mass: &'a [f64],
    pub(super) mass_classes: &'a super::state::MassClasses,
    pub(super) inv_mass: &'a [f64],
    pub(super) measure_sums: Parts<'a, MeasureSums>,
    pub(super) law: std::marker::PhantomData<C>,
}

impl<C: PassConfig> Phase for LinkPhase<'_, C> {
    #[inline(always)]
    fn run(&self, m: usize) {
        let (plan, segments) = (self.plan, self.segments);
        let [x, y, z] = self.position;
        let theta = self.theta;
        let reach = &self.reach;
        let strip = plan.strip(m);
        let w: &mut Workspace = &mut self.work.take(m)[0];
        w.ruptures.clear();
        let [fx, fy, fz] = &self.force;
        let (fx, fy, fz, q) = (fx.take(m), fy.take(m), fz.take(m), self.heat.take(m));
        let (st, ep) = (self.strain.take(m), self.plastic.take(m));
        let ao = self.area_over_length.take(m);
        let (tep, tr) = (
            self.trial_plastic_strain.take(m),
            self.trial_ruptured.take(m),
        );
        let sums = self.sums.take(m);
        let (l0, s0) = (plan.link_cuts[m], plan.segment_cuts[m]);
        // The accumulators are cleared just ahead of the first link that
        // reaches them (so the clearing hits lines about to be added to).
        let zone = intersect(&strip, reach);
        let mut cleared = zone.start;
        // The heat–kick follows the nodes whose links are done.
        let [vx, vy, vz] = &self.velocity;
        let (vx, vy, vz) = (vx.take(m), vy.take(m), vz.take(m));
        let theta_out = self.temperature_next.take(m);
        let measure = self.measure_sums.take(m);
        let b0 = plan.block_cuts[m];
        let mut kicked = zone.start;
        let mut blocked = BlockedHeatKick::new();
        let mass = |b: usize, r: Range<usize>| self.mass_classes.masses(self.mass, b, r);
        let s0n = strip.start;
        for (k, task) in plan.tasks[m].iter().enumerate() {
            let g = segments[task.segment as usize];
            let (a, b, len, l) = (g.a as usize, g.b as usize, g.len as usize, g.link as usize);
            let (il, rl) = self.geometry_of(task.segment as usize, l, len);
            let seg_nodes = SegmentNodes {
                xa: [&x[a..a + len], &y[a..a + len], &z[a..a + len]],
                xb: [&x[b..b + len], &y[b..b + len], &z[b..b + len]],
                theta_a: &theta[a..a + len],
                theta_b: &theta[b..b + len],
            };
            w.ruptured.clear();
            match task.ghost {
                None => {
                    let o = l - l0..l - l0 + len;
                    let mut seg = SegmentLinks {
                        inv_rest_length_sq: il,
                        rest_length_sq: rl,
                        strain: &mut st[o.clone()],
                        plastic_strain: &mut ep[o.clone()],
                        area_over_length: &mut ao[o.clone()],
                    };
                    let mut trial = (!C::EXPLICIT).then(|| SegmentTrial {
                        plastic_strain: &mut tep[o.clone()],
                        ruptured: &mut tr[o.clone()],
                    });
                    sums[task.segment as usize - s0] =
                        self.evaluate(len, &seg_nodes, &mut seg, trial.as_mut(), w);
                    w.ruptures
                        .extend(w.ruptured.iter().map(|&(k, f)| ((l as u32) + k, f)));
                }
                Some(at) => self.evaluate_ghost(at as usize, len, &seg_nodes, il, rl, w),
            }
            let reached = (a.max(b) + len).min(zone.end);
            if reached > cleared {
                clear(
                    &mut [&mut *fx, &mut *fy, &mut *fz, &mut *q],
                    cleared - strip.start..reached - strip.start,
                );
                cleared = reached;
            }
            scatter(
                &w.scratch,
                a,
                b,
                len,
                strip.clone(),
                [&mut *fx, &mut *fy, &mut *fz],
                if C::THERMAL { Some(&mut *q) } else { None },
            );
            if let Some(hk) = &self.kick {
                // Whole chunks of the nodes no later link reaches.
                let done = (plan.finals[m][k] as usize).min(cleared) / LANES * LANES;
                if done > kicked {
                    let mut n = HeatKickNodes {
                        velocity: [&mut *vx, &mut *vy, &mut *vz],
                        temperature: &theta[s0n..strip.end],
                        temperature_out: &mut *theta_out,
                        force: [&*fx, &*fy, &*fz],
                        heat: &*q,
                        inv_mass: &self.inv_mass[s0n..strip.end],
                    };
                    blocked.advance(&mut n, mass, kicked..done, s0n, b0, hk, measure);
                    kicked = done;
                }
            }
        }
        if zone.end > cleared {
            clear(
                &mut [&mut *fx, &mut *fy, &mut *fz, &mut *q],
                cleared - strip.start..zone.end - strip.start,
            );
        }
        if let Some(hk) = &self.kick {
            if zone.end > kicked {
                let mut n = HeatKickNodes {
                    velocity: [&mut *vx, &mut *vy, &mut *vz],
                    temperature: &theta[s0n..strip.end],
                    temperature_out: &mut *theta_out,
                    force: [&*fx, &*fy, &*fz],
                    heat: &*q,
                    inv_mass: &self.inv_mass[s0n..strip.end],
                };
                blocked.advance(&mut n, mass, kicked..zone.end, s0n, b0, hk, measure);
            }
            blocked.finish(b0, measure);
        }
        w.loaded = self.loaded(&strip, [&*fx, &*fy, &*fz, &*q]);
    }
}

impl<C: PassConfig> LinkPhase<'_, C> {
    /// The rest geometry of the `len` links from `l` of `segment`: shared
    /// by the segment's links, or their own.
    #[inline(always)]
    fn geometry_of(&self, segment: usize, l: usize, len: usize) -> (&[f64], &[f64]) {
        match self.geometry[segment] {
            Some(k) => {
                let c = &self.geometries[k as usize];
                (&c.inv_rest_length_sq[..len], &c.rest_length_sq[..len])
            }
            None => (
                &self.inv_rest_length_sq[l..l + len],
                &self.rest_length_sq[l..l + len],
            ),
        }
    }

    /// [`evaluate_segment`] with this phase's law and switches.
    #[inline(always)]
    fn evaluate(
        &self,
        len: usize,
        nodes: &SegmentNodes<'_>,
        links: &mut SegmentLinks<'_>,
        trial: Option<&mut SegmentTrial<'_>>,
        w: &mut Workspace,
    ) -> SegmentSums {
        evaluate_segment::<C>(
            self.p,
            len,
            nodes,
            links,
            trial,
            &mut w.scratch,
            &mut w.ruptured,
        )
    }

    /// A ghost segment: its links' state copied from the snapshot at
    /// `at`, evaluated for the forces on this thread's nodes only (its
    /// sums and ruptures are its owner's).
    #[inline(always)]
    fn evaluate_ghost(
        &self,
        at: usize,
        len: usize,
        nodes: &SegmentNodes<'_>,
        il: &[f64],
        rl: &[f64],
        w: &mut Workspace,
    ) {
        let snap = self.snapshot;
        let at = at..at + len;
        let gh = &mut w.ghost;
        gh.strain[..len].copy_from_slice(&snap.strain[at.clone()]);
        gh.plastic_strain[..len].copy_from_slice(&snap.plastic_strain[at.clone()]);
        gh.area_over_length[..len].copy_from_slice(&snap.area_over_length[at]);
        let mut seg = SegmentLinks {
            inv_rest_length_sq: il,
            rest_length_sq: rl,
            strain: &mut gh.strain[..len],
            plastic_strain: &mut gh.plastic_strain[..len],
            area_over_length: &mut gh.area_over_length[..len],
        };
        let mut trial = (!C::EXPLICIT).then(|| SegmentTrial {
            plastic_strain: &mut gh.trial_plastic_strain[..len],
            ruptured: &mut gh.trial_ruptured[..len],
        });
        evaluate_segment::<C>(
            self.p,
            len,
            nodes,
            &mut seg,
            trial.as_mut(),
            &mut w.scratch,
            &mut w.ruptured,
        );
    }

    /// The resting nodes of `strip` this pass loaded (a force or heat on
    /// them): the last below the awake range and the first above it.
    fn loaded(
        &self,
        strip: &Range<usize>,
        [fx, fy, fz, q]: [&[f64]; 4],
    ) -> (Option<usize>, Option<usize>) {
        let (awake, reach) = (&self.awake, &self.reach);
        let loaded = |i: &usize| {
            let k = *i - strip.start;
            fx[k] != 0.0 || fy[k] != 0.0 || fz[k] != 0.0 || (C::THERMAL && q[k] != 0.0)
        };
        let below = intersect(&intersect(strip, reach), &(0..awake.start));
        let above = intersect(&intersect(strip, reach), &(awake.end..usize::MAX));
        (below.clone().find(loaded), above.clone().rev().find(loaded))
    }
}
