//! Overstress viscoplastic flow with thermal softening, after Mseis & Zohdi
//! (2011), MODEL.md §2.
//!
//! ```text
//! σy(θ)   = σy0 + d·(1 − θ/θ0)
//! dEp/dt  = 0                   if σ ≤ σy
//! dEp/dt  = a·(σ/σy − 1)        if σ > σy,    σ = λ·𝔼·(E − Ep)
//! ```
//!
//! At a frozen stretch λ (strain E) and temperature, the flow rule is the
//! linear ODE `dEp/dt = −r·(Ep − Ep∞)` with
//!
//! ```text
//! r   = a·λ·𝔼/σy                the relaxation rate, 1/s
//! Ep∞ = E − σy/(λ·𝔼)            the plastic strain at which σ = σy
//! ```
//!
//! (with λ replaced by 1 for the Hookean link).
//!
//! whose solution `Ep(t) = Ep∞ + (Ep(0) − Ep∞)·exp(−r·t)` is exact for any
//! step. [`mseis_zohdi2011_update`] advances the plastic strain by it, with λ
//! and E taken at the middle of the step: second order when the stretch
//! varies, exact when it does not, and unconditionally stable however stiff
//! the relaxation (`r·Δt` up to any size). The overstress decays towards σy
//! and never crosses it, so the update never flows backwards.

/// Yield stress at temperature `theta` (K): `σy0 + d·(1 − θ/θ0)`, Pa,
/// floored at 1 Pa so that a runaway temperature cannot divide by zero (the
/// run's instability check reports such a temperature first).
#[inline(always)]
pub fn yield_stress(initial_yield: f64, softening: f64, theta: f64, theta0: f64) -> f64 {
    (initial_yield + softening * (1.0 - theta / theta0)).max(1.0)
}

/// The plastic strain after a step `dt` (s) of the flow rule at frozen
/// strain `strain` (either law's measure), Cauchy-stress factor `κ` (`λ` for
/// Green–Lagrange, 1 for Hookean: `σ = κ·𝔼·(strain − Ep)`) and yield stress
/// `yield_stress` (Pa), starting from `plastic_strain`. Returns the input
/// unchanged when `σ ≤ σy`.
#[inline]
pub fn mseis_zohdi2011_update(
    youngs_modulus: f64,
    flow_rate: f64,
    yield_stress: f64,
    strain: f64,
    cauchy_factor: f64,
    plastic_strain: f64,
    dt: f64,
) -> f64 {
    let stress = youngs_modulus * (strain - plastic_strain);
    if stress <= 0.0 || cauchy_factor * stress <= yield_stress {
        return plastic_strain;
    }
    let rate = flow_rate * cauchy_factor * youngs_modulus / yield_stress;
    let saturation = strain - yield_stress / (cauchy_factor * youngs_modulus);
    saturation + (plastic_strain - saturation) * (-rate * dt).exp()
}

/// The plastic strain rate `dEp/dt` (1/s) of the flow rule at the given
/// state (arguments as [`mseis_zohdi2011_update`]); zero when `σ ≤ σy`.
#[inline]
pub fn plastic_strain_rate(
    youngs_modulus: f64,
    flow_rate: f64,
    yield_stress: f64,
    strain: f64,
    cauchy_factor: f64,
    plastic_strain: f64,
) -> f64 {
    let sigma = cauchy_factor * youngs_modulus * (strain - plastic_strain).max(0.0);
    if sigma > yield_stress {
        flow_rate * (sigma / yield_stress - 1.0)
    } else {
        0.0
    }
}
