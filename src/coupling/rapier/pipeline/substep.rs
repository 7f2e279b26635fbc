//! Phase 4 of a pipeline step: every sheet's substeps against the
//! tracked bodies (`coupling/substeps.rs`), its attachments resolved to
//! tracks.

use super::mode::Kind;
use super::{ChainMailPipeline, PipelineReport, PoseMode, SheetStepReport};
use crate::coupling::rapier::sheet_set::SheetSet;
use crate::coupling::step_mode::StepKind;
use crate::coupling::substeps::{BodyTouch, SubstepSheet, TrackAttachment, run_substeps};
use crate::error::{MailleError, Result};

impl ChainMailPipeline {
    /// `n` substeps of `h` (s) of every sheet, each stepped as `kinds`
    /// says; the report's substeps, per-sheet reports, ruptures and
    /// contacts filled in.
    ///
    /// Returns what each sheet did to the bodies, and its error when the
    /// pipeline is not strict.
    ///
    /// # Errors
    /// A sheet's step error, or the contact errors of a substep (strict).
    pub(super) fn run_sheets(
        &mut self,
        sheets: &mut SheetSet,
        kinds: &[Kind],
        n: u32,
        h: f64,
        report: &mut PipelineReport,
    ) -> Result<Vec<SheetOutcome>> {
        report.substeps = n;
        report.substep = h;
        let advanced = self.params.pose_mode == PoseMode::Advanced;
        let attachments: Vec<Vec<TrackAttachment>> = sheets
            .sheets_mut()
            .map(|s| {
                s.attachments
                    .iter()
                    .map(|a| TrackAttachment {
                        track: self.tracks.position(a.body).expect("tracked above"),
                        nodes: a.nodes.clone(),
                        local: a.local.clone(),
                    })
                    .collect()
            })
            .collect();
        let mut views: Vec<SubstepSheet<'_>> = sheets
            .sheets_mut()
            .zip(&attachments)
            .zip(kinds)
            .map(|((s, a), &(kind, _))| {
                let friction = s.friction;
                let (sheet, integrator) = s.parts_for(kind);
                SubstepSheet {
                    sheet,
                    integrator,
                    friction,
                    attachments: a,
                    once: kind == StepKind::LargeStep,
                    steps: 0,
                    iterations: 0,
                    ruptures: 0,
                    record_touches: true,
                    touches: Vec::new(),
                    failed: None,
                }
            })
            .collect();
        let outcome = run_substeps(
            &mut self.tracks.tracks,
            &mut views,
            n,
            h,
            advanced,
            true,
            self.params.strict,
            &mut self.substep_scratch,
        )?;
        report.sheets = views
            .iter()
            .zip(kinds)
            .map(|(v, &(kind, reason))| SheetStepReport {
                kind,
                reason,
                steps: v.steps,
                iterations: v.iterations,
            })
            .collect();
        let done: Vec<(u32, SheetOutcome)> = views
            .iter_mut()
            .map(|v| {
                let outcome = SheetOutcome {
                    touches: std::mem::take(&mut v.touches),
                    failed: v.failed.take(),
                };
                (v.ruptures, outcome)
            })
            .collect();
        drop(views);
        report.ruptures = outcome.ruptures;
        report.nodes_in_contact = outcome.nodes_in_contact;
        Ok(sheets
            .sheets_mut()
            .zip(done)
            .map(|(s, (r, outcome))| {
                s.switch.last_ruptures = r;
                outcome
            })
            .collect())
    }
}

/// What one sheet's substeps did, beyond its report.
pub(super) struct SheetOutcome {
    /// The bodies its contact pushed.
    pub(super) touches: Vec<BodyTouch>,
    /// Its step's error (a non-strict pipeline).
    pub(super) failed: Option<MailleError>,
}
