//! Reading clouds and scene folders.
//!
//! - PLY (ascii or binary little-endian) and PCD (ascii or binary) come from
//!   [`cablebt_cloud`], with its errors as [`VisionError::Format`] and
//!   [`VisionError::Io`].
//! - [`scene`]: a scene folder as `cablebt sim render` writes it (`scene.json`
//!   with `board_from_camera`, `empty` and `goal`, and the two clouds).

pub mod scene;

use std::path::Path;

use crate::cloud::Cloud;
use crate::error::VisionError;

pub use scene::{Scene, SceneFile, read_scene};

/// Reads a cloud by its extension: `.ply` or `.pcd`.
pub fn read_cloud(path: &Path) -> Result<Cloud, VisionError> {
    Ok(cablebt_cloud::read_cloud(path)?)
}

/// Parses the bytes of a PLY file; `path` only names it in errors.
pub fn parse_ply(path: &Path, bytes: &[u8]) -> Result<Cloud, VisionError> {
    Ok(cablebt_cloud::parse_ply(path, bytes)?)
}

/// Parses the bytes of a PCD file; `path` only names it in errors.
pub fn parse_pcd(path: &Path, bytes: &[u8]) -> Result<Cloud, VisionError> {
    Ok(cablebt_cloud::parse_pcd(path, bytes)?)
}

/// Writes `cloud` as a binary little-endian PLY.
pub fn write_ply(path: &Path, cloud: &Cloud) -> Result<(), VisionError> {
    Ok(cablebt_cloud::write_ply(path, cloud, None)?)
}

pub(crate) fn format_error(path: &Path, field: &str, problem: String) -> VisionError {
    VisionError::Format {
        path: path.to_owned(),
        field: field.to_owned(),
        problem,
    }
}

#[cfg(test)]
mod tests;
