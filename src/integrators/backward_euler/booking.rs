//! The step's energies and what the bodies take: the numerical
//! dissipation (module docs) at the step's start plastic strains, the
//! barrier's impulses on the bodies, and the contact's share.

use super::links::LinkData;
use super::start::Start;
use crate::contact::ContactBody;
use crate::sheet::Sheet;
use glam::DVec3;

/// The sheet's side of a solved step.
pub(super) struct StepEnergies {
    /// End velocities `vⁿ⁺¹ = (xⁿ⁺¹ − xⁿ)/Δt` (a support's unchanged), m/s.
    pub(super) v1: Vec<DVec3>,
    /// `½·|vⁿ⁺¹ − vⁿ|²_M`, J.
    pub(super) kinetic_jump: f64,
    /// The links' and barrier's Bregman divergence, J.
    pub(super) bregman: f64,
    /// Gravity's work on the free nodes, J.
    pub(super) gravity_work: f64,
    /// What the barrier holds at the end against the start, J.
    pub(super) barrier_change: f64,
    /// What friction dissipated, `Σ μλ·f₁(|u|)·|u|`, J.
    pub(super) friction_work: f64,
    /// Per node within the gap of a body: the body, the surface point,
    /// the impulse on the body, N·s; then, per slip, friction's.
    pub(super) pushes: Vec<(usize, DVec3, DVec3)>,
    /// How many of `pushes` are the barrier's (the rest friction's).
    pub(super) normal_pushes: usize,
    /// The implicit bodies' end velocities `(c¹ − c⁰)/Δt` (m/s) and spins
    /// `ω + θ/Δt` (rad/s), by body.
    pub(super) body_velocities: Vec<(usize, DVec3, DVec3)>,
}

impl StepEnergies {
    /// The energies of the step `dt` from `start` to `x`. (The barrier at
    /// the start with the bodies where they start: a moving body's end
    /// pose would count the nodes it is about to meet as already deep
    /// inside it.)
    pub(super) fn of(data: &LinkData, start: &Start, x: &[DVec3], dt: f64) -> Self {
        let (x0, v0, mass, g) = (&start.x0, &start.v0, &start.mass, start.g);
        let n = x0.len();
        let pairs_start = data
            .pairs
            .as_ref()
            .map_or(0.0, |p| p.energy_at_start_then_at(x));
        let barrier_start =
            data.barrier.as_ref().map_or(0.0, |p| p.energy_at_start(x0)) + pairs_start;
        let psi_start = data.energy(x0, false) + barrier_start;
        let mut force = vec![DVec3::ZERO; x.len()];
        // (friction is no potential energy of the sheet: its work is booked)
        let friction_energy = data.barrier.as_ref().map_or(0.0, |p| p.friction_energy(x));
        let psi_end = data.energy_and_forces(x, &mut force, true) - friction_energy;
        let mut bregman = psi_start - psi_end;
        let mut kinetic_jump = 0.0;
        let mut gravity_work = 0.0;
        let mut v1 = vec![DVec3::ZERO; n];
        for i in 0..n {
            // ∇ψ(x¹)·(x⁰ − x¹) = −f·(x⁰ − x¹)
            bregman += force[i].dot(x0[i] - x[i]);
            if start.free[i] {
                v1[i] = (x[i] - x0[i]) / dt;
                kinetic_jump += 0.5 * mass[i] * (v1[i] - v0[i]).length_squared();
                gravity_work += mass[i] * g.dot(x[i] - x0[i]);
            } else {
                v1[i] = v0[i];
            }
        }
        let pairs_end = data.pairs.as_ref().map_or(0.0, |p| p.energy(x));
        let (barrier_change, mut pushes) = match &data.barrier {
            Some(p) => (p.energy(x) + pairs_end - barrier_start, p.impulses(x, dt)),
            None => (pairs_end - barrier_start, Vec::new()),
        };
        let normal_pushes = pushes.len();
        let mut friction_work = 0.0;
        if let Some(p) = &data.barrier {
            pushes.extend(p.friction_impulses(x, dt));
            friction_work = p.friction_work(x);
        }
        // The implicit bodies: their end velocities, kinetic jump and share
        // of the Bregman term (the potential's gradient in their centres
        // and rotations; at the start, a body's rotation is `−Δt·ω`).
        let mut body_velocities = Vec::new();
        if let Some(p) = &data.barrier {
            for (j, m) in p.movers.iter().enumerate() {
                let b = &p.bodies()[m.body];
                let (c1, theta1) = (x[n + 2 * j], x[n + 2 * j + 1]);
                let v = (c1 - b.center_of_mass) / dt;
                let w = b.angvel + theta1 / dt;
                kinetic_jump += 0.5 * m.mass * (v - b.linvel).length_squared()
                    + 0.5 * (w - b.angvel).dot(m.inertia * (w - b.angvel));
                bregman += force[n + 2 * j].dot(b.center_of_mass - c1)
                    + force[n + 2 * j + 1].dot(-dt * b.angvel - theta1);
                body_velocities.push((m.body, v, w));
            }
        }
        // The end forces held friction's: its share of the Bregman term is
        // what it dissipated, booked as friction's work instead.
        bregman -= friction_work;
        Self {
            body_velocities,
            v1,
            kinetic_jump,
            bregman,
            friction_work,
            normal_pushes,
            gravity_work,
            barrier_change,
            pushes,
        }
    }
}

