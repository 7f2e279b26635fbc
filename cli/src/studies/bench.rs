//! The speed of a step: nanoseconds per link-step by sheet size, model
//! switch and thread count, the whole paper case's wall time, the memory a
//! sheet holds, and rapier's own soft bodies on the same sheet.
//!
//! Times are medians over rounds; in each round every variant of a table
//! runs one batch in turn, so that the ratios compare batches run side by
//! side on a shared, noisy machine (each ratio is the median of the
//! per-round ratios).

use super::impact::{GridImpact, ImpactState};
use glam::DVec3;
use maille::error::Result;
use maille::material::ModelSwitches;
use maille::network::SquareGrid;
use maille::scenario::{Scenario, SupportCase};
use maille::simulation::Simulation;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// What to measure.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BenchSettings {
    /// Nodes per side of the scaling sheets (default: 53, 105, 209, 417,
    /// 1001), all at the paper's spacing.
    pub sizes: Vec<usize>,
    /// Thread counts of the scaling table (default: 1 and 2).
    pub threads: Vec<usize>,
    /// Rounds of each table (default: 9).
    pub rounds: usize,
    /// Runs of the whole paper case (default: 5).
    pub paper_runs: usize,
    /// Time rapier's soft bodies on the paper sheet (default: true).
    pub rapier: bool,
}

impl Default for BenchSettings {
    fn default() -> Self {
        Self {
            sizes: vec![53, 105, 209, 417, 1001],
            threads: vec![1, 2],
            rounds: 9,
            paper_runs: 5,
            rapier: true,
        }
    }
}

/// One timed variant of a step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepTiming {
    /// What was timed.
    pub case: String,
    /// Nodes per side.
    pub nodes_per_side: usize,
    /// Links.
    pub links: usize,
    /// Threads.
    pub threads: usize,
    /// Median wall time per link per step, ns.
    pub ns_per_link_step: f64,
    /// Median wall time per step, µs.
    pub us_per_step: f64,
    /// Median ratio to the table's reference row (its first row, or the
    /// one-thread row of the same size): a cost for the switches, a
    /// speed-up for threads.
    pub ratio: f64,
}

/// The whole paper case (edges, 600 m/s, to perforation).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PaperTiming {
    /// Threads of the sheet.
    pub threads: usize,
    /// Median wall time, s: building the run, every step, the history and
    /// summary written to a temporary folder.
    pub wall_s: f64,
    /// Steps of the run.
    pub steps: u64,
    /// Median over rounds of the first thread count's wall time over this
    /// one's (runs interleaved round by round).
    pub speed_up: f64,
    /// The median wall time per link and step, ns (output included).
    pub ns_per_link_step: f64,
}

/// Rapier's own soft body on the same sheet and projectile.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RapierTiming {
    /// Nodes per side of the sheet.
    pub nodes_per_side: usize,
    /// Median wall time of one rapier step, ms.
    pub rapier_ms_per_step: f64,
    /// Median wall time of one maille step (full model), ms.
    pub maille_ms_per_step: f64,
    /// rapier's time over maille's.
    pub ratio: f64,
}

/// Skipping the nodes at rest on one case, on against off (the same
/// answer to the bit either way).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RestTiming {
    /// What was timed.
    pub case: String,
    /// Steps timed.
    pub steps: u64,
    /// Median wall time with skipping on, s.
    pub on_s: f64,
    /// Median wall time with skipping off, s.
    pub off_s: f64,
    /// Median of the per-round ratios off over on.
    pub speed_up: f64,
    /// Fraction of the nodes awake at the end, with skipping on.
    pub awake_at_end: f64,
}

/// Contact between a sheet's own nodes on one case: the run with it
/// against a reference run, and the broad and narrow phases' work.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SelfContactTiming {
    /// What was timed.
    pub case: String,
    /// What it is set against.
    pub against: String,
    /// Median wall time of the case, s.
    pub wall_s: f64,
    /// Median wall time of the reference, s.
    pub reference_s: f64,
    /// Median of the per-round ratios case over reference (interleaved).
    pub ratio: f64,
    /// Steps of the case.
    pub steps: u64,
    /// Nodes of the case.
    pub nodes: usize,
    /// Nodes the broad phase hashed again, a node-step.
    pub rehashed_per_node_step: f64,
    /// Pairs the narrow phase measured, a node-step.
    pub tested_per_node_step: f64,
    /// Pairs within `1.25·2r` (pushed or checked), over the run.
    pub pairs_near: u64,
    /// (node, link) pairs within `1.25·2r`, over the run (zero above a
    /// radius of `L/√6`, where links take no part).
    #[serde(default)]
    pub link_pairs_near: u64,
    /// The wall time the case adds over the reference, ns a node-step.
    pub added_ns_per_node_step: f64,
}

/// The memory of a large sheet.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MemoryUse {
    /// Nodes per side.
    pub nodes_per_side: usize,
    /// Bytes the sheet's arrays hold per node (node state and per-node
    /// accumulators).
    pub bytes_per_node: usize,
    /// Bytes the sheet's arrays hold per link (link state, constants and
    /// per-link results).
    pub bytes_per_link: usize,
    /// Peak resident memory of the process after building and stepping it,
    /// bytes (`VmHWM`; Linux only).
    pub peak_resident_bytes: Option<u64>,
}

