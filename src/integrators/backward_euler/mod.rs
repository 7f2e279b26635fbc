//! Backward Euler for large steps: a sheet at a rigid-body engine's time
//! scale (1/60–1/240 s), far past the explicit step's stability limit.
//!
//! One step of `Δt` minimises the step's incremental potential over the
//! free nodes' end positions `x` (Baraff–Witkin; Martin et al. 2011):
//!
//! ```text
//! Φ(x) = Σ_i ½·m_i·|x_i − x̂_i|² + Δt²·Σ_links ψ(x)     x̂ = xⁿ + Δt·vⁿ + Δt²·g
//! ∇Φ   = M·(x − x̂) − Δt²·f(x)                            (f: the links' forces)
//! ∇²Φ  = M + Δt²·K(x)
//! vⁿ⁺¹ = (xⁿ⁺¹ − xⁿ)/Δt
//! ```
//!
//! whose stationary point is backward Euler, `M·(vⁿ⁺¹ − vⁿ) = Δt·(f(xⁿ⁺¹) +
//! M·g)`. The link's energy `ψ = A0·L0·½𝔼(E − Ep)²` (zero when slack) is
//! taken at the step's start plastic strain; its stiffness is
//!
//! ```text
//! K_link = k·n⊗n + (T/ℓ)·(I − n⊗n)     k = (A0/L0)·(𝔼λ² + S) along the link,  T/ℓ = (A0/L0)·S across
//! ```
//!
//! (Green–Lagrange; `k = A0𝔼/L0`, `T/ℓ = A0·S/ℓ` for the Hookean link),
//! positive semi-definite while the link is taut and zero when slack, so
//! `M + Δt²K` is positive definite and Newton's direction always descends.
//! Each Newton step is solved by a sparse Cholesky factorisation (faer,
//! supernodal, AMD ordering) whose symbolic analysis is done once per
//! sheet (the pattern is the links'); a backtracking line search on `Φ`
//! guarantees decrease across the tension-only kinks. At 1/60 s the
//! system's condition number is near `(Δt/Δt_crit)² ≈ 10¹⁰` for the
//! paper's aluminium: a direct factorisation does not mind, an iterative
//! solver would.
//!
//! Contact is inside `Φ`: IPC's barrier `κ·b(d)` on each near node's
//! distance `d` to each body, at its end pose or, for a dynamic body, at
//! its own unknown centre and rotation (`contact.rs`, `bodies.rs`), and a
//! line search cut short of any node reaching a surface; with the sheet's
//! self contact on, the same barrier between its own nodes (`pairs.rs`),
//! so that no iterate takes a node through another part. Then, staggered
//! as the paper staggers its fields: the flow rule, plastic heat and
//! rupture over the step (`Sheet::large_step_links`), and conduction,
//! solved implicitly.
//!
//! Backward Euler dissipates: per step exactly
//!
//! ```text
//! D = ½·|vⁿ⁺¹ − vⁿ|²_M + Σ_links [ψ(xⁿ) − ψ(xⁿ⁺¹) − ∇ψ(xⁿ⁺¹)·(xⁿ − xⁿ⁺¹)]  ≥ 0
//! ```
//!
//! (the kinetic jump and the links' Bregman divergence), which is booked in
//! the ledger's damping column, so the ledger still closes only if Newton
//! converged. The dissipation removes vibration faster than a period of
//! the step: right for a drape or a sheet at rest, wrong for an impact,
//! which the explicit step is for.

// The assembly walks parallel arrays (nodes, their unknowns, slots) by index.
#![allow(clippy::needless_range_loop)]

mod bodies;
mod booking;
mod contact;
mod line_search;
mod links;
mod newton;
mod pairs;
mod rupture;
mod start;
mod step_control;
mod system;

pub use super::large_step_settings::BackwardEulerSettings;
use super::{Integrator, StepReport};
use crate::contact::{ContactBody, ContactReport};
use crate::error::{MailleError, Result};
use crate::sheet::Sheet;
use booking::{StepEnergies, push_bodies};
use links::LinkData;
use start::Start;
use system::System;

/// The backward Euler integrator for large steps (see the module's docs).
pub struct BackwardEuler {
    settings: BackwardEulerSettings,
    system: Option<System>,
    /// The step the next one tries, s.
    next_step: f64,
    /// Steps in a row that converged easily at `next_step`.
    easy: u32,
}

impl BackwardEuler {
    /// A backward Euler integrator with `settings`.
    pub fn new(settings: BackwardEulerSettings) -> Self {
        Self {
            next_step: settings.max_step,
            easy: 0,
            settings,
            system: None,
        }
    }
}

