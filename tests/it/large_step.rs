//! The large implicit step (backward Euler): closed forms at steps far past
//! the explicit limit, energy that decays and never grows, the ledger
//! closing with the numerical dissipation booked, the static sag of the
//! explicit solver's long-time solution, tension only, contact.

use crate::common::{AREA, NODE_MASS, SPACING, chain, rel};
use maille::contact::{Ball, ContactBody};
use maille::glam::DVec3;
use maille::integrators::{
    BackwardEuler, BackwardEulerSettings, CentralDifference, Integrator, TimeStep,
};
use maille::material::{LinkLawKind, Material, ModelSwitches};
use maille::network::{NodeSelection, SquareGrid};
use maille::sheet::Sheet;

fn backward_euler(dt: f64) -> BackwardEuler {
    BackwardEuler::new(BackwardEulerSettings {
        max_step: dt,
        tolerance: 1e-10,
        ..Default::default()
    })
}

/// Steps `sheet` through `dt` (s) with `be`, however many steps its step
/// control takes.
fn step_through(be: &mut BackwardEuler, sheet: &mut Sheet, bodies: &mut [ContactBody], dt: f64) {
    let mut done = 0.0;
    while done < dt * (1.0 - 1e-12) {
        done += be.step(sheet, bodies, dt - done).unwrap().dt;
    }
}

/// One Hookean spring, one end fixed, the other pulled along it by a
/// strong field (5e5 m/s², a static stretch `u* = m·g/k` of 1e-8 m) from
/// rest at the reference length, stepped at 100 periods a step: backward
/// Euler's closed form `e₁ = (e₀ + Δt·v₀)/(1 + ω²Δt²)`, `v₁ = (e₁ − e₀)/Δt`
/// for `e = u − u*` to 1e-9, every step (the link stays taut); the energy
/// only decays; the ledger closes to 1e-9 with the dissipation booked.
#[test]
fn a_spring_at_a_hundred_periods_a_step_follows_backward_euler_s_closed_form() {
    let mut network = chain(2);
    network.nodes_mut().fix(0);
    let material = Material {
        law: LinkLawKind::Hookean,
        ..Material::aluminium()
    };
    let youngs = material.youngs_modulus;
    let field = 5e5;
    let mut sheet = Sheet::new(network, material, ModelSwitches::elastic())
        .unwrap()
        .with_gravity(DVec3::new(field, 0.0, 0.0));
    let k = youngs * AREA / SPACING;
    let omega = (k / NODE_MASS).sqrt();
    let rest = NODE_MASS * field / k;
    let period = std::f64::consts::TAU / omega;
    let dt = 100.0 * period;
    let mut be = backward_euler(dt);
    let initial = sheet.ledger(0.0, 0.0).total();
    let (mut e, mut v) = (-rest, 0.0);
    for step in 0..10 {
        let r = be.step(&mut sheet, &mut [], dt).unwrap();
        assert_eq!(r.dt, dt);
        let e1 = (e + dt * v) / (1.0 + omega * omega * dt * dt);
        v = (e1 - e) / dt;
        e = e1;
        let node = sheet.network().nodes();
        let got = node.position(1).x - SPACING - rest;
        assert!(
            (got - e).abs() < 1e-9 * rest,
            "step {step}: e = {got:e}, closed form {e:e}"
        );
        assert!(
            (node.velocity(1).x - v).abs() < 1e-9 * rest / dt,
            "step {step}: v = {:e}, closed form {v:e}",
            node.velocity(1).x
        );
        let l = sheet.ledger(0.0, initial);
        assert!(l.balance_error().abs() < 1e-9, "step {step}: {l:?}");
    }
    // The mechanical energy about the equilibrium only decays: at rest there.
    assert!(sheet.totals().kinetic_energy < 1e-20, "not at rest");
}

