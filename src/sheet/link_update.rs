//! The link update: every intact link's strain, flow, heat, rupture and
//! force, evaluated at the current positions and then committed.

use super::{LinkConstants, RuptureEvent, Sheet};
use crate::material::flow_rule::{mseis_zohdi2011_update, yield_stress};
use crate::material::heat::{conducted_heat, plastic_heat};
use crate::material::link_law::stored_energy_density;
use crate::material::{GreenLagrange, Hookean, LinkLaw, LinkLawKind};
use crate::network::Vec3s;
use glam::DVec3;

/// Where the flow rule takes the strain of a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum FlowStrain {
    /// `(E_prev + E)/2`, `E_prev` the strain of the last update and `E` the
    /// strain at the current positions, the end of the step; `E_prev` then
    /// becomes `E` (central differences).
    MidStep,
    /// The strain at the current positions, which are already the point of
    /// the step where the flow rule is evaluated (the implicit midpoint
    /// rule's `x_φ`); the forces there see the plastic strain
    /// `Ep_φ = (1 − φ)·Ep_old + φ·Ep_new`.
    AtPositions {
        /// φ of the generalised midpoint rule.
        phi: f64,
    },
}

/// The totals of one link evaluation, booked by [`Sheet::commit_links`].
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
}

impl Sheet {
    /// **Links**: evaluates every intact link at the current positions and
    /// temperatures, for a step `dt` —
    ///
    /// ```text
    /// λ² = |x_b − x_a|²/L0²,  E = strain(λ²)                 (Green–Lagrange: (λ² − 1)/2)
    /// E_f = the flow strain (see FlowStrain), κ² = λ²(E_f)   (Hookean: κ = 1)
    /// Ep ← flow rule over Δt at E_f and the node temperatures  (plasticity)
    /// Q  = V0·[W(E_f, Ep_old) − W(E_f, Ep_new)], ½Q to each end  (thermal)
    /// Ep > Ep*  ⇒  ruptures; W(E_f, Ep)·V0 is released         (rupture)
    /// S  = 𝔼·max(E − Ep, 0),  f_a = +(A0·S/L0)·g(λ)·(x_b − x_a) = −f_b   (g = 1, or 1/λ)
    /// q  = k·A0·(θ_b − θ_a)/ℓ·Δt from b to a                    (conduction)
    /// ```
    ///
    /// into the force and heat accumulators. The plastic strains and ruptures
    /// of the step are kept aside until [`Self::commit_links`], so an
    /// iterating integrator can evaluate as often as it needs.
    /// `max_temperature` (K) bounds the nodes' temperatures from above. With
    /// `dt = 0` the pass only evaluates forces, stored energy and stiffness.
    ///
    /// Two loops: the first does every link whose flow-strain stress is below
    /// the yield stress of the hottest node (most of them: no call, no flow
    /// rule) and sets the others aside; the second runs the flow rule,
    /// heating and rupture on those and loads the ones that stay intact.
    pub(crate) fn evaluate_links(
        &mut self,
        dt: f64,
        flow: FlowStrain,
        max_temperature: f64,
    ) -> LinkPass {
        match self.material.law {
            LinkLawKind::GreenLagrange => {
                self.evaluate_links_with::<GreenLagrange>(dt, flow, max_temperature)
            }
            LinkLawKind::Hookean => self.evaluate_links_with::<Hookean>(dt, flow, max_temperature),
        }
    }

    fn evaluate_links_with<L: LinkLaw>(
        &mut self,
        dt: f64,
        flow: FlowStrain,
        max_temperature: f64,
    ) -> LinkPass {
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
            max_temperature.max(theta0),
            theta0,
        );
        let yield_floor_sq = yield_floor * yield_floor;
        let (mid_step, new_weight) = match flow {
            FlowStrain::MidStep => (true, 1.0),
            FlowStrain::AtPositions { phi } => (false, phi),
        };

