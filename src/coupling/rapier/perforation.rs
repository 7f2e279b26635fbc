//! Which bodies have gone through a sheet, for
//! [`SheetEvent::Perforated`](super::SheetEvent::Perforated): the
//! criterion of the paper's runs (`simulation/perforation.rs`) for any
//! body and pose.
//!
//! A body *struck* the sheet when the sheet's contact first pushed it; the
//! direction it came is then `d = −J/|J|`, `J` that first contact impulse
//! on it. It has gone *through* once links have broken and every corner of
//! its colliders' boxes lies past every standing node along `d`:
//!
//! ```text
//! min over box corners c of c·d  >  max over standing nodes i of x_i·d
//! ```
//!
//! The standing nodes are those still joined to a support or attachment
//! (a sheet with neither: its biggest piece). A body that rebounds, or
//! carries the whole sheet off its supports with it, never passes them.

use super::convert::vec_in;
use crate::network::Network;
use crate::rapier::prelude::{ColliderSet, RigidBodyHandle, RigidBodySet};
use glam::DVec3;

/// A body that struck the sheet.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Struck {
    body: RigidBodyHandle,
    /// The direction it came, unit.
    direction: DVec3,
    /// It went through (said once).
    through: bool,
}

/// The bodies that struck one sheet (module docs).
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct StruckBodies {
    struck: Vec<Struck>,
}

impl StruckBodies {
    /// Notes that the sheet's contact gave `body` the impulse `impulse`
    /// (N·s): on the first, the direction it came.
    pub(crate) fn note(&mut self, body: RigidBodyHandle, impulse: DVec3) {
        if self.struck.iter().any(|s| s.body == body) {
            return;
        }
        if let Some(direction) = (-impulse).try_normalize() {
            self.struck.push(Struck {
                body,
                direction,
                through: false,
            });
        }
    }

    /// The struck bodies that have now gone through the sheet `network`,
    /// whose `standing` nodes are marked, each once; bodies no longer in
    /// `bodies` are forgotten. Nothing before a link has broken.
    pub(crate) fn newly_through(
        &mut self,
        network: &Network,
        standing: impl Fn() -> Vec<bool>,
        bodies: &RigidBodySet,
        colliders: &ColliderSet,
    ) -> Vec<RigidBodyHandle> {
        self.struck.retain(|s| bodies.contains(s.body));
        let waiting = self.struck.iter().any(|s| !s.through);
        if !waiting || network.links().intact().iter().all(|&ok| ok) {
            return Vec::new();
        }
        let standing = standing();
        let x = network.nodes().positions();
        let mut through = Vec::new();
        for s in self.struck.iter_mut().filter(|s| !s.through) {
            let d = s.direction;
            let rear = bodies[s.body]
                .colliders()
                .iter()
                .filter_map(|&h| colliders.get(h))
                .map(|c| {
                    let aabb = c.compute_aabb();
                    let (lo, hi) = (vec_in(aabb.mins), vec_in(aabb.maxs));
                    // the box's corner furthest back along d
                    DVec3::select(d.cmpge(DVec3::ZERO), lo, hi).dot(d)
                })
                .fold(f64::INFINITY, f64::min);
            let front = (0..x.len())
                .filter(|&i| standing[i])
                .map(|i| x.get(i).dot(d))
                .fold(f64::NEG_INFINITY, f64::max);
            if rear.is_finite() && front.is_finite() && rear > front {
                s.through = true;
                through.push(s.body);
            }
        }
        through
    }
}
