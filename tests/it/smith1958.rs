//! Smith, McCrackin & Schiefer (1958), redone for this model's link: a long
//! straight chain struck transversely at constant speed V carries a tensile
//! front and, behind it, a kink front. With the link tension
//! `T(λ) = A0·λ·𝔼·(λ² − 1)/2` and mass per reference length `ρ0 = m/L0`,
//! the jump conditions across the two fronts (Lagrangian speeds c and U) are
//!
//! ```text
//! tensile front:  ρ0·c² = T(λ1)/(λ1 − 1),   inflow w = c·(λ1 − 1)
//! kink front:     ρ0·U² = T(λ1)/λ1,
//!                 w = U·λ1·(1 − cos β),     V = U·λ1·sin β
//! ```
//!
//! so λ1 solves `(1 − √(ε1/λ1))² + V²·ρ0/(λ1·T(λ1)) = 1`, ε1 = λ1 − 1. The
//! strain between the fronts and the kink speed (from the slope `−V/U` of
//! the straight segment behind the kink) must match within 2 %.

use crate::common::{AREA, NODE_MASS, SPACING, chain, rel};
use maille::contact::ContactBody;
use maille::glam::DVec3;
use maille::integrators::{CentralDifference, Integrator};
use maille::material::{Material, ModelSwitches};
use maille::sheet::Sheet;

struct Jump {
    strain: f64,
    kink_speed: f64,
    front_speed: f64,
}

fn jump_conditions(v: f64) -> Jump {
    let e = 70e9;
    let rho0 = NODE_MASS / SPACING;
    let tension = |l: f64| AREA * l * e * (l * l - 1.0) / 2.0;
    let g = |l: f64| (1.0 - ((l - 1.0) / l).sqrt()).powi(2) + v * v * rho0 / (l * tension(l)) - 1.0;
    let (mut lo, mut hi) = (1.0 + 1e-12, 1.5);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if g(mid) > 0.0 { lo = mid } else { hi = mid }
    }
    let l = lo;
    Jump {
        strain: l - 1.0,
        kink_speed: (tension(l) / (rho0 * l)).sqrt(),
        front_speed: (tension(l) / (rho0 * (l - 1.0))).sqrt(),
    }
}

#[test]
fn transverse_impact_matches_the_jump_conditions() {
    let v = 100.0;
    let jump = jump_conditions(v);
    let n = 3000;
    let mut network = chain(n);
    network
        .nodes_mut()
        .prescribe_velocity(0, DVec3::new(0.0, v, 0.0));
    network.nodes_mut().fix(n - 1);
    // Elastic: σy out of reach.
    let material = Material {
        yield_stress: 1e15,
        ..Material::aluminium()
    };
    let switches = ModelSwitches {
        thermal: false,
        ..ModelSwitches::default()
    };
    let mut sheet = Sheet::new(network, material, switches).unwrap();
    let t_end = 150.0 * SPACING / jump.kink_speed; // the kink 150 links out
    let dt = 0.5 * sheet.critical_time_step();
    let mut none: [ContactBody; 0] = [];
    while sheet.time() < t_end {
        let dt = dt.min(t_end - sheet.time());
        CentralDifference::default()
            .step(&mut sheet, &mut none, dt)
            .unwrap();
    }
    let t = sheet.time();
    let x = sheet.network().nodes().positions().to_vec();
    let reference = sheet.network().nodes().reference_positions();

    // Behind the kink: a straight segment of slope dy/dX = −V/U.
    let (mut sx, mut sy, mut sxx, mut sxy, mut count) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for i in 0..n {
        let big_x = reference[i].x;
        if big_x > 0.2 * jump.kink_speed * t && big_x < 0.8 * jump.kink_speed * t {
            let y = x[i].y;
            sx += big_x;
            sy += y;
            sxx += big_x * big_x;
            sxy += big_x * y;
            count += 1.0;
        }
    }
    let slope = (count * sxy - sx * sy) / (count * sxx - sx * sx);
    let kink_speed = -v / slope;

    // Between the fronts: a uniform stretch λ1.
    let (mut strain_sum, mut links) = (0.0, 0.0);
    for i in 0..n - 1 {
        let mid = 0.5 * (reference[i].x + reference[i + 1].x);
        if mid > 1.5 * jump.kink_speed * t && mid < 0.7 * jump.front_speed * t {
            strain_sum += x[i + 1].distance(x[i]) / SPACING - 1.0;
            links += 1.0;
        }
    }
    let strain = strain_sum / links;
    assert!(links > 500.0 && count > 50.0);
    assert!(
        rel(strain, jump.strain) < 0.02,
        "strain between the fronts {strain:.6} vs jump condition {:.6}",
        jump.strain
    );
    assert!(
        rel(kink_speed, jump.kink_speed) < 0.02,
        "kink speed {kink_speed:.2} m/s vs jump condition {:.2} m/s",
        jump.kink_speed
    );
    // Ahead of the tensile front the chain is still at rest.
    let ahead = (1.05 * jump.front_speed * t / SPACING) as usize;
    assert!(ahead < n - 1);
    assert_eq!(sheet.network().nodes().velocity(ahead), DVec3::ZERO);
}
