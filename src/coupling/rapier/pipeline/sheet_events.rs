//! Phase 5 of a pipeline step: what the substeps did to each sheet, as
//! [`SheetEvent`]s in the set's order, each sheet's in this order:
//!
//! ```text
//! StepFailed (the sheet put back: restore_backup) → LinkRuptured (each new rupture)
//!   → Detached (the pieces they cut free) → ContactForce (past a collider's threshold)
//!   → Perforated (a struck body now past the standing nodes)
//! ```

use super::substep::SheetOutcome;
use crate::coupling::rapier::convert::real_in;
use crate::coupling::rapier::sheet_set::SheetSet;
use crate::coupling::rapier::{SheetEvent, SheetHandle};
use crate::coupling::substeps::Track;
use crate::rapier::prelude::{ActiveEvents, ColliderSet, RigidBodyHandle, RigidBodySet};

/// The scene a step's events are read from.
pub(super) struct EventScene<'a> {
    pub(super) tracks: &'a [Track<RigidBodyHandle>],
    pub(super) bodies: &'a RigidBodySet,
    pub(super) colliders: &'a ColliderSet,
    /// The rapier step, s.
    pub(super) dt: f64,
}

/// Each sheet's events after its substeps (module docs); `before` is each
/// sheet's rupture count as the step began.
pub(super) fn sheet_events(
    sheets: &mut SheetSet,
    outcomes: Vec<SheetOutcome>,
    before: &[usize],
    scene: &EventScene<'_>,
) -> Vec<SheetEvent> {
    let mut events = Vec::new();
    let handles: Vec<SheetHandle> = sheets.iter().map(|(h, _)| h).collect();
    for ((handle, outcome), &first) in handles.into_iter().zip(outcomes).zip(before) {
        if let Some(error) = outcome.failed {
            sheets[handle].restore_backup();
            events.push(SheetEvent::StepFailed {
                sheet: handle,
                error: error.to_string(),
            });
            continue;
        }
        rupture_events(sheets, handle, first, &mut events);
        for touch in &outcome.touches {
            let Some(body) = scene.tracks[touch.track].handle else {
                continue;
            };
            sheets[handle].struck.note(body, touch.impulse);
            let total_force = touch.impulse / scene.dt;
            let magnitude = total_force.length();
            if threshold(scene, body).is_some_and(|t| magnitude > t) {
                events.push(SheetEvent::ContactForce {
                    sheet: handle,
                    body,
                    total_force,
                    total_force_magnitude: magnitude,
                    max_force: touch.max_force,
                });
            }
        }
        // (the marks taken out, so that the sheet lends its nodes)
        let s = &mut sheets[handle];
        let mut struck = std::mem::take(&mut s.struck);
        let through = struck.newly_through(
            s.sheet().network(),
            || s.standing_nodes(),
            scene.bodies,
            scene.colliders,
        );
        s.struck = struck;
        events.extend(through.into_iter().map(|body| SheetEvent::Perforated {
            sheet: handle,
            body,
        }));
    }
    events
}

/// The smallest contact-force threshold of `body`'s colliders that ask
/// for contact-force events, N; `None` if none does.
fn threshold(scene: &EventScene<'_>, body: RigidBodyHandle) -> Option<f64> {
    scene
        .bodies
        .get(body)?
        .colliders()
        .iter()
        .filter_map(|&h| {
            let c = scene.colliders.get(h)?;
            c.active_events()
                .contains(ActiveEvents::CONTACT_FORCE_EVENTS)
                .then(|| real_in(c.contact_force_event_threshold()))
        })
        .reduce(f64::min)
}

/// The sheet's ruptures past its first `first`, as events, then the
/// pieces they cut off from every support and attachment.
fn rupture_events(
    sheets: &mut SheetSet,
    handle: SheetHandle,
    first: usize,
    events: &mut Vec<SheetEvent>,
) {
    let s = &mut sheets[handle];
    let network = s.sheet().network();
    let p = network.nodes().positions();
    let new = &s.sheet().ruptures()[first..];
    for r in new {
        let [a, b] = network.links().ends()[r.link as usize];
        events.push(SheetEvent::LinkRuptured {
            sheet: handle,
            link: r.link,
            time: r.time,
            position: 0.5 * (p.get(a as usize) + p.get(b as usize)),
        });
    }
    if !new.is_empty() {
        for nodes in s.newly_detached() {
            events.push(SheetEvent::Detached {
                sheet: handle,
                nodes,
            });
        }
    }
}