/// Everything `maille bench` measures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BenchReport {
    /// The instruction set of the hot passes (`avx512`, `avx2` or
    /// `baseline`).
    pub vector_path: String,
    /// The paper sheet 10 µs into the 600 m/s edge impact, one thread: the
    /// plain spring stencil (the floor, timed as its `run.sh` times it: a
    /// fresh 1000-step run), then maille with each part of the model
    /// switched off in turn.
    pub switches: Vec<StepTiming>,
    /// Sheets of each size at the paper's spacing, 100 steps into the same
    /// impact, on each thread count, every node updated (rest skipping off).
    pub scaling: Vec<StepTiming>,
    /// Skipping the nodes at rest, on against off.
    pub rest_skipping: Vec<RestTiming>,
    /// The whole paper case.
    pub paper: Vec<PaperTiming>,
    /// Contact between a sheet's own nodes: the paper case with it on and
    /// off, two layers against one.
    #[serde(default)]
    pub self_contact: Vec<SelfContactTiming>,
    /// rapier's soft body against maille.
    pub rapier: Option<RapierTiming>,
    /// The memory of the largest sheet.
    pub memory: Option<MemoryUse>,
    /// What the machine itself gives two threads, for scale.
    pub machine: MachineScaling,
}

/// The speed-up of two threads over one on loops that are not maille's: a
/// bound on what any code can get from this machine's second core.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MachineScaling {
    /// A loop of arithmetic on registers (median of rounds).
    pub compute_bound: f64,
    /// A streaming `a += 0.5·b` over 2 × 64 MB (median of rounds).
    pub memory_bound: f64,
}

/// Times the two loops of [`MachineScaling`] on one and two threads.
fn machine_scaling(rounds: usize) -> MachineScaling {
    use rayon::prelude::*;
    let Ok(pool) = rayon::ThreadPoolBuilder::new().num_threads(2).build() else {
        return MachineScaling {
            compute_bound: f64::NAN,
            memory_bound: f64::NAN,
        };
    };
    fn work(k: u64) -> f64 {
        let mut x = 0.0f64;
        for i in 0..k {
            x += ((i as f64) * 1e-9).sin();
        }
        x
    }
    let n = 8 << 20;
    let (mut a, b) = (vec![1.0f64; n], vec![2.0f64; n]);
    let (mut compute, mut memory) = (Vec::new(), Vec::new());
    for _ in 0..rounds {
        let t = Instant::now();
        std::hint::black_box((0..8).map(|_| work(2_000_000)).sum::<f64>());
        let one = t.elapsed().as_secs_f64();
        let t = Instant::now();
        std::hint::black_box(
            pool.install(|| (0..8).into_par_iter().map(|_| work(2_000_000)).sum::<f64>()),
        );
        compute.push(one / t.elapsed().as_secs_f64());
        let t = Instant::now();
        for _ in 0..4 {
            a.iter_mut().zip(&b).for_each(|(a, b)| *a += 0.5 * b);
        }
        let one = t.elapsed().as_secs_f64();
        let t = Instant::now();
        for _ in 0..4 {
            pool.install(|| {
                a.par_chunks_mut(1 << 16)
                    .zip(b.par_chunks(1 << 16))
                    .for_each(|(a, b)| a.iter_mut().zip(b).for_each(|(a, b)| *a += 0.5 * b))
            });
        }
        memory.push(one / t.elapsed().as_secs_f64());
        std::hint::black_box(&a);
    }
    MachineScaling {
        compute_bound: median(compute),
        memory_bound: median(memory),
    }
}

/// Seconds per step of `steps` steps from the state (which moves on).
fn time_steps(state: &mut ImpactState, steps: usize) -> Result<f64> {
    let start = Instant::now();
    state.steps(steps)?;
    Ok(start.elapsed().as_secs_f64() / steps as f64)
}

/// The floor: the plain spring stencil of `shared/bench/plain-springs`
/// (`src/main.rs`, the reference the link pass is measured against, which
/// maille did not write), copied as it stands: linear tension-only springs
/// on the paper's grid, fixed edges, a penalty sphere at 500 m/s,
/// symplectic Euler, the forces of the links along x and along y into
/// per-link arrays and then gathered per node. Its passes are
/// `#[inline(never)]`, as there, so it runs as the stand-alone program does.
#[allow(clippy::all, dead_code)]
#[rustfmt::skip]
mod stencil {
    const E: f64 = 70e9;
    const L0: f64 = 0.727e-3;
    const AREA: f64 = 0.5e-3 * 0.727e-3;
    const M_NODE: f64 = 7.07e-7;
    const R_SPH: f64 = 3.35e-3;
    const M_SPH: f64 = 4.4e-3;
    const GAP: f64 = 0.05e-3;

