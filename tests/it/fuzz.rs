//! Fuzz and soak, seeded so a failure is replayed by its seed.
//!
//! **Fuzz**: scenario texts (the template and the shipped scenarios) and
//! network files, mutated at random — numbers made extreme, lines dropped,
//! doubled or cut, keys renamed, bytes inserted — must be refused with a
//! message, or run (a few steps, on small sheets) to a finite result or a
//! failure that says why. Never a panic, never a "complete" run with a
//! non-finite figure.
//!
//! **Soak**: random *valid* small scenarios (speeds, masses, shapes,
//! obliquity, supports, model switches, integrators, threads) each run
//! briefly: no panic, a finite state and a closed ledger.
//!
//! **Plans, V50, checkpoints**: mutated sweep plans are refused with a
//! message or resolve to at most `MAX_CASES` distinct, checked cases;
//! random `v50` arguments are refused or searched to a bracket no wider
//! than asked; mutated checkpoint bytes are refused, or (a change that
//! changed nothing) resume to the same run.
//!
//! The suite runs 400 fuzz cases and 150 soak scenarios; the long versions:
//! `MAILLE_FUZZ_CASES=100000 MAILLE_SOAK_CASES=5000 cargo test --release fuzz`
//! (and `MAILLE_FUZZ_SEED` / `MAILLE_SOAK_SEED` to start elsewhere;
//! `MAILLE_FUZZ_REPORT=1` / `MAILLE_SOAK_REPORT=1` with `-- --nocapture`
//! print the tallies, `MAILLE_SOAK_REPORT=toml` each failed scenario), and
//! `MAILLE_PLAN_CASES`, `MAILLE_V50_CASES`, `MAILLE_CHECKPOINT_CASES`
//! (default 300, 40, 400) with `MAILLE_FUZZ_REPORT=1` for the others.

use maille::integrators::IntegratorSettings;
use maille::scenario::{
    PAPER_FILES, ProjectileShape, Scenario, SupportCase, Supports, TEMPLATE, parse,
};
use maille::simulation::{RunStatus, Simulation};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;

/// xorshift64*: small, seeded, the same on every machine.
struct Rng(u64);

impl Rng {
    fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    /// Uniform in `[lo, hi)`.
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Log-uniform in `[lo, hi)`.
    fn log_uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.uniform(lo.ln(), hi.ln()).exp()
    }
    fn pick<'a, T: ?Sized>(&mut self, items: &'a [&'a T]) -> &'a T {
        items[self.below(items.len())]
    }
}

