//! The sheet: its state, link schedule and execution, and what a user
//! asks of it.

use super::RuptureEvent;
use super::execution::Execution;
use super::link_pass::SegmentSums;
use super::node_pass::NODE_BLOCK;
use super::rest::Rest;
use super::schedule::LinkSchedule;
use super::state::{SheetState, SheetTotals};
use crate::contact::{Candidate, SelfContact};
use crate::contact::{ContactParameters, ContactSolver};
use crate::error::Result;
use crate::ledger::EnergyLedger;
use crate::material::{GreenLagrange, Hookean, LinkLaw, LinkLawKind, Material, ModelSwitches};
use crate::network::{Network, Nodes, Vec3s};
use glam::DVec3;

/// A chain-mail sheet: its [`Network`], [`Material`] and [`ModelSwitches`],
/// and the running [`SheetTotals`].
///
/// A sheet is advanced by an [`crate::integrators::Integrator`]; rigid bodies
/// enter a step as [`crate::contact::ContactBody`] snapshots. Inside, it is
/// three parts: its *state* (nodes, links, accumulators, totals), its *link
/// schedule* (the links cut into segments, the unit of the link pass) and
/// its *execution* (threads, the awake range, the vector path), which
/// changes the speed of a step and never its result.
#[derive(Clone, Debug)]
pub struct Sheet {
    pub(super) state: SheetState,
    pub(super) schedule: LinkSchedule,
    pub(super) execution: Execution,
    pub(super) material: Material,
    pub(super) switches: ModelSwitches,
    pub(super) contact_parameters: ContactParameters,
    pub(super) contact: ContactSolver,
    /// The contact candidates of the current step.
    pub(super) candidates: Vec<Candidate>,
    /// The step the current link pass is for, s.
    pub(super) step_dt: f64,
    /// The network was lent out mutably since the last link pass: the
    /// links' results may not be those of the current positions.
    pub(super) links_stale: bool,
    /// Contact between the sheet's own nodes, when switched on and the
    /// sheet has links.
    pub(super) self_contact: Option<SelfContact>,
}

impl Sheet {
    /// A sheet of `network` made of `material`, computing the parts of the
    /// model that `switches` turn on. The network is taken as it is: its
    /// current positions, velocities, temperatures and supports are the
    /// initial state.
    ///
    /// # Errors
    /// [`crate::MailleError::InvalidParameter`] if a material parameter is
    /// out of range.
    pub fn new(network: Network, material: Material, switches: ModelSwitches) -> Result<Self> {
        material.validate()?;
        let n = network.nodes.len();
        let schedule = LinkSchedule::new(&network.links.ends, &network.links.rest_length);
        let rest = Rest::all_awake(n, schedule.span);
        let execution = Execution::new(rest, n.div_ceil(NODE_BLOCK));
        let mut sheet = Self {
            state: SheetState::new(network),
            schedule,
            execution,
            material,
            switches,
            contact_parameters: ContactParameters::default(),
            contact: ContactSolver::default(),
            candidates: Vec::new(),
            step_dt: 0.0,
            links_stale: true,
            self_contact: None,
        };
        // Forces, stored energy and stiffness of the initial state.
        sheet.state.refresh_supports();
        sheet.links_heat_kick(0.0);
        sheet.classify_rest();
        if let Some(shortest) = sheet.state.network.links.shortest_intact() {
            let radius = sheet.state.network.contact_radius.unwrap_or(0.5 * shortest);
            sheet.set_contact_radius(radius)?;
        }
        Ok(sheet)
    }

    /// Skips the nodes at rest (default: on): nodes and links the
    /// disturbance has not reached yet are left out of the step, which
    /// changes no bit of the result (see [`Self::awake_nodes`]). Off: every
    /// node and link, every step.
    #[must_use]
    pub fn with_rest_skipping(mut self, on: bool) -> Self {
        self.set_rest_skipping(on);
        self
    }

