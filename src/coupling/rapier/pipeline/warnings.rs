//! The last phase of a pipeline step: what to say.

use super::ChainMailPipeline;
use crate::coupling::rapier::sheet_set::SheetSet;
use crate::warning::Warning;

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
}
