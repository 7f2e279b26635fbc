//! The rapier plugin: sheets in a rapier scene, hit by rigid bodies of any
//! shape. The shared-clock result is reproduced; momentum and angular
//! momentum are conserved; off-centre hits spin; attached nodes follow their
//! body and pull on it; every shape leaves no node inside; a height field is
//! refused.

use crate::common::rel;
use maille::coupling::rapier::{ChainMailPipeline, ChainMailSheet, SheetSet};
use maille::glam::DVec3;
use maille::integrators::TimeStep;
use maille::material::{Material, ModelSwitches};
use maille::network::{NodeSelection, SquareGrid};
use maille::rapier::prelude::*;
use maille::scenario::{Scenario, SupportCase};
use maille::sheet::Sheet;
use maille::simulation::Simulation;

/// A rapier world without gravity or speed cap.
fn world() -> PhysicsWorld {
    let mut w = PhysicsWorld::new();
    w.gravity = Vector::ZERO;
    w.integration_parameters.normalized_max_linear_velocity = Real::MAX;
    w
}

fn grid(n: usize, side: f64) -> maille::network::Network {
    SquareGrid {
        side,
        ..SquareGrid::paper().nodes_per_side(n)
    }
    .build()
    .unwrap()
}

#[test]
fn plugin_reproduces_the_shared_clock_paper_case() {
    let scenario = Scenario::paper(SupportCase::Edges, 600.0);
    let shared = Simulation::new(&scenario).unwrap().run().unwrap().summary;

    let mut network = SquareGrid::paper().build().unwrap();
    let edges = NodeSelection::edges(&network).unwrap();
    network.fix(&edges);
    let sheet = Sheet::new(network, Material::aluminium(), ModelSwitches::default()).unwrap();
    let dt = 0.4 * sheet.critical_time_step();
    let mut sheets = SheetSet::new();
    sheets.insert(ChainMailSheet::new(sheet));
    let mut w = world();
    w.integration_parameters.dt = dt;
    let (body, collider) = maille::simulation::projectile_body(scenario.projectile());
    let (ball, collider) = w.insert(body, collider);
    let mut pipeline = ChainMailPipeline::new();
    pipeline.couple(collider, &w.colliders).unwrap();
    let mut t = 0.0;
    while t < 35e-6 {
        pipeline.step_world(&mut w, &mut sheets).unwrap();
        t += dt;
    }
    let v = w.bodies[ball].linvel().z;
    assert!(
        rel(v, shared.final_velocity_m_s) < 1e-3,
        "plugin {v} m/s, shared clock {} m/s",
        shared.final_velocity_m_s
    );
}

/// Sheet plus one ball: momentum and angular momentum about the origin.
fn momenta(
    sheets: &SheetSet,
    w: &PhysicsWorld,
    ball: RigidBodyHandle,
    inertia: f64,
) -> (DVec3, DVec3) {
    let (mut p, mut l) = (DVec3::ZERO, DVec3::ZERO);
    for (_, s) in sheets.iter() {
        let n = s.sheet().network().nodes();
        for ((x, v), m) in n
            .positions()
            .iter()
            .zip(n.velocities().iter())
            .zip(n.masses())
        {
            p += *m * v;
            l += x.cross(*m * v);
        }
    }
    let rb = &w.bodies[ball];
    let (m, c, v) = (rb.mass(), rb.center_of_mass(), rb.linvel());
    p += m * v;
    l += c.cross(m * v) + inertia * rb.angvel();
    (p, l)
}

#[test]
fn free_floating_scene_conserves_momentum_and_angular_momentum() {
    // A free sheet, no gravity, hit off-centre and obliquely by a ball with
    // friction, ten sheet substeps per rapier step.
    let network = grid(21, 0.02);
    let sheet = Sheet::new(network, Material::aluminium(), ModelSwitches::default()).unwrap();
    let substep = 0.4 * sheet.critical_time_step();
    let mut sheets = SheetSet::new();
    sheets.insert(ChainMailSheet::new(sheet).with_friction(0.3));
    let mut w = world();
    w.integration_parameters.dt = 10.0 * substep;
    let (r, mass) = (3e-3, 4e-3);
    let (ball, collider) = w.insert(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(3e-3, 2e-3, -r))
            .linvel(Vector::new(40.0, 0.0, 300.0)),
        ColliderBuilder::ball(r).mass(mass),
    );
    let inertia = 0.4 * mass * r * r;
    let mut pipeline = ChainMailPipeline::new();
    pipeline.couple(collider, &w.colliders).unwrap();
    let (p0, l0) = momenta(&sheets, &w, ball, inertia);
    let (mut worst_p, mut worst_l): (f64, f64) = (0.0, 0.0);
    for _ in 0..100 {
        pipeline.step_world(&mut w, &mut sheets).unwrap();
        let (p, l) = momenta(&sheets, &w, ball, inertia);
        worst_p = worst_p.max((p - p0).length() / p0.length());
        worst_l = worst_l.max((l - l0).length() / l0.length());
    }
    // The ball really gave the sheet momentum and spin.
    let handle = sheets.iter().next().unwrap().0;
    let sheet_p: DVec3 = {
        let n = sheets[handle].sheet().network().nodes();
        n.velocities()
            .iter()
            .zip(n.masses())
            .map(|(v, m)| *m * v)
            .sum()
    };
    assert!(
        sheet_p.length() > 0.05 * p0.length(),
        "the sheet took only {sheet_p}"
    );
    assert!(
        w.bodies[ball].angvel().length() > 1.0,
        "the ball did not spin: {}",
        w.bodies[ball].angvel()
    );
    assert!(worst_p < 1e-9, "momentum off by {worst_p:e}");
    assert!(worst_l < 1e-9, "angular momentum off by {worst_l:e}");
}

