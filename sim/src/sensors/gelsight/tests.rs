//! Unit tests of the frame synthesis.

use nalgebra::Vector2;

use super::*;
use crate::snapshot::{PadContactPoint, PadElementShape};

/// A cable lying along `angle_rad` through `center_m`: `n` elements over
/// `length_m`, sharing `normal_n` and `shear_n`, with tractions across the
/// cable that make `torque_nm` about the centre.
fn cable_contact(
    center_m: Vector2<f64>,
    angle_rad: f64,
    normal_n: f64,
    shear_n: Vector2<f64>,
    torque_nm: f64,
) -> PadContact {
    let n = 9;
    let length_m = 0.012;
    let axis = Vector2::new(angle_rad.cos(), angle_rad.sin());
    // CCW on screen at +axis is toward -perp where perp = axis turned +90 deg.
    let ccw = Vector2::new(axis.y, -axis.x);
    // Each element stands for one of n equal cells of the length.
    let offsets: Vec<f64> = (0..n)
        .map(|i| ((i as f64 + 0.5) / n as f64 - 0.5) * length_m)
        .collect();
    let sum_s2: f64 = offsets.iter().map(|s| s * s).sum();
    PadContact {
        points: offsets
            .iter()
            .map(|&s| PadContactPoint {
                position_in_pad_m: center_m + axis * s,
                normal_force_n: normal_n / n as f64,
                traction_n: shear_n / n as f64 + ccw * (torque_nm * s / sum_s2),
                shape: PadElementShape::Line {
                    axis_in_pad: axis,
                    half_length_m: 0.5 * length_m / n as f64,
                    max_half_width_m: 0.002,
                },
            })
            .collect(),
    }
}

fn gel_pixels_changed(gelsight: &GelSight, rgb: &[u8]) -> usize {
    rgb.chunks(3)
        .zip(gelsight.background().chunks(3))
        .filter(|(now, bg)| {
            let delta: i32 = now
                .iter()
                .zip(bg.iter())
                .map(|(a, b)| i32::from(*a) - i32::from(*b))
                .sum();
            delta > 60
        })
        .count()
}

/// Marker centres found by a darkness-weighted centroid around each rest
/// position, px.
fn marker_centres_px(gelsight: &GelSight, rgb: &[u8]) -> Vec<Vector2<f64>> {
    gelsight
        .marker_rest_m
        .iter()
        .map(|rest| {
            let c = pad_to_pixel(rest);
            let (mut sw, mut sx, mut sy) = (0.0, 0.0, 0.0);
            for row in (c.y as usize - 14)..=(c.y as usize + 14) {
                for col in (c.x as usize - 14)..=(c.x as usize + 14) {
                    let i = (row * WIDTH + col) * 3;
                    let now: f64 = rgb[i..i + 3].iter().map(|v| f64::from(*v)).sum();
                    let bg: f64 = gelsight.background()[i..i + 3]
                        .iter()
                        .map(|v| f64::from(*v))
                        .sum();
                    let w = (bg - now - 100.0).max(0.0);
                    sw += w;
                    sx += w * col as f64;
                    sy += w * row as f64;
                }
            }
            Vector2::new(sx / sw, sy / sw)
        })
        .collect()
}

fn displacements_px(gelsight: &mut GelSight, contact: &PadContact) -> Vec<Vector2<f64>> {
    let reference = gelsight.reference_frame();
    let rest = marker_centres_px(gelsight, &reference);
    let (rgb, _) = gelsight.render(contact, 0.0);
    let moved = marker_centres_px(gelsight, &rgb);
    moved.iter().zip(&rest).map(|(m, r)| m - r).collect()
}

#[test]
fn contact_area_rises_monotonically_with_normal_force() {
    let mut gelsight = GelSight::new(1);
    let mut last_pixels = 0;
    let mut last_area = 0.0;
    for step in 1..=16 {
        let force_n = 5.0 * step as f64;
        let contact = cable_contact(Vector2::zeros(), 0.3, force_n, Vector2::zeros(), 0.0);
        let (rgb, truth) = gelsight.render(&contact, 0.0);
        let pixels = gel_pixels_changed(&gelsight, &rgb);
        assert!(
            pixels > last_pixels,
            "imprint did not grow from {last_pixels} px at {force_n} N"
        );
        assert!(truth.contact_area_m2 > last_area);
        // Linear in force, plus the strip's two round ends.
        let k = gelsight.model.imprint_area_per_newton_m2;
        let half_width = k * force_n / (2.0 * 0.012);
        let expected = k * force_n + std::f64::consts::PI * half_width * half_width;
        assert!(
            (truth.contact_area_m2 - expected).abs() < 0.05 * expected,
            "area {} m^2 against {expected} m^2 at {force_n} N",
            truth.contact_area_m2
        );
        last_pixels = pixels;
        last_area = truth.contact_area_m2;
    }
}