fn env_count(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

const EXTREME: &[&str] = &[
    "0",
    "-1",
    "1e308",
    "-1e308",
    "1e-320",
    "nan",
    "inf",
    "-inf",
    "18446744073709551615",
    "4294967296",
    "1e9",
    "2",
    "0.5",
    "\"x\"",
    "[]",
    "{}",
    "true",
    "-0.0",
    "1e-9",
    "46000",
];

/// One random mutation of `text`.
fn mutate(text: &str, rng: &mut Rng) -> String {
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    if lines.is_empty() {
        lines.push(String::new());
    }
    let at = rng.below(lines.len());
    match rng.below(8) {
        // A value made extreme.
        0..=2 => {
            if let Some(eq) = lines[at].find('=') {
                let key = lines[at][..eq].to_string();
                lines[at] = format!("{key}= {}", rng.pick(EXTREME));
            }
        }
        // A line dropped, doubled or moved.
        3 => {
            lines.remove(at);
        }
        4 => {
            let l = lines[at].clone();
            lines.insert(rng.below(lines.len() + 1), l);
        }
        // A key renamed.
        5 => {
            if let Some(eq) = lines[at].find('=') {
                let value = lines[at][eq..].to_string();
                lines[at] = format!(
                    "{}{value}",
                    rng.pick(&["foo ", "kind ", "radius ", "x\u{0}y ", "ü "])
                );
            }
        }
        // Bytes inserted, or the text cut.
        6 => {
            let l = &mut lines[at];
            let cut = l
                .char_indices()
                .nth(rng.below(l.chars().count() + 1))
                .map_or(l.len(), |(i, _)| i);
            l.insert_str(
                cut,
                rng.pick(&["\u{0}", "\"", "[", "]]", "=", "\u{feff}", "#", "\\"]),
            );
        }
        _ => {
            lines.truncate(at);
        }
    }
    lines.join("\n")
}

/// Checks one scenario text: refused with a message, or run briefly to a
/// finite result or a failure that says why.
fn check_text(text: &str, file: &Path) -> &'static str {
    let scenario = match parse(text, file) {
        Err(e) => {
            assert!(!e.to_string().trim().is_empty(), "an empty message");
            return "refused when read";
        }
        Ok(s) => s,
    };
    // Keep the runs small: larger sheets are checked, not stepped.
    let small = scenario.network_file.is_some() || scenario.sheet.nodes_per_side <= 61;
    if !small || scenario.projectiles.len() > 4 {
        return "accepted, too large to step here";
    }
    let mut s = scenario;
    s.end.max_steps = Some(20);
    s.threads = s.threads.min(2);
    let sim = match Simulation::new(&s) {
        Err(e) => {
            assert!(!e.to_string().trim().is_empty());
            return "refused when built";
        }
        Ok(sim) => sim,
    };
    let out = sim.run_until(&std::sync::atomic::AtomicBool::new(false));
    let summary = &out.summary;
    match summary.status {
        RunStatus::Failed => {
            assert!(summary.reason.as_deref().is_some_and(|r| !r.is_empty()));
            "ran, failed with a reason"
        }
        _ => {
            for (name, v) in [
                ("final velocity", summary.final_velocity_m_s),
                ("max temperature", summary.max_temperature_k),
                ("balance error", summary.energy_balance_error),
                ("end time", summary.end_time_s),
            ] {
                assert!(v.is_finite(), "{name} = {v} in a {:?} run", summary.status);
            }
            "ran to a finite end"
        }
    }
}

