//! Setting a run up, in the order `Simulation::new` takes it: the sheet
//! with its supports and contact region, the projectiles and the scene's
//! bodies in a rapier world (none starting inside the sheet or each
//! other), the warnings a start deserves, and the attached node sets.

use crate::coupling::rapier::check_speed_cap;
use crate::coupling::rapier::convert::{quat_in, real_in, vec_in, vec_out};
use crate::coupling::substeps::TrackAttachment;
use crate::error::{MailleError, Result};
use crate::integrators::TimeStep;
use crate::network::NodeSelection;
use crate::rapier::prelude::{ColliderHandle, PhysicsWorld, RigidBodyHandle};
use crate::scenario::{Scenario, Supports};
use crate::sheet::Sheet;
use glam::DVec3;

/// The sheet of `scenario`: its network (built or read), fixed supports,
/// the first projectile's contact region and direction of flight.
pub(super) fn build_sheet(scenario: &Scenario) -> Result<BuiltSheet> {
    let mut fixed: Vec<u32> = Vec::new();
    let mut parts = Vec::new();
    let mut network = if scenario.sheets.is_empty() {
        let mut network = match &scenario.network_file {
            Some(path) => crate::scenario::load_network(
                path,
                &scenario.sheet,
                scenario.material.initial_temperature,
            )?,
            None => scenario.sheet.build()?,
        };
        // (a grid's build carries its radius; a network file's does not)
        if let Some(r) = scenario.sheet.contact_radius {
            network = network.with_contact_radius(r);
        }
        for (k, s) in scenario.supports.iter().enumerate() {
            let selection = select(&network, s, &format!("supports[{k}]"))?;
            fixed.extend_from_slice(selection.indices());
        }
        network
    } else {
        let (network, supported, sizes) = join_sheets(scenario)?;
        fixed = supported;
        parts = sizes;
        network
    };
    let supports = if fixed.is_empty() {
        None
    } else {
        let s = NodeSelection::from_indices("supports", fixed)?;
        network.fix(&s);
        Some(s)
    };
    let p = scenario.projectile();
    let direction = p.unit_direction();
    let contact_region = NodeSelection::within_axis(
        "contact region",
        &network,
        p.aim,
        direction,
        p.shape.radius(),
    )
    .map_err(|_| MailleError::InvalidParameter {
        name: "projectiles[0].aim".into(),
        value: crate::error::shown_vector(p.aim),
        allowed: "an aim whose line of flight passes within the projectile's radius of a node of the sheet (a sheet of few nodes may have none near its centre)",
    })?;
    let sheet = Sheet::new(network, scenario.material.clone(), scenario.switches)?
        .with_contact_parameters(scenario.contact)
        .with_threads(scenario.threads)?
        .with_rest_skipping(scenario.rest_skipping);
    let mut sheet = sheet;
    sheet.set_gravity(scenario.gravity);
    Ok(BuiltSheet {
        sheet,
        supports,
        contact_region,
        direction,
        parts,
    })
}

/// A scenario's sheet as [`build_sheet`] makes it.
pub(super) struct BuiltSheet {
    pub(super) sheet: Sheet,
    /// The supported nodes, if any.
    pub(super) supports: Option<NodeSelection>,
    /// The nodes within the projectile's radius of its line of flight.
    pub(super) contact_region: NodeSelection,
    /// The first projectile's unit direction.
    pub(super) direction: DVec3,
    /// The node and link ranges of each of `[[sheets]]` (empty without).
    pub(super) parts: Vec<PartRange>,
}

/// Where one of a scenario's `[[sheets]]` is in the sheet: its nodes and
/// its links.
#[derive(Clone, Debug)]
pub(crate) struct PartRange {
    pub(crate) nodes: std::ops::Range<usize>,
    pub(crate) links: std::ops::Range<usize>,
}

