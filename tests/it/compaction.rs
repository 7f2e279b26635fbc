//! Dropping ruptured links from the link pass changes no force, heat or
//! motion: a sheet that tears badly runs the same with and without it.

use glam::{DMat3, DVec3};
use maille::contact::{Ball, ContactBody};
use maille::integrators::{CentralDifference, Integrator};
use maille::material::{Material, ModelSwitches};
use maille::network::{NodeSelection, SquareGrid};
use maille::sheet::Sheet;
use std::sync::Arc;

struct Torn {
    positions: Vec<[u64; 3]>,
    velocities: Vec<[u64; 3]>,
    temperatures: Vec<u64>,
    ball: [u64; 3],
    broken: Vec<u32>,
    elastic: Vec<f64>,
    in_pass: usize,
}

/// A 41 × 41 sheet, edges fixed, whose links rupture at a tenth of the
/// paper's plastic strain, struck at 600 m/s for 400 steps.
fn tear(compaction: bool) -> Torn {
    let h = SquareGrid::paper().spacing();
    let grid = SquareGrid {
        nodes_per_side: 41,
        side: 40.0 * h,
        ..SquareGrid::paper()
    };
    let mut network = grid.build().unwrap();
    network.fix(&NodeSelection::edges(&network).unwrap());
    let material = Material {
        rupture_plastic_strain: 0.003,
        ..Material::aluminium()
    };
    let mut sheet = Sheet::new(network, material, ModelSwitches::default())
        .unwrap()
        .with_link_compaction(compaction);
    let (r, mass) = (3.35e-3, 4.4e-3);
    let mut ball = ContactBody::new(
        Arc::new(Ball { radius: r }),
        DVec3::new(0.0, 0.0, -r),
        mass,
        DMat3::from_diagonal(DVec3::splat(1.0 / (0.4 * mass * r * r))),
    )
    .with_linvel(DVec3::new(0.0, 0.0, 600.0));
    let dt = 0.4 * sheet.critical_time_step();
    let mut cd = CentralDifference::default();
    let mut elastic = Vec::new();
    for _ in 0..400 {
        cd.step(&mut sheet, std::slice::from_mut(&mut ball), dt)
            .unwrap();
        ball.integrate(dt);
        elastic.push(sheet.totals().elastic_energy);
    }
    let bits = |v: DVec3| v.to_array().map(f64::to_bits);
    let nodes = sheet.network().nodes();
    Torn {
        positions: nodes.positions().iter().map(bits).collect(),
        velocities: nodes.velocities().iter().map(bits).collect(),
        temperatures: nodes.temperatures().iter().map(|t| t.to_bits()).collect(),
        ball: bits(ball.linvel),
        broken: sheet.ruptures().iter().map(|e| e.link).collect(),
        elastic,
        in_pass: sheet.links_in_pass(),
    }
}

#[test]
fn dropping_ruptured_links_changes_no_motion() {
    let (on, off) = (tear(true), tear(false));
    let links = 2 * 41 * 40;
    assert!(
        off.broken.len() * 32 > links,
        "the sheet tears: {} of {links} links",
        off.broken.len()
    );
    assert_eq!(off.in_pass, links, "without compaction every link stays");
    assert!(
        on.in_pass + on.broken.len() / 4 < links && on.in_pass + on.broken.len() >= links,
        "compaction dropped ruptured links: {} in the pass, {} broken",
        on.in_pass,
        on.broken.len()
    );
    assert_eq!(on.broken, off.broken, "the same links break, in order");
    assert!(on.positions == off.positions, "positions differ");
    assert!(on.velocities == off.velocities, "velocities differ");
    assert!(on.temperatures == off.temperatures, "temperatures differ");
    assert_eq!(on.ball, off.ball, "projectile velocity differs");
    // The stored energy is summed in other groups: equal to roundoff.
    for (a, b) in on.elastic.iter().zip(&off.elastic) {
        assert!((a - b).abs() <= 1e-12 * b.abs().max(1e-30), "{a} vs {b}");
    }
}
