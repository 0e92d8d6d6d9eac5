//! Integration tests of the `cablebt` server and command line, in one binary.
//!
//! Every test starts its own server on `127.0.0.1:0` through [`harness`], on a
//! scripted mock rig, and talks to it with tonic clients.

// Test code: a failed unwrap is a failed test (clippy.toml only covers
// `#[test]` functions, not the helpers beside them).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod api;
mod bench;
mod bounds;
mod cli;
mod demo;
mod faults;
mod harness;
mod history;
mod history_faults;
mod hw_probe;
mod inspect;
mod limits;
mod load;
mod primitives_sim;
mod recording;
mod safe_ends;
mod safety;
mod security;
mod services;
mod sim_run;
mod watchdog;
