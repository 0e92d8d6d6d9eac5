//! Coloured point clouds and the files they come in, in one place for every
//! crate that reads or writes them (the simulator's renderer, the vision
//! parser, the real cell's folder camera).
//!
//! - [`ply`]: PLY, `ascii` or `binary_little_endian`, read; binary written.
//! - [`pcd`]: PCD (Point Cloud Library v0.7), `DATA ascii` or `binary`, read.
//! - [`read_cloud`]: either, by the file's extension.
//!
//! Errors name the file and the header line, property or field that is
//! wrong ([`CloudError`]).

pub mod pcd;
pub mod ply;
mod scalar;
#[cfg(test)]
mod tests;

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Point3};

pub use pcd::{parse_pcd, read_pcd};
pub use ply::{encode_ply, parse_ply, read_ply, write_ply};

/// Points and their sRGB colours, in one frame (named by the holder).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Cloud {
    /// Positions, in the file's units (metres for every writer here).
    pub points_m: Vec<Point3<f32>>,
    /// sRGB colours, 8 bits a channel, same order as `points_m` (white when
    /// the file has none).
    pub colours: Vec<[u8; 3]>,
}

impl Cloud {
    /// An empty cloud with room for `n` points.
    pub fn with_capacity(n: usize) -> Self {
        Self {
            points_m: Vec::with_capacity(n),
            colours: Vec::with_capacity(n),
        }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points_m.len()
    }

    /// Whether the cloud has no points.
    pub fn is_empty(&self) -> bool {
        self.points_m.is_empty()
    }

    /// The cloud moved by `to_from`, points in f64.
    pub fn transformed(&self, to_from: &Isometry3<f64>) -> Vec<Point3<f64>> {
        self.points_m
            .iter()
            .map(|p| to_from * Point3::new(f64::from(p.x), f64::from(p.y), f64::from(p.z)))
            .collect()
    }
}

/// Why a cloud file could not be read or written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CloudError {
    /// The file could not be opened, read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the OS said.
        source: std::io::Error,
    },
    /// The file is malformed; `field` names the header line, property or
    /// field that is wrong.
    #[error("{}: {field}: {problem}", path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// The header line, property or field.
        field: String,
        /// What is wrong with it.
        problem: String,
    },
}

/// Coarse classes of [`CloudError`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CloudErrorKind {
    /// The file system failed.
    Io,
    /// The content is malformed.
    Format,
}

impl CloudError {
    /// The class of this error.
    pub fn kind(&self) -> CloudErrorKind {
        match self {
            Self::Io { .. } => CloudErrorKind::Io,
            Self::Format { .. } => CloudErrorKind::Format,
        }
    }
}

pub(crate) fn format_error(path: &Path, field: &str, problem: String) -> CloudError {
    CloudError::Format {
        path: path.to_owned(),
        field: field.to_owned(),
        problem,
    }
}

pub(crate) fn read_bytes(path: &Path) -> Result<Vec<u8>, CloudError> {
    std::fs::read(path).map_err(|source| CloudError::Io {
        path: path.to_owned(),
        source,
    })
}

/// The two formats.
#[derive(Clone, Copy)]
enum Format {
    Ply,
    Pcd,
}

/// The format a file's extension names (`.ply` or `.pcd`, any case).
fn format_of(path: &Path) -> Result<Format, CloudError> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("ply") => Ok(Format::Ply),
        Some("pcd") => Ok(Format::Pcd),
        other => Err(format_error(
            path,
            "extension",
            format!("{other:?} is neither .ply nor .pcd"),
        )),
    }
}

/// Parses the bytes of a cloud file by its extension (`.ply` or `.pcd`, any
/// case); `path` names it in errors.
pub fn parse_cloud(path: &Path, bytes: &[u8]) -> Result<Cloud, CloudError> {
    match format_of(path)? {
        Format::Ply => parse_ply(path, bytes),
        Format::Pcd => parse_pcd(path, bytes),
    }
}

/// Reads a cloud by its extension: `.ply` or `.pcd`.
pub fn read_cloud(path: &Path) -> Result<Cloud, CloudError> {
    let format = format_of(path)?;
    let bytes = read_bytes(path)?;
    match format {
        Format::Ply => parse_ply(path, &bytes),
        Format::Pcd => parse_pcd(path, &bytes),
    }
}
