//! The overhead camera as point-cloud files: the Azure Kinect SDK is no Linux
//! package here, so a capture tool (the SDK's own, or Open3D's
//! `o3d.io.write_point_cloud`) writes each scene as a PLY or PCD file into a
//! folder, and [`FolderCamera`] polls that folder for the newest complete one.
//! The files are read by [`cablebt_cloud`] ([`read_cloud`]).

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime};

use cablebt_core::frames;
use cablebt_hw::{Camera, Clock, Device, HwError, PointCloud};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use parking_lot::Mutex;
use serde::{Deserialize, Serialize};

pub use cablebt_cloud::{Cloud, CloudError, read_cloud};

/// A pose in the configuration: translation and rotation vector.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseConfig {
    /// Translation, m.
    pub translation_m: [f64; 3],
    /// Rotation vector (axis times angle), rad.
    pub rotation_vector_rad: [f64; 3],
}

impl PoseConfig {
    /// The isometry.
    pub fn isometry(&self) -> Isometry3<f64> {
        let [x, y, z] = self.translation_m;
        let [a, b, c] = self.rotation_vector_rad;
        Isometry3::from_parts(
            Translation3::new(x, y, z),
            UnitQuaternion::from_scaled_axis(Vector3::new(a, b, c)),
        )
    }
}

/// Where the clouds come from and how to read them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FolderCameraConfig {
    /// The folder the capture tool writes `.ply` / `.pcd` scenes into.
    pub folder: PathBuf,
    /// Metres per file unit: 1 for Open3D (metres), 0.001 for the Kinect SDK's
    /// millimetre clouds.
    #[serde(default = "default_scale")]
    pub scale_to_m: f64,
    /// The camera frame in the board frame as calibrated; the nominal mount
    /// when absent.
    #[serde(default)]
    pub board_from_camera: Option<PoseConfig>,
    /// How often the folder is looked at, s.
    #[serde(default = "default_poll_s")]
    pub poll_interval_s: f64,
    /// Longest a capture waits for a first scene, s.
    #[serde(default = "default_timeout_s")]
    pub timeout_s: f64,
}

fn default_scale() -> f64 {
    1.0
}
fn default_poll_s() -> f64 {
    0.05
}
fn default_timeout_s() -> f64 {
    10.0
}

impl FolderCameraConfig {
    /// The defaults for `folder`.
    pub fn at(folder: impl Into<PathBuf>) -> FolderCameraConfig {
        FolderCameraConfig {
            folder: folder.into(),
            scale_to_m: default_scale(),
            board_from_camera: None,
            poll_interval_s: default_poll_s(),
            timeout_s: default_timeout_s(),
        }
    }
}

/// A scene file: its path, modification time and size.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SceneFile {
    /// The file.
    pub path: PathBuf,
    /// Its modification time.
    pub modified: SystemTime,
    /// Its size, bytes.
    pub len: u64,
}

/// The `.ply` and `.pcd` files in `folder`, newest last (by modification time,
/// then name).
pub fn scene_files(folder: &Path) -> Result<Vec<SceneFile>, HwError> {
    let entries = std::fs::read_dir(folder).map_err(|e| HwError::Communication {
        device: Device::Camera,
        detail: format!("reading the scene folder {}: {e}", folder.display()),
    })?;
    let mut files: Vec<SceneFile> = entries
        .filter_map(Result::ok)
        .filter(|e| {
            e.path()
                .extension()
                .map(|x| x.to_string_lossy().to_ascii_lowercase())
                .is_some_and(|x| x == "ply" || x == "pcd")
        })
        .filter_map(|e| {
            let meta = e.metadata().ok()?;
            Some(SceneFile {
                path: e.path(),
                modified: meta.modified().ok()?,
                len: meta.len(),
            })
        })
        .collect();
    files.sort_by(|a, b| (a.modified, &a.path).cmp(&(b.modified, &b.path)));
    Ok(files)
}

/// The camera as a folder of scene files.
pub struct FolderCamera {
    config: FolderCameraConfig,
    clock: Arc<dyn Clock>,
    board_from_camera: Isometry3<f64>,
    last: Mutex<Option<SceneFile>>,
}

impl std::fmt::Debug for FolderCamera {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FolderCamera")
            .field("config", &self.config)
            .finish_non_exhaustive()
    }
}

impl FolderCamera {
    /// A camera on `config.folder`, which must exist.
    pub fn new(config: FolderCameraConfig, clock: Arc<dyn Clock>) -> Result<FolderCamera, HwError> {
        if !config.folder.is_dir() {
            return Err(HwError::Communication {
                device: Device::Camera,
                detail: format!(
                    "camera.folder {} is not a directory",
                    config.folder.display()
                ),
            });
        }
        if !(config.scale_to_m.is_finite() && config.scale_to_m > 0.0) {
            return Err(HwError::InvalidArgument {
                device: Device::Camera,
                field: "camera.scale_to_m",
                value: config.scale_to_m,
                detail: "must be positive".into(),
            });
        }
        let board_from_camera = config
            .board_from_camera
            .map_or_else(frames::board_from_camera_nominal, |p| p.isometry());
        Ok(FolderCamera {
            config,
            clock,
            board_from_camera,
            last: Mutex::new(None),
        })
    }

    /// The scene the last capture read.
    pub fn last_scene(&self) -> Option<SceneFile> {
        self.last.lock().clone()
    }

    /// The newest complete scene file (its size unchanged over one poll),
    /// waiting up to the timeout for one.
    pub fn newest_scene(&self) -> Result<SceneFile, HwError> {
        let poll = Duration::from_secs_f64(self.config.poll_interval_s.max(0.001));
        let deadline = Instant::now() + Duration::from_secs_f64(self.config.timeout_s.max(0.0));
        loop {
            if let Some(newest) = scene_files(&self.config.folder)?.pop() {
                let settled = newest.modified.elapsed().is_ok_and(|age| age >= poll);
                if settled {
                    return Ok(newest);
                }
                std::thread::sleep(poll);
                let again = std::fs::metadata(&newest.path).map(|m| m.len()).ok();
                if again == Some(newest.len) {
                    return Ok(newest);
                }
            } else {
                std::thread::sleep(poll);
            }
            if Instant::now() > deadline {
                return Err(HwError::NotReady {
                    device: Device::Camera,
                    detail: format!(
                        "no complete .ply or .pcd scene in {} within {:.1} s",
                        self.config.folder.display(),
                        self.config.timeout_s
                    ),
                });
            }
        }
    }
}

impl Camera for FolderCamera {
    /// Reads the newest complete scene in the folder (blocking until there is
    /// one): a new file written by the capture tool is the next capture.
    fn capture(&self) -> Result<PointCloud, HwError> {
        let scene = self.newest_scene()?;
        let cloud = read_cloud(&scene.path).map_err(|e| HwError::Communication {
            device: Device::Camera,
            detail: e.to_string(),
        })?;
        let s = self.config.scale_to_m as f32;
        let points_in_camera_m = cloud
            .points_m
            .iter()
            .map(|p| Point3::new(p.x * s, p.y * s, p.z * s))
            .collect();
        *self.last.lock() = Some(scene);
        Ok(PointCloud {
            stamp_s: self.clock.now_s(),
            points_in_camera_m,
            colours: cloud.colours,
            board_from_camera: self.board_from_camera,
        })
    }
}
