//! Honest sensors: the GelSight imprint follows the contact's geometry, the
//! tactile noise is fresh, the arm's wrench read-back and tracking carry the
//! spec's errors and lag, the camera's true mount is off the nominal one, and
//! no frame carries ground truth unless the oracle was chosen.
//!
//! Run with `cargo test -p cablebt-sim --release --test sensors -- --nocapture`.
#![allow(clippy::expect_used, clippy::unwrap_used)] // test helpers outside #[test] fns

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector2, Vector3};

use cablebt_core::frames::board_from_camera_nominal;
use cablebt_core::spec;
use cablebt_hw::Wrench;
use cablebt_sim::physics::arm::ArmModel;
use cablebt_sim::scenario::{Stream, reference_task, stream};
use cablebt_sim::sensors::gelsight::{GelSight, GelSightModel, HEIGHT, WIDTH, pixel_to_pad};
use cablebt_sim::{PadContact, PadContactPoint, PadElementShape, Scenario, SimCell};

/// A sensor that shows the imprint alone: no noise, no jitter, no drift,
/// invisible markers.
fn imprint_only() -> GelSight {
    GelSight::with_model(
        1,
        GelSightModel {
            pixel_noise_sigma: 0.0,
            marker_jitter_sigma_px: 0.0,
            lighting_drift_fraction: 0.0,
            marker_darkness: 1.0,
            ..GelSightModel::default()
        },
    )
}

/// A straight cable along `axis` through the pad's centre, pressed over
/// `length_m` with `force_n`: elements every 0.5 mm as the physics samples the
/// pinched centreline.
fn cable_press(length_m: f64, force_n: f64, axis: Vector2<f64>) -> PadContact {
    let spacing = 0.0005;
    let n = (length_m / spacing).round() as usize;
    PadContact {
        points: (0..n)
            .map(|i| PadContactPoint {
                position_in_pad_m: axis * ((i as f64 + 0.5) * spacing - 0.5 * length_m),
                normal_force_n: force_n / n as f64,
                traction_n: Vector2::zeros(),
                shape: PadElementShape::Line {
                    axis_in_pad: axis,
                    half_length_m: 0.5 * spacing,
                    max_half_width_m: 0.5
                        * spec::cable::DIAMETER_M
                        * spec::sim_model::GEL_IMPRINT_MAX_WIDTH_OVER_CABLE_DIAMETER,
                },
            })
            .collect(),
    }
}

/// The pad points (m) where the frame is brighter than the gel (the imprint).
fn imprint_points(gelsight: &GelSight, rgb: &[u8]) -> Vec<Vector2<f64>> {
    let bg = gelsight.background();
    let mut out = Vec::new();
    for row in 0..HEIGHT {
        for col in 0..WIDTH {
            let i = (row * WIDTH + col) * 3;
            let delta: i32 = (0..3)
                .map(|c| i32::from(rgb[i + c]) - i32::from(bg[i + c]))
                .sum();
            // Half the tint summed over the channels.
            if delta > 60 {
                out.push(pixel_to_pad(&Vector2::new(col as f64, row as f64)));
            }
        }
    }
    out
}

/// Extent of `points` along `axis` and across it, m (pixel to pixel, plus one
/// pixel).
fn extents_m(points: &[Vector2<f64>], axis: Vector2<f64>) -> (f64, f64) {
    let perp = Vector2::new(-axis.y, axis.x);
    let span = |dir: Vector2<f64>| {
        let (lo, hi) = points.iter().fold((f64::MAX, f64::MIN), |(lo, hi), p| {
            (lo.min(p.dot(&dir)), hi.max(p.dot(&dir)))
        });
        hi - lo + spec::tactile::M_PER_PX
    };
    (span(axis), span(perp))
}