        let nodes = &self.network.nodes;
        let nn = nodes.position.len();
        let links = &mut self.network.links;
        let n = links.ends.len();
        let ends = &links.ends[..n];
        let (intact, plastic) = (&links.intact[..n], &links.plastic_strain[..n]);
        let strain_prev = &mut links.strain[..n];
        let deferred = &mut self.deferred;
        deferred.clear();
        let mut load = LinkLoad::<L> {
            x: &nodes.position,
            theta: &nodes.temperature[..nn],
            constants: &self.link_constants[..n],
            force: &mut self.force,
            heat: &mut self.heat[..nn],
            youngs,
            // k·Δt, zero with conduction off.
            conductivity: if conduction {
                material.conductivity * dt
            } else {
                0.0
            },
            pass: LinkPass::default(),
            law: std::marker::PhantomData,
        };
        load.force.fill(DVec3::ZERO);
        if thermal {
            load.heat.fill(0.0);
        }

        for l in 0..n {
            if !intact[l] {
                continue;
            }
            let [a, b] = ends[l].map(|i| i as usize);
            let (d, stretch_sq) = load.stretch(l, a, b);
            let strain = L::strain(stretch_sq);
            let flow_strain = if mid_step {
                let mid = 0.5 * (strain_prev[l] + strain);
                strain_prev[l] = strain;
                mid
            } else {
                strain
            };
            let ep = plastic[l];
            if plasticity {
                // σ_f > σy(θ_max): the only links that may flow.
                let s = youngs * (flow_strain - ep);
                if s > 0.0
                    && L::cauchy_factor_sq(L::stretch_sq(flow_strain)) * s * s > yield_floor_sq
                {
                    deferred.push(Deferred {
                        link: l as u32,
                        flow_strain,
                        plastic_strain: ep,
                        ruptured: false,
                    });
                    continue;
                }
            }
            load.apply(l, a, b, d, stretch_sq, strain - ep);
        }

        for entry in deferred.iter_mut() {
            let l = entry.link as usize;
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
            let kappa = L::cauchy_factor_sq(L::stretch_sq(entry.flow_strain)).sqrt();
            let ep = mseis_zohdi2011_update(
                youngs,
                material.flow_rate,
                sy,
                entry.flow_strain,
                kappa,
                old,
                dt,
            );
            entry.plastic_strain = ep;
            let volume = load.constants[l].volume;
            let q = plastic_heat(youngs, volume, entry.flow_strain, old, ep);
            load.pass.plastic_work += q;
            if thermal {
                load.heat[a] += 0.5 * q;
                load.heat[b] += 0.5 * q;
            }
            if switches.rupture && ep > material.rupture_plastic_strain {
                // The energy it held when it broke. Central differences: at
                // mid-step, where the flow rule found Ep > Ep* (kick 1 has
                // applied its force for the first half step). Implicit: it
                // carries no force over the whole step, so all it held at the
                // start, less the step's plastic heat.
                entry.ruptured = true;
                load.pass.released += if mid_step {
                    volume * stored_energy_density(youngs, entry.flow_strain, ep)
                } else {
                    volume * stored_energy_density(youngs, strain_prev[l], old) - q
                };
                load.pass.ruptures += 1;
                continue;
            }
            let ep_force = old + new_weight * (ep - old);
            load.apply(l, a, b, d, stretch_sq, L::strain(stretch_sq) - ep_force);
        }