#[test]
fn off_centre_hit_spins_the_right_way() {
    // A rod along x strikes a sheet that covers only its +x half: the sheet
    // pushes the +x end back, so the rod turns about +y. (Its half-width,
    // 3.5 mm, keeps the fixed edge's nodes, 1 mm apart, off its side faces:
    // a node exactly on a face would be in or out by roundoff.)
    let mut network = grid(21, 0.02);
    for c in network.nodes_mut().positions_mut().components_mut()[0].iter_mut() {
        *c += 0.012;
    }
    let edges = NodeSelection::edges(&network).unwrap();
    network.fix(&edges);
    let sheet = Sheet::new(network, Material::aluminium(), ModelSwitches::elastic()).unwrap();
    let dt = 0.4 * sheet.critical_time_step();
    let mut sheets = SheetSet::new();
    sheets.insert(ChainMailSheet::new(sheet));
    let mut w = world();
    w.integration_parameters.dt = 5.0 * dt;
    let (rod, collider) = w.insert(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(0.0, 0.0, -3.01e-3))
            .linvel(Vector::new(0.0, 0.0, 50.0)),
        ColliderBuilder::cuboid(0.015, 3.5e-3, 3e-3).mass(0.01),
    );
    let mut pipeline = ChainMailPipeline::new();
    pipeline.couple(collider, &w.colliders).unwrap();
    for _ in 0..40 {
        pipeline.step_world(&mut w, &mut sheets).unwrap();
    }
    let spin = w.bodies[rod].angvel();
    assert!(spin.y > 10.0, "spin {spin}");
    assert!(
        spin.x.abs() < 1e-6 * spin.y && spin.z.abs() < 1e-6 * spin.y,
        "spin {spin}"
    );
    assert!(w.bodies[rod].linvel().z < 50.0, "the rod was not slowed");
}

#[test]
fn attached_edge_follows_its_body_and_pulls_it() {
    // A sheet hangs by its edges on a free frame; the sheet starts moving
    // as a whole, so its links pull the frame along.
    let mut network = grid(15, 0.02);
    let edges = NodeSelection::edges(&network).unwrap();
    for i in 0..network.nodes().len() {
        if !edges.contains(i as u32) {
            network
                .nodes_mut()
                .velocities_mut()
                .set(i, DVec3::new(0.0, 0.0, 10.0));
        }
    }
    let sheet = Sheet::new(network, Material::aluminium(), ModelSwitches::elastic()).unwrap();
    // One sheet step per rapier step, well inside the stable step.
    let substep = 0.2 * sheet.critical_time_step();
    let mut w = world();
    let frame_mass = 0.02;
    let frame = w.insert_body(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(0.001, -0.002, 0.0))
            .additional_mass(frame_mass),
    );
    let mut chain_mail = ChainMailSheet::new(sheet);
    chain_mail.attach(&edges, frame, &w.bodies).unwrap();
    let mut sheets = SheetSet::new();
    let handle = sheets.insert(chain_mail);
    w.integration_parameters.dt = substep;
    let mut pipeline = ChainMailPipeline::new();
    let local: Vec<DVec3> = {
        let pose = *w.bodies[frame].position();
        let x = sheets[handle]
            .sheet()
            .network()
            .nodes()
            .positions()
            .to_vec();
        edges
            .indices()
            .iter()
            .map(|&i| pose.inverse() * x[i as usize])
            .collect()
    };
    let mut worst: f64 = 0.0;
    let mut moved = 0.0;
    let mut pull_before = DVec3::ZERO;
    let initial = sheets[handle].sheet().ledger(0.0, 0.0).total();
    for _ in 0..300 {
        let v0 = w.bodies[frame].linvel();
        let held = |sheets: &SheetSet| -> Vec<DVec3> {
            let v = sheets[handle]
                .sheet()
                .network()
                .nodes()
                .velocities()
                .to_vec();
            edges.indices().iter().map(|&i| v[i as usize]).collect()
        };
        let held0 = held(&sheets);
        let report = pipeline.step_world(&mut w, &mut sheets).unwrap();
        assert_eq!(report.substeps, 1);
        let v1 = w.bodies[frame].linvel();
        // what the frame spent moving the attached nodes with it
        let carried: DVec3 = held(&sheets)
            .iter()
            .zip(&held0)
            .map(|(v, v0)| crate::common::NODE_MASS * (*v - *v0))
            .sum();
        // Follows exactly.
        let pose = *w.bodies[frame].position();
        let sheet = sheets[handle].sheet();
        let x = sheet.network().nodes().positions().to_vec();
        for (&i, l) in edges.indices().iter().zip(&local) {
            worst = worst.max((x[i as usize] - pose * *l).length());
        }
        // Feels the pull: (m·Δv + what it gave the attached nodes)/Δt = the
        // mean of the links' pull on the attached nodes at the start and the
        // end of the step, as the kicks of central differences apply it.
        let pull: DVec3 = edges
            .indices()
            .iter()
            .map(|&i| sheet.link_forces().get(i as usize))
            .sum();
        let mean = 0.5 * (pull + pull_before);
        if mean.length() > 1e-6 {
            let change = (frame_mass * (v1 - v0) + carried) / substep;
            assert!(
                (change - mean).length() < 1e-6 * mean.length(),
                "m·a = {change}, pull {mean}"
            );
        }
        pull_before = pull;
        moved = w.bodies[frame].linvel().z;
    }
    assert!(
        worst < 1e-12,
        "an attached node strayed {worst:e} m from its body"
    );
    assert!(moved > 1e-3, "the frame was not pulled: {moved} m/s");
    // Energy: the work the frame does through its nodes is an exchange with
    // its own kinetic energy, not external work (booked as external, the
    // ledger was off by twice the frame's kinetic energy).
    let frame_kinetic = w.bodies[frame].kinetic_energy();
    let ledger = sheets[handle].sheet().ledger(frame_kinetic, initial);
    assert!(ledger.external_work.abs() < 1e-12 * initial, "{ledger:?}");
    // (1.0e-6 measured; the double count gave 5e-5.)
    assert!(ledger.balance_error().abs() < 1e-5, "{ledger:?}");
}

