//! Phase 5 of a pipeline step: hand rapier the result, and what to say.

use super::{ChainMailPipeline, Pending, PoseMode};
use crate::coupling::rapier::convert::vec_out;
use crate::coupling::rapier::sheet_set::SheetSet;
use crate::rapier::prelude::RigidBodySet;
use crate::warning::Warning;
use glam::DVec3;

impl ChainMailPipeline {
    /// Gives each tracked dynamic body what the substeps did to it over
    /// the rapier step `dt` (s): a supported holder its summed impulses
    /// (rapier solves them with its contacts); with advanced poses the
    /// velocity that lands rapier's body where the substeps left it
    /// (rapier adds gravity before it moves the body), the substeps' own
    /// velocity kept for [`Self::finish`]; with frozen poses the impulses.
    pub(super) fn hand_back(&mut self, bodies: &mut RigidBodySet, dt: f64) {
        let advanced = self.params.pose_mode == PoseMode::Advanced;
        for t in &self.tracks {
            let Some(handle) = t.handle else { continue };
            let Some(rb) = bodies.get_mut(handle) else {
                continue;
            };
            if !t.dynamic {
                continue;
            }
            if t.supported {
                rb.apply_impulse(vec_out(t.impulse), true);
                rb.apply_torque_impulse(vec_out(t.angular_impulse), true);
            } else if advanced {
                let linvel = (t.body.center_of_mass - t.start_com) / dt - t.gravity * dt;
                let turn = t.body.rotation * t.start_rotation.inverse();
                let angvel = turn.to_scaled_axis() / dt;
                rb.set_linvel(vec_out(linvel), true);
                rb.set_angvel(vec_out(angvel), true);
                self.pending.push(Pending {
                    handle,
                    linvel_handed: linvel + t.gravity * dt,
                    angvel_handed: angvel,
                    linvel: t.body.linvel,
                    angvel: t.body.angvel,
                });
            } else if t.impulse != DVec3::ZERO || t.angular_impulse != DVec3::ZERO {
                rb.apply_impulse(vec_out(t.impulse), true);
                rb.apply_torque_impulse(vec_out(t.angular_impulse), true);
            }
        }
    }

    /// A node past the melting point: said once per sheet.
    pub(super) fn warn_melting(&mut self, sheets: &mut SheetSet, warnings: &mut Vec<Warning>) {
        for (k, s) in sheets.sheets_mut().enumerate() {
            if self.warned_melting.len() <= k {
                self.warned_melting.resize(k + 1, false);
            }
            if !self.warned_melting[k]
                && let Some(w) = s.sheet().melting_warning(k)
            {
                self.warned_melting[k] = true;
                warnings.push(w);
            }
        }
    }
}
