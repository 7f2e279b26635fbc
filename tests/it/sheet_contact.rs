//! Contact between two sheets of one `SheetSet` (not joined): a free sheet
//! thrown onto another stays `r_A + r_B` away from it, node for node, with
//! the two sheets' momentum kept and each sheet's ledger closed; switched
//! off, it passes through.

use maille::coupling::rapier::{ChainMailPipeline, ChainMailSheet, SheetSet};
use maille::glam::DVec3;
use maille::integrators::{IntegratorSettings, TimeStep};
use maille::material::{Material, ModelSwitches};
use maille::network::{SheetPose, SquareGrid};
use maille::rapier::prelude::*;
use maille::sheet::Sheet;

/// A free 21² sheet 15 mm wide centred at `(shift, shift, z)` (m), its
/// nodes moving along z at `vz` (m/s) at the centre, half that at the
/// edges (it bends as it lands); stepped at `safety` times its critical
/// step.
fn sheet_at(shift: f64, z: f64, vz: f64, safety: f64) -> ChainMailSheet {
    sheet_centred(DVec3::new(shift, shift, z), vz, safety, None)
}

/// The same sheet centred at `centre` (m), of contact radius `radius` (m;
/// default half a spacing).
fn sheet_centred(centre: DVec3, vz: f64, safety: f64, radius: Option<f64>) -> ChainMailSheet {
    let mut network = SquareGrid {
        side: 0.015,
        contact_radius: radius,
        ..SquareGrid::paper().nodes_per_side(21)
    }
    .build_at(SheetPose {
        centre,
        ..Default::default()
    })
    .unwrap();
    for i in 0..21 * 21 {
        network
            .nodes_mut()
            .velocities_mut()
            .set(i, DVec3::new(0.0, 0.0, vz * bulge(i)));
    }
    let sheet = Sheet::new(network, Material::aluminium(), ModelSwitches::default()).unwrap();
    ChainMailSheet::new(sheet).with_integrator(
        &IntegratorSettings::CentralDifference {},
        TimeStep::Stable { safety },
    )
}

/// 1 at the sheet's centre, ½ at its corners.
fn bulge(i: usize) -> f64 {
    let (x, y) = ((i % 21) as f64 / 10.0 - 1.0, (i / 21) as f64 / 10.0 - 1.0);
    1.0 - 0.25 * (x * x + y * y)
}

struct Run {
    /// The largest momentum error, relative to the start's.
    momentum: f64,
    /// The largest ledger error of either sheet.
    ledger: f64,
    /// The smallest distance between a node of one and of the other, less
    /// `r_A + r_B`, m.
    closest: f64,
    /// The most inner nodes of the upper sheet below their partner in the
    /// lower (its edge nodes, a third of a spacing outside the lower
    /// sheet's, may slip round them).
    passed: usize,
}

fn throw(contact: bool, safety: f64) -> Run {
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::ZERO;
    world.integration_parameters.dt = 1e-6;
    let mut sheets = SheetSet::new();
    // (the upper one a third of a spacing along the diagonal: its nodes
    // land between the lower one's, not on them)
    let low = sheets.insert(sheet_at(0.0, 0.0, 0.0, safety));
    let high = sheets.insert(sheet_at(0.25e-3, 2e-3, -20.0, safety));
    let mut pipeline = ChainMailPipeline::new();
    pipeline.params.sheet_contact = contact;
    let momentum = |s: &SheetSet| sheets_momentum(s, [low, high]);
    let p0 = momentum(&sheets);
    let initial: Vec<f64> = [low, high]
        .iter()
        .map(|&h| sheets[h].sheet().ledger(0.0, 0.0).total())
        .collect();
    let reach = sheets[low].sheet().contact_radius().unwrap()
        + sheets[high].sheet().contact_radius().unwrap();
    let mut run = Run {
        momentum: 0.0,
        ledger: 0.0,
        closest: f64::INFINITY,
        passed: 0,
    };
    for step in 0..250 {
        pipeline.step_world(&mut world, &mut sheets).unwrap();
        run.momentum = run
            .momentum
            .max((momentum(&sheets) - p0).length() / p0.length());
        for (k, &h) in [low, high].iter().enumerate() {
            let e = sheets[h].sheet().ledger(0.0, initial[k]).balance_error();
            run.ledger = run.ledger.max(e.abs());
        }
        let (a, b) = (
            sheets[low].sheet().network().nodes().positions(),
            sheets[high].sheet().network().nodes().positions(),
        );
        let inner = |k: usize| (1..20).contains(&(k % 21)) && (1..20).contains(&(k / 21));
        let passed = (0..a.len())
            .filter(|&k| inner(k) && b.get(k).z < a.get(k).z)
            .count();
        run.passed = run.passed.max(passed);
        if step % 5 == 0 {
            for i in 0..a.len() {
                for j in 0..b.len() {
                    run.closest = run.closest.min((a.get(i) - b.get(j)).length() - reach);
                }
            }
        }
    }
    run
}

