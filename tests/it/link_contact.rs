//! Contact between a node and a link: below a contact radius of
//! `L/√6` the rings leave gaps (or nearly), and a node is kept `2r` from every link
//! it is not a neighbour of. A node striking a link is caught as a
//! perfectly inelastic two-body capture (closed form), with momentum and
//! angular momentum kept and the loss in the ledger's contact column; a
//! layer offset by half a cell over another does not pass through its
//! cells.

use crate::common::{AREA, NODE_MASS, SPACING};
use maille::contact::ContactBody;
use maille::glam::DVec3;
use maille::integrators::{CentralDifference, Integrator};
use maille::material::{Material, ModelSwitches};
use maille::network::{Links, Network, Nodes};
use maille::sheet::Sheet;

/// A free link along x from the origin, `SPACING` long, and a free node
/// `h` above the point `t` along it, falling onto it at `speed` (m/s);
/// contact radius `radius` (m).
fn node_onto_link(t: f64, h: f64, speed: f64, radius: f64) -> Sheet {
    let mut nodes = Nodes::default();
    nodes.push(DVec3::ZERO, NODE_MASS, 300.0);
    nodes.push(DVec3::new(SPACING, 0.0, 0.0), NODE_MASS, 300.0);
    nodes.push(DVec3::new(t * SPACING, 0.0, h), NODE_MASS, 300.0);
    nodes.velocities_mut().set(2, DVec3::new(0.0, 0.0, -speed));
    let mut links = Links::default();
    links.push(0, 1, AREA);
    let network = Network::new(nodes, links).unwrap();
    Sheet::new(network, Material::default(), ModelSwitches::default())
        .unwrap()
        .with_contact_radius(radius)
        .unwrap()
}

fn angular_momentum(sheet: &Sheet) -> DVec3 {
    let n = sheet.network().nodes();
    (0..n.len())
        .map(|i| NODE_MASS * n.position(i).cross(n.velocities().get(i)))
        .sum()
}

/// The node's height over the link's line at its place along it.
fn height_over_link(sheet: &Sheet) -> f64 {
    let n = sheet.network().nodes();
    let (a, b, c) = (n.position(0), n.position(1), n.position(2));
    let e = (b - a).normalize();
    let q = a + (c - a).dot(e) * e;
    (c - q).z.signum() * (c - q).length()
}

#[test]
fn a_node_caught_by_a_link_s_middle_moves_on_with_it_at_a_third_of_its_speed() {
    // r = 0.2 L: two rings 2r apart leave the link's middle open (its ends
    // are L/2 = 2.5 r from a node crossing there), so only the link can
    // catch the node.
    let (r, v) = (0.2 * SPACING, 100.0);
    let mut sheet = node_onto_link(0.5, 1.2 * SPACING, v, r);
    let dt = 1e-8;
    let mut none: [ContactBody; 0] = [];
    let kinetic0 = 0.5 * NODE_MASS * v * v;
    let mut lowest = f64::INFINITY;
    for _ in 0..2000 {
        CentralDifference::default()
            .step(&mut sheet, &mut none, dt)
            .unwrap();
        lowest = lowest.min(height_over_link(&sheet));
    }
    assert!(
        lowest > 2.0 * r * (1.0 - 1e-9),
        "the node came {lowest:e} m from the link, 2r = {:e} m",
        2.0 * r
    );
    // Inelastic capture at the middle: the link's point there weighs 2m
    // (W = w + w/4 + w/4), so the three move on at v/3.
    let vel = sheet.network().nodes().velocities();
    for i in 0..3 {
        let u = vel.get(i);
        assert!((u.z + v / 3.0).abs() < 1e-9 * v, "node {i}: {u:?}");
        assert!(u.x.abs() + u.y.abs() < 1e-9 * v, "node {i}: {u:?}");
    }
    let p = sheet.momentum();
    assert!((p.z + NODE_MASS * v).abs() < 1e-12 * NODE_MASS * v, "{p:?}");
    // It lost 2/3 of its kinetic energy, to the contact column.
    let ledger = sheet.ledger(0.0, kinetic0);
    let lost = ledger.contact_dissipation;
    assert!(
        (lost - 2.0 / 3.0 * kinetic0).abs() < 1e-6 * kinetic0,
        "lost {lost:e} J of {kinetic0:e} J"
    );
    assert!(ledger.balance_error().abs() < 1e-9, "{ledger:?}");
    let work = sheet.self_contact_work().unwrap();
    assert!(work.link_pairs_near > 0, "{work:?}");
}

