//! The stages of a step, shared by every integrator. Each stage is one
//! phase of the [`super::execution::Execution`] (the threads each take
//! their strip) followed by the totals it feeds, added in one order:
//!
//! ```text
//! kick–drift   v += ½Δt·f/m, x += Δt·v, accumulators cleared, contact candidates listed
//! contact      the projection of the candidates out of every body      (one thread)
//! links        every link's strain, flow, heat, rupture, force, stiffness (link_pass.rs)
//! heat–kick    θ += Q/(m·c), v += ½Δt·f/m, measuring the node totals
//! ```

use super::Sheet;
use super::booking::{LinkPass, book_link_pass};
use super::link_pass::{LinkParameters, Pass, PassConfig, SegmentSums};
use super::link_phase::LinkPhase;
use super::node_pass::{HeatKick, KickSums, NODE_BLOCK, Probe, blocks_of};
use super::node_phase::{HeatKickPhase, KickDriftPhase};
use super::parts::Parts;
use super::rest::intersect;
use super::state::ExternalTerms;
use crate::contact::{Candidate, ContactBody, ContactReport};
use crate::material::flow_rule::Softening;
use crate::material::{GreenLagrange, Hookean, LinkLaw, LinkLawKind};
use glam::DVec3;
use std::ops::Range;

impl Sheet {
    /// Starts a step: the supports listed afresh if they changed, every
    /// node awake under gravity, the per-support impulses cleared.
    pub(crate) fn begin_step(&mut self) {
        self.state.refresh_supports();
        // Gravity pulls every free node: none is at rest.
        if self.state.gravity != DVec3::ZERO {
            self.execution.rest.wake_all();
        }
        self.state.supports.step_impulse.fill(DVec3::ZERO);
        self.state.supports.contact_impulse.fill(DVec3::ZERO);
    }

    /// Brings the execution's plan up to date with the awake range.
    fn make_plan(&mut self) {
        let nodes = self.state.network.nodes.len();
        let links = self.state.network.links.len();
        self.execution.plan(nodes, links, &self.schedule.segments);
    }

    /// **Kick–drift**: `v += h·(f/m + g)` on the free nodes, then
    /// `x += Δt·v` (a fixed node keeps its velocity; its support supplies
    /// `−f`, whose impulse and work are booked), the accumulators cleared
    /// for the link pass; the nodes that land in a body's swept box are
    /// the contact's candidates.
    pub(crate) fn kick_drift(&mut self, h: f64, dt: f64, bodies: &[ContactBody]) {
        self.state.refresh_supports();
        self.book_damping_kick(h);
        self.state.track_support_kick(h);
        let probe = if bodies.is_empty() {
            None
        } else {
            let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
            for b in bodies {
                let (l, u) = if self.contact_parameters.aabb_filter {
                    b.swept_box(dt)
                } else {
                    (DVec3::splat(f64::NEG_INFINITY), DVec3::splat(f64::INFINITY))
                };
                lo = lo.min(l);
                hi = hi.max(u);
            }
            Some(Probe { lo, hi })
        };
        self.make_plan();
        let awake = self.execution.rest.awake();
        self.candidates.clear();
        if let Some(p) = probe {
            self.resting_candidates(p, 0..awake.start);
        }
        {
            let gravity = self.state.gravity;
            let plan = &self.execution.plan;
            let members = plan.members;
            let nodes = &mut self.state.network.nodes;
            let [x, y, z] = nodes.position.components_mut();
            let [vx, vy, vz] = nodes.velocity.components_mut();
            let cuts = &plan.node_cuts[..];
            let parts = |s| Parts::new(s, cuts);
            let (x, y, z) = (parts(x), parts(y), parts(z));
            let (vx, vy, vz) = (parts(vx), parts(vy), parts(vz));
            let phase = KickDriftPhase {
                plan,
                awake: awake.clone(),
                h,
                dt,
                gravity,
                probe,
                position: [x, y, z],
                velocity: [vx, vy, vz],
                force: self.state.force.components(),
                mass: &nodes.mass,
                mass_classes: &self.state.mass_classes,
                inv_mass: &nodes.inv_mass,
                watch: self.self_contact.as_ref().map(|s| s.grid.watch()),
                sums: Parts::new(&mut self.execution.kick_sums[..], &plan.block_cuts),
                work: Parts::new(
                    &mut self.execution.workspaces[..members],
                    &self.execution.member_cuts[..=members],
                ),
            };
            self.execution.runner.run(members, &phase);
        }
        let workspaces = &self.execution.workspaces[..self.execution.plan.members];
        for w in workspaces {
            self.candidates.extend_from_slice(&w.candidates);
        }
        if let Some(s) = self.self_contact.as_mut() {
            s.flagged.clear();
            for w in workspaces {
                s.flagged.extend_from_slice(&w.drifted);
            }
        }
        if let Some(p) = probe {
            let n = self.state.network.nodes.len();
            self.resting_candidates(p, awake.end..n);
        }
        let mut k = KickSums::default();
        for s in &self.execution.kick_sums[blocks_of(&awake)] {
            k.reaction += s.reaction;
            k.support_power += s.support_power;
            k.gravity_power += s.gravity_power;
        }
        self.state.book(ExternalTerms {
            support_impulse: h * k.reaction,
            support_work: h * k.support_power,
            gravity_work: dt * k.gravity_power,
            ..ExternalTerms::default()
        });
    }

