//! How the plugin steps a sheet: explicit substeps, large implicit steps,
//! or switched between them. A sheet whose explicit substeps would blow the
//! budget falls back to the large step, said once and taken exactly as a
//! forced large step; a switched impact leaves the projectile at the
//! all-explicit run's speed, explicit only while the projectile is near,
//! large again once the sheet is calm.

use maille::coupling::rapier::{
    ChainMailPipeline, ChainMailSheet, PipelineParameters, PipelineReport, SheetSet,
};
use maille::coupling::{StepKind, StepMode, StepReason, SwitchRule};
use maille::integrators::BackwardEulerSettings;
use maille::material::{Material, ModelSwitches};
use maille::network::SquareGrid;
use maille::rapier::prelude::*;
use maille::sheet::Sheet;

/// The paper's sheet at `n²` nodes (the same areal mass), edges fixed.
fn paper_sheet(n: usize) -> Sheet {
    let grid = SquareGrid::paper_at(n);
    let mut network = grid.build().unwrap();
    network.fix(&grid.edges());
    Sheet::new(network, Material::aluminium(), ModelSwitches::default()).unwrap()
}

/// A 41² aluminium sheet on its edges under gravity at rapier's 1/240 s
/// (issue 13's new user: 73 267 substeps of the paper's node mass, 6.4 s
/// of wall time for one rapier step, silently). With the default budget,
/// the rapier step is taken by large steps with one typed warning naming
/// the substeps it would have needed (`⌈Δt/(0.4·Δt_crit)⌉`), and the sheet
/// then moves exactly as a forced `StepMode::LargeStep` sheet does.
#[test]
fn a_step_over_the_substep_budget_is_taken_large_and_said_once() {
    let dt = 1.0 / 240.0;
    let run = |mode: StepMode| {
        let sheet = paper_sheet(41);
        let substeps = (dt / (0.4 * sheet.critical_time_step())).ceil() as u64;
        let links = sheet.network().links().len() as u64;
        let mut sheets = SheetSet::new();
        let h = sheets.insert(ChainMailSheet::new(sheet).with_mode(mode));
        let mut w = PhysicsWorld::new();
        w.gravity = Vector::new(0.0, 0.0, -9.81);
        w.integration_parameters.dt = dt;
        let mut pipeline = ChainMailPipeline::new();
        let reports: Vec<PipelineReport> = (0..3)
            .map(|_| pipeline.step_world(&mut w, &mut sheets).unwrap())
            .collect();
        let z: Vec<f64> = sheets[h].sheet().network().nodes().positions().components()[2].to_vec();
        (reports, z, substeps, links)
    };
    let (reports, z, substeps, links) = run(StepMode::Explicit);
    assert!(substeps > 20_000, "{substeps} substeps");
    match &reports[0].warnings[..] {
        [
            maille::Warning::SubstepBudget {
                sheet: 0,
                substeps: s,
                needed,
                budget,
            },
        ] => {
            assert_eq!(*s, substeps);
            assert_eq!(*needed, substeps * links);
            assert_eq!(Some(*budget), PipelineParameters::default().substep_budget);
        }
        w => panic!("expected one substep-budget warning, got {w:?}"),
    }
    for r in &reports {
        assert_eq!(r.sheets[0].kind, StepKind::LargeStep);
        assert!(matches!(r.sheets[0].reason, StepReason::Budget { .. }));
        assert!(r.sheets[0].iterations >= 1);
    }
    assert!(reports[1].warnings.is_empty() && reports[2].warnings.is_empty());
    let (forced, z_forced, ..) = run(StepMode::LargeStep(BackwardEulerSettings::default()));
    assert_eq!(forced[0].sheets[0].reason, StepReason::Forced);
    assert_eq!(z, z_forced, "the budget's large step is not the forced one");
    // It sagged: the centre is below the edges after 12.5 ms of gravity.
    let centre = z[z.len() / 2];
    assert!(centre < -1e-6, "centre at {centre} m");
}

