//! The sheet's energy booking: what each stage adds to the totals and to
//! the ledger's external terms (supports, damping, gravity, contact), in
//! one place beside `state.rs`'s `book`.

use super::Sheet;
use super::node_pass::{MeasureSums, blocks_of};
use super::state::ExternalTerms;
use glam::DVec3;

/// The totals of one link pass.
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
    /// Heat the step's plastic heat share created beyond the plastic work
    /// (`(2s − 1)·W_p`; zero at the default half to each end), J.
    pub heat_source: f64,
}

/// A committed link pass into the totals: the stored energy and the
/// largest stiffness it measured, the plastic work, released energy and
/// ruptures it added.
pub(super) fn book_link_pass(t: &mut super::SheetTotals, pass: &LinkPass) {
    t.elastic_energy = pass.elastic_energy;
    t.plastic_work += pass.plastic_work;
    t.external_work += pass.heat_source;
    t.released_at_rupture += pass.released;
    t.max_tangent_stiffness = pass.max_stiffness;
    t.broken_links += pass.ruptures;
}

impl Sheet {
    /// Books what another sheet's contact did to this one: `work` (J) on
    /// its nodes and the share `dissipation` (J) of the energy the contact
    /// took (`coupling/sheet_contact.rs`).
    #[cfg_attr(
        not(any(feature = "rapier-f64", feature = "rapier-f32")),
        allow(dead_code)
    )]
    pub(crate) fn book_sheet_contact(&mut self, work: f64, dissipation: f64) {
        self.state.book(ExternalTerms {
            contact_work: work,
            contact_dissipation: dissipation,
            ..ExternalTerms::default()
        });
    }

    /// Books the energy a large implicit step's contact removed (J, in the
    /// contact column) and the nodes it held.
    #[cfg_attr(not(feature = "large-step"), allow(dead_code))]
    pub(crate) fn book_contact_hold(&mut self, energy: f64, nodes: u32) {
        self.state.book(ExternalTerms {
            contact_dissipation: energy,
            ..ExternalTerms::default()
        });
        self.state.totals.nodes_in_contact = nodes;
    }

    /// Books a large implicit step's exchange with the world: gravity's
    /// work on the free nodes' move (J), and each support's impulse
    /// `−Δt·f(xⁿ⁺¹)` and work `−Δt·f·v` at its prescribed velocity `v0`
    /// (added to what contact already gave its step impulse).
    #[cfg_attr(not(feature = "large-step"), allow(dead_code))]
    pub(crate) fn book_large_step(&mut self, gravity_work: f64, dt: f64, v0: &[DVec3]) {
        let s = &mut self.state;
        let mut support_impulse = DVec3::ZERO;
        let mut support_work = 0.0;
        for (k, &i) in s.supports.nodes.iter().enumerate() {
            let f = s.force.get(i as usize);
            support_impulse -= dt * f;
            support_work -= dt * f.dot(v0[i as usize]);
            if s.supports.track_impulses {
                s.supports.step_impulse[k] -= dt * f;
            }
        }
        s.book(ExternalTerms {
            support_impulse,
            support_work,
            gravity_work,
            ..ExternalTerms::default()
        });
    }

    /// Books energy a large implicit step dissipated numerically, J (in the
    /// ledger's damping column).
    #[cfg_attr(not(feature = "large-step"), allow(dead_code))]
    pub(crate) fn book_numerical_dissipation(&mut self, energy: f64) {
        self.state.book(ExternalTerms {
            damping_dissipation: energy,
            ..ExternalTerms::default()
        });
    }

    /// Books the node totals of the last heat–kick (of `h`, s) from the
    /// blocks of the reach, and makes its temperatures the current ones.
    pub(super) fn book_measure(&mut self, h: f64) {
        self.book_measure_with(h, self.switches.thermal);
    }

    pub(super) fn book_measure_with(&mut self, h: f64, heat: bool) {
        let reach = self.execution.rest.reach();
        let awake = self.execution.rest.awake();
        let (c, theta0) = (
            self.material.specific_heat,
            self.material.initial_temperature,
        );
        let mut total = MeasureSums::empty();
        for s in &self.execution.measure_sums[blocks_of(&reach)] {
            total.kinetic += s.kinetic;
            total.heat += s.heat;
            total.excess += s.excess;
            total.max_temperature = total.max_temperature.max(s.max_temperature);
            total.kick.reaction += s.kick.reaction;
            total.kick.support_power += s.kick.support_power;
        }
        if heat {
            self.state.swap_temperatures();
        }
        let n = self.state.network.nodes.len();
        self.state.book(ExternalTerms {
            support_impulse: h * total.kick.reaction,
            support_work: h * total.kick.support_power,
            ..ExternalTerms::default()
        });
        let t = &mut self.state.totals;
        t.kinetic_energy = total.kinetic;
        t.heat_content = if self.switches.thermal {
            c * total.heat
        } else {
            0.0
        };
        t.max_temperature = if awake.len() < n {
            total.max_temperature.max(theta0)
        } else {
            total.max_temperature
        };
        self.state.hottest = t.max_temperature;
        t.mean_temperature = theta0 + total.excess / n.max(1) as f64;
    }

    /// The work link damping does over a kick of `h` (s), `−h·F_d·v̄` (v̄ the
    /// mean of the velocities before and after), booked as dissipated.
    pub(super) fn book_damping_kick(&mut self, h: f64) {
        let s = &mut self.state;
        if s.damping_force.is_empty() {
            return;
        }
        let nodes = &s.network.nodes;
        let mut work = 0.0;
        for (i, &inv_mass) in nodes.inv_mass.iter().enumerate() {
            let g = if inv_mass > 0.0 {
                s.gravity
            } else {
                DVec3::ZERO
            };
            let mean = nodes.velocity.get(i) + (0.5 * h) * (inv_mass * s.force.get(i) + g);
            work += h * s.damping_force[i].dot(mean);
        }
        s.book(ExternalTerms {
            damping_dissipation: -work,
            ..ExternalTerms::default()
        });
    }
}
