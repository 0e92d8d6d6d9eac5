#![doc = include_str!("../README.md")]

pub mod camera;
pub mod gelsight;
pub mod scenario;
pub mod snapshot;

pub use snapshot::{
    CableParams, PadContact, PadContactPoint, PlacedFixture, Scenario, WorldSnapshot,
};
