//! The paper's six impact cases (MODEL.md §6).

use super::{Projectile, Scenario, Supports};
use serde::{Deserialize, Serialize};

/// The impact speeds of the paper, m/s.
pub const PAPER_SPEEDS: [f64; 3] = [400.0, 500.0, 600.0];

/// The paper's two support cases.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Hash)]
#[serde(rename_all = "snake_case")]
pub enum SupportCase {
    /// Case 1: every node within 2.7 mm of a sheet corner is fixed.
    Corners,
    /// Case 2: the nodes lying exactly on the four edges are fixed.
    Edges,
}

impl SupportCase {
    /// The supports of the case.
    pub fn supports(self) -> Supports {
        match self {
            SupportCase::Corners => Supports::Corners { radius: 2.7e-3 },
            SupportCase::Edges => Supports::Edges,
        }
    }
}

impl Scenario {
    /// The paper's case with the given supports and impact speed (m/s); every
    /// other setting at its default.
    pub fn paper(case: SupportCase, speed: f64) -> Self {
        let supports = case.supports();
        Self {
            name: format!("{}-{}", supports.label(), speed),
            supports,
            projectile: Projectile {
                speed,
                ..Projectile::default()
            },
            ..Scenario::default()
        }
    }
}

/// The six cases: corners then edges, each at 400, 500 and 600 m/s.
pub fn paper_cases() -> Vec<Scenario> {
    [SupportCase::Corners, SupportCase::Edges]
        .into_iter()
        .flat_map(|case| {
            PAPER_SPEEDS
                .into_iter()
                .map(move |v| Scenario::paper(case, v))
        })
        .collect()
}