/// What the bodies took from the barrier's impulses.
pub(super) struct BodiesTook {
    /// The bodies' work on the sheet, `W = Σ −J·u`, J.
    pub(super) work_on_sheet: f64,
    /// The bodies' kinetic energy change, J (an implicit body's spin only).
    pub(super) body_change: f64,
    /// The prescribed-motion bodies' share of `body_change`, J.
    pub(super) prescribed_change: f64,
    /// Nodes that pushed a body.
    pub(super) nodes_in_contact: u32,
    /// The bodies' kinetic energy before the impulses, J.
    pub(super) body_energy: f64,
    /// The body whose velocity changed the most: its index, its centre of
    /// mass and the change, m/s.
    pub(super) fastest_change: Option<(usize, DVec3, f64)>,
}

/// Gives the bodies the barrier's impulses `pushes` (the first
/// `normal_pushes` of them the normal ones, a node each; then friction's).
///
/// The bodies moved through the step at their start velocities and take
/// the impulses after it. Their work on the sheet, `W = Σ −J·u` (`J` the
/// impulse on the body at the surface point, `u` the body's velocity
/// there), is energy the sheet's balance got from outside: the Bregman
/// term holds it with a minus sign (it compares the potential with the
/// bodies at their start and end poses), so the numerical dissipation is
/// `kinetic jump + Bregman + W`, and the contact books the bodies' side:
/// what they lost, `−ΔKE_b`, less what they gave, `W` (the split's
/// `|J|²/2M`: a body's velocity lags its impulse by the step).
pub(super) fn push_bodies(
    bodies: &mut [ContactBody],
    pushes: &[(usize, DVec3, DVec3)],
    normal_pushes: usize,
    implicit: &[(usize, DVec3, DVec3)],
) -> BodiesTook {
    let solved = |k: usize| implicit.iter().find(|(i, ..)| *i == k).map(|(_, v, _)| *v);
    let work_on_sheet: f64 = pushes
        .iter()
        .filter(|(k, ..)| solved(*k).is_none())
        .map(|&(k, surface, j)| {
            let b = &bodies[k];
            -j.dot(b.linvel + b.angvel.cross(surface - b.center_of_mass))
        })
        .sum();
    // (an implicit body's kinetic energy is in the step's own balance:
    // its kinetic jump and Bregman share)
    let energy = |b: &ContactBody, prescribed: bool| {
        if prescribed { b.kinetic_energy() } else { 0.0 }
    };
    let energies_before: Vec<f64> = bodies
        .iter()
        .enumerate()
        .map(|(k, b)| energy(b, solved(k).is_none()))
        .collect();
    let body_energy: f64 = energies_before.iter().sum();
    let mut nodes_in_contact = 0;
    let before: Vec<DVec3> = bodies.iter().map(|b| b.linvel).collect();
    let implicit_before: Vec<(DVec3, DVec3)> = implicit
        .iter()
        .map(|&(k, ..)| (bodies[k].linvel, bodies[k].angvel))
        .collect();
    for (n, &(k, surface, j)) in pushes.iter().enumerate() {
        let b = &mut bodies[k];
        if n < normal_pushes {
            nodes_in_contact += 1;
            b.nodes_in_contact += 1;
        }
        let torque = (surface - b.center_of_mass).cross(j);
        b.impulse += j;
        b.angular_impulse += torque;
        b.linvel += b.inv_mass * j;
        b.angvel += b.inv_inertia * torque;
    }
    // An implicit body ends at its solved velocities: its impulse is what
    // changed them (the pushes' sum to the solve's tolerance).
    for (&(k, v, w), (v0, w0)) in implicit.iter().zip(&implicit_before) {
        let b = &mut bodies[k];
        b.impulse = (v - *v0) / b.inv_mass.x;
        b.angular_impulse = b.inv_inertia.inverse() * (w - *w0);
        b.linvel = v;
        b.angvel = w;
    }
    let energies_after: Vec<f64> = bodies
        .iter()
        .enumerate()
        .map(|(k, b)| energy(b, solved(k).is_none()))
        .collect();
    let body_change = energies_after.iter().sum::<f64>() - body_energy;
    let prescribed_change = energies_after
        .iter()
        .zip(&energies_before)
        .enumerate()
        .filter(|(k, _)| solved(*k).is_none())
        .map(|(_, (a, b))| a - b)
        .sum();
    let fastest_change = bodies
        .iter()
        .zip(&before)
        .enumerate()
        .filter(|(k, _)| solved(*k).is_none())
        .map(|(k, (b, v))| (k, b.center_of_mass, (b.linvel - *v).length()))
        .filter(|c| c.2 > 0.0)
        .max_by(|a, b| a.2.total_cmp(&b.2));
    BodiesTook {
        work_on_sheet,
        body_change,
        prescribed_change,
        nodes_in_contact,
        body_energy,
        fastest_change,
    }
}

/// The sheet's nodes at the step's end: positions `x`, velocities `v`.
pub(super) fn set_nodes(sheet: &mut Sheet, x: &[DVec3], v: &[DVec3]) {
    let nodes = sheet.nodes_mut();
    for i in 0..v.len() {
        nodes.position.set(i, x[i]);
        nodes.velocity.set(i, v[i]);
    }
}
