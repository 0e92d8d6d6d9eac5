//! cablebt: a behaviour-tree skill server for tactile cable routing and assembly.
//!
//! A task (the fixtures of a task board in cable order) is validated, assembled
//! into a behaviour tree of tactile motion primitives and run on a cell's rig by
//! a fixed-rate control loop, behind the `cablebt.v1.SkillServer` gRPC API.
//!
//! # Layout
//! - [`server::run`]: the server as a library function (listener, config,
//!   shutdown future); the `cablebt` binary is a thin command line around it and
//!   around [`plan`], reading task files with [`cablebt_core::taskfile`].
//! - [`bench`]: benchmark trials on every core, their reports, shards and
//!   merging.
//! - [`plan`]: validation ([`cablebt_core::validate_task`]) and assembly
//!   ([`cablebt_skills::assemble`]) of a task into a tree.
//! - [`execution`]: the [`execution::Cell`] (one execution at a time) and each
//!   [`execution::Execution`] with its in-memory event log.
//! - `control` (private): the control loop thread; `watchdog` (private): the
//!   thread beside it that stops the arm when a tick hangs.
//! - [`events`]: the domain events an execution records (serde, for recorders).
//! - [`convert`]: every wire <-> domain conversion; `service` (private) is the
//!   thin gRPC edge.
//! - [`config`]: the server configuration and the rig [`config::Backend`].
//! - [`security`]: loopback by default, TLS / mutual TLS, the bearer token.
//! - [`run`]: one task on the simulated cell in this process, judged by the
//!   simulator's referee (the `cablebt run` command).
//! - [`simulation`]: the simulated cell as a rig backend, with perception on its
//!   GelSight frames.
//! - [`tick_cost`]: the tree runtime's own cost a tick, device calls excluded.
//! - [`error`]: [`error::ApiError`] with the kind the edge maps to a status code.
//! - [`history`]: every execution and its event log in SQLite, across restarts.
//! - [`recording`]: each execution's MCAP recording, for Foxglove.
//! - [`storage`]: a cell's history, recordings and in-memory bound;
//!   [`observe`]: how they follow an execution; [`ticks`]: tick timing.
//! - [`inspect`]: live inspection (tactile samples in the event stream, the
//!   `/inspect` web page).

pub mod bench;
pub mod config;
mod control;
pub mod convert;
pub mod error;
pub mod events;
pub mod execution;
pub mod history;
pub mod inspect;
pub mod observe;
pub mod plan;
pub mod recording;
pub mod run;
pub mod security;
pub mod server;
mod service;
pub mod simulation;
pub mod storage;
pub mod tick_cost;
pub mod ticks;
pub mod vision_service;
mod watchdog;

pub use config::{Backend, ControlConfig, ServerConfig};
pub use error::{ApiError, ErrorKind};
pub use service::{
    CELL_BUSY_REASON, ERROR_DOMAIN, MAX_REQUEST_BYTES, MAX_RESPONSE_BYTES, WATCH_BUFFER, status_of,
};
