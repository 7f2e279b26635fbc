//! The network: lumped-mass nodes joined by links (MODEL.md §1).
//!
//! [`Network`] is general (any list of nodes and links); [`SquareGrid`] builds
//! the paper's plain square sheet. Supports and other named groups of nodes
//! are [`NodeSelection`]s, applied to the network, never special cases in
//! the solver.

mod grid;
mod links;
mod network;
mod node_selection;
mod nodes;
mod vec3s;

pub use grid::{LinkArea, SheetPose, SquareGrid};
pub use links::Links;
pub use network::Network;
pub use node_selection::NodeSelection;
pub use nodes::Nodes;
pub use vec3s::Vec3s;
