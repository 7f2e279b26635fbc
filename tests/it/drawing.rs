//! What a renderer draws of a sheet: the surface has a square grid's
//! `(n − 1)²` cells wound one way, loses exactly the cells of ruptured
//! links, and its vertices, normals, debug lines and colours are the
//! sheet's own.

use maille::network::SquareGrid;
use maille::scenario::{Scenario, SupportCase};
use maille::sheet::SheetSurface;
use maille::simulation::Simulation;
use std::collections::HashSet;

#[test]
fn the_surface_loses_exactly_the_cells_of_ruptured_links() {
    let n = 21;
    let mut s = Scenario::paper(SupportCase::Edges, 600.0);
    s.sheet = SquareGrid::paper().nodes_per_side(n);
    s.end.stop_on_perforation = false;
    let mut sim = Simulation::new(&s).unwrap();
    let surface = SheetSurface::new(sim.sheet());
    assert_eq!(surface.cells().len(), (n - 1) * (n - 1));
    let (mut triangles, mut normals) = (Vec::new(), Vec::new());
    surface.triangles_into(sim.sheet(), &mut triangles);
    assert_eq!(triangles.len(), 2 * (n - 1) * (n - 1));
    surface.normals_into(sim.sheet(), &mut normals);
    assert!(
        normals.iter().all(|v| *v == [0.0, 0.0, 1.0]),
        "a flat grid's normals are +z"
    );
    while sim.sheet().ruptures().len() < 10 {
        sim.step().unwrap();
    }
    // The cells the grid's indexing says a broken link borders, from the
    // broken links' ends: link (i, j)–(i+1, j) borders cells (i, j−1) and
    // (i, j); (i, j)–(i, j+1) borders (i−1, j) and (i, j).
    let links = sim.sheet().network().links();
    let mut lost = HashSet::new();
    for (&[a, b], _) in links
        .ends()
        .iter()
        .zip(links.intact())
        .filter(|(_, ok)| !**ok)
    {
        let (a, b) = (a.min(b) as usize, a.max(b) as usize);
        let (i, j) = (a % n, a / n);
        let cells: [(isize, isize); 2] = if b == a + 1 {
            [(i as isize, j as isize - 1), (i as isize, j as isize)]
        } else {
            assert_eq!(b, a + n);
            [(i as isize - 1, j as isize), (i as isize, j as isize)]
        };
        for (ci, cj) in cells {
            if (0..n as isize - 1).contains(&ci) && (0..n as isize - 1).contains(&cj) {
                lost.insert((ci as usize, cj as usize));
            }
        }
    }
    assert!(!lost.is_empty());
    surface.triangles_into(sim.sheet(), &mut triangles);
    assert_eq!(triangles.len(), 2 * ((n - 1) * (n - 1) - lost.len()));
    let drawn: HashSet<(usize, usize)> = triangles
        .iter()
        .map(|t| {
            let low = *t.iter().min().unwrap() as usize;
            (low % n, low / n)
        })
        .collect();
    assert!(lost.iter().all(|c| !drawn.contains(c)), "a lost cell drawn");
    // The vertices are the nodes; the debug lines are the intact links.
    let mut vertices = Vec::new();
    sim.sheet().positions_into(&mut vertices);
    let p = sim.sheet().network().nodes().positions();
    assert!(
        (0..p.len()).all(|i| vertices[i] == p.get(i).as_vec3().to_array()),
        "vertices are the nodes' positions"
    );
    assert_eq!(
        sim.sheet().intact_lines().count(),
        links.len() - links.broken_count()
    );
    // The struck nodes bend the normals off +z, all still unit or zero.
    surface.normals_into(sim.sheet(), &mut normals);
    assert!(normals.iter().any(|v| v[2] < 0.99));
    assert!(normals.iter().all(|v| {
        let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        (l - 1.0).abs() < 1e-5 || l == 0.0
    }));
    let mut strains = Vec::new();
    sim.sheet().node_plastic_strains_into(&mut strains);
    let hottest = strains.iter().copied().fold(0.0, f64::max);
    assert_eq!(
        hottest,
        links.plastic_strains().iter().copied().fold(0.0, f64::max)
    );
}
