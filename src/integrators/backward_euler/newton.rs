//! Newton's iteration for one attempt at a step `Δt`: assemble
//! `M + Δt²K` and `−∇Φ`, solve, stop when the full step is below the
//! tolerance, else search the line and go on.

use super::bodies::Bodies;
use super::line_search::Line;
use super::links::LinkData;
use super::start::Start;
use super::system::System;
use crate::error::{MailleError, Result};
use crate::sheet::Sheet;
use glam::DVec3;

/// One attempt's fixed inputs.
pub(super) struct Attempt<'a> {
    pub(super) sheet: &'a Sheet,
    pub(super) data: &'a LinkData<'a>,
    pub(super) start: &'a Start,
    /// The step, s.
    pub(super) dt: f64,
    /// The largest Newton step counted as converged, m.
    pub(super) tolerance: f64,
    /// Newton iterations before the attempt gives up.
    pub(super) max_iterations: u32,
}

impl Attempt<'_> {
    /// The end positions and the iterations taken, or `None` when Newton
    /// did not converge within `max_iterations`, from `warm` (a solution
    /// of the same step before friction's normal forces were updated) or
    /// else the inertial move. Counts the force and energy evaluations in
    /// `evaluations`.
    pub(super) fn newton(
        &self,
        system: &mut System,
        evaluations: &mut u32,
        warm: Option<Vec<DVec3>>,
    ) -> Result<Option<(Vec<DVec3>, u32)>> {
        let (start, data, dt, tolerance) = (self.start, self.data, self.dt, self.tolerance);
        let dt2 = dt * dt;
        let n = start.x0.len();
        let target = start.target(dt);
        // The implicit bodies: their end centres of mass after the nodes,
        // starting where they are (where their start velocity would take
        // them, the nodes in their way would start deep inside).
        let bodies = Bodies::of(data, dt);
        let mut x = self.first_iterate(&bodies, warm);
        let mut force = vec![DVec3::ZERO; x.len()];
        let unknowns = system.unknowns();
        let mut rhs = vec![0.0; unknowns];
        let mut trial = x.clone();
        let mut iterations = 0;
        let mut converged = unknowns == 0;
        // The exact matrix, until the line search has to cut a Newton
        // step short far from the solution (the crawl through slack
        // links' kinks): then the near-slack stiffness, until the steps
        // are small again and the exact matrix's step length is the
        // distance to the solution the convergence test takes it for.
        let mut near_slack = false;
        while !converged {
            if iterations == self.max_iterations {
                break;
            }
            iterations += 1;
            let psi = data.energy_and_forces(&x, &mut force, true);
            *evaluations += 1;
            let phi = start.objective(&target, &x, dt2, psi) + bodies.inertia(&x, n);
            if let Some(p) = &data.pairs {
                let touching = p.touching(&x);
                system.hold_pairs(self.sheet, &touching, || p.nearly_touching(&x))?;
            }
            let modified =
                system.assemble(data, start, &target, &x, &force, dt2, near_slack, &mut rhs);
            let (delta, body_delta, body_rhs) = if bodies.is_empty() {
                let mut delta = rhs.clone();
                system.solve(self.sheet, dt, &mut delta)?;
                (delta, Vec::new(), Vec::new())
            } else {
                bodies.schur_solve(data, self.sheet, dt, system, &x, &force, &rhs)?
            };
            // gᵀδ (< 0: a descent direction).
            let descent: f64 = -rhs.iter().zip(&delta).map(|(r, d)| r * d).sum::<f64>()
                - body_rhs
                    .iter()
                    .zip(&body_delta)
                    .map(|(r, d): (&DVec3, &DVec3)| r.dot(*d))
                    .sum::<f64>();
            // Converged when the full Newton step is below the tolerance
            // (it measures the distance to the solution; a step the line
            // search shortened does not).
            let newton_step = body_delta
                .iter()
                .fold(delta.iter().fold(0.0f64, |m, d| m.max(d.abs())), |m, d| {
                    m.max(d.abs().max_element())
                });
            if newton_step < 1e3 * tolerance {
                near_slack = false;
            }
            if newton_step < tolerance && !modified {
                for (i, xi) in x.iter_mut().enumerate() {
                    if let Some(step) = system.node_step(i, &delta) {
                        *xi += step;
                    }
                }
                for (j, d) in body_delta.iter().enumerate() {
                    x[n + j] += *d;
                }
                converged = true;
                continue;
            }
            let step_of = |i: usize| {
                if i >= n {
                    body_delta.get(i - n).copied()
                } else {
                    system.node_step(i, &delta)
                }
            };
            let mut top = data
                .barrier
                .as_ref()
                .map_or(1.0, |p| p.longest_step(&x, step_of));
            if let Some(p) = &data.pairs {
                p.set_line(&x, step_of);
                top = top.min(p.longest_step(&x, step_of));
            }
            let line = Line {
                system,
                data,
                start,
                target: &target,
                x: &x,
                delta: &delta,
                dt2,
                bodies: &bodies,
                body_delta: &body_delta,
            };
            let alpha = line.search(descent, phi, top, &mut trial, &mut force, evaluations);
            if alpha < 0.5 && newton_step > 1e3 * tolerance {
                near_slack = true;
            }
            std::mem::swap(&mut x, &mut trial);
            if !x.iter().all(|p| p.is_finite()) {
                return Err(self.unstable("backward Euler's Newton iterate is not finite".into()));
            }
        }
        Ok(converged.then_some((x, iterations)))
    }

    /// Where Newton starts: `warm`, or else the inertial move (the implicit
    /// bodies where they are: where their start velocity would take them,
    /// the nodes in their way would start deep inside), a node whose move
    /// would carry it through a body or another part of the sheet where it
    /// was, none inside a body; the sheet's own pairs near there made the
    /// line in hand.
    fn first_iterate(&self, bodies: &Bodies, warm: Option<Vec<DVec3>>) -> Vec<DVec3> {
        let (start, data) = (self.start, self.data);
        let n = start.x0.len();
        let x = warm.unwrap_or_else(|| {
            let mut x = start.inertial_move(self.dt);
            x.extend(bodies.starts.iter().flatten().copied());
            if let Some(p) = &data.barrier {
                p.start_outside(&start.x0, &mut x);
            }
            if let Some(p) = &data.pairs {
                p.start_clear(&mut x[..n]);
                // (a node put back where it was may be inside a body that
                // moves onto it: out of it again)
                if let Some(b) = &data.barrier {
                    b.start_outside(&start.x0, &mut x);
                }
            }
            x
        });
        if let Some(p) = &data.pairs {
            p.set_line(&x, |_| None);
        }
        x
    }

    /// The error of a step that cannot go on, naming `quantity`.
    pub(super) fn unstable(&self, quantity: String) -> MailleError {
        MailleError::Unstable {
            time: self.sheet.time(),
            step: self.sheet.totals().steps,
            dt: self.dt,
            quantity,
        }
    }
}
