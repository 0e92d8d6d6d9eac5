//! The `cablebt` binary's commands, a module each.

pub(crate) mod args;
pub(crate) mod bench;
pub(crate) mod demo;
pub(crate) mod hw;
pub(crate) mod run;
pub(crate) mod tactile;
pub(crate) mod tasks;
pub(crate) mod vision;
pub(crate) mod watch;