/// A sheet held at its edges sags under gravity: backward Euler at 1/240 s
/// (29 000 explicit steps a step) comes to rest at the static sag that the
/// explicit solver, damped and run for long, settles to — within 0.5 % at
/// the centre. Gravity 2000 m/s², so that the 11 × 11 sheet's sag is large
/// against roundoff.
#[test]
fn the_static_sag_at_rapier_s_step_is_the_explicit_solver_s() {
    let build = |damping: f64| {
        let grid = SquareGrid {
            side: 0.01,
            ..SquareGrid::paper().nodes_per_side(11)
        };
        let mut network = grid.build().unwrap();
        let edges = NodeSelection::edges(&network).unwrap();
        network.fix(&edges);
        let material = Material {
            link_damping: damping,
            ..Material::aluminium()
        };
        Sheet::new(network, material, ModelSwitches::elastic())
            .unwrap()
            .with_gravity(DVec3::new(0.0, 0.0, -2000.0))
    };
    let centre = 60;
    // Explicit reference by dynamic relaxation: central differences with
    // every velocity zeroed at each peak of the kinetic energy, which
    // settles on the explicit force field's static equilibrium.
    let mut explicit = build(0.0);
    let mut cd = CentralDifference::new(TimeStep::default());
    let mut last = 0.0;
    let mut kinetic = 0.0;
    for _ in 0..400 {
        for _ in 0..500 {
            let dt = cd.preferred_step(&explicit);
            cd.step(&mut explicit, &mut [], dt).unwrap();
            let k = explicit.totals().kinetic_energy;
            if k < kinetic {
                let nodes = explicit.network_mut().nodes_mut();
                for i in 0..nodes.len() {
                    nodes.velocities_mut().set(i, DVec3::ZERO);
                }
                kinetic = 0.0;
            } else {
                kinetic = k;
            }
        }
        let z = explicit.network().nodes().position(centre).z;
        if (z - last).abs() < 1e-7 * z.abs() {
            break;
        }
        last = z;
    }
    let reference = explicit.network().nodes().position(centre).z;
    // Backward Euler at 1/240 s, undamped: its own dissipation settles it.
    let mut implicit = build(0.0);
    let mut be = BackwardEuler::new(BackwardEulerSettings::default());
    let dt = 1.0 / 240.0;
    for _ in 0..60 {
        step_through(&mut be, &mut implicit, &mut [], dt);
    }
    let sag = implicit.network().nodes().position(centre).z;
    assert!(reference < -1e-5, "no sag: {reference:e}");
    assert!(
        rel(sag, reference) < 5e-3,
        "backward Euler {sag:e} m, explicit {reference:e} m"
    );
    assert!(implicit.totals().kinetic_energy < 1e-12, "not at rest");
}

/// Tension only: a sheet squeezed to 99 % of its size carries nothing, so
/// a large step leaves every node where it was, with no force and no
/// stored energy.
#[test]
fn a_compressed_sheet_carries_nothing_in_a_large_step() {
    let mut network = SquareGrid::paper().nodes_per_side(9).build().unwrap();
    for p in network.nodes_mut().positions_mut().components_mut() {
        for c in p.iter_mut() {
            *c *= 0.99;
        }
    }
    let start: Vec<DVec3> = network.nodes().positions().iter().collect();
    let mut sheet = Sheet::new(network, Material::aluminium(), ModelSwitches::default()).unwrap();
    let mut be = backward_euler(1.0 / 60.0);
    be.step(&mut sheet, &mut [], 1.0 / 60.0).unwrap();
    let nodes = sheet.network().nodes();
    for (i, x) in start.iter().enumerate() {
        assert_eq!(nodes.position(i), *x, "node {i} moved");
    }
    assert_eq!(sheet.totals().elastic_energy, 0.0);
    assert!(sheet.link_forces().iter().all(|f| f == DVec3::ZERO));
}

