//! Why a scene could not be read or parsed into a task.

use std::path::PathBuf;

/// Why a scene could not be read or parsed. A parse that cannot find what a
/// task needs fails with one of these; it never guesses a task.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum VisionError {
    /// A file could not be opened or read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the OS said.
        source: std::io::Error,
    },
    /// A file is malformed; `field` names the header line, property or key.
    #[error("{}: {field}: {problem}", path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// The field, header line or key that is wrong.
        field: String,
        /// What is wrong with it.
        problem: String,
    },
    /// The board plane is not in view.
    #[error("no board: {0}")]
    NoBoard(String),
    /// No START clamp was found in the cloud without the cable.
    #[error("no START fixture found (no blue cluster shaped like the clamp)")]
    NoStart,
    /// More than one START clamp was found.
    #[error("{0} START fixtures found; a task has exactly one")]
    ManyStarts(usize),
    /// No CONNECTOR was found in the cloud without the cable.
    #[error("no CONNECTOR fixture found (no green cluster shaped like the socket)")]
    NoConnector,
    /// More than one CONNECTOR was found.
    #[error("{0} CONNECTOR fixtures found; a task has exactly one")]
    ManyConnectors(usize),
    /// A cluster's colour and footprint shape name different fixture types.
    #[error(
        "cluster at ({x_m:.3}, {y_m:.3}) m: colour says {colour}, shape says {shape} \
         (footprint ratio {ratio:.2}); not guessing"
    )]
    Disagreement {
        /// Centre x in B, m.
        x_m: f64,
        /// Centre y in B, m.
        y_m: f64,
        /// The type its colour names.
        colour: &'static str,
        /// The type its shape names.
        shape: &'static str,
        /// Its top face's principal-axis ratio.
        ratio: f64,
    },
    /// The goal cloud shows no cable (too few new white points).
    #[error("no cable in the goal cloud: {0} white points the empty cloud lacks")]
    NoCable(usize),
    /// The cable could not be traced from START to CONNECTOR.
    #[error("cable untraceable: {0}")]
    Untraceable(String),
}

/// Coarse classes of [`VisionError`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VisionErrorKind {
    /// The file system failed.
    Io,
    /// An input file is malformed.
    Format,
    /// A fixture the task needs is missing, doubled or ambiguous.
    Fixture,
    /// The cable is missing or cannot be traced.
    Cable,
    /// The board itself is not found.
    Board,
}

impl VisionError {
    /// The class of this error.
    pub fn kind(&self) -> VisionErrorKind {
        match self {
            Self::Io { .. } => VisionErrorKind::Io,
            Self::Format { .. } => VisionErrorKind::Format,
            Self::NoBoard(_) => VisionErrorKind::Board,
            Self::NoStart
            | Self::ManyStarts(_)
            | Self::NoConnector
            | Self::ManyConnectors(_)
            | Self::Disagreement { .. } => VisionErrorKind::Fixture,
            Self::NoCable(_) | Self::Untraceable(_) => VisionErrorKind::Cable,
        }
    }
}

impl From<cablebt_cloud::CloudError> for VisionError {
    fn from(e: cablebt_cloud::CloudError) -> Self {
        match e {
            cablebt_cloud::CloudError::Io { path, source } => Self::Io { path, source },
            cablebt_cloud::CloudError::Format {
                path,
                field,
                problem,
            } => Self::Format {
                path,
                field,
                problem,
            },
            // A variant the shared crate adds later: still a malformed file.
            other => Self::Format {
                path: std::path::PathBuf::new(),
                field: "cloud".into(),
                problem: other.to_string(),
            },
        }
    }
}
