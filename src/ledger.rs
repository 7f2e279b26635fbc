//! The energy ledger (MODEL.md §7).
//!
//! ```text
//! kinetic (nodes) + kinetic (bodies) + stored elastic + heat
//!   + released at rupture + dissipated by contact + dissipated by damping
//!   = initial energy + work of external loads
//! ```
//!
//! Heat is `Σ m·c·(θ − θ0)` when the thermal field is on; when it is off
//! (isothermal) it is the plastic work, given to a bath at θ0. With every
//! term booked, the drift of the balance measures the integrator.
//!
//! ## The discrete terms
//!
//! Central differences (kick–drift–kick, half step `h = Δt/2`) conserve, for
//! linear links, not `½m|v^n|²` but `½m·v^{n−½}·v^{n+½} = ½m(|v^n|² −
//! h²|f^n/m|²)`; the ledger books that kinetic energy, so that its drift is
//! the scheme's error and not its harmless O(Δt²) oscillation. Summing the
//! kicks, the projection and the trapezoidal change of stored energy over a
//! step gives, for a node that takes a contact impulse `J`,
//!
//! ```text
//! ΔKE + ΔW = J·(v^n + J/2m)        (v^n: its velocity before the first kick)
//! ```
//!
//! and `J_b·(V + J_b/2M)` for the body. The contact dissipation booked is
//! minus their sum: `½μ|Δv_n|²` for a node captured from rest, exactly zero
//! for a node riding on the body (the link forces pull it off by `Δt·f/m`
//! each step and the projection puts it back: a constraint, not a loss).
//! The plastic heat is the drop of stored energy at the mid-step geometry
//! where the flow rule is evaluated, which keeps the trapezoidal balance
//! second order.

use serde::{Deserialize, Serialize};

/// Every term of the energy balance at one instant, J.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EnergyLedger {
    /// Kinetic energy of the nodes, J.
    pub kinetic_nodes: f64,
    /// Kinetic energy of the rigid bodies, J.
    pub kinetic_bodies: f64,
    /// Elastic energy stored in the intact links, J.
    pub elastic: f64,
    /// Heat: `Σ m·c·(θ − θ0)` (or the plastic work when isothermal), J.
    pub heat: f64,
    /// Elastic energy the links held when they ruptured, J.
    pub released_at_rupture: f64,
    /// Kinetic energy removed by the contact projections, J.
    pub contact_dissipation: f64,
    /// Energy dissipated by link damping (zero unless damping is on), J.
    pub damping: f64,
    /// Work done on the system by prescribed nodes and immovable bodies, J.
    pub external_work: f64,
    /// Total energy at the start of the run, J.
    pub initial: f64,
}

impl EnergyLedger {
    /// Sum of the energy columns (everything but the external work and the
    /// initial energy), J.
    pub fn total(&self) -> f64 {
        self.kinetic_nodes
            + self.kinetic_bodies
            + self.elastic
            + self.heat
            + self.released_at_rupture
            + self.contact_dissipation
            + self.damping
    }

    /// `total − (initial + external work)`, J.
    pub fn imbalance(&self) -> f64 {
        self.total() - (self.initial + self.external_work)
    }

    /// The imbalance relative to the energy that entered the system
    /// (`initial + |external work|`), dimensionless; zero for a system that
    /// never had any energy.
    ///
    /// NaN when any term is not finite: a state that cannot be balanced is
    /// never reported as balanced.
    pub fn balance_error(&self) -> f64 {
        if self.non_finite_term().is_some() {
            return f64::NAN;
        }
        let scale = self.initial + self.external_work.abs();
        if scale > 0.0 {
            self.imbalance() / scale
        } else {
            0.0
        }
    }

    /// The first term that is not a finite number, with its value, if any
    /// (`kinetic energy of the bodies = inf`).
    pub fn non_finite_term(&self) -> Option<String> {
        [
            ("kinetic energy of the nodes", self.kinetic_nodes),
            ("kinetic energy of the bodies", self.kinetic_bodies),
            ("elastic energy", self.elastic),
            ("heat", self.heat),
            ("energy released at rupture", self.released_at_rupture),
            ("contact dissipation", self.contact_dissipation),
            ("damping dissipation", self.damping),
            ("external work", self.external_work),
            ("initial energy", self.initial),
        ]
        .into_iter()
        .find(|(_, v)| !v.is_finite())
        .map(|(name, v)| format!("{name} = {v}"))
    }
}
