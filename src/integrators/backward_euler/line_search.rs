//! The line search on `Φ` along a Newton step `δ`.
//!
//! `Φ` is convex (inertia plus taut links' energies, each convex in its
//! end positions), so `φ'(α) = ∇Φ(x + αδ)·δ` grows with `α`: the full step
//! is taken when it still descends, else the root of `φ'` in `(0, 1)` is
//! found by safeguarded secant (Illinois) steps to `|φ'| ≤ ¼|φ'(0)|`. A
//! plain backtracking search crawls here: from a slack sheet the Newton
//! step is free fall, which overshoots by far. Then never an increase of
//! `Φ` (Armijo), whatever the slope said.

use super::bodies::Bodies;
use super::links::LinkData;
use super::start::Start;
use super::system::System;
use glam::DVec3;

/// One Newton step's line: from `x` along `delta`.
pub(super) struct Line<'a> {
    pub(super) system: &'a System,
    pub(super) data: &'a LinkData<'a>,
    pub(super) start: &'a Start,
    pub(super) target: &'a [DVec3],
    pub(super) x: &'a [DVec3],
    pub(super) delta: &'a [f64],
    /// Δt², s².
    pub(super) dt2: f64,
    /// The implicit bodies (their centres of mass after the nodes in `x`)
    /// and their step.
    pub(super) bodies: &'a Bodies<'a>,
    pub(super) body_delta: &'a [DVec3],
}

impl Line<'_> {
    /// `φ'(α)`, with `trial = x + αδ` and the forces `f` there.
    fn slope_at(&self, alpha: f64, trial: &mut [DVec3], f: &mut [DVec3]) -> f64 {
        let (x, mass, target) = (self.x, &self.start.mass, self.target);
        let n = target.len();
        for i in 0..n {
            trial[i] = match self.system.node_step(i, self.delta) {
                None => x[i],
                Some(step) => x[i] + alpha * step,
            };
        }
        for (j, d) in self.body_delta.iter().enumerate() {
            trial[n + j] = x[n + j] + alpha * *d;
        }
        self.data.energy_and_forces(trial, f, true);
        let mut slope = 0.0;
        for i in 0..n {
            let Some(step) = self.system.node_step(i, self.delta) else {
                continue;
            };
            let grad = mass[i] * (trial[i] - target[i]) - self.dt2 * f[i];
            slope += grad.dot(step);
        }
        for (j, d) in self.body_delta.chunks(2).enumerate() {
            let grad = self.bodies.gradient(j, trial, f, self.dt2, n);
            slope += grad[0].dot(d[0]) + grad[1].dot(d[1]);
        }
        slope
    }

    /// The step length `α ≤ top` (module docs) from `φ(0) = phi` and
    /// `φ'(0) = descent`; leaves `trial = x + αδ`. Counts the force and
    /// energy evaluations in `evaluations`.
    pub(super) fn search(
        &self,
        descent: f64,
        phi: f64,
        top: f64,
        trial: &mut [DVec3],
        force: &mut [DVec3],
        evaluations: &mut u32,
    ) -> f64 {
        let mut alpha = top;
        let slope_one = self.slope_at(top, trial, force);
        *evaluations += 1;
        if slope_one > 0.25 * descent.abs() * top {
            alpha = self.illinois(descent, top, slope_one, trial, force, evaluations);
        }
        for _ in 0..40 {
            let phi_trial =
                self.start
                    .objective(self.target, trial, self.dt2, self.data.energy(trial, true))
                    + self.bodies.inertia(trial, self.target.len());
            *evaluations += 1;
            if phi_trial <= phi + 1e-4 * alpha * descent {
                break;
            }
            alpha *= 0.5;
            self.slope_at(alpha, trial, force);
        }
        alpha
    }

    /// The root of `φ'` in `(0, top)` by safeguarded secant steps, given
    /// `φ'(0) = descent < 0` and `φ'(top) = slope_top > 0`.
    fn illinois(
        &self,
        descent: f64,
        top: f64,
        slope_top: f64,
        trial: &mut [DVec3],
        force: &mut [DVec3],
        evaluations: &mut u32,
    ) -> f64 {
        let mut alpha = top;
        let (mut lo, mut d_lo) = (0.0f64, descent);
        let (mut hi, mut d_hi) = (top, slope_top);
        let mut side = 0i8;
        for _ in 0..60 {
            let mut a = lo - d_lo * (hi - lo) / (d_hi - d_lo);
            let width = hi - lo;
            a = a.clamp(lo + 1e-3 * width, hi - 1e-3 * width);
            let d = self.slope_at(a, trial, force);
            *evaluations += 1;
            alpha = a;
            if d.abs() <= 0.25 * descent.abs() {
                break;
            }
            if d < 0.0 {
                lo = a;
                d_lo = d;
                if side == -1 {
                    d_hi *= 0.5;
                }
                side = -1;
            } else {
                hi = a;
                d_hi = d;
                if side == 1 {
                    d_lo *= 0.5;
                }
                side = 1;
            }
        }
        alpha
    }
}
