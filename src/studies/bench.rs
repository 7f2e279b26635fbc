//! The speed of a step: nanoseconds per link-step by sheet size, model
//! switch and thread count, the whole paper case's wall time, the memory a
//! sheet holds, and rapier's own soft bodies on the same sheet.
//!
//! Times are medians over rounds; in each round every variant of a table
//! runs one batch in turn, so that the ratios compare batches run side by
//! side on a shared, noisy machine (each ratio is the median of the
//! per-round ratios).

use super::impact::{GridImpact, ImpactState};
use crate::error::Result;
use crate::material::ModelSwitches;
use crate::network::SquareGrid;
use crate::scenario::{Scenario, SupportCase};
use crate::simulation::Simulation;
use glam::DVec3;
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
    /// The instruction set of the hot passes (`avx2` or `baseline`).
    pub vector_path: String,
    /// The paper sheet 10 µs into the 600 m/s edge impact, one thread: a
    /// plain linear spring network (the floor), then maille with each part
    /// of the model switched off in turn.
    pub switches: Vec<StepTiming>,
    /// Sheets of each size at the paper's spacing, 100 steps into the same
    /// impact, on each thread count, every node updated (rest skipping off).
    pub scaling: Vec<StepTiming>,
    /// Skipping the nodes at rest, on against off.
    pub rest_skipping: Vec<RestTiming>,
    /// The whole paper case.
    pub paper: Vec<PaperTiming>,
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

/// The floor: linear springs on the same grid, kick–drift–kick over
/// coordinate arrays, no contact and no material state.
struct PlainSprings {
    ends: Vec<[u32; 2]>,
    rest: Vec<f64>,
    k: f64,
    x: [Vec<f64>; 3],
    v: [Vec<f64>; 3],
    f: [Vec<f64>; 3],
}

impl PlainSprings {
    fn new() -> Result<Self> {
        let network = SquareGrid::paper().build()?;
        let links = network.links();
        let rest = links.rest_lengths().to_vec();
        let k = 70e9 * links.areas()[0] / rest[0];
        let positions = network.nodes().positions();
        let [x, y, z] = positions.components().map(|c| c.to_vec());
        // a loaded state: a smooth bump, every spring stretched
        let z = z
            .iter()
            .zip(&x)
            .zip(&y)
            .map(|((_, x), y)| 1e-3 * (-(x * x + y * y) / 4e-4).exp())
            .collect();
        let n = x.len();
        Ok(Self {
            ends: links.ends().to_vec(),
            rest,
            k,
            x: [x, y, z],
            v: [vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            f: [vec![0.0; n], vec![0.0; n], vec![0.0; n]],
        })
    }

    #[inline(always)]
    fn step(&mut self) {
        let (inv_m, dt) = (1.0 / 7.0748e-7, 1e-9);
        for c in 0..3 {
            for (v, f) in self.v[c].iter_mut().zip(&self.f[c]) {
                *v += (0.5 * dt * inv_m) * f;
            }
            for (x, v) in self.x[c].iter_mut().zip(&self.v[c]) {
                *x += dt * v;
            }
            self.f[c].fill(0.0);
        }
        for (l, &[a, b]) in self.ends.iter().enumerate() {
            let (a, b) = (a as usize, b as usize);
            let d = DVec3::new(
                self.x[0][b] - self.x[0][a],
                self.x[1][b] - self.x[1][a],
                self.x[2][b] - self.x[2][a],
            );
            let len = d.length();
            let t = self.k * (len - self.rest[l]) / len * d;
            for (c, t) in t.to_array().into_iter().enumerate() {
                self.f[c][a] += t;
                self.f[c][b] -= t;
            }
        }
        for c in 0..3 {
            for (v, f) in self.v[c].iter_mut().zip(&self.f[c]) {
                *v += (0.5 * dt * inv_m) * f;
            }
        }
    }

    fn time(&mut self, steps: usize) -> f64 {
        let start = Instant::now();
        for _ in 0..steps {
            crate::simd::run(&FloorStep(std::sync::Mutex::new(&mut *self)), 0);
        }
        start.elapsed().as_secs_f64() / steps as f64
    }
}

/// One step of the floor, on the vector path.
struct FloorStep<'a>(std::sync::Mutex<&'a mut PlainSprings>);