    pub(super) struct Sim {
    n: usize,
    x: Vec<f64>, y: Vec<f64>, z: Vec<f64>,
    vx: Vec<f64>, vy: Vec<f64>, vz: Vec<f64>,
    fx: Vec<f64>, fy: Vec<f64>, fz: Vec<f64>,
    // per-link force scratch for stencil kernel (index = lower node)
    hx: Vec<f64>, hy: Vec<f64>, hz: Vec<f64>,
    wx: Vec<f64>, wy: Vec<f64>, wz: Vec<f64>,
    links: Vec<(u32, u32)>,
    invm: Vec<f64>,
    c: [f64; 3], cv: [f64; 3],
    k: f64, kc: f64,
}

impl Sim {
    pub(super) fn new(n: usize, v0: f64) -> Sim {
        let nn = n * n;
        let off = (n as f64 - 1.0) / 2.0;
        let mut x = vec![0.0; nn];
        let mut y = vec![0.0; nn];
        for i in 0..nn {
            x[i] = ((i % n) as f64 - off) * L0;
            y[i] = ((i / n) as f64 - off) * L0;
        }
        let mut links = Vec::with_capacity(2 * n * (n - 1));
        for r in 0..n {
            for c in 0..n {
                let i = r * n + c;
                if c + 1 < n { links.push((i as u32, (i + 1) as u32)); }
                if r + 1 < n { links.push((i as u32, (i + n) as u32)); }
            }
        }
        let k = E * AREA / L0;
        let invm: Vec<f64> = (0..nn).map(|i| { let (r, c) = (i / n, i % n); if r == 0 || c == 0 || r == n - 1 || c == n - 1 { 0.0 } else { 1.0 / M_NODE } }).collect();
        Sim {
            n, x, y, z: vec![0.0; nn],
            vx: vec![0.0; nn], vy: vec![0.0; nn], vz: vec![0.0; nn],
            fx: vec![0.0; nn], fy: vec![0.0; nn], fz: vec![0.0; nn],
            hx: vec![0.0; nn], hy: vec![0.0; nn], hz: vec![0.0; nn],
            wx: vec![0.0; nn], wy: vec![0.0; nn], wz: vec![0.0; nn],
            links, invm, c: [0.0, 0.0, R_SPH + GAP], cv: [0.0, 0.0, -v0], k, kc: k,
        }
    }

    #[inline(always)]
    fn link_scale(&self, d2: f64) -> f64 {
        // tension-only: s = k (1 - L0/l) if l > L0 else 0 ; F_on_i = s * (xj - xi)
        let l = d2.sqrt();
        (self.k * (1.0 - L0 / l)).max(0.0)
    }

    #[inline(never)]
    pub(super) fn forces_edges(&mut self) {
        self.fx.fill(0.0); self.fy.fill(0.0); self.fz.fill(0.0);
        for &(i, j) in &self.links {
            let (i, j) = (i as usize, j as usize);
            let dx = self.x[j] - self.x[i];
            let dy = self.y[j] - self.y[i];
            let dz = self.z[j] - self.z[i];
            let s = self.link_scale(dx * dx + dy * dy + dz * dz);
            let (gx, gy, gz) = (s * dx, s * dy, s * dz);
            self.fx[i] += gx; self.fy[i] += gy; self.fz[i] += gz;
            self.fx[j] -= gx; self.fy[j] -= gy; self.fz[j] -= gz;
        }
    }

    #[inline(never)]
    pub(super) fn forces_stencil(&mut self) {
        let n = self.n;
        let nn = n * n;
        let k = self.k;
        // horizontal links: node i -> i+1 (row-wrap links join two fixed edge nodes: harmless)
        {
            let (x, y, z) = (&self.x, &self.y, &self.z);
            let (hx, hy, hz) = (&mut self.hx[..nn - 1], &mut self.hy[..nn - 1], &mut self.hz[..nn - 1]);
            for i in 0..nn - 1 {
                let dx = x[i + 1] - x[i];
                let dy = y[i + 1] - y[i];
                let dz = z[i + 1] - z[i];
                let l = (dx * dx + dy * dy + dz * dz).sqrt();
                let s = (k * (1.0 - L0 / l)).max(0.0);
                hx[i] = s * dx; hy[i] = s * dy; hz[i] = s * dz;
            }
        }
        {
            let (x, y, z) = (&self.x, &self.y, &self.z);
            let (wx, wy, wz) = (&mut self.wx[..nn - n], &mut self.wy[..nn - n], &mut self.wz[..nn - n]);
            for i in 0..nn - n {
                let dx = x[i + n] - x[i];
                let dy = y[i + n] - y[i];
                let dz = z[i + n] - z[i];
                let l = (dx * dx + dy * dy + dz * dz).sqrt();
                let s = (k * (1.0 - L0 / l)).max(0.0);
                wx[i] = s * dx; wy[i] = s * dy; wz[i] = s * dz;
            }
        }
        // gather onto interior nodes (rows 1..n-1): f_i = h_i - h_{i-1} + w_i - w_{i-n}
        for (f, h) in [(&mut self.fx, &self.hx), (&mut self.fy, &self.hy), (&mut self.fz, &self.hz)] {
            for i in 1..nn { f[i] = h[i] - h[i - 1]; }
        }
        for (f, w) in [(&mut self.fx, &self.wx), (&mut self.fy, &self.wy), (&mut self.fz, &self.wz)] {
            for i in n..nn { f[i] += w[i] - w[i - n]; }
        }
    }

