//! The large step's error, measured: a 21 × 21 sheet of the paper's
//! aluminium (its areal mass, `SquareGrid::paper_at(21)`) held at its
//! edges, loaded by gravity ramped smoothly from 0 to 9.81 m/s² over 0.5 s
//! and held for 0.1 s more: a slow problem, whose explicit solution (central
//! differences at `0.4 ×` the critical step) is the reference. Backward
//! Euler at steps from 1e-5 s to 1/60 s against it, at 0.6 s: the
//! centre's sag, the largest node distance from the reference (as a
//! fraction of the reference sag), the steps and Newton iterations taken,
//! and the wall time.
//!
//! `cargo run --release --example large_step_error` (about 2 minutes)

use maille::glam::DVec3;
use maille::integrators::{
    BackwardEuler, BackwardEulerSettings, CentralDifference, Integrator, TimeStep,
};
use maille::material::{Material, ModelSwitches};
use maille::network::SquareGrid;
use maille::sheet::Sheet;
use std::time::Instant;

const RAMP: f64 = 0.5;
const END: f64 = 0.6;

fn sheet() -> Result<Sheet, maille::MailleError> {
    let grid = SquareGrid::paper_at(21);
    let mut network = grid.build()?;
    network.fix(&grid.edges());
    Sheet::new(network, Material::aluminium(), ModelSwitches::default())
}

/// The load's share at `s` of the ramp: `(1 − cos πs)/2`, smooth at both
/// ends (a linear ramp's kinks set the undamped explicit sheet ringing far
/// more, which is not the large step's error).
fn load(s: f64) -> f64 {
    if s >= 1.0 {
        1.0
    } else {
        0.5 * (1.0 - (std::f64::consts::PI * s).cos())
    }
}

/// Runs `integrator` to `END` in steps of at most `step` (s); returns the
/// positions, the steps, the iterations and the wall time (s).
fn run(
    integrator: &mut dyn Integrator,
    step: f64,
) -> Result<(Vec<DVec3>, u64, u64, f64), maille::MailleError> {
    let mut s = sheet()?;
    let start = Instant::now();
    let (mut t, mut steps, mut iterations) = (0.0, 0, 0);
    while t < END * (1.0 - 1e-12) {
        let dt = step.min(END - t);
        // gravity at the step's middle: the same load history at any step
        let g = 9.81 * load((t + 0.5 * dt) / RAMP);
        s.set_gravity(DVec3::new(0.0, 0.0, -g));
        let report = integrator.step(&mut s, &mut [], dt)?;
        t += report.dt;
        steps += 1;
        iterations += report.iterations as u64;
    }
    let wall = start.elapsed().as_secs_f64();
    let x = s.network().nodes().positions().iter().collect();
    Ok((x, steps, iterations, wall))
}

fn main() -> Result<(), maille::MailleError> {
    let reference_sheet = sheet()?;
    let explicit_step = 0.4 * reference_sheet.critical_time_step();
    let centre = reference_sheet.network().nodes().len() / 2;
    let mut explicit = CentralDifference::new(TimeStep::default());
    let (reference, steps, _, wall) = run(&mut explicit, explicit_step)?;
    let sag = -reference[centre].z;
    println!(
        "gravity ramped (1 − cos) over {RAMP} s, held to {END} s; 21² paper sheet on its edges\n\
         explicit reference: {steps} steps of {explicit_step:.2e} s, {wall:.2} s wall, centre sag {:.3} µm\n\n\
         step s      sag µm   error (of the sag)   steps   Newton iterations   wall s",
        sag * 1e6
    );
    for step in [1e-5, 1e-4, 1e-3, 1.0 / 240.0, 1.0 / 60.0] {
        let mut be = BackwardEuler::new(BackwardEulerSettings {
            max_step: step,
            ..Default::default()
        });
        let (x, steps, iterations, wall) = run(&mut be, step)?;
        let error = x
            .iter()
            .zip(&reference)
            .map(|(a, b)| (*a - *b).length())
            .fold(0.0, f64::max)
            / sag;
        println!(
            "{step:9.2e} {:10.3} {:16.2e} {:9} {:15} {:12.2}",
            -x[centre].z * 1e6,
            error,
            steps,
            iterations,
            wall
        );
    }
    Ok(())
}
