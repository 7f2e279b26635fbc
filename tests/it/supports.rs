//! Supports are node selections: the corner selection is exactly the nodes
//! within the radius, the edge selection exactly the boundary, and fixed
//! nodes never move.

use maille::glam::DVec3;
use maille::network::{Links, Network, NodeSelection, Nodes, SquareGrid};
use maille::scenario::{Scenario, SupportCase};
use maille::simulation::Simulation;

#[test]
fn corner_selection_is_the_lattice_points_within_the_radius() {
    let grid = SquareGrid::paper();
    let network = grid.build().unwrap();
    let h = grid.spacing();
    let n = grid.nodes_per_side;
    for radius in [2.7e-3, 1.0e-3, 5.0e-3] {
        let selection = NodeSelection::corners(&network, radius).unwrap();
        // Count by integer offsets from each corner, independently.
        let mut expected = Vec::new();
        for j in 0..n {
            for i in 0..n {
                let di = i.min(n - 1 - i) as f64;
                let dj = j.min(n - 1 - j) as f64;
                if (di * h).powi(2) + (dj * h).powi(2) <= radius * radius {
                    expected.push((i + n * j) as u32);
                }
            }
        }
        assert_eq!(selection.indices(), &expected[..], "radius {radius}");
    }
    // The paper's 2.7 mm: 15 nodes at each corner.
    assert_eq!(NodeSelection::corners(&network, 2.7e-3).unwrap().len(), 60);
}

#[test]
fn corner_radius_that_selects_nothing_is_an_error() {
    // A diamond: no node near the corners of its bounding square.
    let mut nodes = Nodes::default();
    for p in [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)] {
        nodes.push(DVec3::new(p.0, p.1, 0.0), 1.0, 300.0);
    }
    let mut links = Links::default();
    for i in 0..4 {
        links.push(i, (i + 1) % 4, 1e-6);
    }
    let network = Network::new(nodes, links).unwrap();
    let err = NodeSelection::corners(&network, 0.5)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("corners") && err.contains("picks no node"),
        "{err}"
    );
    assert_eq!(NodeSelection::corners(&network, 1.0).unwrap().len(), 4);
}

#[test]
fn edge_selection_is_the_boundary() {
    let network = SquareGrid::paper().build().unwrap();
    let edges = NodeSelection::edges(&network).unwrap();
    assert_eq!(edges.len(), 4 * 104);
    let n = 105;
    for &k in edges.indices() {
        let (i, j) = (k as usize % n, k as usize / n);
        assert!(i == 0 || j == 0 || i == n - 1 || j == n - 1);
    }
}

#[test]
fn fixed_nodes_never_move() {
    for case in [SupportCase::Edges, SupportCase::Corners] {
        let mut scenario = Scenario::paper(case, 600.0);
        scenario.sheet.nodes_per_side = 41;
        scenario.end.t_end = 20e-6;
        let mut sim = Simulation::new(&scenario).unwrap();
        while sim.outcome().is_none() {
            sim.step().unwrap();
        }
        let nodes = sim.sheet().network().nodes();
        let fixed = sim.supports().unwrap();
        for &i in fixed.indices() {
            let i = i as usize;
            assert!(nodes.fixed()[i]);
            assert_eq!(nodes.position(i), nodes.reference_positions()[i]);
        }
        // ... while the sheet itself did move.
        let centre = (41 * 41) / 2;
        assert!(nodes.position(centre).z > 1e-3);
    }
}