/// The paper's sphere at 250 m/s through a 21² paper sheet (edges fixed,
/// no gravity) in a rapier scene at 1e-4 s for 10 ms, in `StepMode::Auto`
/// and all explicit: the auto sheet takes large steps while the sphere is
/// far, explicit substeps from the step its swept box reaches the sheet
/// (the reason: a fast body at 250 m/s), through the yielding and the
/// tearing after it (64 of the 100 rapier steps explicit), large steps
/// again once calm for 1 ms; the sphere leaves at the all-explicit run's
/// speed to 0.5 % (113.2 m/s; the same bits, as no large step touched the
/// sheet while the sphere was near).
#[test]
fn a_switched_impact_matches_the_all_explicit_one() {
    let dt = 1e-4;
    const SPEED: f64 = 250.0;
    const STEPS: usize = 100;
    let run = |mode: StepMode| {
        let mut sheets = SheetSet::new();
        sheets.insert(ChainMailSheet::new(paper_sheet(21)).with_mode(mode));
        let mut w = PhysicsWorld::new();
        w.gravity = Vector::ZERO;
        w.integration_parameters.dt = dt;
        ChainMailPipeline::lift_speed_cap(&mut w.integration_parameters);
        let (ball, collider) = w.insert(
            RigidBodyBuilder::dynamic()
                .translation(Vector::new(0.0, 0.0, -0.15))
                .linvel(Vector::new(0.0, 0.0, SPEED)),
            ColliderBuilder::ball(3.35e-3).mass(4.4e-3),
        );
        let mut pipeline = ChainMailPipeline::new();
        pipeline.params.substep_budget = None;
        pipeline.couple(collider, &w.colliders).unwrap();
        let reports: Vec<PipelineReport> = (0..STEPS)
            .map(|_| pipeline.step_world(&mut w, &mut sheets).unwrap())
            .collect();
        (reports, w.bodies[ball].linvel().z)
    };
    let (explicit, v_explicit) = run(StepMode::Explicit);
    assert!(
        explicit
            .iter()
            .all(|r| r.sheets[0].kind == StepKind::Explicit)
    );
    let rule = SwitchRule {
        calm_time: 1e-3,
        ..Default::default()
    };
    let (auto, v_auto) = run(StepMode::Auto(rule));

    let kinds: Vec<(StepKind, StepReason)> = auto
        .iter()
        .map(|r| (r.sheets[0].kind, r.sheets[0].reason))
        .collect();
    let explicit_steps = kinds
        .iter()
        .filter(|(k, _)| *k == StepKind::Explicit)
        .count();
    eprintln!(
        "auto: {explicit_steps} explicit rapier steps of {STEPS}; sphere: auto {v_auto} m/s, explicit {v_explicit} m/s"
    );
    // Far: large, until the sphere's sweep over a step (25 mm) reaches the
    // sheet.
    assert_eq!(
        kinds[0],
        (StepKind::LargeStep, StepReason::Calm),
        "{kinds:?}"
    );
    let first = kinds
        .iter()
        .position(|(k, _)| *k == StepKind::Explicit)
        .expect("never explicit");
    assert!(
        matches!(kinds[first].1, StepReason::FastBody { speed } if speed == SPEED),
        "{:?}",
        kinds[first]
    );
    assert!(first >= 1, "explicit from the start: {kinds:?}");
    // And large again at the end, calm.
    assert_eq!(
        kinds[STEPS - 1],
        (StepKind::LargeStep, StepReason::Calm),
        "{kinds:?}"
    );
    assert!(
        explicit_steps < 80,
        "{explicit_steps} explicit steps of {STEPS}: {kinds:?}"
    );
    assert!(v_explicit > 100.0 && v_explicit < 590.0, "{v_explicit} m/s");
    assert!(
        (v_auto - v_explicit).abs() < 5e-3 * v_explicit,
        "auto {v_auto} m/s, explicit {v_explicit} m/s"
    );
}

/// The budget never turns an impact into large steps: a 21² sheet with the
/// paper's sphere at 600 m/s about to strike, a budget far below what the
/// rapier step needs, stays explicit and warns nothing; the same sheet with
/// no body near takes the large step.
#[test]
fn an_impact_over_the_budget_stays_explicit() {
    let dt = 1e-4;
    let run = |with_sphere: bool| {
        let mut sheets = SheetSet::new();
        sheets.insert(ChainMailSheet::new(paper_sheet(21)));
        let mut w = PhysicsWorld::new();
        w.gravity = Vector::ZERO;
        w.integration_parameters.dt = dt;
        ChainMailPipeline::lift_speed_cap(&mut w.integration_parameters);
        let mut pipeline = ChainMailPipeline::new();
        pipeline.params.substep_budget = Some(1000);
        if with_sphere {
            let (_, collider) = w.insert(
                RigidBodyBuilder::dynamic()
                    .translation(Vector::new(0.0, 0.0, -0.01))
                    .linvel(Vector::new(0.0, 0.0, 600.0)),
                ColliderBuilder::ball(3.35e-3).mass(4.4e-3),
            );
            pipeline.couple(collider, &w.colliders).unwrap();
        }
        pipeline.step_world(&mut w, &mut sheets).unwrap()
    };
    let impact = run(true);
    assert_eq!(impact.sheets[0].kind, StepKind::Explicit);
    assert!(impact.sheets[0].steps > 100, "{:?}", impact.sheets[0]);
    assert!(impact.warnings.is_empty(), "{:?}", impact.warnings);
    let calm = run(false);
    assert_eq!(calm.sheets[0].kind, StepKind::LargeStep);
    assert!(matches!(calm.sheets[0].reason, StepReason::Budget { .. }));
}
