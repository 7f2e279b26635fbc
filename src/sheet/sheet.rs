//! The sheet: state, constants and totals.

use super::link_kernel::{LinkRun, link_runs, segments};
use super::link_update::{Deferred, LinkConstants};
use super::parallel::Parallel;
use super::rest::Rest;
use crate::contact::{ContactParameters, ContactSolver};
use crate::error::Result;
use crate::ledger::EnergyLedger;
use crate::material::{Material, ModelSwitches};
use crate::network::{Network, Vec3s};
use glam::DVec3;

/// The shortest stretch of consecutive ruptured links a compaction drops
/// from the link pass: a shorter one costs less as zero lanes than as a
/// cut in a segment. Measured with `examples/torn_sheet.rs` under callgrind
/// (a 41² sheet 75 % torn), against no compaction: stretches of 1 (every
/// ruptured link dropped) cost 6.9 % more instructions; 4, 8, 16, 32 save
/// 5.3, 6.8, 5.6, 2.0 %.
const COMPACTION_GAP: usize = 8;

/// Which links stay in the link pass: the intact ones, and the ruptured
/// ones in stretches shorter than `gap`.
fn lane_links(intact: &[bool], gap: usize) -> Vec<bool> {
    let mut keep = intact.to_vec();
    let mut l = 0;
    while l < intact.len() {
        if intact[l] {
            l += 1;
            continue;
        }
        let end = (l..intact.len())
            .find(|&k| intact[k])
            .unwrap_or(intact.len());
        if end - l < gap {
            keep[l..end].fill(true);
        }
        l = end;
    }
    keep
}

/// A link rupture: which link, and when.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RuptureEvent {
    /// Index of the link.
    pub link: u32,
    /// Simulated time of the rupture, s.
    pub time: f64,
}

/// Running totals of a sheet, updated by every step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SheetTotals {
    /// Simulated time, s.
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
    /// Kinetic energy of the nodes at the current time, J.
    pub kinetic_energy: f64,
    /// Elastic energy stored in the intact links, J.
    pub elastic_energy: f64,
    /// Heat content `Σ m·c·(θ − θ0)`, J (zero when isothermal).
    pub heat_content: f64,
    /// Plastic work done since the start, J.
    pub plastic_work: f64,
    /// Elastic energy the ruptured links held when they broke, J.
    pub released_at_rupture: f64,
    /// Kinetic energy removed by the contact projections, J.
    pub contact_dissipation: f64,
    /// Work done by prescribed nodes, immovable bodies and gravity, J.
    pub external_work: f64,
    /// Energy dissipated by link damping, J.
    pub damping_dissipation: f64,
    /// Impulse the supports (fixed and prescribed nodes) gave the sheet, N·s.
    pub support_impulse: DVec3,
    /// Largest axial tangent stiffness of any intact link at the last link
    /// update, N/m (taut stiffness for slack links).
    pub max_tangent_stiffness: f64,
    /// Largest inverse mass of a free node, 1/kg.
    pub max_inv_mass: f64,
    /// Highest node temperature now, K.
    pub max_temperature: f64,
    /// Ruptured links so far.
    pub broken_links: usize,
    /// Steps whose contact iteration hit its cap.
    pub contact_cap_hits: u64,
    /// Nodes projected by contact in the last step.
    pub nodes_in_contact: u32,
}

