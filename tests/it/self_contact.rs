//! Contact between a sheet's own nodes: the layers of layered armour and
//! the halves of a folding sheet stay twice the contact radius apart, with
//! momentum kept and the ledger closed; where no two parts come near, the
//! stage changes no bit; bad radii and overlapping layers are refused by
//! name.

use maille::MailleError;
use maille::glam::DVec3;
use maille::integrators::{BackwardEulerSettings, IntegratorSettings};
use maille::material::{Material, ModelSwitches};
use maille::network::SquareGrid;
use maille::scenario::{EndConditions, ProjectileShape, Scenario, SupportCase};
use maille::sheet::Sheet;
use maille::simulation::Simulation;

/// The paper's fixed-edge case on two 41² layers `spacing` apart (m),
/// contact radius 0.9 mm (links 1.9 mm), struck at `speed` for 40 µs.
fn two_layers(speed: f64, spacing: f64, self_contact: bool) -> Scenario {
    let mut s = Scenario::paper(SupportCase::Edges, speed);
    s.sheet.nodes_per_side = 41;
    s.sheet.layers = 2;
    s.sheet.layer_spacing = spacing;
    s.sheet.contact_radius = Some(0.9e-3);
    s.switches.self_contact = self_contact;
    s.end.t_end = 40e-6;
    s.end.stop_on_perforation = false;
    s
}

/// Nodes of the first layer that are on the far side (larger z) of the
/// second layer's node at the same grid place.
fn passed_through(sim: &Simulation, per_layer: usize) -> usize {
    let p = sim.sheet().network().nodes().positions();
    (0..per_layer)
        .filter(|&k| p.get(k).z > p.get(k + per_layer).z)
        .count()
}

#[test]
fn two_stacked_sheets_struck_at_300_m_s_stay_apart_and_keep_momentum() {
    let per_layer = 41 * 41;
    let mut sim = Simulation::new(&two_layers(300.0, 2e-3, true)).unwrap();
    let p0 = sim.sheet().momentum() + sim.projectile_momentum();
    let (mut worst_p, mut worst_ledger, mut worst_passed) = (0.0f64, 0.0f64, 0);
    while sim.outcome().is_none() && sim.sheet().time() < 40e-6 {
        sim.step().unwrap();
        let support = sim.sheet().totals().support_impulse;
        let p = sim.sheet().momentum() + sim.projectile_momentum();
        worst_p = worst_p.max((p - p0 - support).length() / p0.length());
        worst_ledger = worst_ledger.max(sim.ledger().balance_error().abs());
        worst_passed = worst_passed.max(passed_through(&sim, per_layer));
    }
    assert!(worst_p < 1e-9, "momentum off by {worst_p:e}");
    assert!(worst_ledger < 1e-3, "ledger off by {worst_ledger:e}");
    assert_eq!(
        worst_passed, 0,
        "nodes of the first layer went through the second"
    );
    let gap = sim.sheet().min_contact_gap().expect("the layers came near");
    assert!(
        gap >= -1e-6,
        "the layers overlapped by {:.3} µm",
        -gap * 1e6
    );
    // They did touch: the projectile pressed the first onto the second.
    assert!(
        gap < 1e-6,
        "the layers never touched (closest gap {gap:e} m)"
    );
    // The contact took energy: its column holds more than without it.
    let with = sim.ledger().contact_dissipation;

    // Without self contact the same impact sends the first layer through.
    let mut off = Simulation::new(&two_layers(300.0, 2e-3, false)).unwrap();
    let mut passed = 0;
    while off.outcome().is_none() && off.sheet().time() < 40e-6 {
        off.step().unwrap();
        passed = passed.max(passed_through(&off, per_layer));
    }
    assert!(
        passed > 10,
        "only {passed} nodes passed through without self contact"
    );
    assert!(
        with > off.ledger().contact_dissipation,
        "self contact dissipated nothing: {with:e} J against {:e} J",
        off.ledger().contact_dissipation
    );
}

