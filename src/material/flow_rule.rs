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
/// run's instability check reports such a temperature first). Evaluated as
/// [`Softening`] does.
#[inline(always)]
pub fn yield_stress(initial_yield: f64, softening: f64, theta: f64, theta0: f64) -> f64 {
    Softening::new(initial_yield, softening, theta0).yield_stress(theta)
}

/// The thermal softening of the yield stress, `σy(θ) = σy0 + d·(1 − θ/θ0)`,
/// written as `(σy0 + d) − (d/θ0)·θ` so that a link pass evaluates it
/// with a multiply and a subtract (no division per link).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Softening {
    /// `σy0 + d`, Pa: the line's value at θ = 0.
    pub at_zero: f64,
    /// `d/θ0`, Pa/K.
    pub slope: f64,
}

impl Softening {
    /// The softening of a material with initial yield stress `σy0` (Pa),
    /// softening modulus `d` (Pa) and initial temperature `θ0` (K).
    #[inline(always)]
    pub fn new(initial_yield: f64, softening: f64, theta0: f64) -> Self {
        Self {
            at_zero: initial_yield + softening,
            slope: softening / theta0,
        }
    }

    /// `σy(θ)`, Pa, floored at 1 Pa.
    #[inline(always)]
    pub fn yield_stress(&self, theta: f64) -> f64 {
        (self.at_zero - self.slope * theta).max(1.0)
    }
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
    let flows = stress > 0.0 && cauchy_factor * stress > yield_stress;
    let increment = plastic_strain_increment(
        youngs_modulus,
        flow_rate * dt,
        [yield_stress],
        [stress],
        [cauchy_factor],
    )[0];
    if flows {
        plastic_strain + increment
    } else {
        plastic_strain
    }
}

/// The exact increment of the flow rule over a step, for `M` links at
/// once, written lane by lane so that it compiles to vector instructions
/// (the exponential included). With `S = 𝔼·(E − Ep)` the stress at the
/// frozen strain (`stress`), `σ = κ·S`, `flow_rate_dt = a·Δt` and
///
/// ```text
/// x = a·Δt·κ·𝔼/σy                        (the relaxation over the step)
/// ΔEp = (Ep∞ − Ep)·(1 − e^{−x})          (Ep∞ = E − σy/(κ·𝔼): where σ = σy)
///     = a·Δt·(σ/σy − 1)·(1 − e^{−x})/x   (the same, with one division)
/// ```
///
/// accurate to the last bits of the increment however small `x` is (see
/// [`one_minus_exp_neg_over_x`]). The caller decides which lanes flow
/// (`σ > σy`); for the others the result is meaningless.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
pub fn plastic_strain_increment<const M: usize>(
    youngs_modulus: f64,
    flow_rate_dt: f64,
    yield_stress: [f64; M],
    stress: [f64; M],
    cauchy_factor: [f64; M],
) -> [f64; M] {
    let (mut x, mut over) = ([0.0; M], [0.0; M]);
    for l in 0..M {
        let inv = 1.0 / yield_stress[l];
        x[l] = flow_rate_dt * (cauchy_factor[l] * youngs_modulus) * inv;
        over[l] = cauchy_factor[l] * stress[l] * inv - 1.0;
    }
    let g = one_minus_exp_neg_over_x(x);
    let mut out = [0.0; M];
    for l in 0..M {
        out[l] = flow_rate_dt * over[l] * g[l];
    }
    out
}

/// `(1 − e^{−x})/x` for `x ≥ 0` (1 at 0), lane by lane, within a few ulp
/// (relative): the flow rule's share of the way to saturation, per unit of
/// relaxation.
///
/// ```text
/// x ≤ 1/64:  1 − x/2·(1 − x/3·(… (1 − x/8)))        (truncation < 6·10⁻¹⁸)
/// x > 1/64:  (1 − exp(−x))/x                         (see [`exp_nonpositive`])
/// ```
///
/// The series alone runs when every lane is small, as in every step of the
/// paper's cases (`x ≈ 10⁻³`); each lane's value depends on its own `x`
/// only.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
pub fn one_minus_exp_neg_over_x<const M: usize>(x: [f64; M]) -> [f64; M] {
    const SMALL: f64 = 1.0 / 64.0;
    let mut series = [0.0; M];
    let mut large = 0u64;
    for l in 0..M {
        let xl = x[l];
        let mut p = 1.0 - xl * (1.0 / 8.0);
        p = 1.0 - xl * (1.0 / 7.0) * p;
        p = 1.0 - xl * (1.0 / 6.0) * p;
        p = 1.0 - xl * (1.0 / 5.0) * p;
        p = 1.0 - xl * (1.0 / 4.0) * p;
        p = 1.0 - xl * (1.0 / 3.0) * p;
        series[l] = 1.0 - xl * 0.5 * p;
        large |= if xl > SMALL { u64::MAX } else { 0 };
    }
    if large == 0 {
        return series;
    }
    let mut neg = [0.0; M];
    for l in 0..M {
        neg[l] = -x[l];
    }
    let e = exp_nonpositive(neg);
    let mut out = [0.0; M];
    for l in 0..M {
        out[l] = if x[l] <= SMALL {
            series[l]
        } else {
            (1.0 - e[l]) / x[l]
        };
    }
    out
}

