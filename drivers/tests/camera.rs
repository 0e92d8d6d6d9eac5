//! The folder camera picking the newest complete scene, in metres (the
//! formats Open3D and the Kinect SDK write are tested in `cablebt-cloud`).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;
use std::sync::Arc;

use cablebt_drivers::WallClock;
use cablebt_drivers::camera::{FolderCamera, FolderCameraConfig};
use cablebt_hw::{Camera, ErrorKind};

const POINTS: [([f32; 3], [u8; 3]); 3] = [
    ([0.1, -0.2, 0.85], [40, 90, 220]),
    ([0.0, 0.0, 0.80], [240, 240, 240]),
    ([-0.3, 0.25, 0.9], [215, 40, 40]),
];

/// A PLY of `n` points in millimetres (as the Kinect SDK writes them), the
/// first three `POINTS` and then points 1 m out.
fn millimetre_ply(n: usize) -> Vec<u8> {
    let mut cloud = cablebt_cloud::Cloud::with_capacity(n);
    for k in 0..n {
        let (p, c) = POINTS
            .get(k)
            .copied()
            .unwrap_or(([0.001, 0.002, 0.8], [9, 9, 9]));
        cloud.points_m.push(nalgebra::Point3::new(
            p[0] * 1000.0,
            p[1] * 1000.0,
            p[2] * 1000.0,
        ));
        cloud.colours.push(c);
    }
    cablebt_cloud::encode_ply(&cloud, Some("millimetres"))
}

fn scene_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("cablebt-scenes-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn the_folder_camera_reads_the_newest_scene_in_metres() {
    let dir = scene_dir("newest");
    let config = FolderCameraConfig {
        scale_to_m: 0.001,
        poll_interval_s: 0.01,
        timeout_s: 0.2,
        ..FolderCameraConfig::at(&dir)
    };
    let camera = FolderCamera::new(config, Arc::new(WallClock::new())).unwrap();
    let err = camera.capture().unwrap_err();
    println!("empty folder: {err}");
    assert_eq!(err.kind(), ErrorKind::NotReady);

    std::fs::write(dir.join("scene-001.ply"), millimetre_ply(3)).unwrap();
    let first = camera.capture().unwrap();
    assert_eq!(first.points_in_camera_m.len(), 3);
    assert!((first.points_in_camera_m[0].z - 0.85).abs() < 1e-6);
    assert_eq!(
        first.board_from_camera,
        cablebt_core::frames::board_from_camera_nominal()
    );
    std::thread::sleep(std::time::Duration::from_millis(20));
    // A newer scene with one point more.
    std::fs::write(dir.join("scene-002.ply"), millimetre_ply(4)).unwrap();
    let second = camera.capture().unwrap();
    assert_eq!(second.points_in_camera_m.len(), 4);
    assert!(camera.last_scene().unwrap().path.ends_with("scene-002.ply"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_missing_folder_is_refused_naming_the_setting() {
    let err = FolderCamera::new(
        FolderCameraConfig::at("/no/such/scene/folder"),
        Arc::new(WallClock::new()),
    )
    .unwrap_err();
    assert!(err.to_string().contains("camera.folder"), "{err}");
}