/// The drift test is made by each thread over its strip of nodes in the
/// kick–drift, and its flags gathered: two layers struck at 600 m/s on one
/// and on two threads give the same nodes hashed again and the same
/// positions to the bit, with the layers pressed together.
#[test]
fn two_layers_on_two_threads_are_the_same_bits_as_on_one() {
    let run = |threads: usize| {
        // (a radius whose `2.5r` is less than the spacing: the layers are
        // held apart by heights until the bulge, then hashed again)
        let mut s = two_layers(600.0, 2e-3, true);
        s.sheet.contact_radius = Some(0.6e-3);
        s.end.t_end = 30e-6;
        s.threads = threads;
        let mut sim = Simulation::new(&s).unwrap();
        while sim.outcome().is_none() && sim.sheet().time() < 30e-6 {
            sim.step().unwrap();
        }
        sim
    };
    let (one, two) = (run(1), run(2));
    assert!(
        two.sheet().threads() > 1 || maille::machine::cores() < 2,
        "the second run has one thread"
    );
    let (w1, w2) = (
        one.sheet().self_contact_work().unwrap(),
        two.sheet().self_contact_work().unwrap(),
    );
    assert!(w1.rehashed > 100, "only {} nodes hashed again", w1.rehashed);
    assert!(w1.pairs_near > 0, "the layers never came near");
    assert_eq!(w1, w2, "the broad and narrow phases' work differ");
    assert!(
        crate::common::position_bits(one.sheet()) == crate::common::position_bits(two.sheet()),
        "the positions differ between one and two threads"
    );
}

/// A free 15² sheet (1 mm links, contact radius 0.5 mm) met by a heavy thin
/// rod (radius 0.3 mm, along y) at 30 m/s: its halves wrap round the rod
/// and meet behind it.
fn fold_over_a_rod(self_contact: bool) -> Simulation {
    fold_over_a_rod_with(self_contact, None)
}

/// The same, with the integrator `integrator` (default: explicit).
fn fold_over_a_rod_with(self_contact: bool, integrator: Option<IntegratorSettings>) -> Simulation {
    fold_over_a_rod_at(self_contact, integrator, None)
}

/// The same, at contact radius `radius` (m; default: half a link).
pub(crate) fn fold_over_a_rod_at(
    self_contact: bool,
    integrator: Option<IntegratorSettings>,
    radius: Option<f64>,
) -> Simulation {
    let mut s = Scenario::paper(SupportCase::Edges, 30.0);
    s.name = "fold".into();
    s.sheet = SquareGrid {
        side: 0.014,
        contact_radius: radius,
        ..SquareGrid::paper().nodes_per_side(15)
    };
    s.supports.clear();
    s.switches.self_contact = self_contact;
    let rod = &mut s.projectiles[0];
    rod.shape = ProjectileShape::Capsule {
        radius: 0.3e-3,
        half_length: 10e-3,
    };
    rod.mass = 1.0;
    rod.orientation = DVec3::new(std::f64::consts::FRAC_PI_2, 0.0, 0.0);
    if let Some(integrator) = integrator {
        s.integrator = integrator;
        s.record_interval = 20e-6;
    }
    s.end = EndConditions {
        t_end: 0.5e-3,
        stop_on_perforation: false,
        stop_on_rebound: false,
        ..EndConditions::default()
    };
    let mut sim = Simulation::new(&s).unwrap();
    while sim.outcome().is_none() && sim.sheet().time() < s.end.t_end {
        sim.step().unwrap();
    }
    sim
}

/// Nodes of the sheet's `x < 0` half on the far side (larger x) of their
/// mirror image in the other half: the halves crossed behind the rod.
pub(crate) fn crossed(sim: &Simulation, n: usize) -> usize {
    let p = sim.sheet().network().nodes().positions();
    (0..n)
        .flat_map(|j| (0..n / 2).map(move |i| (i + n * j, n - 1 - i + n * j)))
        .filter(|&(a, b)| p.get(a).x > p.get(b).x)
        .count()
}

/// The smallest distance between two nodes at least three grid steps
/// apart, m.
fn closest_far_pair(sim: &Simulation, n: usize) -> f64 {
    let p = sim.sheet().network().nodes().positions();
    let mut closest = f64::INFINITY;
    for a in 0..n * n {
        for b in a + 1..n * n {
            let (ia, ja, ib, jb) = (a % n, a / n, b % n, b / n);
            if ia.abs_diff(ib) + ja.abs_diff(jb) >= 3 {
                closest = closest.min((p.get(a) - p.get(b)).length());
            }
        }
    }
    closest
}

