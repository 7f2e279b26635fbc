//! Dropping ruptured links from the link pass changes no force, heat or
//! motion: a sheet that tears badly runs the same with and without it.

use glam::DVec3;
use maille::studies::GridImpact;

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
    let mut run = GridImpact {
        compaction,
        ..GridImpact::torn(41)
    }
    .start()
    .unwrap();
    let mut elastic = Vec::new();
    for _ in 0..400 {
        run.step().unwrap();
        elastic.push(run.sheet.totals().elastic_energy);
    }
    let bits = |v: DVec3| v.to_array().map(f64::to_bits);
    let nodes = run.sheet.network().nodes();
    Torn {
        positions: nodes.positions().iter().map(bits).collect(),
        velocities: nodes.velocities().iter().map(bits).collect(),
        temperatures: nodes.temperatures().iter().map(|t| t.to_bits()).collect(),
        ball: bits(run.ball.linvel),
        broken: run.sheet.ruptures().iter().map(|e| e.link).collect(),
        elastic,
        in_pass: run.sheet.links_in_pass(),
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
