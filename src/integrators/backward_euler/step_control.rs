//! Step control: a Newton iteration that does not converge within
//! `max_iterations` halves the step (a slack sheet's first step under
//! gravity is the hard one: the membrane stiffens as the cube of its
//! sag); a converged one lets the next step grow back.

use super::contact::Barrier;
use super::links::LinkData;
use super::newton::Attempt;
use super::pairs::PairBarrier;
use super::start::Start;
use super::system::System;
use super::{BackwardEuler, BackwardEulerSettings};
use crate::contact::ContactBody;
use crate::error::Result;
use crate::sheet::Sheet;
use glam::DVec3;

/// Steps in a row that must converge easily (in half the iterations)
/// before the next step doubles back towards `max_step`: retrying the
/// step that just failed at every step would waste a failed Newton solve
/// each time.
const GROW_AFTER: u32 = 4;

/// Times a step is solved again with friction's normal forces taken at
/// its solution (IPC's lagged iterations).
const FRICTION_UPDATES: u32 = 3;

/// A step Newton solved.
pub(super) struct Solved {
    /// The end positions, m.
    pub(super) x: Vec<DVec3>,
    /// The step taken, s.
    pub(super) dt: f64,
    /// Newton iterations of the attempt that converged.
    pub(super) iterations: u32,
    /// Attempts that did not converge (each halved the step).
    pub(super) rejected: u32,
    /// Force and energy evaluations over all attempts.
    pub(super) force_evaluations: u32,
}

/// Attempts from `dt`, halving it until Newton converges; leaves the
/// converged attempt's penalty in `data`. Refused below `min_step`.
pub(super) fn solve_step<'a>(
    settings: &BackwardEulerSettings,
    system: &mut System,
    sheet: &'a Sheet,
    bodies: &'a [ContactBody],
    start: &Start,
    data: &mut LinkData<'a>,
    mut dt: f64,
) -> Result<Solved> {
    let shortest = data.shortest();
    let gap = settings
        .contact_gap
        .unwrap_or_else(|| automatic_gap(start, shortest));
    let tolerance = settings.tolerance * shortest.min(1.0);
    let mut rejected = 0;
    let mut force_evaluations = 0;
    loop {
        data.barrier = Barrier::near(bodies, start, dt, shortest, gap);
        let links = sheet.self_contact_links().map(|l| (l, data.intact));
        data.pairs = PairBarrier::of(sheet.self_contact_grid(), links, start, dt, gap);
        // (a macro: the attempt borrows `data`, which friction's updates
        // change between attempts)
        macro_rules! attempt {
            () => {
                Attempt {
                    sheet,
                    data: &*data,
                    start,
                    dt,
                    tolerance,
                    max_iterations: settings.max_iterations,
                }
            };
        }
        let mut solved = attempt!().newton(system, &mut force_evaluations, None)?;
        // IPC's lagged friction: its normal forces again at the solution,
        // and the step solved again from there while they change by more
        // than a percent of the largest.
        for _ in 0..FRICTION_UPDATES {
            let (Some((x, iterations)), Some(p)) = (&solved, data.barrier.as_mut()) else {
                break;
            };
            if !p.update_slips(x, 0.01) {
                break;
            }
            let (warm, before) = (x.clone(), *iterations);
            solved = attempt!()
                .newton(system, &mut force_evaluations, Some(warm))?
                .map(|(x, more)| (x, before + more));
        }
        if let Some((x, iterations)) = solved {
            return Ok(Solved {
                x,
                dt,
                iterations,
                rejected,
                force_evaluations,
            });
        }
        rejected += 1;
        dt *= 0.5;
        if dt < settings.min_step {
            return Err(attempt!().unstable(format!(
                "backward Euler's Newton iteration did not converge in {} iterations \
                 even at a step of {:.3e} s (integrator.min_step)",
                settings.max_iterations, settings.min_step
            )));
        }
    }
}

/// The barrier's gap `d̂` when the settings leave it open: IPC's 10⁻³ of
/// the sheet's bounding-box diagonal at the step's start, at most a tenth
/// of the shortest link `shortest` (m).
fn automatic_gap(start: &Start, shortest: f64) -> f64 {
    let (lo, hi) = start.x0.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    (1e-3 * (hi - lo).length()).min(0.1 * shortest)
}

impl BackwardEuler {
    /// The step the next one tries after `solved`: the same while steps
    /// are hard, double after [`GROW_AFTER`] easy ones.
    pub(super) fn control_next_step(&mut self, solved: &Solved) {
        let dt = solved.dt;
        if solved.rejected > 0 || solved.iterations > self.settings.max_iterations / 2 {
            self.easy = 0;
            self.next_step = dt;
        } else {
            self.easy += 1;
            if self.easy >= GROW_AFTER {
                self.easy = 0;
                self.next_step = (2.0 * dt).min(self.settings.max_step);
            } else {
                self.next_step = self.next_step.max(dt);
            }
        }
    }
}