#[test]
fn a_sheet_folding_round_a_thin_rod_does_not_pass_through_itself() {
    let on = fold_over_a_rod(true);
    let gap = on.sheet().min_contact_gap().expect("the halves came near");
    assert!(
        gap >= -1e-6,
        "the sheet overlapped itself by {:.3} µm",
        -gap * 1e6
    );
    assert!(gap < 1e-6, "the halves never met (closest gap {gap:e} m)");
    assert!(
        closest_far_pair(&on, 15) > 1e-3 - 1e-6,
        "two far nodes closer than 2r"
    );
    assert!(on.ledger().balance_error().abs() < 1e-3);
    // Without it, the halves cross.
    let off = fold_over_a_rod(false);
    let closest = closest_far_pair(&off, 15);
    assert!(
        closest < 0.5e-3,
        "without self contact the halves stayed {closest:e} m apart"
    );
}

/// The fold at large steps (20 µs, 400 explicit steps each: the rod moves
/// 0.6 mm a step, more than a contact radius): the pair barrier and its
/// CCD-filtered line search keep the halves apart; without them the halves
/// cross.
#[test]
fn a_sheet_folding_round_a_thin_rod_at_large_steps_does_not_pass_through_itself() {
    let large = || {
        Some(IntegratorSettings::BackwardEuler(BackwardEulerSettings {
            max_step: 20e-6,
            ..BackwardEulerSettings::default()
        }))
    };
    let on = fold_over_a_rod_with(true, large());
    let gap = on.sheet().min_contact_gap().expect("the halves came near");
    assert!(
        gap >= -1e-6,
        "the sheet overlapped itself by {:.3} µm",
        -gap * 1e6
    );
    eprintln!(
        "large steps, self contact on: {} steps, smallest gap {:.2} µm, closest far pair {:.4} mm, \
         {} crossed, ledger {:.1e}",
        on.sheet().totals().steps,
        gap * 1e6,
        closest_far_pair(&on, 15) * 1e3,
        crossed(&on, 15),
        on.ledger().balance_error()
    );
    // (d̂ = 1e-3 of the sheet's diagonal: 20 µm)
    assert!(gap < 20e-6, "the halves never met (closest gap {gap:e} m)");
    assert_eq!(crossed(&on, 15), 0, "the halves crossed");
    let closest = closest_far_pair(&on, 15);
    assert!(
        closest > 1e-3 - 1e-6,
        "two far nodes {closest:e} m apart, closer than 2r"
    );
    assert!(
        on.ledger().balance_error().abs() < 1e-3,
        "ledger {:e}",
        on.ledger().balance_error()
    );
    // Without it, every mirrored pair crosses behind the rod (105 of 105).
    let off = fold_over_a_rod_with(false, large());
    let crossed_off = crossed(&off, 15);
    eprintln!("off: {crossed_off} of 105 mirrored pairs crossed");
    assert!(
        crossed_off > 50,
        "only {crossed_off} crossed without self contact"
    );
}

#[test]
fn where_no_two_parts_come_near_self_contact_changes_no_bit() {
    let run = |self_contact: bool| {
        let mut s = Scenario::paper(SupportCase::Edges, 150.0);
        s.sheet.nodes_per_side = 21;
        s.switches.self_contact = self_contact;
        s.end.t_end = 15e-6;
        let mut sim = Simulation::new(&s).unwrap();
        while sim.outcome().is_none() && sim.sheet().time() < 15e-6 {
            sim.step().unwrap();
        }
        let nodes = sim.sheet().network().nodes();
        let state: Vec<u64> = nodes
            .positions()
            .iter()
            .chain(nodes.velocities().iter())
            .flat_map(|v| v.to_array().map(f64::to_bits))
            .collect();
        (
            state,
            sim.sheet().min_contact_gap(),
            sim.sheet().totals().steps,
        )
    };
    let (on, gap, steps) = run(true);
    let (off, none, _) = run(false);
    assert!(steps > 50);
    assert_eq!(none, None);
    // No pair was ever listed, or none came within 2r.
    assert!(gap.is_none_or(|g| g > 0.0), "a pair touched: {gap:?}");
    assert!(on == off, "self contact changed bits where nothing touched");
}

fn refused(e: MailleError, name: &str, says: &str) {
    match &e {
        MailleError::InvalidParameter {
            name: n, allowed, ..
        } => {
            assert_eq!(n, name);
            assert!(allowed.contains(says), "{allowed}");
        }
        e => panic!("{name}: not refused by name: {e}"),
    }
}

