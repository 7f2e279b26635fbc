//! The projection leaves no node inside the body, fails the run when its
//! iteration cap is hit, holds for any mass ratio, treats fixed nodes as
//! immovable, and sees every node however fast the body; the sphere's shortcut is the general path; a body
//! as light as a node converges.

use glam::{DMat3, DVec3};
use maille::MailleError;
use maille::contact::{Ball, ContactBody, ContactShape, SurfacePoint};
use maille::scenario::{Scenario, SupportCase, Supports};
use maille::simulation::{Outcome, RunStatus, Simulation};
use maille_cli::studies::GridImpact;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

#[test]
fn no_node_is_left_inside_the_projectile() {
    let mut scenario = Scenario::paper(SupportCase::Edges, 200.0);
    scenario.sheet.nodes_per_side = 61;
    scenario.end.t_end = 20e-6;
    let r = scenario.projectile().shape.radius();
    let mut sim = Simulation::new(&scenario).unwrap();
    let mut touched = 0;
    while sim.outcome().is_none() {
        sim.step().unwrap();
        let c = sim.projectile_position();
        let x = sim.sheet().network().nodes().positions().to_vec();
        let deepest = x
            .iter()
            .map(|p| p.distance(c))
            .fold(f64::INFINITY, f64::min);
        assert!(
            deepest > r * (1.0 - 1e-9),
            "a node is {:e} m inside",
            r - deepest
        );
        touched = touched.max(sim.sheet().totals().nodes_in_contact);
    }
    assert!(touched >= 9, "only {touched} nodes ever touched");
}

#[test]
fn a_contact_that_does_not_converge_fails_the_run() {
    let mut scenario = Scenario::paper(SupportCase::Edges, 600.0);
    scenario.sheet.nodes_per_side = 31;
    scenario.end.t_end = 5e-6;
    scenario.contact.max_iterations = 1;
    let out = Simulation::new(&scenario)
        .unwrap()
        .run_until(&AtomicBool::new(false));
    assert_eq!(out.summary.status, RunStatus::Failed);
    assert!(
        matches!(
            out.failure,
            Some(MailleError::ContactNotConverged { iterations: 1, .. })
        ),
        "{:?}",
        out.failure
    );
    scenario.contact.max_iterations = 50;
    let free = Simulation::new(&scenario).unwrap().run().unwrap().summary;
    assert_eq!(free.contact_cap_hits, 0);
    assert_eq!(free.status, RunStatus::Complete);
}

#[test]
fn a_projectile_lighter_than_the_nodes_it_meets_is_stopped() {
    // Nodes of 1 kg against the 4.4 g sphere: the fixed point alone
    // diverges (Σm/M ≈ 230 per node); the run must stop the ball, not let
    // it through untouched.
    let mut scenario = Scenario::paper(SupportCase::Edges, 600.0);
    scenario.sheet.nodes_per_side = 21;
    scenario.sheet.node_mass = 1.0;
    scenario.end.t_end = 20e-6;
    let out = Simulation::new(&scenario).unwrap().run().unwrap();
    let s = &out.summary;
    assert_eq!(s.contact_cap_hits, 0);
    assert!(
        s.final_velocity_m_s.abs() < 30.0,
        "the ball kept {} m/s",
        s.final_velocity_m_s
    );
    assert!(
        s.energy_balance_error.abs() < 1e-3,
        "{}",
        s.energy_balance_error
    );
}

/// The paper's impact at `speed` on a 31² sheet with `extra` fixed nodes.
fn with_fixed(extra: Vec<u32>, speed: f64) -> Scenario {
    let mut scenario = Scenario::paper(SupportCase::Edges, speed);
    scenario.sheet.nodes_per_side = 31;
    scenario.end.t_end = 30e-6;
    scenario.supports.push(Supports::Nodes {
        name: "extra".into(),
        indices: extra,
    });
    scenario
}

