//! The sheet's state: the network, the links' derived constants, the
//! per-step accumulators, the supports, and the running totals.

use crate::network::{Links, Network, Vec3s};
use glam::DVec3;

/// A link rupture: which link, and when.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RuptureEvent {
    /// Index of the link.
    pub link: u32,
    /// Simulated time of the rupture, s: where, within the step that broke
    /// it, the link's plastic strain crossed `Ep*` (linearly interpolated;
    /// the link carries no force from the end of that step on).
    pub time: f64,
}

/// Running totals of a sheet, updated by every step.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SheetTotals {
    /// Simulated time, s.
    pub time: f64,
    /// The smallest gap `d − 2r` between the contact surfaces of two
    /// nodes of the sheet that its self contact keeps apart, m, over every
    /// step so far (see [`crate::sheet::Sheet::min_contact_gap`]); `None`
    /// before any pair came within the broad phase's reach.
    pub min_contact_gap: Option<f64>,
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
    /// Work done by prescribed nodes, immovable bodies and gravity, J; not
    /// the work of nodes attached to a dynamic body (an exchange with that
    /// body's kinetic energy, inside a ledger of sheet and bodies).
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
    /// Mean node temperature now, K.
    pub mean_temperature: f64,
    /// Ruptured links so far.
    pub broken_links: usize,
    /// Steps whose contact iteration hit its cap.
    pub contact_cap_hits: u64,
    /// Nodes projected by contact in the last step.
    pub nodes_in_contact: u32,
}

impl SheetTotals {
    /// Lowers the smallest contact gap seen to `gap` (m) if it is smaller.
    pub(crate) fn lower_contact_gap(&mut self, gap: f64) {
        self.min_contact_gap = Some(self.min_contact_gap.map_or(gap, |g| g.min(gap)));
    }
}

/// Per-link constants derived from the reference geometry, and the state
/// that changes at rupture, one array each (the volume is
/// `V0 = (A0/L0)·L0²`).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct LinkConstants {
    /// `1/L0²`, 1/m².
    pub inv_rest_length_sq: Vec<f64>,
    /// `L0²`, m².
    pub rest_length_sq: Vec<f64>,
    /// `A0/L0`, m (zero once ruptured).
    pub area_over_length: Vec<f64>,
}

impl LinkConstants {
    /// The constants of `links`; ruptured links get zero area.
    pub fn new(links: &Links) -> Self {
        let mut c = Self::default();
        for l in 0..links.len() {
            let (area, length) = (links.area[l], links.rest_length[l]);
            let alive = if links.intact[l] { 1.0 } else { 0.0 };
            c.inv_rest_length_sq.push(1.0 / (length * length));
            c.rest_length_sq.push(length * length);
            c.area_over_length.push(alive * area / length);
        }
        c
    }
}

/// The node masses of each block of [`super::node_pass::NODE_BLOCK`] nodes
/// when they are all equal: one buffer read from L1 instead of the mass
/// array.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct MassClasses {
    /// Per block, the index of its buffer, if its masses are equal.
    pub block: Vec<Option<u32>>,
    /// The buffers, `NODE_BLOCK` masses each.
    pub buffers: Vec<Box<[f64]>>,
}

impl MassClasses {
    /// The classes of `mass`.
    pub fn new(mass: &[f64]) -> Self {
        use super::node_pass::NODE_BLOCK;
        let mut c = Self::default();
        for b in mass.chunks(NODE_BLOCK) {
            let m = b[0];
            if b.iter().any(|x| x.to_bits() != m.to_bits()) {
                c.block.push(None);
                continue;
            }
            let at = c
                .buffers
                .iter()
                .position(|x| x[0].to_bits() == m.to_bits())
                .unwrap_or_else(|| {
                    c.buffers.push(vec![m; NODE_BLOCK].into());
                    c.buffers.len() - 1
                });
            c.block.push(Some(at as u32));
        }
        c
    }

    /// The masses of the nodes `r` of block `b` (within it), kg.
    pub fn masses<'a>(&'a self, mass: &'a [f64], b: usize, r: std::ops::Range<usize>) -> &'a [f64] {
        use super::node_pass::NODE_BLOCK;
        match self.block[b] {
            Some(k) => &self.buffers[k as usize][r.start - b * NODE_BLOCK..r.end - b * NODE_BLOCK],
            None => &mass[r],
        }
    }
}

/// The fixed and prescribed nodes (inverse mass zero).
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub(crate) struct Supports {
    /// Their indices, sorted; stale once the network was lent out.
    pub nodes: Vec<u32>,
    pub stale: bool,
    /// Keep each support's impulse of the last step (for attachments).
    pub track_impulses: bool,
    /// The impulse each support gave the sheet over the last step, N·s.
    pub step_impulse: Vec<DVec3>,
    /// The part of `step_impulse` that held a node against a body in
    /// contact, N·s (what a dynamic holder recoils from).
    #[serde(default)]
    pub contact_impulse: Vec<DVec3>,
}