/// The `[[sheets]]` of `scenario` as one network (`Network::join`), and
/// the nodes their supports hold: each grid's supports selected on it in
/// its own plane, then the grid posed.
fn join_sheets(scenario: &Scenario) -> Result<(crate::network::Network, Vec<u32>, Vec<PartRange>)> {
    let mut parts = Vec::with_capacity(scenario.sheets.len());
    let mut ranges = Vec::with_capacity(scenario.sheets.len());
    let mut link_offset = 0;
    let mut fixed = Vec::new();
    let mut offset = 0u32;
    for (k, part) in scenario.sheets.iter().enumerate() {
        // (the normal was checked with the scenario; the grid's build
        // carries its contact radius)
        let flat = part.grid.build()?;
        let mut network = part.grid.build_at(part.pose()?)?;
        for (j, s) in part.supports.iter().enumerate() {
            let selection = select(&flat, s, &format!("sheets[{k}].supports[{j}]"))?;
            network.fix(&selection);
            fixed.extend(selection.indices().iter().map(|&i| i + offset));
        }
        let (n, m) = (network.nodes().len(), network.links().len());
        ranges.push(PartRange {
            nodes: offset as usize..offset as usize + n,
            links: link_offset..link_offset + m,
        });
        offset += n as u32;
        link_offset += m;
        parts.push(network);
    }
    Ok((crate::network::Network::join(&parts)?, fixed, ranges))
}

/// What the start changes of what was asked (threads clamped), and a fixed
/// step the sheet cannot take.
pub(super) fn start_warnings(scenario: &Scenario, sheet: &Sheet) -> Result<Vec<crate::Warning>> {
    let mut warnings = Vec::new();
    if sheet.threads() < scenario.threads {
        warnings.push(crate::Warning::ThreadsClamped {
            asked: scenario.threads,
            cores: crate::machine::cores(),
            used: sheet.threads(),
        });
    }

    if let TimeStep::Fixed(dt) = scenario.time_step {
        let limit = sheet.critical_time_step();
        if dt > limit {
            return Err(MailleError::InvalidParameter {
                name: "time_step.fixed".into(),
                value: format!("{dt:e} s"),
                allowed: "a step no larger than the critical step of the sheet at rest \
                          (`maille check` prints it)",
            });
        }
    }

    Ok(warnings)
}

/// The projectiles in `world`, none with a node of the sheet inside:
/// their bodies and colliders.
pub(super) fn insert_projectiles(
    world: &mut PhysicsWorld,
    sheet: &Sheet,
    scenario: &Scenario,
) -> Result<(Vec<RigidBodyHandle>, Vec<ColliderHandle>)> {
    let mut projectiles = Vec::new();
    let mut coupled = Vec::new();
    for (k, p) in scenario.projectiles.iter().enumerate() {
        check_speed_cap(&world.integration_parameters, p.speed)?;
        let (body, collider) = super::projectile_body(p);
        let (b, c) = world.insert(body, collider);
        // No node may start inside a projectile.
        if let Some(i) = node_inside(&world.colliders[c], sheet.network()) {
            let start = p.position.unwrap_or(p.aim);
            return Err(MailleError::InvalidParameter {
                name: format!("projectiles[{k}].position"),
                value: format!("{} (node {i} inside)", crate::error::shown_vector(start)),
                allowed: "a start with no node of the sheet inside the projectile (leave `position` out to start the projectile touching the sheet at `aim`)",
            });
        }
        projectiles.push(b);
        coupled.push(c);
    }
    Ok((projectiles, coupled))
}

/// The scene's other bodies in `world` (their colliders appended to
/// `coupled`): all their bodies, and the dynamic ones.
pub(super) fn insert_bodies(
    world: &mut PhysicsWorld,
    sheet: &Sheet,
    scenario: &Scenario,
    coupled: &mut Vec<ColliderHandle>,
) -> Result<(Vec<RigidBodyHandle>, Vec<RigidBodyHandle>)> {
    // The scene's other bodies: coupled like the projectiles, the
    // dynamic ones' kinetic energy in the ledger.
    let mut scene_dynamic = Vec::new();
    let mut scene_handles = Vec::new();
    for (k, sb) in scenario.bodies.iter().enumerate() {
        let speed = sb.velocity.length();
        check_speed_cap(&world.integration_parameters, speed)?;
        let (body, collider) = super::scene_body(sb);
        let (b, c) = world.insert(body, collider);
        scene_handles.push(b);
        if let Some(i) = node_inside(&world.colliders[c], sheet.network()) {
            return Err(MailleError::InvalidParameter {
                name: format!("bodies[{k}].position"),
                value: format!(
                    "{} (node {i} inside)",
                    crate::error::shown_vector(sb.position)
                ),
                allowed: "a place with no node of the sheet inside the body",
            });
        }
        if sb.kind == crate::scenario::BodyKind::Dynamic {
            scene_dynamic.push(b);
        }
        coupled.push(c);
    }
    Ok((scene_handles, scene_dynamic))
}

