//! Coloured point clouds as PLY files, and the `scene.json` beside them.
//!
//! The writer emits `binary_little_endian 1.0` with one element `vertex` of
//! `float x, y, z` (metres, camera frame C) and `uchar red, green, blue`. The
//! reader takes what common tools write: ascii or binary little-endian, the
//! vertex element first, x/y/z as float or double, the colour as uchar (other
//! vertex properties of fixed size are skipped; list properties are refused).
//!
//! `scene.json` holds the calibrated camera pose and the names of the two
//! clouds: `{"board_from_camera": [[4 x 4, row-major]], "empty": "empty.ply",
//! "goal": "goal.ply"}`.

use std::io::{BufRead, BufReader, Read, Write};
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Matrix3, Matrix4, Point3, Rotation3, Translation3, UnitQuaternion};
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
    /// The file is not a PLY this reader takes, or a scene file is malformed.
    #[error("{}: {problem}", path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        problem: String,
    },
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
        }
    }
}

/// Points and their colours, in the camera frame.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ColouredPoints {
    /// Positions, m.
    pub points_m: Vec<Point3<f32>>,
    /// sRGB colours, same order.
    pub colours: Vec<[u8; 3]>,
}

impl From<&PointCloud> for ColouredPoints {
    fn from(cloud: &PointCloud) -> Self {
        Self {
            points_m: cloud.points_in_camera_m.clone(),
            colours: cloud.colours.clone(),
        }
    }
}

