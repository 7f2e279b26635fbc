//! How a sheet in a rigid-body scene is stepped, rapier step by rapier
//! step: by its own (explicit) integrator in substeps, by large implicit
//! steps, or switched between the two by what is happening near it.
//!
//! The switching rule, evaluated per sheet at the start of every engine
//! step of `Δt`:
//!
//! ```text
//! event  = a tracked body near the sheet (its swept box over Δt reaches the
//!          sheet's) moves faster than fast_body_speed
//!        ∨ a link's plastic strain grew faster than plastic_strain_rate over
//!          the last engine step
//!        ∨ a link ruptured in the last engine step
//! event               → explicit substeps (quiet = 0)
//! no event, explicit  → explicit until quiet ≥ calm_time, then large steps
//! no event, large     → large steps
//! ```
//!
//! The explicit step resolves the impact's waves, the viscoplastic flow
//! and rupture; backward Euler's dissipation would smear them. The large
//! step is for the rest of the scene's life: a sheet at rest, sagging,
//! draped, carried. An elastic vibration left after an impact is not an
//! event (the explicit step would carry it undamped for ever); the large
//! step damps it.

use crate::integrators::BackwardEulerSettings;
use serde::{Deserialize, Serialize};

/// How the rigid-body coupling steps a sheet (default: [`StepMode::Explicit`]).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum StepMode {
    /// The sheet's own integrator (central differences unless
    /// `with_integrator` chose another), in substeps of its stable step;
    /// a rapier step that would need more link updates than the
    /// pipeline's `substep_budget` is taken by large steps instead, with
    /// [`Warning::SubstepBudget`](crate::Warning::SubstepBudget).
    #[default]
    Explicit,
    /// Always large implicit steps (backward Euler, feature `large-step`).
    LargeStep(BackwardEulerSettings),
    /// Switched by [`SwitchRule`]: explicit substeps through fast events,
    /// large steps otherwise.
    Auto(SwitchRule),
}

impl StepMode {
    /// Checks the mode's settings, and that this build can take its large
    /// steps (feature `large-step`).
    ///
    /// # Errors
    /// [`MailleError::InvalidParameter`](crate::MailleError::InvalidParameter)
    /// naming `mode` for large steps in a build without them, else the
    /// first setting out of range.
    pub fn validate(&self) -> crate::error::Result<()> {
        if !matches!(self, StepMode::Explicit) && !cfg!(feature = "large-step") {
            return Err(crate::MailleError::InvalidParameter {
                name: "mode".into(),
                value: format!("{self:?}"),
                allowed: "StepMode::Explicit: this build of maille has no large-step feature \
                          (maille = { ..., features = [\"large-step\"] })",
            });
        }
        match self {
            StepMode::Explicit => Ok(()),
            StepMode::LargeStep(settings) => settings.validate(),
            StepMode::Auto(rule) => rule.validate(),
        }
    }
}

/// [`SwitchRule::fast_body_speed`]'s default, m/s: also the speed above
/// which the pipeline's substep budget never turns a step into large ones.
pub const FAST_BODY_SPEED: f64 = 50.0;

/// When [`StepMode::Auto`] steps explicitly (see the module's docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SwitchRule {
    /// A tracked body near the sheet faster than this (its linear speed
    /// plus angular speed times its half-diagonal) is an event, m/s
    /// (default: `50`: far above dropping and handling, far below
    /// ballistic speeds).
    pub fast_body_speed: f64,
    /// A link whose plastic strain grew faster than this over the last
    /// engine step is an event, 1/s (default: `10`). Measured on the
    /// paper's sphere at 600 m/s through a 21² paper sheet at rapier steps
    /// of 1e-4 s (`tests/it/switching.rs`): 150 /s in the step after
    /// perforation, then the torn sheet's ringing flaps at 2–12 /s for
    /// milliseconds; an impact's own rates are far above (and its body is
    /// near anyway).
    pub plastic_strain_rate: f64,
    /// Time without an event before explicit substeps give way to large
    /// steps again, s (default: `1e-3`: several wave transits of a
    /// 76 mm aluminium sheet).
    pub calm_time: f64,
    /// The large step's settings (default: [`BackwardEulerSettings::default`]).
    pub large_step: BackwardEulerSettings,
}

impl Default for SwitchRule {
    fn default() -> Self {
        Self {
            fast_body_speed: FAST_BODY_SPEED,
            plastic_strain_rate: 10.0,
            calm_time: 1e-3,
            large_step: BackwardEulerSettings::default(),
        }
    }
}

impl SwitchRule {
    /// Checks the rule.
    ///
    /// # Errors
    /// [`MailleError::InvalidParameter`](crate::MailleError::InvalidParameter)
    /// naming the first setting out of range.
    pub fn validate(&self) -> crate::error::Result<()> {
        for (name, value) in [
            ("fast_body_speed", self.fast_body_speed),
            ("plastic_strain_rate", self.plastic_strain_rate),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(crate::MailleError::InvalidParameter {
                    name: format!("switch_rule.{name}"),
                    value: value.to_string(),
                    allowed: "a finite number > 0",
                });
            }
        }
        if !(self.calm_time.is_finite() && self.calm_time >= 0.0) {
            return Err(crate::MailleError::InvalidParameter {
                name: "switch_rule.calm_time".into(),
                value: self.calm_time.to_string(),
                allowed: "a finite time >= 0 s",
            });
        }
        self.large_step.validate()
    }
}