#[test]
fn a_14_mm_cable_press_leaves_a_14_mm_strip_whose_width_grows_with_force() {
    let mut gelsight = imprint_only();
    let axis = Vector2::new(0.3f64.cos(), 0.3f64.sin());
    let k = gelsight.model().imprint_area_per_newton_m2;
    let mut widths = Vec::new();
    for force_n in [10.0, 40.0] {
        let (rgb, truth) = gelsight.render(&cable_press(0.014, force_n, axis), 0.0);
        let points = imprint_points(&gelsight, &rgb);
        let (length_m, width_m) = extents_m(&points, axis);
        let expected_width_m = k * force_n / 0.014;
        println!(
            "14 mm press at {force_n} N: strip {:.2} mm long, {:.2} mm wide (k F / L = {:.2} mm), \
             area {:.2} mm^2, angle {:.3} rad",
            length_m * 1e3,
            width_m * 1e3,
            expected_width_m * 1e3,
            truth.contact_area_m2 * 1e6,
            truth.contact_angle_rad
        );
        // The strip's straight part is the 14 mm; its round ends add a width.
        assert!(
            (length_m - 0.014 - width_m).abs() < 0.0008,
            "strip {length_m} m long, {width_m} m wide"
        );
        assert!(
            (width_m - expected_width_m).abs() < 0.25 * expected_width_m + 0.0002,
            "strip {width_m} m wide against {expected_width_m} m"
        );
        assert!((truth.contact_angle_rad - 0.3).abs() < 1e-6);
        widths.push(width_m);
    }
    assert!(
        widths[1] > 3.0 * widths[0],
        "width {widths:?} did not grow with force"
    );
}

#[test]
fn a_short_press_leaves_a_short_blob() {
    let mut gelsight = imprint_only();
    let (rgb, truth) = gelsight.render(&cable_press(0.002, 20.0, Vector2::x()), 0.0);
    let points = imprint_points(&gelsight, &rgb);
    let (length_m, width_m) = extents_m(&points, Vector2::x());
    println!(
        "2 mm press at 20 N: blob {:.2} x {:.2} mm, area {:.2} mm^2",
        length_m * 1e3,
        width_m * 1e3,
        truth.contact_area_m2 * 1e6
    );
    // Short (the 14 mm strips above are 7 to 30 times longer than wide).
    assert!(length_m < 0.008, "blob {length_m} m long");
    assert!(length_m / width_m < 2.0, "blob {length_m} x {width_m} m");
    // At most the widest imprint a cable leaves.
    assert!(
        width_m
            <= spec::cable::DIAMETER_M * spec::sim_model::GEL_IMPRINT_MAX_WIDTH_OVER_CABLE_DIAMETER
                + 2.0 * spec::tactile::M_PER_PX
    );
}

#[test]
fn a_dense_patch_leaves_a_wide_rectangle() {
    let mut gelsight = imprint_only();
    // A 12 x 8 mm face (the overmould's side) in 0.5 mm cells, turned 0.2 rad.
    let axis = Vector2::new(0.2f64.cos(), 0.2f64.sin());
    let perp = Vector2::new(-axis.y, axis.x);
    let (nx, ny, cell) = (24, 16, 0.0005);
    let centre = Vector2::new(0.001, -0.0005);
    let points: Vec<PadContactPoint> = (0..nx * ny)
        .map(|i| {
            let (ix, iy) = ((i % nx) as f64, (i / nx) as f64);
            PadContactPoint {
                position_in_pad_m: centre
                    + axis * ((ix + 0.5) * cell - 0.006)
                    + perp * ((iy + 0.5) * cell - 0.004),
                normal_force_n: 20.0 / (nx * ny) as f64,
                traction_n: Vector2::zeros(),
                shape: PadElementShape::Patch {
                    axis_in_pad: axis,
                    half_size_m: Vector2::repeat(0.5 * cell),
                },
            }
        })
        .collect();
    let (rgb, truth) = gelsight.render(&PadContact { points }, 0.0);
    let covered = imprint_points(&gelsight, &rgb);
    let (length_m, width_m) = extents_m(&covered, axis);
    let fill = covered.len() as f64 * spec::tactile::M_PER_PX.powi(2) / (length_m * width_m);
    println!(
        "12 x 8 mm patch at 20 N: imprint {:.2} x {:.2} mm, {:.0} % of its box filled, \
         area {:.1} mm^2, angle {:.3} rad",
        length_m * 1e3,
        width_m * 1e3,
        fill * 100.0,
        truth.contact_area_m2 * 1e6,
        truth.contact_angle_rad
    );
    assert!((length_m - 0.012).abs() < 0.0004 && (width_m - 0.008).abs() < 0.0004);
    assert!(fill > 0.95, "the rectangle is not filled: {fill}");
    assert!((truth.contact_area_m2 - 96e-6).abs() < 3e-6);
    assert!((truth.contact_angle_rad - 0.2).abs() < 1e-6);
}

