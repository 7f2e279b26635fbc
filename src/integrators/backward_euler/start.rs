//! The sheet at the step's start as Newton reads it, and the step's
//! inertial terms: the target `x̂ = xⁿ + Δt·vⁿ + Δt²·g` and the objective
//! `Φ(x) = Σ_i ½·m_i·|x_i − x̂_i|² + Δt²·Σ ψ`.

use crate::sheet::Sheet;
use glam::DVec3;

/// The nodes at the step's start.
pub(super) struct Start {
    /// Positions `xⁿ`, m.
    pub(super) x0: Vec<DVec3>,
    /// Velocities `vⁿ`, m/s.
    pub(super) v0: Vec<DVec3>,
    /// Lumped masses, kg.
    pub(super) mass: Vec<f64>,
    /// Whether each node is free (not a support).
    pub(super) free: Vec<bool>,
    /// Gravity, m/s².
    pub(super) g: DVec3,
}

impl Start {
    /// `sheet`'s nodes now.
    pub(super) fn of(sheet: &Sheet) -> Self {
        let nodes = sheet.network().nodes();
        Self {
            x0: nodes.positions().iter().collect(),
            v0: nodes.velocities().iter().collect(),
            mass: nodes.masses().to_vec(),
            free: nodes.inv_masses().iter().map(|&w| w > 0.0).collect(),
            g: sheet.gravity(),
        }
    }

    /// `x̂` for the free nodes; the constrained ones move at their velocity.
    pub(super) fn target(&self, dt: f64) -> Vec<DVec3> {
        let dt2 = dt * dt;
        (0..self.x0.len())
            .map(|i| {
                if self.free[i] {
                    self.x0[i] + dt * self.v0[i] + dt2 * self.g
                } else {
                    self.x0[i] + dt * self.v0[i]
                }
            })
            .collect()
    }

    /// Where Newton starts: the inertial move without gravity's (a sheet
    /// at rest under gravity is then already at its solution).
    pub(super) fn inertial_move(&self, dt: f64) -> Vec<DVec3> {
        (0..self.x0.len())
            .map(|i| self.x0[i] + dt * self.v0[i])
            .collect()
    }

    /// `Φ(x)` given the links' (and penalty's) energy `links` at `x`, J·s².
    pub(super) fn objective(&self, target: &[DVec3], x: &[DVec3], dt2: f64, links: f64) -> f64 {
        let inertia: f64 = (0..target.len())
            .filter(|&i| self.free[i])
            .map(|i| 0.5 * self.mass[i] * (x[i] - target[i]).length_squared())
            .sum();
        inertia + dt2 * links
    }
}
