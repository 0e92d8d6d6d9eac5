//! The crate's integration tests, one binary with a shared harness.

// clippy.toml allows unwrap/expect inside #[test] functions; the harness's helpers
// are test code too.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod assembly;
mod control;
mod harness;
mod leaves;
mod leaves_follow;
mod loader;
mod params;
mod primitives;
mod trees;