    /// contact (penalty, scalar pass with cheap x/y prefilter) + flat vectorisable
    /// symplectic-Euler update; fixed nodes have inverse mass 0.
    #[inline(never)]
    pub(super) fn integrate(&mut self, dt: f64) {
        let r2 = R_SPH * R_SPH;
        let [cx, cy, cz] = self.c;
        let mut sf = [0.0f64; 3];
        for i in 0..self.x.len() {
            let dx = self.x[i] - cx;
            if dx.abs() >= R_SPH { continue; }
            let dy = self.y[i] - cy;
            if dy.abs() >= R_SPH { continue; }
            let dz = self.z[i] - cz;
            let d2 = dx * dx + dy * dy + dz * dz;
            if d2 < r2 && self.invm[i] > 0.0 {
                let d = d2.sqrt();
                let s = self.kc * (R_SPH - d) / d;
                self.fx[i] += s * dx; self.fy[i] += s * dy; self.fz[i] += s * dz;
                sf[0] -= s * dx; sf[1] -= s * dy; sf[2] -= s * dz;
            }
        }
        for (((x, v), f), im) in self.x.iter_mut().zip(self.vx.iter_mut()).zip(self.fx.iter()).zip(self.invm.iter()) {
            *v += dt * im * f; *x += dt * *v;
        }
        for (((x, v), f), im) in self.y.iter_mut().zip(self.vy.iter_mut()).zip(self.fy.iter()).zip(self.invm.iter()) {
            *v += dt * im * f; *x += dt * *v;
        }
        for (((x, v), f), im) in self.z.iter_mut().zip(self.vz.iter_mut()).zip(self.fz.iter()).zip(self.invm.iter()) {
            *v += dt * im * f; *x += dt * *v;
        }
        for d in 0..3 {
            self.cv[d] += dt * sf[d] / M_SPH;
            self.c[d] += dt * self.cv[d];
        }
    }
}
}

/// The floor's time per step, s, as `./run.sh` of `shared/bench/plain-springs`
/// takes it: a fresh [`stencil::Sim`] stepped 1000 steps of 0.1 µs (to
/// 100 µs). (Its cost varies over the run: the steps from 10 µs on, where
/// maille's rows are timed, cost about a fifth more than the run's mean.)
fn plain_springs_step() -> f64 {
    const STEPS: usize = 1000;
    let mut sim = stencil::Sim::new(105, 500.0);
    let start = Instant::now();
    for _ in 0..STEPS {
        sim.forces_stencil();
        sim.integrate(1e-7);
    }
    std::hint::black_box(&sim);
    start.elapsed().as_secs_f64() / STEPS as f64
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        f64::NAN
    } else {
        v[v.len() / 2]
    }
}

/// Rows from per-round seconds per step of each variant; ratios against
/// `reference(k)` of the same round.
fn rows(
    names: &[(String, usize, usize, usize)],
    seconds: &[Vec<f64>],
    reference: impl Fn(usize) -> usize,
) -> Vec<StepTiming> {
    names
        .iter()
        .enumerate()
        .map(|(k, (case, n, links, threads))| {
            let s = &seconds[k];
            let r = &seconds[reference(k)];
            StepTiming {
                case: case.clone(),
                nodes_per_side: *n,
                links: *links,
                threads: *threads,
                ns_per_link_step: median(s.clone()) * 1e9 / *links as f64,
                us_per_step: median(s.clone()) * 1e6,
                ratio: median(s.iter().zip(r).map(|(a, b)| a / b).collect()),
            }
        })
        .collect()
}

/// Steps per batch so that a batch lasts about `target` seconds.
fn batch_steps(state: &mut ImpactState, target: f64) -> Result<usize> {
    let t = time_steps(state, 2)?;
    Ok(((target / t.max(1e-9)) as usize).clamp(2, 200))
}

/// Runs the measurements; `progress` hears what is being timed.
///
/// # Errors
/// what building a benchmark sheet or stepping it refuses.
pub fn run_bench(settings: &BenchSettings, mut progress: impl FnMut(&str)) -> Result<BenchReport> {
    let vector_path = maille::simd::vector_path().name().to_string();
    let rounds = settings.rounds.max(1);
    let progress: &mut dyn FnMut(&str) = &mut progress;
    // Memory first, while the process holds nothing else.
    let memory = bench_memory(settings, progress)?;
    let switches = bench_switches(rounds, progress)?;
    let scaling = bench_scaling(settings, rounds, progress)?;
    let paper = bench_paper(settings, progress)?;
    let rest_skipping = bench_rest_skipping(settings, rounds, progress)?;
    let self_contact = bench_self_contact(settings, progress)?;
    let rapier = if settings.rapier {
        progress("rapier's soft body on the paper sheet");
        Some(rapier_soft_body(105, rounds.min(5))?)
    } else {
        None
    };
    progress("the machine: two threads on plain loops");
    let machine = machine_scaling(rounds.min(5));
    Ok(BenchReport {
        machine,
        vector_path,
        switches,
        scaling,
        rest_skipping,
        paper,
        self_contact,
        rapier,
        memory,
    })
}