#[test]
fn every_shape_pushes_nodes_onto_its_surface() {
    let mesh = {
        let (v, i) = (
            vec![
                Vector::new(-2e-3, -2e-3, -2e-3),
                Vector::new(2e-3, -2e-3, -2e-3),
                Vector::new(2e-3, 2e-3, -2e-3),
                Vector::new(-2e-3, 2e-3, -2e-3),
                Vector::new(-2e-3, -2e-3, 2e-3),
                Vector::new(2e-3, -2e-3, 2e-3),
                Vector::new(2e-3, 2e-3, 2e-3),
                Vector::new(-2e-3, 2e-3, 2e-3),
            ],
            vec![
                [0, 2, 1],
                [0, 3, 2],
                [4, 5, 6],
                [4, 6, 7],
                [0, 1, 5],
                [0, 5, 4],
                [2, 3, 7],
                [2, 7, 6],
                [1, 2, 6],
                [1, 6, 5],
                [0, 4, 7],
                [0, 7, 3],
            ],
        );
        ColliderBuilder::trimesh_with_flags(v, i, TriMeshFlags::ORIENTED).unwrap()
    };
    let hull = {
        let pts: Vec<Vector> = (0..40)
            .map(|k| {
                let a = k as Real * 2.399963;
                let z = 1.0 - 2.0 * (k as Real + 0.5) / 40.0;
                let r = (1.0 - z * z).sqrt();
                2.5e-3 * Vector::new(r * a.cos(), r * a.sin(), z)
            })
            .collect();
        ColliderBuilder::convex_hull(&pts).unwrap()
    };
    let shapes: Vec<(&str, ColliderBuilder)> = vec![
        ("ball", ColliderBuilder::ball(2.5e-3)),
        ("cuboid", ColliderBuilder::cuboid(2e-3, 2e-3, 2e-3)),
        ("capsule", ColliderBuilder::capsule_x(2e-3, 1.5e-3)),
        ("cylinder", ColliderBuilder::cylinder(2e-3, 2e-3)),
        ("cone", ColliderBuilder::cone(2e-3, 2.5e-3)),
        ("convex polyhedron", hull),
        ("triangle mesh", mesh),
        (
            "compound",
            ColliderBuilder::compound(vec![
                (
                    Pose::from_translation(Vector::new(-1.5e-3, 0.0, 0.0)),
                    SharedShape::ball(1.5e-3),
                ),
                (
                    Pose::from_translation(Vector::new(1.5e-3, 0.0, 0.0)),
                    SharedShape::cuboid(1.5e-3, 1.5e-3, 1.5e-3),
                ),
            ]),
        ),
    ];
    for (name, builder) in shapes {
        // Start the body just below the sheet.
        let builder = {
            let top = builder.shape.compute_local_aabb().maxs.z;
            (builder, top)
        };
        let (builder, top) = builder;
        let network = grid(31, 0.012);
        let sheet = Sheet::new(network, Material::aluminium(), ModelSwitches::elastic()).unwrap();
        let dt = 0.4 * sheet.critical_time_step();
        let mut sheets = SheetSet::new();
        let handle = sheets.insert(ChainMailSheet::new(sheet).with_integrator(
            &maille::integrators::IntegratorSettings::CentralDifference {},
            TimeStep::default(),
        ));
        let mut w = world();
        w.integration_parameters.dt = 4.0 * dt;
        let (body, collider) = w.insert(
            RigidBodyBuilder::kinematic_velocity_based()
                .translation(Vector::new(2e-4, 1e-4, -top - 1e-4))
                .linvel(Vector::new(0.0, 0.0, 20.0)),
            builder,
        );
        let mut pipeline = ChainMailPipeline::new();
        pipeline.couple(collider, &w.colliders).unwrap();
        let mut touched = 0;
        for _ in 0..650 {
            let report = pipeline.step_world(&mut w, &mut sheets).unwrap();
            touched = touched.max(report.nodes_in_contact);
            let co = &w.colliders[collider];
            let x = sheets[handle]
                .sheet()
                .network()
                .nodes()
                .positions()
                .to_vec();
            for p in x {
                let proj = co.shape().project_point(co.position(), p, false);
                if proj.is_inside {
                    let depth = (proj.point - p).length();
                    assert!(depth < 1e-9, "{name}: a node is {depth:e} m inside");
                }
            }
        }
        assert!(touched >= 3, "{name}: only {touched} nodes touched");
        assert!(
            w.bodies[body].translation().z > 0.0,
            "{name}: the body did not go through the sheet's plane"
        );
    }
}

#[test]
fn a_height_field_is_refused_at_insertion() {
    let mut w = world();
    let heights = Array2::new(3, 3, vec![0.0; 9]);
    let (_, collider) = w.insert(
        RigidBodyBuilder::fixed(),
        ColliderBuilder::heightfield(heights, Vector::new(1.0, 0.1, 1.0)),
    );
    let mut pipeline = ChainMailPipeline::new();
    let err = pipeline
        .couple(collider, &w.colliders)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("height field") && err.contains("cannot touch"),
        "{err}"
    );
    assert!(pipeline.coupled().is_empty());
    // An unoriented mesh is refused too.
    let tri =
        ColliderBuilder::trimesh(vec![Vector::X, Vector::Y, Vector::Z], vec![[0, 1, 2]]).unwrap();
    let (_, collider) = w.insert(RigidBodyBuilder::fixed(), tri);
    let err = pipeline
        .couple(collider, &w.colliders)
        .unwrap_err()
        .to_string();
    assert!(err.contains("ORIENTED"), "{err}");
}