impl Integrator for BackwardEuler {
    fn name(&self) -> &'static str {
        "backward-euler"
    }

    fn preferred_step(&self, _sheet: &Sheet) -> f64 {
        self.settings.max_step
    }

    fn memory(&self) -> super::IntegratorMemory {
        super::IntegratorMemory {
            next_dt: Some(self.next_step),
            ..Default::default()
        }
    }

    fn restore_memory(&mut self, memory: super::IntegratorMemory) {
        if let Some(dt) = memory.next_dt {
            self.next_step = dt;
        }
    }

    /// ```text
    /// system (once per sheet) → start → cut_to_rupture: [solve_step: [Barrier::near → PairBarrier::of
    ///   → Newton: hold_pairs → assemble → solve → set_line → longest_step → line search] → first_rupture]
    ///   → control_next_step → StepEnergies → push_bodies → nodes ← x, v → booking → large_step_links → clock
    /// ```
    fn step(
        &mut self,
        sheet: &mut Sheet,
        bodies: &mut [ContactBody],
        dt_max: f64,
    ) -> Result<StepReport> {
        let dt = dt_max.min(self.settings.max_step);
        sheet.begin_step();
        if !self.system.as_ref().is_some_and(|s| s.fits(sheet)) {
            self.system = Some(System::new(sheet)?);
        }
        let system = self.system.as_mut().expect("built above");
        let start = Start::of(sheet);
        let mut data = LinkData::of(sheet);
        let solved = rupture::cut_to_rupture(
            &self.settings,
            system,
            sheet,
            bodies,
            &start,
            &mut data,
            dt.min(self.next_step),
        )?;
        self.control_next_step(&solved);
        let energies = StepEnergies::of(&data, &start, &solved.x, solved.dt);
        let pair_gap = data.pairs.as_ref().and_then(|p| p.closest_gap(&solved.x));
        drop(data);
        if let Some(gap) = pair_gap {
            sheet.lower_contact_gap(gap);
        }
        let took = push_bodies(
            bodies,
            &energies.pushes,
            energies.normal_pushes,
            &energies.body_velocities,
        );
        booking::set_nodes(sheet, &solved.x, &energies.v1);
        sheet.book_numerical_dissipation(
            energies.kinetic_jump + energies.bregman + took.work_on_sheet,
        );
        sheet.book_contact_hold(
            energies.barrier_change + energies.friction_work
                - took.work_on_sheet
                - took.body_change,
            took.nodes_in_contact,
        );
        check_no_throw(sheet, &start, &energies, &took, solved.dt)?;
        let pass = sheet.large_step_links(solved.dt);
        // The supports held their nodes against the end forces.
        sheet.book_large_step(energies.gravity_work, solved.dt, &start.v0);
        sheet.advance_clock(solved.dt);
        Ok(StepReport {
            dt: solved.dt,
            force_evaluations: solved.force_evaluations,
            ruptures: pass.ruptures as u32,
            iterations: solved.iterations,
            staggered_passes: 1,
            rejected: solved.rejected,
            contact: ContactReport {
                nodes_in_contact: took.nodes_in_contact,
                ..Default::default()
            },
        })
    }
}

/// The energy a large step's contact may create, relative to the energy in
/// play, before the step fails. The staggered split's `|J|²/2M` (a body's
/// velocity lags its impulse by the step) is known and shows in the
/// contact column (README, "Large steps": 5 % of the energy in play for the
/// paper's sphere resting on a 15² sheet at 0.5 ms); past all the energy
/// in play it is a body thrown (issue 24's 0.5 kg box leaves a 21² sheet
/// at +15.4 m/s with 340 times what was in play), not an error to live
/// with.
const ENERGY_GAIN_LIMIT: f64 = 1.0;

/// Fails the step if its contact threw a body: the energy the bodies gave
/// the sheet (`W`) plus their own kinetic energy's change, which a capture
/// keeps at or below zero (the bodies lose at least what they give), above
/// [`ENERGY_GAIN_LIMIT`] times the energy in play (the bodies' and the
/// sheet's kinetic energy, `|W|`, the barrier's and gravity's work). A
/// dynamic body pressed into the sheet over a long step takes the
/// barrier's impulse after the step and is thrown.
fn check_no_throw(
    sheet: &Sheet,
    start: &Start,
    energies: &StepEnergies,
    took: &booking::BodiesTook,
    dt: f64,
) -> Result<()> {
    let created = took.work_on_sheet + took.prescribed_change;
    if created <= 0.0 {
        return Ok(());
    }
    let kinetic: f64 = start
        .v0
        .iter()
        .zip(&start.mass)
        .map(|(v, m)| 0.5 * m * v.length_squared())
        .sum();
    let scale = took.body_energy
        + kinetic
        + took.work_on_sheet.abs()
        + energies.barrier_change.abs()
        + energies.gravity_work.abs();
    if created <= ENERGY_GAIN_LIMIT * scale {
        return Ok(());
    }
    let (at, speed) = took
        .fastest_change
        .map_or((glam::DVec3::ZERO, 0.0), |(_, c, dv)| (c, dv));
    Err(MailleError::LargeStepThrewBody {
        time: sheet.time(),
        step: sheet.totals().steps,
        dt,
        energy: created,
        body: format!("a body at {}", crate::error::shown_vector(at)),
        body_at: at,
        speed,
    })
}
