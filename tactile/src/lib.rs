#![doc = include_str!("../README.md")]

pub mod calibration;
pub mod contact;
mod error;
pub mod estimator;
pub mod events;
pub mod field;
pub mod image;
mod lighting;
pub mod markers;
pub mod pipeline;
mod regions;
pub mod view;

pub use calibration::{
    Calibration, CalibrationParams, CalibrationSample, ForceScales, KnownLoad, calibrate,
};
pub use contact::{ContactEllipse, SegmentationParams};
pub use error::{TactileError, TactileErrorKind};
pub use estimator::{EstimatorConfig, TactileEstimator};
pub use events::{Collision, EventThresholds, TactileEvents, TurnSense};
pub use field::{FieldFit, FieldParams};
pub use image::RgbImage;
pub use markers::{MarkerParams, MarkerTracker};
pub use pipeline::{TactileMeasurement, TactilePipeline};
pub use view::{StateJson, draw_view, frame_paths, view_frames};