/// `exp(x)` for `x ≤ 0` (and `NaN` for `NaN`), lane by lane, within 2 ulp
/// of the correctly rounded value; `0` below `−708` (where `exp` leaves the
/// normal range). Written without calls or branches so that it vectorises:
///
/// ```text
/// x = n·ln 2 + r,  |r| ≤ ln 2 / 2      (n the nearest integer to x/ln 2; ln 2 in two parts)
/// exp(r) = Σ_{k ≤ 13} r^k / k!          (truncation < 1e-17)
/// exp(x) = 2^n · exp(r)                (2^n built from its exponent bits)
/// ```
#[inline(always)]
#[allow(clippy::needless_range_loop)]
pub fn exp_nonpositive<const M: usize>(x: [f64; M]) -> [f64; M] {
    const LOG2E: f64 = std::f64::consts::LOG2_E;
    const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
    const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
    // 1.5·2^52: adding it rounds to an integer, kept in the low bits.
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    const INV_FACT: [f64; 14] = [
        1.0,
        1.0,
        1.0 / 2.0,
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 120.0,
        1.0 / 720.0,
        1.0 / 5040.0,
        1.0 / 40320.0,
        1.0 / 362880.0,
        1.0 / 3628800.0,
        1.0 / 39916800.0,
        1.0 / 479001600.0,
        1.0 / 6227020800.0,
    ];
    let mut out = [0.0; M];
    for l in 0..M {
        let xl = x[l].max(-708.0);
        let t = xl * LOG2E + SHIFT;
        let n = t - SHIFT;
        let r = (xl - n * LN2_HI) - n * LN2_LO;
        let mut p = INV_FACT[13];
        for k in (0..13).rev() {
            p = p * r + INV_FACT[k];
        }
        let bits = t.to_bits().wrapping_sub(SHIFT.to_bits()).wrapping_add(1023) << 52;
        let e = p * f64::from_bits(bits);
        out[l] = if x[l] < -708.0 {
            0.0
        } else if x[l].is_nan() {
            x[l]
        } else {
            e
        };
    }
    out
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

#[cfg(test)]
mod tests {
    use super::{exp_nonpositive, one_minus_exp_neg_over_x};

    #[test]
    fn one_minus_exp_neg_over_x_is_accurate_from_tiny_to_large_arguments() {
        let mut worst: f64 = 0.0;
        for k in 0..100_000 {
            // 1e-12 to 50, log-spaced, across the switch at 1/64
            let x = 1e-12 * (50e12_f64).powf(k as f64 / 100_000.0);
            let exact = -f64::exp_m1(-x) / x;
            let got = one_minus_exp_neg_over_x([x])[0];
            worst = worst.max(((got - exact) / exact).abs());
        }
        assert!(worst < 1e-14, "relative error {worst:e}");
        // a lane's value does not depend on its neighbours
        let mixed = one_minus_exp_neg_over_x([1e-3, 10.0, 1e-6, 0.5]);
        assert_eq!(mixed[0], one_minus_exp_neg_over_x([1e-3])[0]);
        assert_eq!(mixed[2], one_minus_exp_neg_over_x([1e-6])[0]);
        assert_eq!(one_minus_exp_neg_over_x([0.0])[0], 1.0);
    }

    #[test]
    fn exp_nonpositive_is_within_two_ulp_of_libm() {
        let mut worst = 0u64;
        for k in 0..200_000 {
            let x = -(k as f64) * 708.0 / 200_000.0 - 1e-9 * (k % 7) as f64;
            let (a, b) = (exp_nonpositive([x])[0], x.exp());
            worst = worst.max(a.to_bits().abs_diff(b.to_bits()));
        }
        for x in [0.0, -1e-300, -1e-12, -1e-3, -0.5, -1.0, -700.0] {
            let (a, b) = (exp_nonpositive([x])[0], f64::exp(x));
            worst = worst.max(a.to_bits().abs_diff(b.to_bits()));
        }
        assert!(worst <= 2, "{worst} ulp");
        assert_eq!(exp_nonpositive([-800.0])[0], 0.0);
        assert!(exp_nonpositive([f64::NAN])[0].is_nan());
        assert_eq!(exp_nonpositive([0.0])[0], 1.0);
    }
}
