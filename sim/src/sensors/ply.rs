//! Coloured point clouds as PLY files, and the `scene.json` beside them.
//!
//! The PLY files are [`cablebt_cloud`]'s: written `binary_little_endian 1.0`
//! with one element `vertex` of `float x, y, z` (metres, camera frame C) and
//! `uchar red, green, blue`, read from what common tools write.
//!
//! `scene.json` holds the calibrated camera pose and the names of the two
//! clouds: `{"board_from_camera": [[4 x 4, row-major]], "empty": "empty.ply",
//! "goal": "goal.ply"}`.

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Matrix3, Matrix4, Rotation3, Translation3, UnitQuaternion};
use serde::{Deserialize, Serialize};

use cablebt_hw::PointCloud;

/// Why a PLY file or a scene file could not be read or written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlyError {
    /// The file could not be opened, read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the OS said.
        source: std::io::Error,
    },
    /// A scene file is malformed.
    #[error("{}: {problem}", path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        problem: String,
    },
    /// A cloud could not be read or written.
    #[error(transparent)]
    Cloud(#[from] cablebt_cloud::CloudError),
}

/// Coarse classes of [`PlyError`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlyErrorKind {
    /// The file system failed.
    Io,
    /// The content is malformed.
    Format,
}

impl PlyError {
    /// The class of this error.
    pub fn kind(&self) -> PlyErrorKind {
        match self {
            Self::Io { .. } => PlyErrorKind::Io,
            Self::Format { .. } => PlyErrorKind::Format,
            Self::Cloud(e) => match e.kind() {
                cablebt_cloud::CloudErrorKind::Io => PlyErrorKind::Io,
                _ => PlyErrorKind::Format,
            },
        }
    }
}

/// Points and their colours, in the camera frame.
pub type ColouredPoints = cablebt_cloud::Cloud;

/// A capture's points and colours, as a PLY holds them.
pub fn coloured_points(cloud: &PointCloud) -> ColouredPoints {
    ColouredPoints {
        points_m: cloud.points_in_camera_m.clone(),
        colours: cloud.colours.clone(),
    }
}

/// Writes points as a binary little-endian PLY.
pub fn write_ply(path: &Path, points: &ColouredPoints) -> Result<(), PlyError> {
    let comment = "cablebt simulated Azure Kinect, metres, camera frame";
    Ok(cablebt_cloud::write_ply(path, points, Some(comment))?)
}

/// Reads a PLY written by [`write_ply`] or a common tool.
pub fn read_ply(path: &Path) -> Result<ColouredPoints, PlyError> {
    Ok(cablebt_cloud::read_ply(path)?)
}

/// The `scene.json` written beside the two clouds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// The camera frame in B as the cell's calibration has it, a 4 x 4
    /// homogeneous matrix, row-major.
    pub board_from_camera: [[f64; 4]; 4],
    /// The cloud of the board without the cable, relative to this file.
    pub empty: String,
    /// The cloud of the board with the cable routed as the goal.
    pub goal: String,
}

impl SceneFile {
    /// A scene file for the given camera pose and cloud names.
    pub fn new(board_from_camera: &Isometry3<f64>, empty: &str, goal: &str) -> Self {
        let m = board_from_camera.to_homogeneous();
        Self {
            board_from_camera: std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)])),
            empty: empty.to_owned(),
            goal: goal.to_owned(),
        }
    }

    /// The camera pose as an isometry (the rotation part re-orthonormalised).
    pub fn board_from_camera(&self) -> Isometry3<f64> {
        let m = Matrix4::from_fn(|r, c| self.board_from_camera[r][c]);
        let rot: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
        let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix(&rot));
        Isometry3::from_parts(Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]), rotation)
    }

    /// Writes the file as pretty JSON.
    pub fn write(&self, path: &Path) -> Result<(), PlyError> {
        let text = serde_json::to_string_pretty(self).map_err(|e| PlyError::Format {
            path: path.to_owned(),
            problem: e.to_string(),
        })?;
        std::fs::write(path, text + "\n").map_err(|source| PlyError::Io {
            path: path.to_owned(),
            source,
        })
    }

    /// Reads a scene file.
    pub fn read(path: &Path) -> Result<Self, PlyError> {
        let text = std::fs::read_to_string(path).map_err(|source| PlyError::Io {
            path: path.to_owned(),
            source,
        })?;
        serde_json::from_str(&text).map_err(|e| PlyError::Format {
            path: path.to_owned(),
            problem: e.to_string(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("cablebt-ply-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn written_clouds_read_back_exactly() {
        let dir = temp_dir("bin");
        let pts = ColouredPoints {
            points_m: vec![nalgebra::Point3::new(0.1, -0.2, 0.85)],
            colours: vec![[1, 2, 3]],
        };
        let path = dir.join("a.ply");
        write_ply(&path, &pts).unwrap();
        assert_eq!(read_ply(&path).unwrap(), pts);
        let missing = read_ply(&dir.join("none.ply")).unwrap_err();
        assert_eq!(missing.kind(), PlyErrorKind::Io);
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn scene_file_round_trips_and_has_the_agreed_shape() {
        let dir = temp_dir("scene");
        let pose = cablebt_core::frames::board_from_camera_nominal();
        let scene = SceneFile::new(&pose, "empty.ply", "goal.ply");
        let path = dir.join("scene.json");
        scene.write(&path).unwrap();
        let value: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        assert_eq!(value["empty"], "empty.ply");
        assert_eq!(value["goal"], "goal.ply");
        assert_eq!(value["board_from_camera"][0][3], 0.30);
        assert_eq!(value["board_from_camera"][3][3], 1.0);
        let back = SceneFile::read(&path).unwrap();
        assert!((back.board_from_camera().to_homogeneous() - pose.to_homogeneous()).norm() < 1e-12);
        std::fs::remove_dir_all(dir).unwrap();
    }
}