/// A coupled body at rapier's 400 m/s speed cap is refused (rapier would
/// clip it, as it did silently to 266.9 m/s before), and runs once the cap
/// is lifted; a body within 5 % of the cap is a typed warning.
#[test]
fn the_speed_cap_is_refused_or_lifted_never_silent() {
    let make = |speed: f64| {
        let mut w = PhysicsWorld::new();
        w.gravity = Vector::ZERO;
        w.integration_parameters.dt = 1e-6;
        let mut sheets = SheetSet::new();
        let sheet = Sheet::new(
            grid(21, 0.015),
            Material::aluminium(),
            ModelSwitches::default(),
        )
        .unwrap();
        sheets.insert(ChainMailSheet::new(sheet));
        let (_, collider) = w.insert(
            RigidBodyBuilder::dynamic()
                .translation(Vector::new(0.0, 0.0, -4e-3))
                .linvel(Vector::new(0.0, 0.0, speed)),
            ColliderBuilder::ball(3.35e-3).mass(4.4e-3),
        );
        let mut pipeline = ChainMailPipeline::new();
        pipeline.couple(collider, &w.colliders).unwrap();
        (w, sheets, pipeline)
    };
    let (mut w, mut sheets, mut pipeline) = make(600.0);
    let e = pipeline
        .step_world(&mut w, &mut sheets)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("speed cap") && e.contains("lift_speed_cap"),
        "{e}"
    );

    let (mut w, mut sheets, mut pipeline) = make(600.0);
    ChainMailPipeline::lift_speed_cap(&mut w.integration_parameters);
    let report = pipeline.step_world(&mut w, &mut sheets).unwrap();
    assert!(report.warnings.is_empty(), "{:?}", report.warnings);

    let (mut w, mut sheets, mut pipeline) = make(390.0);
    let report = pipeline.step_world(&mut w, &mut sheets).unwrap();
    assert!(
        matches!(
            report.warnings[..],
            [maille::Warning::SpeedCap { speed, cap, .. }] if speed == 390.0 && cap == 400.0
        ),
        "{:?}",
        report.warnings
    );
}

/// A node past the material's melting point is a typed warning, in the
/// pipeline's report (once per sheet) and in a run's summary.
#[test]
fn a_node_past_the_melting_point_is_a_warning() {
    let mut s = Scenario::paper(SupportCase::Edges, 600.0);
    s.sheet.nodes_per_side = 31;
    s.sheet.side = 0.0225;
    s.end.t_end = 1.5e-5;
    // The paper's case at 600 m/s heats its hottest node to about 480 K.
    s.material.melting_point = 400.0;
    let summary = Simulation::new(&s).unwrap().run().unwrap().summary;
    let hot: Vec<_> = summary
        .warnings
        .iter()
        .filter(|w| matches!(w, maille::Warning::AboveMeltingPoint { .. }))
        .collect();
    assert_eq!(hot.len(), 1, "{:?}", summary.warnings);
    if let maille::Warning::AboveMeltingPoint {
        temperature,
        melting_point,
        ..
    } = hot[0]
    {
        assert!(*temperature > 400.0 && *melting_point == 400.0);
    }
    s.material.melting_point = 933.0;
    let summary = Simulation::new(&s).unwrap().run().unwrap().summary;
    assert!(summary.warnings.is_empty(), "{:?}", summary.warnings);
}

/// A sheet built at any pose behaves as the same sheet in the x–y plane,
/// rotated: a sheet lying flat in rapier's y-up world (normal +y), hung by
/// its grid edges, struck from above against gravity along −y, gives the
/// rotated velocities of the x–y sheet struck along +z. And a sheet's own
/// gravity is not overwritten by the world's.
#[test]
fn a_sheet_at_any_pose_is_the_rotated_sheet() {
    use maille::network::SheetPose;
    let grid = SquareGrid {
        side: 0.015,
        ..SquareGrid::paper().nodes_per_side(21)
    };
    let run = |pose: SheetPose, gravity: Vector| {
        let r = pose.rotation;
        let mut w = world();
        w.gravity = gravity;
        w.integration_parameters.dt = 5e-7;
        let network = grid.build_at(pose).unwrap();
        let sheet = Sheet::new(network, Material::aluminium(), ModelSwitches::default()).unwrap();
        let frame = w.insert_body(RigidBodyBuilder::fixed());
        let mut chain_mail = ChainMailSheet::new(sheet);
        chain_mail.attach(&grid.edges(), frame, &w.bodies).unwrap();
        let mut sheets = SheetSet::new();
        sheets.insert(chain_mail);
        let start = pose.centre + r * DVec3::new(0.0, 0.0, -3.35e-3);
        let (ball, collider) = w.insert(
            RigidBodyBuilder::dynamic()
                .translation(start)
                .linvel(r * DVec3::new(0.0, 0.0, 300.0)),
            ColliderBuilder::ball(3.35e-3).mass(4.4e-3),
        );
        let mut pipeline = ChainMailPipeline::new();
        pipeline.couple(collider, &w.colliders).unwrap();
        for _ in 0..16 {
            pipeline.step_world(&mut w, &mut sheets).unwrap();
        }
        r.inverse() * w.bodies[ball].linvel()
    };
    let flat = run(SheetPose::IDENTITY, Vector::new(0.0, 0.0, -9.81));
    // Normal +y, grid x along +x: the grid's +z is the world's +y, so the
    // ball rises into the sheet against the world's gravity −y, as the flat
    // case's ball rises along +z against gravity −z.
    let pose = SheetPose::in_plane(DVec3::new(0.1, 0.5, -0.2), DVec3::Y, DVec3::X).unwrap();
    let posed = run(pose, Vector::new(0.0, -9.81, 0.0));
    assert!(flat.z < 299.0, "the sheet did not slow the ball: {flat}");
    assert!(
        (posed - flat).length() < 1e-6 * flat.length(),
        "posed {posed} against flat {flat}"
    );

    // The sheet's own gravity stays: zero here, in a world pulling at 9.81.
    let mut w = world();
    w.gravity = Vector::new(0.0, -9.81, 0.0);
    w.integration_parameters.dt = 1e-6;
    let sheet = Sheet::new(
        grid.build().unwrap(),
        Material::aluminium(),
        ModelSwitches::default(),
    )
    .unwrap();
    let mut sheets = SheetSet::new();
    let h = sheets.insert(ChainMailSheet::new(sheet).with_gravity(DVec3::ZERO));
    let mut pipeline = ChainMailPipeline::new();
    for _ in 0..3 {
        pipeline.step_world(&mut w, &mut sheets).unwrap();
    }
    let v = sheets[h].sheet().network().nodes().velocities();
    assert!(
        v.iter().all(|v| v == DVec3::ZERO),
        "the world's gravity moved the sheet"
    );
}