    /// Turns the skipping of resting nodes on or off (see
    /// [`Self::with_rest_skipping`]). Between steps, at any time: turning it
    /// on sorts the nodes afresh from the current state (every node stays
    /// awake if the network was changed since the last step).
    pub fn set_rest_skipping(&mut self, on: bool) {
        self.execution.rest.enabled = on;
        self.classify_rest();
    }

    /// Whether resting nodes are skipped.
    pub fn rest_skipping(&self) -> bool {
        self.execution.rest.enabled
    }

    /// The nodes the next step updates, as a range of indices: every node
    /// outside it is exactly at rest (zero velocity, force and heat, the
    /// initial temperature, its links unloaded) and stays so until a
    /// neighbour or a body disturbs it. Grows as the disturbance spreads;
    /// all nodes with skipping off.
    pub fn awake_nodes(&self) -> std::ops::Range<usize> {
        self.execution.rest.awake()
    }

    /// Sorts the nodes into awake and at rest from the current state.
    pub(crate) fn classify_rest(&mut self) {
        if self.links_stale {
            self.execution.rest.wake_all();
            return;
        }
        let loaded = match self.material.law {
            LinkLawKind::GreenLagrange => self.loaded_nodes::<GreenLagrange>(),
            LinkLawKind::Hookean => self.loaded_nodes::<Hookean>(),
        };
        let s = &self.state;
        let nodes = &s.network.nodes;
        let theta0 = self.material.initial_temperature;
        let pulled = s.gravity != DVec3::ZERO;
        let (force, heat) = (&s.force, &s.heat);
        self.execution.rest.classify(|i| {
            pulled
                || loaded[i]
                || nodes.velocity.get(i) != DVec3::ZERO
                || force.get(i) != DVec3::ZERO
                || heat[i] != 0.0
                || nodes.temperature[i] != theta0
        });
        // What the step leaves out: the resting blocks' boxes (for contact),
        // and the stored energy of the segments no awake node touches
        // (their links are unloaded).
        let awake = self.execution.rest.awake();
        let boxes = &mut self.execution.block_boxes;
        boxes.clear();
        for b in 0..nodes.len().div_ceil(NODE_BLOCK) {
            let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
            for i in b * NODE_BLOCK..((b + 1) * NODE_BLOCK).min(nodes.len()) {
                let x = nodes.position.get(i);
                lo = lo.min(x);
                hi = hi.max(x);
            }
            boxes.push((lo, hi));
        }
        for (g, s) in self.schedule.segments.iter().zip(&mut self.schedule.sums) {
            if !g.touches(&awake) {
                *s = SegmentSums {
                    max_stiffness: s.max_stiffness,
                    ..SegmentSums::default()
                };
            }
        }
    }

    /// Which nodes have a link that carries a force or conducts heat.
    fn loaded_nodes<L: LinkLaw>(&self) -> Vec<bool> {
        let s = &self.state;
        let nodes = &s.network.nodes;
        let links = &s.network.links;
        let mut loaded = vec![false; nodes.len()];
        for (l, &[a, b]) in links.ends.iter().enumerate() {
            let (a, b) = (a as usize, b as usize);
            if s.constants.area_over_length[l] == 0.0 {
                continue;
            }
            let d = nodes.position.get(b) - nodes.position.get(a);
            let strain = L::strain(d.length_squared() * s.constants.inv_rest_length_sq[l]);
            if strain > links.plastic_strain[l] || nodes.temperature[a] != nodes.temperature[b] {
                loaded[a] = true;
                loaded[b] = true;
            }
        }
        loaded
    }

    /// Sets a uniform gravity on the free nodes, m/s² (default: none). Its
    /// work is booked as external work.
    #[must_use]
    pub fn with_gravity(mut self, gravity: DVec3) -> Self {
        self.state.gravity = gravity;
        self
    }

    /// Steps the sheet on `threads` threads (default: 1), or on as many as
    /// the machine has cores ([`crate::machine::cores`]) if that is fewer:
    /// [`Sheet::threads`] says which. The answer is the same bit for bit for
    /// any count: every pass is cut so that each thread writes its own
    /// entries, and sums are taken over fixed blocks added in order.
    ///
    /// # Errors
    /// [`crate::MailleError::InvalidParameter`] if `threads` is 0 or more
    /// than 256, or the system cannot start the threads.
    pub fn with_threads(mut self, threads: usize) -> Result<Self> {
        self.set_threads(threads)?;
        Ok(self)
    }

