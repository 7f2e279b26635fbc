//! The plugin's sheet events beyond ruptures: a body through a sheet is
//! perforated once, past every standing node, and a stopped one never; the
//! contact-force events carry the body's momentum change over the step and
//! follow the collider's own threshold and flag; a non-strict pipeline
//! turns a sheet's failed step into an event, puts that sheet back to the
//! bit and steps the other sheets exactly as without it; a mode that
//! cannot step is refused at insertion.

use maille::coupling::StepMode;
use maille::coupling::rapier::{ChainMailPipeline, ChainMailSheet, SheetEvent, SheetSet};
use maille::glam::DVec3;
use maille::integrators::BackwardEulerSettings;
use maille::material::{Material, ModelSwitches};
use maille::network::SquareGrid;
use maille::rapier::prelude::*;
use maille::sheet::Sheet;

use crate::common::struck;

/// The nodes a search over intact links from the edge nodes reaches.
fn standing(sheet: &Sheet, n: usize) -> Vec<bool> {
    let links = sheet.network().links();
    let mut next = vec![Vec::new(); n * n];
    for (&[a, b], _) in links
        .ends()
        .iter()
        .zip(links.intact())
        .filter(|(_, ok)| **ok)
    {
        next[a as usize].push(b as usize);
        next[b as usize].push(a as usize);
    }
    let mut seen = vec![false; n * n];
    let mut todo: Vec<usize> = (0..n * n)
        .filter(|k| {
            let (i, j) = (k % n, k / n);
            i == 0 || j == 0 || i == n - 1 || j == n - 1
        })
        .collect();
    while let Some(k) = todo.pop() {
        if !std::mem::replace(&mut seen[k], true) {
            todo.extend(next[k].iter().copied());
        }
    }
    seen
}

#[test]
fn a_ball_through_a_sheet_is_perforated_once_and_a_stopped_one_never() {
    let mut s = struck(600.0, -3.36e-3, None);
    let (mut fired, mut at) = (Vec::new(), None);
    for step in 0..80 {
        let report = s.pipeline.step_world(&mut s.world, &mut s.sheets).unwrap();
        for e in report.events {
            if let SheetEvent::Perforated { body, .. } = e {
                fired.push(body);
                at.get_or_insert(step);
            }
        }
        if at.is_some() {
            break;
        }
    }
    assert_eq!(fired, vec![s.ball], "one perforation, of the ball");
    // when it is said, the ball's back is past every node still joined to
    // the edges (found by a search of this test's own)
    let (_, sheet) = s.sheets.iter().next().unwrap();
    let sheet = sheet.sheet();
    let up = standing(sheet, 21);
    let front = sheet
        .network()
        .nodes()
        .positions()
        .iter()
        .zip(&up)
        .filter(|(_, up)| **up)
        .map(|(p, _)| p.z)
        .fold(f64::NEG_INFINITY, f64::max);
    let back = s.world.bodies[s.ball].translation().z - 3.35e-3;
    assert!(
        back > front,
        "said at step {at:?} with the ball's back at {back:e} m, the sheet's front at {front:e} m"
    );
    assert!(sheet.totals().broken_links > 0);
    // twenty more steps: said once
    for _ in 0..20 {
        let report = s.pipeline.step_world(&mut s.world, &mut s.sheets).unwrap();
        assert!(
            !report
                .events
                .iter()
                .any(|e| matches!(e, SheetEvent::Perforated { .. }))
        );
    }

    // 100 m/s: the sheet stops the ball, and nothing is said
    let mut slow = struck(100.0, -3.36e-3, None);
    for _ in 0..200 {
        let report = slow
            .pipeline
            .step_world(&mut slow.world, &mut slow.sheets)
            .unwrap();
        assert!(
            !report
                .events
                .iter()
                .any(|e| matches!(e, SheetEvent::Perforated { .. }))
        );
    }
    assert!(
        slow.world.bodies[slow.ball].linvel().z < 5.0,
        "the slow ball is stopped: {} m/s",
        slow.world.bodies[slow.ball].linvel().z
    );
}

#[test]
fn contact_force_events_carry_the_body_s_momentum_change_past_its_threshold() {
    let threshold = 2000.0;
    let mut s = struck(100.0, -3.36e-3, Some(threshold));
    let (mut events, mut above, mut largest) = (0, 0, 0.0f64);
    for _ in 0..150 {
        let v0 = s.world.bodies[s.ball].linvel().z;
        let report = s.pipeline.step_world(&mut s.world, &mut s.sheets).unwrap();
        let force = 4.4e-3 * (s.world.bodies[s.ball].linvel().z - v0) / 1e-6;
        largest = largest.max(force.abs());
        if force.abs() > threshold * (1.0 + 1e-9) {
            above += 1;
        }
        for e in report.events {
            if let SheetEvent::ContactForce {
                body,
                total_force,
                total_force_magnitude,
                max_force,
                ..
            } = e
            {
                events += 1;
                assert_eq!(body, s.ball);
                assert!(
                    (total_force.z - force).abs() < 1e-9 * force.abs(),
                    "{} N in the event, {force} N from the ball's velocity",
                    total_force.z
                );
                assert_eq!(total_force_magnitude, total_force.length());
                assert!(total_force_magnitude > threshold);
                assert!(max_force.length() >= total_force_magnitude * (1.0 - 1e-9));
            }
        }
    }
    assert!(
        largest > 2.0 * threshold,
        "the sheet pushed {largest} N at most"
    );
    assert!(above > 3, "only {above} steps past the threshold");
    assert_eq!(events, above, "one event a step past the threshold");

    // the same ball without the collider's flag: no event
    let mut quiet = struck(100.0, -3.36e-3, None);
    for _ in 0..60 {
        let report = quiet
            .pipeline
            .step_world(&mut quiet.world, &mut quiet.sheets)
            .unwrap();
        assert!(
            !report
                .events
                .iter()
                .any(|e| matches!(e, SheetEvent::ContactForce { .. }))
        );
    }
}