#[test]
fn fixed_nodes_in_the_path_stop_the_projectile() {
    // The nine centre nodes of a 31² sheet fixed: the 4.4 g sphere at
    // 300 m/s meets immovable points and loses its speed to them (the
    // supports take its momentum); without them it would hit a free sheet.
    let n = 31u32;
    let c = n / 2;
    let centre: Vec<u32> = (c - 1..=c + 1)
        .flat_map(|r| (c - 1..=c + 1).map(move |k| r * n + k))
        .collect();
    let out = Simulation::new(&with_fixed(centre, 300.0))
        .unwrap()
        .run()
        .unwrap();
    let s = &out.summary;
    assert!(
        s.final_velocity_m_s < 30.0,
        "the ball went on at {} m/s ({:?})",
        s.final_velocity_m_s,
        s.outcome
    );
    assert!(
        s.energy_balance_error.abs() < 1e-3,
        "{}",
        s.energy_balance_error
    );
    // Every fixed node stopped the ball: the support impulse carries its
    // momentum, 4.4 g × (300 m/s − final).
    let lost = 4.4e-3 * (300.0 - s.final_velocity_m_s);
    assert!(
        s.support_impulse_n_s[2] < -0.5 * lost,
        "supports took {:?} N·s of {lost}",
        s.support_impulse_n_s
    );
}

#[test]
fn a_sheet_fixed_everywhere_stops_the_projectile() {
    let all: Vec<u32> = (0..31 * 31).collect();
    let out = Simulation::new(&with_fixed(all, 600.0))
        .unwrap()
        .run()
        .unwrap();
    let s = &out.summary;
    assert_eq!(s.outcome, Some(Outcome::Stopped), "{s:?}");
    assert!(s.final_velocity_m_s.abs() < 1.0, "{}", s.final_velocity_m_s);
    assert!(
        s.energy_balance_error.abs() < 1e-6,
        "{}",
        s.energy_balance_error
    );
    assert_eq!(s.broken_links, 0);
}

#[test]
fn a_projectile_faster_than_a_step_is_seen_by_every_node() {
    // At 10⁶ m/s the sphere crosses the sheet in 7 ns, a tenth of the
    // sheet's step: the run takes steps short enough to see every node.
    let mut scenario = Scenario::paper(SupportCase::Edges, 1e6);
    scenario.sheet.nodes_per_side = 21;
    scenario.end.t_end = 2e-6;
    let out = Simulation::new(&scenario).unwrap().run().unwrap();
    let s = &out.summary;
    assert_eq!(s.outcome, Some(Outcome::Perforated), "{s:?}");
    assert!(s.max_temperature_k > 300.0, "no heat: the ball met no node");
    assert!(s.broken_links > 0);
    assert!(
        s.energy_balance_error.abs() < 1e-3,
        "{}",
        s.energy_balance_error
    );
    assert!(s.final_velocity_m_s < 1e6);
}

#[test]
fn a_body_that_passes_a_node_within_a_step_is_an_error() {
    // The library's own loop at the sheet's step: a sphere at 10⁶ m/s moves
    // 80 µm a step here... at 10⁸ m/s, 8 mm: through the sheet unseen.
    let mut state = GridImpact {
        speed: 1e8,
        ..GridImpact::new(21)
    }
    .start()
    .unwrap();
    let err = state.steps(5).unwrap_err();
    assert!(matches!(err, MailleError::Tunnelled { .. }), "{err:?}");
    assert!(err.to_string().contains("lower the step"), "{err}");
}

/// A sphere that does not say it is one: the projection takes its general
/// path (the shape's frame, parry-style projection) instead of the sphere's.
struct UnnamedSphere(Ball);

impl ContactShape for UnnamedSphere {
    fn project_local_point(&self, point: DVec3) -> SurfacePoint {
        self.0.project_local_point(point)
    }
    fn local_aabb(&self) -> (DVec3, DVec3) {
        self.0.local_aabb()
    }
}