#[test]
fn a_node_striking_a_link_off_its_middle_keeps_momentum_and_angular_momentum() {
    let (r, v) = (0.2 * SPACING, 100.0);
    let mut sheet = node_onto_link(0.25, 1.2 * SPACING, v, r);
    let dt = 1e-8;
    let mut none: [ContactBody; 0] = [];
    let (p0, l0) = (sheet.momentum(), angular_momentum(&sheet));
    let mut lowest = f64::INFINITY;
    for _ in 0..2000 {
        CentralDifference::default()
            .step(&mut sheet, &mut none, dt)
            .unwrap();
        let (p, l) = (sheet.momentum(), angular_momentum(&sheet));
        assert!((p - p0).length() < 1e-12 * p0.length(), "{p:?} {p0:?}");
        // (about the origin: the node's lever arm is ~0.2 mm)
        let scale = NODE_MASS * v * SPACING;
        assert!((l - l0).length() < 1e-10 * scale, "{l:?} {l0:?}");
        lowest = lowest.min(height_over_link(&sheet));
    }
    assert!(lowest > 2.0 * r * (1.0 - 1e-9), "{lowest:e}");
    // The link turned: its near end (t = 0.25 from it) took 3/4 of the
    // blow, its far end 1/4.
    let vel = sheet.network().nodes().velocities();
    assert!(
        vel.get(0).z < vel.get(1).z,
        "{:?} {:?}",
        vel.get(0),
        vel.get(1)
    );
}

#[test]
fn at_the_default_radius_links_take_no_part() {
    // r = L/2: the rings cover links and cells; r = 0.42 L still holds a
    // ring resting in a cell's middle at more than 30° (threshold L/√6).
    for (r, on) in [(0.5, false), (0.42, false), (0.40, true), (0.2, true)] {
        let mut sheet = node_onto_link(0.5, 1.2 * SPACING, 100.0, r * SPACING);
        let mut none: [ContactBody; 0] = [];
        for _ in 0..2000 {
            CentralDifference::default()
                .step(&mut sheet, &mut none, 1e-8)
                .unwrap();
        }
        let work = sheet.self_contact_work().unwrap();
        assert_eq!(work.link_pairs_near > 0, on, "r = {r} L: {work:?}");
    }
}

/// A 21² sheet on its edges (cells 0.75 mm) and a free 11² patch 1 mm
/// behind it, shifted half a cell along both axes so that each of its
/// cells lies over one of the sheet's nodes; rings of radius 0.25 mm
/// (`0.33·L`: two rings 2r apart leave a cell's middle open, 0.53 mm from
/// its corners); the sphere at 300 m/s.
const OFFSET_PATCH: &str = r#"
name = "offset-patch"
[[sheets]]
grid = { nodes_per_side = 21, side = 0.015, contact_radius = 0.25e-3 }
[[sheets]]
grid = { nodes_per_side = 11, side = 0.0075, contact_radius = 0.25e-3 }
centre = [0.375e-3, 0.375e-3, 1e-3]
supports = []
[[projectiles]]
speed = 300.0
[end]
t_end = 30e-6
stop_on_perforation = false
"#;

/// Nodes of the sheet beyond (larger z than) the middle of the patch's
/// cell over them: the sheet's node `(i + 6, j + 6)` lies under the
/// cell whose first corner is the patch's node `(i, j)`.
fn through_the_cells(sim: &maille::simulation::Simulation) -> usize {
    let p = sim.sheet().network().nodes().positions();
    let back = |i: usize, j: usize| p.get(441 + i + 11 * j);
    let mut count = 0;
    for j in 0..10 {
        for i in 0..10 {
            let middle = 0.25 * (back(i, j) + back(i + 1, j) + back(i, j + 1) + back(i + 1, j + 1));
            count += usize::from(p.get((i + 6) + 21 * (j + 6)).z > middle.z);
        }
    }
    count
}