    /// The resting nodes of `nodes` (outside the awake range) inside
    /// `probe`, as candidates: they are where they were when last sorted,
    /// so a block whose box misses the probe is skipped whole.
    fn resting_candidates(&mut self, probe: Probe, nodes: Range<usize>) {
        let boxes = &self.execution.block_boxes;
        let n = &self.state.network.nodes;
        for b in blocks_of(&nodes) {
            if let Some(&(lo, hi)) = boxes.get(b)
                && (hi.cmplt(probe.lo).any() || lo.cmpgt(probe.hi).any())
            {
                continue;
            }
            for i in intersect(&nodes, &(b * NODE_BLOCK..(b + 1) * NODE_BLOCK)) {
                let x = n.position.get(i);
                if x.cmpge(probe.lo).all() && x.cmple(probe.hi).all() {
                    let v = n.velocity.get(i);
                    let fixed = n.inv_mass[i] == 0.0;
                    self.candidates.push(Candidate::new(
                        i as u32,
                        [x, x, v, DVec3::ZERO],
                        n.mass[i],
                        fixed,
                    ));
                }
            }
        }
    }

    /// **Contact**: the predictor–corrector projection of the candidates
    /// out of every body over the step `dt` (see
    /// [`crate::contact::ContactSolver`]); each projected node moves onto
    /// the surface and its velocity changes by the same over `Δt`.
    pub(crate) fn project_contacts(
        &mut self,
        bodies: &mut [ContactBody],
        dt: f64,
    ) -> ContactReport {
        if bodies.is_empty() {
            self.state.totals.nodes_in_contact = 0;
            return ContactReport::default();
        }
        let report = self
            .contact
            .solve(&mut self.candidates, bodies, dt, &self.contact_parameters);
        let g = self.state.gravity;
        let nodes = &mut self.state.network.nodes;
        let supports = &mut self.state.supports;
        let mut gravity_work = 0.0;
        for &c in self.contact.hits() {
            let c = &self.candidates[c as usize];
            let i = c.node as usize;
            if c.fixed {
                // Its support held it against the body.
                if supports.track_impulses
                    && let Ok(k) = supports.nodes.binary_search(&c.node)
                {
                    supports.step_impulse[k] -= c.impulse;
                    supports.contact_impulse[k] -= c.impulse;
                }
                continue;
            }
            // Gravity's work on the correction of the drift.
            gravity_work += c.mass * g.dot(c.predicted - nodes.position.get(i));
            nodes.position.set(i, c.predicted);
            nodes.velocity.set(i, c.velocity);
            self.execution.rest.wake(i, i);
        }
        let returned = if self.switches.contact_heat && self.switches.thermal {
            self.return_contact_heat()
        } else {
            0.0
        };
        self.state.book(ExternalTerms {
            gravity_work,
            contact_work: report.external_work,
            contact_dissipation: report.dissipated - returned,
            support_impulse: report.support_impulse,
            support_work: report.support_work,
            ..ExternalTerms::default()
        });
        let t = &mut self.state.totals;
        t.nodes_in_contact = report.nodes_in_contact;
        if report.cap_hits > 0 {
            t.contact_cap_hits += 1;
        }
        report
    }