/// The three-call form cannot be misused silently: a `step` after a rapier
/// step that was not `finish`ed is an error naming `finish`.
#[test]
fn a_step_without_finish_is_an_error() {
    let mut w = world();
    w.integration_parameters.dt = 1e-6;
    let sheet = Sheet::new(
        grid(15, 0.0102),
        Material::aluminium(),
        ModelSwitches::default(),
    )
    .unwrap();
    let mut sheets = SheetSet::new();
    sheets.insert(ChainMailSheet::new(sheet));
    let (_, collider) = w.insert(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(0.0, 0.0, -3.35e-3))
            .linvel(Vector::new(0.0, 0.0, 300.0)),
        ColliderBuilder::ball(3.35e-3).mass(4.4e-3),
    );
    let mut pipeline = ChainMailPipeline::new();
    pipeline.couple(collider, &w.colliders).unwrap();
    let mut step = |p: &mut ChainMailPipeline, w: &mut PhysicsWorld| {
        p.step(
            w.gravity,
            &w.integration_parameters,
            &mut sheets,
            &mut w.bodies,
            &w.colliders,
            &w.broad_phase,
            &w.narrow_phase,
        )
    };
    step(&mut pipeline, &mut w).unwrap();
    w.step();
    let e = step(&mut pipeline, &mut w).unwrap_err().to_string();
    assert!(e.contains("finish"), "{e}");
    pipeline.finish(&mut w.bodies);
    step(&mut pipeline, &mut w).unwrap();
}

/// An adaptive integrator that cuts its step inside a substep steps again
/// to the substep's end: the sheet's clock stays rapier's. (Before, the
/// sheet fell behind by every cut, silently, while rapier moved its bodies
/// over the whole step.)
#[test]
fn an_adaptive_sheet_keeps_rapier_s_clock_through_its_cuts() {
    let mut network = grid(21, 0.015);
    let edges = NodeSelection::edges(&network).unwrap();
    network.fix(&edges);
    let sheet = Sheet::new(network, Material::aluminium(), ModelSwitches::default()).unwrap();
    let settings = maille::integrators::ImplicitMidpointSettings {
        max_iterations: 4,
        target_iterations: 3,
        ..Default::default()
    };
    let mut sheets = SheetSet::new();
    let handle = sheets.insert(ChainMailSheet::new(sheet).with_integrator(
        &maille::integrators::IntegratorSettings::ImplicitMidpoint(settings),
        TimeStep::default(),
    ));
    let mut w = world();
    w.integration_parameters.dt = 1e-6;
    let (_, collider) = w.insert(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(0.0, 0.0, -3.35e-3))
            .linvel(Vector::new(0.0, 0.0, 300.0)),
        ColliderBuilder::ball(3.35e-3).mass(4.4e-3),
    );
    let mut pipeline = ChainMailPipeline::new();
    pipeline.couple(collider, &w.colliders).unwrap();
    let mut substeps = 0u64;
    for _ in 0..20 {
        substeps += pipeline.step_world(&mut w, &mut sheets).unwrap().substeps as u64;
    }
    let totals = sheets[handle].sheet().totals();
    assert!(
        totals.steps > substeps,
        "no cut to test: {} sheet steps in {substeps} substeps",
        totals.steps
    );
    assert!(
        (totals.time - 20e-6).abs() < 1e-15,
        "the sheet is at {} s, rapier at 2e-5 s",
        totals.time
    );
}

#[test]
fn two_sheets_that_can_meet_are_warned_of_and_far_ones_are_not() {
    // Sheets of one SheetSet that do not touch each other (contact between
    // sheets off here): when their boxes come within a link, the pipeline
    // says so once; with it on (the default) they touch, and nothing is said.
    let sheet_at = |z: f64| {
        let mut network = grid(11, 0.01);
        for p in network.nodes_mut().positions_mut().components_mut()[2].iter_mut() {
            *p += z;
        }
        ChainMailSheet::new(
            Sheet::new(network, Material::aluminium(), ModelSwitches::default()).unwrap(),
        )
    };
    for (gap, contact, warned) in [
        (1e-3, false, true),
        (0.05, false, false),
        (1e-3, true, false),
    ] {
        let mut sheets = SheetSet::new();
        sheets.insert(sheet_at(0.0));
        sheets.insert(sheet_at(gap));
        let mut w = world();
        w.integration_parameters.dt = 1e-6;
        let mut pipeline = ChainMailPipeline::new();
        pipeline.params.sheet_contact = contact;
        let mut said = 0;
        for _ in 0..3 {
            let report = pipeline.step_world(&mut w, &mut sheets).unwrap();
            said += report
                .warnings
                .iter()
                .filter(|x| matches!(x, maille::Warning::SheetsMeet { sheets: [0, 1], .. }))
                .count();
        }
        assert_eq!(said, usize::from(warned), "sheets {gap} m apart");
    }
}