        // Link damping (Kelvin–Voigt): S_v = η·dE/dt on the taut links, the
        // total stress kept ≥ 0 (a link never pushes); only when η > 0.
        let eta = material.link_damping;
        if eta > 0.0 && dt > 0.0 {
            let v = &nodes.velocity;
            let damping = &mut self.damping_force;
            damping.clear();
            damping.resize(nn, DVec3::ZERO);
            for l in 0..n {
                if !intact[l] {
                    continue;
                }
                let [a, b] = ends[l].map(|i| i as usize);
                let (d, stretch_sq) = load.stretch(l, a, b);
                let elastic = L::strain(stretch_sq) - plastic[l];
                if elastic <= 0.0 {
                    continue;
                }
                let c = load.constants[l];
                // dE/dt: (x_b − x_a)·(v_b − v_a)/L0² for Green–Lagrange, times 1/λ for Hookean
                let rate =
                    d.dot(v.get(b) - v.get(a)) * c.inv_rest_length_sq * L::force_factor(stretch_sq);
                let stress = youngs * elastic;
                let viscous = (stress + eta * rate).max(0.0) - stress;
                let f = (c.area_over_length * viscous * L::force_factor(stretch_sq)) * d;
                load.force.add(a, f);
                load.force.add(b, -f);
                damping[a] += f;
                damping[b] -= f;
            }
        } else {
            self.damping_force.clear();
        }
        load.pass
    }

    /// Books an evaluation as the step's: the plastic strains and ruptures it
    /// set aside become the links' state (ruptures dated `time`, s), and its
    /// totals enter the sheet's.
    pub(crate) fn commit_links(&mut self, pass: &LinkPass, time: f64) {
        let links = &mut self.network.links;
        for entry in &self.deferred {
            let l = entry.link as usize;
            links.plastic_strain[l] = entry.plastic_strain;
            if entry.ruptured {
                links.intact[l] = false;
                self.ruptures.push(RuptureEvent {
                    link: entry.link,
                    time,
                });
            }
        }
        let t = &mut self.totals;
        t.elastic_energy = pass.elastic_energy;
        t.plastic_work += pass.plastic_work;
        t.released_at_rupture += pass.released;
        t.max_tangent_stiffness = pass.max_stiffness;
        t.broken_links += pass.ruptures;
    }

    /// Evaluates and commits the links for central differences: the flow rule
    /// at the mid-step strain, ruptures dated at the end of the step.
    pub(crate) fn update_links(&mut self, dt: f64) -> LinkPass {
        let pass = self.evaluate_links(dt, FlowStrain::MidStep, self.totals.max_temperature);
        self.commit_links(&pass, self.totals.time + dt);
        pass
    }
}

/// A link set aside for the flow rule, and what the rule made of it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Deferred {
    pub link: u32,
    pub flow_strain: f64,
    pub plastic_strain: f64,
    pub ruptured: bool,
}

/// The arrays the link update reads and writes to load links whose plastic
/// strain is settled, and the totals it accumulates.
struct LinkLoad<'a, L> {
    x: &'a Vec3s,
    theta: &'a [f64],
    constants: &'a [LinkConstants],
    force: &'a mut Vec3s,
    heat: &'a mut [f64],
    youngs: f64,
    /// `k·Δt`, or zero with conduction off, J/(m·K).
    conductivity: f64,
    pass: LinkPass,
    law: std::marker::PhantomData<L>,
}

impl<L: LinkLaw> LinkLoad<'_, L> {
    /// `x_b − x_a` and `λ² = |x_b − x_a|²/L0²` of link `l`.
    #[inline(always)]
    fn stretch(&self, l: usize, a: usize, b: usize) -> (DVec3, f64) {
        let d = self.x.get(b) - self.x.get(a);
        (d, d.length_squared() * self.constants[l].inv_rest_length_sq)
    }

    /// Applies the link force to both ends of link `l`, books its stored
    /// energy and tangent stiffness, and conducts heat along it.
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
        let stress = self.youngs * elastic_strain;
        let f = (c.area_over_length * stress * L::force_factor(stretch_sq)) * d;
        self.force.add(a, f);
        self.force.add(b, -f);
        self.pass.elastic_energy += c.volume * (0.5 * stress * elastic_strain);
        // Slack links count with their taut stiffness: they may be taut next step.
        let k = c.area_over_length * L::tangent(self.youngs, stretch_sq.max(1.0), stress);
        if k > self.pass.max_stiffness {
            self.pass.max_stiffness = k;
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