/// A run of `s` to its end: wall time (s), steps, nodes and its self
/// contact's work.
fn self_contact_run(
    s: &Scenario,
) -> Result<(f64, u64, usize, Option<maille::sheet::SelfContactWork>)> {
    let start = Instant::now();
    let mut sim = Simulation::new(s)?;
    while sim.outcome().is_none() {
        sim.step()?;
    }
    let wall = start.elapsed().as_secs_f64();
    let sheet = sim.sheet();
    Ok((
        wall,
        sheet.totals().steps,
        sheet.network().nodes().len(),
        sheet.self_contact_work(),
    ))
}

/// Self contact: the paper case (105², edges, 600 m/s) with it on against
/// off, the paper's sheet in two layers 1 mm apart against one layer, and
/// thin rings (`r = 0.25 mm = 0.34·h`: links take part) against rings
/// just too thick for them (`0.30 mm = 0.41·h`), each pair of runs
/// interleaved.
fn bench_self_contact(
    settings: &BenchSettings,
    progress: &mut dyn FnMut(&str),
) -> Result<Vec<SelfContactTiming>> {
    let paper = Scenario::paper(SupportCase::Edges, 600.0);
    let on = Scenario {
        switches: maille::material::ModelSwitches::default(),
        ..paper.clone()
    };
    let mut two = on.clone();
    two.sheet.layers = 2;
    let radius = |r: f64| {
        let mut s = on.clone();
        s.sheet.contact_radius = Some(r);
        s
    };
    let cases = [
        ("the paper case, self contact on", "off", on.clone(), paper),
        ("two layers 1 mm apart", "one layer", two, on.clone()),
        (
            "thin rings 0.25 mm, with links",
            "0.30 mm",
            radius(0.25e-3),
            radius(0.30e-3),
        ),
    ];
    let mut rows = Vec::new();
    for (case, against, s, reference) in cases {
        progress(&format!("self contact: {case} against {against}"));
        let (mut walls, mut refs, mut ratios) = (Vec::new(), Vec::new(), Vec::new());
        let mut last = None;
        for _ in 0..settings.paper_runs.max(1) {
            let run = self_contact_run(&s)?;
            let (r, ..) = self_contact_run(&reference)?;
            walls.push(run.0);
            refs.push(r);
            ratios.push(run.0 / r);
            last = Some(run);
        }
        let (_, steps, nodes, work) = last.expect("one run at least");
        let work = work.unwrap_or_default();
        let node_steps = (steps.max(1) as f64) * nodes as f64;
        let (wall_s, reference_s) = (median(walls), median(refs));
        rows.push(SelfContactTiming {
            case: case.into(),
            against: against.into(),
            wall_s,
            reference_s,
            ratio: median(ratios),
            steps,
            nodes,
            rehashed_per_node_step: work.rehashed as f64 / node_steps,
            tested_per_node_step: work.pairs_tested as f64 / node_steps,
            pairs_near: work.pairs_near,
            link_pairs_near: work.link_pairs_near,
            added_ns_per_node_step: (wall_s - reference_s) * 1e9 / node_steps,
        });
    }
    Ok(rows)
}

/// The memory of the largest sheet: bytes a node and a link, and the
/// process's peak resident set.
fn bench_memory(
    settings: &BenchSettings,
    progress: &mut dyn FnMut(&str),
) -> Result<Option<MemoryUse>> {
    let memory = match settings.sizes.iter().max() {
        Some(&n) => {
            progress(&format!("memory: one {n} × {n} sheet"));
            let mut state = GridImpact::new(n).start()?;
            state.steps(10)?;
            let (bytes_per_node, bytes_per_link) = state.sheet.bytes_per_node_and_link();
            Some(MemoryUse {
                nodes_per_side: n,
                bytes_per_node,
                bytes_per_link,
                peak_resident_bytes: peak_resident(),
            })
        }
        None => None,
    };
    Ok(memory)
}

