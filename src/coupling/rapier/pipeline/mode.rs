//! Phase 3 of a pipeline step: how each sheet steps (its mode, the
//! switching rule, the substep budget), and the substep.

use super::ChainMailPipeline;
use crate::coupling::rapier::sheet_set::SheetSet;
use crate::coupling::step_mode::{FAST_BODY_SPEED, StepKind, StepMode, StepReason};
use crate::error::{MailleError, Result};
use crate::warning::Warning;

/// How a sheet steps this rapier step, and why.
pub(super) type Kind = (StepKind, StepReason);

/// Each sheet's kind of step from its mode: forced, or the switching
/// rule's choice given the fastest body near it (`fastest_near`, m/s)
/// over the rapier step `dt` (s).
///
/// # Errors
/// An invalid mode's settings; a large step without the `large-step`
/// feature.
pub(super) fn choose_kinds(
    sheets: &mut SheetSet,
    fastest_near: &[f64],
    dt: f64,
) -> Result<Vec<Kind>> {
    let mut kinds: Vec<Kind> = Vec::with_capacity(fastest_near.len());
    for (k, s) in sheets.sheets_mut().enumerate() {
        s.mode.validate()?;
        let choice = match &s.mode {
            StepMode::Explicit => (StepKind::Explicit, StepReason::Forced),
            StepMode::LargeStep(_) => (StepKind::LargeStep, StepReason::Forced),
            StepMode::Auto(_) => s.choose_step(fastest_near[k], dt),
        };
        if choice.0 == StepKind::LargeStep && !cfg!(feature = "large-step") {
            // (an explicit sheet past its substep budget)
            return Err(MailleError::InvalidParameter {
                name: "mode".into(),
                value: format!("{:?} of sheet {k}", s.mode),
                allowed: "StepMode::Explicit within the substep budget: this build of maille \
                          has no large-step feature",
            });
        }
        kinds.push(choice);
    }
    Ok(kinds)
}

impl ChainMailPipeline {
    /// The substeps of a rapier step `dt`: the stable step of the explicit
    /// sheets, and no body near one crossing a node unseen. An
    /// explicit-mode sheet that would spend more than the budget takes
    /// large steps instead (its kind changed in `kinds`). Returns the
    /// count and the substep's upper bound, s.
    ///
    /// # Errors
    /// [`MailleError::Unstable`] past `max_substeps`.
    pub(super) fn substeps(
        &mut self,
        sheets: &mut SheetSet,
        kinds: &mut [Kind],
        fastest_near: &[f64],
        dt: f64,
        warnings: &mut Vec<Warning>,
    ) -> Result<u32> {
        let (n, preferred) = loop {
            let preferred = self.preferred_substep(sheets, kinds);
            if !kinds.iter().any(|(kind, _)| *kind == StepKind::Explicit) {
                break (1.0, dt);
            }
            let wanted = (dt / preferred).ceil().max(1.0);
            if !self.over_budget(sheets, kinds, fastest_near, wanted, warnings) {
                break (wanted, preferred);
            }
        };
        if n.is_nan() || n > self.params.max_substeps as f64 {
            return Err(MailleError::Unstable {
                time: 0.0,
                step: self.steps,
                dt: preferred,
                quantity: format!(
                    "one rapier step of {dt:.3e} s needs {n} sheet substeps of at most {preferred:.3e} s, \
                     more than max_substeps = {}",
                    self.params.max_substeps
                ),
            });
        }
        Ok(n as u32)
    }

    /// The longest substep the explicit sheets and the bodies near them
    /// allow, s.
    fn preferred_substep(&self, sheets: &mut SheetSet, kinds: &[Kind]) -> f64 {
        let mut preferred = f64::INFINITY;
        for (s, (kind, _)) in sheets.sheets_mut().zip(kinds) {
            if *kind == StepKind::Explicit {
                let (sheet, integrator) = s.parts();
                preferred = preferred.min(integrator.preferred_step(sheet));
            }
        }
        for t in &self.tracks.tracks {
            if t.sheets.iter().any(|&k| kinds[k].0 == StepKind::Explicit) {
                preferred = preferred.min(t.body.crossing_step());
            }
        }
        preferred
    }

    /// Moves each explicit-mode sheet whose `wanted` substeps would spend
    /// more than the budget to large steps (warning once per sheet);
    /// whether any moved. Never for an impact: a large step would be
    /// wrong there, so a sheet with a fast body near stays explicit
    /// whatever it costs.
    fn over_budget(
        &mut self,
        sheets: &mut SheetSet,
        kinds: &mut [Kind],
        fastest_near: &[f64],
        wanted: f64,
        warnings: &mut Vec<Warning>,
    ) -> bool {
        let Some(budget) = self.params.substep_budget else {
            return false;
        };
        if !wanted.is_finite() {
            return false;
        }
        let mut over = false;
        for (k, s) in sheets.sheets_mut().enumerate() {
            let needed = wanted * s.sheet().network().links().len() as f64;
            let impact = fastest_near[k] > FAST_BODY_SPEED;
            if kinds[k] == (StepKind::Explicit, StepReason::Forced)
                && matches!(s.mode, StepMode::Explicit)
                && !impact
                && needed > budget as f64
                && cfg!(feature = "large-step")
            {
                let needed = needed as u64;
                kinds[k] = (StepKind::LargeStep, StepReason::Budget { needed });
                if self.warned_budget.len() <= k {
                    self.warned_budget.resize(k + 1, false);
                }
                if !self.warned_budget[k] {
                    self.warned_budget[k] = true;
                    warnings.push(Warning::SubstepBudget {
                        sheet: k,
                        needed,
                        budget,
                        substeps: wanted as u64,
                    });
                }
                over = true;
            }
        }
        over
    }
}