    /// The contact-heat reading: each free node the contact stage
    /// projected adds its share of the energy the stage dissipated
    /// ([`Candidate::dissipated`]) to its balance, and a positive balance
    /// is given to it as heat, `θ += Q/(m·c)`, at once (so the step's link
    /// pass already softens with it). A node riding on a body has shares of
    /// either sign (the projection takes back the links' kick, the
    /// discrete ledger's exchange, not a loss); its balance carries them,
    /// so a ride gives no heat it did not take. Returns the energy given, J
    /// (the rest stays booked as contact dissipation: a fixed node's share
    /// and the balances still owed).
    fn return_contact_heat(&mut self) -> f64 {
        let c_heat = self.material.specific_heat;
        let s = &mut self.state;
        let n = s.network.nodes.len();
        if s.contact_heat_owed.len() != n {
            s.contact_heat_owed.resize(n, 0.0);
        }
        let mut given = 0.0;
        for &c in self.contact.hits() {
            let c = &self.candidates[c as usize];
            let i = c.node as usize;
            if c.fixed {
                continue;
            }
            let owed = s.contact_heat_owed[i] + c.dissipated;
            if owed > 0.0 {
                s.contact_heat_owed[i] = 0.0;
            } else {
                s.contact_heat_owed[i] = owed;
                continue;
            }
            given += owed;
            // Both buffers: the heat–kick rewrites the next from the
            // current, and a node it does not reach keeps the next.
            let theta = s.network.nodes.temperature[i] + owed / (c.mass * c_heat);
            s.network.nodes.temperature[i] = theta;
            s.temperature_next[i] = theta;
            // The link pass's yield floor is the hottest node's.
            s.hottest = s.hottest.max(theta);
        }
        given
    }

    /// The contact of the nodes at their current positions moving at their
    /// current velocities over `dt` (s), projected out of every body (the
    /// bodies' velocities and impulses change as in a step): only the
    /// velocities of the projected nodes change, and nothing is booked in
    /// the totals. An iterating integrator's contact, and the contact cost
    /// alone (`benches/contact.rs`).
    pub fn project_nodes(&mut self, bodies: &mut [ContactBody], dt: f64) -> ContactReport {
        self.candidates.clear();
        if bodies.is_empty() {
            return ContactReport::default();
        }
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for b in bodies.iter() {
            let (l, u) = if self.contact_parameters.aabb_filter {
                b.swept_box(dt)
            } else {
                (DVec3::splat(f64::NEG_INFINITY), DVec3::splat(f64::INFINITY))
            };
            lo = lo.min(l);
            hi = hi.max(u);
        }
        let n = &self.state.network.nodes;
        for i in 0..n.len() {
            let (x, v) = (n.position.get(i), n.velocity.get(i));
            let p = x + dt * v;
            if p.cmpge(lo).all() && p.cmple(hi).all() {
                let fixed = n.inv_mass[i] == 0.0;
                self.candidates.push(Candidate::new(
                    i as u32,
                    [x, p, v, DVec3::ZERO],
                    n.mass[i],
                    fixed,
                ));
            }
        }
        let report = self
            .contact
            .solve(&mut self.candidates, bodies, dt, &self.contact_parameters);
        let nodes = &mut self.state.network.nodes;
        for &c in self.contact.hits() {
            let c = &self.candidates[c as usize];
            if !c.fixed {
                nodes.velocity.set(c.node as usize, c.velocity);
            }
        }
        report
    }