/// Every rupture of a pipeline's sheets arrives once as an event, through
/// the channel collector and in the report, with its link, the sheet's
/// rupture time and the link's midpoint; rapier's own step runs with
/// hooks and an event handler beside it.
#[test]
fn each_rupture_arrives_once_as_an_event() {
    use maille::coupling::rapier::{ChannelSheetEventCollector, SheetEvent};
    let crate::common::Struck {
        mut world,
        mut sheets,
        mut pipeline,
        sheet: handle,
        ..
    } = crate::common::struck(600.0, -3.35e-3, None);
    let edges = NodeSelection::edges(sheets[handle].sheet().network()).unwrap();
    let (sender, receiver) = std::sync::mpsc::channel();
    let collector = ChannelSheetEventCollector::new(sender);
    let (rapier_sender, _) = std::sync::mpsc::channel();
    let (force_sender, _) = std::sync::mpsc::channel();
    let (tear_sender, _) = std::sync::mpsc::channel();
    let rapier_events = ChannelEventCollector::new(rapier_sender, force_sender, tear_sender);
    let mut in_reports = Vec::new();
    for _ in 0..40 {
        let report = pipeline
            .step_world_with_events(&mut world, &mut sheets, &(), &rapier_events, &collector)
            .unwrap();
        let ruptured = report
            .events
            .iter()
            .filter(|e| matches!(e, SheetEvent::LinkRuptured { .. }))
            .count();
        assert_eq!(report.ruptures as usize, ruptured);
        // each rupture at its link's midpoint at the end of its rapier step
        let net = sheets[handle].sheet().network();
        let p = net.nodes().positions();
        for e in &report.events {
            if let SheetEvent::LinkRuptured { link, position, .. } = *e {
                let [a, b] = net.links().ends()[link as usize];
                assert_eq!(position, 0.5 * (p.get(a as usize) + p.get(b as usize)));
            }
        }
        in_reports.extend(report.events);
    }
    let events: Vec<SheetEvent> = receiver.try_iter().collect();
    assert_eq!(events, in_reports);
    let sheet = sheets[handle].sheet();
    let ruptures = sheet.ruptures();
    assert!(ruptures.len() > 20, "{} ruptures", ruptures.len());
    assert_eq!(ruptures.len(), sheet.network().links().broken_count());
    // The pieces cut free: each a whole piece over the intact links (a
    // search of its own here), none holding an edge node, and together
    // every node the edges no longer reach.
    let links = sheet.network().links();
    let n = sheet.network().nodes().len();
    let mut neighbours = vec![Vec::new(); n];
    for (&[a, b], _) in links
        .ends()
        .iter()
        .zip(links.intact())
        .filter(|(_, ok)| **ok)
    {
        neighbours[a as usize].push(b as usize);
        neighbours[b as usize].push(a as usize);
    }
    let mut reached = vec![false; n];
    let mut queue: Vec<usize> = edges.indices().iter().map(|&k| k as usize).collect();
    for &k in &queue {
        reached[k] = true;
    }
    while let Some(k) = queue.pop() {
        for &m in &neighbours[k] {
            if !reached[m] {
                reached[m] = true;
                queue.push(m);
            }
        }
    }
    let mut cut: Vec<u32> = events
        .iter()
        .filter_map(|e| match e {
            SheetEvent::Detached { sheet: s, nodes } => {
                assert_eq!(*s, handle);
                Some(nodes.clone())
            }
            _ => None,
        })
        .flatten()
        .collect();
    cut.sort_unstable();
    let unreached: Vec<u32> = (0..n as u32).filter(|&k| !reached[k as usize]).collect();
    eprintln!(
        "{} nodes cut free in {} pieces",
        cut.len(),
        events
            .iter()
            .filter(|e| matches!(e, SheetEvent::Detached { .. }))
            .count()
    );
    assert_eq!(cut, unreached);
    let ruptured: Vec<&SheetEvent> = events
        .iter()
        .filter(|e| matches!(e, SheetEvent::LinkRuptured { .. }))
        .collect();
    assert_eq!(ruptured.len(), ruptures.len());
    for (e, r) in ruptured.into_iter().zip(ruptures) {
        let SheetEvent::LinkRuptured {
            sheet: s,
            link,
            time,
            position,
        } = *e
        else {
            unreachable!()
        };
        assert_eq!((s, link, time), (handle, r.link, r.time));
        assert!(!sheet.network().links().intact()[link as usize]);
        assert!(time > 0.0 && time <= sheet.time());
        assert!(
            position.x.abs().max(position.y.abs()) <= 7.5e-3,
            "{position}"
        );
    }
    let mut links: Vec<u32> = ruptures.iter().map(|r| r.link).collect();
    links.sort_unstable();
    links.dedup();
    assert_eq!(links.len(), ruptures.len(), "a link ruptured twice");
}

/// A ray cast meets a flat sheet where geometry says: at `t = 0.25` for a
/// ray from 0.5 m below along `2·ẑ`, at the point under its origin, facing
/// it, with the nearest grid node; of two sheets the nearer; nothing
/// beyond `max_toi`, beside the sheet, along it, or filtered out.
#[test]
fn a_ray_meets_a_sheet_at_the_analytic_distance() {
    let grid = SquareGrid {
        side: 0.015,
        ..SquareGrid::paper().nodes_per_side(21)
    };
    let sheet_at = |z: f64| {
        let network = grid
            .build_at(maille::network::SheetPose {
                centre: DVec3::new(0.0, 0.0, z),
                ..Default::default()
            })
            .unwrap();
        ChainMailSheet::new(
            Sheet::new(network, Material::aluminium(), ModelSwitches::default()).unwrap(),
        )
    };
    let mut sheets = SheetSet::new();
    let far = sheets.insert(sheet_at(0.1));
    let near = sheets.insert(sheet_at(0.0));
    let origin = DVec3::new(1.1e-3, -2.3e-3, -0.5);
    let dir = DVec3::new(0.0, 0.0, 2.0);
    let (handle, hit) = sheets.cast_ray(origin, dir, 1.0, |_| true).unwrap();
    assert_eq!(handle, near);
    assert!((hit.toi - 0.25).abs() < 1e-12, "{}", hit.toi);
    assert!((hit.point - DVec3::new(1.1e-3, -2.3e-3, 0.0)).length() < 1e-12);
    assert_eq!(hit.normal, DVec3::new(0.0, 0.0, -1.0));
    // nodes at −7.5 mm + 0.75 mm·i: the nearest is (11, 7)
    assert_eq!(hit.node, 11 + 21 * 7);
    let (handle, hit) = sheets.cast_ray(origin, dir, 1.0, |h| h != near).unwrap();
    assert_eq!(handle, far);
    assert!((hit.toi - 0.3).abs() < 1e-12, "{}", hit.toi);
    assert!(sheets.cast_ray(origin, dir, 0.2, |_| true).is_none());
    assert!(
        sheets
            .cast_ray(DVec3::new(0.02, 0.0, -0.5), dir, 1.0, |_| true)
            .is_none()
    );
    assert!(
        sheets
            .cast_ray(DVec3::new(0.0, 0.0, -1e-3), DVec3::X, 1.0, |_| true)
            .is_none()
    );
}

