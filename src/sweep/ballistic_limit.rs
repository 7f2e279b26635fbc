//! The ballistic limit of a scenario's first projectile: bracketing and
//! bisection on its speed, then the Lambert–Jonas fit of the residual
//! velocities above it,
//!
//! ```text
//! v_r = a·(v_s^p − v_bl^p)^(1/p)     v_s > v_bl,   v_r = 0 below
//! ```
//!
//! A run counts as *through* when its outcome is `perforated` or
//! `torn_off`, and not through when `stopped`. A run that reaches its
//! end time with the projectile still moving forward, pushing the sheet,
//! is undecided: it is run again with the end time doubled, up to
//! [`MAX_DOUBLINGS`] times (the paper's 150 µs window would otherwise make
//! the "limit" the speed that perforates within 150 µs: 148.8 m/s for the
//! paper's fixed-edge sheet, where runs at 137–148 m/s still moved at
//! 6–16 m/s when their time ran out). Still undecided after that, or
//! caught and at rest, it counts as not through.

use crate::error::{MailleError, Result};
use crate::scenario::Scenario;
use crate::simulation::{Outcome, Simulation, Summary};
use serde::Serialize;
use std::sync::atomic::AtomicBool;

/// Whether a run's projectile went through.
pub fn through(summary: &Summary) -> bool {
    matches!(
        summary.outcome,
        Some(Outcome::Perforated) | Some(Outcome::TornOff)
    )
}

/// One run of a ballistic-limit search.
#[derive(Clone, Debug, Serialize)]
pub struct LimitRun {
    /// Impact speed, m/s.
    pub speed_m_s: f64,
    /// Whether it went through.
    pub through: bool,
    /// The outcome's label.
    pub outcome: String,
    /// The projectile's final speed along its flight, m/s.
    pub residual_m_s: f64,
    /// Simulated time the decision took (the end time, doubled while
    /// undecided), s.
    pub end_time_s: f64,
    /// Wall time, s.
    pub wall_time_s: f64,
}

/// A Lambert–Jonas fit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LambertJonas {
    /// The fit's ballistic limit, m/s.
    pub v_bl_m_s: f64,
    /// `a`, dimensionless.
    pub a: f64,
    /// `p`, dimensionless.
    pub p: f64,
    /// Root-mean-square residual of the fit, m/s.
    pub rms_m_s: f64,
}

impl LambertJonas {
    /// The residual velocity the fit gives at `v` (m/s).
    pub fn residual(&self, v: f64) -> f64 {
        if v <= self.v_bl_m_s {
            0.0
        } else {
            self.a * (v.powf(self.p) - self.v_bl_m_s.powf(self.p)).powf(1.0 / self.p)
        }
    }
}

/// Fits `v_r = a·(v^p − v_bl^p)^(1/p)` to `points` `(v_s, v_r)` (m/s, all
/// through): `p` on a grid of 0.005 in [1, 6], `v_bl` on a grid of 400
/// values from 0.5 to 1 of the slowest point's speed, `a` in closed form
/// (least squares for the other two fixed); the best then refined on grids
/// 20 times finer about it. `None` for fewer than three points.
pub fn fit_lambert_jonas(points: &[(f64, f64)]) -> Option<LambertJonas> {
    if points.len() < 3 {
        return None;
    }
    let slowest = points.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
    let eval = |v_bl: f64, p: f64| -> Option<LambertJonas> {
        let f: Vec<f64> = points
            .iter()
            .map(|&(v, _)| (v.powf(p) - v_bl.powf(p)).max(0.0).powf(1.0 / p))
            .collect();
        let ff: f64 = f.iter().map(|x| x * x).sum();
        if ff <= 0.0 {
            return None;
        }
        let a = f.iter().zip(points).map(|(x, &(_, r))| x * r).sum::<f64>() / ff;
        let ss: f64 = f
            .iter()
            .zip(points)
            .map(|(x, &(_, r))| (a * x - r).powi(2))
            .sum();
        Some(LambertJonas {
            v_bl_m_s: v_bl,
            a,
            p,
            rms_m_s: (ss / points.len() as f64).sqrt(),
        })
    };
    let search = |v_lo: f64, v_hi: f64, p_lo: f64, p_hi: f64, n_v: usize, n_p: usize| {
        let mut best: Option<LambertJonas> = None;
        for i in 0..=n_v {
            let v_bl = v_lo + (v_hi - v_lo) * i as f64 / n_v as f64;
            if v_bl >= slowest {
                continue;
            }
            for j in 0..=n_p {
                let p = p_lo + (p_hi - p_lo) * j as f64 / n_p as f64;
                if let Some(f) = eval(v_bl, p)
                    && best.is_none_or(|b| f.rms_m_s < b.rms_m_s)
                {
                    best = Some(f);
                }
            }
        }
        best
    };
    let coarse = search(0.5 * slowest, slowest, 1.0, 6.0, 400, 1000)?;
    let dv = 0.5 * slowest / 400.0;
    let fine = search(
        coarse.v_bl_m_s - dv,
        (coarse.v_bl_m_s + dv).min(slowest),
        (coarse.p - 0.005).max(1.0),
        coarse.p + 0.005,
        40,
        40,
    )?;
    Some(if fine.rms_m_s <= coarse.rms_m_s {
        fine
    } else {
        coarse
    })
}

