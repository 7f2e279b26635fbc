//! One link, held: the flow rule against its closed form, the heat it makes
//! against the plastic work, and tension-only behaviour including rupture.

use crate::common::{AREA, NODE_MASS, SPACING, chain, held_link, rel};
use maille::contact::ContactBody;
use maille::glam::DVec3;
use maille::integrators::{CentralDifference, Integrator};
use maille::material::{Material, ModelSwitches};
use maille::sheet::Sheet;

fn isothermal() -> ModelSwitches {
    ModelSwitches {
        thermal: false,
        conduction: false,
        rupture: false,
        ..ModelSwitches::default()
    }
}

fn step(sheet: &mut Sheet, dt: f64) {
    let mut none: [ContactBody; 0] = [];
    CentralDifference::default()
        .step(sheet, &mut none, dt)
        .unwrap();
}

/// Held at a fixed stretch past yield with θ frozen, `dEp/dt = −r(Ep − Ep∞)`
/// with `r = aλ𝔼/σy`, `Ep∞ = E − σy/(λ𝔼)`: Ep(t) = Ep∞(1 − e^{−rt}).
fn closed_form(stretch: f64, t: f64) -> f64 {
    let m = Material::aluminium();
    let strain = 0.5 * (stretch * stretch - 1.0);
    let rate = m.flow_rate * stretch * m.youngs_modulus / m.yield_stress;
    let saturation = strain - m.yield_stress / (stretch * m.youngs_modulus);
    saturation * (1.0 - (-rate * t).exp())
}

#[test]
fn held_link_relaxes_as_the_closed_form() {
    let stretch = 1.02;
    for dt in [1e-8_f64, 1e-6] {
        let mut sheet = held_link(stretch, isothermal(), Material::aluminium());
        let mut worst: f64 = 0.0;
        let steps = (200e-6 / dt).round() as usize;
        for k in 1..=steps {
            step(&mut sheet, dt);
            if k % (steps / 20) == 0 {
                let ep = sheet.network().links().plastic_strains()[0];
                worst = worst.max(rel(ep, closed_form(stretch, sheet.time())));
            }
        }
        // Ep has relaxed most of the way (τ = 56 µs) and matches throughout.
        let ep = sheet.network().links().plastic_strains()[0];
        assert!(ep > 0.9 * closed_form(stretch, 1.0), "Ep = {ep}");
        assert!(worst < 1e-6, "dt = {dt}: relative error {worst:e}");
    }
}

#[test]
fn below_yield_nothing_flows() {
    // σ = λ𝔼E = 380 MPa < σy = 400 MPa
    let e: f64 = 380e6 / 70e9;
    let stretch = (1.0 + 2.0 * e).sqrt();
    let mut sheet = held_link(stretch, isothermal(), Material::aluminium());
    for _ in 0..1000 {
        step(&mut sheet, 1e-8);
    }
    assert_eq!(sheet.network().links().plastic_strains()[0], 0.0);
}

#[test]
fn plastic_heat_equals_plastic_work() {
    let stretch = 1.02;
    let frozen = {
        let mut sheet = held_link(stretch, isothermal(), Material::aluminium());
        for _ in 0..10_000 {
            step(&mut sheet, 1e-8);
        }
        sheet.network().links().plastic_strains()[0]
    };
    let mut sheet = held_link(stretch, ModelSwitches::default(), Material::aluminium());
    for _ in 0..10_000 {
        step(&mut sheet, 1e-8);
    }
    let m = Material::aluminium();
    let ep = sheet.network().links().plastic_strains()[0];
    let strain = 0.5 * (stretch * stretch - 1.0);
    // ∫ S dEp · V0 at fixed E, from 0 to Ep
    let volume = AREA * SPACING;
    let work = volume * m.youngs_modulus * (strain * ep - 0.5 * ep * ep);
    let theta = sheet.network().nodes().temperatures();
    let heat: f64 = theta
        .iter()
        .map(|t| NODE_MASS * m.specific_heat * (t - 300.0))
        .sum();
    assert!(
        rel(heat, work) < 1e-9,
        "heat {heat:e} J, plastic work {work:e} J"
    );
    assert!(rel(sheet.totals().plastic_work, work) < 1e-9);
    // Half to each end: equal temperatures, so nothing conducts.
    assert_eq!(theta[0], theta[1]);
    // The heat softened the link, so it flowed further than at θ frozen.
    assert!(ep - frozen > 1e-9, "heated {ep} vs frozen {frozen}");
}

#[test]
fn a_compressed_link_carries_exactly_nothing() {
    for stretch in [0.5, 0.9, 0.999_999] {
        let sheet = held_link(stretch, ModelSwitches::default(), Material::aluminium());
        assert_eq!(sheet.link_forces().get(0), DVec3::ZERO);
        assert_eq!(sheet.link_forces().get(1), DVec3::ZERO);
        assert_eq!(sheet.totals().elastic_energy, 0.0);
    }
}