/// `PipelineParameters::couple_all` couples a ball nobody named: it slows
/// exactly as the same ball coupled by name does (the same bits), a ball
/// the groups leave out flies through untouched, and no coupling at all
/// leaves it untouched too.
#[test]
fn coupling_all_colliders_sees_an_uncoupled_ball() {
    let run = |by_name: bool, all: Option<InteractionGroups>, ball_groups: InteractionGroups| {
        let mut world = crate::common::impact_world();
        let grid = SquareGrid {
            side: 0.015,
            ..SquareGrid::paper().nodes_per_side(15)
        };
        let network = grid.build().unwrap();
        let sheet = Sheet::new(network, Material::aluminium(), ModelSwitches::default()).unwrap();
        let frame = world.insert_body(RigidBodyBuilder::fixed());
        let mut chain_mail = ChainMailSheet::new(sheet);
        chain_mail
            .attach(&grid.edges(), frame, &world.bodies)
            .unwrap();
        let mut sheets = SheetSet::new();
        sheets.insert(chain_mail);
        let (ball, collider) = world.insert(
            RigidBodyBuilder::dynamic()
                .translation(Vector::new(0.0, 0.0, -3.35e-3))
                .linvel(Vector::new(0.0, 0.0, 300.0)),
            ColliderBuilder::ball(3.35e-3)
                .mass(4.4e-3)
                .collision_groups(ball_groups),
        );
        let mut pipeline = ChainMailPipeline::new();
        pipeline.params.couple_all = all;
        if by_name {
            pipeline.couple(collider, &world.colliders).unwrap();
        }
        for _ in 0..10 {
            pipeline.step_world(&mut world, &mut sheets).unwrap();
        }
        world.bodies[ball].linvel().z
    };
    let everyone = InteractionGroups::all();
    let named = run(true, None, everyone);
    let all = run(false, Some(everyone), everyone);
    assert!(named < 299.0, "the sheet did not slow the ball: {named}");
    assert_eq!(all.to_bits(), named.to_bits(), "{all} against {named}");
    let apart = InteractionGroups::new(Group::GROUP_2, Group::GROUP_2, InteractionTestMode::And);
    let only_one = InteractionGroups::new(Group::GROUP_1, Group::GROUP_1, InteractionTestMode::And);
    assert_eq!(run(false, Some(only_one), apart), 300.0);
    assert_eq!(run(false, None, everyone), 300.0);
}

/// `ChainMailSheet::builder()` in a y-up world: the sheet lies horizontal
/// (every node at y = 0, the x–z plane), is the x–y sheet turned onto it
/// node for node, pins the same nodes by grid index, weighs `ρ·t·side²`,
/// and bad sizes are refused by name.
#[test]
fn a_y_up_sheet_from_the_builder_pins_the_x_y_sheet_s_nodes_turned() {
    let builder = ChainMailSheet::builder().size(0.2).rings(50.0).pin_edges();
    let y_up = builder.build(Vector::new(0.0, -9.81, 0.0)).unwrap();
    let z_up = builder.build(Vector::new(0.0, 0.0, -9.81)).unwrap();
    let (a, b) = (
        y_up.sheet().network().nodes(),
        z_up.sheet().network().nodes(),
    );
    assert_eq!(a.len(), 11 * 11);
    let turn = maille::glam::DQuat::from_rotation_arc(DVec3::Z, DVec3::Y);
    for i in 0..a.len() {
        let (p, q) = (a.positions().get(i), b.positions().get(i));
        assert!(p.y.abs() < 1e-15, "node {i} at {p}");
        assert!(q.z.abs() < 1e-15, "node {i} at {q}");
        assert!((p - turn * q).length() < 1e-15, "node {i}: {p} against {q}");
    }
    assert_eq!(a.fixed(), b.fixed());
    let grid = builder.grid().unwrap();
    let edges: Vec<bool> = (0..a.len() as u32)
        .map(|k| grid.edges().contains(k))
        .collect();
    assert_eq!(a.fixed(), &edges[..]);
    assert_eq!(a.fixed().iter().filter(|f| **f).count(), 40);
    // by x–y position, the upright y-up sheet would give every node: refused
    for err in [
        NodeSelection::edges(y_up.sheet().network()).unwrap_err(),
        NodeSelection::corners(y_up.sheet().network(), 0.01).unwrap_err(),
    ] {
        match err {
            maille::MailleError::InvalidParameter { name, allowed, .. } => {
                assert!(name == "edges" || name == "corners", "{name}");
                assert!(allowed.contains("grid index"), "{allowed}");
            }
            e => panic!("{e}"),
        }
    }
    assert_eq!(
        NodeSelection::edges(z_up.sheet().network()).unwrap().len(),
        40
    );
    let mass: f64 = a.masses().iter().sum();
    assert!((mass - 2700.0 * 1e-3 * 0.04).abs() < 1e-12, "{mass} kg");
    for (b, name) in [
        (ChainMailSheet::builder().rings(0.0), "rings"),
        (ChainMailSheet::builder().size(f64::NAN), "size"),
        (ChainMailSheet::builder().rings(1e5), "rings"),
        (ChainMailSheet::builder().thickness(-1.0), "thickness"),
    ] {
        match b.build(Vector::ZERO) {
            Err(maille::MailleError::InvalidParameter { name: n, .. }) => assert_eq!(n, name),
            Err(e) => panic!("{name}: {e}"),
            Ok(_) => panic!("{name}: built"),
        }
    }
}