#[test]
fn bad_radii_and_overlapping_layers_are_refused_by_name() {
    let grid = SquareGrid::paper().nodes_per_side(11);
    let h = grid.spacing();
    for r in [-1e-3, 0.0, f64::NAN, f64::INFINITY, 1.5 * h] {
        let e = SquareGrid {
            contact_radius: Some(r),
            ..grid.clone()
        }
        .build()
        .unwrap_err();
        refused(e, "contact_radius", "at most the link spacing");
        let sheet = Sheet::new(
            grid.build().unwrap(),
            Material::aluminium(),
            ModelSwitches::default(),
        )
        .unwrap();
        refused(
            sheet.with_contact_radius(r).unwrap_err(),
            "sheet.contact_radius",
            "at most the shortest link",
        );
    }
    // Layers closer than twice the radius (h by default).
    let e = SquareGrid {
        layers: 2,
        layer_spacing: 0.5 * h,
        ..grid.clone()
    }
    .build()
    .unwrap_err();
    refused(e, "layer_spacing", "may not start overlapping");
    for layers in [0, 17] {
        let e = SquareGrid {
            layers,
            ..grid.clone()
        }
        .build()
        .unwrap_err();
        refused(e, "layers", "from 1 to 16");
    }
    // Two sheets given as one network, overlapping at the start: both
    // nodes named.
    let mut close = SquareGrid {
        layers: 2,
        layer_spacing: 1.2 * h,
        ..grid.clone()
    }
    .build()
    .unwrap();
    close.nodes_mut().positions_mut().components_mut()[2][121 + 60] -= 0.5 * h;
    let e = Sheet::new(close, Material::aluminium(), ModelSwitches::default()).unwrap_err();
    match &e {
        MailleError::InvalidParameter { name, value, .. } => {
            assert_eq!(name, "sheet.contact_radius");
            assert!(value.contains("nodes 60 and 181"), "{value}");
        }
        e => panic!("overlap not refused by name: {e}"),
    }
}

#[test]
fn a_scenario_names_the_layer_key_it_refuses() {
    // In a file the grid's keys are under `sheet.`: a 41² sheet's links are
    // 1.9 mm, too long for layers 1 mm apart.
    let mut s = Scenario::paper(SupportCase::Edges, 600.0);
    s.sheet.nodes_per_side = 41;
    s.sheet.layers = 2;
    let e = Simulation::new(&s).err().expect("refused");
    let text = e.to_string();
    assert!(text.contains("`sheet.layer_spacing`"), "{text}");
    assert!(!text.contains("sheet.sheet"), "{text}");
}

/// Two sheets of a scenario file (`[[sheets]]`): a 21² sheet (0.75 mm
/// links) on its edges and a free 11² patch of the same links 1 mm behind
/// it, struck at 300 m/s for 40 µs.
const TWO_SHEETS: &str = r#"
name = "two-sheets"
[[sheets]]
grid = { nodes_per_side = 21, side = 0.015 }
[[sheets]]
grid = { nodes_per_side = 11, side = 0.0075 }
centre = [0.0, 0.0, 1e-3]
supports = []
[[projectiles]]
speed = 300.0
[end]
t_end = 40e-6
stop_on_perforation = false
"#;

/// Nodes of the front sheet on the far side (larger z) of the back
/// patch's node at the same place (the patch's node `(i, j)` is the
/// sheet's `(i + 5, j + 5)`).
fn through_the_patch(sim: &Simulation) -> usize {
    let p = sim.sheet().network().nodes().positions();
    let mut count = 0;
    for j in 0..11 {
        for i in 0..11 {
            let front = p.get((i + 5) + 21 * (j + 5));
            let back = p.get(441 + i + 11 * j);
            count += usize::from(front.z > back.z);
        }
    }
    count
}