/// Contact at the large step: a free sheet falling at 2 m/s onto a fixed
/// sphere, stepped at 1/240 s, never leaves a node inside it, drapes over
/// it (the centre held on top, the edges below) and the ledger closes to
/// 1e-6 with Newton solved to 1e-8, the impact's loss booked as backward
/// Euler's dissipation.
#[test]
fn a_sheet_falling_on_a_sphere_at_a_large_step_stays_outside_it() {
    let grid = SquareGrid {
        side: 0.016,
        ..SquareGrid::paper().nodes_per_side(11)
    };
    let mut network = grid.build().unwrap();
    for i in 0..network.nodes().len() {
        network
            .nodes_mut()
            .velocities_mut()
            .set(i, DVec3::new(0.0, 0.0, -2.0));
    }
    let mut sheet = Sheet::new(network, Material::aluminium(), ModelSwitches::elastic())
        .unwrap()
        .with_gravity(DVec3::new(0.0, 0.0, -9.81));
    let radius = 0.004;
    let centre = DVec3::new(0.0, 0.0, -radius - 1e-3);
    let mut sphere = ContactBody::new(
        std::sync::Arc::new(Ball { radius }),
        centre,
        f64::INFINITY,
        maille::glam::DMat3::ZERO,
    );
    let initial = sheet.ledger(0.0, 0.0).total();
    // Newton to 1e-8 of the shortest link: the ledger closes to what
    // Newton leaves (at the default 1e-6, 2.1e-4 of the initial energy).
    let mut be = BackwardEuler::new(BackwardEulerSettings {
        tolerance: 1e-8,
        ..Default::default()
    });
    let dt = 1.0 / 240.0;
    for step in 0..8 {
        step_through(&mut be, &mut sheet, std::slice::from_mut(&mut sphere), dt);
        for (i, x) in sheet.network().nodes().positions().iter().enumerate() {
            let d = (x - centre).length();
            assert!(
                d > radius,
                "step {step}: node {i} is {:e} m inside",
                radius - d
            );
        }
    }
    let nodes = sheet.network().nodes();
    let middle = nodes.position(nodes.len() / 2);
    // The barrier holds the middle node above the top within its gap
    // d̂ = 10⁻³ of the sheet's diagonal (22.6 µm), never on or below it.
    let above = middle.z - (centre.z + radius);
    eprintln!("falling sheet on a sphere: the middle node {above:.3e} m above the top");
    assert!(
        above > 0.0 && above < 1e-3 * 0.016 * 2f64.sqrt(),
        "the centre is not resting on top within the gap: {above:e} m above"
    );
    assert!(
        nodes.position(0).z < middle.z - 1e-3,
        "the corner did not fall past"
    );
    // (the contact barrier is solved to the Newton tolerance, not
    // exactly)
    let l = sheet.ledger(0.0, initial);
    eprintln!(
        "falling sheet on a sphere: ledger error {:.2e}",
        l.balance_error()
    );
    assert!(l.balance_error().abs() < 1e-6, "{l:?}");
}

