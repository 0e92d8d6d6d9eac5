//! The crate's integration tests, one binary with a shared harness.

mod harness;
mod trees;