    /// The free nodes the last contact stage projected, in order (a node
    /// touching two bodies appears twice); fixed nodes a body met are left
    /// out (they kept their motion).
    pub(crate) fn contact_nodes(&self) -> impl Iterator<Item = usize> + '_ {
        self.contact
            .hits()
            .iter()
            .map(|&c| &self.candidates[c as usize])
            .filter(|c| !c.fixed)
            .map(|c| c.node as usize)
    }

    /// **Links and heat–kick**, explicit: every link evaluated at the
    /// current positions for a step `dt` — the flow rule at the mid-step
    /// strain, ruptures dated at the end of the step — and committed; then
    /// the heat–kick of `½Δt` (see [`Self::heat_kick`]). The two are one
    /// pass over the nodes: each node is heat–kicked as soon as its last
    /// link is done, while its forces are still in cache (unless link
    /// damping, which adds forces after the link pass, is on).
    #[inline(always)]
    pub(crate) fn links_heat_kick(&mut self, dt: f64) -> LinkPass {
        self.step_dt = dt;
        let h = 0.5 * dt;
        let fused = !(self.material.link_damping > 0.0 && dt > 0.0);
        let kick = fused.then_some(h);
        let pass = self.link_pass(dt, true, 1.0, self.state.hottest, kick);
        book_link_pass(&mut self.state.totals, &pass);
        if fused {
            self.state.track_support_kick(h);
            self.book_measure(h);
        } else {
            self.heat_kick(h);
        }
        pass
    }

    /// **Links**, an iterating integrator's trial: every link evaluated at
    /// the current positions (its `x_φ`) for a step `dt`, the forces seeing
    /// `Ep + φ·(Ep' − Ep)`; the new plastic strains and ruptures are kept
    /// aside until [`Self::commit_trial`]. Every node is awake.
    pub(crate) fn trial_links(&mut self, dt: f64, phi: f64) -> LinkPass {
        let links = self.state.network.links.len();
        self.state.trial_plastic_strain.resize(links, 0.0);
        self.state.trial_ruptured.resize(links, 0.0);
        self.execution.rest.wake_all();
        let hottest = self
            .state
            .network
            .nodes
            .temperature
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        self.link_pass(dt, false, phi, hottest, None)
    }

    /// Books a trial of the step `dt` (s) ending at `time` (s) as the step's:
    /// its plastic strains and ruptures (dated where the plastic strain
    /// crossed Ep*) become the links' state, its totals the sheet's. A
    /// ruptured link's area over length (and so its volume) becomes zero:
    /// from now on it loads, stores and conducts nothing.
    pub(crate) fn commit_trial(&mut self, pass: &LinkPass, time: f64, dt: f64) {
        let s = &mut self.state;
        let links = &mut s.network.links;
        let limit = self.material.rupture_plastic_strain;
        for l in 0..links.len() {
            if s.trial_ruptured[l] != 0.0 {
                let (old, new) = (links.plastic_strain[l], s.trial_plastic_strain[l]);
                // Dated by the plastic strain's crossing; on the stretch
                // reading, at the step's end.
                let f = if self.material.rupture_stretch.is_some() {
                    1.0
                } else {
                    ((limit - old) / (new - old)).clamp(0.0, 1.0)
                };
                links.intact[l] = false;
                s.constants.area_over_length[l] = 0.0;
                s.ruptures.push(super::RuptureEvent {
                    link: l as u32,
                    time: time - dt + f * dt,
                });
            }
        }
        for (ep, &t) in links.plastic_strain.iter_mut().zip(&s.trial_plastic_strain) {
            *ep = t;
        }
        book_link_pass(&mut s.totals, pass);
    }

    /// **Links after a large implicit step**: the mechanical solve has put
    /// the nodes at `x^{n+1}` with `v^{n+1}`; every link is updated for
    /// the step `dt` as the explicit pass does it (the flow rule from the
    /// start strain to the end strain, plastic heat, rupture, the forces at
    /// `x^{n+1}`), the heat goes to the nodes (`θ += Q/(m·c)`), and then
    /// conduction is solved implicitly over `dt`
    /// ([`crate::material::heat::implicit_conduction`]), since the
    /// explicit one is unstable at such steps. The node totals are measured
    /// after.
    #[cfg_attr(not(feature = "large-step"), allow(dead_code))]
    pub(crate) fn large_step_links(&mut self, dt: f64) -> LinkPass {
        self.execution.rest.wake_all();
        self.step_dt = dt;
        let conduction = self.switches.conduction;
        self.switches.conduction = false;
        let pass = self.link_pass(dt, true, 1.0, self.state.hottest, None);
        self.switches.conduction = conduction;
        book_link_pass(&mut self.state.totals, &pass);
        self.heat_kick(0.0);
        let m = &self.material;
        if self.switches.thermal && conduction && m.conductivity > 0.0 && dt > 0.0 {
            let nodes = &mut self.state.network.nodes;
            let links = &self.state.network.links;
            let c = m.specific_heat;
            let thermal_mass: Vec<f64> = nodes.mass.iter().map(|&mi| mi * c).collect();
            let conductance: Vec<f64> = self
                .state
                .constants
                .area_over_length
                .iter()
                .map(|&a| m.conductivity * a)
                .collect();
            crate::material::heat::implicit_conduction(
                &thermal_mass,
                links.ends(),
                &conductance,
                dt,
                &mut nodes.temperature,
            );
            self.state.temperature_next_synced = false;
            self.measure_nodes(0.0, false);
        }
        pass
    }

    /// The state measured at the current positions and velocities, after an
    /// iterating integrator's step: forces, stored energy and stiffness of
    /// the links (the strains of the step's end becoming the next step's
    /// start), and the node totals.
    pub(crate) fn measure_state(&mut self) {
        self.execution.rest.wake_all();
        self.step_dt = 0.0;
        let pass = self.link_pass(0.0, true, 1.0, f64::INFINITY, None);
        let t = &mut self.state.totals;
        t.elastic_energy = pass.elastic_energy;
        t.max_tangent_stiffness = pass.max_stiffness;
        self.measure_nodes(0.0, false);
    }

    /// One link pass (see `link_pass.rs`) over the segments with an end
    /// awake; `explicit`: the mid-step flow strain and the commit in place,
    /// else a trial with weight `phi`. `max_temperature` (K) bounds the end
    /// temperatures from above. With `kick = Some(h)`, each node is
    /// heat–kicked by `h` (s) once its links are done.
    fn link_pass(
        &mut self,
        dt: f64,
        explicit: bool,
        phi: f64,
        max_temperature: f64,
        kick: Option<f64>,
    ) -> LinkPass {
        let m = self.material.clone();
        let s = self.switches;
        let plastic = s.plasticity && dt > 0.0;
        let thermal = s.thermal;
        let conduct = thermal && s.conduction && m.conductivity > 0.0 && dt > 0.0;
        let softening = Softening::new(m.yield_stress, m.thermal_softening, m.initial_temperature);
        let floor = softening.yield_stress(max_temperature.max(m.initial_temperature));
        let p = LinkParameters {
            youngs: m.youngs_modulus,
            softening,
            yield_floor_sq: floor * floor,
            theta0: m.initial_temperature,
            flow_rate_dt: if plastic { m.flow_rate * dt } else { 0.0 },
            rupture_strain: match (s.rupture, m.rupture_strain_on_stretch()) {
                (false, _) => f64::INFINITY,
                (true, None) => m.rupture_plastic_strain,
                (true, Some(e)) => e,
            },
            rupture_on_strain: m.rupture_stretch.is_some(),
            conductivity_dt: if conduct { m.conductivity * dt } else { 0.0 },
            phi,
            heat_share: m.plastic_heat_share,
        };
        self.make_plan();
        // One compiled pass per case of the paper's law that the explicit
        // step meets; the rest run the general pass with the parts that
        // are off made inert (zero rates), which gives the same bits.
        let mut pass =
            match (m.law, explicit, plastic, thermal, conduct) {
                (LinkLawKind::GreenLagrange, true, true, true, true) => {
                    self.link_pass_with::<Pass<GreenLagrange, true, true, true, true>>(
                        &p, explicit, kick,
                    )
                }
                (LinkLawKind::GreenLagrange, true, true, true, false) => self
                    .link_pass_with::<Pass<GreenLagrange, true, true, true, false>>(
                        &p, explicit, kick,
                    ),
                (LinkLawKind::GreenLagrange, true, true, false, _) => {
                    self.link_pass_with::<Pass<GreenLagrange, true, true, false, false>>(
                        &p, explicit, kick,
                    )
                }
                (LinkLawKind::GreenLagrange, true, false, true, _) => {
                    self.link_pass_with::<Pass<GreenLagrange, true, false, true, false>>(
                        &p, explicit, kick,
                    )
                }
                (LinkLawKind::GreenLagrange, true, false, false, _) => {
                    self.link_pass_with::<Pass<GreenLagrange, true, false, false, false>>(
                        &p, explicit, kick,
                    )
                }
                (LinkLawKind::GreenLagrange, false, ..) => {
                    self.link_pass_with::<Pass<GreenLagrange, false, true, true, true>>(
                        &p, explicit, kick,
                    )
                }
                (LinkLawKind::Hookean, true, ..) => {
                    self.link_pass_with::<Pass<Hookean, true, true, true, true>>(&p, explicit, kick)
                }
                (LinkLawKind::Hookean, false, ..) => self
                    .link_pass_with::<Pass<Hookean, false, true, true, true>>(&p, explicit, kick),
            };
        if thermal {
            pass.heat_source = (2.0 * m.plastic_heat_share - 1.0) * pass.plastic_work;
        }
        self.link_damping(dt);
        self.links_stale = false;
        pass
    }

    /// The link pass for one law and set of switches.
    #[inline(always)]
    fn link_pass_with<C: PassConfig>(
        &mut self,
        p: &LinkParameters,
        explicit: bool,
        kick: Option<f64>,
    ) -> LinkPass {
        debug_assert_eq!(C::EXPLICIT, explicit);
        if kick.is_some() {
            self.state.sync_temperatures();
        }
        let heat_kick = kick.map(|h| HeatKick {
            h,
            gravity: self.state.gravity,
            thermal: self.switches.thermal,
            specific_heat: self.material.specific_heat,
            theta0: self.material.initial_temperature,
        });
        self.snapshot_ghosts();
        let plan = &self.execution.plan;
        let members = plan.members;
        let segments = &self.schedule.segments[..];
        let state = &mut self.state;
        let links = &mut state.network.links;
        let constants = &mut state.constants;
        let snap = &self.execution.snapshot;
        let nodes = &mut state.network.nodes;
        let [x, y, z] = nodes.position.components();
        let theta = &nodes.temperature[..];
        let [vx, vy, vz] = nodes.velocity.components_mut();
        let [fx, fy, fz] = state.force.components_mut();
        let cuts = &plan.node_cuts[..];
        let (fx, fy, fz) = (
            Parts::new(fx, cuts),
            Parts::new(fy, cuts),
            Parts::new(fz, cuts),
        );
        let (vx, vy, vz) = (
            Parts::new(vx, cuts),
            Parts::new(vy, cuts),
            Parts::new(vz, cuts),
        );
        let heat = Parts::new(&mut state.heat[..], cuts);
        let theta_next = Parts::new(&mut state.temperature_next[..], cuts);
        let lc = &plan.link_cuts[..];
        let inv_l2 = &constants.inv_rest_length_sq[..];
        let rest_length_sq = &constants.rest_length_sq[..];
        let strain = Parts::new(&mut links.strain[..], lc);
        let plastic = Parts::new(&mut links.plastic_strain[..], lc);
        let aol = Parts::new(&mut constants.area_over_length[..], lc);
        let no_cuts = &self.execution.zero_cuts[..=members];
        let (trial_ep, trial_r) = if C::EXPLICIT {
            (
                Parts::new(&mut state.trial_plastic_strain[..0], no_cuts),
                Parts::new(&mut state.trial_ruptured[..0], no_cuts),
            )
        } else {
            (
                Parts::new(&mut state.trial_plastic_strain[..], lc),
                Parts::new(&mut state.trial_ruptured[..], lc),
            )
        };
        let sums = Parts::new(&mut self.schedule.sums[..], &plan.segment_cuts);
        let work = Parts::new(
            &mut self.execution.workspaces[..members],
            &self.execution.member_cuts[..=members],
        );
        let phase = LinkPhase::<C> {
            p,
            plan,
            segments,
            awake: self.execution.rest.awake(),
            reach: self.execution.rest.reach(),
            position: [x, y, z],
            theta,
            inv_rest_length_sq: inv_l2,
            rest_length_sq,
            geometry: &self.schedule.geometry,
            geometries: &self.schedule.geometries,
            snapshot: snap,
            force: [fx, fy, fz],
            heat,
            strain,
            plastic,
            area_over_length: aol,
            trial_plastic_strain: trial_ep,
            trial_ruptured: trial_r,
            sums,
            work,
            kick: heat_kick,
            velocity: [vx, vy, vz],
            temperature_next: theta_next,
            mass: &nodes.mass,
            mass_classes: &state.mass_classes,
            inv_mass: &nodes.inv_mass,
            measure_sums: Parts::new(&mut self.execution.measure_sums[..], &plan.block_cuts),
            law: std::marker::PhantomData,
        };
        self.execution.runner.run(members, &phase);
        let pass = self.pass_totals();
        self.record_ruptures(C::EXPLICIT);
        pass
    }

    /// The ghosted segments' state before the pass, copied to the snapshot
    /// (their owners write it during the pass).
    fn snapshot_ghosts(&mut self) {
        let plan = &self.execution.plan;
        let segments = &self.schedule.segments[..];
        let links = &self.state.network.links;
        let constants = &self.state.constants;
        let snap = &mut self.execution.snapshot;
        for v in [
            &mut snap.strain,
            &mut snap.plastic_strain,
            &mut snap.area_over_length,
        ] {
            v.resize(plan.snapshot_len, 0.0);
        }
        for &(s, at) in &plan.ghosted {
            let r = segments[s as usize].links();
            let at = at as usize..at as usize + r.len();
            snap.strain[at.clone()].copy_from_slice(&links.strain[r.clone()]);
            snap.plastic_strain[at.clone()].copy_from_slice(&links.plastic_strain[r.clone()]);
            snap.area_over_length[at].copy_from_slice(&constants.area_over_length[r]);
        }
    }

    /// The pass's totals, in segment order (a ghost's sums are its
    /// owner's).
    fn pass_totals(&self) -> LinkPass {
        let mut pass = LinkPass::default();
        for s in &self.schedule.sums {
            pass.elastic_energy += s.elastic_energy;
            pass.max_stiffness = pass.max_stiffness.max(s.max_stiffness);
        }
        let plan = &self.execution.plan;
        for m in 0..plan.members {
            for task in plan.tasks[m].iter().filter(|t| t.ghost.is_none()) {
                let s: &SegmentSums = &self.schedule.sums[task.segment as usize];
                pass.plastic_work += s.plastic_work;
                pass.released += s.released;
                pass.ruptures += s.ruptures as usize;
            }
        }
        pass
    }

    /// The threads' ruptures in link order, dated where their plastic
    /// strain crossed Ep* within the step (an explicit pass's; an implicit
    /// one's are trials), and the resting nodes the pass loaded woken.
    fn record_ruptures(&mut self, explicit: bool) {
        let (start, dt) = (self.state.totals.time, self.step_dt);
        let e = &mut self.execution;
        for w in &e.workspaces[..e.plan.members] {
            if explicit {
                for &(l, f) in &w.ruptures {
                    self.state.network.links.intact[l as usize] = false;
                    self.state.ruptures.push(super::RuptureEvent {
                        link: l,
                        time: start + f * dt,
                    });
                }
            }
            for i in w.loaded.0.into_iter().chain(w.loaded.1) {
                e.rest.wake(i, i);
            }
        }
    }

    /// **Heat–kick**: `θ += Q/(m·c)` (thermal field on), then
    /// `v += h·(f/m + g)` on the free nodes, measuring the node totals
    /// after it: the kinetic energy, the heat content `Σ m·c·(θ − θ0)`, the
    /// highest and the mean temperature. The kinetic energy is central
    /// differences' own, `Σ ½m·v^{n−½}·v^{n+½} = Σ ½m·(|v^n|² − h²|f^n/m|²)`:
    /// the quantity the scheme conserves exactly for linear links, so the
    /// ledger's drift shows the scheme's error rather than its O(Δt²)
    /// oscillation (see [`crate::ledger`]).
    pub(crate) fn heat_kick(&mut self, h: f64) {
        self.book_damping_kick(h);
        self.state.track_support_kick(h);
        self.measure_nodes(h, self.switches.thermal);
    }

    /// The heat–kick's pass over the nodes the links reach: the heat
    /// update if `heat`, the kick `h`, the node totals.
    fn measure_nodes(&mut self, h: f64, heat: bool) {
        self.make_plan();
        self.state.sync_temperatures();
        let reach = self.execution.rest.reach();
        {
            let plan = &self.execution.plan;
            let nodes = &mut self.state.network.nodes;
            let cuts = &plan.node_cuts[..];
            let [vx, vy, vz] = nodes.velocity.components_mut();
            let (vx, vy, vz) = (
                Parts::new(vx, cuts),
                Parts::new(vy, cuts),
                Parts::new(vz, cuts),
            );
            let phase = HeatKickPhase {
                plan,
                reach,
                kick: HeatKick {
                    h,
                    gravity: self.state.gravity,
                    thermal: heat,
                    specific_heat: self.material.specific_heat,
                    theta0: self.material.initial_temperature,
                },
                velocity: [vx, vy, vz],
                temperature: &nodes.temperature,
                temperature_next: Parts::new(&mut self.state.temperature_next[..], cuts),
                force: self.state.force.components(),
                heat_in: &self.state.heat,
                mass: &nodes.mass,
                mass_classes: &self.state.mass_classes,
                inv_mass: &nodes.inv_mass,
                sums: Parts::new(&mut self.execution.measure_sums[..], &plan.block_cuts),
            };
            self.execution.runner.run(plan.members, &phase);
        }
        self.book_measure_with(h, heat);
    }

    /// Link damping (Kelvin–Voigt): `S_v = η·dE/dt` on the taut links, the
    /// total stress kept ≥ 0 (a link never pushes), added to the forces;
    /// only when `η > 0` and `Δt > 0`.
    fn link_damping(&mut self, dt: f64) {
        match self.material.law {
            LinkLawKind::GreenLagrange => self.link_damping_with::<GreenLagrange>(dt),
            LinkLawKind::Hookean => self.link_damping_with::<Hookean>(dt),
        }
    }

    fn link_damping_with<L: LinkLaw>(&mut self, dt: f64) {
        let eta = self.material.link_damping;
        let s = &mut self.state;
        let damping = &mut s.damping_force;
        if !(eta > 0.0 && dt > 0.0) {
            damping.clear();
            return;
        }
        let youngs = self.material.youngs_modulus;
        let nodes = &s.network.nodes;
        let links = &s.network.links;
        let c = &s.constants;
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
            s.force.add(a, f);
            s.force.add(b, -f);
            damping[a] += f;
            damping[b] -= f;
        }
    }

    /// Advances the clock by `dt` and counts the step.
    pub(crate) fn advance_clock(&mut self, dt: f64) {
        self.state.totals.time += dt;
        self.state.totals.steps += 1;
    }

    /// The first non-finite quantity of the current state, if any, named
    /// with its value.
    pub(crate) fn non_finite_quantity(&self) -> Option<String> {
        let t = &self.state.totals;
        let checks = [
            ("node kinetic energy", t.kinetic_energy),
            ("stored elastic energy", t.elastic_energy),
            ("heat content", t.heat_content),
            ("maximum temperature", t.max_temperature),
            ("mean temperature", t.mean_temperature),
            ("contact dissipation", t.contact_dissipation),
        ];
        checks
            .iter()
            .find(|(_, v)| !v.is_finite())
            .map(|(name, v)| format!("{name} is {v}"))
    }
}