/// What [`ballistic_limit`] found.
#[derive(Clone, Debug, Serialize)]
pub struct BallisticLimit {
    /// The bisection's limit (the middle of its last bracket), m/s.
    pub v50_m_s: f64,
    /// The last bracket: the fastest speed not through, the slowest through, m/s.
    pub bracket_m_s: (f64, f64),
    /// The resolution asked, m/s.
    pub resolution_m_s: f64,
    /// Every run, in order: the bracket's ends, the bisection, the fit's sweep.
    pub runs: Vec<LimitRun>,
    /// The Lambert–Jonas fit over the runs that went through.
    pub fit: Option<LambertJonas>,
    /// Wall time of all the runs, s.
    pub wall_time_s: f64,
    /// The search was stopped (`stop` raised) before it ended: the bracket
    /// and runs are those finished so far, and `v50_m_s` the middle of
    /// that bracket (`NaN` before both ends were run).
    pub interrupted: bool,
}

/// The most runs [`ballistic_limit`] takes for its fit.
pub const MAX_FIT_POINTS: usize = 100;

/// The finest resolution [`ballistic_limit`] takes, as a fraction of
/// `to`: about 4500 times the spacing of `f64` there, so the bisection
/// always narrows, in at most 60 runs for any bracket.
pub const MIN_RELATIVE_RESOLUTION: f64 = 1e-12;

/// Times a run still undecided at its end is run again with its end time
/// doubled.
pub const MAX_DOUBLINGS: u32 = 3;

/// Runs `base` at its first projectile's `speed` (m/s), again with its
/// end time doubled while it ends undecided (see the module's docs).
///
/// # Errors
/// The run's error; [`MailleError::Interrupted`] if `stop` was raised
/// during it.
pub fn run_at(base: &Scenario, speed: f64, stop: &AtomicBool) -> Result<LimitRun> {
    let mut s = base.clone();
    let mut wall = 0.0;
    for doubling in 0..=MAX_DOUBLINGS {
        let mut r = run_once(&s, speed, stop)?;
        wall += r.wall_time_s;
        r.wall_time_s = wall;
        let undecided = r.outcome == "time_limit" && r.residual_m_s > 0.0;
        if !undecided || doubling == MAX_DOUBLINGS {
            return Ok(r);
        }
        s.end.t_end *= 2.0;
    }
    unreachable!("the loop returns")
}

fn run_once(base: &Scenario, speed: f64, stop: &AtomicBool) -> Result<LimitRun> {
    let mut s = base.clone();
    let Some(p) = s.projectiles.first_mut() else {
        return Err(MailleError::InvalidParameter {
            name: "projectiles".into(),
            value: "none".into(),
            allowed: "a scenario with at least one projectile",
        });
    };
    p.speed = speed;
    let mut out = Simulation::new(&s)?.run_until(stop);
    if let Some(e) = out.failure.take() {
        return Err(e);
    }
    let sum = &out.summary;
    if sum.status == crate::simulation::RunStatus::Interrupted {
        return Err(MailleError::Interrupted {
            time: sum.end_time_s,
            step: sum.steps,
            reason: sum.reason.clone().unwrap_or_default(),
        });
    }
    Ok(LimitRun {
        speed_m_s: speed,
        through: through(sum),
        outcome: sum.outcome.map_or("none".into(), |o| o.label().into()),
        residual_m_s: sum.final_velocity_m_s,
        end_time_s: sum.end_time_s,
        wall_time_s: sum.wall_time_s,
    })
}