    /// Sets the number of threads (see [`Sheet::with_threads`]).
    ///
    /// # Errors
    /// As [`Sheet::with_threads`].
    pub fn set_threads(&mut self, threads: usize) -> Result<()> {
        self.execution.set_threads(threads)
    }

    /// The number of threads the sheet steps on (at most the machine's
    /// cores, whatever was asked).
    pub fn threads(&self) -> usize {
        self.execution.threads()
    }

    /// Bytes the sheet's arrays hold, per node and per link: the node state,
    /// the per-node accumulators, the link state and constants (the
    /// schedule, about a segment of 16 bytes per hundred links, and the
    /// scratch of the contact, which scales with the nodes in contact, are
    /// left out).
    pub fn bytes_per_node_and_link(&self) -> (usize, usize) {
        fn size<T>(v: &[T]) -> usize {
            std::mem::size_of_val(v)
        }
        fn size3(v: &Vec3s) -> usize {
            v.components().iter().map(|c| size(c)).sum()
        }
        let s = &self.state;
        let nodes = &s.network.nodes;
        let node_bytes = size3(&nodes.position)
            + size(&nodes.reference_position)
            + size3(&nodes.velocity)
            + size(&nodes.mass)
            + size(&nodes.inv_mass)
            + size(&nodes.temperature)
            + size(&nodes.fixed)
            + size3(&s.force)
            + size(&s.heat)
            + size(&s.temperature_next)
            + size(&s.damping_force);
        let links = &s.network.links;
        let c = &s.constants;
        let link_bytes = size(&links.ends)
            + size(&links.rest_length)
            + size(&links.area)
            + size(&links.plastic_strain)
            + size(&links.strain)
            + size(&links.intact)
            + size(&c.inv_rest_length_sq)
            + size(&c.rest_length_sq)
            + size(&c.area_over_length);
        (
            node_bytes / nodes.len().max(1),
            link_bytes / links.len().max(1),
        )
    }

    /// The gravity on the free nodes, m/s².
    pub fn gravity(&self) -> DVec3 {
        self.state.gravity
    }

    /// Sets the gravity on the free nodes, m/s².
    pub fn set_gravity(&mut self, gravity: DVec3) {
        self.state.gravity = gravity;
    }

