#![doc = include_str!("../README.md")]

pub mod bench;
pub mod calibration;
pub mod contact;
mod error;
pub mod estimator;
pub mod events;
pub mod field;
pub mod image;
pub mod markers;
pub mod pipeline;
pub mod view;

pub use bench::{calibrate_simulated, BenchSensor, CableLoad};
pub use calibration::{calibrate, Calibration, CalibrationParams, CalibrationSample, ForceScales, KnownLoad};
pub use contact::{ContactEllipse, SegmentationParams};
pub use error::{TactileError, TactileErrorKind};
pub use estimator::{EstimatorConfig, TactileEstimator};
pub use events::{Collision, EventThresholds, TactileEvents, TurnSense};
pub use field::{FieldFit, FieldParams};
pub use image::RgbImage;
pub use markers::{MarkerParams, MarkerTracker};
pub use pipeline::{TactileMeasurement, TactilePipeline};
pub use view::{draw_view, frame_paths, view_frames, StateJson};
