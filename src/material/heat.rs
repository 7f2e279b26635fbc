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

/// Implicit (backward Euler) conduction over a step `dt` (s): solves
///
/// ```text
/// (C + Δt·L)·θ' = C·θ        C = diag(m_i·c),  L the links' conductance Laplacian
/// ```
///
/// with `G = k·A0/L0` (W/K) per intact link (`conductance`), by conjugate
/// gradients preconditioned with the diagonal, to a relative residual of
/// `1e-12`. Stable for any step (an explicit update is not past
/// `Δt ≈ m·c/(4G)`, 5 ms for the paper's rings) and it conserves
/// `Σ m_i·c·θ_i` to the solver's tolerance. `theta` is updated in place;
/// returns the iterations taken.
pub fn implicit_conduction(
    thermal_mass: &[f64],
    ends: &[[u32; 2]],
    conductance: &[f64],
    dt: f64,
    theta: &mut [f64],
) -> u32 {
    let n = theta.len();
    let apply = |x: &[f64], out: &mut [f64]| {
        for i in 0..n {
            out[i] = thermal_mass[i] * x[i];
        }
        for (l, &[a, b]) in ends.iter().enumerate() {
            let g = dt * conductance[l];
            if g == 0.0 {
                continue;
            }
            let (a, b) = (a as usize, b as usize);
            let q = g * (x[a] - x[b]);
            out[a] += q;
            out[b] -= q;
        }
    };
    let mut diag: Vec<f64> = thermal_mass.to_vec();
    for (l, &[a, b]) in ends.iter().enumerate() {
        diag[a as usize] += dt * conductance[l];
        diag[b as usize] += dt * conductance[l];
    }
    let rhs: Vec<f64> = (0..n).map(|i| thermal_mass[i] * theta[i]).collect();
    let mut ax = vec![0.0; n];
    apply(theta, &mut ax);
    let mut r: Vec<f64> = (0..n).map(|i| rhs[i] - ax[i]).collect();
    let norm_b = rhs.iter().map(|v| v * v).sum::<f64>().sqrt();
    let mut z: Vec<f64> = (0..n).map(|i| r[i] / diag[i]).collect();
    let mut p = z.clone();
    let mut rz: f64 = r.iter().zip(&z).map(|(a, b)| a * b).sum();
    let mut iterations = 0;
    for _ in 0..1000 {
        let rn = r.iter().map(|v| v * v).sum::<f64>().sqrt();
        if rn <= 1e-12 * norm_b || rn == 0.0 {
            break;
        }
        iterations += 1;
        apply(&p, &mut ax);
        let alpha = rz / p.iter().zip(&ax).map(|(a, b)| a * b).sum::<f64>();
        for i in 0..n {
            theta[i] += alpha * p[i];
            r[i] -= alpha * ax[i];
        }
        for i in 0..n {
            z[i] = r[i] / diag[i];
        }
        let rz_new: f64 = r.iter().zip(&z).map(|(a, b)| a * b).sum();
        let beta = rz_new / rz;
        rz = rz_new;
        for i in 0..n {
            p[i] = z[i] + beta * p[i];
        }
    }
    iterations
}
