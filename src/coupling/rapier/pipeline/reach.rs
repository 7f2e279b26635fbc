//! Phase 1 of a pipeline step: where the sheets are, and how far their
//! nodes can go in the rapier step.

use crate::coupling::rapier::sheet_set::SheetSet;
use crate::coupling::step_mode::StepMode;
use glam::DVec3;

/// A box `(lo, hi)`, m.
pub(super) type Aabb3 = (DVec3, DVec3);

/// Each sheet's reach over one rapier step.
pub(super) struct SheetBoxes {
    /// Each sheet's nodes, grown by how far the fastest can go.
    pub(super) boxes: Vec<Aabb3>,
    /// For the switching rule: the box of the nodes slower than its fast
    /// speed (a fragment carried off with a projectile is not the sheet
    /// the projectile is near).
    pub(super) slow: Vec<Aabb3>,
    /// The union of `boxes`.
    pub(super) all: Aabb3,
}

/// The sheets' boxes over a rapier step `dt` (s), each sheet's gravity
/// set (its own, else `gravity`, m/s²).
pub(super) fn sheet_boxes(sheets: &mut SheetSet, gravity: DVec3, dt: f64) -> SheetBoxes {
    let mut boxes = Vec::new();
    let mut slow_boxes = Vec::new();
    for s in sheets.sheets_mut() {
        let g = s.gravity.unwrap_or(gravity);
        s.sheet_mut().set_gravity(g);
        let fast = match &s.mode {
            StepMode::Auto(rule) => rule.fast_body_speed,
            _ => f64::INFINITY,
        };
        let nodes = s.sheet().network().nodes();
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        let (mut slo, mut shi) = (lo, hi);
        let (mut speed, mut slow): (f64, f64) = (0.0, 0.0);
        for (x, v) in nodes.positions().iter().zip(nodes.velocities().iter()) {
            lo = lo.min(x);
            hi = hi.max(x);
            let vi = v.length();
            speed = speed.max(vi);
            if vi <= fast {
                slo = slo.min(x);
                shi = shi.max(x);
                slow = slow.max(vi);
            }
        }
        let reach = DVec3::splat(speed * dt + 0.5 * g.length() * dt * dt);
        boxes.push((lo - reach, hi + reach));
        let reach = DVec3::splat(slow * dt + 0.5 * g.length() * dt * dt);
        slow_boxes.push((slo - reach, shi + reach));
    }
    let (mut all_lo, mut all_hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for (lo, hi) in &boxes {
        all_lo = all_lo.min(*lo);
        all_hi = all_hi.max(*hi);
    }
    SheetBoxes {
        boxes,
        slow: slow_boxes,
        all: (all_lo, all_hi),
    }
}