/// The large step from a scenario file: `kind = "backward-euler"` with its
/// keys reads, a bad value is refused naming it, and a `Simulation` steps
/// the sheet with it (a few steps for 5 ms, far past the explicit limit),
/// the projectile resting on the sheet. The sphere is solved with the
/// sheet (a dynamic body inside the large step's Newton solve): the ledger
/// closes and the contact column never goes below zero (with the body
/// staggered it reached −1.57 mJ of the 2.2 mJ the sphere brought).
#[test]
fn backward_euler_from_a_scenario_file() {
    let text = "name = \"slow\"\nrecord_interval = 1e-3\ngravity = [0.0, 0.0, -9.81]\n\
                [sheet]\nnodes_per_side = 15\n[end]\nt_end = 5e-3\nstop_on_rebound = false\n\
                [[projectiles]]\nspeed = 1.0\n\
                [integrator]\nkind = \"backward-euler\"\nmax_step = 1e-3\n";
    let scenario = maille::scenario::parse(text, std::path::Path::new("slow.toml")).unwrap();
    let mut sim = maille::simulation::Simulation::new(&scenario).unwrap();
    let critical = sim.sheet().critical_time_step();
    sim.step().unwrap();
    // The dynamic sphere's contact is booked with the solve's own
    // balance (README's figures).
    let first = sim.ledger();
    eprintln!(
        "dynamic sphere, one large step of {:.1e} s: ledger error {:.3e}, contact column {:.3e} J",
        sim.sheet().totals().time,
        first.balance_error(),
        first.contact_dissipation
    );
    assert!(first.balance_error().abs() < 1e-4, "{first:?}");
    while sim.outcome().is_none() {
        sim.step().unwrap();
    }
    let steps = sim.sheet().totals().steps;
    assert!(steps <= 20, "{steps} steps for 5 ms");
    let worst = sim.summary().energy_balance_error;
    eprintln!(
        "over 5 ms: worst ledger error {worst:.2e}, contact column {:.3e} J, numerical dissipation {:.3e} J",
        sim.ledger().contact_dissipation,
        sim.ledger().damping
    );
    assert!(worst < 1e-3, "ledger error {worst:e}");
    assert!(
        sim.ledger().contact_dissipation > -1e-9,
        "contact created {:e} J",
        -sim.ledger().contact_dissipation
    );
    assert!(1e-3 / critical > 1e3, "not a large step");
    assert!(
        sim.sheet()
            .network()
            .nodes()
            .positions()
            .iter()
            .all(|p| p.is_finite()),
        "not finite"
    );
    let bad = text.replace("max_step = 1e-3", "max_step = -1.0");
    let e = maille::scenario::parse(&bad, std::path::Path::new("slow.toml"))
        .and_then(|s| s.validate().map(|_| s))
        .unwrap_err()
        .to_string();
    assert!(e.contains("max_step"), "{e}");
}

/// A 15² sheet of the paper's aluminium, edges pinned, stepped in large
/// steps of 1/60 s, and a 0.5 kg 2 cm box (`body`, at rest) with its
/// bottom 2 cm above it, coupled.
#[cfg(feature = "rapier-f64")]
fn box_over_a_large_step_sheet(
    body: maille::rapier::prelude::RigidBodyBuilder,
) -> (
    maille::coupling::rapier::SheetSet,
    maille::coupling::rapier::SheetHandle,
    maille::rapier::prelude::PhysicsWorld,
    maille::rapier::prelude::RigidBodyHandle,
    maille::coupling::rapier::ChainMailPipeline,
) {
    use maille::coupling::StepMode;
    use maille::coupling::rapier::{ChainMailPipeline, ChainMailSheet, SheetSet};
    use maille::integrators::BackwardEulerSettings;
    use maille::rapier::prelude::*;
    let grid = SquareGrid::paper_at(15);
    let mut network = grid.build().unwrap();
    network.fix(&grid.edges());
    let sheet = Sheet::new(network, Material::aluminium(), ModelSwitches::default()).unwrap();
    let mut sheets = SheetSet::new();
    let handle = sheets.insert(ChainMailSheet::new(sheet).with_mode(StepMode::LargeStep(
        BackwardEulerSettings {
            max_step: 1.0 / 60.0,
            ..Default::default()
        },
    )));
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::new(0.0, 0.0, -9.81);
    let (body, collider) = world.insert(
        body.translation(Vector::new(0.0, 0.0, 0.03)),
        ColliderBuilder::cuboid(0.01, 0.01, 0.01).mass(0.5),
    );
    let mut pipeline = ChainMailPipeline::new();
    pipeline.couple(collider, &world.colliders).unwrap();
    (sheets, handle, world, body, pipeline)
}