/// The switches, on the paper sheet 10 µs into the impact, beside the
/// plain spring stencil and with the contact's box filter off.
fn bench_switches(rounds: usize, progress: &mut dyn FnMut(&str)) -> Result<Vec<StepTiming>> {
    progress("switches: the paper sheet 10 µs into the impact");
    let full = ModelSwitches::default();
    let variants: Vec<(&str, ModelSwitches)> = vec![
        ("maille, full thermo-viscoplastic model", full),
        (
            "  conduction off (adiabatic)",
            ModelSwitches {
                conduction: false,
                ..full
            },
        ),
        (
            "  thermal off (isothermal)",
            ModelSwitches {
                thermal: false,
                conduction: false,
                ..full
            },
        ),
        (
            "  rupture off",
            ModelSwitches {
                rupture: false,
                ..full
            },
        ),
        (
            "  plasticity off (elastic, thermal off)",
            ModelSwitches::elastic(),
        ),
    ];
    let mut states = Vec::new();
    for (_, sw) in &variants {
        let mut state = GridImpact {
            switches: *sw,
            ..GridImpact::new(105)
        }
        .start()?;
        state.run_to(10e-6)?;
        states.push(state);
    }
    let links = states[0].sheet.network().links().len();
    let batch = 20;
    let mut seconds = vec![Vec::new(); variants.len() + 2];
    for _ in 0..rounds {
        seconds[0].push(plain_springs_step());
        for (k, state) in states.iter().enumerate() {
            let mut s = state.clone();
            seconds[k + 1].push(time_steps(&mut s, batch)?);
        }
        // The contact's box filter off, full model.
        let mut s = states[0].clone();
        let params = maille::contact::ContactParameters {
            aabb_filter: false,
            ..*s.sheet.contact_parameters()
        };
        s.sheet = s.sheet.with_contact_parameters(params);
        seconds[variants.len() + 1].push(time_steps(&mut s, batch)?);
    }
    let mut names = vec![("plain spring stencil (floor)".to_string(), 105, links, 1)];
    names.extend(
        variants
            .iter()
            .map(|(name, _)| (name.to_string(), 105, links, 1)),
    );
    names.push(("  contact box filter off".to_string(), 105, links, 1));
    let switches = rows(&names, &seconds, |_| 0);
    Ok(switches)
}

/// Scaling: each size at each thread count.
fn bench_scaling(
    settings: &BenchSettings,
    rounds: usize,
    progress: &mut dyn FnMut(&str),
) -> Result<Vec<StepTiming>> {
    let mut scaling = Vec::new();
    for &n in &settings.sizes {
        progress(&format!("scaling: {n} × {n}"));
        let mut states = Vec::new();
        for &t in &settings.threads {
            let mut state = GridImpact {
                threads: t,
                rest_skipping: false,
                ..GridImpact::new(n)
            }
            .start()?;
            state.steps(100)?;
            states.push(state);
        }
        let links = states[0].sheet.network().links().len();
        let steps = batch_steps(&mut states[0], 0.05)?;
        let rounds = if n >= 417 { rounds.min(5) } else { rounds };
        let mut seconds = vec![Vec::new(); states.len()];
        for _ in 0..rounds {
            for (k, s) in states.iter_mut().enumerate() {
                seconds[k].push(time_steps(s, steps)?);
            }
        }
        let names: Vec<_> = settings
            .threads
            .iter()
            .map(|&t| (format!("{n} × {n}"), n, links, t))
            .collect();
        scaling.extend(rows(&names, &seconds, |_| 0));
    }
    Ok(scaling)
}

/// The whole paper case (edges, 600 m/s), every thread count in turn.
fn bench_paper(
    settings: &BenchSettings,
    progress: &mut dyn FnMut(&str),
) -> Result<Vec<PaperTiming>> {
    let mut paper = Vec::new();
    let dir = std::env::temp_dir().join(format!("maille-bench-{}", std::process::id()));
    progress("the paper case, every thread count in turn");
    let mut walls = vec![Vec::new(); settings.threads.len()];
    let mut steps = vec![0; settings.threads.len()];
    let mut links = 0;
    for _ in 0..settings.paper_runs.max(1) {
        for (k, &t) in settings.threads.iter().enumerate() {
            let mut s = Scenario::paper(SupportCase::Edges, 600.0);
            s.threads = t;
            let start = Instant::now();
            let sim = Simulation::new(&s)?;
            links = sim.sheet().network().links().len();
            let out = sim.run()?;
            out.write(&dir)?;
            walls[k].push(start.elapsed().as_secs_f64());
            steps[k] = out.summary.steps;
        }
    }
    for (k, &t) in settings.threads.iter().enumerate() {
        let ratios = walls[0].iter().zip(&walls[k]).map(|(a, b)| a / b).collect();
        let wall_s = median(walls[k].clone());
        paper.push(PaperTiming {
            threads: t,
            wall_s,
            steps: steps[k],
            speed_up: median(ratios),
            ns_per_link_step: wall_s * 1e9 / (steps[k].max(1) as f64 * links as f64),
        });
    }
    let _ = std::fs::remove_dir_all(&dir);
    Ok(paper)
}

/// Skipping the nodes at rest: the paper case, and the first steps of the
/// impact on the largest sheet, on and off.
fn bench_rest_skipping(
    settings: &BenchSettings,
    rounds: usize,
    progress: &mut dyn FnMut(&str),
) -> Result<Vec<RestTiming>> {
    progress("rest skipping: the paper case, on and off");
    let mut rest_skipping = vec![rest_timing(
        "the paper case, edges, 600 m/s (105 × 105)".into(),
        settings.paper_runs.max(1),
        |skip| {
            let mut s = Scenario::paper(SupportCase::Edges, 600.0);
            s.rest_skipping = skip;
            let start = Instant::now();
            let mut sim = Simulation::new(&s)?;
            while sim.outcome().is_none() {
                sim.step()?;
            }
            let t = start.elapsed().as_secs_f64();
            Ok((t, sim.sheet().totals().steps, awake_fraction(sim.sheet())))
        },
    )?];
    if let Some(&n) = settings.sizes.iter().max() {
        progress(&format!("rest skipping: the first 50 steps on {n} × {n}"));
        let steps = 50;
        rest_skipping.push(rest_timing(
            format!("the first {steps} steps of the impact on {n} × {n}"),
            rounds.min(3),
            |skip| {
                let mut state = GridImpact {
                    rest_skipping: skip,
                    ..GridImpact::new(n)
                }
                .start()?;
                let t = time_steps(&mut state, steps)? * steps as f64;
                Ok((t, steps as u64, awake_fraction(&state.sheet)))
            },
        )?);
    }
    Ok(rest_skipping)
}

