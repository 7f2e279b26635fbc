//! The `maille` program's library: the studies of the solver and the
//! bench harness, which the program, its tests and `benches/step.rs` use.
//! Not the `maille` library's API: a plugin user never needs them.

pub mod studies;