/// A 9² sheet hanging by two corners under gravity, stepped in large steps
/// of 1/60 s; `failing`: Newton given one iteration and no step cut, which
/// cannot converge on a sagging sheet.
fn hanging(at_x: f64, failing: bool) -> ChainMailSheet {
    let grid = SquareGrid {
        side: 0.1,
        thickness: 1e-3,
        density: Some(2700.0),
        ..SquareGrid::paper().nodes_per_side(9)
    };
    let mut network = grid
        .build_at(maille::network::SheetPose {
            centre: DVec3::new(at_x, 0.0, 0.0),
            ..Default::default()
        })
        .unwrap();
    network.fix(&grid.corners(1e-3).unwrap());
    let sheet = Sheet::new(network, Material::aluminium(), ModelSwitches::default()).unwrap();
    let settings = if failing {
        BackwardEulerSettings {
            max_iterations: 1,
            max_step: 1.0 / 60.0,
            min_step: 1.0 / 60.0,
            ..BackwardEulerSettings::default()
        }
    } else {
        BackwardEulerSettings::default()
    };
    ChainMailSheet::new(sheet).with_mode(StepMode::LargeStep(settings))
}

#[test]
fn a_non_strict_pipeline_reports_a_failed_sheet_step_and_steps_the_others() {
    let positions = |set: &SheetSet| -> Vec<Vec<DVec3>> {
        set.iter()
            .map(|(_, s)| s.sheet().network().nodes().positions().iter().collect())
            .collect()
    };
    // strict: the failing sheet's error is the step's
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::new(0.0, 0.0, -9.81);
    let mut set = SheetSet::new();
    set.insert(hanging(0.0, true));
    let mut strict = ChainMailPipeline::new();
    assert!(strict.step_world(&mut world, &mut set).is_err());

    // not strict: an event, the failing sheet back to the bit, the other
    // stepped exactly as alone
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::new(0.0, 0.0, -9.81);
    let mut both = SheetSet::new();
    let bad = both.insert(hanging(0.0, true));
    both.insert(hanging(0.5, false));
    let start = positions(&both);
    let mut lenient = ChainMailPipeline::new();
    lenient.params.strict = false;
    let mut alone_world = PhysicsWorld::new();
    alone_world.gravity = world.gravity;
    let mut alone = SheetSet::new();
    alone.insert(hanging(0.5, false));
    let mut alone_pipeline = ChainMailPipeline::new();
    for frame in 0..3 {
        let report = lenient.step_world(&mut world, &mut both).unwrap();
        alone_pipeline
            .step_world(&mut alone_world, &mut alone)
            .unwrap();
        let failed: Vec<_> = report
            .events
            .iter()
            .filter_map(|e| match e {
                SheetEvent::StepFailed { sheet, error } => Some((*sheet, error.clone())),
                _ => None,
            })
            .collect();
        assert_eq!(failed.len(), 1, "frame {frame}: {failed:?}");
        assert_eq!(failed[0].0, bad);
        assert!(failed[0].1.contains("did not converge"), "{}", failed[0].1);
        let now = positions(&both);
        assert_eq!(
            now[0], start[0],
            "frame {frame}: the failed sheet is put back"
        );
        assert_eq!(
            now[1],
            positions(&alone)[0],
            "frame {frame}: the other steps as alone"
        );
        assert_ne!(now[1], start[1], "frame {frame}: the other sags");
    }
}

/// A mode whose settings are out of range is refused when the sheet is
/// inserted (and by the builder), naming the setting, not at the first step.
#[test]
fn a_mode_that_cannot_step_is_refused_at_insertion() {
    let bad = StepMode::LargeStep(BackwardEulerSettings {
        min_step: 1.0,
        max_step: 1e-3,
        ..BackwardEulerSettings::default()
    });
    let world = PhysicsWorld::new();
    let sheet = hanging(0.0, false).with_mode(bad.clone());
    let mut set = SheetSet::new();
    let err = set.try_insert(sheet).unwrap_err().to_string();
    assert!(err.contains("min_step"), "{err}");
    assert!(set.is_empty(), "nothing inserted");
    let err = ChainMailSheet::builder()
        .mode(bad)
        .build(world.gravity)
        .err()
        .expect("refused")
        .to_string();
    assert!(err.contains("min_step"), "{err}");
    // a good mode goes in (the test binary has the `large-step` feature)
    set.try_insert(hanging(0.0, false)).unwrap();
    assert_eq!(set.len(), 1);
}
