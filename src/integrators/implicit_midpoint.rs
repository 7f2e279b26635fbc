//! The paper's scheme: the generalised midpoint rule, staggered between the
//! mechanical and the thermal field, solved by fixed-point iteration, with
//! Zohdi's adaptive step (MODEL.md §5).

use super::{Integrator, StepReport, TimeStep};
use crate::contact::{ContactBody, ContactReport};
use crate::error::{MailleError, Result, positive};
use crate::sheet::{ExternalTerms, LinkPass, Sheet};
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// Settings of [`ImplicitMidpoint`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ImplicitMidpointSettings {
    /// φ of the generalised midpoint rule, in [0.5, 1] (default: `0.5`, the
    /// midpoint rule; 1 is backward Euler).
    pub phi: f64,
    /// Relative tolerance of the iteration on the end-of-step positions and
    /// temperatures, dimensionless (default: `1e-9`).
    pub tolerance: f64,
    /// `K_d`: fixed-point iterations a mechanical pass may take before the
    /// step is cut and redone (default: `12`).
    pub max_iterations: u32,
    /// The iterations the step controller aims at when it grows the step
    /// (default: `8`): aiming below `K_d` keeps rejections rare.
    pub target_iterations: u32,
    /// Staggered mechanical–thermal passes a step may take (default: `8`).
    pub max_staggered_passes: u32,
    /// Adapt the step to how the iteration converges (default: `true`).
    /// Off: every step is the time-step rule's, and a step that does not
    /// converge is an error.
    pub adaptive: bool,
    /// `p`, the power of Δt in the iteration's contraction (default: `2`:
    /// the fixed point of the midpoint rule contracts like `(φ·ω·Δt)²`).
    pub contraction_order: f64,
    /// Largest growth of the step from one step to the next (default: `1.5`).
    pub max_growth: f64,
    /// Smallest step of the adaptive controller, as a fraction of the
    /// critical step of the initial state; cutting below it is an error
    /// (default: `1e-4`).
    pub min_step: f64,
    /// Largest step of the adaptive controller, as a multiple of the critical
    /// step of the initial state (default: `2`; the iteration itself fails to
    /// converge beyond about 1).
    pub max_step: f64,
}

impl Default for ImplicitMidpointSettings {
    fn default() -> Self {
        Self {
            phi: 0.5,
            tolerance: 1e-9,
            max_iterations: 12,
            target_iterations: 8,
            max_staggered_passes: 8,
            adaptive: true,
            contraction_order: 2.0,
            max_growth: 1.5,
            min_step: 1e-4,
            max_step: 2.0,
        }
    }
}

impl ImplicitMidpointSettings {
    /// Checks the settings: φ in [0.5, 1], positive tolerance, orders and
    /// bounds, at least one iteration and pass.
    ///
    /// # Errors
    /// [`MailleError::InvalidParameter`] naming the first setting out of its range.
    pub fn validate(&self) -> Result<()> {
        if !(0.5..=1.0).contains(&self.phi) {
            return Err(MailleError::InvalidParameter {
                name: "phi".into(),
                value: self.phi.to_string(),
                allowed: "a number from 0.5 (midpoint rule) to 1 (backward Euler)",
            });
        }
        positive("tolerance", self.tolerance)?;
        positive("contraction_order", self.contraction_order)?;
        positive("min_step", self.min_step)?;
        positive("max_step", self.max_step)?;
        if !(self.max_growth >= 1.0 && self.max_growth.is_finite()) {
            return Err(MailleError::InvalidParameter {
                name: "max_growth".into(),
                value: self.max_growth.to_string(),
                allowed: "a finite factor of 1 or more",
            });
        }
        if self.target_iterations == 0 || self.target_iterations > self.max_iterations {
            return Err(MailleError::InvalidParameter {
                name: "target_iterations".into(),
                value: self.target_iterations.to_string(),
                allowed: "from 1 to max_iterations",
            });
        }
        if self.max_iterations == 0 || self.max_staggered_passes == 0 {
            return Err(MailleError::InvalidParameter {
                name: "max_iterations / max_staggered_passes".into(),
                value: format!("{} / {}", self.max_iterations, self.max_staggered_passes),
                allowed: "1 or more",
            });
        }
        Ok(())
    }
}

