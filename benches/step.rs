//! One step of the 105 × 105 paper sheet in contact: nanoseconds per link
//! per step, for the full thermo-viscoplastic model, the elastic links
//! alone, and a plain spring network on the same grid (the floor).
//!
//! `cargo bench --bench step` — the three are timed in turn, batch after
//! batch, so that each ratio compares batches run side by side on a shared,
//! noisy machine; medians of the batches and of the per-batch ratios.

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
const REPEATS: usize = 21;

/// The paper's edge-supported sheet 10 µs into the 600 m/s impact.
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
    let mut cd = CentralDifference::default();
    while sheet.time() < WARM_UP {
        cd.step(&mut sheet, std::slice::from_mut(&mut ball), dt)
            .unwrap();
        ball.integrate(dt);
    }
    (sheet, ball, dt)
}

/// Seconds per link-step of one batch of `BATCH` steps from the given state.
fn time_model(state: &(Sheet, ContactBody, f64)) -> f64 {
    let (mut sheet, mut ball, dt) = (state.0.clone(), state.1.clone(), state.2);
    let links = sheet.network().links().len() as f64;
    let mut cd = CentralDifference::default();
    let start = Instant::now();
    for _ in 0..BATCH {
        cd.step(&mut sheet, std::slice::from_mut(&mut ball), dt)
            .unwrap();
        ball.integrate(dt);
    }
    let t = start.elapsed().as_secs_f64() / (BATCH as f64 * links);
    black_box(&sheet);
    t
}

/// The floor: linear springs on the same grid and arrays, kick–drift–kick,
/// no contact, no material state.
struct PlainSprings {
    ends: Vec<[u32; 2]>,
    rest: Vec<f64>,
    k: f64,
    x: Vec<DVec3>,
    v: Vec<DVec3>,
    f: Vec<DVec3>,
}

impl PlainSprings {
    fn new() -> Self {
        let network = SquareGrid::paper().build().unwrap();
        let links = network.links();
        let rest = links.rest_lengths().to_vec();
        let k = 70e9 * links.areas()[0] / rest[0];
        let mut x: Vec<DVec3> = network.nodes().positions().to_vec();
        // a loaded state: a smooth bump, every spring stretched
        for p in x.iter_mut() {
            p.z = 1e-3 * (-(p.x * p.x + p.y * p.y) / 4e-4).exp();
        }
        let n = x.len();
        Self {
            ends: links.ends().to_vec(),
            rest,
            k,
            x,
            v: vec![DVec3::ZERO; n],
            f: vec![DVec3::ZERO; n],
        }
    }

    fn time(&mut self) -> f64 {
        let (inv_m, dt) = (1.0 / 7.0748e-7, 1e-9);
        let start = Instant::now();
        for _ in 0..BATCH {
            for (vi, fi) in self.v.iter_mut().zip(&self.f) {
                *vi += (0.5 * dt * inv_m) * *fi;
            }
            for (xi, vi) in self.x.iter_mut().zip(&self.v) {
                *xi += dt * *vi;
            }
            self.f.fill(DVec3::ZERO);
            for (l, &[a, b]) in self.ends.iter().enumerate() {
                let (a, b) = (a as usize, b as usize);
                let d = self.x[b] - self.x[a];
                let len = d.length();
                let t = self.k * (len - self.rest[l]) / len * d;
                self.f[a] += t;
                self.f[b] -= t;
            }
            for (vi, fi) in self.v.iter_mut().zip(&self.f) {
                *vi += (0.5 * dt * inv_m) * *fi;
            }
        }
        let t = start.elapsed().as_secs_f64() / (BATCH as f64 * self.ends.len() as f64);
        black_box(&self.x);
        t
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    println!(
        "105 × 105 paper sheet, fixed edges, sphere in contact {:.0} µs into a 600 m/s impact",
        WARM_UP * 1e6
    );
    println!("{REPEATS} rounds of {BATCH}-step batches, one thread; medians\n");
    let mut springs = PlainSprings::new();
    let elastic = paper_state(ModelSwitches::elastic());
    let full = paper_state(ModelSwitches::default());
    let (mut t_floor, mut t_elastic, mut t_full) = (Vec::new(), Vec::new(), Vec::new());
    let (mut r_elastic, mut r_full) = (Vec::new(), Vec::new());
    for _ in 0..REPEATS {
        let floor = springs.time();
        let e = time_model(&elastic);
        let f = time_model(&full);
        t_floor.push(floor * 1e9);
        t_elastic.push(e * 1e9);
        t_full.push(f * 1e9);
        r_elastic.push(e / floor);
        r_full.push(f / floor);
    }
    let links = full.0.network().links().len() as f64;
    println!(
        "{:<46} {:>8} {:>10} {:>8}",
        "", "ns/link", "µs/step", "× floor"
    );
    println!(
        "{:<46} {:>8.2} {:>10.1} {:>8.2}",
        "plain linear springs (floor)",
        median(t_floor.clone()),
        median(t_floor) * links * 1e-3,
        1.0
    );
    println!(
        "{:<46} {:>8.2} {:>10.1} {:>8.2}",
        "maille, elastic links (plasticity, heat off)",
        median(t_elastic.clone()),
        median(t_elastic) * links * 1e-3,
        median(r_elastic)
    );
    println!(
        "{:<46} {:>8.2} {:>10.1} {:>8.2}",
        "maille, full thermo-viscoplastic model",
        median(t_full.clone()),
        median(t_full) * links * 1e-3,
        median(r_full)
    );
}