/// A dynamic body landing on a large-step sheet is solved with it (issue
/// 24: with the body's velocity lagging its impulse by the step, a 0.5 kg
/// box left a 21² sheet at +15.4 m/s, and this 15² one at 96.7 m/s at
/// 2180dc9 with its guard switched off): the
/// box is caught and rests on the sheet, never thrown upward, and the
/// scene's energy (the box's kinetic and gravity's potential, the sheet's
/// kinetic, elastic, heat and gravity's potential) never exceeds its start.
#[cfg(feature = "rapier-f64")]
#[test]
fn a_box_dropped_on_a_large_step_sheet_comes_to_rest() {
    use maille::coupling::rapier::SheetSet;
    use maille::rapier::prelude::*;
    let (mut sheets, handle, mut world, body, mut pipeline) =
        box_over_a_large_step_sheet(RigidBodyBuilder::dynamic());
    let (mass, half) = (0.5, 0.01);
    let energy = |world: &PhysicsWorld, sheets: &SheetSet| {
        let rb = &world.bodies[body];
        let s = sheets[handle].sheet();
        let t = s.totals();
        let nodes = s.network().nodes();
        let potential: f64 = nodes
            .positions()
            .iter()
            .zip(nodes.masses())
            .map(|(x, m)| m * 9.81 * x.z)
            .sum();
        0.5 * mass * rb.linvel().length_squared()
            + mass * 9.81 * rb.translation().z
            + t.kinetic_energy
            + t.elastic_energy
            + t.heat_content
            + potential
    };
    let start = energy(&world, &sheets);
    let mut fastest_up = 0.0_f64;
    let mut resting_iterations = 0;
    for frame in 0..120 {
        let report = pipeline.step_world(&mut world, &mut sheets).unwrap();
        if frame >= 90 {
            resting_iterations = resting_iterations.max(report.sheets[0].iterations);
        }
        fastest_up = fastest_up.max(world.bodies[body].linvel().z);
        let e = energy(&world, &sheets);
        assert!(
            e <= start + 1e-9,
            "frame {frame}: {e} J against {start} J at the start"
        );
    }
    let rb = &world.bodies[body];
    let bottom = rb.translation().z - half;
    let zs = sheets[handle]
        .sheet()
        .network()
        .nodes()
        .positions()
        .components()[2]
        .to_vec();
    let (lowest, highest) = zs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &z| {
            (a.min(z), b.max(z))
        });
    eprintln!(
        "box on a 15² large-step sheet: fastest upward {fastest_up:.3e} m/s, bottom at {:.3} mm (nodes from {:.3} to {:.3} mm), vz {:.3e} m/s, tilted {:.2e} rad",
        bottom * 1e3,
        lowest * 1e3,
        highest * 1e3,
        rb.linvel().z,
        rb.rotation().to_axis_angle().1
    );
    assert!(fastest_up < 0.05, "thrown up at {fastest_up} m/s");
    // Where the sheet holds it: within the barrier's gap (10⁻³ of the
    // sheet's diagonal, 0.108 mm) above the nodes under it, so a resting
    // frame starts at its own solution and takes one Newton iteration.
    // (Handing rapier the velocity that lands a body by one symplectic
    // step, not rapier's four substeps, left it 1.0 mm above every frame:
    // 6 iterations.)
    let (c, h) = (rb.translation(), half);
    let under = sheets[handle]
        .sheet()
        .network()
        .nodes()
        .positions()
        .iter()
        .filter(|p| (p.x - c.x).abs() < h && (p.y - c.y).abs() < h)
        .map(|p| p.z)
        .fold(f64::NEG_INFINITY, f64::max);
    let gap = 1e-3 * 0.076 * 2f64.sqrt();
    eprintln!(
        "the box rests {:.3e} m above the nodes under it; resting frames take at most {resting_iterations} Newton iterations",
        bottom - under
    );
    assert!(
        bottom > under && bottom - under < gap,
        "the box's bottom {:e} m above the nodes under it",
        bottom - under
    );
    assert!(
        resting_iterations <= 2,
        "{resting_iterations} Newton iterations at rest"
    );
    // on the sheet (z = 0, sagging a little), not through it
    assert!(
        (-3e-3..1e-3).contains(&bottom),
        "the box's bottom at {bottom} m"
    );
    // at rest: its velocity after rapier's step is one frame of gravity
    assert!(
        rb.linvel().z.abs() < 9.81 / 60.0 + 1e-3,
        "vz {}",
        rb.linvel().z
    );
}

