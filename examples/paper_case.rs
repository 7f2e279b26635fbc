//! One of the paper's impact cases through the library: the edge-supported
//! sheet struck at 600 m/s, stepped by hand so the projectile's velocity
//! can be watched, then summarised.
//!
//! `cargo run --release --example paper_case`

use maille::scenario::{Scenario, SupportCase};
use maille::simulation::Simulation;

fn main() -> Result<(), maille::MailleError> {
    let scenario = Scenario::paper(SupportCase::Edges, 600.0);
    let mut sim = Simulation::new(&scenario)?;
    let mut next_print = 0.0;
    while sim.outcome().is_none() {
        sim.step()?;
        let t = sim.sheet().time();
        if t >= next_print {
            let v = sim.projectile_velocity().z;
            let broken = sim.sheet().totals().broken_links;
            let ledger = sim.ledger().balance_error();
            println!(
                "t = {:5.1} µs   v = {v:6.1} m/s   broken links {broken:3}   ledger {ledger:+.1e}",
                t * 1e6
            );
            next_print += 2.5e-6;
        }
    }
    let s = sim.summary();
    println!(
        "\n{}: {} at {:.1} µs, leaving at {:.1} m/s; first rupture at {:.2} µs; {} links broken; T max {:.1} K",
        s.name,
        s.outcome.map_or("running", |o| o.label()),
        s.end_time_s * 1e6,
        s.final_velocity_m_s,
        s.first_rupture_time_s.unwrap_or(f64::NAN) * 1e6,
        s.broken_links,
        s.max_temperature_k
    );
    Ok(())
}