/// Pixels at least 1.5 mm from every marker's rest position (clear of their
/// jitter and rims).
fn gel_pixels_between_markers(gelsight: &GelSight) -> Vec<usize> {
    let rest = gelsight.marker_rest_positions_m().to_vec();
    (0..WIDTH * HEIGHT)
        .filter(|i| {
            let p = pixel_to_pad(&Vector2::new((i % WIDTH) as f64, (i / WIDTH) as f64));
            rest.iter().all(|r| (p - r).norm() > 0.0009)
        })
        .collect()
}

#[test]
fn pixel_noise_is_fresh_each_frame_with_sigma_3() {
    let mut gelsight = GelSight::new(42);
    let reference = gelsight.reference_frame();
    let pixels = gel_pixels_between_markers(&gelsight);
    let noise_of = |rgb: &[u8]| -> Vec<f64> {
        pixels
            .iter()
            .flat_map(|&i| (0..3).map(move |c| i * 3 + c))
            .map(|j| f64::from(rgb[j]) - f64::from(reference[j]))
            .collect()
    };
    let frames: Vec<Vec<f64>> = (0..4)
        .map(|_| noise_of(&gelsight.render(&PadContact::default(), 0.0).0))
        .collect();
    let n = frames[0].len() as f64;
    let sigma: Vec<f64> = frames
        .iter()
        .map(|f| (f.iter().map(|v| v * v).sum::<f64>() / n).sqrt())
        .collect();
    let corr = |a: &[f64], b: &[f64]| {
        a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>()
            / (a.iter().map(|x| x * x).sum::<f64>() * b.iter().map(|y| y * y).sum::<f64>()).sqrt()
    };
    // Also against the next frame shifted by up to a row: a frame's noise is
    // not another's moved.
    let shift = |a: &[f64], b: &[f64], k: usize| corr(&a[k..], &b[..b.len() - k]);
    let c01 = corr(&frames[0], &frames[1]);
    let worst_shift = (1..=64)
        .map(|k| shift(&frames[0], &frames[1], k).abs())
        .fold(0.0, f64::max);
    println!(
        "pixel noise sigma per frame {:?} grey levels; frame-to-frame correlation {c01:.4}, \
         largest over shifts of 1..64 values {worst_shift:.4}",
        sigma
            .iter()
            .map(|s| (s * 100.0).round() / 100.0)
            .collect::<Vec<_>>()
    );
    for s in &sigma {
        assert!((s - 3.0).abs() < 0.15, "sigma {s}");
    }
    assert!(frames[0] != frames[1] && frames[1] != frames[2]);
    assert!(c01.abs() < 0.02 && worst_shift < 0.02);
}

