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

/// The plastic strain after a step `dt` (s) of the flow rule at squared
/// stretch `stretch_sq` and yield stress `yield_stress` (Pa), starting from
/// `plastic_strain`. Returns the input unchanged when `σ ≤ σy`.
#[inline]
pub fn mseis_zohdi2011_update(
    youngs_modulus: f64,
    flow_rate: f64,
    yield_stress: f64,
    stretch_sq: f64,
    plastic_strain: f64,
    dt: f64,
) -> f64 {
    let strain = 0.5 * (stretch_sq - 1.0);
    let pk2 = youngs_modulus * (strain - plastic_strain);
    // σ > σy  ⇔  λ²·S² > σy²  (S > 0): no square root on the elastic path.
    if pk2 <= 0.0 || stretch_sq * pk2 * pk2 <= yield_stress * yield_stress {
        return plastic_strain;
    }
    let stretch = stretch_sq.sqrt();
    let rate = flow_rate * stretch * youngs_modulus / yield_stress;
    let saturation = strain - yield_stress / (stretch * youngs_modulus);
    saturation + (plastic_strain - saturation) * (-rate * dt).exp()
}

/// The plastic strain rate `dEp/dt` (1/s) of the flow rule at the given state;
/// zero when `σ ≤ σy`.
#[inline]
pub fn plastic_strain_rate(
    youngs_modulus: f64,
    flow_rate: f64,
    yield_stress: f64,
    stretch_sq: f64,
    plastic_strain: f64,
) -> f64 {
    let strain = 0.5 * (stretch_sq - 1.0);
    let sigma = stretch_sq.sqrt() * youngs_modulus * (strain - plastic_strain).max(0.0);
    if sigma > yield_stress {
        flow_rate * (sigma / yield_stress - 1.0)
    } else {
        0.0
    }
}