/// The ballistic limit of `base`'s first projectile between `from` and `to`
/// (m/s; `from` must not go through, `to` must) by bisection to
/// `resolution` (m/s), then `fit_points` runs evenly spaced strictly
/// between the bracket's upper end and `to` (the run at `to` is in the fit
/// too) for the Lambert–Jonas fit. `on_run` sees every run as it ends.
/// When `stop` is raised, the search ends after the run in flight (which
/// is left out) with what it has, `interrupted` set.
///
/// # Errors
/// [`MailleError::InvalidParameter`] for a bracket that does not hold,
/// bad bounds, a resolution finer than [`MIN_RELATIVE_RESOLUTION`] of
/// `to` or more than [`MAX_FIT_POINTS`] fit points, a scenario with no
/// projectile, or one whose projectile cannot reach the sheet at `to`
/// ([`crate::Warning::NoContact`]); any run's error.
pub fn ballistic_limit(
    base: &Scenario,
    from: f64,
    to: f64,
    resolution: f64,
    fit_points: usize,
    stop: &AtomicBool,
    mut on_run: impl FnMut(&LimitRun),
) -> Result<BallisticLimit> {
    if !(from.is_finite() && to.is_finite() && from > 0.0 && from < to) {
        return Err(MailleError::InvalidParameter {
            name: "--from/--to".into(),
            value: format!("{from} .. {to}"),
            allowed: "finite speeds 0 < from < to, m/s",
        });
    }
    if !(resolution.is_finite() && resolution >= MIN_RELATIVE_RESOLUTION * to) {
        return Err(MailleError::InvalidParameter {
            name: "--resolution".into(),
            value: format!("{resolution:e} m/s"),
            allowed: "a speed of at least 1e-12 × `--to`, m/s (finer cannot be bisected in f64)",
        });
    }
    if fit_points > MAX_FIT_POINTS {
        return Err(MailleError::InvalidParameter {
            name: "--fit-points".into(),
            value: fit_points.to_string(),
            allowed: "0 to 100 runs above the bracket",
        });
    }
    if base.projectiles.is_empty() {
        return Err(MailleError::InvalidParameter {
            name: "projectiles".into(),
            value: "none".into(),
            allowed: "a scenario with at least one projectile",
        });
    }
    let mut fastest = base.clone();
    fastest.projectiles[0].speed = to;
    if Simulation::new(&fastest)?
        .warnings()
        .iter()
        .any(|w| matches!(w, crate::Warning::NoContact { projectile: 0, .. }))
    {
        return Err(MailleError::InvalidParameter {
            name: "projectiles[0]".into(),
            value: format!("its path at {to} m/s"),
            allowed: "a projectile whose path meets the sheet within end.t_end (it flies past: check `aim`, `direction` and `position`)",
        });
    }
    let mut runs = Vec::new();
    let (mut lo, mut hi) = (f64::NAN, f64::NAN);
    let outcome = (|| -> Result<()> {
        let mut go = |v: f64, runs: &mut Vec<LimitRun>| -> Result<bool> {
            let r = run_at(base, v, stop)?;
            on_run(&r);
            let t = r.through;
            runs.push(r);
            Ok(t)
        };
        if go(from, &mut runs)? {
            return Err(MailleError::InvalidParameter {
                name: "--from".into(),
                value: format!("{from} m/s (it went through)"),
                allowed: "a speed the sheet stops: lower it",
            });
        }
        if !go(to, &mut runs)? {
            return Err(MailleError::InvalidParameter {
                name: "--to".into(),
                value: format!("{to} m/s (it did not go through)"),
                allowed: "a speed that goes through: raise it",
            });
        }
        (lo, hi) = (from, to);
        while hi - lo > resolution {
            let mid = 0.5 * (lo + hi);
            if go(mid, &mut runs)? {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        for k in 1..=fit_points {
            let v = hi + (to - hi) * k as f64 / (fit_points + 1) as f64;
            if v > hi && v < to {
                go(v, &mut runs)?;
            }
        }
        Ok(())
    })();
    let interrupted = match outcome {
        Ok(()) => false,
        Err(MailleError::Interrupted { .. }) => true,
        Err(e) => return Err(e),
    };
    let points: Vec<(f64, f64)> = runs
        .iter()
        .filter(|r| r.through)
        .map(|r| (r.speed_m_s, r.residual_m_s.abs()))
        .collect();
    let wall_time_s = runs.iter().map(|r| r.wall_time_s).sum();
    Ok(BallisticLimit {
        v50_m_s: 0.5 * (lo + hi),
        bracket_m_s: (lo, hi),
        resolution_m_s: resolution,
        fit: fit_lambert_jonas(&points),
        runs,
        wall_time_s,
        interrupted,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fit_recovers_a_known_curve() {
        let truth = LambertJonas {
            v_bl_m_s: 420.0,
            a: 0.85,
            p: 2.3,
            rms_m_s: 0.0,
        };
        let points: Vec<(f64, f64)> = (0..8)
            .map(|k| {
                let v = 440.0 + 60.0 * k as f64;
                (v, truth.residual(v))
            })
            .collect();
        let fit = fit_lambert_jonas(&points).unwrap();
        assert!((fit.v_bl_m_s - 420.0).abs() < 1.0, "{fit:?}");
        assert!((fit.a - 0.85).abs() < 0.01, "{fit:?}");
        assert!((fit.p - 2.3).abs() < 0.05, "{fit:?}");
        assert!(fit.rms_m_s < 0.5, "{fit:?}");
    }
}