fn sheets_momentum(
    sheets: &SheetSet,
    handles: [maille::coupling::rapier::SheetHandle; 2],
) -> DVec3 {
    handles.iter().map(|&h| sheets[h].sheet().momentum()).sum()
}

#[test]
fn a_sheet_thrown_onto_another_stays_apart_with_momentum_kept() {
    let on = throw(true, 0.4);
    eprintln!(
        "sheet contact on: momentum {:.1e}, ledger {:.1e}, closest {:.2} µm, {} passed",
        on.momentum,
        on.ledger,
        on.closest * 1e6,
        on.passed
    );
    assert!(on.momentum < 1e-9, "momentum off by {:e}", on.momentum);
    assert_eq!(on.passed, 0, "nodes of the upper sheet went through");
    assert!(
        on.closest > -1e-6,
        "the sheets came {:.3} µm inside r_A + r_B",
        -on.closest * 1e6
    );
    assert!(on.closest < 20e-6, "they never met ({:e} m)", on.closest);
    // The ledger's error is central differences' own through the landing's
    // waves (the lower sheet's, against the little work it received): it
    // falls with the step, 7.1e-4 at 0.4 of the critical step to 5.1e-5
    // at 0.1, where a booking of the impulses that was wrong would stay.
    assert!(on.ledger < 1e-3, "ledger off by {:e}", on.ledger);
    let fine = throw(true, 0.1);
    eprintln!("at 0.1 of the critical step: ledger {:.1e}", fine.ledger);
    assert!(
        fine.ledger < 0.2 * on.ledger,
        "the ledger error did not fall with the step: {:e} against {:e}",
        fine.ledger,
        on.ledger
    );
    let off = throw(false, 0.4);
    eprintln!("off: {} passed, ledger {:.1e}", off.passed, off.ledger);
    assert!(
        off.passed > 300,
        "only {} passed without contact",
        off.passed
    );
    assert!(off.ledger < 1e-8, "{:e}", off.ledger);
}

/// The scene of issue 25's report: two 41² paper sheets 2 mm apart in one
/// `SheetSet`, each on its edges, struck by the paper's sphere at 600
/// m/s. Without contact between them the first sheet's nodes go through
/// the second (the report counted 561; 77 inner nodes within 40 µs here);
/// with it, none of the first's inner nodes is ever behind its partner in
/// the second. Either way the sphere is slowed by both sheets, well below
/// the 439.9 m/s one sheet leaves it (the paper's case).
#[test]
fn two_sheets_of_one_set_struck_at_600_m_s_do_not_pass_through_each_other() {
    let run = |contact: bool| {
        let mut world = crate::common::impact_world();
        let frame = world.insert_body(RigidBodyBuilder::fixed());
        let mut sheets = SheetSet::new();
        let mut handles = Vec::new();
        for z in [0.0, 2e-3] {
            let grid = SquareGrid::paper().nodes_per_side(41);
            let network = grid
                .build_at(SheetPose {
                    centre: DVec3::new(0.0, 0.0, z),
                    ..Default::default()
                })
                .unwrap();
            let sheet =
                Sheet::new(network, Material::aluminium(), ModelSwitches::default()).unwrap();
            let mut s = ChainMailSheet::new(sheet);
            s.attach(&grid.edges(), frame, &world.bodies).unwrap();
            handles.push(sheets.insert(s));
        }
        let (ball, collider) = world.insert(
            RigidBodyBuilder::dynamic()
                .translation(Vector::new(0.0, 0.0, -3.4e-3))
                .linvel(Vector::new(0.0, 0.0, 600.0)),
            ColliderBuilder::ball(3.35e-3).mass(4.4e-3),
        );
        let mut pipeline = ChainMailPipeline::new();
        pipeline.params.sheet_contact = contact;
        pipeline.couple(collider, &world.colliders).unwrap();
        let mut passed = 0;
        for _ in 0..40 {
            pipeline.step_world(&mut world, &mut sheets).unwrap();
            let (a, b) = (
                sheets[handles[0]].sheet().network().nodes().positions(),
                sheets[handles[1]].sheet().network().nodes().positions(),
            );
            let inner = |k: usize| (1..40).contains(&(k % 41)) && (1..40).contains(&(k / 41));
            let now = (0..a.len())
                .filter(|&k| inner(k) && a.get(k).z > b.get(k).z)
                .count();
            passed = passed.max(now);
        }
        (passed, world.bodies[ball].linvel().z)
    };
    let clock = std::time::Instant::now();
    let (passed, speed) = run(true);
    let on_s = clock.elapsed().as_secs_f64();
    let (passed_off, speed_off) = run(false);
    let off_s = clock.elapsed().as_secs_f64() - on_s;
    eprintln!(
        "two sheets of one set at 600 m/s, 40 µs: {passed} passed, sphere {speed:.1} m/s \
         ({on_s:.2} s); without contact {passed_off} passed, {speed_off:.1} m/s ({off_s:.2} s)"
    );
    assert_eq!(
        passed, 0,
        "{passed} nodes of the first sheet went through the second"
    );
    assert!(passed_off > 50, "only {passed_off} passed without contact");
    assert!(
        speed < 400.0,
        "the second sheet did not slow the sphere: {speed} m/s"
    );
}