/// A dynamic body the large step cannot solve with the sheet (its rotations
/// locked: no inertia to invert) keeps the staggered split, and a box
/// landing that way would be thrown: the step fails with
/// `LargeStepThrewBody` instead, naming far more energy than the box had.
#[cfg(feature = "rapier-f64")]
#[test]
fn a_box_the_large_step_cannot_solve_is_refused_not_thrown() {
    use maille::rapier::prelude::*;
    let (mut sheets, _, mut world, body, mut pipeline) =
        box_over_a_large_step_sheet(RigidBodyBuilder::dynamic().lock_rotations());
    for _ in 0..30 {
        let before = 0.5 * 0.5 * world.bodies[body].linvel().length_squared();
        match pipeline.step_world(&mut world, &mut sheets) {
            Ok(_) => assert!(
                world.bodies[body].linvel().z < 0.1,
                "thrown before the error"
            ),
            Err(maille::MailleError::LargeStepThrewBody { energy, speed, .. }) => {
                assert!(energy > 10.0 * before, "{energy} J against {before} J");
                assert!(speed > 1.0, "{speed} m/s");
                return;
            }
            Err(e) => panic!("{e}"),
        }
    }
    panic!("the box landed and nothing was said");
}

/// A small free sheet on a slope (a 10 m ball, its normal tilted 20° from
/// the vertical where the sheet sits), stepped at 1/240 s: without
/// friction and with μ = 0.2 (below tan 20° = 0.364) it slides down with
/// backward Euler's closed form for a constant acceleration
/// `a = g(sin θ − μ cos θ)`, `s = a·Δt²·N(N + 1)/2`, to 3 %; with μ = 0.5
/// it holds (static friction: less than 10 µm in 0.25 s). The ledger
/// closes with friction's work booked. A solver without friction, or with
/// it applied as a force the step did not see, fails one of the three.
#[test]
fn a_sheet_on_a_slope_slides_or_holds_as_coulomb_says() {
    let theta = 20f64.to_radians();
    let g = 9.81;
    let radius = 10.0;
    let normal = DVec3::new(theta.sin(), 0.0, theta.cos());
    let down = DVec3::new(theta.cos(), 0.0, -theta.sin());
    let (dt, steps) = (1.0 / 240.0, 60);
    let slide = |mu: f64| -> (f64, f64) {
        let grid = SquareGrid {
            side: 0.004,
            ..SquareGrid::paper().nodes_per_side(3)
        };
        let mut network = grid.build().unwrap();
        // lay the sheet on the ball's surface, 2 µm above it
        let rotation = maille::glam::DQuat::from_rotation_y(theta);
        for i in 0..network.nodes().len() {
            let p = network.nodes().position(i);
            network
                .nodes_mut()
                .positions_mut()
                .set(i, rotation * p + normal * 2e-6);
        }
        let mut sheet = Sheet::new(network, Material::aluminium(), ModelSwitches::elastic())
            .unwrap()
            .with_gravity(DVec3::new(0.0, 0.0, -g));
        let mut ball = ContactBody::new(
            std::sync::Arc::new(Ball { radius }),
            -normal * radius,
            f64::INFINITY,
            maille::glam::DMat3::ZERO,
        )
        .with_friction(mu);
        let initial = sheet.ledger(0.0, 0.0).total();
        let centroid = |s: &Sheet| {
            let nodes = s.network().nodes();
            nodes.positions().iter().sum::<DVec3>() / nodes.len() as f64
        };
        let c0 = centroid(&sheet);
        let mut be = BackwardEuler::new(BackwardEulerSettings {
            max_step: dt,
            tolerance: 1e-8,
            ..Default::default()
        });
        for _ in 0..steps {
            step_through(&mut be, &mut sheet, std::slice::from_mut(&mut ball), dt);
        }
        let moved = (centroid(&sheet) - c0).dot(down);
        (moved, sheet.ledger(0.0, initial).balance_error())
    };
    let closed_form = |mu: f64| {
        g * (theta.sin() - mu * theta.cos()) * dt * dt * (steps * (steps + 1)) as f64 / 2.0
    };
    for mu in [0.0, 0.2] {
        let (moved, ledger) = slide(mu);
        let expected = closed_form(mu);
        eprintln!(
            "slope, μ = {mu}: slid {moved:.5} m against {expected:.5} m, ledger {ledger:.2e}"
        );
        assert!(
            rel(moved, expected) < 0.03,
            "μ = {mu}: slid {moved} m, not {expected} m"
        );
        assert!(ledger.abs() < 1e-4, "μ = {mu}: ledger {ledger:e}");
    }
    let (held, ledger) = slide(0.5);
    eprintln!("slope, μ = 0.5: moved {held:.3e} m, ledger {ledger:.2e}");
    assert!(held.abs() < 1e-5, "μ = 0.5 slid {held} m");
    assert!(ledger.abs() < 1e-4, "μ = 0.5: ledger {ledger:e}");
}

