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

/// What the paper reports for one of its six cases (Mseis & Zohdi 2011,
/// §3.1–3.2, figures 4–7), to set maille's runs beside.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperReport {
    /// The support case.
    pub supports: SupportCase,
    /// Impact speed, m/s.
    pub speed: f64,
    /// The highest temperature the paper reports, K.
    pub max_temperature_k: f64,
    /// How the paper says the case ends.
    pub outcome: &'static str,
}

/// The paper's reported numbers for its six cases, corners then edges, each
/// at 400, 500 and 600 m/s.
pub const PAPER_REPORTS: [PaperReport; 6] = {
    const fn r(
        supports: SupportCase,
        speed: f64,
        max_temperature_k: f64,
        outcome: &'static str,
    ) -> PaperReport {
        PaperReport {
            supports,
            speed,
            max_temperature_k,
            outcome,
        }
    }
    use SupportCase::{Corners, Edges};
    [
        r(
            Corners,
            400.0,
            543.79,
            "stopped: the sheet fails at the corners, the projectile moves off with a small negative velocity",
        ),
        r(Corners, 500.0, 559.6, "failure at the corners"),
        r(Corners, 600.0, 567.9, "failure at the corners"),
        r(
            Edges,
            400.0,
            606.84,
            "perforated: failure in the contact region",
        ),
        r(
            Edges,
            500.0,
            627.43,
            "perforated: failure in the contact region",
        ),
        r(
            Edges,
            600.0,
            662.05,
            "perforated: failure in the contact region",
        ),
    ]
};

/// What the paper reports for its case `supports` at `speed` (m/s), if it
/// is one of its six.
pub fn paper_report(supports: SupportCase, speed: f64) -> Option<PaperReport> {
    PAPER_REPORTS
        .into_iter()
        .find(|p| p.supports == supports && p.speed == speed)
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
    /// case's supports and the speed, named `{supports}-{speed}`, and the
    /// paper's model: no contact between the sheet's own nodes
    /// (`switches.self_contact = false`). The shipped files (`scenarios/`)
    /// say the same in TOML; a test holds them equal.
    pub fn paper(case: SupportCase, speed: f64) -> Self {
        let mut s = Scenario {
            name: format!("{}-{}", case.supports().label(), speed),
            supports: vec![case.supports()],
            ..Scenario::default()
        };
        s.projectiles[0].speed = speed;
        s.switches.self_contact = false;
        s
    }
}

/// The six cases, as the shipped files give them: corners then edges, each
/// at 400, 500 and 600 m/s.
#[cfg(feature = "scenario-files")]
pub fn paper_cases() -> Vec<Scenario> {
    PAPER_FILES.iter().map(|(name, _)| shipped(name)).collect()
}