impl crate::simd::Phase for FloorStep<'_> {
    #[inline(always)]
    fn run(&self, _member: usize) {
        self.0.lock().expect("one thread").step();
    }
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
pub fn run_bench(settings: &BenchSettings, mut progress: impl FnMut(&str)) -> Result<BenchReport> {
    let vector_path = crate::simd::vector_path().name().to_string();
    let rounds = settings.rounds.max(1);

    // 0. Memory of the largest sheet, first, while the process holds
    // nothing else.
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

    // 1. The switches, on the paper sheet 10 µs into the impact.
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
    let mut springs = PlainSprings::new()?;
    let batch = 20;
    let mut seconds = vec![Vec::new(); variants.len() + 2];
    for _ in 0..rounds {
        seconds[0].push(springs.time(batch));
        for (k, state) in states.iter().enumerate() {
            let mut s = state.clone();
            seconds[k + 1].push(time_steps(&mut s, batch)?);
        }
        // The contact's box filter off, full model.
        let mut s = states[0].clone();
        let params = crate::contact::ContactParameters {
            aabb_filter: false,
            ..*s.sheet.contact_parameters()
        };
        s.sheet = s.sheet.with_contact_parameters(params);
        seconds[variants.len() + 1].push(time_steps(&mut s, batch)?);
    }
    let mut names = vec![("plain linear springs (floor)".to_string(), 105, links, 1)];
    names.extend(
        variants
            .iter()
            .map(|(name, _)| (name.to_string(), 105, links, 1)),
    );
    names.push(("  contact box filter off".to_string(), 105, links, 1));
    let switches = rows(&names, &seconds, |_| 0);

    // 2. Scaling.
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

    // 3. The whole paper case.
    let mut paper = Vec::new();
    let dir = std::env::temp_dir().join(format!("maille-bench-{}", std::process::id()));
    for &t in &settings.threads {
        progress(&format!("the paper case, {t} thread(s)"));
        let mut s = Scenario::paper(SupportCase::Edges, 600.0);
        s.threads = t;
        let (mut walls, mut steps) = (Vec::new(), 0);
        for _ in 0..settings.paper_runs.max(1) {
            let start = Instant::now();
            let out = Simulation::new(&s)?.run()?;
            out.write(&dir)?;
            walls.push(start.elapsed().as_secs_f64());
            steps = out.summary.steps;
        }
        paper.push(PaperTiming {
            threads: t,
            wall_s: median(walls),
            steps,
        });
    }
    let _ = std::fs::remove_dir_all(&dir);

    // 4. Skipping the nodes at rest: the paper case, and the first steps of
    // the impact on the largest sheet.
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

    // 5. rapier's soft body on the paper sheet.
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
        rapier,
        memory,
    })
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
fn awake_fraction(sheet: &crate::sheet::Sheet) -> f64 {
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
    use crate::coupling::rapier::convert::vec_out;
    use crate::rapier::prelude::*;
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
    let edges = crate::network::NodeSelection::edges(&network)?;
    let positions: Vec<_> = network.nodes().positions().iter().map(vec_out).collect();
    let mut world = PhysicsWorld::new();
    world.gravity = vec_out(DVec3::ZERO);
    world.integration_parameters.dt = dt;
    world.integration_parameters.normalized_max_linear_velocity = Real::MAX;
    let body = SoftBodyBuilder::new(positions)
        .edges(network.links().ends().to_vec())
        .tension_only()
        .particle_mass(grid.node_mass)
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
    Err(crate::error::MailleError::InvalidParameter {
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
        for p in &self.paper {
            let _ = writeln!(
                s,
                "  {} thread(s): {:.3} s, {} steps",
                p.threads, p.wall_s, p.steps
            );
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