/// `Warning::NoContact` for each projectile whose path cannot reach the
/// sheet; an error for two bodies that start inside each other.
pub(super) fn check_start(
    world: &PhysicsWorld,
    sheet: &Sheet,
    scenario: &Scenario,
    coupled: &[ColliderHandle],
    projectiles: usize,
    warnings: &mut Vec<crate::Warning>,
) -> Result<()> {
    for (k, &c) in coupled.iter().enumerate().take(projectiles) {
        if !may_reach(world, c, sheet.network(), scenario) {
            warnings.push(crate::Warning::NoContact {
                projectile: k,
                t_end: scenario.end.t_end,
            });
        }
    }
    // No two bodies (projectiles or scene bodies) may start inside each
    // other.
    let names: Vec<String> = (0..scenario.projectiles.len())
        .map(|k| format!("projectiles[{k}]"))
        .chain((0..scenario.bodies.len()).map(|k| format!("bodies[{k}]")))
        .collect();
    for (a, &ca) in coupled.iter().enumerate() {
        for (b, &cb) in coupled.iter().enumerate().skip(a + 1) {
            let (c1, c2) = (&world.colliders[ca], &world.colliders[cb]);
            let depth = crate::rapier::parry::query::contact(
                c1.position(),
                c1.shape(),
                c2.position(),
                c2.shape(),
                0.0,
            )
            .ok()
            .flatten()
            .map_or(0.0, |c| -real_in(c.dist));
            if depth > 1e-9 {
                return Err(MailleError::InvalidParameter {
                    name: format!("{}.position", names[b]),
                    value: format!("{depth:.3e} m inside {}", names[a]),
                    allowed: "bodies and projectiles that start clear of each other (touching is allowed)",
                });
            }
        }
    }
    Ok(())
}

/// The attached node sets: each node prescribed to follow its body, its
/// place in the body's frame taken now; the holders' handles.
pub(super) fn attach(
    sheet: &mut Sheet,
    world: &PhysicsWorld,
    scenario: &Scenario,
    scene_handles: &[RigidBodyHandle],
) -> Result<(Vec<TrackAttachment>, Vec<RigidBodyHandle>)> {
    // Node sets attached to scene bodies: prescribed nodes that follow
    // their body, their places in its frame taken now.
    let mut attachments = Vec::new();
    let mut attachment_bodies = Vec::new();
    for (k, a) in scenario.attachments.iter().enumerate() {
        let handle = scene_handles[a.body];
        let selection = select(
            sheet.network(),
            &a.nodes,
            &format!("attachments[{k}].nodes"),
        )?;
        let rb = &world.bodies[handle];
        let (rotation, translation) = (quat_in(*rb.rotation()), vec_in(rb.translation()));
        let inverse = rotation.inverse();
        let nodes = sheet.network_mut().nodes_mut();
        let mut local = Vec::with_capacity(selection.len());
        for &i in selection.indices() {
            if nodes.fixed()[i as usize] {
                return Err(MailleError::InvalidParameter {
                    name: format!("attachments[{k}].nodes"),
                    value: format!("node {i}"),
                    allowed: "nodes not fixed by a support set nor attached already",
                });
            }
            local.push(inverse * (nodes.position(i as usize) - translation));
            let v = nodes.velocity(i as usize);
            nodes.prescribe_velocity(i as usize, v);
        }
        attachment_bodies.push(handle);
        attachments.push(TrackAttachment {
            track: 0,
            nodes: selection.indices().to_vec(),
            local,
        });
    }
    if !attachments.is_empty() {
        sheet.track_support_impulses(true);
    }

    Ok((attachments, attachment_bodies))
}