/// Thin rings (`r = 0.2·h`, so `r_A + r_B = 0.4·h` leaves a link's middle
/// open between its two rings): a free 21² sheet thrown at 20 m/s onto
/// another, shifted half a spacing along x so that each of its nodes
/// lands on the middle of a link of the lower one. The links catch them;
/// without node–link contact they pass between the rings.
#[test]
fn thin_rings_of_one_set_land_on_the_other_sheet_s_links() {
    let h = 0.015 / 20.0;
    let thin =
        |dx: f64, z: f64, vz: f64| sheet_centred(DVec3::new(dx, 0.0, z), vz, 0.4, Some(0.2 * h));
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::ZERO;
    world.integration_parameters.dt = 1e-6;
    let mut sheets = SheetSet::new();
    let low = sheets.insert(thin(0.0, 0.0, 0.0));
    let high = sheets.insert(thin(0.5 * h, 1e-3, -20.0));
    let mut pipeline = ChainMailPipeline::new();
    let p0 = sheets_momentum(&sheets, [low, high]);
    let initial: Vec<f64> = [low, high]
        .iter()
        .map(|&h| sheets[h].sheet().ledger(0.0, 0.0).total())
        .collect();
    let (mut passed, mut worst_p, mut closest) = (0, 0.0f64, f64::INFINITY);
    let mut ledger = 0.0f64;
    for _ in 0..250 {
        pipeline.step_world(&mut world, &mut sheets).unwrap();
        let p = sheets_momentum(&sheets, [low, high]);
        worst_p = worst_p.max((p - p0).length() / p0.length());
        for (k, &s) in [low, high].iter().enumerate() {
            let e = sheets[s].sheet().ledger(0.0, initial[k]).balance_error();
            ledger = ledger.max(e.abs());
        }
        let (a, b) = (
            sheets[low].sheet().network().nodes().positions(),
            sheets[high].sheet().network().nodes().positions(),
        );
        // upper node (i, j) over the lower link (i, j)–(i + 1, j)
        for j in 1..20 {
            for i in 1..19 {
                let (p, q, c) = (a.get(i + 21 * j), a.get(i + 1 + 21 * j), b.get(i + 21 * j));
                passed += usize::from(c.z < 0.5 * (p.z + q.z));
                let e = q - p;
                let t = ((c - p).dot(e) / e.length_squared()).clamp(0.0, 1.0);
                closest = closest.min((c - p - t * e).length());
            }
        }
    }
    eprintln!(
        "thin rings: {passed} node-steps through, closest node to link {:.4} mm (ρ = {:.4} mm), \
         momentum {worst_p:.1e}, ledger {ledger:.1e}",
        closest * 1e3,
        0.4 * h * 1e3
    );
    assert!(ledger < 1e-3, "ledger off by {ledger:e}");
    assert_eq!(
        passed, 0,
        "upper nodes went between the lower sheet's rings"
    );
    assert!(closest > 0.4 * h - 1e-6, "a node {closest:e} m from a link");
    assert!(worst_p < 1e-12, "momentum off by {worst_p:e}");
}
