//! The stages of a step, shared by every integrator.
//!
//! Each stage is one pass over flat arrays; the equation it discretises is
//! written above it.

use super::Sheet;
use crate::contact::{ContactBody, ContactReport};
use glam::DVec3;

impl Sheet {
    /// **Kick**: `v_i += h·f_i/m_i` for every free node, `f_i` the link force
    /// of the last link update. Fixed and prescribed nodes keep their
    /// velocity; their supports supply `R_i = −f_i`, whose impulse `h·R_i`
    /// and work `h·R_i·v_i` are booked.
    ///
    /// With `MEASURE`, the same pass measures the node totals after the kick:
    /// the kinetic energy, heat content `Σ m·c·(θ − θ0)`, the highest
    /// temperature and the largest free inverse mass. The kinetic energy is
    /// central differences' own, `Σ ½m·v^{n−½}·v^{n+½} = Σ ½m·(|v^n|² −
    /// h²|f^n/m|²)`: the quantity the scheme conserves exactly for linear
    /// links, so the ledger's drift shows the scheme's error rather than its
    /// O(Δt²) oscillation (see [`crate::ledger`]).
    pub(crate) fn kick<const MEASURE: bool>(&mut self, h: f64) {
        if self.supports_stale {
            self.refresh_supports();
        }
        let nodes = &mut self.network.nodes;
        let n = nodes.position.len();
        let (velocity, inv_mass, force) = (&mut nodes.velocity, &nodes.inv_mass[..n], &self.force);
        // The work of link damping over the kick, −h·F_d·v̄ (v̄ the mean of the
        // velocities before and after), is what it dissipates.
        if !self.damping_force.is_empty() {
            let mut work = 0.0;
            for (i, &inv_mass_i) in inv_mass.iter().enumerate() {
                let g = if inv_mass_i > 0.0 {
                    self.gravity
                } else {
                    DVec3::ZERO
                };
                let mean = velocity.get(i) + (0.5 * h) * (inv_mass_i * force.get(i) + g);
                work += h * self.damping_force[i].dot(mean);
            }
            self.totals.damping_dissipation -= work;
        }
        // A fixed node is an inverse mass of zero: the kick leaves it alone.
        {
            let [vx, vy, vz] = velocity.components_mut();
            let [fx, fy, fz] = force.components();
            for (v, f) in [(vx, fx), (vy, fy), (vz, fz)] {
                let (v, f) = (&mut v[..n], &f[..n]);
                for i in 0..n {
                    v[i] += (h * inv_mass[i]) * f[i];
                }
            }
        }
        let gravity = self.gravity;
        if gravity != DVec3::ZERO {
            for (i, &inv_mass_i) in inv_mass.iter().enumerate() {
                if inv_mass_i > 0.0 {
                    velocity.add(i, h * gravity);
                }
            }
        }
        let mut reaction = DVec3::ZERO;
        let mut power = 0.0;
        for (k, &i) in self.supports.iter().enumerate() {
            let i = i as usize;
            let f = force.get(i);
            reaction -= f;
            power -= f.dot(velocity.get(i));
            self.support_step_impulse[k] -= h * f;
        }
        let t = &mut self.totals;
        t.support_impulse += h * reaction;
        t.external_work += h * power;
        if MEASURE {
            let c = self.material.specific_heat;
            let theta0 = self.material.initial_temperature;
            let (mass, temperature) = (&nodes.mass[..n], &nodes.temperature[..n]);
            let (mut kinetic, mut heat) = (0.0, 0.0);
            let mut max_theta = f64::NEG_INFINITY;
            for i in 0..n {
                // the acceleration of the kick, gravity included
                let a = inv_mass[i] * force.get(i)
                    + if inv_mass[i] > 0.0 {
                        gravity
                    } else {
                        DVec3::ZERO
                    };
                kinetic +=
                    0.5 * mass[i] * (velocity.get(i).length_squared() - h * h * a.length_squared());
                heat += mass[i] * (temperature[i] - theta0);
                if temperature[i] > max_theta {
                    max_theta = temperature[i];
                }
            }
            t.kinetic_energy = kinetic;
            t.heat_content = if self.switches.thermal { c * heat } else { 0.0 };
            t.max_temperature = max_theta;
        }
    }

