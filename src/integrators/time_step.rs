//! How the step size is chosen.

use crate::error::{MailleError, Result};
use crate::sheet::Sheet;
use serde::{Deserialize, Serialize};

/// The rule that picks each step's size.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TimeStep {
    /// `Δt = safety · Sheet::critical_time_step()`, recomputed every step from
    /// the current tangent stiffness (default: safety `0.4`: every paper
    /// case then keeps its energy ledger within 5 × 10⁻⁴; runs stay stable
    /// up to about `1.0`).
    Stable {
        /// Multiple of the critical step, in (0, 100]. The command line keeps
        /// it in (0, 1]; stability studies go beyond.
        safety: f64,
    },
    /// A fixed step, s, as given. It is checked against the critical step
    /// of the initial state.
    Fixed(f64),
}

impl Default for TimeStep {
    fn default() -> Self {
        TimeStep::Stable { safety: 0.4 }
    }
}

impl TimeStep {
    /// Checks the rule's parameter.
    ///
    /// # Errors
    /// [`MailleError::InvalidParameter`] for a safety factor outside (0, 100] or a fixed step not above zero.
    pub fn validate(&self) -> Result<()> {
        match *self {
            TimeStep::Stable { safety } if !(safety > 0.0 && safety <= 100.0) => {
                Err(MailleError::InvalidParameter {
                    name: "stable.safety".into(),
                    value: safety.to_string(),
                    allowed: "a multiple of the critical step in (0, 100] (central differences are unstable above about 1)",
                })
            }
            TimeStep::Fixed(dt) if !(dt.is_finite() && dt > 0.0) => {
                Err(MailleError::InvalidParameter {
                    name: "fixed".into(),
                    value: dt.to_string(),
                    allowed: "a finite step greater than zero, s",
                })
            }
            _ => Ok(()),
        }
    }

    /// The step for the sheet's current state, s.
    pub fn step_for(&self, sheet: &Sheet) -> f64 {
        match *self {
            TimeStep::Stable { safety } => safety * sheet.critical_time_step(),
            TimeStep::Fixed(dt) => dt,
        }
    }
}