/// How one engine step of a sheet was taken.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StepKind {
    /// Substeps of the sheet's own integrator.
    Explicit,
    /// Large implicit steps.
    LargeStep,
}

/// Why a sheet's engine step was taken as it was.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "reason", rename_all = "snake_case")]
pub enum StepReason {
    /// The mode asked for it ([`StepMode::Explicit`] or [`StepMode::LargeStep`]).
    Forced,
    /// A body near the sheet moved at `speed`, m/s.
    FastBody {
        /// The fastest body's speed, m/s.
        speed: f64,
    },
    /// A link's plastic strain grew at `rate`, 1/s.
    Yielding {
        /// The largest plastic strain rate of the last engine step, 1/s.
        rate: f64,
    },
    /// Links ruptured in the last engine step.
    Rupture,
    /// No event, but not yet `calm_time` since the last one: `quiet` s.
    Calming {
        /// Time since the last event, s.
        quiet: f64,
    },
    /// No event for `calm_time` or more.
    Calm,
    /// The explicit substeps would have needed more link updates than the
    /// pipeline's budget.
    Budget {
        /// Link updates the substeps would have needed.
        needed: u64,
    },
}

/// A sheet's switching memory between engine steps.
#[derive(Clone, Debug, Default)]
pub(crate) struct SwitchState {
    /// Time since the last event, s (`None`: no event seen yet).
    pub quiet: Option<f64>,
    /// The links' plastic strains at the last engine step's start.
    pub plastic_before: Vec<f64>,
    /// Ruptures of the last engine step.
    pub last_ruptures: u32,
    /// Length of the last engine step, s.
    pub last_dt: f64,
}

impl SwitchState {
    /// The choice for the next engine step of `dt` (s): `fastest` is the
    /// fastest body near the sheet (m/s), `plastic` the links' plastic
    /// strains now. Updates the memory.
    pub fn choose(
        &mut self,
        rule: &SwitchRule,
        fastest: f64,
        plastic: &[f64],
        dt: f64,
    ) -> (StepKind, StepReason) {
        let rate = if self.plastic_before.len() == plastic.len() && self.last_dt > 0.0 {
            plastic
                .iter()
                .zip(&self.plastic_before)
                .map(|(now, before)| (now - before).abs())
                .fold(0.0, f64::max)
                / self.last_dt
        } else {
            0.0
        };
        self.plastic_before.clear();
        self.plastic_before.extend_from_slice(plastic);
        self.last_dt = dt;
        let event = if fastest > rule.fast_body_speed {
            Some(StepReason::FastBody { speed: fastest })
        } else if rate > rule.plastic_strain_rate {
            Some(StepReason::Yielding { rate })
        } else if self.last_ruptures > 0 {
            Some(StepReason::Rupture)
        } else {
            None
        };
        if let Some(reason) = event {
            self.quiet = Some(0.0);
            return (StepKind::Explicit, reason);
        }
        match self.quiet {
            Some(quiet) if quiet < rule.calm_time => {
                self.quiet = Some(quiet + dt);
                (StepKind::Explicit, StepReason::Calming { quiet })
            }
            _ => (StepKind::LargeStep, StepReason::Calm),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fast_body_switches_to_explicit_until_calm() {
        let rule = SwitchRule {
            calm_time: 2e-3,
            ..Default::default()
        };
        let mut s = SwitchState::default();
        let dt = 1e-3;
        let p = [0.0; 3];
        assert_eq!(s.choose(&rule, 1.0, &p, dt).0, StepKind::LargeStep);
        let (k, r) = s.choose(&rule, 600.0, &p, dt);
        assert_eq!(k, StepKind::Explicit);
        assert_eq!(r, StepReason::FastBody { speed: 600.0 });
        // two quiet steps (0 and 1 ms of quiet), then large again
        assert_eq!(s.choose(&rule, 0.0, &p, dt).0, StepKind::Explicit);
        assert_eq!(s.choose(&rule, 0.0, &p, dt).0, StepKind::Explicit);
        assert_eq!(s.choose(&rule, 0.0, &p, dt).0, StepKind::LargeStep);
    }

    #[test]
    fn yielding_is_an_event() {
        let rule = SwitchRule::default();
        let mut s = SwitchState::default();
        s.choose(&rule, 0.0, &[0.0, 0.0], 1e-3);
        // 0.02 of plastic strain in 1 ms: 20 /s > 10 /s
        let (k, r) = s.choose(&rule, 0.0, &[0.0, 0.02], 1e-3);
        assert_eq!(k, StepKind::Explicit);
        assert!(matches!(r, StepReason::Yielding { rate } if (rate - 20.0).abs() < 1e-9));
        // 0.005 in 1 ms: 5 /s is not
        let mut s = SwitchState::default();
        s.choose(&rule, 0.0, &[0.0, 0.0], 1e-3);
        assert_eq!(
            s.choose(&rule, 0.0, &[0.0, 0.005], 1e-3).0,
            StepKind::LargeStep
        );
    }
}
