//! The last phase of a pipeline step: what to say.

use super::ChainMailPipeline;
use super::reach::Aabb3;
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

    /// Two sheets whose boxes over the step (`boxes`, from
    /// `reach::sheet_boxes`), each grown by its shortest link, overlap,
    /// and that did not touch in it (not both explicit among the contact
    /// pairs `touching`): said once per pair.
    pub(super) fn warn_meeting(
        &mut self,
        sheets: &SheetSet,
        boxes: &[Aabb3],
        touching: &[[usize; 2]],
        explicit: &[bool],
        warnings: &mut Vec<Warning>,
    ) {
        let grow: Vec<f64> = sheets
            .iter()
            .map(|(_, s)| s.sheet().network().links().shortest_intact().unwrap_or(0.0))
            .collect();
        for a in 0..boxes.len() {
            for b in a + 1..boxes.len() {
                let ((la, ha), (lb, hb)) = (boxes[a], boxes[b]);
                let g = DVec3::splat(grow[a].max(grow[b]));
                let meet = (la - g).cmple(hb).all() && (lb - g).cmple(ha).all();
                let touch = touching.contains(&[a, b]) && explicit[a] && explicit[b];
                let meet = meet && !touch;
                if meet && !self.warned_meeting.contains(&[a, b]) {
                    self.warned_meeting.push([a, b]);
                    let time = sheets.iter().nth(a).map_or(0.0, |(_, s)| s.sheet().time());
                    warnings.push(Warning::SheetsMeet {
                        sheets: [a, b],
                        time,
                    });
                }
            }
        }
    }
}
