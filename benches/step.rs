//! One step of the 105 × 105 paper sheet in contact: nanoseconds per link
//! per step, for the full thermo-viscoplastic model, the elastic links
//! alone, and a plain spring network on the same grid (the floor).
//!
//! `cargo bench --bench step` — prints medians over repeated batches.

use maille::contact::{Ball, ContactBody};
use maille::glam::{DMat3, DVec3};
use maille::integrators::{CentralDifference, Integrator};
use maille::material::{Material, ModelSwitches};
use maille::network::{NodeSelection, SquareGrid};
use maille::sheet::Sheet;
use std::hint::black_box;
use std::sync::Arc;
use std::time::Instant;

const WARM_UP: f64 = 10e-6; // s of impact before timing: the sheet is loaded and in contact
const BATCH: usize = 20;
const REPEATS: usize = 15;

fn paper_state(switches: ModelSwitches) -> (Sheet, ContactBody, f64) {
    let mut network = SquareGrid::paper().build().unwrap();
    let edges = NodeSelection::edges(&network).unwrap();
    network.fix(&edges);
    let mut sheet = Sheet::new(network, Material::aluminium(), switches).unwrap();
    let r = 3.35e-3;
    let mass = 4.4e-3;
    let inv_inertia = DMat3::from_diagonal(DVec3::splat(1.0 / (0.4 * mass * r * r)));
    let mut ball = ContactBody::new(
        Arc::new(Ball { radius: r }),
        DVec3::new(0.0, 0.0, -r),
        mass,
        inv_inertia,
    )
    .with_linvel(DVec3::new(0.0, 0.0, 600.0));
    let dt = 0.4 * sheet.critical_time_step();
    let mut cd = CentralDifference;
    while sheet.time() < WARM_UP {
        cd.step(&mut sheet, std::slice::from_mut(&mut ball), dt)
            .unwrap();
        ball.integrate(dt);
    }
    (sheet, ball, dt)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn time_model(label: &str, switches: ModelSwitches) -> f64 {
    let (sheet0, ball0, dt) = paper_state(switches);
    let links = sheet0.network().links().len() as f64;
    let mut samples = Vec::new();
    for _ in 0..REPEATS {
        let (mut sheet, mut ball) = (sheet0.clone(), ball0.clone());
        let mut cd = CentralDifference;
        let start = Instant::now();
        for _ in 0..BATCH {
            cd.step(&mut sheet, std::slice::from_mut(&mut ball), dt)
                .unwrap();
            ball.integrate(dt);
        }
        samples.push(start.elapsed().as_secs_f64() / (BATCH as f64 * links) * 1e9);
        black_box(&sheet);
    }
    let ns = median(samples);
    println!(
        "{label:<44} {ns:>8.2} ns/link-step   {:>8.1} µs/step",
        ns * links * 1e-3
    );
    ns
}

/// The floor: linear springs on the same grid and arrays, kick–drift–kick,
/// no contact, no material state.
fn time_plain_springs() -> f64 {
    let n = 105;
    let network = SquareGrid::paper().nodes_per_side(n).build().unwrap();
    let links = network.links();
    let ends = links.ends().to_vec();
    let rest: Vec<f64> = links.rest_lengths().to_vec();
    let k = 70e9 * links.areas()[0] / rest[0];
    let mut x: Vec<DVec3> = network.nodes().positions().to_vec();
    // a loaded state: a smooth bump, every spring stretched
    for p in x.iter_mut() {
        p.z = 1e-3 * (-(p.x * p.x + p.y * p.y) / 4e-4).exp();
    }
    let mut v = vec![DVec3::ZERO; x.len()];
    let mut f = vec![DVec3::ZERO; x.len()];
    let inv_m = 1.0 / 7.0748e-7;
    let dt = 1e-9;
    let mut samples = Vec::new();
    for _ in 0..REPEATS {
        let start = Instant::now();
        for _ in 0..BATCH {
            for (vi, fi) in v.iter_mut().zip(&f) {
                *vi += (0.5 * dt * inv_m) * *fi;
            }
            for (xi, vi) in x.iter_mut().zip(&v) {
                *xi += dt * *vi;
            }
            f.fill(DVec3::ZERO);
            for (l, &[ia, ib]) in ends.iter().enumerate() {
                let (ia, ib) = (ia as usize, ib as usize);
                let d = x[ib] - x[ia];
                let len = d.length();
                let t = k * (len - rest[l]) / len * d;
                f[ia] += t;
                f[ib] -= t;
            }
            for (vi, fi) in v.iter_mut().zip(&f) {
                *vi += (0.5 * dt * inv_m) * *fi;
            }
        }
        samples.push(start.elapsed().as_secs_f64() / (BATCH as f64 * ends.len() as f64) * 1e9);
        black_box(&x);
    }
    let ns = median(samples);
    println!(
        "{:<44} {ns:>8.2} ns/link-step",
        "plain linear springs (floor)"
    );
    ns
}

fn main() {
    println!(
        "105 × 105 paper sheet, fixed edges, sphere in contact after {:.0} µs at 600 m/s",
        WARM_UP * 1e6
    );
    println!("median of {REPEATS} batches of {BATCH} steps, one thread\n");
    let floor = time_plain_springs();
    let elastic = time_model(
        "maille, elastic links (plasticity/heat off)",
        ModelSwitches::elastic(),
    );
    let full = time_model(
        "maille, full thermo-viscoplastic model",
        ModelSwitches::default(),
    );
    println!("\nratio full / plain springs: {:.2}", full / floor);
    println!("ratio elastic / plain springs: {:.2}", elastic / floor);
}