#[test]
fn the_sheets_of_a_file_are_posed_supported_and_kept_apart() {
    let scenario = maille::scenario::parse(TWO_SHEETS, "two-sheets.toml".as_ref()).unwrap();
    let mut sim = Simulation::new(&scenario).unwrap();
    let nodes = sim.sheet().network().nodes();
    assert_eq!(nodes.len(), 441 + 121);
    // The patch's centre sits 1 mm behind the sheet's; the sheet is on its
    // edges, the patch free.
    assert!((nodes.position(441 + 60) - DVec3::new(0.0, 0.0, 1e-3)).length() < 1e-12);
    assert!(nodes.position(220).length() < 1e-12);
    let fixed = nodes.fixed();
    assert_eq!(fixed[..441].iter().filter(|f| **f).count(), 80);
    assert_eq!(fixed[441..].iter().filter(|f| **f).count(), 0);
    let p0 = sim.sheet().momentum() + sim.projectile_momentum();
    let (mut worst_p, mut worst_through) = (0.0f64, 0);
    while sim.outcome().is_none() && sim.sheet().time() < 40e-6 {
        sim.step().unwrap();
        let p = sim.sheet().momentum() + sim.projectile_momentum();
        let support = sim.sheet().totals().support_impulse;
        worst_p = worst_p.max((p - p0 - support).length() / p0.length());
        worst_through = worst_through.max(through_the_patch(&sim));
    }
    assert!(worst_p < 1e-9, "momentum off by {worst_p:e}");
    assert_eq!(worst_through, 0, "front nodes went through the patch");
    let summary = sim.summary();
    let gap = summary.min_gap_m.expect("the sheets came near");
    assert!((-1e-6..1e-6).contains(&gap), "closest gap {gap:e} m");
    // (the 21² sheet alone, the same impact: 1.5e-3)
    assert!(summary.energy_balance_error < 3e-3, "{summary:?}");
    // One entry a sheet, which add up to the whole.
    let parts = &summary.sheets;
    assert_eq!(parts.len(), 2);
    assert_eq!((parts[0].nodes, parts[1].nodes), (441, 121));
    assert_eq!(parts[0].links + parts[1].links, summary.links);
    assert_eq!(
        parts[0].broken_links + parts[1].broken_links,
        summary.broken_links
    );
    assert!(parts[0].max_temperature_k > 300.0, "{parts:?}");
    assert!(parts[0].max_temperature_k <= summary.max_temperature_k);
    let hottest = parts
        .iter()
        .map(|p| p.max_temperature_k)
        .fold(0.0, f64::max);
    assert_eq!(hottest, summary.max_temperature_k);
    // The sphere tears the front sheet: its first rupture is the run's.
    assert!(summary.broken_links > 0, "{summary:?}");
    let first = parts.iter().filter_map(|p| p.first_rupture_time_s);
    assert_eq!(
        first.fold(f64::INFINITY, f64::min),
        summary.first_rupture_time_s.unwrap()
    );
    // The history has each sheet's row at each row's time; its last rows
    // are the summary's.
    let history = sim.history();
    assert_eq!(history.sheets.len(), 2 * history.rows.len());
    for (row, pair) in history.rows.iter().zip(history.sheets.chunks(2)) {
        assert_eq!((pair[0].time, pair[1].time), (row.time, row.time));
        assert_eq!((pair[0].sheet, pair[1].sheet), (0, 1));
        assert_eq!(
            pair[0].broken_links + pair[1].broken_links,
            row.broken_links
        );
    }
    let last = &history.sheets[history.sheets.len() - 2..];
    assert_eq!(last[1].broken_links, parts[1].broken_links);
    assert!(last[0].max_temperature <= parts[0].max_temperature_k);
    // Written and read back, the file is the same scenario.
    let text = maille::scenario::to_toml(&scenario);
    let again = maille::scenario::parse(&text, "again.toml".as_ref()).unwrap();
    assert_eq!(again, scenario);
}