/// A builder sheet of titanium rings attached by its edges to a moving
/// kinematic frame: the edge nodes (by grid index) are attached and no
/// others held, the sheet weighs `ρ·t·side²` of Ti-6Al-4V, and after six frames
/// the edges are where the frame took them (0.1 m along x). Attaching
/// without the bodies, and an unknown material name, are refused by name.
#[test]
fn a_builder_sheet_attached_by_its_edges_follows_its_frame() {
    let mut world = PhysicsWorld::new(); // y up, 1/60 s
    let frame = world.insert_body(
        RigidBodyBuilder::kinematic_velocity_based().linvel(Vector::new(1.0, 0.0, 0.0)),
    );
    let builder = ChainMailSheet::builder()
        .size(0.1)
        .rings(100.0)
        .material(Material::named("titanium-6al-4v").unwrap())
        .attach_edges(frame);
    let sheet = builder.build_in(&world).unwrap();
    let grid = builder.grid().unwrap();
    assert_eq!(sheet.attachments().len(), 1);
    assert_eq!(
        sheet.attachments()[0].nodes,
        grid.edges().indices().to_vec()
    );
    let nodes = sheet.sheet().network().nodes();
    // (attached nodes move as their body prescribes: no others are held)
    let edges: Vec<bool> = (0..nodes.len() as u32)
        .map(|k| grid.edges().contains(k))
        .collect();
    assert_eq!(nodes.fixed(), &edges[..]);
    let mass: f64 = nodes.masses().iter().sum();
    assert!((mass - 4430.0 * 1e-3 * 0.01).abs() < 1e-12, "{mass} kg");
    let start: Vec<DVec3> = nodes.positions().iter().collect();
    let mut sheets = SheetSet::new();
    let handle = sheets.try_insert(sheet).unwrap();
    let mut pipeline = ChainMailPipeline::new();
    for _ in 0..6 {
        pipeline.step_world(&mut world, &mut sheets).unwrap();
    }
    let moved = world.bodies[frame].translation().x;
    assert!((moved - 0.1).abs() < 1e-9, "the frame moved {moved} m");
    let p = sheets[handle].sheet().network().nodes().positions();
    for &k in grid.edges().indices() {
        let d = p.get(k as usize) - start[k as usize];
        assert!(
            (d - DVec3::new(moved, 0.0, 0.0)).length() < 1e-9,
            "edge node {k} moved {d}"
        );
    }
    match builder.build(world.gravity) {
        Err(maille::MailleError::InvalidParameter { name, .. }) => assert_eq!(name, "attach"),
        other => panic!("{:?}", other.map(|_| ())),
    }
    match Material::named("steel") {
        Err(maille::MailleError::InvalidParameter { name, allowed, .. }) => {
            assert_eq!(name, "material");
            assert!(allowed.contains("stainless-steel-304"), "{allowed}");
        }
        other => panic!("{other:?}"),
    }
}

/// A ball of radius 10 mm swept at 2 m/s·ẑ from 0.5 m below a flat sheet
/// touches it at `t = (0.5 − 0.01)/2 = 0.245 s`, at the point above its
/// centre, with the nearest grid node and that node's cell; not within
/// 0.2 s; a ball beside the sheet never.
#[test]
fn a_swept_ball_meets_a_sheet_at_the_analytic_time() {
    let sheet = ChainMailSheet::builder()
        .size(0.015)
        .rings(20.0 / 0.015)
        .switches(ModelSwitches::default())
        .build(Vector::new(0.0, 0.0, -9.81))
        .unwrap();
    let mut sheets = SheetSet::new();
    let handle = sheets.insert(sheet);
    let ball = Ball::new(0.01);
    let pose = Pose::from_translation(Vector::new(1.1e-3, -2.3e-3, -0.5));
    let vel = Vector::new(0.0, 0.0, 2.0);
    let (h, hit) = sheets.cast_shape(&pose, vel, &ball, 1.0, |_| true).unwrap();
    assert_eq!(h, handle);
    assert!((hit.toi - 0.245).abs() < 1e-9, "{}", hit.toi);
    assert!(
        (hit.point - DVec3::new(1.1e-3, -2.3e-3, 0.0)).length() < 1e-9,
        "{}",
        hit.point
    );
    assert_eq!(hit.node, 11 + 21 * 7);
    let surface = sheets[handle].surface();
    assert!(surface.cells()[hit.cell as usize].contains(&hit.node));
    assert!(
        sheets
            .cast_shape(&pose, vel, &ball, 0.2, |_| true)
            .is_none()
    );
    let beside = Pose::from_translation(Vector::new(0.05, 0.0, -0.5));
    assert!(
        sheets
            .cast_shape(&beside, vel, &ball, 1.0, |_| true)
            .is_none()
    );
}

/// The rings containing a point: a node's own position gives that node;
/// a point 0.3 r off it the same; the middle of a cell (0.71 L from its
/// corners, beyond r = L/2) none; a filter that leaves the sheet out none.
#[test]
fn the_rings_containing_a_point_are_found() {
    let sheet = ChainMailSheet::builder()
        .size(0.015)
        .rings(20.0 / 0.015)
        .build(Vector::new(0.0, 0.0, -9.81))
        .unwrap();
    let r = sheet.sheet().contact_radius().unwrap();
    let at = sheet.sheet().network().nodes().positions().get(11 + 21 * 7);
    let mut sheets = SheetSet::new();
    let handle = sheets.insert(sheet);
    assert_eq!(
        sheets.intersections_with_point(at, |_| true),
        vec![(handle, 11 + 21 * 7)]
    );
    let off = at + DVec3::new(0.3 * r, 0.0, 0.0);
    assert_eq!(
        sheets.intersections_with_point(off, |_| true),
        vec![(handle, 11 + 21 * 7)]
    );
    let h = 0.015 / 20.0;
    let middle = at + DVec3::new(0.5 * h, 0.5 * h, 0.0);
    assert!(sheets.intersections_with_point(middle, |_| true).is_empty());
    assert!(sheets.intersections_with_point(at, |_| false).is_empty());
    assert!((r - 0.5 * h).abs() < 1e-15, "{r}");
}