#[test]
fn mutated_scenarios_are_refused_or_run_to_a_finite_end() {
    let cases = env_count("MAILLE_FUZZ_CASES", 400);
    let seed = env_count("MAILLE_FUZZ_SEED", 1);
    let dir = std::env::temp_dir().join(format!("maille-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // Small sheets, so that the texts that stay valid run quickly.
    let mut corpus: Vec<String> =
        vec![TEMPLATE.replace("nodes_per_side = 105", "nodes_per_side = 15")];
    for (_, text) in PAPER_FILES {
        corpus.push(format!("{text}\n[sheet]\nnodes_per_side = 13\n"));
    }
    let network = "{\"nodes\": [{\"position\": [0, 0, 0]}, {\"position\": [0.001, 0, 0]}, \
                   {\"position\": [0, 0.001, 0]}], \"links\": [{\"a\": 0, \"b\": 1}, {\"a\": 0, \"b\": 2}]}";
    let net_path = dir.join("net.json");
    corpus.push(format!(
        "name = \"net\"\nnetwork_file = {:?}\n[[supports]]\nkind = \"nodes\"\nname = \"pin\"\nindices = [1, 2]\n\
         [[projectiles]]\naim = [0.0, 0.0, 0.0]\nspeed = 100.0\n[projectiles.shape]\nkind = \"ball\"\nradius = 0.0005\n",
        net_path.display().to_string()
    ));
    let mut tally = std::collections::BTreeMap::<&str, u64>::new();
    for k in 0..cases {
        let mut rng = Rng::new(seed + k);
        // Mutated network file under the last corpus entry.
        let net = if rng.below(4) == 0 {
            mutate(network, &mut rng)
        } else {
            network.to_string()
        };
        std::fs::write(&net_path, &net).unwrap();
        let mut text = corpus[rng.below(corpus.len())].clone();
        for _ in 0..1 + rng.below(3) {
            text = mutate(&text, &mut rng);
        }
        let file = dir.join("fuzz.toml");
        let outcome = catch_unwind(AssertUnwindSafe(|| check_text(&text, &file)));
        match outcome {
            Ok(kind) => *tally.entry(kind).or_default() += 1,
            Err(_) => panic!(
                "case {k} (MAILLE_FUZZ_SEED={} MAILLE_FUZZ_CASES=1) failed on:\n{text}\nnetwork: {net}",
                seed + k
            ),
        }
    }
    if std::env::var("MAILLE_FUZZ_REPORT").is_ok() {
        eprintln!("fuzz: {cases} cases from seed {seed}: {tally:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A random valid small scenario.
fn random_scenario(rng: &mut Rng) -> Scenario {
    let corners = rng.below(3) == 0;
    let speed = rng.log_uniform(30.0, 3000.0);
    let mut s = Scenario::paper(
        if corners {
            SupportCase::Corners
        } else {
            SupportCase::Edges
        },
        speed,
    );
    s.name = "soak".into();
    let n = 11 + 2 * rng.below(11);
    s.sheet.nodes_per_side = n;
    s.sheet.side = 0.076 * (n as f64 - 1.0) / 104.0 * rng.uniform(0.7, 1.5);
    let p = &mut s.projectiles[0];
    p.mass = rng.log_uniform(1e-5, 1e-1);
    let r = rng.uniform(1.5e-3, 5e-3);
    p.shape = match rng.below(5) {
        0 => ProjectileShape::Cuboid {
            half_extents: maille::glam::DVec3::new(r, r * rng.uniform(0.5, 1.5), r),
        },
        1 => ProjectileShape::Cylinder {
            radius: r,
            half_length: r * rng.uniform(0.5, 2.0),
        },
        2 => ProjectileShape::Capsule {
            radius: r,
            half_length: r * rng.uniform(0.2, 2.0),
        },
        3 => ProjectileShape::Cone {
            radius: r,
            half_height: r * rng.uniform(0.5, 2.0),
        },
        _ => ProjectileShape::Ball { radius: r },
    };
    let tilt = rng.uniform(0.0, 1.0);
    let turn = rng.uniform(0.0, std::f64::consts::TAU);
    p.direction = maille::glam::DVec3::new(tilt * turn.cos(), tilt * turn.sin(), 1.0);
    p.aim = maille::glam::DVec3::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), 0.0) * 1e-3;
    p.angular_velocity = maille::glam::DVec3::new(0.0, 0.0, rng.uniform(-1e4, 1e4));
    if rng.below(4) == 0 {
        let centre = (n / 2 * n + n / 2) as u32;
        s.supports.push(Supports::Nodes {
            name: "pin".into(),
            indices: vec![centre + 2, centre - 2],
        });
    }
    s.switches.plasticity = rng.below(6) != 0;
    s.switches.thermal = rng.below(6) != 0;
    s.switches.conduction = rng.below(4) != 0;
    s.switches.rupture = rng.below(6) != 0;
    s.material.yield_stress *= rng.log_uniform(0.3, 3.0);
    s.material.rupture_plastic_strain *= rng.log_uniform(0.3, 3.0);
    if rng.below(5) == 0 {
        s.integrator = IntegratorSettings::implicit_midpoint();
    }
    s.threads = 1 + rng.below(2);
    s.rest_skipping = rng.below(3) != 0;
    s.end.t_end = 4e-6;
    s.end.max_steps = Some(if s.integrator.name() == "implicit-midpoint" {
        25
    } else {
        80
    });
    s
}

#[test]
fn random_valid_scenarios_run_finite_with_a_closed_ledger() {
    let cases = env_count("MAILLE_SOAK_CASES", 150);
    let seed = env_count("MAILLE_SOAK_SEED", 1);
    let mut worst = 0.0_f64;
    let mut failed = Vec::new();
    for k in 0..cases {
        let mut rng = Rng::new(seed + k);
        let scenario = random_scenario(&mut rng);
        let run = catch_unwind(AssertUnwindSafe(|| {
            let sim = Simulation::new(&scenario).expect("a valid scenario is accepted");
            sim.run_until(&std::sync::atomic::AtomicBool::new(false))
        }));
        let out = run.unwrap_or_else(|_| {
            panic!(
                "case {k} (MAILLE_SOAK_SEED={}) panicked:\n{}",
                seed + k,
                maille::scenario::to_toml(&scenario)
            )
        });
        let s = &out.summary;
        let replay = || {
            format!(
                "case {k} (MAILLE_SOAK_SEED={} MAILLE_SOAK_CASES=1): {:?} {:?}\n{}",
                seed + k,
                s.status,
                s.reason,
                maille::scenario::to_toml(&scenario)
            )
        };
        // A run may end `failed` only with a typed contact refusal (the
        // projection found no converged or dissipative capture, or a body
        // crossed a node unseen), said in its reason; never unstable.
        if s.status == RunStatus::Failed {
            let reason = s.reason.clone().unwrap_or_default();
            assert!(
                reason.starts_with("contact did not converge")
                    || reason.starts_with("contact with")
                    || reason.starts_with("energy created")
                    || reason.starts_with("a body passed through node"),
                "{}",
                replay()
            );
            failed.push(format!("case {k} (seed {}): {reason}", seed + k));
            if std::env::var("MAILLE_SOAK_REPORT").as_deref() == Ok("toml") {
                failed.push(maille::scenario::to_toml(&scenario));
            }
        }
        assert!(
            s.final_velocity_m_s.is_finite() && s.max_temperature_k.is_finite(),
            "{}",
            replay()
        );
        assert!(
            s.energy_balance_error.abs() < 1e-2,
            "{}: ledger {}",
            replay(),
            s.energy_balance_error
        );
        worst = worst.max(s.energy_balance_error.abs());
    }
    // The soak's wild corners (bodies spun to 10⁵ rad/s, cones at 2 km/s on
    // 11² sheets) may refuse a step; most must run.
    assert!(
        failed.len() * 100 <= 3 * cases as usize,
        "{} of {cases} runs failed:\n{}",
        failed.len(),
        failed.join("\n")
    );
    assert!(worst > 0.0, "no run exchanged any energy");
    if std::env::var("MAILLE_SOAK_REPORT").is_ok() {
        eprintln!(
            "soak: {cases} cases from seed {seed}, {} failed, worst ledger error {worst:.3e}\n{}",
            failed.len(),
            failed.join("\n")
        );
    }
}

/// The tally of a fuzz target, printed under `MAILLE_FUZZ_REPORT`.
fn report(what: &str, cases: u64, seed: u64, tally: &std::collections::BTreeMap<&str, u64>) {
    if std::env::var("MAILLE_FUZZ_REPORT").is_ok() {
        eprintln!("{what}: {cases} cases from seed {seed}: {tally:?}");
    }
}

#[test]
fn mutated_sweep_plans_are_refused_or_resolve_to_distinct_checked_cases() {
    use maille::sweep::{MAX_CASES, Sweep};
    let cases = env_count("MAILLE_PLAN_CASES", 300);
    let seed = env_count("MAILLE_FUZZ_SEED", 1);
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("scenarios/sweeps");
    let file = root.join("fuzz-plan.toml");
    let corpus = [
        std::fs::read_to_string(root.join("speed-by-support.toml")).unwrap(),
        "[scenario]\nname = \"p\"\n[scenario.sheet]\nnodes_per_side = 9\n[[axes]]\n\
         key = \"projectiles.0.speed\"\nfrom = 100.0\nto = 900.0\nstep = 100.0\n[[axes]]\n\
         key = \"material.yield_stress\"\nrandom = { distribution = \"normal\", mean = 1.5e8, \
         sd = 1e7, samples = 3, seed = 4 }\n"
            .to_string(),
        "combine = \"zip\"\n[scenario]\nname = \"z\"\n[[axes]]\nkey = \"projectiles.0.speed\"\n\
         values = [300.0, 400.0]\n[[axes]]\nkey = \"supports.0.kind\"\nvalues = [\"edges\", \"edges\"]\n"
            .to_string(),
    ];
    let mut tally = std::collections::BTreeMap::<&str, u64>::new();
    for k in 0..cases {
        let mut rng = Rng::new(seed + k);
        let mut text = corpus[rng.below(corpus.len())].clone();
        for _ in 0..1 + rng.below(3) {
            text = mutate(&text, &mut rng);
        }
        let outcome = catch_unwind(AssertUnwindSafe(|| match Sweep::parse(&text, &file) {
            Err(e) => {
                assert!(!e.to_string().trim().is_empty(), "an empty message");
                "refused"
            }
            Ok(sweep) => {
                assert!(!sweep.cases.is_empty() && sweep.cases.len() <= MAX_CASES);
                let mut hashes: Vec<&str> = sweep.cases.iter().map(|c| c.hash.as_str()).collect();
                hashes.sort_unstable();
                hashes.dedup();
                assert_eq!(hashes.len(), sweep.cases.len(), "two cases share a folder");
                for c in &sweep.cases {
                    assert_eq!(c.values.len(), sweep.keys.len());
                    c.scenario.validate().expect("every case is checked");
                }
                "resolved"
            }
        }));
        match outcome {
            Ok(kind) => *tally.entry(kind).or_default() += 1,
            Err(_) => panic!(
                "plan case {k} (MAILLE_FUZZ_SEED={}) failed on:\n{text}",
                seed + k
            ),
        }
    }
    report("plans", cases, seed, &tally);
    assert!(
        tally.contains_key("refused") && tally.contains_key("resolved"),
        "{tally:?}"
    );
}

#[test]
fn random_v50_arguments_are_refused_or_searched_to_the_bracket_asked() {
    use maille::sweep::ballistic_limit;
    let cases = env_count("MAILLE_V50_CASES", 16);
    let seed = env_count("MAILLE_FUZZ_SEED", 1);
    // An 11² sheet of the paper's spacing: V50 about 137 m/s, a search in
    // about a second.
    let mut base = Scenario::paper(SupportCase::Edges, 600.0);
    base.sheet.nodes_per_side = 11;
    base.sheet.side = 0.0073;
    base.end.t_end = 3e-5;
    let speeds = [
        -1.0,
        0.0,
        1e-300,
        1.0,
        50.0,
        200.0,
        900.0,
        3e3,
        1e308,
        f64::NAN,
        f64::INFINITY,
    ];
    let mut tally = std::collections::BTreeMap::<&str, u64>::new();
    for k in 0..cases {
        let mut rng = Rng::new(seed + k);
        let from = if rng.below(2) == 0 {
            speeds[rng.below(speeds.len())]
        } else {
            rng.log_uniform(1.0, 300.0)
        };
        let to = if rng.below(2) == 0 {
            speeds[rng.below(speeds.len())]
        } else {
            rng.log_uniform(300.0, 3000.0)
        };
        let resolution = match rng.below(4) {
            0 => speeds[rng.below(speeds.len())],
            1 => rng.log_uniform(1e-16, 1e-9) * to.abs(),
            _ => rng.log_uniform(1e-2, 1e3),
        };
        let fit_points = [0, 1, 3, 6, 101, 1_000_000_000, usize::MAX][rng.below(7)];
        let stop = std::sync::atomic::AtomicBool::new(false);
        let mut runs = 0usize;
        let outcome = catch_unwind(AssertUnwindSafe(|| {
            match ballistic_limit(&base, from, to, resolution, fit_points, &stop, |_| {
                runs += 1
            }) {
                Err(e) => {
                    assert!(!e.to_string().trim().is_empty());
                    "refused"
                }
                Ok(l) => {
                    assert!(!l.interrupted);
                    assert!(l.bracket_m_s.1 - l.bracket_m_s.0 <= resolution);
                    assert!(l.runs.len() <= 2 + 64 + fit_points, "{} runs", l.runs.len());
                    "searched"
                }
            }
        }));
        match outcome {
            Ok(kind) => *tally.entry(kind).or_default() += 1,
            Err(_) => panic!(
                "v50 case {k} (MAILLE_FUZZ_SEED={}): from {from} to {to} resolution {resolution} \
                 fit points {fit_points}",
                seed + k
            ),
        }
        assert!(runs <= 2 + 64 + 100, "{runs} runs");
    }
    report("v50", cases, seed, &tally);
}

#[test]
fn mutated_checkpoint_bytes_are_refused_or_resume_the_same_run() {
    use maille::simulation::Checkpoint;
    let cases = env_count("MAILLE_CHECKPOINT_CASES", 400);
    let seed = env_count("MAILLE_FUZZ_SEED", 1);
    let mut s = Scenario::paper(SupportCase::Edges, 600.0);
    s.sheet.nodes_per_side = 11;
    s.end.t_end = 8e-6;
    let bytes_at = |steps: u64| {
        let mut sim = Simulation::new(&s).unwrap();
        for _ in 0..steps {
            sim.step().unwrap();
        }
        let path = std::env::temp_dir().join(format!(
            "maille-fuzz-checkpoint-{steps}-{}.bin",
            std::process::id()
        ));
        sim.checkpoint().unwrap().write(&path).unwrap();
        let b = std::fs::read(&path).unwrap();
        let _ = std::fs::remove_file(&path);
        b
    };
    let (good, other) = (bytes_at(40), bytes_at(70));
    let whole = Simulation::new(&s).unwrap().run().unwrap();
    let mut tally = std::collections::BTreeMap::<&str, u64>::new();
    for k in 0..cases {
        let mut rng = Rng::new(seed + k);
        let mut b = good.clone();
        match rng.below(6) {
            0 => {
                for _ in 0..1 + rng.below(4) {
                    let at = rng.below(b.len());
                    b[at] ^= 1 << rng.below(8);
                }
            }
            1 => b.truncate(rng.below(b.len())),
            2 => b.extend((0..1 + rng.below(64)).map(|_| rng.next() as u8)),
            3 => {
                // a piece of another checkpoint over this one
                let at = rng.below(b.len().min(other.len()));
                let len = (1 + rng.below(256)).min(b.len() - at).min(other.len() - at);
                b[at..at + len].copy_from_slice(&other[at..at + len]);
            }
            4 => {
                let at = rng.below(b.len());
                let len = (1 + rng.below(64)).min(b.len() - at);
                b[at..at + len].fill(0);
            }
            _ => {}
        }
        let outcome = catch_unwind(AssertUnwindSafe(|| match Checkpoint::from_bytes(&b) {
            Err(why) => {
                assert!(!why.trim().is_empty());
                assert!(b != good, "the checkpoint as written was refused: {why}");
                "refused"
            }
            Ok(c) => {
                // Only a change that changed nothing gets here.
                assert!(b == good, "changed bytes were accepted");
                let out = Simulation::resume(c).unwrap().run().unwrap();
                assert_eq!(out.history, whole.history);
                "resumed the same run"
            }
        }));
        match outcome {
            Ok(kind) => *tally.entry(kind).or_default() += 1,
            Err(_) => panic!("checkpoint case {k} (MAILLE_FUZZ_SEED={}) failed", seed + k),
        }
    }
    report("checkpoints", cases, seed, &tally);
    assert!(
        tally.get("refused").copied().unwrap_or(0) > cases / 2,
        "{tally:?}"
    );
}
