//! The tension-only link (MODEL.md §2), and a Hookean alternative.
//!
//! The paper's link, [`GreenLagrange`]: with `ℓ = |x_b − x_a|` the current
//! length and `L0` the reference length,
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
//!
//! [`Hookean`] is the linear spring in engineering strain, `e = λ − 1`,
//! `σ = 𝔼·max(e − ep, 0)`, `f = A0·σ`, `W = ½𝔼(e − ep)²`: its energy is
//! quadratic in the length, which makes it the test case of integrators that
//! conserve quadratic invariants. Both laws share the flow rule, written for
//! a Cauchy stress `σ = κ·𝔼·(strain − plastic strain)` with `κ = λ`
//! (Green–Lagrange) or `κ = 1` (Hookean).

use serde::{Deserialize, Serialize};

/// Which link law a material follows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LinkLawKind {
    /// The paper's tension-only Green–Lagrange link (default).
    #[default]
    GreenLagrange,
    /// A tension-only linear spring in engineering strain.
    Hookean,
}

impl LinkLawKind {
    /// The law's strain measure at squared stretch `λ²` (see
    /// [`LinkLaw::strain`]).
    pub fn strain(self, stretch_sq: f64) -> f64 {
        match self {
            Self::GreenLagrange => GreenLagrange::strain(stretch_sq),
            Self::Hookean => Hookean::strain(stretch_sq),
        }
    }

    /// `κ`, the Cauchy stress per unit `S` at strain `strain` (see
    /// [`LinkLaw::cauchy_factor_sq`]).
    pub fn cauchy_factor(self, strain: f64) -> f64 {
        match self {
            Self::GreenLagrange => {
                GreenLagrange::cauchy_factor_sq(GreenLagrange::stretch_sq(strain)).sqrt()
            }
            Self::Hookean => Hookean::cauchy_factor_sq(Hookean::stretch_sq(strain)).sqrt(),
        }
    }
}

/// A tension-only link law, as the link update needs it. All functions take
/// the squared stretch `λ²` and a work-conjugate stress `S = 𝔼·(strain −
/// plastic strain)`, Pa.
pub trait LinkLaw: Copy + Send + Sync + 'static {
    /// The strain measure at squared stretch `λ²`.
    fn strain(stretch_sq: f64) -> f64;
    /// The squared stretch at which the strain is `strain` (inverse of
    /// [`Self::strain`]).
    fn stretch_sq(strain: f64) -> f64;
    /// `κ²`, the square of the Cauchy stress per unit `S`.
    fn cauchy_factor_sq(stretch_sq: f64) -> f64;
    /// The force vector per unit `(A0/L0)·S·(x_b − x_a)`: 1 for
    /// Green–Lagrange, `1/λ` for Hookean.
    fn force_factor(stretch_sq: f64) -> f64;
    /// Axial tangent stiffness per unit `A0/L0`, Pa, at stress `S ≥ 0`.
    fn tangent(youngs_modulus: f64, stretch_sq: f64, stress: f64) -> f64;
}

/// The paper's link: Green–Lagrange strain, PK2 stress.
#[derive(Clone, Copy, Debug, Default)]
pub struct GreenLagrange;

impl LinkLaw for GreenLagrange {
    #[inline(always)]
    fn strain(stretch_sq: f64) -> f64 {
        green_lagrange_strain(stretch_sq)
    }
    #[inline(always)]
    fn stretch_sq(strain: f64) -> f64 {
        2.0 * strain + 1.0
    }
    #[inline(always)]
    fn cauchy_factor_sq(stretch_sq: f64) -> f64 {
        stretch_sq
    }
    #[inline(always)]
    fn force_factor(_stretch_sq: f64) -> f64 {
        1.0
    }
    #[inline(always)]
    fn tangent(youngs_modulus: f64, stretch_sq: f64, stress: f64) -> f64 {
        youngs_modulus * stretch_sq + stress
    }
}

/// A linear spring in engineering strain.
#[derive(Clone, Copy, Debug, Default)]
pub struct Hookean;

impl LinkLaw for Hookean {
    #[inline(always)]
    fn strain(stretch_sq: f64) -> f64 {
        stretch_sq.sqrt() - 1.0
    }
    #[inline(always)]
    fn stretch_sq(strain: f64) -> f64 {
        (1.0 + strain) * (1.0 + strain)
    }
    #[inline(always)]
    fn cauchy_factor_sq(_stretch_sq: f64) -> f64 {
        1.0
    }
    #[inline(always)]
    fn force_factor(stretch_sq: f64) -> f64 {
        1.0 / stretch_sq.sqrt()
    }
    #[inline(always)]
    fn tangent(youngs_modulus: f64, _stretch_sq: f64, stress: f64) -> f64 {
        youngs_modulus + stress
    }
}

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
/// `E > Ep`, zero otherwise, J/m³ (either law, in its own strain).
#[inline(always)]
pub fn stored_energy_density(youngs_modulus: f64, strain: f64, plastic_strain: f64) -> f64 {
    let e = (strain - plastic_strain).max(0.0);
    0.5 * youngs_modulus * e * e
}

/// Axial tangent stiffness `df/dℓ = (A0/L0)·(𝔼λ² + S)`, N/m, of a
/// Green–Lagrange link in tension. A stretched link is stiffer than at rest
/// (`𝔼·A0/L0`).
#[inline(always)]
pub fn tangent_stiffness(
    area_over_length: f64,
    youngs_modulus: f64,
    stretch_sq: f64,
    pk2: f64,
) -> f64 {
    area_over_length * GreenLagrange::tangent(youngs_modulus, stretch_sq, pk2)
}