#[test]
fn mean_marker_shift_follows_shear_direction() {
    let mut gelsight = GelSight::new(2);
    for k in 0..8 {
        let direction_rad = k as f64 * std::f64::consts::PI / 4.0 + 0.2;
        let shear = Vector2::new(direction_rad.cos(), direction_rad.sin()) * 6.0;
        let contact = cable_contact(Vector2::new(0.001, -0.001), -0.4, 20.0, shear, 0.0);
        let mean = displacements_px(&mut gelsight, &contact)
            .iter()
            .sum::<Vector2<f64>>()
            / 63.0;
        let error_rad = (mean.y.atan2(mean.x) - direction_rad + std::f64::consts::PI)
            .rem_euclid(2.0 * std::f64::consts::PI)
            - std::f64::consts::PI;
        assert!(
            error_rad.abs() < 5f64.to_radians(),
            "mean shift {mean:?} is {error_rad} rad off the shear at {direction_rad} rad"
        );
    }
}

#[test]
fn marker_curl_sign_follows_torque_sign() {
    let mut gelsight = GelSight::new(3);
    for &torque_nm in &[0.03, -0.03, 0.01, -0.01] {
        let center = Vector2::new(-0.002, 0.001);
        let contact = cable_contact(center, 0.8, 15.0, Vector2::zeros(), torque_nm);
        let (_, truth) = gelsight.clone().render(&contact, 0.0);
        assert!((truth.torque_nm - torque_nm).abs() < 1e-9, "{truth:?}");
        let center_px = pad_to_pixel(&center);
        let curl: f64 = displacements_px(&mut gelsight, &contact)
            .iter()
            .zip(gelsight.marker_rest_m.clone())
            .map(|(u, rest)| {
                let r = pad_to_pixel(&rest) - center_px;
                // CCW on screen: r_y u_x - r_x u_y.
                r.y * u.x - r.x * u.y
            })
            .sum();
        assert_eq!(
            curl.signum(),
            torque_nm.signum(),
            "curl {curl} has the wrong sign for {torque_nm} N m"
        );
    }
}

#[test]
fn normal_load_spreads_the_markers() {
    let mut gelsight = GelSight::new(4);
    let contact = cable_contact(Vector2::zeros(), 0.0, 60.0, Vector2::zeros(), 0.0);
    let divergence: f64 = displacements_px(&mut gelsight, &contact)
        .iter()
        .zip(gelsight.marker_rest_m.clone())
        .map(|(u, rest)| u.dot(&pad_to_pixel(&rest)) - u.dot(&pad_to_pixel(&Vector2::zeros())))
        .sum();
    assert!(divergence > 0.0, "markers moved inward: {divergence}");
}

#[test]
fn ground_truth_follows_the_elements() {
    let mut gelsight = GelSight::new(5);
    let center = Vector2::new(0.003, -0.002);
    let shear = Vector2::new(1.5, -2.0);
    let contact = cable_contact(center, -1.2, 25.0, shear, -0.02);
    let (_, truth) = gelsight.render(&contact, 0.0);
    assert!(truth.contact);
    assert!((truth.normal_force_n - 25.0).abs() < 1e-9);
    assert!((truth.shear_n - shear).norm() < 1e-9);
    assert!((truth.torque_nm + 0.02).abs() < 1e-9);
    assert!((truth.contact_center_m - center).norm() < 1e-12);
    assert!((truth.contact_angle_rad + 1.2).abs() < 1e-9);
    let (_, none) = gelsight.render(&PadContact::default(), 0.0);
    assert!(!none.contact);
}

#[test]
fn same_seed_same_frames() {
    let contact = cable_contact(Vector2::zeros(), 0.1, 10.0, Vector2::new(1.0, 0.0), 0.01);
    let mut a = GelSight::new(7);
    let mut b = GelSight::new(7);
    let mut c = GelSight::new(8);
    let (fa, _) = a.render(&contact, 0.0);
    let (fb, _) = b.render(&contact, 0.0);
    let (fc, _) = c.render(&contact, 0.0);
    assert_eq!(fa, fb);
    assert_ne!(fa, fc);
    assert_eq!(fa.len(), FRAME_BYTES);
}

#[test]
fn reference_frame_has_no_noise_and_all_markers() {
    let gelsight = GelSight::new(9);
    let reference = gelsight.reference_frame();
    let centres = marker_centres_px(&gelsight, &reference);
    for (c, rest) in centres.iter().zip(&gelsight.marker_rest_m) {
        assert!((c - pad_to_pixel(rest)).norm() < 0.05, "marker at {c:?}");
    }
}

#[test]
fn stream_delivers_at_60_hz_after_the_latency() {
    let mut stream = GelSightStream::new(1, 0.0);
    let contact = PadContact::default();
    let mut captured = 0;
    let mut t = 0.0;
    while t < 1.0 - 1e-9 {
        if stream.capture_if_due(t, &contact) {
            captured += 1;
        }
        t += 0.001;
    }
    assert!((59..=61).contains(&captured), "{captured} frames in 1 s");
    assert!(stream.latest_frame(0.074).is_none());
    let first = stream.latest_frame(0.0755);
    assert_eq!(first.map(|f| f.seq), Some(0));
    let later = stream.latest_frame(0.5).map(|f| f.seq).unwrap_or(0);
    assert!((24..=26).contains(&later), "seq {later} delivered by 0.5 s");
}
