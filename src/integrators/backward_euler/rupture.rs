//! Rupture cut back to its event: a large step in which a link would
//! rupture is solved again, shorter, until the first rupture falls in the
//! step's last `w` (`BackwardEulerSettings::rupture_window`).
//!
//! Without it a link that reaches `Ep*` early in a 1/60 s step carries its
//! load to the step's end, and the nodes it held are let go up to a whole
//! step late. With it the step ends at most `w·Δt` after the event, the
//! next one starts without the link.
//!
//! The prediction is the link pass's own rule, read without changing the
//! sheet: for each intact link, the flow rule from its start plastic
//! strain `Ep⁰` at the mean of its start and end strains, at its ends'
//! mean start temperature, over `Δt` ([`mseis_zohdi2011_update`]); a link
//! ruptures where the result passes `Ep*` (or, on the stretch reading,
//! where its end strain passes the rupture strain). The event's place in
//! the step is where the plastic strain's chord crosses the limit,
//!
//! ```text
//! f = (Ep* − Ep⁰)/(Ep¹ − Ep⁰)          (stretch reading: (E* − E⁰)/(E¹ − E⁰))
//! ```
//!
//! the first over the links, and the step is tried again at
//! `f·Δt/(1 − w/2)`, which puts the chord's event in the middle of the
//! window. A plastic strain that grows faster than its chord (a link
//! loaded harder as it goes) is reached later than `f` says: the shorter
//! step may then end just before the event, and the next step cuts to it
//! in turn.

use super::BackwardEulerSettings;
use super::links::LinkData;
use super::start::Start;
use super::step_control::{Solved, solve_step};
use super::system::System;
use crate::contact::ContactBody;
use crate::error::Result;
use crate::material::flow_rule::{Softening, mseis_zohdi2011_update};
use crate::sheet::Sheet;
use glam::DVec3;

/// Cut-backs a step takes at most; past them the step is taken as it is.
pub(super) const MAX_CUTS: u32 = 8;

/// [`solve_step`] from `dt` (s), then again shorter while a link would
/// rupture before the step's last `rupture_window` (module docs), at most
/// [`MAX_CUTS`] times and never below `min_step`; each cut counts
/// as a rejected attempt.
pub(super) fn cut_to_rupture<'a>(
    settings: &BackwardEulerSettings,
    system: &mut System,
    sheet: &'a Sheet,
    bodies: &'a [ContactBody],
    start: &Start,
    data: &mut LinkData<'a>,
    mut dt: f64,
) -> Result<Solved> {
    let window = settings.rupture_window;
    let (mut cuts, mut evaluations) = (0, 0);
    loop {
        let mut solved = solve_step(settings, system, sheet, bodies, start, data, dt)?;
        solved.rejected += cuts;
        evaluations += solved.force_evaluations;
        solved.force_evaluations = evaluations;
        let shorter = (window < 1.0 && cuts < MAX_CUTS)
            .then(|| first_rupture(sheet, &solved.x, solved.dt))
            .flatten()
            .filter(|&f| f < 1.0 - window)
            .map(|f| solved.dt * f / (1.0 - 0.5 * window))
            .filter(|&shorter| shorter >= settings.min_step);
        match shorter {
            Some(shorter) => {
                dt = shorter;
                cuts += 1;
            }
            None => return Ok(solved),
        }
    }
}

/// Where in the step `dt` (s) ending at `x` the first link would rupture,
/// as a fraction `f ∈ [0, 1]` of it (module docs); `None` if none would.
pub(super) fn first_rupture(sheet: &Sheet, x: &[DVec3], dt: f64) -> Option<f64> {
    let switches = sheet.switches();
    // (the kernel ruptures a link only while it flows)
    if !(switches.rupture && switches.plasticity && dt > 0.0) {
        return None;
    }
    let m = sheet.material();
    let network = sheet.network();
    let links = network.links();
    let theta = network.nodes().temperatures();
    let softening = Softening::new(m.yield_stress, m.thermal_softening, m.initial_temperature);
    let rupture_strain = m.rupture_strain_on_stretch();
    let (ends, rest, old_strain, old_plastic, intact) = (
        links.ends(),
        links.rest_lengths(),
        links.strains(),
        links.plastic_strains(),
        links.intact(),
    );
    let mut first: Option<f64> = None;
    for l in 0..ends.len() {
        if !intact[l] {
            continue;
        }
        let [a, b] = ends[l];
        let (a, b) = (a as usize, b as usize);
        let stretch_sq = (x[b] - x[a]).length_squared() / (rest[l] * rest[l]);
        let strain = m.law.strain(stretch_sq);
        let flow = 0.5 * (old_strain[l] + strain);
        let kappa = m.law.cauchy_factor(flow);
        let ep0 = old_plastic[l];
        let yield_stress = softening.yield_stress(0.5 * (theta[a] + theta[b]));
        let ep1 = mseis_zohdi2011_update(
            m.youngs_modulus,
            m.flow_rate,
            yield_stress,
            flow,
            kappa,
            ep0,
            dt,
        );
        if ep1 <= ep0 {
            continue;
        }
        let f = match rupture_strain {
            None if ep1 > m.rupture_plastic_strain => {
                (m.rupture_plastic_strain - ep0) / (ep1 - ep0)
            }
            Some(limit) if strain > limit => {
                let e0 = old_strain[l];
                if strain > e0 {
                    (limit - e0) / (strain - e0)
                } else {
                    1.0
                }
            }
            _ => continue,
        };
        let f = f.clamp(0.0, 1.0);
        first = Some(first.map_or(f, |g| g.min(f)));
    }
    first
}
