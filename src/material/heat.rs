//! Heat of a link (MODEL.md §3).
//!
//! ```text
//! m·c·dθ_i/dt = Σ_I [ ½·S_I·(dEp/dt)_I·V0_I + k·A_I·(θ_j − θ_i)/ℓ_I ]
//! ```
//!
//! Discretely, the plastic heat of a step is the stored energy the plastic
//! increment releases at the link's current geometry,
//! `Q = V0·[W(E, Ep_old) − W(E, Ep_new)]` (half to each end node): the
//! integral of `S·dEp` at fixed `E`, so the material update moves energy from
//! the stored to the heat column of the ledger without creating or losing
//! any. Conduction moves `k·A0·(θ_b − θ_a)/ℓ·Δt` from one end node to the
//! other, so it conserves the sheet's heat exactly.

use super::link_law::stored_energy_density;

/// Plastic heat released by a plastic increment `plastic_strain_old →
/// plastic_strain_new` at fixed strain `strain`, J (both end nodes together).
#[inline(always)]
pub fn plastic_heat(
    youngs_modulus: f64,
    volume: f64,
    strain: f64,
    plastic_strain_old: f64,
    plastic_strain_new: f64,
) -> f64 {
    let (e, d) = (
        strain - plastic_strain_old,
        plastic_strain_new - plastic_strain_old,
    );
    if e >= 0.0 && e >= d {
        plastic_heat_of_increment(volume, youngs_modulus * e, youngs_modulus, d)
    } else {
        volume
            * (stored_energy_density(youngs_modulus, strain, plastic_strain_old)
                - stored_energy_density(youngs_modulus, strain, plastic_strain_new))
    }
}

/// [`plastic_heat`] of an increment `ΔEp` (`increment`) that flows towards
/// the yield stress from the stress `S = 𝔼·(E − Ep) ≥ 0` (`stress`, Pa),
/// without ever passing `E`: `V0·[W(E, Ep) − W(E, Ep + ΔEp)] =
/// V0·(S − ½𝔼·ΔEp)·ΔEp`, J — the difference of the two stored energies
/// written without its cancellation.
#[inline(always)]
pub fn plastic_heat_of_increment(
    volume: f64,
    stress: f64,
    youngs_modulus: f64,
    increment: f64,
) -> f64 {
    volume * ((stress - 0.5 * youngs_modulus * increment) * increment)
}

/// Heat conducted from node `b` to node `a` over `dt` (s) along a link of
/// current length `length` (m) and area `area` (m²), J:
/// `k·A·(θ_b − θ_a)/ℓ·Δt`.
#[inline(always)]
pub fn conducted_heat(
    conductivity: f64,
    area: f64,
    length: f64,
    theta_a: f64,
    theta_b: f64,
    dt: f64,
) -> f64 {
    conductivity * area * (theta_b - theta_a) / length * dt
}
