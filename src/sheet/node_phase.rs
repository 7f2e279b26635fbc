//! The node passes' phases: each thread's share of the kick–drift (with
//! its contact candidates) and of the heat–kick (with the node totals),
//! over `node_pass.rs`'s kernels.

use super::execution::Workspace;
use super::node_pass::{
    BlockedHeatKick, HeatKick, HeatKickNodes, KickDriftNodes, KickSums, MeasureSums, NODE_BLOCK,
    Probe, blocks_of, kick_drift,
};
use super::parts::Parts;
use super::rest::intersect;
use crate::simd::Phase;
use glam::DVec3;
use std::ops::Range;

/// The kick–drift's share of a thread (see [`Sheet::kick_drift`]).
pub(super) struct KickDriftPhase<'a> {
    pub(super) plan: &'a super::schedule::Plan,
    pub(super) awake: Range<usize>,
    pub(super) h: f64,
    pub(super) dt: f64,
    pub(super) gravity: DVec3,
    pub(super) probe: Option<Probe>,
    pub(super) position: [Parts<'a, f64>; 3],
    pub(super) velocity: [Parts<'a, f64>; 3],
    pub(super) force: [&'a [f64]; 3],
    pub(super) mass: &'a [f64],
    pub(super) mass_classes: &'a super::state::MassClasses,
    pub(super) inv_mass: &'a [f64],
    /// The self contact's drift test, if it is on.
    pub(super) watch: Option<crate::contact::DriftWatch<'a>>,
    pub(super) sums: Parts<'a, KickSums>,
    pub(super) work: Parts<'a, Workspace>,
}

impl Phase for KickDriftPhase<'_> {
    #[inline(always)]
    fn run(&self, m: usize) {
        let plan = self.plan;
        let strip = plan.strip(m);
        let w = &mut self.work.take(m)[0];
        w.candidates.clear();
        w.drifted.clear();
        let [x, y, z] = &self.position;
        let [vx, vy, vz] = &self.velocity;
        let [fx, fy, fz] = self.force;
        let s = strip.clone();
        let mut n = KickDriftNodes {
            position: [x.take(m), y.take(m), z.take(m)],
            velocity: [vx.take(m), vy.take(m), vz.take(m)],
            force: [&fx[s.clone()], &fy[s.clone()], &fz[s.clone()]],
            inv_mass: &self.inv_mass[s.clone()],
            watch: self.watch.map(|w| w.slice(s)),
        };
        let sums = self.sums.take(m);
        let b0 = plan.block_cuts[m];
        let mine = intersect(&strip, &self.awake);
        for b in blocks_of(&mine) {
            let r = intersect(&mine, &(b * NODE_BLOCK..(b + 1) * NODE_BLOCK));
            let local = r.start - strip.start..r.end - strip.start;
            sums[b - b0] = kick_drift(
                &mut n,
                self.mass_classes.masses(self.mass, b, r.clone()),
                local,
                self.h,
                self.dt,
                self.gravity,
                self.probe,
                strip.start,
                &mut w.candidates,
                &mut w.drifted,
            );
        }
    }
}

/// The heat–kick's share of a thread (see [`Sheet::heat_kick`]).
pub(super) struct HeatKickPhase<'a> {
    pub(super) plan: &'a super::schedule::Plan,
    pub(super) reach: Range<usize>,
    pub(super) kick: HeatKick,
    pub(super) velocity: [Parts<'a, f64>; 3],
    pub(super) temperature: &'a [f64],
    pub(super) temperature_next: Parts<'a, f64>,
    pub(super) force: [&'a [f64]; 3],
    pub(super) heat_in: &'a [f64],
    pub(super) mass: &'a [f64],
    pub(super) mass_classes: &'a super::state::MassClasses,
    pub(super) inv_mass: &'a [f64],
    pub(super) sums: Parts<'a, MeasureSums>,
}

impl Phase for HeatKickPhase<'_> {
    #[inline(always)]
    fn run(&self, m: usize) {
        let plan = self.plan;
        let strip = plan.strip(m);
        let s = strip.clone();
        let [fx, fy, fz] = self.force;
        let mut n = HeatKickNodes {
            velocity: [
                self.velocity[0].take(m),
                self.velocity[1].take(m),
                self.velocity[2].take(m),
            ],
            temperature: &self.temperature[s.clone()],
            temperature_out: self.temperature_next.take(m),
            force: [&fx[s.clone()], &fy[s.clone()], &fz[s.clone()]],
            heat: &self.heat_in[s.clone()],
            inv_mass: &self.inv_mass[s],
        };
        let sums = self.sums.take(m);
        let b0 = plan.block_cuts[m];
        let mut blocked = BlockedHeatKick::new();
        let mass = |b: usize, r: Range<usize>| self.mass_classes.masses(self.mass, b, r);
        let zone = intersect(&strip, &self.reach);
        blocked.advance(&mut n, mass, zone, strip.start, b0, &self.kick, sums);
        blocked.finish(b0, sums);
    }
}