#[test]
fn the_sphere_shortcut_is_the_general_projection() {
    let mut fast = GridImpact::new(31).start().unwrap();
    let mut general = fast.clone();
    general.ball.shapes[0].shape = Arc::new(UnnamedSphere(Ball { radius: 3.35e-3 }));
    fast.steps(150).unwrap();
    general.steps(150).unwrap();
    let (a, b) = (fast.ball.linvel.z, general.ball.linvel.z);
    assert!(a < 599.0, "the ball has not slowed: {a}");
    assert!((a - b).abs() < 1e-9 * a.abs(), "{a} against {b}");
    let xa = fast.sheet.network().nodes().positions();
    let xb = general.sheet.network().nodes().positions();
    let worst = xa
        .iter()
        .zip(xb.iter())
        .map(|(p, q)| p.distance(q))
        .fold(0.0, f64::max);
    assert!(worst < 1e-12, "positions differ by {worst:e} m");
}

#[test]
fn a_body_as_light_as_one_node_converges() {
    // The plain fixed point contracts by Σm/M and diverges past 1: here the
    // ball weighs a thousandth of the sheet, about one node.
    let mut state = GridImpact {
        speed: 50.0,
        ..GridImpact::new(31)
    }
    .start()
    .unwrap();
    let sheet_mass = state.sheet.network().total_mass();
    let light = 1e-3 * sheet_mass;
    let r = 3.35e-3;
    state.ball = ContactBody::new(
        Arc::new(Ball { radius: r }),
        DVec3::new(0.0, 0.0, -r),
        light,
        DMat3::from_diagonal(DVec3::splat(1.0 / (0.4 * light * r * r))),
    )
    .with_linvel(DVec3::new(0.0, 0.0, 50.0));
    let mut touched = 0;
    for _ in 0..60 {
        state.step().unwrap();
        touched = touched.max(state.sheet.totals().nodes_in_contact);
        let c = state.ball.translation;
        let deepest = state
            .sheet
            .network()
            .nodes()
            .positions()
            .iter()
            .map(|p| p.distance(c))
            .fold(f64::INFINITY, f64::min);
        assert!(
            deepest > r * (1.0 - 1e-9),
            "a node is {:e} m inside",
            r - deepest
        );
    }
    assert!(touched >= 1, "no node touched");
    assert_eq!(state.sheet.totals().contact_cap_hits, 0);
    // The ball weighs about one node: it shares its momentum with the node
    // it meets (25 m/s each) and the sheet's tension slows both.
    assert!(state.ball.linvel.z < 26.0, "{}", state.ball.linvel.z);
}

/// Two soak finds: a light spinning cuboid meeting two pinned nodes
/// (MAILLE_SOAK_SEED=332) rebounded at −2021 m/s from 718 m/s, and a
/// spinning cylinder on fixed edges (seed 20) at −41 m/s, both `complete`
/// with a closed ledger: the projection had settled on spurious roots that
/// created 211 J and 760 J, booked as negative contact dissipation. Now the
/// contact only dissipates and the bodies leave slower than they came.
#[test]
fn a_projection_never_creates_energy() {
    for file in [
        "spinning_cuboid_on_pins.toml",
        "spinning_cylinder_on_edges.toml",
    ] {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("..")
            .join("tests/scenarios")
            .join(file);
        let scenario = maille::scenario::load(&path).unwrap();
        let out = Simulation::new(&scenario)
            .unwrap()
            .run_until(&AtomicBool::new(false));
        let s = &out.summary;
        assert_ne!(s.status, RunStatus::Failed, "{file}: {:?}", s.reason);
        let last = out.history.rows.last().unwrap();
        assert!(
            last.ledger.contact_dissipation >= 0.0,
            "{file}: contact dissipation {}",
            last.ledger.contact_dissipation
        );
        let body_energy = last.ledger.kinetic_bodies;
        assert!(
            body_energy < last.ledger.initial,
            "{file}: the body left with {body_energy} J of {} J",
            last.ledger.initial
        );
        assert!(s.energy_balance_error.abs() < 1e-3, "{file}");
    }
}