/// The generalised midpoint rule, staggered and iterated, as in the paper.
///
/// One step from `t_n` to `t_n+1 = t_n + Δt`, unknowns `x1, v1, θ1`
/// (start values `x0, v0, θ0`), guesses `x1 = x0 + Δt·v0`, `θ1 = θ0`:
///
/// ```text
/// repeat (staggered pass)
///   θφ = (1−φ)·θ0 + φ·θ1                                  thermal field frozen
///   repeat k = 1 … K_d (fixed point)
///     xφ = (1−φ)·x0 + φ·x1
///     links at xφ, θφ: flow rule Ep0 → Ep1 at E(xφ), heat Q, ruptures,
///                      forces f(xφ, Epφ)
///     v1 = v0 + Δt·f/m,  x1 = x0 + Δt·((1−φ)·v0 + φ·v1)
///     contact: project x1 out of every body's predicted pose (the
///              projection of MODEL.md §4, bodies restarted from the step's
///              start each iterate); a projected node's x1 moves onto the
///              surface and its v1 changes by the same Δx/Δt as in central
///              differences (a perfectly inelastic capture)
///   until max|Δx1| ≤ tol·max|x1 − x0|
///   θ1 = θ0 + Q/(m·c)
/// until max|Δθ1| ≤ tol·max|θ1 − θ0|
/// ```
///
/// then the step's plastic strains and ruptures are committed and the state
/// at `t_n+1` is measured. With φ = ½ the rule is symmetric and second
/// order, and conserves the energy of a linear spring exactly; φ > ½ damps.
/// The fixed point contracts like `(φ·ω·Δt)²`, so it converges only below
/// about the explicit critical step: the scheme buys symmetry and accuracy,
/// not a larger step (MODEL.md §5).
///
/// **Adaptive step** (Zohdi): with `ε_k` the residual of iteration `k`,
/// `Φ(K*) = (tol/ε_1)^{1/(p·K*)} / (ε_K/ε_1)^{1/(p·K)}`. Converged in
/// `K ≤ K_d` iterations: the next step is `Φ(K_target)·Δt` (at most
/// `max_growth·Δt`; `K_target < K_d` keeps rejections rare). Not converged
/// in `K_d`: the step is redone with `Φ(K_d)·Δt` (at most `0.8·Δt`).
///
/// Rigid bodies are moved by their engine over the step with the velocity
/// the projection left them (as for central differences), and the contact
/// dissipation is booked as what the contact did beyond the link forces'
/// work, `−Σ_contact [½m(|v1|² − |v0|²) − f·(x1 − x0)] − ΔKE_bodies`, which
/// closes the ledger to the rule's own order.
#[derive(Clone, Debug)]
pub struct ImplicitMidpoint {
    settings: ImplicitMidpointSettings,
    time_step: TimeStep,
    /// The controller's next step, s.
    next_dt: Option<f64>,
    /// Step bounds, s, set at the first step.
    bounds: Option<(f64, f64)>,
    x0: Vec<DVec3>,
    v0: Vec<DVec3>,
    theta0: Vec<f64>,
    /// The iterate of the step's displacement `x1 − x0`, m (iterating on
    /// the increment keeps its round-off relative to the increment, not to
    /// the position).
    dx: Vec<DVec3>,
    v1: Vec<DVec3>,
    theta1: Vec<f64>,
    /// `dθ/dt` of the last step, K/s (the thermal predictor).
    heating_rate: Vec<f64>,
    bodies0: Vec<ContactBody>,
}

/// How an attempt at a step went.
struct Attempt {
    converged: bool,
    /// Total fixed-point iterations over all passes.
    iterations: u32,
    /// Iterations of the pass that decided the step (the first one).
    decisive_iterations: u32,
    passes: u32,
    first_residual: f64,
    last_residual: f64,
    evaluations: u32,
    pass: LinkPass,
    contact: ContactReport,
    what: &'static str,
}

impl ImplicitMidpoint {
    /// The scheme with `settings`, starting from (or, not adaptive, always
    /// taking) the step `time_step` gives.
    pub fn new(settings: ImplicitMidpointSettings, time_step: TimeStep) -> Self {
        Self {
            settings,
            time_step,
            next_dt: None,
            bounds: None,
            x0: Vec::new(),
            v0: Vec::new(),
            theta0: Vec::new(),
            dx: Vec::new(),
            v1: Vec::new(),
            theta1: Vec::new(),
            heating_rate: Vec::new(),
            bodies0: Vec::new(),
        }
    }

    /// The settings.
    pub fn settings(&self) -> &ImplicitMidpointSettings {
        &self.settings
    }