    /// The fixed and prescribed nodes (inverse mass zero), sorted: the
    /// list the sheet keeps, or, after [`Self::network_mut`] and before the
    /// next step refreshes it, counted afresh.
    pub fn supports(&self) -> std::borrow::Cow<'_, [u32]> {
        let s = &self.state;
        if s.supports.stale {
            let m = &s.network.nodes.inv_mass;
            (0..m.len() as u32)
                .filter(|&i| m[i as usize] == 0.0)
                .collect::<Vec<_>>()
                .into()
        } else {
            s.supports.nodes.as_slice().into()
        }
    }

    /// Keeps the impulse of each support over each step (default: off), for
    /// [`Self::support_step_impulses`]: what a body holding attached nodes
    /// feels.
    pub fn track_support_impulses(&mut self, on: bool) {
        if self.state.supports.track_impulses != on {
            self.state.supports.track_impulses = on;
            self.state.supports.stale = true;
        }
    }

    /// The impulse each support (in the order of [`Self::supports`]) gave
    /// the sheet over the last step, N·s: minus the pull of its links
    /// (empty unless [`Self::track_support_impulses`] is on).
    pub fn support_step_impulses(&self) -> &[DVec3] {
        &self.state.supports.step_impulse
    }

    /// The part of [`Self::support_step_impulses`] that held nodes against
    /// bodies in contact, N·s.
    pub fn support_contact_impulses(&self) -> &[DVec3] {
        &self.state.supports.contact_impulse
    }

    /// Sets the contact iteration's parameters.
    #[must_use]
    pub fn with_contact_parameters(mut self, parameters: ContactParameters) -> Self {
        self.contact_parameters = parameters;
        self
    }

    /// The network (nodes and links).
    pub fn network(&self) -> &Network {
        &self.state.network
    }

    /// The network, mutable: change velocities, temperatures or supports
    /// between steps (the topology and reference geometry are fixed).
    /// Every node is awake afterwards (see [`Self::awake_nodes`]), until
    /// [`Self::set_rest_skipping`] sorts them again after a step.
    pub fn network_mut(&mut self) -> &mut Network {
        self.state.supports.stale = true;
        // Whatever the caller changes is awake, and may be hotter.
        self.execution.rest.wake_all();
        self.links_stale = true;
        self.state.hottest = f64::INFINITY;
        self.state.temperature_next_synced = false;
        &mut self.state.network
    }

    /// The nodes, for an integrator that moves them itself (every node
    /// awake).
    pub(crate) fn nodes_mut(&mut self) -> &mut Nodes {
        self.execution.rest.wake_all();
        self.state.hottest = f64::INFINITY;
        self.state.temperature_next_synced = false;
        &mut self.state.network.nodes
    }

    /// The nodes, mutable, and the link forces of the last link pass.
    pub(crate) fn nodes_mut_with_forces(&mut self) -> (&mut Nodes, &Vec3s) {
        self.execution.rest.wake_all();
        self.state.hottest = f64::INFINITY;
        self.state.temperature_next_synced = false;
        (&mut self.state.network.nodes, &self.state.force)
    }

    /// The link-damping part of the link forces, N (empty with damping off).
    pub(crate) fn damping_forces(&self) -> &[DVec3] {
        &self.state.damping_force
    }

    /// Books what an iterating integrator's step `dt` (s) exchanged with
    /// the world outside the links, its contact's report, and the supports'
    /// impulses (`−Δt·f` each, the supports as listed).
    pub(crate) fn book_step(
        &mut self,
        terms: super::state::ExternalTerms,
        contact: crate::contact::ContactReport,
        dt: f64,
        supports: &[u32],
    ) {
        self.state.book(terms);
        if self.state.supports.track_impulses {
            for (k, &i) in supports.iter().enumerate() {
                self.state.supports.step_impulse[k] = -dt * self.state.force.get(i as usize);
            }
            self.state.supports.contact_impulse.fill(DVec3::ZERO);
            // The fixed nodes a body met: their supports held them.
            for &c in self.contact.hits() {
                let c = &self.candidates[c as usize];
                if c.fixed
                    && let Ok(k) = self.state.supports.nodes.binary_search(&c.node)
                {
                    self.state.supports.step_impulse[k] -= c.impulse;
                    self.state.supports.contact_impulse[k] -= c.impulse;
                }
            }
        }
        let t = &mut self.state.totals;
        t.nodes_in_contact = contact.nodes_in_contact;
        if contact.cap_hits > 0 {
            t.contact_cap_hits += 1;
        }
    }

    /// Sets the velocity of node `i` (m/s) between steps and wakes it: a
    /// prescribed node following a body. Panics if `i` is not a node.
    #[cfg_attr(
        not(any(feature = "rapier-f64", feature = "rapier-f32")),
        allow(dead_code)
    )]
    /// Takes `work` (J), done on the sheet by the supports of nodes
    /// attached to a dynamic body, out of the external work: it is an
    /// exchange with that body's kinetic energy, which a ledger of the
    /// sheet and its bodies counts.
    pub(crate) fn book_held_work(&mut self, work: f64) {
        self.state.totals.external_work -= work;
    }

    /// Takes `energy` (J) out of the contact's dissipation: the recoil a
    /// dynamic holder got from the impulses that held its attached nodes
    /// against a body. The projection holds an attached node immovable,
    /// so it books the body's whole loss as dissipated; the holder then
    /// moves off with `½·J·M⁻¹·J` of it (and its spin's share), which the
    /// collision did not dissipate.
    pub(crate) fn book_holder_recoil(&mut self, energy: f64) {
        self.state.totals.contact_dissipation -= energy;
    }

    pub(crate) fn set_node_velocity(&mut self, i: usize, v: DVec3) {
        self.state.network.nodes.velocity.set(i, v);
        self.execution.rest.wake(i, i);
    }

    /// [`Warning::AboveMeltingPoint`](crate::Warning::AboveMeltingPoint)
    /// for the hottest node, if any node is hotter than the material's
    /// melting point (`sheet` names this sheet in the warning).
    pub fn melting_warning(&self, sheet: usize) -> Option<crate::Warning> {
        let melting_point = self.material.melting_point;
        if self.state.totals.max_temperature <= melting_point {
            return None;
        }
        let t = self.state.network.nodes.temperatures();
        let (node, &temperature) = t.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1))?;
        Some(crate::Warning::AboveMeltingPoint {
            sheet,
            node: node as u32,
            temperature,
            melting_point,
            time: self.state.totals.time,
        })
    }

    /// The material.
    pub fn material(&self) -> &Material {
        &self.material
    }

    /// The model switches.
    pub fn switches(&self) -> ModelSwitches {
        self.switches
    }

    /// The contact parameters.
    pub fn contact_parameters(&self) -> &ContactParameters {
        &self.contact_parameters
    }

    /// Running totals.
    pub fn totals(&self) -> &SheetTotals {
        &self.state.totals
    }

    /// Every rupture so far, in order.
    pub fn ruptures(&self) -> &[RuptureEvent] {
        &self.state.ruptures
    }

    /// Net force on each node from its links at the last link update, N.
    pub fn link_forces(&self) -> &Vec3s {
        &self.state.force
    }

    /// Heat each node received from its links in the last link update, J.
    pub fn link_heat(&self) -> &[f64] {
        &self.state.heat
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.state.totals.time
    }

    /// The largest stable step of central differences at the current state,
    /// s: `1/√(k_t,max · (1/m)_max)` (infinite if no node is free).
    ///
    /// For a straight chain or a flat grid at rest this is `L0/c`, `c` the
    /// lattice wave speed `L0·√(𝔼·A0/(L0·m))`: `2/ω_max` exactly. Stretched
    /// links are stiffer (see [`crate::material::link_law::tangent_stiffness`]),
    /// so the step shrinks as the sheet is loaded. A safety factor below 1
    /// covers links folded onto one another, which add their stiffnesses.
    pub fn critical_time_step(&self) -> f64 {
        let t = &self.state.totals;
        let k = t.max_tangent_stiffness * t.max_inv_mass;
        if k > 0.0 {
            1.0 / k.sqrt()
        } else {
            f64::INFINITY
        }
    }

    /// Total momentum of the nodes `Σ m·v`, kg·m/s.
    pub fn momentum(&self) -> DVec3 {
        let n = &self.state.network.nodes;
        n.velocity.iter().zip(&n.mass).map(|(v, m)| *m * v).sum()
    }

    /// Mean temperature of the nodes, K (as of the last step).
    pub fn mean_temperature(&self) -> f64 {
        self.state.totals.mean_temperature
    }

    /// Mean temperature of the given nodes, K.
    pub fn mean_temperature_of(&self, indices: &[u32]) -> f64 {
        let t = &self.state.network.nodes.temperature;
        indices.iter().map(|&i| t[i as usize]).sum::<f64>() / indices.len().max(1) as f64
    }

    /// The sheet's columns of the energy ledger, with the bodies' kinetic
    /// energy `kinetic_bodies` (J) and the run's `initial` energy (J).
    pub fn ledger(&self, kinetic_bodies: f64, initial: f64) -> EnergyLedger {
        let t = &self.state.totals;
        EnergyLedger {
            kinetic_nodes: t.kinetic_energy,
            kinetic_bodies,
            elastic: t.elastic_energy,
            heat: if self.switches.thermal {
                t.heat_content
            } else {
                t.plastic_work
            },
            released_at_rupture: t.released_at_rupture,
            contact_dissipation: t.contact_dissipation,
            damping: t.damping_dissipation,
            external_work: t.external_work,
            initial,
        }
    }
}
