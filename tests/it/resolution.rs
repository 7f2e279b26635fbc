//! Resolution-consistent sheets: with the material's density, a grid's
//! node mass follows its spacing, so sheets of any resolution are the same
//! physical sheet (mass, membrane stiffness), and the paper's grid gets the
//! paper's node mass.

use crate::common::{AREA, NODE_MASS, rel};
use maille::network::SquareGrid;

/// The paper's 105² grid from aluminium's density: node mass `ρ·t·(side/n)²`
/// = 7.0727e-7 kg, the paper's 7.0748e-7 to 0.03 %, and its link area `t·h`.
#[test]
fn the_paper_s_grid_from_density_has_the_paper_s_node_mass() {
    let grid = SquareGrid::paper_at(105);
    assert!(
        rel(grid.mass_per_node(), NODE_MASS) < 5e-4,
        "{}",
        grid.mass_per_node()
    );
    assert!(rel(grid.area(), AREA) < 1e-12);
    let network = grid.build().unwrap();
    assert_eq!(network.nodes().masses()[0], grid.mass_per_node());
}

/// At 21², 41², 105² and 209² the sheet has the same total mass (ρ·t·side²,
/// to roundoff) and the same membrane stiffness per width `𝔼·A0/h = 𝔼·t`;
/// with an explicit `node_mass` (the old rule) a 41² sheet is 6.6× lighter.
#[test]
fn every_resolution_is_the_same_sheet() {
    let expected = 2700.0 * 0.5e-3 * 0.076 * 0.076;
    for n in [21, 41, 105, 209] {
        let grid = SquareGrid::paper_at(n);
        let network = grid.build().unwrap();
        let total = network.total_mass();
        assert!(rel(total, expected) < 1e-12, "{n}²: {total} kg");
        assert!(rel(grid.area() / grid.spacing(), 0.5e-3) < 1e-12, "{n}²");
    }
    let old = SquareGrid::paper().nodes_per_side(41).build().unwrap();
    assert!(rel(expected / old.total_mass(), 6.56) < 1e-2);
}

/// `sheet.density` in a scenario file gives the same sheet, and a bad one
/// is refused naming it.
#[test]
fn density_from_a_scenario_file() {
    let text = "[sheet]\nnodes_per_side = 41\ndensity = 2700.0\n";
    let scenario = maille::scenario::parse(text, std::path::Path::new("d.toml")).unwrap();
    assert_eq!(
        scenario.sheet.mass_per_node(),
        SquareGrid::paper_at(41).mass_per_node()
    );
    let bad = maille::scenario::parse("[sheet]\ndensity = -1.0\n", std::path::Path::new("d.toml"))
        .and_then(|s| s.validate().map(|_| s))
        .unwrap_err()
        .to_string();
    assert!(bad.contains("density"), "{bad}");
}
