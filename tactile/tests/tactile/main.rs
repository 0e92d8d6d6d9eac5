//! Integration tests of the tactile pipeline on simulated GelSight frames.
//!
//! The simulator's ground truth is read here, by the tests, and never by the
//! pipeline.

// Harness helpers outside #[test] functions panic on setup failures too.
#![allow(clippy::expect_used, clippy::unwrap_used)]

mod accuracy;
mod estimator;
mod harness;
mod lighting;
mod noise;
mod tracking;
mod view;
