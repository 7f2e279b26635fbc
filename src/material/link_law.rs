//! The tension-only Green–Lagrange link (MODEL.md §2).
//!
//! With `ℓ = |x_b − x_a|` the current length and `L0` the reference length:
//!
//! ```text
//! λ = ℓ / L0                    stretch
//! E = (λ² − 1) / 2              Green–Lagrange strain
//! S = 𝔼 · max(E − Ep, 0)        second Piola–Kirchhoff stress (relaxed: no compression)
//! σ = λ · S                     Cauchy stress (current area stays A0)
//! f = A0 · λ · S                axial force on each end node
//! W = ½ 𝔼 (E − Ep)²             stored energy per reference volume (E > Ep; else 0)
//! ```
//!
//! `f = ∂(W·V0)/∂ℓ` with `V0 = A0·L0`, so forces and energy agree. The force
//! vector on node `a` is `f·(x_b − x_a)/ℓ = (A0·S/L0)·(x_b − x_a)`: no square
//! root is needed to apply it.

/// Green–Lagrange strain `E = (λ² − 1)/2` from the squared stretch `λ²`.
#[inline(always)]
pub fn green_lagrange_strain(stretch_sq: f64) -> f64 {
    0.5 * (stretch_sq - 1.0)
}

/// Second Piola–Kirchhoff stress `S = 𝔼·max(E − Ep, 0)`, Pa.
#[inline(always)]
pub fn pk2_stress(youngs_modulus: f64, strain: f64, plastic_strain: f64) -> f64 {
    youngs_modulus * (strain - plastic_strain).max(0.0)
}

/// Cauchy stress `σ = λ·S`, Pa.
#[inline(always)]
pub fn cauchy_stress(stretch: f64, pk2: f64) -> f64 {
    stretch * pk2
}

/// Axial link force `f = A0·λ·S`, N (tension positive).
#[inline(always)]
pub fn link_force(area: f64, stretch: f64, pk2: f64) -> f64 {
    area * stretch * pk2
}

/// Stored elastic energy per reference volume `W = ½𝔼(E − Ep)²` when
/// `E > Ep`, zero otherwise, J/m³.
#[inline(always)]
pub fn stored_energy_density(youngs_modulus: f64, strain: f64, plastic_strain: f64) -> f64 {
    let e = (strain - plastic_strain).max(0.0);
    0.5 * youngs_modulus * e * e
}

/// Axial tangent stiffness `df/dℓ = (A0/L0)·(𝔼λ² + S)`, N/m, for a link in
/// tension. A stretched link is stiffer than at rest (`𝔼·A0/L0`).
#[inline(always)]
pub fn tangent_stiffness(
    area_over_length: f64,
    youngs_modulus: f64,
    stretch_sq: f64,
    pk2: f64,
) -> f64 {
    area_over_length * (youngs_modulus * stretch_sq + pk2)
}