    /// Zohdi's step factor `Φ`.
    fn step_factor(&self, attempt: &Attempt) -> f64 {
        let s = &self.settings;
        let (e1, ek) = (attempt.first_residual, attempt.last_residual);
        if e1.is_nan() || e1 <= 0.0 || !ek.is_finite() {
            return if attempt.converged { s.max_growth } else { 0.1 };
        }
        let p = s.contraction_order;
        let kd = if attempt.converged {
            s.target_iterations
        } else {
            s.max_iterations
        } as f64;
        let k = attempt.decisive_iterations.max(1) as f64;
        let target = (s.tolerance / e1).powf(1.0 / (p * kd));
        let achieved = if ek > 0.0 {
            (ek / e1).powf(1.0 / (p * k))
        } else {
            0.0
        };
        if achieved > 0.0 {
            target / achieved
        } else {
            s.max_growth
        }
    }

    fn save_start(&mut self, sheet: &Sheet, bodies: &[ContactBody]) {
        let nodes = sheet.network().nodes();
        self.x0.clear();
        self.x0.extend(nodes.position.iter());
        self.v0.clear();
        self.v0.extend(nodes.velocity.iter());
        self.theta0.clear();
        self.theta0.extend_from_slice(nodes.temperatures());
        self.bodies0.clear();
        self.bodies0.extend_from_slice(bodies);
    }

    fn restore_start(&self, sheet: &mut Sheet, bodies: &mut [ContactBody]) {
        let nodes = sheet.nodes_mut();
        for (i, (&x, &v)) in self.x0.iter().zip(&self.v0).enumerate() {
            nodes.position.set(i, x);
            nodes.velocity.set(i, v);
        }
        nodes.temperature.copy_from_slice(&self.theta0);
        bodies.clone_from_slice(&self.bodies0);
    }

    /// One attempt at the step `dt`: iterates to convergence (or gives up),
    /// leaving the iterates in `dx`, `v1`, `theta1` and the sheet's positions
    /// and temperatures at `xφ`, `θφ`.
    fn attempt(&mut self, sheet: &mut Sheet, bodies: &mut [ContactBody], dt: f64) -> Attempt {
        let s = self.settings.clone();
        let phi = s.phi;
        let n = self.x0.len();
        let c = sheet.material().specific_heat;
        let thermal = sheet.switches().thermal;
        // Predictors: a Taylor step with the forces at the start (the last
        // step measured them), and the last step's heating rate.
        let nodes = sheet.network().nodes();
        let force = sheet.link_forces();
        self.dx.clear();
        self.dx.extend(
            (0..n).map(|i| dt * self.v0[i] + (0.5 * dt * dt * nodes.inv_mass[i]) * force.get(i)),
        );
        self.v1.clone_from(&self.v0);
        self.theta1.clear();
        if self.heating_rate.len() == n {
            self.theta1
                .extend((0..n).map(|i| self.theta0[i] + dt * self.heating_rate[i]));
        } else {
            self.theta1.extend_from_slice(&self.theta0);
        }
        let mut attempt = Attempt {
            converged: false,
            iterations: 0,
            decisive_iterations: 0,
            passes: 0,
            first_residual: 0.0,
            last_residual: f64::INFINITY,
            evaluations: 0,
            pass: LinkPass::default(),
            contact: ContactReport::default(),
            what: "positions",
        };
        for pass_no in 1..=s.max_staggered_passes {
            attempt.passes = pass_no;
            // The thermal field, frozen for this mechanical pass.
            for (t, (t0, t1)) in sheet
                .nodes_mut()
                .temperature
                .iter_mut()
                .zip(self.theta0.iter().zip(&self.theta1))
            {
                *t = (1.0 - phi) * t0 + phi * t1;
            }
            let mut mechanical_converged = false;
            let mut k = 0;
            while k < s.max_iterations {
                k += 1;
                let position = &mut sheet.nodes_mut().position;
                for (i, (&x0, &dx)) in self.x0.iter().zip(&self.dx).enumerate() {
                    position.set(i, x0 + phi * dx);
                }
                attempt.pass = sheet.trial_links(dt, phi);
                attempt.evaluations += 1;
                // The mechanical update: new end velocities and positions, into
                // the sheet's velocity array (as the average velocity over the
                // step, which is what the projection predicts with).
                let (mut moved, mut change) = (0.0_f64, 0.0_f64);
                let gravity = sheet.gravity();
                let (nodes, force) = sheet.nodes_mut_with_forces();
                for i in 0..n {
                    let g = if nodes.inv_mass[i] > 0.0 {
                        gravity
                    } else {
                        DVec3::ZERO
                    };
                    let v1 = self.v0[i] + (dt * nodes.inv_mass[i]) * force.get(i) + dt * g;
                    // the average velocity over the step, Δx/Δt
                    nodes.velocity.set(i, (1.0 - phi) * self.v0[i] + phi * v1);
                    self.v1[i] = v1;
                    nodes.position.set(i, self.x0[i]);
                }
                if !bodies.is_empty() {
                    bodies.clone_from_slice(&self.bodies0);
                    attempt.contact = sheet.project_nodes(bodies, dt);
                }
                let nodes = sheet.network().nodes();
                for i in 0..n {
                    let dx = dt * nodes.velocity.get(i);
                    change = change.max((dx - self.dx[i]).abs().max_element());
                    moved = moved.max(dx.abs().max_element());
                    self.dx[i] = dx;
                }
                if !bodies.is_empty() {
                    for i in sheet.contact_nodes() {
                        // The projection's velocity change, as in central differences.
                        let dv =
                            nodes.velocity.get(i) - ((1.0 - phi) * self.v0[i] + phi * self.v1[i]);
                        self.v1[i] += dv;
                    }
                }
                let residual = if moved > 0.0 { change / moved } else { 0.0 };
                if k == 1 && pass_no == 1 {
                    attempt.first_residual = residual;
                }
                attempt.last_residual = residual;
                if residual <= s.tolerance {
                    mechanical_converged = true;
                    break;
                }
                if !residual.is_finite() {
                    break;
                }
            }
            attempt.iterations += k;
            if pass_no == 1 {
                attempt.decisive_iterations = k;
            }
            if !mechanical_converged {
                attempt.what = "end-of-step positions";
                return attempt;
            }
            if !thermal {
                attempt.converged = true;
                return attempt;
            }
            // The thermal update with the new positions and stresses.
            let nodes = sheet.network().nodes();
            let heat = sheet.link_heat();
            let (mut change, mut heated) = (0.0_f64, 0.0_f64);
            for (i, &q) in heat.iter().enumerate().take(n) {
                let t1 = self.theta0[i] + q / (nodes.mass[i] * c);
                change = change.max((t1 - self.theta1[i]).abs());
                heated = heated.max((t1 - self.theta0[i]).abs());
                self.theta1[i] = t1;
            }
            let residual = if heated > 0.0 { change / heated } else { 0.0 };
            if residual <= s.tolerance {
                attempt.converged = true;
                return attempt;
            }
            attempt.what = "end-of-step temperatures";
        }
        attempt
    }

