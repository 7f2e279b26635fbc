//! A node near a body at the start of the contact stage.

use glam::DVec3;

/// A node the kick–drift found inside a body's box: a contact candidate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Candidate {
    /// The node.
    pub node: u32,
    /// Its position before the drift, m.
    pub start: DVec3,
    /// Its position after the drift (the prediction), m.
    pub predicted: DVec3,
    /// Its velocity `v^{n+½}`, m/s.
    pub velocity: DVec3,
    /// Its mass, kg.
    pub mass: f64,
    /// The velocity the kick gave it, `½Δt·a`, m/s.
    pub kick: DVec3,
}
