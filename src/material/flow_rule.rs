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
    mseis_zohdi2011_lanes(
        youngs_modulus,
        flow_rate,
        [yield_stress],
        [strain],
        [cauchy_factor],
        [plastic_strain],
        dt,
    )[0]
}

/// [`mseis_zohdi2011_update`] for `M` links at once, written lane by lane
/// so that it compiles to vector instructions (the exponential included,
/// see [`exp_nonpositive`]). The scalar function is this with `M = 1`.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
pub fn mseis_zohdi2011_lanes<const M: usize>(
    youngs_modulus: f64,
    flow_rate: f64,
    yield_stress: [f64; M],
    strain: [f64; M],
    cauchy_factor: [f64; M],
    plastic_strain: [f64; M],
    dt: f64,
) -> [f64; M] {
    let (mut arg, mut saturation, mut flows) = ([0.0; M], [0.0; M], [false; M]);
    for l in 0..M {
        let stress = youngs_modulus * (strain[l] - plastic_strain[l]);
        flows[l] = (stress > 0.0) & (cauchy_factor[l] * stress > yield_stress[l]);
        let rate = flow_rate * cauchy_factor[l] * youngs_modulus / yield_stress[l];
        saturation[l] = strain[l] - yield_stress[l] / (cauchy_factor[l] * youngs_modulus);
        arg[l] = -rate * dt;
    }
    let decay = exp_nonpositive(arg);
    let mut out = [0.0; M];
    for l in 0..M {
        let ep = saturation[l] + (plastic_strain[l] - saturation[l]) * decay[l];
        out[l] = if flows[l] { ep } else { plastic_strain[l] };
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
    use super::exp_nonpositive;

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