    /// Books the converged attempt as the step and measures the new state.
    fn commit(
        &mut self,
        sheet: &mut Sheet,
        bodies: &[ContactBody],
        dt: f64,
        attempt: &Attempt,
    ) -> u32 {
        let time = sheet.time() + dt;
        let mut terms = ExternalTerms::default();
        // Supports: fixed and prescribed nodes keep v0; they take −f(xφ).
        let supports = sheet.supports().to_vec();
        let force = sheet.link_forces();
        let nodes = sheet.network().nodes();
        for &i in &supports {
            let f = force.get(i as usize);
            terms.support_impulse -= dt * f;
            terms.support_work -= dt * f.dot(self.v0[i as usize]);
        }
        // What link damping did: −Δt·F_d·(v0 + v1)/2.
        let damping = sheet.damping_forces();
        if !damping.is_empty() {
            let work: f64 = (0..self.dx.len())
                .map(|i| damping[i].dot(0.5 * (self.v0[i] + self.v1[i])))
                .sum();
            terms.damping_dissipation = -dt * work;
        }
        // Gravity's work on the free nodes, Σ m·g·Δx.
        let gravity = sheet.gravity();
        if gravity != DVec3::ZERO {
            terms.gravity_work = (0..self.dx.len())
                .filter(|&i| nodes.inv_mass[i] > 0.0)
                .map(|i| nodes.mass[i] * gravity.dot(self.dx[i]))
                .sum();
        }
        // Contact: what it did beyond the link forces' work.
        if !bodies.is_empty() {
            let mut beyond = 0.0;
            for i in sheet.contact_nodes() {
                let kinetic = 0.5
                    * nodes.mass[i]
                    * (self.v1[i].length_squared() - self.v0[i].length_squared());
                beyond += kinetic - force.get(i).dot(self.dx[i]);
            }
            let bodies_kinetic: f64 = bodies
                .iter()
                .zip(&self.bodies0)
                .map(|(b, b0)| b.kinetic_energy() - b0.kinetic_energy())
                .sum();
            let report = attempt.contact;
            // The supports' work on attached nodes a body met is energy in.
            terms.contact_dissipation =
                report.external_work + report.support_work - beyond - bodies_kinetic;
            terms.contact_work = report.external_work;
            terms.support_work += report.support_work;
            terms.support_impulse += report.support_impulse;
        }
        sheet.book_step(terms, attempt.contact, dt, &supports);
        self.heating_rate.clear();
        self.heating_rate.extend(
            self.theta1
                .iter()
                .zip(&self.theta0)
                .map(|(t1, t0)| (t1 - t0) / dt),
        );
        let nodes = sheet.nodes_mut();
        for (i, ((&x0, &dx), &v1)) in self.x0.iter().zip(&self.dx).zip(&self.v1).enumerate() {
            nodes.position.set(i, x0 + dx);
            nodes.velocity.set(i, v1);
        }
        nodes.temperature.copy_from_slice(&self.theta1);
        sheet.commit_trial(&attempt.pass, time, dt);
        // The state at t_n+1: stored energy and stiffness, then the nodes.
        sheet.measure_state();
        sheet.advance_clock(dt);
        1
    }
}