#[test]
fn a_sheet_does_not_pass_through_the_cells_of_a_patch_offset_over_it() {
    let scenario = maille::scenario::parse(OFFSET_PATCH, "offset-patch.toml".as_ref()).unwrap();
    let mut sim = maille::simulation::Simulation::new(&scenario).unwrap();
    let p0 = sim.sheet().momentum() + sim.projectile_momentum();
    let (mut worst_p, mut worst_through) = (0.0f64, 0);
    while sim.outcome().is_none() && sim.sheet().time() < 30e-6 {
        sim.step().unwrap();
        let p = sim.sheet().momentum() + sim.projectile_momentum();
        let support = sim.sheet().totals().support_impulse;
        worst_p = worst_p.max((p - p0 - support).length() / p0.length());
        worst_through = worst_through.max(through_the_cells(&sim));
    }
    assert!(worst_p < 1e-9, "momentum off by {worst_p:e}");
    assert_eq!(
        worst_through, 0,
        "sheet nodes went through the patch's cells"
    );
    let summary = sim.summary();
    let gap = summary.min_gap_m.expect("the sheets came near");
    assert!(gap > -1e-6, "closest gap {gap:e} m");
    assert!(summary.energy_balance_error < 3e-3, "{summary:?}");
    let work = sim.sheet().self_contact_work().unwrap();
    assert!(work.link_pairs_near > 1000, "{work:?}");
}

#[test]
fn at_large_steps_a_node_falling_onto_a_link_s_middle_stays_on_its_side() {
    use maille::integrators::{BackwardEuler, BackwardEulerSettings};
    // Steps of 1 µs, a hundred of the explicit step: the node covers 0.14
    // of the link a step, so only the CCD-filtered line keeps it out.
    let (r, v) = (0.2 * SPACING, 100.0);
    let mut sheet = node_onto_link(0.5, 1.2 * SPACING, v, r);
    let mut be = BackwardEuler::new(BackwardEulerSettings {
        max_step: 1e-6,
        ..Default::default()
    });
    let mut none: [ContactBody; 0] = [];
    let p0 = sheet.momentum();
    let mut lowest = f64::INFINITY;
    let mut done = 0.0;
    while done < 30e-6 {
        done += be.step(&mut sheet, &mut none, 1e-6).unwrap().dt;
        let p = sheet.momentum();
        assert!((p - p0).length() < 1e-12 * p0.length(), "{p:?} {p0:?}");
        lowest = lowest.min(height_over_link(&sheet));
    }
    assert!(
        lowest > 2.0 * r,
        "the node came {lowest:e} m from the link, 2r = {:e}",
        2.0 * r
    );
    // It was caught: the three move on together at about v/3.
    let vel = sheet.network().nodes().velocities();
    for i in 0..3 {
        assert!(
            (vel.get(i).z + v / 3.0).abs() < 0.05 * v,
            "node {i}: {:?}",
            vel.get(i)
        );
    }
}

/// The smallest distance from a node to a link's inner points, over the
/// nodes at least three grid steps from both its ends, on an `n × n`
/// grid (links between grid neighbours), m.
fn closest_node_to_link(sim: &maille::simulation::Simulation, n: usize) -> f64 {
    let net = sim.sheet().network();
    let p = net.nodes().positions();
    let (links, intact) = (net.links().ends(), net.links().intact());
    let far = |a: usize, b: usize| (a % n).abs_diff(b % n) + (a / n).abs_diff(b / n) >= 3;
    let mut closest = f64::INFINITY;
    for (l, &[a, b]) in links.iter().enumerate() {
        let (a, b) = (a as usize, b as usize);
        if !intact[l] {
            continue;
        }
        for c in (0..n * n).filter(|&c| far(c, a) && far(c, b)) {
            let (xa, xb, xc) = (p.get(a), p.get(b), p.get(c));
            let e = xb - xa;
            let t = (xc - xa).dot(e) / e.length_squared();
            if t > 0.0 && t < 1.0 {
                closest = closest.min((xc - xa - t * e).length());
            }
        }
    }
    closest
}

#[test]
fn a_sheet_of_thin_rings_folding_round_a_rod_keeps_its_nodes_off_its_links() {
    use crate::self_contact::{crossed, fold_over_a_rod_at};
    use maille::integrators::{BackwardEulerSettings, IntegratorSettings};
    // Rings of 0.3 mm on 1 mm links (0.3 L): links take part.
    let large = Some(IntegratorSettings::BackwardEuler(BackwardEulerSettings {
        max_step: 20e-6,
        ..BackwardEulerSettings::default()
    }));
    for (name, integrator) in [("explicit", None), ("large steps", large)] {
        let sim = fold_over_a_rod_at(true, integrator, Some(0.3e-3));
        let gap = sim.sheet().min_contact_gap().expect("the halves came near");
        let closest = closest_node_to_link(&sim, 15);
        let work = sim.sheet().self_contact_work().unwrap();
        eprintln!(
            "{name}: {} steps, smallest gap {:.2} µm, closest node to link {:.4} mm, {} crossed, \
             ledger {:.1e}, {work:?}",
            sim.sheet().totals().steps,
            gap * 1e6,
            closest * 1e3,
            crossed(&sim, 15),
            sim.ledger().balance_error()
        );
        assert!(gap >= -1e-6, "{name}: overlapped by {:.3} µm", -gap * 1e6);
        assert_eq!(crossed(&sim, 15), 0, "{name}: the halves crossed");
        assert!(
            closest > 0.6e-3 - 1e-6,
            "{name}: a node {closest:e} m from a link"
        );
        assert!(sim.ledger().balance_error().abs() < 1e-3, "{name}");
    }
}