/// The barrier's gap is checked: negative, zero, NaN and past 0.1 m are
/// refused naming `contact_gap` and what is allowed; a gap in range and
/// the default (`None`, from the sheet's size) are accepted.
#[test]
fn a_bad_contact_gap_or_rupture_window_is_refused_naming_it() {
    for gap in [-1e-4, 0.0, f64::NAN, 0.5, f64::INFINITY] {
        let settings = BackwardEulerSettings {
            contact_gap: Some(gap),
            ..Default::default()
        };
        let e = settings.validate().unwrap_err().to_string();
        assert!(
            e.contains("contact_gap") && e.contains("at most 0.1 m"),
            "{gap}: {e}"
        );
    }
    for gap in [None, Some(1e-4)] {
        let settings = BackwardEulerSettings {
            contact_gap: gap,
            ..Default::default()
        };
        assert!(settings.validate().is_ok(), "{gap:?}");
    }
    for window in [0.0, -0.1, 1.5, f64::NAN] {
        let settings = BackwardEulerSettings {
            rupture_window: window,
            ..Default::default()
        };
        let e = settings.validate().unwrap_err().to_string();
        assert!(
            e.contains("rupture_window") && e.contains("at most 1"),
            "{window}: {e}"
        );
    }
    // A file without the key reads the default, and one written with the
    // default leaves it out (a sweep case's hash is what it was).
    let read: BackwardEulerSettings = serde_json::from_str("{}").unwrap();
    assert_eq!(read.rupture_window, 0.1);
    let written = serde_json::to_string(&read).unwrap();
    assert!(!written.contains("rupture_window"), "{written}");
}

/// The creeping link of [`creep_to_rupture`]: the paper's aluminium with
/// a flow rate of 10 /s (relaxation `a·𝔼/σy` of 1750 /s, so that a
/// 25 µs step sees the flow rule's rate, not its relaxation), the pull
/// `g` (m/s²) on the free node that loads it at 3 σy.
fn creeping_material() -> (Material, f64) {
    let material = Material {
        flow_rate: 10.0,
        ..Material::aluminium()
    };
    let field = 3.0 * material.yield_stress * AREA / NODE_MASS;
    (material, field)
}

