//! The stages of a step, shared by every integrator.
//!
//! Each stage is one pass over flat arrays; the equation it discretises is
//! written above it.

use super::Sheet;
use super::parallel::{NODE_BLOCK, ranges, split_mut};
use crate::contact::{ContactBody, ContactReport};
use crate::simd;
use glam::DVec3;
use rayon::prelude::*;
use std::ops::Range;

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
    #[inline(always)]
    pub(crate) fn kick<const MEASURE: bool>(&mut self, h: f64) {
        if self.supports_stale {
            self.refresh_supports();
        }
        let nodes = &mut self.network.nodes;
        let n = nodes.position.len();
        // The nodes at rest would add exact zeros (see `rest.rs`).
        let awake = self.rest.awake();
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
        let gravity = self.gravity;
        let [vx, vy, vz] = velocity.components_mut();
        let [fx, fy, fz] = force.components();
        {
            let a = awake.clone();
            let (vx, vy, vz) = (&mut vx[a.clone()], &mut vy[a.clone()], &mut vz[a.clone()]);
            let (fx, fy, fz) = (&fx[a.clone()], &fy[a.clone()], &fz[a.clone()]);
            let inv_mass = &inv_mass[a];
            let n = inv_mass.len();
            match self.parallel.pool_for(n) {
                None => kick_range([vx, vy, vz], [fx, fy, fz], inv_mass, h, gravity),
                Some(pool) => {
                    let rs = ranges(n, pool.current_num_threads(), 256);
                    let tasks: Vec<_> = split_mut(vx, &rs)
                        .into_iter()
                        .zip(split_mut(vy, &rs))
                        .zip(split_mut(vz, &rs))
                        .zip(&rs)
                        .collect();
                    pool.install(|| {
                        tasks.into_par_iter().for_each(|(((vx, vy), vz), r)| {
                            simd::run(|| {
                                kick_range(
                                    [vx, vy, vz],
                                    [&fx[r.clone()], &fy[r.clone()], &fz[r.clone()]],
                                    &inv_mass[r.clone()],
                                    h,
                                    gravity,
                                )
                            })
                        })
                    });
                }
            }
        }
        let [vx, vy, vz] = velocity.components();

        let mut reaction = DVec3::ZERO;
        let mut power = 0.0;
        for (k, &i) in self.supports.iter().enumerate() {
            let i = i as usize;
            let f = DVec3::new(fx[i], fy[i], fz[i]);
            reaction -= f;
            power -= f.dot(DVec3::new(vx[i], vy[i], vz[i]));
            self.support_step_impulse[k] -= h * f;
        }
        let t = &mut self.totals;
        t.support_impulse += h * reaction;
        t.external_work += h * power;
        if MEASURE {
            let c = self.material.specific_heat;
            let theta0 = self.material.initial_temperature;
            let (mass, temperature) = (&nodes.mass[..n], &nodes.temperature[..n]);
            let block = |r: Range<usize>| {
                let start = r.start.max(awake.start);
                let r = start..r.end.min(awake.end).max(start);
                simd::run(|| {
                    measure_nodes(
                        [&vx[r.clone()], &vy[r.clone()], &vz[r.clone()]],
                        [&fx[r.clone()], &fy[r.clone()], &fz[r.clone()]],
                        &mass[r.clone()],
                        &inv_mass[r.clone()],
                        &temperature[r.clone()],
                        h,
                        gravity,
                        theta0,
                    )
                })
            };
            let blocks = ranges(n, n.div_ceil(NODE_BLOCK), 4);
            let sums: Vec<(f64, f64, f64)> = match self.parallel.pool_for(n) {
                None => blocks.into_iter().map(block).collect(),
                Some(pool) => pool.install(|| blocks.into_par_iter().map(block).collect()),
            };
            let (mut kinetic, mut heat, mut max_theta) = (0.0, 0.0, f64::NEG_INFINITY);
            for (k, q, t) in sums {
                kinetic += k;
                heat += q;
                max_theta = max_theta.max(t);
            }
            t.kinetic_energy = kinetic;
            t.heat_content = if self.switches.thermal { c * heat } else { 0.0 };
            t.max_temperature = if awake.len() < n {
                max_theta.max(theta0)
            } else {
                max_theta
            };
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
        // The projected nodes move.
        self.rest.wake_nodes(self.contact.contacts());
        report
    }

    /// **Drift**: `x_i += Δt·v_i` for every node (fixed nodes have `v = 0`,
    /// prescribed ones move at their given velocity).
    #[inline(always)]
    pub(crate) fn drift(&mut self, dt: f64) {
        let nodes = &mut self.network.nodes;
        let a = self.rest.awake();
        let n = a.len();
        let [x, y, z] = nodes.position.components_mut();
        let [vx, vy, vz] = nodes.velocity.components();
        let (x, y, z) = (&mut x[a.clone()], &mut y[a.clone()], &mut z[a.clone()]);
        let (vx, vy, vz) = (&vx[a.clone()], &vy[a.clone()], &vz[a]);
        match self.parallel.pool_for(n) {
            None => {
                for (x, v) in [(x, vx), (y, vy), (z, vz)] {
                    axpy(x, v, dt);
                }
            }
            Some(pool) => {
                let rs = ranges(n, pool.current_num_threads(), 256);
                let mut tasks = Vec::new();
                for (x, v) in [(x, vx), (y, vy), (z, vz)] {
                    tasks.extend(
                        split_mut(x, &rs)
                            .into_iter()
                            .zip(rs.iter().map(|r| &v[r.clone()])),
                    );
                }
                pool.install(|| {
                    tasks
                        .into_par_iter()
                        .for_each(|(x, v)| simd::run(|| axpy(x, v, dt)))
                });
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
        // Gravity pulls every free node: none is at rest.
        if self.gravity != DVec3::ZERO {
            self.rest.wake_all();
        }
        self.support_step_impulse.fill(DVec3::ZERO);
    }

    /// **Heat**: `θ_i += Q_i/(m_i·c)`, `Q_i` the heat the link update gave
    /// node `i` (plastic heating and conduction).
    #[inline(always)]
    pub(crate) fn update_temperatures(&mut self) {
        if !self.switches.thermal {
            return;
        }
        let c = self.material.specific_heat;
        let nodes = &mut self.network.nodes;
        let (heat, mass) = (&self.heat[..], &nodes.mass[..]);
        let heat_range = |theta: &mut [f64], r: Range<usize>| {
            for ((theta, &q), &m) in theta.iter_mut().zip(&heat[r.clone()]).zip(&mass[r]) {
                *theta += q / (m * c);
            }
        };
        let a = self.rest.awake();
        let n = a.len();
        let temperature = &mut nodes.temperature[a.clone()];
        match self.parallel.pool_for(n) {
            None => heat_range(temperature, a),
            Some(pool) => {
                let rs = ranges(n, pool.current_num_threads(), 256);
                let tasks: Vec<_> = split_mut(temperature, &rs)
                    .into_iter()
                    .zip(rs.into_iter().map(|r| r.start + a.start..r.end + a.start))
                    .collect();
                pool.install(|| {
                    tasks
                        .into_par_iter()
                        .for_each(|(t, r)| simd::run(|| heat_range(t, r)))
                });
            }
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

/// The node totals after a kick of `h` (s): kinetic energy `Σ ½m·(|v|² −
/// h²|a|²)`, `a = f/m + g` on free nodes (J), `Σ m·(θ − θ0)` (kg·K) and
/// the highest temperature (K); in lanes, partial sums added in a fixed
/// order.
#[inline(always)]
#[allow(clippy::too_many_arguments, clippy::needless_range_loop)]
fn measure_nodes(
    v: [&[f64]; 3],
    f: [&[f64]; 3],
    mass: &[f64],
    inv_mass: &[f64],
    temperature: &[f64],
    h: f64,
    g: DVec3,
    theta0: f64,
) -> (f64, f64, f64) {
    const W: usize = 4;
    let n = mass.len();
    let (mut ke, mut heat, mut hot) = ([0.0; W], [0.0; W], [f64::NEG_INFINITY; W]);
    let h2 = h * h;
    let (vc, vt) = (
        v.map(|a| a[..n].as_chunks::<W>().0),
        v.map(|a| a[..n].as_chunks::<W>().1),
    );
    let (fc, ft) = (
        f.map(|a| a[..n].as_chunks::<W>().0),
        f.map(|a| a[..n].as_chunks::<W>().1),
    );
    let (mc, mt) = mass[..n].as_chunks::<W>();
    let (ic, it) = inv_mass[..n].as_chunks::<W>();
    let (tc, tt) = temperature[..n].as_chunks::<W>();
    let chunks = mc.len();
    for a in vc.iter().chain(&fc).chain([&ic, &tc]) {
        assert_eq!(a.len(), chunks);
    }
    for c in 0..chunks {
        let (m, im, t) = (mc[c], ic[c], tc[c]);
        let (vx, vy, vz) = (vc[0][c], vc[1][c], vc[2][c]);
        let (fx, fy, fz) = (fc[0][c], fc[1][c], fc[2][c]);
        let (mut a2, mut v2) = ([0.0; W], [0.0; W]);
        for l in 0..W {
            let free = if im[l] > 0.0 { 1.0 } else { 0.0 };
            let ax = im[l] * fx[l] + free * g.x;
            let ay = im[l] * fy[l] + free * g.y;
            let az = im[l] * fz[l] + free * g.z;
            a2[l] = ax * ax + ay * ay + az * az;
            v2[l] = vx[l] * vx[l] + vy[l] * vy[l] + vz[l] * vz[l];
        }
        for l in 0..W {
            ke[l] += 0.5 * m[l] * (v2[l] - h2 * a2[l]);
            heat[l] += m[l] * (t[l] - theta0);
            hot[l] = hot[l].max(t[l]);
        }
    }
    for k in 0..mt.len() {
        let free = if it[k] > 0.0 { 1.0 } else { 0.0 };
        let a = DVec3::new(it[k] * ft[0][k], it[k] * ft[1][k], it[k] * ft[2][k]) + free * g;
        let v = DVec3::new(vt[0][k], vt[1][k], vt[2][k]);
        ke[0] += 0.5 * mt[k] * (v.length_squared() - h2 * a.length_squared());
        heat[0] += mt[k] * (tt[k] - theta0);
        hot[0] = hot[0].max(tt[k]);
    }
    (
        (ke[0] + ke[1]) + (ke[2] + ke[3]),
        (heat[0] + heat[1]) + (heat[2] + heat[3]),
        hot.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    )
}

/// `v += (h/m)·f (+ h·g on free nodes)` over a range of nodes.
#[inline(always)]
fn kick_range(v: [&mut [f64]; 3], f: [&[f64]; 3], inv_mass: &[f64], h: f64, gravity: DVec3) {
    let n = inv_mass.len();
    for ((v, f), g) in v.into_iter().zip(f).zip(gravity.to_array()) {
        let (v, f) = (&mut v[..n], &f[..n]);
        if g == 0.0 {
            for ((v, f), im) in v.iter_mut().zip(f).zip(inv_mass) {
                *v += (h * im) * f;
            }
        } else {
            // Gravity on the free nodes only.
            for ((v, f), im) in v.iter_mut().zip(f).zip(inv_mass) {
                let free = if *im > 0.0 { 1.0 } else { 0.0 };
                *v += (h * im) * f + (free * h) * g;
            }
        }
    }
}

/// `x += a·v`.
#[inline(always)]
fn axpy(x: &mut [f64], v: &[f64], a: f64) {
    for (x, v) in x.iter_mut().zip(v) {
        *x += a * v;
    }
}
