#![doc = include_str!("../README.md")]

pub mod footprint;
pub mod frames;
pub mod spec;
pub mod task;
pub mod taskfile;
pub mod validate;

pub use task::{Fixture, FixtureType, Pose2D, Task, WrapDirection};
pub use validate::{
    MAX_ID_BYTES, MAX_PROBLEMS, MAX_ROUTE_FIXTURES, ValidationError, cable_path_lower_bound_m,
    cap_problems, unlisted_count, validate_task,
};