/// A scene body from a scenario file: a fixed backing plate 1 mm behind
/// the sheet. The sheet is pressed onto it and stops there (no node passes
/// its face), the projectile is stopped instead of perforating, and the
/// ledger closes; without the plate the same impact deflects the sheet far
/// past 1 mm.
#[test]
fn a_backing_plate_from_a_scenario_file_stops_the_sheet() {
    let text = "name = \"plate\"\n[sheet]\nnodes_per_side = 31\nside = 0.0225\n\
                [end]\nt_end = 3e-5\nstop_on_rebound = false\n\
                [[projectiles]]\nspeed = 300.0\n\
                [[bodies]]\nkind = \"fixed\"\nposition = [0.0, 0.0, 0.003]\n\
                [bodies.shape]\nkind = \"cuboid\"\nhalf_extents = [0.02, 0.02, 0.002]\n";
    let scenario = maille::scenario::parse(text, std::path::Path::new("plate.toml")).unwrap();
    assert_eq!(scenario.bodies.len(), 1);
    let mut sim = Simulation::new(&scenario).unwrap();
    let mut deepest = f64::NEG_INFINITY;
    while sim.outcome().is_none() {
        sim.step().unwrap();
        for x in sim.sheet().network().nodes().positions().iter() {
            deepest = deepest.max(x.z);
        }
    }
    let s = sim.summary();
    assert!(
        deepest < 1e-3 + 1e-6,
        "a node reached z = {deepest} past the plate at 1 mm"
    );
    assert!(
        deepest > 0.9e-3,
        "the sheet never reached the plate: {deepest}"
    );
    assert!(s.outcome != Some(Outcome::Perforated), "{s:?}");
    assert!(s.final_velocity_m_s < 100.0, "{}", s.final_velocity_m_s);
    assert!(
        s.energy_balance_error.abs() < 1e-2,
        "{}",
        s.energy_balance_error
    );

    let mut free = scenario.clone();
    free.bodies.clear();
    let mut sim = Simulation::new(&free).unwrap();
    let mut deepest = f64::NEG_INFINITY;
    while sim.outcome().is_none() {
        sim.step().unwrap();
        for x in sim.sheet().network().nodes().positions().iter() {
            deepest = deepest.max(x.z);
        }
    }
    assert!(
        deepest > 3e-3,
        "without the plate the sheet only went to {deepest}"
    );

    // A body placed over the sheet's nodes is refused, naming it.
    let bad = text.replace(
        "position = [0.0, 0.0, 0.003]",
        "position = [0.0, 0.0, 0.0015]",
    );
    let e = maille::scenario::parse(&bad, std::path::Path::new("plate.toml"))
        .and_then(|s| Simulation::new(&s).map(|_| ()))
        .unwrap_err()
        .to_string();
    assert!(e.contains("bodies[0].position"), "{e}");
}