#[test]
fn marker_jitter_and_lighting_drift_have_the_specs_size() {
    let mut gelsight = GelSight::new(7);
    let rest: Vec<Vector2<f64>> = gelsight
        .marker_rest_positions_m()
        .iter()
        .map(cablebt_sim::sensors::gelsight::pad_to_pixel)
        .collect();
    let mut sum2 = 0.0;
    let mut count = 0.0;
    for _ in 0..50 {
        gelsight.render(&PadContact::default(), 0.0);
        for (m, r) in gelsight.marker_positions_px().iter().zip(&rest) {
            sum2 += (m - r).norm_squared();
            count += 2.0;
        }
    }
    let jitter = (sum2 / count).sqrt();
    let mut worst: f64 = 0.0;
    let mut at_60: [f64; 3] = [1.0; 3];
    for step in 0..=600 {
        let gain = gelsight.lighting_gain(step as f64);
        worst = gain.iter().fold(worst, |w, g| w.max((g - 1.0).abs()));
        if step == 60 {
            at_60 = gain;
        }
    }
    println!(
        "marker jitter {jitter:.3} px; lighting gain at 0 s {:?}, at 60 s {at_60:.3?}, \
         largest drift over 600 s {:.2} %",
        gelsight.lighting_gain(0.0),
        worst * 100.0
    );
    assert!((jitter - 0.3).abs() < 0.03);
    assert_eq!(gelsight.lighting_gain(0.0), [1.0; 3]);
    assert!(worst <= spec::tactile::LIGHTING_DRIFT_FRACTION + 1e-12 && worst > 0.01);
}

fn arm(seed: u64) -> ArmModel {
    let tcp = Isometry3::from_parts(
        Translation3::new(0.3, 0.2, 0.2),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    );
    ArmModel::new(
        tcp,
        stream(seed, Stream::Arm),
        stream(seed, Stream::ArmWrench),
    )
}

#[test]
fn wrench_read_back_has_the_specs_bias_noise_and_low_pass() {
    let dt = 0.001;
    let truth = Wrench {
        force_n: Vector3::new(0.0, 0.0, 5.0),
        torque_nm: Vector3::zeros(),
    };
    // Bias over seeds (the mean reading over 1 s less the truth).
    let (mut bias_f2, mut bias_t2, mut noise_f2, mut noise_t2, mut count) =
        (0.0, 0.0, 0.0, 0.0, 0.0);
    for seed in 0..60 {
        let mut a = arm(seed);
        let mut readings = Vec::new();
        for _ in 0..1000 {
            a.step(dt, truth);
            readings.push(a.measured_wrench_in_board());
        }
        let n = readings.len() as f64;
        let mean_f = readings.iter().map(|w| w.force_n).sum::<Vector3<f64>>() / n;
        let mean_t = readings.iter().map(|w| w.torque_nm).sum::<Vector3<f64>>() / n;
        bias_f2 += (mean_f - truth.force_n).norm_squared() / 3.0;
        bias_t2 += mean_t.norm_squared() / 3.0;
        noise_f2 += readings
            .iter()
            .map(|w| (w.force_n - mean_f).norm_squared() / 3.0)
            .sum::<f64>()
            / n;
        noise_t2 += readings
            .iter()
            .map(|w| (w.torque_nm - mean_t).norm_squared() / 3.0)
            .sum::<f64>()
            / n;
        count += 1.0;
        // The physics keeps the true wrench.
        assert_eq!(a.wrench_in_board, truth);
    }
    let (bias_f, bias_t) = ((bias_f2 / count).sqrt(), (bias_t2 / count).sqrt());
    let (noise_f, noise_t) = ((noise_f2 / count).sqrt(), (noise_t2 / count).sqrt());
    // The low-pass: a 10 N step in the true force, read without noise terms
    // by averaging 200 seeds' readings.
    let mut rise = vec![0.0; 10];
    for seed in 0..200 {
        let mut a = arm(1000 + seed);
        for _ in 0..50 {
            a.step(dt, Wrench::default());
        }
        let before = a.measured_wrench_in_board().force_n.z;
        let step = Wrench {
            force_n: Vector3::new(0.0, 0.0, 10.0),
            torque_nm: Vector3::zeros(),
        };
        for r in rise.iter_mut() {
            a.step(dt, step);
            *r += (a.measured_wrench_in_board().force_n.z - before) / 10.0 / 200.0;
        }
    }
    println!(
        "wrench read-back over 60 trials: bias {bias_f:.2} N, {bias_t:.3} N m (sigma per axis); \
         noise {noise_f:.2} N, {noise_t:.3} N m; step response (fraction of a 10 N step) \
         after 1..5 ms {:.2?}",
        &rise[..5]
    );
    assert!((bias_f - 1.0).abs() < 0.25, "force bias {bias_f}");
    assert!((bias_t - 0.05).abs() < 0.0125, "torque bias {bias_t}");
    assert!((noise_f - 0.5).abs() < 0.05, "force noise {noise_f}");
    assert!((noise_t - 0.02).abs() < 0.002, "torque noise {noise_t}");
    // First order at 100 Hz: 1 - exp(-t / 1.6 ms) sampled at 1 kHz.
    assert!(rise[0] > 0.25 && rise[0] < 0.55, "{rise:?}");
    assert!(rise[1] > 0.55 && rise[1] < 0.8, "{rise:?}");
    assert!(rise[9] > 0.97, "{rise:?}");
}

