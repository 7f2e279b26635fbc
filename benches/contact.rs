//! Contact cost: nanoseconds per node per substep of the projection, for a
//! body of each shape pressed into the centre of the 105 × 105 paper sheet
//! and for the same body 1 m away, with and without the AABB filter
//! ([`Sheet::project_nodes`]: the box test of every node and the projection
//! of those inside).
//!
//! `cargo bench --bench contact` — medians of repeated batches, one thread.

use maille::contact::{BodyShape, ContactBody, ContactParameters};
use maille::coupling::rapier::ParryShape;
use maille::glam::{DMat3, DQuat, DVec3};
use maille::material::{Material, ModelSwitches};
use maille::network::SquareGrid;
use maille::rapier::prelude::{Pose, SharedShape, TriMeshFlags, Vector};
use maille::sheet::Sheet;
use std::hint::black_box;
use std::sync::Arc;
use std::time::Instant;

const BATCH: usize = 200;
const REPEATS: usize = 15;

fn shapes() -> Vec<(&'static str, SharedShape)> {
    // 500 points on a sphere of radius 3.35 mm (golden spiral)
    let sphere: Vec<Vector> = (0..500)
        .map(|k| {
            let a = k as f64 * 2.399963;
            let z = 1.0 - 2.0 * (k as f64 + 0.5) / 500.0;
            let r = (1.0 - z * z).sqrt();
            3.35e-3 * Vector::new(r * a.cos(), r * a.sin(), z)
        })
        .collect();
    let hull = SharedShape::convex_hull(&sphere).expect("a hull of points on a sphere");
    let (vertices, triangles) = hull
        .as_convex_polyhedron()
        .expect("a convex polyhedron")
        .to_trimesh();
    let mesh = SharedShape::trimesh_with_flags(vertices, triangles.clone(), TriMeshFlags::ORIENTED)
        .expect("a closed mesh");
    let hull_name: &'static str =
        Box::leak(format!("convex polyhedron ({} vertices)", sphere.len()).into_boxed_str());
    let mesh_name: &'static str =
        Box::leak(format!("triangle mesh ({} triangles)", triangles.len()).into_boxed_str());
    vec![
        ("ball", SharedShape::ball(3.35e-3)),
        ("cuboid", SharedShape::cuboid(3e-3, 3e-3, 3e-3)),
        ("capsule", SharedShape::capsule_x(2e-3, 2e-3)),
        ("cylinder", SharedShape::cylinder(3e-3, 3e-3)),
        ("cone", SharedShape::cone(3e-3, 3e-3)),
        (hull_name, hull),
        (mesh_name, mesh),
        (
            "compound (ball + cuboid)",
            SharedShape::compound(vec![
                (
                    Pose::from_translation(Vector::new(-2e-3, 0.0, 0.0)),
                    SharedShape::ball(2e-3),
                ),
                (
                    Pose::from_translation(Vector::new(2e-3, 0.0, 0.0)),
                    SharedShape::cuboid(2e-3, 2e-3, 2e-3),
                ),
            ]),
        ),
    ]
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// ns per node per substep of the projection against `shape` placed at `at`.
fn time(shape: &SharedShape, at: DVec3, filter: bool) -> (f64, u32) {
    let network = SquareGrid::paper().build().unwrap();
    let n = network.nodes().len();
    let params = ContactParameters {
        aabb_filter: filter,
        ..ContactParameters::default()
    };
    let mut sheet = Sheet::new(network, Material::aluminium(), ModelSwitches::default())
        .unwrap()
        .with_contact_parameters(params);
    let mut body = ContactBody::new(
        Arc::new(ParryShape(shape.clone())),
        at,
        0.01,
        DMat3::from_diagonal(DVec3::splat(1e5)),
    )
    .with_linvel(DVec3::new(0.0, 0.0, 100.0));
    body.shapes = vec![BodyShape {
        shape: body.shapes[0].shape.clone(),
        rotation: DQuat::from_rotation_y(0.3),
        translation: DVec3::ZERO,
    }];
    let dt = 5e-8;
    let mut samples = Vec::new();
    let mut touched = 0;
    for _ in 0..REPEATS {
        let start = Instant::now();
        for _ in 0..BATCH {
            let mut bodies = [body.clone()];
            let report = sheet.project_nodes(&mut bodies, dt);
            touched = report.nodes_in_contact;
            // Nodes at rest again, so that every substep meets the same
            // penetration.
            sheet
                .network_mut()
                .nodes_mut()
                .velocities_mut()
                .fill(DVec3::ZERO);
            black_box(&bodies);
        }
        samples.push(start.elapsed().as_secs_f64() / (BATCH * n) as f64 * 1e9);
    }
    (median(samples), touched)
}

fn main() {
    println!(
        "projection contact on the 105 × 105 paper sheet (11 025 nodes), one body, one thread"
    );
    println!("ns per node per substep, medians of {REPEATS} batches of {BATCH} substeps\n");
    println!(
        "{:<32} {:>9} {:>12} {:>12} {:>12} {:>12}",
        "shape", "in contact", "contact", "contact", "1 m away", "1 m away"
    );
    println!(
        "{:<32} {:>9} {:>12} {:>12} {:>12} {:>12}",
        "", "nodes", "AABB filter", "no filter", "AABB filter", "no filter"
    );
    for (name, shape) in shapes() {
        // Centre at the sheet's plane: the body cuts through it.
        let (filtered, touched) = time(&shape, DVec3::new(1e-4, 2e-4, 0.0), true);
        let (unfiltered, _) = time(&shape, DVec3::new(1e-4, 2e-4, 0.0), false);
        let (far, _) = time(&shape, DVec3::new(0.0, 0.0, -1.0), true);
        let (far_unfiltered, _) = time(&shape, DVec3::new(0.0, 0.0, -1.0), false);
        println!(
            "{name:<32} {touched:>9} {filtered:>12.2} {unfiltered:>12.2} {far:>12.2} {far_unfiltered:>12.2}"
        );
    }
}
