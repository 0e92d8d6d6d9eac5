//! `view_frames` and calibration files.

use nalgebra::Vector2;

use cablebt_sim::sensors::gelsight::GelSight;
use cablebt_tactile::{Calibration, RgbImage, frame_paths, view_frames};
use cablebt_tactile_bench::CableLoad;

use crate::harness::{calibration, temp_dir};

#[test]
fn view_draws_and_reports_a_folder_of_frames() {
    let dir = temp_dir("view");
    let frames_dir = dir.join("frames");
    std::fs::create_dir_all(&frames_dir).expect("frames dir");
    let mut gelsight = GelSight::new(31);
    let reference = RgbImage::new(320, 240, gelsight.reference_frame()).expect("reference");
    let reference_path = dir.join("reference.png");
    reference.write(&reference_path).expect("write reference");
    let mut truths = Vec::new();
    for k in 0..4 {
        let load = CableLoad {
            center_m: Vector2::new(0.001, -0.0015),
            angle_rad: 0.4,
            length_m: 0.006,
            normal_force_n: 10.0 + 10.0 * k as f64,
            shear_n: Vector2::new(2.0, -1.0) * (k as f64 / 3.0),
            torque_nm: 0.01 * k as f64,
        };
        let (rgb, truth) = gelsight.render(&load.pad_contact(), 0.0);
        RgbImage::new(320, 240, rgb)
            .expect("frame")
            .write(&frames_dir.join(format!("frame_{k:03}.png")))
            .expect("write frame");
        truths.push(truth);
    }
    let paths = frame_paths(&frames_dir).expect("frame paths");
    assert_eq!(paths.len(), 4);
    let out = dir.join("out");
    let states = view_frames(&paths, Some(&reference_path), calibration(), &out).expect("view");
    assert_eq!(states.len(), 4);
    for (state, truth) in states.iter().zip(&truths) {
        assert!(state.contact);
        let center = Vector2::new(state.contact_center_mm[0], state.contact_center_mm[1]) * 1e-3;
        assert!(
            (center - truth.contact_center_m).norm() < 0.5e-3,
            "{state:?}"
        );
        assert!((state.contact_angle_rad - truth.contact_angle_rad).abs() < 3f64.to_radians());
        assert!(
            (state.normal_force_n - truth.normal_force_n).abs() < 8.0,
            "{state:?}"
        );
        assert_eq!(state.markers_tracked, 63);
    }
    let json = serde_json::to_value(&states[3]).expect("json");
    for key in [
        "contact",
        "contact_center_mm",
        "contact_angle_rad",
        "contact_area_mm2",
        "normal_force_n",
        "shear_n",
        "torque_nm",
        "markers_tracked",
    ] {
        assert!(json.get(key).is_some(), "JSON lacks {key}: {json}");
    }
    for k in 0..4 {
        let drawn = out.join(format!("frame_{k:03}.png"));
        let image = opencv::imgcodecs::imread(
            drawn.to_str().expect("utf-8"),
            opencv::imgcodecs::IMREAD_COLOR,
        )
        .expect("read drawn view");
        use opencv::prelude::*;
        assert_eq!((image.cols(), image.rows()), (640, 480), "view {drawn:?}");
    }
    // One frame, one output file.
    let single = dir.join("single.png");
    let states =
        view_frames(&paths[..1], Some(&reference_path), calibration(), &single).expect("view one");
    assert_eq!(states.len(), 1);
    assert!(single.is_file());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn calibration_file_round_trips() {
    let dir = temp_dir("calibration");
    let path = dir.join("gelsight.json");
    calibration().save(&path).expect("save");
    let loaded = Calibration::load(&path).expect("load");
    assert_eq!(loaded.reference, calibration().reference);
    // JSON keeps floats to within an ulp.
    let (a, b) = (loaded.params.scales, calibration().params.scales);
    for (x, y) in [
        (a.normal_offset_n, b.normal_offset_n),
        (a.normal_n_per_area_m2, b.normal_n_per_area_m2),
        (a.normal_n_per_spread_m, b.normal_n_per_spread_m),
        (a.shear_n_per_shift_m, b.shear_n_per_shift_m),
        (a.torque_nm_per_twist_m, b.torque_nm_per_twist_m),
    ] {
        assert!((x - y).abs() <= 1e-12 * y.abs().max(1.0), "{a:?} != {b:?}");
    }
    assert_eq!(
        loaded.params.segmentation,
        calibration().params.segmentation
    );
    assert_eq!(loaded.params.reference_png, "gelsight.reference.png");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn calibration_fit_is_tight_on_its_own_loads() {
    let fit = calibration().params.fit;
    eprintln!(
        "calibration fit: {fit:?}, field {:?}",
        calibration().params.field
    );
    assert!(fit.samples >= 150, "{fit:?}");
    // Normal: 1.5 N since the normal force comes from the pressed area alone
    // on widening imprints (0.85 N when the marker spreading was fitted in
    // too, at 6 times the frame-to-frame noise: tactile README, Calibration).
    assert!(
        fit.normal_rms_n < 1.5 && fit.shear_rms_n < 0.5 && fit.torque_rms_nm < 0.005,
        "{fit:?}"
    );
}