#[test]
fn a_node_starting_on_a_link_is_refused_naming_the_node_and_the_link() {
    // 0.2 mm over the middle of a 0.73 mm link, rings of 0.2 L (2r = 0.29
    // mm): clear of both ends (0.42 mm away), on the link.
    let mut nodes = Nodes::default();
    nodes.push(DVec3::ZERO, NODE_MASS, 300.0);
    nodes.push(DVec3::new(SPACING, 0.0, 0.0), NODE_MASS, 300.0);
    nodes.push(DVec3::new(0.5 * SPACING, 0.0, 0.2e-3), NODE_MASS, 300.0);
    let mut links = Links::default();
    links.push(0, 1, AREA);
    let network = Network::new(nodes, links)
        .unwrap()
        .with_contact_radius(0.2 * SPACING);
    let e = Sheet::new(network, Material::default(), ModelSwitches::default()).unwrap_err();
    match &e {
        maille::MailleError::InvalidParameter {
            name,
            value,
            allowed,
        } => {
            assert_eq!(name, "sheet.contact_radius");
            assert!(
                value.contains("node 2 starts 0.2000 mm from link 0 (nodes 0 and 1)"),
                "{value}"
            );
            assert!(allowed.contains("every link"), "{allowed}");
        }
        e => panic!("not refused by name: {e}"),
    }
}

#[test]
fn a_link_stretched_past_what_the_broad_phase_covers_still_catches_a_node() {
    // A soft link (1 kPa, no rupture) whose ends fly apart at 190 m/s
    // each: it is 4 L long when the node falling onto its middle arrives,
    // 2 L from either end — beyond the pairs a grid covering links of 1.5 L
    // lists. The grid is built again once the link passes 0.87 of that.
    let (r, v) = (0.2 * SPACING, 100.0);
    let mut nodes = Nodes::default();
    nodes.push(DVec3::ZERO, NODE_MASS, 300.0);
    nodes.push(DVec3::new(SPACING, 0.0, 0.0), NODE_MASS, 300.0);
    nodes.push(
        DVec3::new(0.5 * SPACING, 0.0, 1.2 * SPACING),
        NODE_MASS,
        300.0,
    );
    nodes.velocities_mut().set(0, DVec3::new(-190.0, 0.0, 0.0));
    nodes.velocities_mut().set(1, DVec3::new(190.0, 0.0, 0.0));
    nodes.velocities_mut().set(2, DVec3::new(0.0, 0.0, -v));
    let mut links = Links::default();
    links.push(0, 1, AREA);
    let material = Material {
        youngs_modulus: 1e3,
        ..Material::default()
    };
    let switches = ModelSwitches {
        rupture: false,
        ..ModelSwitches::default()
    };
    let mut sheet = Sheet::new(Network::new(nodes, links).unwrap(), material, switches)
        .unwrap()
        .with_contact_radius(r)
        .unwrap();
    let mut none: [ContactBody; 0] = [];
    let mut lowest = f64::INFINITY;
    for _ in 0..1000 {
        CentralDifference::default()
            .step(&mut sheet, &mut none, 1e-8)
            .unwrap();
        lowest = lowest.min(height_over_link(&sheet));
    }
    let n = sheet.network().nodes();
    let length = (n.position(1) - n.position(0)).length();
    assert!(
        length > 4.0 * SPACING,
        "the link is {:.2} L long",
        length / SPACING
    );
    assert!(
        lowest > 2.0 * r * (1.0 - 1e-9),
        "the node came {lowest:e} m from the link"
    );
    let work = sheet.self_contact_work().unwrap();
    assert!(work.link_pairs_near > 0, "{work:?}");
}
