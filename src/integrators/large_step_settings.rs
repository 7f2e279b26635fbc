//! The settings of the large implicit step ([`super::BackwardEuler`],
//! feature `large-step`), which exist without the feature so that a
//! scenario naming it is read and then refused with the reason.

use crate::error::{MailleError, Result};
use serde::{Deserialize, Serialize};

/// Settings of the backward Euler integrator (`BackwardEuler`, feature
/// `large-step`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BackwardEulerSettings {
    /// The step, s (default: `1/240`); a rapier pipeline takes one step a
    /// rapier step when this is at least rapier's.
    pub max_step: f64,
    /// Newton has converged when no node moves by more than this fraction
    /// of the shortest link in an iteration (default: `1e-6`).
    pub tolerance: f64,
    /// Newton iterations before the step is halved and tried again
    /// (default: `25`).
    pub max_iterations: u32,
    /// Smallest step, s (default: `1e-7`): a step that would have to be
    /// halved below it is an error.
    pub min_step: f64,
    /// The contact barrier's gap `d̂`, m: nodes feel a body from this far
    /// off its surface and rest a little inside it (default: `None`, 10⁻³
    /// of the sheet's bounding-box diagonal, at most a tenth of its
    /// shortest link: 0.11 mm for the paper's sheet).
    pub contact_gap: Option<f64>,
    /// A step in which a link ruptures is cut back and solved again until
    /// the first rupture falls in its last `rupture_window` (a fraction of
    /// the step; default: `0.1`), so that the link is let go within a
    /// tenth of a step of its event; `1` takes every step as it comes.
    #[serde(skip_serializing_if = "is_default_window")]
    pub rupture_window: f64,
}

/// The default [`BackwardEulerSettings::rupture_window`].
const RUPTURE_WINDOW: f64 = 0.1;

/// Whether `w` is the default window (left out of written files, so that a
/// file or a sweep case written before the setting reads and hashes as it
/// did).
fn is_default_window(w: &f64) -> bool {
    *w == RUPTURE_WINDOW
}

impl Default for BackwardEulerSettings {
    fn default() -> Self {
        Self {
            max_step: 1.0 / 240.0,
            tolerance: 1e-6,
            max_iterations: 25,
            min_step: 1e-7,
            contact_gap: None,
            rupture_window: RUPTURE_WINDOW,
        }
    }
}

impl BackwardEulerSettings {
    /// Checks the settings.
    ///
    /// # Errors
    /// [`MailleError::InvalidParameter`] naming the first setting out of range.
    pub fn validate(&self) -> Result<()> {
        let bad = |name: &str, value: f64, allowed: &'static str| {
            Err(MailleError::InvalidParameter {
                name: name.into(),
                value: value.to_string(),
                allowed,
            })
        };
        if !(self.max_step > 0.0 && self.max_step <= 10.0) {
            return bad("max_step", self.max_step, "a step above 0 and at most 10 s");
        }
        if !(self.tolerance > 0.0 && self.tolerance < 1.0) {
            return bad(
                "tolerance",
                self.tolerance,
                "a fraction above 0 and below 1",
            );
        }
        if !(self.min_step > 0.0 && self.min_step <= self.max_step) {
            return bad(
                "min_step",
                self.min_step,
                "a step above 0 and at most max_step",
            );
        }
        if let Some(gap) = self.contact_gap
            && !(gap > 0.0 && gap <= 0.1)
        {
            return bad("contact_gap", gap, "a gap above 0 and at most 0.1 m");
        }
        if !(self.rupture_window > 0.0 && self.rupture_window <= 1.0) {
            return bad(
                "rupture_window",
                self.rupture_window,
                "a fraction of the step above 0 and at most 1",
            );
        }
        if self.max_iterations == 0 || self.max_iterations > 10_000 {
            return bad(
                "max_iterations",
                self.max_iterations as f64,
                "1 to 10000 iterations",
            );
        }
        Ok(())
    }
}
