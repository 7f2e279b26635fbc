//! The paper's six impact cases (MODEL.md §6).

use super::{Scenario, Supports};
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
            SupportCase::Edges => Supports::Edges {},
        }
    }
}

/// The six shipped scenario files, `scenarios/*.toml`: what `maille paper`
/// runs ([`Scenario::paper`] builds the same in code).
pub const PAPER_FILES: [(&str, &str); 6] = [
    (
        "corners-400.toml",
        include_str!("../../scenarios/corners-400.toml"),
    ),
    (
        "corners-500.toml",
        include_str!("../../scenarios/corners-500.toml"),
    ),
    (
        "corners-600.toml",
        include_str!("../../scenarios/corners-600.toml"),
    ),
    (
        "edges-400.toml",
        include_str!("../../scenarios/edges-400.toml"),
    ),
    (
        "edges-500.toml",
        include_str!("../../scenarios/edges-500.toml"),
    ),
    (
        "edges-600.toml",
        include_str!("../../scenarios/edges-600.toml"),
    ),
];

#[cfg(feature = "scenario-files")]
fn shipped(file: &str) -> Scenario {
    let text = PAPER_FILES
        .iter()
        .find(|(name, _)| *name == file)
        .map(|(_, text)| *text)
        .expect("a shipped scenario file");
    toml::from_str(text).expect("the shipped scenario files parse")
}

impl Scenario {
    /// The paper's case with the given supports, at impact speed `speed`
    /// (m/s): the defaults (the paper's sheet, material and sphere) with the
    /// case's supports and the speed, named `{supports}-{speed}`. The
    /// shipped files (`scenarios/`) say the same in TOML; a test holds them
    /// equal.
    pub fn paper(case: SupportCase, speed: f64) -> Self {
        let mut s = Scenario {
            name: format!("{}-{}", case.supports().label(), speed),
            supports: vec![case.supports()],
            ..Scenario::default()
        };
        s.projectiles[0].speed = speed;
        s
    }
}

/// The six cases, as the shipped files give them: corners then edges, each
/// at 400, 500 and 600 m/s.
#[cfg(feature = "scenario-files")]
pub fn paper_cases() -> Vec<Scenario> {
    PAPER_FILES.iter().map(|(name, _)| shipped(name)).collect()
}