/// The nodes a support set (or an attachment's `nodes`) selects; `key`
/// names it in errors.
fn select(network: &crate::network::Network, s: &Supports, key: &str) -> Result<NodeSelection> {
    // The selection's own errors name its parameter; here it gets the
    // scenario key it came from.
    let keyed = |e: MailleError, field: &str| match e {
        MailleError::InvalidParameter { value, allowed, .. } => MailleError::InvalidParameter {
            name: format!("{key}{field}"),
            value,
            allowed,
        },
        MailleError::EmptySelection { name, hint } => MailleError::EmptySelection {
            name: format!("{key}: {name}"),
            hint,
        },
        e => e,
    };
    Ok(match s {
        Supports::Edges {} => NodeSelection::edges(network).map_err(|e| keyed(e, ""))?,
        Supports::Corners { radius } => {
            NodeSelection::corners(network, *radius).map_err(|e| keyed(e, ".radius"))?
        }
        Supports::Nodes { name, indices } => {
            if let Some(&bad) = indices
                .iter()
                .find(|&&i| i as usize >= network.nodes().len())
            {
                return Err(MailleError::InvalidParameter {
                    name: format!("{key}.indices"),
                    value: bad.to_string(),
                    allowed: "indices of nodes of the sheet",
                });
            }
            NodeSelection::from_indices(name.clone(), indices.clone()).map_err(|e| keyed(e, ""))?
        }
    })
}

/// The first node of `network` inside `collider` by more than a nanometre
/// (a node on its surface is touching, not inside): the signed distance
/// from parry, negative inside. A node at a ball's very centre, where the
/// projection has no direction and gives NaN, counts as inside. Only the nodes in the
/// collider's bounding box are asked.
fn node_inside(
    collider: &crate::rapier::prelude::Collider,
    network: &crate::network::Network,
) -> Option<usize> {
    let aabb = collider.compute_aabb();
    let (lo, hi) = (vec_in(aabb.mins), vec_in(aabb.maxs));
    network.nodes().positions().iter().position(|x| {
        if !(x.cmpge(lo).all() && x.cmple(hi).all()) {
            return false;
        }
        let d = real_in(
            collider
                .shape()
                .distance_to_point(collider.position(), vec_out(x), false),
        );
        d.is_nan() || d <= -1e-9
    })
}

/// Whether the projectile of collider `c` may come within reach of the
/// sheet before `end.t_end`: its centre's straight path over the run,
/// against the nodes' box widened by the shape's bounding radius, the
/// drop gravity adds over the run (to the body and to the nodes) and the
/// distance the fastest node can travel. Conservative: `false` only for a
/// path that cannot touch.
fn may_reach(
    world: &PhysicsWorld,
    c: ColliderHandle,
    network: &crate::network::Network,
    scenario: &Scenario,
) -> bool {
    let co = &world.colliders[c];
    let Some(body) = co.parent().map(|b| &world.bodies[b]) else {
        return true;
    };
    let t = scenario.end.t_end;
    let nodes = network.nodes();
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    let mut fastest: f64 = 0.0;
    for i in 0..nodes.len() {
        let x = nodes.position(i);
        lo = lo.min(x);
        hi = hi.max(x);
        fastest = fastest.max(nodes.velocity(i).length());
    }
    let radius = real_in(co.shape().compute_local_bounding_sphere().radius());
    let offset = (vec_in(co.position().translation) - vec_in(body.translation())).length();
    let margin = radius + offset + scenario.gravity.length() * t * t + fastest * t + 1e-9;
    let (lo, hi) = (lo - DVec3::splat(margin), hi + DVec3::splat(margin));
    // The segment x0 + s·d, s in [0, 1], against the box, slab by slab.
    let x0 = vec_in(body.translation());
    let d = vec_in(body.linvel()) * t;
    let (mut s0, mut s1) = (0.0f64, 1.0f64);
    for a in 0..3 {
        if d[a].abs() < 1e-300 {
            if x0[a] < lo[a] || x0[a] > hi[a] {
                return false;
            }
        } else {
            let (u, v) = ((lo[a] - x0[a]) / d[a], (hi[a] - x0[a]) / d[a]);
            s0 = s0.max(u.min(v));
            s1 = s1.min(u.max(v));
        }
    }
    s0 <= s1
}