#[test]
fn the_arm_lags_a_ramp_by_8_ms_and_meets_a_step_without_overshoot() {
    let dt = 0.001;
    let mut lags = Vec::new();
    for speed in [0.02, 0.05, 0.10] {
        let mut a = arm(3);
        let start = a.tcp_in_board;
        let mut last_v: f64 = 0.0;
        let mut peak_accel: f64 = 0.0;
        let mut lag_s = 0.0;
        for k in 1..=300 {
            let t = k as f64 * dt;
            let target = Translation3::new(speed * t, 0.0, 0.0) * start;
            a.stream(target);
            a.step(dt, Wrench::default());
            let v = a.twist_in_board.linear_m_per_s.x;
            peak_accel = peak_accel.max((v - last_v).abs() / dt);
            last_v = v;
            let behind = target.translation.x - a.tcp_in_board.translation.x;
            lag_s = behind / speed;
        }
        println!(
            "ramp at {speed} m/s: steady lag {:.2} ms, peak acceleration {peak_accel:.1} m/s^2",
            lag_s * 1e3
        );
        assert!(
            (lag_s - spec::noise::ARM_TRACKING_LAG_S).abs() < 0.0015,
            "lag {lag_s}"
        );
        assert!(peak_accel <= spec::sim_model::ARM_MAX_LINEAR_ACCELERATION_M_PER_S2 * (1.0 + 1e-9));
        lags.push(lag_s);
    }
    // A 5 mm step: reached without overshoot.
    let mut a = arm(4);
    let start = a.tcp_in_board;
    let target = Translation3::new(0.005, 0.0, 0.0) * start;
    a.stream(target);
    let (mut peak, mut t63) = (f64::MIN, None);
    for k in 1..=300 {
        a.step(dt, Wrench::default());
        let x = a.tcp_in_board.translation.x - start.translation.x;
        peak = peak.max(x);
        if t63.is_none() && x >= 0.63 * 0.005 {
            t63 = Some(k as f64 * dt);
        }
    }
    println!(
        "5 mm step: 63 % after {:.0} ms, overshoot {:.4} mm",
        t63.unwrap_or(f64::NAN) * 1e3,
        (peak - 0.005) * 1e3
    );
    assert!(peak - 0.005 < 1e-5, "overshoot {} m", peak - 0.005);
    assert!(t63.is_some_and(|t| t < 0.06));
}