    /// Lists the fixed and prescribed nodes and the largest free inverse
    /// mass, after the supports changed.
    pub(crate) fn refresh_supports(&mut self) {
        let nodes = &self.network.nodes;
        self.supports = (0..nodes.len() as u32)
            .filter(|&i| nodes.inv_mass[i as usize] == 0.0)
            .collect();
        self.support_step_impulse = vec![DVec3::ZERO; self.supports.len()];
        self.totals.max_inv_mass = nodes.inv_mass.iter().copied().fold(0.0, f64::max);
        self.supports_stale = false;
    }

    /// **Contact**: the predictor–corrector projection of the nodes out of
    /// every body over the step `dt` (see [`crate::contact::ContactSolver`]).
    pub(crate) fn project_contacts(
        &mut self,
        bodies: &mut [ContactBody],
        dt: f64,
    ) -> ContactReport {
        if bodies.is_empty() {
            return ContactReport::default();
        }
        let kick = crate::contact::Kick {
            h: 0.5 * dt,
            force: &self.force,
            gravity: self.gravity,
        };
        let report = self.contact.solve(
            &mut self.network.nodes,
            kick,
            bodies,
            dt,
            &self.contact_parameters,
        );
        self.totals.contact_dissipation += report.dissipated;
        self.totals.external_work += report.external_work;
        self.totals.nodes_in_contact = report.nodes_in_contact;
        if report.cap_hits > 0 {
            self.totals.contact_cap_hits += 1;
        }
        report
    }

    /// **Drift**: `x_i += Δt·v_i` for every node (fixed nodes have `v = 0`,
    /// prescribed ones move at their given velocity).
    pub(crate) fn drift(&mut self, dt: f64) {
        let nodes = &mut self.network.nodes;
        let n = nodes.len();
        let [x, y, z] = nodes.position.components_mut();
        let [vx, vy, vz] = nodes.velocity.components();
        for (x, v) in [(x, vx), (y, vy), (z, vz)] {
            let (x, v) = (&mut x[..n], &v[..n]);
            for i in 0..n {
                x[i] += dt * v[i];
            }
        }
        // Gravity's work on the free nodes over the step, Σ m·g·Δx.
        let g = self.gravity;
        if g != DVec3::ZERO {
            let mut work = 0.0;
            for i in 0..nodes.len() {
                if nodes.inv_mass[i] > 0.0 {
                    work += nodes.mass[i] * g.dot(nodes.velocity.get(i));
                }
            }
            self.totals.external_work += dt * work;
        }
    }

    /// Starts a step: clears the per-support impulses of the last one.
    pub(crate) fn begin_step(&mut self) {
        if self.supports_stale {
            self.refresh_supports();
        }
        self.support_step_impulse.fill(DVec3::ZERO);
    }

    /// **Heat**: `θ_i += Q_i/(m_i·c)`, `Q_i` the heat the link update gave
    /// node `i` (plastic heating and conduction).
    pub(crate) fn update_temperatures(&mut self) {
        if !self.switches.thermal {
            return;
        }
        let c = self.material.specific_heat;
        let nodes = &mut self.network.nodes;
        for ((theta, &q), &m) in nodes
            .temperature
            .iter_mut()
            .zip(&self.heat)
            .zip(&nodes.mass)
        {
            *theta += q / (m * c);
        }
    }

    /// Advances the clock by `dt` and counts the step.
    pub(crate) fn advance_clock(&mut self, dt: f64) {
        self.totals.time += dt;
        self.totals.steps += 1;
    }

    /// The first non-finite quantity of the current state, if any, named
    /// with its value.
    pub(crate) fn non_finite_quantity(&self) -> Option<String> {
        let t = &self.totals;
        let checks = [
            ("node kinetic energy", t.kinetic_energy),
            ("stored elastic energy", t.elastic_energy),
            ("heat content", t.heat_content),
            ("maximum temperature", t.max_temperature),
            ("contact dissipation", t.contact_dissipation),
        ];
        checks
            .iter()
            .find(|(_, v)| !v.is_finite())
            .map(|(name, v)| format!("{name} is {v}"))
    }
}