#[test]
fn a_stretched_link_pulls_with_a0_lambda_s() {
    let stretch = 1.001;
    let sheet = held_link(stretch, ModelSwitches::default(), Material::aluminium());
    let strain = 0.5 * (stretch * stretch - 1.0);
    let expected = AREA * stretch * 70e9 * strain;
    let f = sheet.link_forces().to_vec();
    assert!(rel(f[0].x, expected) < 1e-12, "{} vs {expected}", f[0].x);
    assert_eq!(f[1], -f[0]);
    assert_eq!((f[0].y, f[0].z), (0.0, 0.0));
    let energy = AREA * SPACING * 0.5 * 70e9 * strain * strain;
    assert!(rel(sheet.totals().elastic_energy, energy) < 1e-12);
}

#[test]
fn a_ruptured_link_never_carries_force_again() {
    let mut network = chain(2);
    network.nodes_mut().fix(0);
    network
        .nodes_mut()
        .prescribe_velocity(1, DVec3::new(50.0, 0.0, 0.0));
    let mut sheet = Sheet::new(network, Material::aluminium(), ModelSwitches::default()).unwrap();
    let dt = 1e-9;
    while sheet.ruptures().is_empty() {
        step(&mut sheet, dt);
        assert!(sheet.time() < 1e-4, "never ruptured");
    }
    let ep = sheet.network().links().plastic_strains()[0];
    assert!(ep > 0.03, "ruptured at Ep = {ep}");
    let released = sheet.totals().released_at_rupture;
    assert!(released > 0.0);
    // Keep stretching, then push back through slack and stretch again,
    // with a temperature difference across it.
    sheet.network_mut().nodes_mut().temperatures_mut()[0] = 400.0;
    let t_before = sheet.network().nodes().temperatures().to_vec();
    // (velocity of node 1, m/s; until its x passes this many L0)
    for (speed, until) in [(50.0, 3.0), (-80.0, 0.5), (80.0, 2.0)] {
        sheet
            .network_mut()
            .nodes_mut()
            .velocities_mut()
            .set(1, DVec3::new(speed, 0.0, 0.0));
        let mut steps = 0;
        loop {
            let x = sheet.network().nodes().position(1).x / SPACING;
            if (speed > 0.0 && x > until) || (speed < 0.0 && x < until) {
                break;
            }
            step(&mut sheet, dt);
            steps += 1;
            assert_eq!(sheet.link_forces().get(0), DVec3::ZERO);
            assert_eq!(sheet.link_forces().get(1), DVec3::ZERO);
            assert_eq!(sheet.totals().elastic_energy, 0.0);
        }
        assert!(steps > 100);
    }
    assert_eq!(sheet.ruptures().len(), 1);
    assert_eq!(sheet.totals().released_at_rupture, released);
    assert_eq!(
        sheet.network().nodes().temperatures(),
        &t_before[..],
        "a broken link conducted heat"
    );
    assert!(!sheet.network().links().intact()[0]);
}

/// The reading "the whole plastic heat to each end" (`plastic_heat_share =
/// 1`): a held link heats each end by twice the half-share's rise over the
/// first step (the same plastic work: the temperature has not yet softened
/// it differently), the sheet's heat is twice the plastic work, and the
/// ledger books the created half as external work, so it closes.
#[test]
fn the_whole_plastic_heat_to_each_end_doubles_the_rise_and_is_booked() {
    let stretch = 1.02;
    let run = |share: f64, steps: usize| {
        let material = Material {
            plastic_heat_share: share,
            ..Material::aluminium()
        };
        let mut sheet = held_link(stretch, ModelSwitches::default(), material);
        let initial = sheet.ledger(0.0, 0.0).total();
        for _ in 0..steps {
            step(&mut sheet, 1e-8);
        }
        let rise = sheet.network().nodes().temperatures()[0] - 300.0;
        (
            rise,
            sheet.totals().plastic_work,
            sheet.ledger(0.0, initial),
        )
    };
    let (half, w_half, _) = run(0.5, 1);
    let (whole, w_whole, _) = run(1.0, 1);
    assert!(half > 0.0);
    assert!(rel(w_whole, w_half) < 1e-12, "{w_whole} {w_half}");
    assert!(
        rel(whole, 2.0 * half) < 1e-9,
        "whole {whole} K, half {half} K"
    );
    let (_, work, ledger) = run(1.0, 2000);
    let heat = ledger.heat;
    assert!(
        rel(heat, 2.0 * work) < 1e-9,
        "heat {heat:e} J, plastic work {work:e} J"
    );
    assert!(rel(ledger.external_work, work) < 1e-9);
    assert!(ledger.balance_error().abs() < 1e-9, "{ledger:?}");
    // a share outside (0, 1] is refused by name
    let bad = Material {
        plastic_heat_share: 1.5,
        ..Material::aluminium()
    };
    assert!(
        bad.validate()
            .unwrap_err()
            .to_string()
            .contains("plastic_heat_share")
    );
}
