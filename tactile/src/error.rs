//! The crate's one error type.

use std::path::PathBuf;

/// What went wrong in tactile perception. Match on [`TactileError::kind`].
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TactileError {
    /// A frame or reference has the wrong size.
    #[error(
        "image is {width} x {height} with {bytes} bytes; expected {expected_width} x {expected_height} RGB8"
    )]
    ImageSize {
        /// Width given, px.
        width: u32,
        /// Height given, px.
        height: u32,
        /// Bytes given.
        bytes: usize,
        /// Width expected, px.
        expected_width: u32,
        /// Height expected, px.
        expected_height: u32,
    },
    /// An image file could not be read or written.
    #[error("{path}: {detail}")]
    ImageFile {
        /// The file.
        path: PathBuf,
        /// What happened.
        detail: String,
    },
    /// A calibration file could not be read or written.
    #[error("calibration {path}: {detail}")]
    CalibrationFile {
        /// The file.
        path: PathBuf,
        /// What happened.
        detail: String,
    },
    /// The calibration procedure could not fit its model.
    #[error("calibration failed: {detail}")]
    CalibrationFailed {
        /// Why.
        detail: String,
    },
    /// An OpenCV call failed.
    #[error("OpenCV: {0}")]
    OpenCv(#[from] opencv::Error),
}

/// What kind of error.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum TactileErrorKind {
    /// The input is not what the pipeline takes (size, format).
    InvalidInput,
    /// A file could not be read or written.
    Io,
    /// The calibration could not be fitted.
    Calibration,
    /// OpenCV failed.
    OpenCv,
}

impl TactileError {
    /// The error's kind.
    pub fn kind(&self) -> TactileErrorKind {
        match self {
            TactileError::ImageSize { .. } => TactileErrorKind::InvalidInput,
            TactileError::ImageFile { .. } | TactileError::CalibrationFile { .. } => {
                TactileErrorKind::Io
            }
            TactileError::CalibrationFailed { .. } => TactileErrorKind::Calibration,
            TactileError::OpenCv(_) => TactileErrorKind::OpenCv,
        }
    }
}

impl From<TactileError> for cablebt_hw::HwError {
    fn from(error: TactileError) -> Self {
        cablebt_hw::HwError::Communication {
            device: cablebt_hw::Device::Tactile,
            detail: error.to_string(),
        }
    }
}