/// Energy and impulse a step exchanged with the world outside the links:
/// what the integrators book, in one place ([`SheetState::book`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct ExternalTerms {
    /// Impulse the supports gave the sheet, N·s.
    pub support_impulse: DVec3,
    /// Work the supports (prescribed nodes) did, J.
    pub support_work: f64,
    /// Work gravity did on the free nodes, J.
    pub gravity_work: f64,
    /// Work immovable bodies did through contact, J.
    pub contact_work: f64,
    /// Kinetic energy the contact removed, J.
    pub contact_dissipation: f64,
    /// Energy link damping dissipated, J.
    pub damping_dissipation: f64,
}

/// What the sheet is: the network and everything a step updates in it.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub(crate) struct SheetState {
    pub network: Network,
    pub constants: LinkConstants,
    pub mass_classes: MassClasses,
    /// Net force on each node from its links at the last link pass, N.
    pub force: Vec3s,
    /// Heat each node received in the last link pass, J.
    pub heat: Vec<f64>,
    /// The temperatures a heat–kick writes, K: `θ^{n+1}` beside the
    /// network's `θ^n`, which the link pass reads, swapped after the step
    /// (so that no thread writes a temperature another may still read).
    /// Holds the network's temperatures wherever the step leaves them.
    pub temperature_next: Vec<f64>,
    /// `temperature_next` is a copy of the network's temperatures outside
    /// the nodes a step writes (false once the network was lent out).
    pub temperature_next_synced: bool,
    /// The link-damping part of `force` (empty with damping off), N.
    pub damping_force: Vec<DVec3>,
    /// Uniform gravity on the free nodes, m/s².
    pub gravity: DVec3,
    pub supports: Supports,
    pub totals: SheetTotals,
    /// The highest node temperature as of the last measure, K: `∞` once
    /// the network was lent out (so that no link pass relies on it).
    pub hottest: f64,
    pub ruptures: Vec<RuptureEvent>,
    /// A trial pass's new plastic strains and ruptures (1 or 0), for the
    /// implicit integrator (empty until it asks).
    pub trial_plastic_strain: Vec<f64>,
    pub trial_ruptured: Vec<f64>,
    /// The contact-heat reading's balance per node, J: the contact energy
    /// a node's captures dissipated not yet given to it as heat, negative
    /// while a ride on a body has given back more than it took (empty
    /// unless the reading is on).
    #[serde(default)]
    pub contact_heat_owed: Vec<f64>,
}

impl SheetState {
    /// The state of `network` as built: forces, heat and totals zero.
    pub fn new(network: Network) -> Self {
        let n = network.nodes.len();
        let constants = LinkConstants::new(&network.links);
        let mut state = Self {
            constants,
            mass_classes: MassClasses::new(&network.nodes.mass),
            force: Vec3s::zeros(n),
            heat: vec![0.0; n],
            temperature_next: network.nodes.temperature.clone(),
            temperature_next_synced: true,
            damping_force: Vec::new(),
            gravity: DVec3::ZERO,
            supports: Supports {
                stale: true,
                ..Supports::default()
            },
            totals: SheetTotals::default(),
            hottest: f64::INFINITY,
            ruptures: Vec::new(),
            trial_plastic_strain: Vec::new(),
            trial_ruptured: Vec::new(),
            contact_heat_owed: Vec::new(),
            network,
        };
        state.totals.broken_links = state.network.links.broken_count();
        state
    }

    /// Lists the fixed and prescribed nodes and the largest free inverse
    /// mass, if the supports may have changed.
    pub fn refresh_supports(&mut self) {
        if !self.supports.stale {
            return;
        }
        let nodes = &self.network.nodes;
        self.supports.nodes = (0..nodes.len() as u32)
            .filter(|&i| nodes.inv_mass[i as usize] == 0.0)
            .collect();
        self.supports.step_impulse = if self.supports.track_impulses {
            vec![DVec3::ZERO; self.supports.nodes.len()]
        } else {
            Vec::new()
        };
        self.supports.contact_impulse = self.supports.step_impulse.clone();
        self.totals.max_inv_mass = nodes.inv_mass.iter().copied().fold(0.0, f64::max);
        self.supports.stale = false;
    }

    /// Makes `temperature_next` a copy of the temperatures, if it may not
    /// be.
    pub fn sync_temperatures(&mut self) {
        if !self.temperature_next_synced {
            self.temperature_next
                .copy_from_slice(&self.network.nodes.temperature);
            self.temperature_next_synced = true;
        }
    }

    /// The heat–kick's temperatures become the current ones.
    pub fn swap_temperatures(&mut self) {
        std::mem::swap(
            &mut self.network.nodes.temperature,
            &mut self.temperature_next,
        );
    }

    /// Books what a step exchanged with the world outside the links.
    pub fn book(&mut self, e: ExternalTerms) {
        let t = &mut self.totals;
        t.support_impulse += e.support_impulse;
        t.external_work += e.support_work + e.gravity_work + e.contact_work;
        t.contact_dissipation += e.contact_dissipation;
        t.damping_dissipation += e.damping_dissipation;
    }

    /// Adds `−h·f` of every support to its step impulse (when tracked).
    pub fn track_support_kick(&mut self, h: f64) {
        if !self.supports.track_impulses {
            return;
        }
        for (k, &i) in self.supports.nodes.iter().enumerate() {
            self.supports.step_impulse[k] -= h * self.force.get(i as usize);
        }
    }
}