#[test]
fn the_cameras_true_mount_is_off_the_nominal_by_the_specs_spread() {
    let task = reference_task();
    let nominal = board_from_camera_nominal();
    let (mut mt2, mut mr2, mut ct2, mut cr2, mut n) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for seed in 0..150 {
        let s = Scenario::draw(&task, seed);
        let mount = s.board_from_camera_true * nominal.inverse();
        let calib = s.board_from_camera_calibrated * s.board_from_camera_true.inverse();
        mt2 += mount.translation.vector.norm_squared() / 3.0;
        mr2 += mount.rotation.scaled_axis().norm_squared() / 3.0;
        ct2 += calib.translation.vector.norm_squared() / 3.0;
        cr2 += calib.rotation.scaled_axis().norm_squared() / 3.0;
        n += 1.0;
    }
    let (mt, mr, ct, cr) = (
        (mt2 / n).sqrt(),
        (mr2 / n).sqrt().to_degrees(),
        (ct2 / n).sqrt(),
        (cr2 / n).sqrt().to_degrees(),
    );
    println!(
        "over 150 seeds: true mount vs nominal {:.2} mm, {mr:.3} deg; calibrated vs true \
         {:.2} mm, {cr:.3} deg (sigma per axis)",
        mt * 1e3,
        ct * 1e3
    );
    assert!((mt - 0.002).abs() < 0.0003 && (mr - 0.5).abs() < 0.075);
    assert!((ct - 0.0015).abs() < 0.00025 && (cr - 0.3).abs() < 0.045);
}

#[test]
fn a_perception_mode_frame_carries_no_ground_truth() {
    let cell = SimCell::new(Scenario::draw(&reference_task(), 3));
    let rig = cell.rig_without_touch();
    rig.clock.advance_to(0.2).expect("advance");
    let frame = rig.tactile.latest_frame().expect("frame").expect("a frame");
    assert!(frame.ground_truth.is_none());
    assert!(rig.touch.tactile_state(0.2).is_err());
    let sensor = cell.tactile_sensor();
    let frame = sensor.latest_frame().expect("frame").expect("a frame");
    assert!(frame.ground_truth.is_none());
    // Only the oracle, chosen by name, brings the truth.
    let oracle = cell.rig_with_ground_truth_touch();
    rig.clock.advance_to(0.3).expect("advance");
    let frame = oracle
        .tactile
        .latest_frame()
        .expect("frame")
        .expect("a frame");
    let touch = oracle.touch.tactile_state(0.3).expect("oracle touch");
    println!(
        "perception-mode frame: no ground truth; oracle frame seq {} truth {:?}, touch age {:.3} s",
        frame.seq,
        frame.ground_truth.map(|g| g.contact),
        touch.age_s
    );
    assert!(frame.ground_truth.is_some());
}

/// CPU time of one GelSight frame (no contact, a 14 mm cable at 40 N, a
/// 12 x 8 mm patch): `cargo test -p cablebt-sim --release --test sensors
/// gelsight_frame_cost -- --ignored --nocapture`.
#[test]
#[ignore]
fn gelsight_frame_cost() {
    let mut gelsight = GelSight::new(1);
    let cable = cable_press(0.014, 40.0, Vector2::new(0.3f64.cos(), 0.3f64.sin()));
    let patch = PadContact {
        points: (0..24 * 16)
            .map(|i| PadContactPoint {
                position_in_pad_m: Vector2::new(
                    ((i % 24) as f64 + 0.5) * 0.0005 - 0.006,
                    ((i / 24) as f64 + 0.5) * 0.0005 - 0.004,
                ),
                normal_force_n: 20.0 / 384.0,
                traction_n: Vector2::zeros(),
                shape: PadElementShape::Patch {
                    axis_in_pad: Vector2::x(),
                    half_size_m: Vector2::repeat(0.00025),
                },
            })
            .collect(),
    };
    for (name, contact) in [
        ("no contact", PadContact::default()),
        ("14 mm cable", cable),
        ("patch", patch),
    ] {
        let frames = 300;
        let t0 = cablebt_sim::bench::thread_cpu_s().unwrap_or(0.0);
        for k in 0..frames {
            gelsight.render(&contact, k as f64 / 60.0);
        }
        let per_frame = (cablebt_sim::bench::thread_cpu_s().unwrap_or(0.0) - t0) / frames as f64;
        println!("GelSight frame, {name}: {:.3} ms CPU", per_frame * 1e3);
    }
}
