//! Integration tests of the tactile pipeline on simulated GelSight frames.
//!
//! The simulator's ground truth is read here, by the tests, and never by the
//! pipeline.

mod accuracy;
mod estimator;
mod harness;
mod tracking;
mod view;