/// `rows` as lines of case, ns per link-step, µs per step and ratio.
fn step_rows(s: &mut String, rows: &[StepTiming]) {
    use std::fmt::Write;
    for r in rows {
        let _ = writeln!(
            s,
            "{:<46} {:>10.2} {:>10.1} {:>9.2}",
            r.case, r.ns_per_link_step, r.us_per_step, r.ratio
        );
    }
}

/// A [`RestTiming`] from `rounds` rounds of `run(true)` (rest skipping on)
/// then `run(false)`, each giving its seconds, steps and the fraction of the
/// nodes awake at its end.
fn rest_timing(
    case: String,
    rounds: usize,
    mut run: impl FnMut(bool) -> Result<(f64, u64, f64)>,
) -> Result<RestTiming> {
    let (mut on, mut off, mut ratio) = (Vec::new(), Vec::new(), Vec::new());
    let (mut steps, mut awake_at_end) = (0, 0.0);
    for _ in 0..rounds {
        let (t_on, s, awake) = run(true)?;
        let (t_off, _, _) = run(false)?;
        on.push(t_on);
        off.push(t_off);
        ratio.push(t_off / t_on);
        (steps, awake_at_end) = (s, awake);
    }
    Ok(RestTiming {
        case,
        steps,
        on_s: median(on),
        off_s: median(off),
        speed_up: median(ratio),
        awake_at_end,
    })
}

/// The fraction of a sheet's nodes the next step updates.
fn awake_fraction(sheet: &maille::sheet::Sheet) -> f64 {
    sheet.awake_nodes().len() as f64 / sheet.network().nodes().len() as f64
}

/// The peak resident memory of this process, bytes (Linux `VmHWM`).
pub fn peak_resident() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// rapier's soft body (tension-only edges) on the `n × n` sheet at the
/// paper's spacing, edges pinned, node masses the paper's, struck by the
/// paper's sphere at 600 m/s with the same step as maille takes; against
/// maille's full model on the same sheet.
#[cfg(feature = "rapier-f64")]
fn rapier_soft_body(n: usize, rounds: usize) -> Result<RapierTiming> {
    use maille::coupling::rapier::convert::vec_out;
    use maille::rapier::prelude::*;
    let mut maille = GridImpact {
        rest_skipping: false,
        ..GridImpact::new(n)
    }
    .start()?;
    maille.steps(20)?;
    let dt = maille.dt;
    let h = SquareGrid::paper().spacing();
    let grid = GridImpact::new(n).grid();
    let network = grid.build()?;
    let edges = maille::network::NodeSelection::edges(&network)?;
    let positions: Vec<_> = network.nodes().positions().iter().map(vec_out).collect();
    let mut world = PhysicsWorld::new();
    world.gravity = vec_out(DVec3::ZERO);
    world.integration_parameters.dt = dt;
    world.integration_parameters.normalized_max_linear_velocity = Real::MAX;
    let body = SoftBodyBuilder::new(positions)
        .edges(network.links().ends().to_vec())
        .tension_only()
        .particle_mass(grid.mass_per_node())
        .particle_radius(0.25 * h)
        .pinned_particles(edges.indices().iter().copied());
    world.insert_soft_body(body);
    let r = 3.35e-3;
    let ball = RigidBodyBuilder::dynamic()
        .translation(vec_out(DVec3::new(0.0, 0.0, -r - 0.25 * h)))
        .linvel(vec_out(DVec3::new(0.0, 0.0, 600.0)));
    let collider = ColliderBuilder::ball(r).mass(4.4e-3);
    world.insert(ball, collider);
    for _ in 0..3 {
        world.step();
    }
    let (mut rapier_s, mut maille_s) = (Vec::new(), Vec::new());
    for _ in 0..rounds {
        let start = Instant::now();
        for _ in 0..3 {
            world.step();
        }
        rapier_s.push(start.elapsed().as_secs_f64() / 3.0);
        maille_s.push(time_steps(&mut maille, 20)?);
    }
    let ratio = median(rapier_s.iter().zip(&maille_s).map(|(a, b)| a / b).collect());
    Ok(RapierTiming {
        nodes_per_side: n,
        rapier_ms_per_step: median(rapier_s) * 1e3,
        maille_ms_per_step: median(maille_s) * 1e3,
        ratio,
    })
}