#[test]
fn bad_sheets_are_refused_by_name() {
    let refused = |text: &str| {
        let e = match maille::scenario::parse(text, "bad.toml".as_ref()) {
            Err(e) => e,
            Ok(s) => Simulation::new(&s).err().expect("refused"),
        };
        e.to_string()
    };
    let sheets = "[[sheets]]\ngrid = { nodes_per_side = 11, side = 0.0075 }\n";
    let beside = refused(&format!("{sheets}[sheet]\nnodes_per_side = 21\n"));
    assert!(beside.contains("`sheet`"), "{beside}");
    assert!(beside.contains("[[sheets]]"), "{beside}");
    let supports = refused(&format!(
        "{sheets}[[supports]]\nkind = \"corners\"\nradius = 1e-3\n"
    ));
    assert!(
        supports.contains("supports") && supports.contains("sheets[k].supports"),
        "{supports}"
    );
    let material = refused("[[sheets]]\nmaterial = { yield_stress = 1e8 }\n");
    assert!(material.contains("material"), "{material}");
    let normal = refused(&format!("{sheets}normal = [0.0, 0.0, 0.0]\n"));
    assert!(normal.contains("sheets[0].normal"), "{normal}");
    let grid = refused("[[sheets]]\ngrid = { nodes_per_side = 1 }\n");
    assert!(grid.contains("sheets[0].grid.nodes_per_side"), "{grid}");
    // Two sheets in the same place overlap: refused naming two nodes.
    let overlap = refused(&format!("{sheets}{sheets}"));
    assert!(overlap.contains("nodes 0 and 121"), "{overlap}");
    let radii = refused(&format!(
        "{sheets}[[sheets]]\ngrid = {{ nodes_per_side = 11, side = 0.0075, contact_radius = 1e-4 }}\ncentre = [0.0, 0.0, 0.01]\n"
    ));
    assert!(radii.contains("sheets[1].contact_radius"), "{radii}");
}

/// `maille run` on a file of two sheets writes `sheets.csv` (a header and
/// each sheet's row at each history row's time) and, with pictures, each
/// sheet's map from above.
#[test]
fn a_run_of_two_sheets_writes_their_history() {
    let dir = std::env::temp_dir().join(format!("maille-two-sheets-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("two-sheets.toml");
    std::fs::write(&file, TWO_SHEETS.replace("t_end = 40e-6", "t_end = 10e-6")).unwrap();
    let out = dir.join("out");
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_maille"))
        .arg("run")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .args(["--quiet", "--pictures"])
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    for k in [1, 2] {
        let map = out.join(format!("map_top_sheet{k}.png"));
        assert!(map.exists(), "no {}", map.display());
    }
    assert!(!out.join("map_top_sheet3.png").exists());
    let sheets = std::fs::read_to_string(out.join("sheets.csv")).unwrap();
    let history = std::fs::read_to_string(out.join("history.csv")).unwrap();
    let mut lines = sheets.lines();
    assert_eq!(
        lines.next(),
        Some("time_s,sheet,broken_links,max_temperature_k,mean_temperature_k")
    );
    assert_eq!(lines.count(), 2 * (history.lines().count() - 1));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Each sheet's map is drawn from its own nodes, on its own scale: two
/// joined grids, one at 300–400 K and one at 500–600 K, give two maps with
/// those ranges (one map of both would span 300–600 K), and counts that do
/// not add up to the network are refused naming `sheets`.
#[test]
fn each_sheet_s_map_is_its_own() {
    let front = SquareGrid::paper().nodes_per_side(5).build().unwrap();
    let back = SquareGrid::paper()
        .nodes_per_side(7)
        .build_at(maille::network::SheetPose {
            centre: DVec3::new(0.0, 0.0, 2e-3),
            ..Default::default()
        })
        .unwrap();
    let network = maille::network::Network::join(&[front, back]).unwrap();
    let temperatures: Vec<f64> = (0..25)
        .map(|i| 300.0 + 100.0 * i as f64 / 24.0)
        .chain((0..49).map(|i| 500.0 + 100.0 * i as f64 / 48.0))
        .collect();
    let snapshot = maille::simulation::SheetSnapshot {
        time: 1e-6,
        positions: network.nodes().positions().iter().collect(),
        temperatures,
        intact: vec![true; network.links().len()],
    };
    let dir = std::env::temp_dir().join(format!("maille-sheet-maps-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let maps =
        maille::output::plot::sheet_maps_png(&dir, "two", &network, &snapshot, &[25, 49]).unwrap();
    let ranges: Vec<(f64, f64)> = maps.iter().map(|(_, m)| (m.min_k, m.max_k)).collect();
    assert_eq!(ranges, vec![(300.0, 400.0), (500.0, 600.0)]);
    assert!(maps.iter().all(|(p, _)| p.exists()));
    let e = maille::output::plot::sheet_maps_png(&dir, "two", &network, &snapshot, &[25, 48])
        .unwrap_err();
    assert!(
        matches!(&e, MailleError::InvalidParameter { name, .. } if name == "sheets"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