/// A chain-mail sheet: its [`Network`], [`Material`] and [`ModelSwitches`],
/// the per-step accumulators, and the running [`SheetTotals`].
///
/// A sheet is advanced by an [`crate::integrators::Integrator`]; rigid bodies
/// enter a step as [`crate::contact::ContactBody`] snapshots.
#[derive(Clone, Debug)]
pub struct Sheet {
    pub(crate) network: Network,
    pub(crate) material: Material,
    pub(crate) switches: ModelSwitches,
    pub(crate) contact_parameters: ContactParameters,
    // Per-link constants, derived once, one array each.
    pub(crate) link_constants: LinkConstants,
    // Every link in runs of consecutive nodes (the gather's order), and the
    // runs of the links in the lanes cut into segments (the link pass's
    // units of work): the intact links and those ruptured since the last
    // compaction.
    pub(crate) runs: Vec<LinkRun>,
    pub(crate) segments: Vec<LinkRun>,
    // How many links in `segments` ruptured since the last compaction.
    pub(crate) ruptured_in_lanes: usize,
    // The segments with an end awake and their link ranges, this step's
    // (kept to reuse their storage).
    pub(crate) live_segments: Vec<usize>,
    pub(crate) live_spans: Vec<std::ops::Range<usize>>,
    // Drop ruptured links from the lanes (default: on).
    pub(crate) compaction: bool,
    // Per-link results of the last link evaluation: the force on end `a`
    // (N) and the heat conducted into `a` (J).
    pub(crate) link_force: Vec3s,
    pub(crate) link_heat: Vec<f64>,
    // Per-node accumulators of the last link update.
    pub(crate) force: Vec3s,
    pub(crate) heat: Vec<f64>,
    // Links set aside for the flow rule by the last link evaluation.
    pub(crate) deferred: Vec<Deferred>,
    pub(crate) contact: ContactSolver,
    // The fixed and prescribed nodes; stale once the network was lent out
    // mutably.
    pub(crate) supports: Vec<u32>,
    pub(crate) supports_stale: bool,
    // The impulse each support gave the sheet over the last step, N·s.
    pub(crate) support_step_impulse: Vec<DVec3>,
    // Uniform gravity on the free nodes, m/s².
    pub(crate) gravity: DVec3,
    // The link damping part of `force` (empty with damping off), N.
    pub(crate) damping_force: Vec<DVec3>,
    pub(crate) totals: SheetTotals,
    pub(crate) ruptures: Vec<RuptureEvent>,
    // The threads this sheet steps on (default: one).
    pub(crate) parallel: Parallel,
    // The nodes a step updates (the others are exactly at rest).
    pub(crate) rest: Rest,
    // Largest axial tangent stiffness of each segment's links at its last
    // evaluation, N/m (the flagged links' are booked apart).
    pub(crate) segment_stiffness: Vec<f64>,
    // The network was lent out mutably since the last link evaluation: the
    // per-link results may not be those of the current positions.
    pub(crate) links_stale: bool,
}

impl Sheet {
    /// A sheet of `network` made of `material`, computing the parts of the
    /// model that `switches` turn on. The network is taken as it is: its
    /// current positions, velocities, temperatures and supports are the
    /// initial state. Errors if a material parameter is out of range.
    pub fn new(network: Network, material: Material, switches: ModelSwitches) -> Result<Self> {
        material.validate()?;
        let links = &network.links;
        let n_links = links.len();
        let link_constants = LinkConstants::new(links);
        let runs = link_runs(&links.ends, |_| true);
        let segments = segments(&link_runs(&links.ends, |l| links.intact[l]));
        let n = network.nodes.len();
        let span = links
            .ends
            .iter()
            .map(|&[a, b]| a.abs_diff(b) as usize)
            .max()
            .unwrap_or(0);
        let n_segments = segments.len();
        let mut sheet = Self {
            network,
            material,
            switches,
            contact_parameters: ContactParameters::default(),
            link_constants,
            runs,
            segments,
            ruptured_in_lanes: 0,
            live_segments: Vec::new(),
            live_spans: Vec::new(),
            compaction: true,
            link_force: Vec3s::zeros(n_links),
            link_heat: vec![0.0; n_links],
            force: Vec3s::zeros(n),
            heat: vec![0.0; n],
            deferred: Vec::new(),
            contact: ContactSolver::default(),
            supports: Vec::new(),
            supports_stale: true,
            support_step_impulse: Vec::new(),
            gravity: DVec3::ZERO,
            damping_force: Vec::new(),
            totals: SheetTotals::default(),
            ruptures: Vec::new(),
            parallel: Parallel::default(),
            rest: Rest::all_awake(n, span),
            segment_stiffness: vec![0.0; n_segments],
            links_stale: true,
        };
        sheet.totals.broken_links = sheet.network.links.broken_count();
        // Forces, stored energy and stiffness of the initial state.
        sheet.update_links(0.0);
        sheet.kick::<true>(0.0);
        sheet.classify_rest();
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
        self.rest.enabled = on;
        self.classify_rest();
    }

    /// Drops ruptured links from the link pass (default: on): once the
    /// links ruptured since the last compaction are 1/32 of those the pass
    /// goes through, and every node is awake, the pass's segments are cut
    /// afresh around every stretch of at least 8 consecutive ruptured links
    /// (shorter ones cost less as zero lanes than as cuts). The forces, heat and motion are the same bits
    /// either way; the stored elastic energy, summed in other groups, may
    /// differ in its last bits.
    #[must_use]
    pub fn with_link_compaction(mut self, on: bool) -> Self {
        self.compaction = on;
        self
    }

    /// Whether ruptured links are dropped from the link pass.
    pub fn link_compaction(&self) -> bool {
        self.compaction
    }

