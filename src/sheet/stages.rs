//! The stages of a step, shared by every integrator.
//!
//! Each stage is one pass over flat arrays; the equation it discretises is
//! written above it.

use super::{LinkConstants, RuptureEvent, Sheet};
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
        if self.supports_stale {
            self.refresh_supports();
        }
        let nodes = &mut self.network.nodes;
        let n = nodes.position.len();
        let (velocity, inv_mass, force) = (
            &mut nodes.velocity[..n],
            &nodes.inv_mass[..n],
            &self.force[..n],
        );
        // A fixed node is an inverse mass of zero: the kick leaves it alone.
        for i in 0..n {
            velocity[i] += (h * inv_mass[i]) * force[i];
        }
        let mut reaction = DVec3::ZERO;
        let mut power = 0.0;
        for &i in &self.supports {
            let i = i as usize;
            reaction -= force[i];
            power -= force[i].dot(velocity[i]);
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
                let f = force[i];
                kinetic += 0.5
                    * (mass[i] * velocity[i].length_squared()
                        - h * h * inv_mass[i] * f.length_squared());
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
    ///
    /// Two loops: the first does every link whose mid-step stress is below
    /// the yield stress of the hottest node (most of them: no call, no flow
    /// rule) and sets the others aside; the second runs the flow rule,
    /// heating and rupture on those, then loads them the same way.
    pub(crate) fn update_links(&mut self, dt: f64) {
        let material = &self.material;
        let switches = self.switches;
        let youngs = material.youngs_modulus;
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
        let links = &mut self.network.links;
        let n = links.ends.len();
        let ends = &links.ends[..n];
        let (intact, plastic) = (&mut links.intact[..n], &mut links.plastic_strain[..n]);
        let strain_prev = &mut links.strain[..n];
        let (yielding, yielding_strain) = (&mut self.yielding[..n], &mut self.yielding_strain[..n]);
        let mut load = LinkLoad {
            x: &nodes.position[..nn],
            theta: &nodes.temperature[..nn],
            constants: &self.link_constants[..n],
            force: &mut self.force[..nn],
            heat: &mut self.heat[..nn],
            youngs,
            conductivity: if conduction {
                material.conductivity * dt
            } else {
                0.0
            },
            elastic_energy: 0.0,
            max_stiffness: 0.0,
        };
        load.force.fill(DVec3::ZERO);
        if thermal {
            load.heat.fill(0.0);
        }

        let mut deferred = 0;
        for l in 0..n {
            if !intact[l] {
                continue;
            }
            let [a, b] = ends[l].map(|i| i as usize);
            let (d, stretch_sq) = load.stretch(l, a, b);
            let strain = green_lagrange_strain(stretch_sq);
            let strain_mid = 0.5 * (strain_prev[l] + strain);
            strain_prev[l] = strain;
            let ep = plastic[l];
            if plasticity {
                // σ_mid > σy(θ_max): the only links that may flow.
                let s_mid = youngs * (strain_mid - ep);
                if s_mid > 0.0 && (2.0 * strain_mid + 1.0) * s_mid * s_mid > yield_floor_sq {
                    yielding[deferred] = l as u32;
                    yielding_strain[deferred] = strain_mid;
                    deferred += 1;
                    continue;
                }
            }
            load.apply(l, a, b, d, stretch_sq, strain - ep);
        }

        let mut plastic_work = 0.0;
        let mut released = 0.0;
        let mut broken = 0;
        let time = self.totals.time + dt;
        for k in 0..deferred {
            let (l, strain_mid) = (yielding[k] as usize, yielding_strain[k]);
            let [a, b] = ends[l].map(|i| i as usize);
            let (d, stretch_sq) = load.stretch(l, a, b);
            let old = plastic[l];
            let theta = 0.5 * (load.theta[a] + load.theta[b]);
            let sy = yield_stress(
                material.yield_stress,
                material.thermal_softening,
                theta,
                theta0,
            );
            let ep = mseis_zohdi2011_update(
                youngs,
                material.flow_rate,
                sy,
                2.0 * strain_mid + 1.0,
                old,
                dt,
            );
            plastic[l] = ep;
            let volume = load.constants[l].volume;
            let q = plastic_heat(youngs, volume, strain_mid, old, ep);
            plastic_work += q;
            if thermal {
                load.heat[a] += 0.5 * q;
                load.heat[b] += 0.5 * q;
            }
            if switches.rupture && ep > material.rupture_plastic_strain {
                intact[l] = false;
                // The energy it held when it broke: at mid-step, where the
                // flow rule found Ep > Ep* (kick 1 has already moved the first
                // half step's work).
                released += volume * stored_energy_density(youngs, strain_mid, ep);
                self.ruptures.push(RuptureEvent {
                    link: l as u32,
                    time,
                });
                broken += 1;
                continue;
            }
            load.apply(
                l,
                a,
                b,
                d,
                stretch_sq,
                green_lagrange_strain(stretch_sq) - ep,
            );
        }

        let t = &mut self.totals;
        t.elastic_energy = load.elastic_energy;
        t.plastic_work += plastic_work;
        t.released_at_rupture += released;
        t.max_tangent_stiffness = load.max_stiffness;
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

/// The arrays the link update reads and writes for one link whose plastic
/// strain is settled, and the totals it accumulates.
struct LinkLoad<'a> {
    x: &'a [DVec3],
    theta: &'a [f64],
    constants: &'a [LinkConstants],
    force: &'a mut [DVec3],
    heat: &'a mut [f64],
    youngs: f64,
    /// `k·Δt`, or zero with conduction off, W·s/(m·K).
    conductivity: f64,
    elastic_energy: f64,
    max_stiffness: f64,
}

impl LinkLoad<'_> {
    /// `x_b − x_a` and `λ² = |x_b − x_a|²/L0²` of link `l`.
    #[inline(always)]
    fn stretch(&self, l: usize, a: usize, b: usize) -> (DVec3, f64) {
        let d = self.x[b] - self.x[a];
        (d, d.length_squared() * self.constants[l].inv_rest_length_sq)
    }

    /// Applies the link force `±(A0·S/L0)·d` to both ends, books the stored
    /// energy and the tangent stiffness, and conducts heat along the link.
    #[inline(always)]
    fn apply(
        &mut self,
        l: usize,
        a: usize,
        b: usize,
        d: DVec3,
        stretch_sq: f64,
        elastic_strain: f64,
    ) {
        let c = self.constants[l];
        let elastic_strain = elastic_strain.max(0.0);
        let pk2 = self.youngs * elastic_strain;
        let f = (c.area_over_length * pk2) * d;
        self.force[a] += f;
        self.force[b] -= f;
        self.elastic_energy += c.volume * (0.5 * pk2 * elastic_strain);
        let k = tangent_stiffness(c.area_over_length, self.youngs, stretch_sq.max(1.0), pk2);
        if k > self.max_stiffness {
            self.max_stiffness = k;
        }
        // Equal end temperatures conduct nothing: most of a cold sheet.
        // k·A0/ℓ = k·(A0/L0)/λ.
        let (ta, tb) = (self.theta[a], self.theta[b]);
        if self.conductivity > 0.0 && ta != tb {
            let q = conducted_heat(
                self.conductivity,
                c.area_over_length,
                stretch_sq.sqrt(),
                ta,
                tb,
                1.0,
            );
            self.heat[a] += q;
            self.heat[b] -= q;
        }
    }
}