/// One link, one end fixed, the free node pulled along it at 3 σy
/// (isothermal) from rest at its static stretch, stepped to `t_end` (s)
/// with `integrator` at `dt` (s): the first rupture's time (s) and the
/// node's end velocity (m/s).
fn creep_to_rupture(integrator: &mut dyn Integrator, dt: f64, t_end: f64) -> (f64, f64) {
    let (material, field) = creeping_material();
    let mut network = chain(2);
    network.nodes_mut().fix(0);
    // A·λ·𝔼·½(λ² − 1) = m·g: the static stretch, by Newton.
    let force = NODE_MASS * field / (AREA * material.youngs_modulus);
    let mut stretch = 1.0;
    for _ in 0..50 {
        let r = 0.5 * stretch * (stretch * stretch - 1.0) - force;
        stretch -= r / (1.5 * stretch * stretch - 0.5);
    }
    network
        .nodes_mut()
        .positions_mut()
        .set(1, DVec3::new(stretch * SPACING, 0.0, 0.0));
    let switches = ModelSwitches {
        thermal: false,
        conduction: false,
        ..ModelSwitches::default()
    };
    let mut sheet = Sheet::new(network, material, switches)
        .unwrap()
        .with_gravity(DVec3::new(field, 0.0, 0.0));
    while sheet.time() < t_end * (1.0 - 1e-12) {
        let h = dt.min(integrator.preferred_step(&sheet));
        let left = t_end - sheet.time();
        integrator.step(&mut sheet, &mut [], h.min(left)).unwrap();
    }
    let rupture = sheet.ruptures().first().expect("the link ruptures").time;
    (rupture, sheet.network().nodes().velocity(1).x)
}

/// A link creeping at 3 σy ruptures inside a large step (25 µs, 7000
/// explicit steps). The step is cut back to the rupture, so the node is
/// let go within the window (a tenth of a step) of the event: its free
/// flight after, `v = g·(t − t_r)`, holds to 0.3 %. Taken as it comes
/// (`rupture_window = 1`) the link holds the node to the end of the
/// rupture's step, and the flight is short by the rest of that step (2 %
/// here). The large step's creep is slower than the explicit solver's by
/// its frozen-strain flow, `(1 − e^{−x})/x` at `x = a·Δt·𝔼/σy = 0.044`: its
/// rupture comes 4 % later (explicit: 1.5 ms, `a·(σ/σy − 1)·t = Ep*`).
#[test]
fn a_rupture_inside_a_large_step_is_cut_back_to_its_event() {
    let t_end = 2.5e-3;
    let mut explicit = CentralDifference::new(TimeStep::default());
    let (t_ref, v_ref) = creep_to_rupture(&mut explicit, 1e-3, t_end);
    let dt = 2.5e-5;
    let large = |window: f64| {
        let mut be = BackwardEuler::new(BackwardEulerSettings {
            max_step: dt,
            tolerance: 1e-10,
            rupture_window: window,
            ..Default::default()
        });
        creep_to_rupture(&mut be, dt, t_end)
    };
    let (t_cut, v_cut) = large(0.1);
    let (t_whole, v_whole) = large(1.0);
    let g = creeping_material().1;
    let flight = |t_r: f64| g * (t_end - t_r);
    eprintln!(
        "rupture at {t_ref:.6e} s (explicit), {t_cut:.6e} s (cut back), {t_whole:.6e} s (whole \
         steps); end velocity against free flight from the rupture: {:.2e}, {:.2e}, {:.2e}",
        rel(v_ref, flight(t_ref)),
        rel(v_cut, flight(t_cut)),
        rel(v_whole, flight(t_whole)),
    );
    assert!(rel(t_ref, 1.5e-3) < 1e-3, "explicit rupture at {t_ref}");
    assert!(rel(v_ref, flight(t_ref)) < 1e-3, "{v_ref}");
    assert!(rel(t_cut, t_ref) < 0.05, "{t_cut} against {t_ref}");
    assert!(rel(t_whole, t_cut) < 1e-3, "{t_whole} against {t_cut}");
    // The event sits inside a large step, not at its end.
    let inside = (t_cut / dt).fract();
    assert!(
        inside > 0.2 && inside < 0.8,
        "the event at {inside} of a step"
    );
    assert!(rel(v_cut, flight(t_cut)) < 3e-3, "{v_cut}");
    assert!(rel(v_whole, flight(t_whole)) > 0.015, "{v_whole}");
}
