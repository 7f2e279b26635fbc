//! The stages of a step, shared by every integrator.
//!
//! Each stage is one pass over flat arrays; the equation it discretises is
//! written above it.

use super::{RuptureEvent, Sheet};
use crate::contact::{ContactBody, ContactReport};
use crate::material::flow_rule::{mseis_zohdi2011_update, yield_stress};
use crate::material::heat::{conducted_heat, plastic_heat};
use crate::material::link_law::{green_lagrange_strain, stored_energy_density, tangent_stiffness};
use glam::DVec3;

impl Sheet {
    /// **Kick**: `v_i += h·f_i/m_i` for every free node, `f_i` the link force
    /// of the last link update. Fixed and prescribed nodes keep their
    /// velocity; their supports supply `R_i = −f_i`, whose impulse `h·R_i`
    /// and work `h·R_i·v_i` are booked.
    pub(crate) fn kick(&mut self, h: f64) {
        let nodes = &mut self.network.nodes;
        let mut reaction = DVec3::ZERO;
        let mut power = 0.0;
        for ((v, &inv_m), &f) in nodes
            .velocity
            .iter_mut()
            .zip(&nodes.inv_mass)
            .zip(&self.force)
        {
            if inv_m > 0.0 {
                *v += (h * inv_m) * f;
            } else {
                reaction -= f;
                power -= f.dot(*v);
            }
        }
        self.totals.support_impulse += h * reaction;
        self.totals.external_work += h * power;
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
        let report = self.contact.solve(
            &mut self.network.nodes,
            &self.force,
            0.5 * dt,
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
        for (x, v) in nodes.position.iter_mut().zip(&nodes.velocity) {
            *x += dt * *v;
        }
    }

    /// **Links**: at the current positions, for every intact link —
    ///
    /// ```text
    /// λ² = |x_b − x_a|²/L0²,  E = (λ² − 1)/2
    /// Ep ← flow rule over Δt at the mid-step stretch (x − ½Δt·v)      (plasticity)
    /// Q  = V0·[W(E_mid, Ep_old) − W(E_mid, Ep_new)], ½Q to each end    (thermal)
    /// Ep > Ep*  ⇒  ruptured; its W(E_mid)·V0 is booked as released     (rupture)
    /// S  = 𝔼·max(E − Ep, 0),  f_a = +(A0·S/L0)·(x_b − x_a) = −f_b
    /// q  = k·A0·(θ_b − θ_a)/ℓ·Δt from b to a                          (conduction)
    /// ```
    ///
    /// With `dt = 0` it only evaluates forces, stored energy and stiffness.
    pub(crate) fn update_links(&mut self, dt: f64) {
        let material = &self.material;
        let switches = self.switches;
        let youngs = material.youngs_modulus;
        let rupture_strain = material.rupture_plastic_strain;
        let theta0 = material.initial_temperature;
        let thermal = switches.thermal;
        let conduction = thermal && switches.conduction && material.conductivity > 0.0;
        let half_dt = 0.5 * dt;

        let nodes = &self.network.nodes;
        let links = &mut self.network.links;
        let (x, v, theta) = (&nodes.position, &nodes.velocity, &nodes.temperature);
        let force = &mut self.force;
        let heat = &mut self.heat;
        force.fill(DVec3::ZERO);
        if thermal {
            heat.fill(0.0);
        }

        let mut elastic_energy = 0.0;
        let mut plastic_work = 0.0;
        let mut released = 0.0;
        let mut max_stiffness: f64 = 0.0;
        let time = self.totals.time + dt;

        for l in 0..links.node_a.len() {
            if !links.intact[l] {
                continue;
            }
            let a = links.node_a[l] as usize;
            let b = links.node_b[l] as usize;
            let d = x[b] - x[a];
            let stretch_sq = d.length_squared() * self.inv_rest_length_sq[l];
            let strain = green_lagrange_strain(stretch_sq);
            let mut plastic_strain = links.plastic_strain[l];

            if switches.plasticity && strain > plastic_strain && dt > 0.0 {
                let d_mid = d - half_dt * (v[b] - v[a]);
                let stretch_mid_sq = d_mid.length_squared() * self.inv_rest_length_sq[l];
                let sy = yield_stress(
                    material.yield_stress,
                    material.thermal_softening,
                    0.5 * (theta[a] + theta[b]),
                    theta0,
                );
                let updated = mseis_zohdi2011_update(
                    youngs,
                    material.flow_rate,
                    sy,
                    stretch_mid_sq,
                    plastic_strain,
                    dt,
                );
                if updated != plastic_strain {
                    let strain_mid = green_lagrange_strain(stretch_mid_sq);
                    let q =
                        plastic_heat(youngs, self.volume[l], strain_mid, plastic_strain, updated);
                    plastic_work += q;
                    if thermal {
                        heat[a] += 0.5 * q;
                        heat[b] += 0.5 * q;
                    }
                    plastic_strain = updated;
                    links.plastic_strain[l] = updated;
                    if switches.rupture && updated > rupture_strain {
                        links.intact[l] = false;
                        // The energy it held when it broke: at the mid-step
                        // geometry, where the flow rule found Ep > Ep*. (Kick 1
                        // already moved the first half step's work.)
                        released +=
                            self.volume[l] * stored_energy_density(youngs, strain_mid, updated);
                        self.ruptures.push(RuptureEvent {
                            link: l as u32,
                            time,
                        });
                        self.totals.broken_links += 1;
                        continue;
                    }
                }
            }

            let elastic_strain = strain - plastic_strain;
            let pk2 = if elastic_strain > 0.0 {
                let s = youngs * elastic_strain;
                elastic_energy += self.volume[l] * 0.5 * s * elastic_strain;
                let f = (self.area_over_length[l] * s) * d;
                force[a] += f;
                force[b] -= f;
                s
            } else {
                0.0
            };
            max_stiffness = max_stiffness.max(tangent_stiffness(
                self.area_over_length[l],
                youngs,
                stretch_sq.max(1.0),
                pk2,
            ));

            if conduction {
                let q = conducted_heat(
                    material.conductivity,
                    links.area[l],
                    stretch_sq.sqrt() * links.rest_length[l],
                    theta[a],
                    theta[b],
                    dt,
                );
                heat[a] += q;
                heat[b] -= q;
            }
        }

        let t = &mut self.totals;
        t.elastic_energy = elastic_energy;
        t.plastic_work += plastic_work;
        t.released_at_rupture += released;
        t.max_tangent_stiffness = max_stiffness;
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

    /// Measures the node totals at the current instant: the kinetic energy,
    /// heat content `Σ m·c·(θ − θ0)`, the highest temperature and the largest
    /// free inverse mass.
    ///
    /// The kinetic energy is central differences' own, `Σ ½m·v^{n−½}·v^{n+½}
    /// = Σ ½m·(|v^n|² − h²|f^n/m|²)` with `h` the half step of the last kick:
    /// the quantity the scheme conserves exactly for linear links, so the
    /// ledger's drift shows the scheme's real error rather than its O(Δt²)
    /// oscillation (see [`crate::ledger`]).
    pub(crate) fn measure_nodes(&mut self, h: f64) {
        let nodes = &self.network.nodes;
        let c = self.material.specific_heat;
        let theta0 = self.material.initial_temperature;
        let mut kinetic = 0.0;
        let mut heat = 0.0;
        let mut max_theta = f64::NEG_INFINITY;
        let mut max_inv_mass: f64 = 0.0;
        for i in 0..nodes.len() {
            let m = nodes.mass[i];
            let inv_m = nodes.inv_mass[i];
            kinetic += 0.5
                * (m * nodes.velocity[i].length_squared()
                    - h * h * inv_m * self.force[i].length_squared());
            heat += m * c * (nodes.temperature[i] - theta0);
            max_theta = max_theta.max(nodes.temperature[i]);
            max_inv_mass = max_inv_mass.max(nodes.inv_mass[i]);
        }
        let t = &mut self.totals;
        t.kinetic_energy = kinetic;
        t.heat_content = if self.switches.thermal { heat } else { 0.0 };
        t.max_temperature = max_theta;
        t.max_inv_mass = max_inv_mass;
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
