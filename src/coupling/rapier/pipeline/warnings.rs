//! The last phase of a pipeline step: what to say.

use super::ChainMailPipeline;
use crate::coupling::rapier::sheet_set::SheetSet;
use crate::warning::Warning;
use glam::DVec3;

impl ChainMailPipeline {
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

    /// Two sheets whose boxes, each grown by its shortest link, overlap:
    /// said once per pair.
    pub(super) fn warn_meeting(&mut self, sheets: &mut SheetSet, warnings: &mut Vec<Warning>) {
        if sheets.len() < 2 {
            return;
        }
        let boxes: Vec<(DVec3, DVec3, f64)> = sheets
            .sheets_mut()
            .map(|s| {
                let sheet = s.sheet();
                let (lo, hi) = sheet.network().nodes().positions().iter().fold(
                    (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
                    |(lo, hi), p| (lo.min(p), hi.max(p)),
                );
                let links = sheet.network().links();
                let reach = links
                    .rest_lengths()
                    .iter()
                    .copied()
                    .fold(f64::INFINITY, f64::min);
                (lo, hi, if reach.is_finite() { reach } else { 0.0 })
            })
            .collect();
        for a in 0..boxes.len() {
            for b in a + 1..boxes.len() {
                let ((la, ha, ra), (lb, hb, rb)) = (boxes[a], boxes[b]);
                let grow = DVec3::splat(ra.max(rb));
                let meet = (la - grow).cmple(hb).all() && (lb - grow).cmple(ha).all();
                if meet && !self.warned_meeting.contains(&[a, b]) {
                    self.warned_meeting.push([a, b]);
                    let time = sheets.sheets_mut().nth(a).map_or(0.0, |s| s.sheet().time());
                    warnings.push(Warning::SheetsMeet {
                        sheets: [a, b],
                        time,
                    });
                }
            }
        }
    }
}
