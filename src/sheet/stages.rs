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
    ///
    /// With `MEASURE`, the same pass measures the node totals after the kick:
    /// the kinetic energy, heat content `Σ m·c·(θ − θ0)`, the highest
    /// temperature and the largest free inverse mass. The kinetic energy is
    /// central differences' own, `Σ ½m·v^{n−½}·v^{n+½} = Σ ½m·(|v^n|² −
    /// h²|f^n/m|²)`: the quantity the scheme conserves exactly for linear
    /// links, so the ledger's drift shows the scheme's error rather than its
    /// O(Δt²) oscillation (see [`crate::ledger`]).
    pub(crate) fn kick<const MEASURE: bool>(&mut self, h: f64) {
        let c = self.material.specific_heat;
        let theta0 = self.material.initial_temperature;
        let nodes = &mut self.network.nodes;
        let n = nodes.position.len();
        let (velocity, inv_mass, mass) = (
            &mut nodes.velocity[..n],
            &nodes.inv_mass[..n],
            &nodes.mass[..n],
        );
        let (temperature, force) = (&nodes.temperature[..n], &self.force[..n]);
        let mut reaction = DVec3::ZERO;
        let mut power = 0.0;
        let (mut kinetic, mut heat) = (0.0, 0.0);
        let mut max_theta = f64::NEG_INFINITY;
        let mut max_inv_mass: f64 = 0.0;
        for i in 0..n {
            let (f, inv_m) = (force[i], inv_mass[i]);
            if inv_m > 0.0 {
                velocity[i] += (h * inv_m) * f;
            } else {
                reaction -= f;
                power -= f.dot(velocity[i]);
            }
            if MEASURE {
                kinetic += 0.5
                    * (mass[i] * velocity[i].length_squared() - h * h * inv_m * f.length_squared());
                heat += mass[i] * (temperature[i] - theta0);
                max_theta = max_theta.max(temperature[i]);
                max_inv_mass = max_inv_mass.max(inv_m);
            }
        }
        let t = &mut self.totals;
        t.support_impulse += h * reaction;
        t.external_work += h * power;
        if MEASURE {
            t.kinetic_energy = kinetic;
            t.heat_content = if self.switches.thermal { c * heat } else { 0.0 };
            t.max_temperature = max_theta;
            t.max_inv_mass = max_inv_mass;
        }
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
    /// λ² = |x_b − x_a|²/L0²,  E = (λ² − 1)/2,  E_mid = (E_prev + E)/2
    /// Ep ← flow rule over Δt at E_mid (θ of the step's start)           (plasticity)
    /// Q  = V0·[W(E_mid, Ep_old) − W(E_mid, Ep_new)], ½Q to each end    (thermal)
    /// Ep > Ep*  ⇒  ruptured; its W(E_mid)·V0 is booked as released     (rupture)
    /// S  = 𝔼·max(E − Ep, 0),  f_a = +(A0·S/L0)·(x_b − x_a) = −f_b
    /// q  = k·A0·(θ_b − θ_a)/ℓ·Δt from b to a                          (conduction)
    /// ```
    ///
    /// `E_prev` is the strain of the previous update, so `E_mid` is the
    /// strain at the middle of the step to second order. With `dt = 0` the
    /// pass only evaluates forces, stored energy and stiffness.
    pub(crate) fn update_links(&mut self, dt: f64) {
        let material = &self.material;
        let switches = self.switches;
        let youngs = material.youngs_modulus;
        let flow_rate = material.flow_rate;
        let rupture_strain = material.rupture_plastic_strain;
        let theta0 = material.initial_temperature;
        let thermal = switches.thermal;
        let plasticity = switches.plasticity && dt > 0.0;
        let conduction = thermal && switches.conduction && material.conductivity > 0.0 && dt > 0.0;
        // No link yields below the yield stress of the hottest node.
        let yield_floor = yield_stress(
            material.yield_stress,
            material.thermal_softening,
            self.totals.max_temperature.max(theta0),
            theta0,
        );
        let yield_floor_sq = yield_floor * yield_floor;

        let nodes = &self.network.nodes;
        let nn = nodes.position.len();
        let (x, theta) = (&nodes.position[..nn], &nodes.temperature[..nn]);
        let links = &mut self.network.links;
        let n = links.node_a.len();
        let (node_a, node_b) = (&links.node_a[..n], &links.node_b[..n]);
        let (intact, plastic) = (&mut links.intact[..n], &mut links.plastic_strain[..n]);
        let strain_prev = &mut links.strain[..n];
        let (rest_length, area) = (&links.rest_length[..n], &links.area[..n]);
        let inv_l0_sq = &self.inv_rest_length_sq[..n];
        let area_over_length = &self.area_over_length[..n];
        let volume = &self.volume[..n];
        let force = &mut self.force[..nn];
        let heat = &mut self.heat[..nn];
        force.fill(DVec3::ZERO);
        if thermal {
            heat.fill(0.0);
        }

        let mut elastic_energy = 0.0;
        let mut plastic_work = 0.0;
        let mut released = 0.0;
        let mut max_stiffness: f64 = 0.0;
        let mut broken = 0;
        let time = self.totals.time + dt;

        for l in 0..n {
            if !intact[l] {
                continue;
            }
            let (a, b) = (node_a[l] as usize, node_b[l] as usize);
            // Network::new checked every index; saying so once lets the
            // compiler drop the bounds checks of every gather and scatter.
            assert!(a < nn && b < nn);
            let d = x[b] - x[a];
            let stretch_sq = d.length_squared() * inv_l0_sq[l];
            let strain = green_lagrange_strain(stretch_sq);
            let strain_mid = 0.5 * (strain_prev[l] + strain);
            strain_prev[l] = strain;
            let mut ep = plastic[l];

            if plasticity {
                let s_mid = youngs * (strain_mid - ep);
                let stretch_mid_sq = 2.0 * strain_mid + 1.0;
                // σ_mid > σy(θ_max): the only links that may flow.
                if s_mid > 0.0 && stretch_mid_sq * s_mid * s_mid > yield_floor_sq {
                    let sy = yield_stress(
                        material.yield_stress,
                        material.thermal_softening,
                        0.5 * (theta[a] + theta[b]),
                        theta0,
                    );
                    let updated =
                        mseis_zohdi2011_update(youngs, flow_rate, sy, stretch_mid_sq, ep, dt);
                    if updated != ep {
                        let q = plastic_heat(youngs, volume[l], strain_mid, ep, updated);
                        plastic_work += q;
                        if thermal {
                            heat[a] += 0.5 * q;
                            heat[b] += 0.5 * q;
                        }
                        ep = updated;
                        plastic[l] = updated;
                        if switches.rupture && updated > rupture_strain {
                            intact[l] = false;
                            // The energy it held when it broke: at mid-step,
                            // where the flow rule found Ep > Ep* (kick 1 has
                            // already moved the first half step's work).
                            released +=
                                volume[l] * stored_energy_density(youngs, strain_mid, updated);
                            self.ruptures.push(RuptureEvent {
                                link: l as u32,
                                time,
                            });
                            broken += 1;
                            continue;
                        }
                    }
                }
            }

            let elastic_strain = strain - ep;
            let pk2 = if elastic_strain > 0.0 {
                let s = youngs * elastic_strain;
                elastic_energy += volume[l] * (0.5 * s * elastic_strain);
                let f = (area_over_length[l] * s) * d;
                force[a] += f;
                force[b] -= f;
                s
            } else {
                0.0
            };
            max_stiffness = max_stiffness.max(tangent_stiffness(
                area_over_length[l],
                youngs,
                stretch_sq.max(1.0),
                pk2,
            ));

            // Equal end temperatures conduct nothing: most of a cold sheet.
            if conduction && theta[a] != theta[b] {
                let length = stretch_sq.sqrt() * rest_length[l];
                let q = conducted_heat(
                    material.conductivity,
                    area[l],
                    length,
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
        t.broken_links += broken;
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
