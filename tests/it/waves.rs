//! A small tensile pulse runs along a straight chain at the lattice speed
//! `c = L0·√(𝔼·A0/(L0·m))`.

use crate::common::{SPACING, chain, lattice_speed, rel};
use maille::contact::ContactBody;
use maille::glam::DVec3;
use maille::integrators::{CentralDifference, Integrator};
use maille::material::{Material, ModelSwitches};
use maille::sheet::Sheet;

/// Time at which node `k`'s speed peaks, by a parabola through the three
/// samples around the largest.
fn peak_time(times: &[f64], speed: &[f64]) -> f64 {
    let i = (1..speed.len() - 1)
        .max_by(|&a, &b| speed[a].total_cmp(&speed[b]))
        .unwrap();
    let (y0, y1, y2) = (speed[i - 1], speed[i], speed[i + 1]);
    let h = times[i + 1] - times[i];
    times[i] + 0.5 * h * (y0 - y2) / (y0 - 2.0 * y1 + y2)
}

#[test]
fn tensile_pulse_travels_at_the_lattice_speed() {
    let n = 500;
    let mut network = chain(n);
    network.nodes_mut().fix(0);
    network.nodes_mut().fix(n - 1);
    let mut sheet = Sheet::new(network, Material::aluminium(), ModelSwitches::elastic()).unwrap();
    let c = lattice_speed();
    let lattice_time = SPACING / c;
    let dt = 0.1 * lattice_time;
    let pulse = 40.0 * lattice_time; // smooth: 40 lattice times wide
    let v0 = 0.05; // m/s: strain ~1e-5, far from the nonlinear range
    let (k1, k2) = (100, 300);
    let (mut times, mut s1, mut s2) = (Vec::new(), Vec::new(), Vec::new());
    let mut none: [ContactBody; 0] = [];
    while sheet.time() < (k2 as f64 + 80.0) * lattice_time {
        let t = sheet.time() + 0.5 * dt;
        let v = if t < pulse {
            -v0 * (std::f64::consts::PI * t / pulse).sin().powi(2)
        } else {
            0.0
        };
        sheet
            .network_mut()
            .nodes_mut()
            .velocities_mut()
            .set(0, DVec3::new(v, 0.0, 0.0));
        CentralDifference::default()
            .step(&mut sheet, &mut none, dt)
            .unwrap();
        let vel = sheet.network().nodes().velocities().to_vec();
        times.push(sheet.time());
        s1.push(vel[k1].length());
        s2.push(vel[k2].length());
    }
    let speed = (k2 - k1) as f64 * SPACING / (peak_time(&times, &s2) - peak_time(&times, &s1));
    assert!(
        rel(speed, c) < 0.01,
        "pulse speed {speed} m/s, lattice speed {c} m/s"
    );
}