#[cfg(not(feature = "rapier-f64"))]
fn rapier_soft_body(_n: usize, _rounds: usize) -> Result<RapierTiming> {
    Err(maille::error::MailleError::InvalidParameter {
        name: "rapier".into(),
        value: "true".into(),
        allowed: "false on the f32 build (the comparison is written against rapier3d-f64)",
    })
}

impl BenchReport {
    /// The report as the text tables `maille bench` prints.
    pub fn table(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(s, "hot passes: {}", self.vector_path);
        let _ = writeln!(
            s,
            "\none step of the 105 × 105 paper sheet, 10 µs into the 600 m/s edge impact, one thread"
        );
        let _ = writeln!(
            s,
            "{:<46} {:>10} {:>10} {:>9}",
            "", "ns/link", "µs/step", "× floor"
        );
        step_rows(&mut s, &self.switches);
        let _ = writeln!(
            s,
            "\nsheets at the paper's spacing, 100 steps into the same impact (full model, every node updated)"
        );
        let _ = writeln!(
            s,
            "{:<14} {:>10} {:>8} {:>10} {:>11} {:>9}",
            "sheet", "links", "threads", "ns/link", "ms/step", "speed-up"
        );
        for r in &self.scaling {
            let _ = writeln!(
                s,
                "{:<14} {:>10} {:>8} {:>10.2} {:>11.3} {:>9.2}",
                r.case,
                r.links,
                r.threads,
                r.ns_per_link_step,
                r.us_per_step * 1e-3,
                1.0 / r.ratio
            );
        }
        let _ = writeln!(
            s,
            "\nthe whole paper case (edges, 600 m/s, to perforation, history and summary written)"
        );
        let floor = self
            .switches
            .first()
            .map_or(f64::NAN, |r| r.ns_per_link_step);
        for p in &self.paper {
            let _ = writeln!(
                s,
                "  {} thread(s): {:.3} s, {} steps, {:.2} ns/link-step ({:.2}× floor), speed-up {:.2}",
                p.threads,
                p.wall_s,
                p.steps,
                p.ns_per_link_step,
                p.ns_per_link_step / floor,
                p.speed_up
            );
        }
        if !self.self_contact.is_empty() {
            let _ = writeln!(
                s,
                "\ncontact between a sheet's own nodes (interleaved runs to the end; the broad phase's work in nodes hashed again, the narrow phase's in pairs measured)"
            );
            let _ = writeln!(
                s,
                "{:<34} {:>10} {:>8} {:>8} {:>7} {:>10} {:>10} {:>10} {:>10} {:>11}",
                "",
                "against",
                "case, s",
                "ref, s",
                "ratio",
                "rehash/n·st",
                "tested/n·st",
                "near",
                "links near",
                "+ns/node·st"
            );
            for r in &self.self_contact {
                let _ = writeln!(
                    s,
                    "{:<34} {:>10} {:>8.3} {:>8.3} {:>7.2} {:>10.4} {:>10.4} {:>10} {:>10} {:>11.1}",
                    r.case,
                    r.against,
                    r.wall_s,
                    r.reference_s,
                    r.ratio,
                    r.rehashed_per_node_step,
                    r.tested_per_node_step,
                    r.pairs_near,
                    r.link_pairs_near,
                    r.added_ns_per_node_step
                );
            }
        }
        if !self.rest_skipping.is_empty() {
            let _ = writeln!(
                s,
                "\nnodes at rest skipped, against every node updated (same results to the bit)"
            );
            let _ = writeln!(
                s,
                "{:<46} {:>6} {:>9} {:>9} {:>9} {:>7}",
                "", "steps", "on, s", "off, s", "speed-up", "awake"
            );
            for r in &self.rest_skipping {
                let _ = writeln!(
                    s,
                    "{:<46} {:>6} {:>9.3} {:>9.3} {:>9.2} {:>6.0}%",
                    r.case,
                    r.steps,
                    r.on_s,
                    r.off_s,
                    r.speed_up,
                    100.0 * r.awake_at_end
                );
            }
        }
        if let Some(r) = &self.rapier {
            let _ = writeln!(
                s,
                "\nrapier's soft body (tension-only edges) on the {0} × {0} sheet, same step and projectile:\n  rapier {1:.3} ms/step, maille {2:.3} ms/step: rapier takes {3:.0}× as long",
                r.nodes_per_side, r.rapier_ms_per_step, r.maille_ms_per_step, r.ratio
            );
        }
        let _ = writeln!(
            s,
            "\nthe machine itself, two threads over one: {:.2}× on arithmetic, {:.2}× on a memory stream",
            self.machine.compute_bound, self.machine.memory_bound
        );
        if let Some(m) = &self.memory {
            let peak = m
                .peak_resident_bytes
                .map_or("n/a".to_string(), |b| format!("{:.0} MB", b as f64 / 1e6));
            let _ = writeln!(
                s,
                "\nmemory: {} B per node, {} B per link; peak resident {peak} with one {n} × {n} sheet",
                m.bytes_per_node,
                m.bytes_per_link,
                n = m.nodes_per_side,
            );
        }
        s
    }
}