impl Integrator for ImplicitMidpoint {
    fn memory(&self) -> super::IntegratorMemory {
        super::IntegratorMemory {
            next_dt: self.next_dt,
            bounds: self.bounds,
            heating_rate: self.heating_rate.clone(),
        }
    }

    fn restore_memory(&mut self, memory: super::IntegratorMemory) {
        self.next_dt = memory.next_dt;
        self.bounds = memory.bounds;
        self.heating_rate = memory.heating_rate;
    }

    fn name(&self) -> &'static str {
        "implicit-midpoint"
    }

    fn preferred_step(&self, sheet: &Sheet) -> f64 {
        match (self.settings.adaptive, self.next_dt) {
            (true, Some(dt)) => dt,
            _ => self.time_step.step_for(sheet),
        }
    }

    fn step(
        &mut self,
        sheet: &mut Sheet,
        bodies: &mut [ContactBody],
        dt_max: f64,
    ) -> Result<StepReport> {
        let (dt_min, dt_cap) = *self.bounds.get_or_insert_with(|| {
            let critical = sheet.critical_time_step();
            (
                self.settings.min_step * critical,
                self.settings.max_step * critical,
            )
        });
        let mut dt = self.preferred_step(sheet).min(dt_max);
        if self.settings.adaptive {
            dt = dt.min(dt_cap);
        }
        let broken_before = sheet.totals().broken_links;
        sheet.begin_step();
        // The iteration moves and restores whole arrays: every node is awake.
        sheet.nodes_mut();
        self.save_start(sheet, bodies);
        let mut rejected = 0;
        let mut evaluations = 0;
        loop {
            let attempt = self.attempt(sheet, bodies, dt);
            evaluations += attempt.evaluations;
            let factor = self.step_factor(&attempt);
            if attempt.converged {
                let cap = sheet.contact_parameters().max_iterations;
                let (time, step) = (sheet.time(), sheet.totals().steps);
                if let Some(e) = MailleError::from_contact(&attempt.contact, time, step, dt, cap) {
                    self.restore_start(sheet, bodies);
                    return Err(e);
                }
                evaluations += self.commit(sheet, bodies, dt, &attempt);
                if let Some(quantity) = sheet.non_finite_quantity() {
                    return Err(MailleError::Unstable {
                        time: sheet.time(),
                        step: sheet.totals().steps,
                        dt,
                        quantity,
                    });
                }
                if self.settings.adaptive {
                    let grown = dt * factor.clamp(0.1, self.settings.max_growth);
                    self.next_dt = Some(grown.clamp(dt_min, dt_cap));
                }
                return Ok(StepReport {
                    dt,
                    force_evaluations: evaluations,
                    ruptures: (sheet.totals().broken_links - broken_before) as u32,
                    iterations: attempt.iterations,
                    staggered_passes: attempt.passes,
                    rejected,
                    contact: attempt.contact,
                });
            }
            self.restore_start(sheet, bodies);
            let cut = dt * factor.clamp(0.1, 0.8);
            if !self.settings.adaptive || cut < dt_min {
                return Err(MailleError::Unstable {
                    time: sheet.time(),
                    step: sheet.totals().steps,
                    dt,
                    quantity: format!(
                        "the fixed-point iteration on the {} did not converge in {} \
                         (residual {:.3e} against tolerance {:.1e}){}",
                        attempt.what,
                        if attempt.what == "end-of-step temperatures" {
                            format!("{} staggered passes", self.settings.max_staggered_passes)
                        } else {
                            format!("{} iterations", self.settings.max_iterations)
                        },
                        attempt.last_residual,
                        self.settings.tolerance,
                        if self.settings.adaptive {
                            format!(
                                "; the step would be cut below the smallest allowed, {dt_min:.3e} s"
                            )
                        } else {
                            String::from("; adaptive stepping is off")
                        }
                    ),
                });
            }
            rejected += 1;
            dt = cut;
        }
    }
}