    /// Links the link pass goes through: the intact ones and those ruptured
    /// since the last compaction.
    pub fn links_in_pass(&self) -> usize {
        self.segments.iter().map(|s| s.len as usize).sum()
    }

    /// Cuts the link pass's segments afresh without the ruptured links.
    pub(crate) fn compact_links(&mut self) {
        let links = &self.network.links;
        let keep = lane_links(&links.intact, COMPACTION_GAP);
        self.segments = segments(&link_runs(&links.ends, |l| keep[l]));
        self.ruptured_in_lanes = 0;
        // Each segment's stiffness is found afresh by the next evaluation,
        // which takes every segment: every node is awake.
        self.segment_stiffness = vec![0.0; self.segments.len()];
        self.links_stale = true;
    }

    /// Whether resting nodes are skipped.
    pub fn rest_skipping(&self) -> bool {
        self.rest.enabled
    }

    /// The nodes the next step updates, as a range of indices: every node
    /// outside it is exactly at rest (zero velocity, force and heat, the
    /// initial temperature, its links unloaded) and stays so until a
    /// neighbour or a body disturbs it. Grows as the disturbance spreads;
    /// all nodes with skipping off.
    pub fn awake_nodes(&self) -> std::ops::Range<usize> {
        self.rest.awake()
    }

    /// Sorts the nodes into awake and at rest from the current state (the
    /// link results must be those of the current positions).
    pub(crate) fn classify_rest(&mut self) {
        if self.links_stale {
            self.rest.wake_all();
            return;
        }
        let nodes = &self.network.nodes;
        let mut loaded = vec![false; nodes.len()];
        for (l, &[a, b]) in self.network.links.ends.iter().enumerate() {
            if self.link_force.get(l) != DVec3::ZERO || self.link_heat[l] != 0.0 {
                loaded[a as usize] = true;
                loaded[b as usize] = true;
            }
        }
        let theta0 = self.material.initial_temperature;
        let pulled = self.gravity != DVec3::ZERO;
        let (force, heat) = (&self.force, &self.heat);
        self.rest.classify(|i| {
            pulled
                || loaded[i]
                || nodes.velocity.get(i) != DVec3::ZERO
                || force.get(i) != DVec3::ZERO
                || heat[i] != 0.0
                || nodes.temperature[i] != theta0
        });
    }

    /// Sets a uniform gravity on the free nodes, m/s² (default: none). Its
    /// work is booked as external work.
    #[must_use]
    pub fn with_gravity(mut self, gravity: DVec3) -> Self {
        self.gravity = gravity;
        self
    }

    /// Steps the sheet on `threads` threads (default: 1). The answer is the
    /// same bit for bit for any count: every pass is cut so that each
    /// thread writes its own entries, and sums are taken over fixed blocks
    /// added in order. Errors if the threads cannot be started.
    pub fn with_threads(mut self, threads: usize) -> Result<Self> {
        self.set_threads(threads)?;
        Ok(self)
    }

    /// Sets the number of threads (see [`Sheet::with_threads`]).
    pub fn set_threads(&mut self, threads: usize) -> Result<()> {
        if threads == 0 {
            return Err(crate::error::MailleError::InvalidParameter {
                name: "threads".into(),
                value: "0".into(),
                allowed: "1 or more",
            });
        }
        if threads != self.parallel.threads() {
            self.parallel = Parallel::new(threads)?;
            self.contact.set_pool(self.parallel.shared_pool());
        }
        Ok(())
    }

    /// The number of threads the sheet steps on.
    pub fn threads(&self) -> usize {
        self.parallel.threads()
    }

    /// Bytes the sheet's arrays hold, per node and per link: the node state,
    /// the per-node accumulators, the link state, constants and per-link
    /// results (the scratch of the contact and flow rule, which scales with the
    /// nodes in contact and the links yielding, is left out).
    pub fn bytes_per_node_and_link(&self) -> (usize, usize) {
        fn size<T>(v: &[T]) -> usize {
            std::mem::size_of_val(v)
        }
        fn size3(v: &Vec3s) -> usize {
            v.components().iter().map(|c| size(c)).sum()
        }
        let nodes = &self.network.nodes;
        let node_bytes = size3(&nodes.position)
            + size(&nodes.reference_position)
            + size3(&nodes.velocity)
            + size(&nodes.mass)
            + size(&nodes.inv_mass)
            + size(&nodes.temperature)
            + size(&nodes.fixed)
            + size3(&self.force)
            + size(&self.heat)
            + size(&self.damping_force);
        let links = &self.network.links;
        let c = &self.link_constants;
        let link_bytes = size(&links.ends)
            + size(&links.rest_length)
            + size(&links.area)
            + size(&links.plastic_strain)
            + size(&links.strain)
            + size(&links.intact)
            + size(&c.inv_rest_length_sq)
            + size(&c.area_over_length)
            + size(&c.volume)
            + size3(&self.link_force)
            + size(&self.link_heat);
        (
            node_bytes / nodes.len().max(1),
            link_bytes / links.len().max(1),
        )
    }

