//! The paper's implicit midpoint rule: exact energy for a linear spring,
//! order 2 on a smooth problem, a staggered iteration that converges, an
//! adaptive step that cuts when forced, and agreement with central
//! differences on the paper case.

use crate::common::{SPACING, chain, rel};
use maille::glam::DVec3;
use maille::integrators::{
    CentralDifference, ImplicitMidpoint, ImplicitMidpointSettings, Integrator, IntegratorSettings,
    TimeStep,
};
use maille::material::{LinkLawKind, Material, ModelSwitches};
use maille::scenario::{Scenario, SupportCase};
use maille::sheet::Sheet;
use maille::simulation::Simulation;
use maille_cli::studies::SmoothImpulse;

fn implicit(adaptive: bool, tolerance: f64) -> ImplicitMidpointSettings {
    ImplicitMidpointSettings {
        adaptive,
        tolerance,
        max_iterations: 100,
        target_iterations: 100,
        ..ImplicitMidpointSettings::default()
    }
}

#[test]
fn midpoint_rule_conserves_a_linear_springs_energy() {
    // Two Hookean links along x, pre-stretched 1 % between fixed ends; the
    // middle node oscillates along the chain and neither link goes slack,
    // so the energy is quadratic.
    let mut network = chain(3);
    network.nodes_mut().fix(0);
    network.nodes_mut().fix(2);
    for c in network.nodes_mut().positions_mut().components_mut()[0].iter_mut() {
        *c *= 1.01;
    }
    network
        .nodes_mut()
        .velocities_mut()
        .set(1, DVec3::new(2.0, 0.0, 0.0));
    let material = Material {
        law: LinkLawKind::Hookean,
        ..Material::aluminium()
    };
    let mut sheet = Sheet::new(network, material, ModelSwitches::elastic()).unwrap();
    let e0 = sheet.ledger(0.0, 0.0).total();
    let dt = 0.5 * sheet.critical_time_step();
    let mut im = ImplicitMidpoint::new(implicit(false, 1e-10), TimeStep::Fixed(dt));
    let mut worst: f64 = 0.0;
    let mut lowest = f64::INFINITY;
    for _ in 0..2000 {
        im.step(&mut sheet, &mut [], dt).unwrap();
        worst = worst.max(rel(sheet.ledger(0.0, 0.0).total(), e0));
        let x = sheet.network().nodes().positions().to_vec();
        lowest = lowest.min(x[1].x - x[0].x).min(x[2].x - x[1].x);
    }
    assert!(lowest > SPACING, "a link went slack");
    assert!(worst < 1e-9, "energy drifted by {worst:e}");
    // A dozen periods went by, so the test saw the oscillation.
    assert!(sheet.time() > 10.0 * std::f64::consts::TAU * dt / 0.5);
}

/// The probe's velocity history of the smooth problem.
fn smooth_history(integrator: &mut dyn Integrator, safety: f64) -> Vec<f64> {
    let problem = SmoothImpulse {
        t_end: 10e-6,
        ..SmoothImpulse::default()
    };
    let mut sheet = problem.sheet().unwrap();
    let probe = problem.probe();
    let dt = safety * sheet.critical_time_step();
    let interval = problem.record_interval;
    let per_row = (interval / dt).ceil();
    let mut out = Vec::new();
    while sheet.time() < problem.t_end * (1.0 - 1e-12) {
        for _ in 0..per_row as usize {
            integrator
                .step(&mut sheet, &mut [], interval / per_row)
                .unwrap();
        }
        out.push(sheet.network().nodes().velocity(probe).z);
    }
    out
}

fn difference(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

#[test]
fn both_integrators_are_second_order_on_the_smooth_problem() {
    for name in ["central-difference", "implicit-midpoint"] {
        let run = |safety: f64| -> Vec<f64> {
            if name == "central-difference" {
                smooth_history(&mut CentralDifference::default(), safety)
            } else {
                let mut im = ImplicitMidpoint::new(implicit(false, 1e-10), TimeStep::default());
                smooth_history(&mut im, safety)
            }
        };
        let (h1, h2, h3) = (run(0.4), run(0.2), run(0.1));
        let order = (difference(&h1, &h2) / difference(&h2, &h3)).log2();
        assert!((order - 2.0).abs() < 0.2, "{name}: observed order {order}");
    }
}

#[test]
fn staggered_iteration_converges_on_the_paper_case() {
    let mut scenario = Scenario::paper(SupportCase::Edges, 600.0);
    scenario.end.t_end = 5e-6;
    scenario.integrator = IntegratorSettings::ImplicitMidpoint(ImplicitMidpointSettings {
        adaptive: false,
        ..ImplicitMidpointSettings::default()
    });
    let run = Simulation::new(&scenario).unwrap().run().unwrap();
    let s = &run.summary;
    assert_eq!(s.rejected_steps, 0);
    assert!(
        s.mean_iterations > 2.0 && s.mean_iterations < 12.0,
        "{} iterations a step",
        s.mean_iterations
    );
    // Once links yield and heat, the thermal field is re-solved with the
    // new stresses, and the staggering converges in a few passes.
    assert!(
        run.steps.iter().any(|r| r.staggered_passes >= 2),
        "the thermal field was never re-solved"
    );
    assert!(run.steps.iter().all(|r| r.staggered_passes <= 4));
    assert!(
        s.energy_balance_error < 1e-4,
        "ledger {:e}",
        s.energy_balance_error
    );
}

#[test]
fn adaptive_step_cuts_when_forced_too_large() {
    let mut scenario = Scenario::paper(SupportCase::Edges, 600.0);
    scenario.sheet.nodes_per_side = 41;
    scenario.end.t_end = 3e-6;
    scenario.time_step = TimeStep::Stable { safety: 1.5 };
    scenario.integrator = IntegratorSettings::implicit_midpoint();
    let run = Simulation::new(&scenario).unwrap().run().unwrap();
    assert!(run.summary.rejected_steps > 0, "never rejected a step");
    let first = run.steps[0];
    assert!(
        first.rejected > 0 && first.dt < 1.0 * 1.42e-7,
        "first step {first:?}"
    );
    // The same step without adaptivity is a clear error.
    scenario.integrator = IntegratorSettings::ImplicitMidpoint(ImplicitMidpointSettings {
        adaptive: false,
        ..ImplicitMidpointSettings::default()
    });
    let err = Simulation::new(&scenario)
        .unwrap()
        .run()
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("did not converge") && err.contains("dt =") && err.contains("t ="),
        "{err}"
    );
}

#[test]
fn both_integrators_agree_on_the_edge_case_at_500() {
    let mut scenario = Scenario::paper(SupportCase::Edges, 500.0);
    let cd = Simulation::new(&scenario).unwrap().run().unwrap().summary;
    scenario.integrator = IntegratorSettings::implicit_midpoint();
    let im = Simulation::new(&scenario).unwrap().run().unwrap().summary;
    assert!(cd.perforated && im.perforated);
    assert!(
        rel(im.final_velocity_m_s, cd.final_velocity_m_s) < 0.01,
        "final velocity {} vs {}",
        im.final_velocity_m_s,
        cd.final_velocity_m_s
    );
    let (a, b) = (
        cd.first_rupture_time_s.unwrap(),
        im.first_rupture_time_s.unwrap(),
    );
    assert!(
        (a - b).abs() <= 2.0 * cd.dt_max_s,
        "first rupture {a:e} vs {b:e}"
    );
}
