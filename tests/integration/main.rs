//! Integration tests of the `cablebt` server and command line, in one binary.
//!
//! Every test starts its own server on `127.0.0.1:0` through [`harness`], on a
//! scripted mock rig, and talks to it with tonic clients.

// Test code: a failed unwrap is a failed test (clippy.toml only covers
// `#[test]` functions, not the helpers beside them).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod api;
mod bench;
mod cli;
mod faults;
mod harness;
mod history;
mod hw_probe;
mod inspect;
mod limits;
mod primitives_sim;
mod recording;
mod safety;
mod security;
mod services;
mod sim_run;
mod watchdog;