/// Writes points as a binary little-endian PLY.
pub fn write_ply(path: &Path, points: &ColouredPoints) -> Result<(), PlyError> {
    let io = |source| PlyError::Io {
        path: path.to_owned(),
        source,
    };
    let n = points.points_m.len().min(points.colours.len());
    let mut bytes = Vec::with_capacity(200 + n * 15);
    let header = format!(
        "ply\nformat binary_little_endian 1.0\ncomment cablebt simulated Azure Kinect, metres, camera frame\n\
         element vertex {n}\nproperty float x\nproperty float y\nproperty float z\n\
         property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n"
    );
    bytes.extend_from_slice(header.as_bytes());
    for (p, c) in points.points_m.iter().zip(&points.colours) {
        for v in [p.x, p.y, p.z] {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        bytes.extend_from_slice(c);
    }
    let mut file = std::fs::File::create(path).map_err(io)?;
    file.write_all(&bytes).map_err(io)
}

/// Property types of fixed size.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Option<Self> {
        Some(match name {
            "char" | "int8" => Self::I8,
            "uchar" | "uint8" => Self::U8,
            "short" | "int16" => Self::I16,
            "ushort" | "uint16" => Self::U16,
            "int" | "int32" => Self::I32,
            "uint" | "uint32" => Self::U32,
            "float" | "float32" => Self::F32,
            "double" | "float64" => Self::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Self::I8 | Self::U8 => 1,
            Self::I16 | Self::U16 => 2,
            Self::I32 | Self::U32 | Self::F32 => 4,
            Self::F64 => 8,
        }
    }

    fn read_le(self, b: &[u8]) -> f64 {
        let a = |n: usize| -> [u8; 8] {
            let mut out = [0u8; 8];
            out[..n].copy_from_slice(&b[..n]);
            out
        };
        match self {
            Self::I8 => f64::from(b[0] as i8),
            Self::U8 => f64::from(b[0]),
            Self::I16 => f64::from(i16::from_le_bytes([b[0], b[1]])),
            Self::U16 => f64::from(u16::from_le_bytes([b[0], b[1]])),
            Self::I32 => f64::from(i32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            Self::U32 => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            Self::F32 => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            Self::F64 => f64::from_le_bytes(a(8)),
        }
    }
}

/// Reads a PLY written by [`write_ply`] or a common tool.
pub fn read_ply(path: &Path) -> Result<ColouredPoints, PlyError> {
    let io = |source| PlyError::Io {
        path: path.to_owned(),
        source,
    };
    let bad = |problem: String| PlyError::Format {
        path: path.to_owned(),
        problem,
    };
    let file = std::fs::File::open(path).map_err(io)?;
    let mut reader = BufReader::new(file);
    let mut line = String::new();
    let mut next_line = |reader: &mut BufReader<std::fs::File>| -> Result<String, PlyError> {
        line.clear();
        let n = reader.read_line(&mut line).map_err(io)?;
        if n == 0 {
            return Err(bad("the header ends before end_header".into()));
        }
        Ok(line.trim_end().to_owned())
    };
    if next_line(&mut reader)? != "ply" {
        return Err(bad("not a PLY file (no `ply` magic)".into()));
    }
    let mut binary = None;
    let mut vertex_count = None;
    let mut props: Vec<(String, Scalar)> = Vec::new();
    let mut in_vertex = false;
    let mut seen_element = false;
    loop {
        let l = next_line(&mut reader)?;
        let words: Vec<&str> = l.split_whitespace().collect();
        match words.as_slice() {
            ["end_header"] => break,
            ["format", "ascii", _] => binary = Some(false),
            ["format", "binary_little_endian", _] => binary = Some(true),
            ["format", other, _] => return Err(bad(format!("unsupported format {other}"))),
            ["comment", ..] | ["obj_info", ..] | [] => {}
            ["element", name, count] => {
                if !seen_element && *name != "vertex" {
                    return Err(bad("the vertex element must come first".into()));
                }
                in_vertex = *name == "vertex";
                seen_element = true;
                if in_vertex {
                    vertex_count = Some(
                        count
                            .parse::<usize>()
                            .map_err(|_| bad(format!("bad vertex count {count}")))?,
                    );
                }
            }
            ["property", "list", ..] if in_vertex => {
                return Err(bad("list properties in vertex are not supported".into()));
            }
            ["property", ty, name] if in_vertex => {
                let scalar =
                    Scalar::parse(ty).ok_or_else(|| bad(format!("unknown property type {ty}")))?;
                props.push(((*name).to_owned(), scalar));
            }
            ["property", ..] => {}
            _ => return Err(bad(format!("unexpected header line {l:?}"))),
        }
    }
    let binary = binary.ok_or_else(|| bad("no format line".into()))?;
    let n = vertex_count.ok_or_else(|| bad("no vertex element".into()))?;
    let index = |name: &str| props.iter().position(|(p, _)| p == name);
    let (Some(ix), Some(iy), Some(iz)) = (index("x"), index("y"), index("z")) else {
        return Err(bad("vertex lacks x, y or z".into()));
    };
    let colour_index = [index("red"), index("green"), index("blue")];
    let mut out = ColouredPoints {
        points_m: Vec::with_capacity(n),
        colours: Vec::with_capacity(n),
    };
    let mut push = |values: &[f64]| {
        // Narrowing to the stored f32 and u8 is the format's own precision.
        out.points_m.push(Point3::new(
            values[ix] as f32,
            values[iy] as f32,
            values[iz] as f32,
        ));
        out.colours
            .push(colour_index.map(|c| c.map_or(255, |i| values[i].clamp(0.0, 255.0) as u8)));
    };
    let mut values = vec![0.0; props.len()];
    if binary {
        let stride: usize = props.iter().map(|(_, s)| s.size()).sum();
        let mut data = vec![0u8; stride * n];
        reader
            .read_exact(&mut data)
            .map_err(|_| bad(format!("fewer than {n} vertices in the body")))?;
        for record in data.chunks_exact(stride) {
            let mut at = 0;
            for (k, (_, s)) in props.iter().enumerate() {
                values[k] = s.read_le(&record[at..]);
                at += s.size();
            }
            push(&values);
        }
    } else {
        for v in 0..n {
            let l = next_line(&mut reader).map_err(|_| bad(format!("only {v} of {n} vertices")))?;
            let mut words = l.split_whitespace();
            for (k, value) in values.iter_mut().enumerate() {
                *value = words
                    .next()
                    .and_then(|w| w.parse::<f64>().ok())
                    .ok_or_else(|| bad(format!("vertex {v}: bad value for {}", props[k].0)))?;
            }
            push(&values);
        }
    }
    Ok(out)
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
    fn binary_round_trip_is_exact() {
        let dir = temp_dir("bin");
        let pts = ColouredPoints {
            points_m: vec![Point3::new(0.1, -0.2, 0.85), Point3::new(1e-3, 2.5, 3.0)],
            colours: vec![[1, 2, 3], [240, 240, 240]],
        };
        let path = dir.join("a.ply");
        write_ply(&path, &pts).unwrap();
        assert_eq!(read_ply(&path).unwrap(), pts);
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn reads_ascii_with_extra_properties() {
        let dir = temp_dir("ascii");
        let path = dir.join("b.ply");
        std::fs::write(
            &path,
            "ply\nformat ascii 1.0\nelement vertex 2\nproperty double x\nproperty double y\n\
             property double z\nproperty float nx\nproperty uchar red\nproperty uchar green\n\
             property uchar blue\nelement face 0\nproperty list uchar int vertex_indices\n\
             end_header\n0 0 1 0.5 10 20 30\n1 2 3 0 40 50 60\n",
        )
        .unwrap();
        let pts = read_ply(&path).unwrap();
        assert_eq!(pts.points_m[1], Point3::new(1.0, 2.0, 3.0));
        assert_eq!(pts.colours, vec![[10, 20, 30], [40, 50, 60]]);
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn truncated_body_is_a_format_error() {
        let dir = temp_dir("trunc");
        let path = dir.join("c.ply");
        std::fs::write(
            &path,
            "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n\
             property float y\nproperty float z\nend_header\n\0\0\0\0",
        )
        .unwrap();
        assert_eq!(read_ply(&path).unwrap_err().kind(), PlyErrorKind::Format);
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