/// Attachments from a scenario file: the free sheet's edges attached to a
/// 50 g dynamic body (a frame stand-in clear of the sheet) instead of being
/// fixed. The momentum of projectile, frame and sheet together is
/// conserved to 1e-9, the frame recoils, and the ledger closes to 0.2 %.
#[test]
fn a_sheet_attached_to_a_dynamic_body_from_a_file_conserves_momentum() {
    let text = "name = \"frame\"\nsupports = []\n[sheet]\nnodes_per_side = 31\nside = 0.0225\n\
                [end]\nt_end = 3e-5\nstop_on_rebound = false\nstop_on_perforation = false\n\
                [[projectiles]]\nspeed = 400.0\n\
                [[bodies]]\nkind = \"dynamic\"\nmass = 0.05\nposition = [0.0, 0.0, -0.03]\n\
                [bodies.shape]\nkind = \"ball\"\nradius = 0.005\n\
                [[attachments]]\nbody = 0\n[attachments.nodes]\nkind = \"edges\"\n";
    let scenario = maille::scenario::parse(text, std::path::Path::new("frame.toml")).unwrap();
    let mut sim = Simulation::new(&scenario).unwrap();
    let momentum = |sim: &Simulation| {
        let nodes = sim.sheet().network().nodes();
        let sheet: f64 = nodes
            .velocities()
            .iter()
            .zip(nodes.masses())
            .map(|(v, m)| m * v.z)
            .sum();
        let bodies: f64 = sim
            .world()
            .bodies
            .iter()
            .map(|(_, rb)| rb.mass() * rb.linvel().z)
            .sum();
        sheet + bodies
    };
    let p0 = momentum(&sim);
    while sim.outcome().is_none() {
        sim.step().unwrap();
    }
    let p1 = momentum(&sim);
    assert!((p1 - p0).abs() < 1e-9 * p0.abs(), "momentum {p0} → {p1}");
    let frame_vz = sim
        .world()
        .bodies
        .iter()
        .filter(|(_, rb)| (rb.mass() - 0.05).abs() < 1e-12)
        .map(|(_, rb)| rb.linvel().z)
        .next()
        .unwrap();
    assert!(frame_vz > 0.1, "the frame did not recoil: {frame_vz} m/s");
    // The work the frame does through its nodes is its own kinetic energy,
    // not external work: booked as external too, the ledger was off by the
    // frame's kinetic energy (1.6 % here, 11 % on the paper's sheet). It
    // closes to 1.7e-3 (measured), held below 5e-3.
    let s = sim.summary();
    assert!(
        s.energy_balance_error.abs() < 5e-3,
        "{}",
        s.energy_balance_error
    );
}

/// Gravity from a scenario file pulls the free nodes and the dynamic
/// bodies, and its work on both is in the ledger: a ball falling clear of
/// the sheet gains `g·t` (rapier's free flight) while the projectile hits
/// the sheet. Gravity is made strong (2e5 m/s² along −z) so that its work
/// is a tenth of the energy in play: without the bodies' share the ledger
/// is off by about 11 % (it closes to 3e-5).
#[test]
fn gravity_from_a_file_is_in_the_ledger() {
    let text = "name = \"heavy\"\ngravity = [0.0, 0.0, -2e5]\n[sheet]\nnodes_per_side = 21\nside = 0.015\n\
                [end]\nt_end = 3e-5\nstop_on_rebound = false\nstop_on_perforation = false\n\
                [[projectiles]]\nspeed = 100.0\n\
                [[bodies]]\nkind = \"dynamic\"\nmass = 0.01\nposition = [0.05, 0.0, 0.0]\n\
                [bodies.shape]\nkind = \"ball\"\nradius = 0.002\n";
    let scenario = maille::scenario::parse(text, std::path::Path::new("heavy.toml")).unwrap();
    let mut sim = Simulation::new(&scenario).unwrap();
    while sim.outcome().is_none() {
        sim.step().unwrap();
    }
    let t = sim.sheet().totals().time;
    let falling = sim
        .world()
        .bodies
        .iter()
        .find(|(_, rb)| (rb.mass() - 0.01).abs() < 1e-12)
        .map(|(_, rb)| rb.linvel().z)
        .unwrap();
    assert!(
        (falling + 2e5 * t).abs() < 1e-9 * 2e5 * t,
        "the free ball moves at {falling} m/s, not {}",
        -2e5 * t
    );
    let ledger = sim.ledger();
    assert!(
        ledger.external_work < -0.05 * ledger.initial,
        "gravity did little: {ledger:?}"
    );
    assert!(
        ledger.balance_error().abs() < 5e-3,
        "{}: {ledger:?}",
        ledger.balance_error()
    );
}