    /// The gravity on the free nodes, m/s².
    pub fn gravity(&self) -> DVec3 {
        self.gravity
    }

    /// Sets the gravity on the free nodes, m/s².
    pub fn set_gravity(&mut self, gravity: DVec3) {
        self.gravity = gravity;
    }

    /// The fixed and prescribed nodes (inverse mass zero), sorted.
    pub fn supports(&mut self) -> &[u32] {
        if self.supports_stale {
            self.refresh_supports();
        }
        &self.supports
    }

    /// The impulse each support (in the order of [`Self::supports`]) gave
    /// the sheet over the last step, N·s: minus the pull of its links. A
    /// body holding attached nodes feels the opposite.
    pub fn support_step_impulses(&self) -> &[DVec3] {
        &self.support_step_impulse
    }

    /// Sets the contact iteration's parameters.
    #[must_use]
    pub fn with_contact_parameters(mut self, parameters: ContactParameters) -> Self {
        self.contact_parameters = parameters;
        self
    }

    /// The network (nodes and links).
    pub fn network(&self) -> &Network {
        &self.network
    }

    /// The network, mutable: change velocities, temperatures or supports
    /// between steps (the topology and reference geometry are fixed).
    /// Every node is awake afterwards (see [`Self::awake_nodes`]), until
    /// [`Self::set_rest_skipping`] sorts them again after a step.
    pub fn network_mut(&mut self) -> &mut Network {
        self.supports_stale = true;
        // Whatever the caller changes is awake.
        self.rest.wake_all();
        self.links_stale = true;
        &mut self.network
    }

    /// Sets the velocity of node `i` (m/s) between steps and wakes it: a
    /// prescribed node following a body. Panics if `i` is not a node.
    pub(crate) fn set_node_velocity(&mut self, i: usize, v: DVec3) {
        self.network.nodes.velocity.set(i, v);
        self.rest.wake(i, i);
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
        &self.totals
    }

    /// Every rupture so far, in order.
    pub fn ruptures(&self) -> &[RuptureEvent] {
        &self.ruptures
    }

    /// Net force on each node from its links at the last link update, N.
    pub fn link_forces(&self) -> &Vec3s {
        &self.force
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.totals.time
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
        let k = self.totals.max_tangent_stiffness * self.totals.max_inv_mass;
        if k > 0.0 {
            1.0 / k.sqrt()
        } else {
            f64::INFINITY
        }
    }

    /// Total momentum of the nodes `Σ m·v`, kg·m/s.
    pub fn momentum(&self) -> DVec3 {
        let n = &self.network.nodes;
        n.velocity.iter().zip(&n.mass).map(|(v, m)| *m * v).sum()
    }

    /// Mean temperature of the nodes, K.
    pub fn mean_temperature(&self) -> f64 {
        let t = &self.network.nodes.temperature;
        t.iter().sum::<f64>() / t.len() as f64
    }

    /// Mean temperature of the given nodes, K.
    pub fn mean_temperature_of(&self, indices: &[u32]) -> f64 {
        let t = &self.network.nodes.temperature;
        indices.iter().map(|&i| t[i as usize]).sum::<f64>() / indices.len().max(1) as f64
    }

    /// The sheet's columns of the energy ledger, with the bodies' kinetic
    /// energy `kinetic_bodies` (J) and the run's `initial` energy (J).
    pub fn ledger(&self, kinetic_bodies: f64, initial: f64) -> EnergyLedger {
        let t = &self.totals;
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

#[cfg(test)]
mod tests {
    use super::lane_links;

    #[test]
    fn only_long_stretches_of_ruptured_links_leave_the_pass() {
        let (t, f) = (true, false);
        let intact = [t, f, f, t, f, f, f, f, t, f, f, f];
        assert_eq!(lane_links(&intact, 4), [t, t, t, t, f, f, f, f, t, t, t, t]);
        assert_eq!(lane_links(&intact, 1), intact);
    }
}
