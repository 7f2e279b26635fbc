use maille::glam::DVec3;
use maille::integrators::{BackwardEuler, BackwardEulerSettings, Integrator};
use maille::material::{Material, ModelSwitches};
use maille::network::{NodeSelection, SquareGrid};
use maille::sheet::Sheet;
use std::time::Instant;

fn main() -> Result<(), maille::MailleError> {
    let n: usize = std::env::var("N")
        .ok()
        .map(|s| s.parse().unwrap())
        .unwrap_or(21);
    let dt: f64 = std::env::var("DT")
        .ok()
        .map(|s| s.parse().unwrap())
        .unwrap_or(1.0 / 240.0);
    let steps: usize = std::env::var("STEPS")
        .ok()
        .map(|s| s.parse().unwrap())
        .unwrap_or(20);
    let mut network = SquareGrid::paper().nodes_per_side(n).build()?;
    let edges = NodeSelection::edges(&network)?;
    network.fix(&edges);
    let mut sheet = Sheet::new(network, Material::aluminium(), ModelSwitches::default())?
        .with_gravity(DVec3::new(0.0, 0.0, -9.81));
    let mut be = BackwardEuler::new(BackwardEulerSettings {
        max_step: dt,
        ..Default::default()
    });
    let initial = sheet.ledger(0.0, 0.0).total();
    println!("critical {:e}", sheet.critical_time_step());
    for s in 0..steps {
        let t = Instant::now();
        let r = be.step(&mut sheet, &mut [], dt)?;
        let lowest = sheet
            .network()
            .nodes()
            .positions()
            .iter()
            .map(|p| p.z)
            .fold(f64::INFINITY, f64::min);
        let l = sheet.ledger(0.0, initial);
        println!(
            "{s:3} it {:2} evals {:3} {:7.1} ms  lowest {:.6e}  KE {:.3e} el {:.3e} ext {:.3e} damp {:.3e} imb {:.3e} maxT {:.2}",
            r.iterations,
            r.force_evaluations,
            t.elapsed().as_secs_f64() * 1e3,
            lowest,
            l.kinetic_nodes,
            l.elastic,
            l.external_work,
            l.damping,
            l.imbalance(),
            sheet.totals().max_temperature
        );
    }
    Ok(())
}
