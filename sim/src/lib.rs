#![doc = include_str!("../README.md")]

pub mod arm;
pub mod bench;
pub mod cable;
pub mod camera;
pub mod cell;
pub mod contacts;
pub mod gelsight;
pub mod goal;
pub mod gripper;
pub mod ply;
pub mod referee;
pub mod render;
pub mod scenario;
pub mod snapshot;
pub mod statics;
pub mod world;

pub use cell::{GroundTruthTouch, SimCell};
pub use snapshot::{
    CableParams, PadContact, PadContactPoint, PlacedFixture, Scenario, WorldSnapshot,
};
