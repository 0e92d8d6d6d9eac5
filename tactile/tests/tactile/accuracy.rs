//! The accuracy checks, on simulated frames with known ground truth:
//! normal force within 10 % of full scale; shear direction within 10 degrees
//! above a shear threshold; torque sign right in at least 99 % of frames above
//! a torque threshold; contact centre within 0.5 mm and angle within 3 degrees.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

use cablebt_sim::sensors::gelsight::GelSight;
use cablebt_tactile::TactilePipeline;
use cablebt_tactile::calibration::{NORMAL_FORCE_FULL_SCALE_N, TORQUE_FULL_SCALE_NM};
use cablebt_tactile::image::normalize_axis_angle;
use cablebt_tactile_bench::CableLoad;

use crate::harness::{calibration, direction_error_rad, press};

/// Shear below this has no direction the checks hold the pipeline to, N.
const SHEAR_DIRECTION_MIN_N: f64 = 2.0;
/// Torque below this has no sign the checks hold the pipeline to, N m.
const TORQUE_SIGN_MIN_NM: f64 = 0.003;
/// Normal force below this is not held to the contact pose checks, N (the
/// imprint is then a few hundred pixels).
const POSE_MIN_NORMAL_N: f64 = 3.0;

#[derive(Debug, Default)]
struct Sweep {
    frames: usize,
    missed_contacts: usize,
    normal_abs_max_n: f64,
    normal_sq_sum: f64,
    shear_frames: usize,
    shear_direction_max_deg: f64,
    shear_sq_sum: f64,
    torque_frames: usize,
    torque_sign_right: usize,
    torque_sq_sum: f64,
    center_max_mm: f64,
    angle_max_deg: f64,
    /// (|shear| N, direction error deg) of every frame.
    shear_errors: Vec<(f64, f64)>,
    /// (|torque| N m, sign right) of every frame.
    torque_signs: Vec<(f64, bool)>,
}

impl Sweep {
    fn report(&self, name: &str) {
        let n = self.frames as f64;
        eprintln!(
            "{name}: {} frames, {} missed contacts; normal max |err| {:.2} N ({:.2} % FS), rms {:.3} N; \
             shear rms {:.3} N, direction max {:.2} deg over {} frames with |shear| >= {SHEAR_DIRECTION_MIN_N} N; \
             torque rms {:.4} N m, sign right {}/{} with |torque| >= {TORQUE_SIGN_MIN_NM} N m; \
             centre max {:.3} mm, angle max {:.2} deg",
            self.frames,
            self.missed_contacts,
            self.normal_abs_max_n,
            100.0 * self.normal_abs_max_n / NORMAL_FORCE_FULL_SCALE_N,
            (self.normal_sq_sum / n).sqrt(),
            (self.shear_sq_sum / n).sqrt(),
            self.shear_direction_max_deg,
            self.shear_frames,
            (self.torque_sq_sum / n).sqrt(),
            self.torque_sign_right,
            self.torque_frames,
            self.center_max_mm,
            self.angle_max_deg,
        );
        for threshold in [1.0, 1.5, 2.0, 3.0] {
            let worst = self
                .shear_errors
                .iter()
                .filter(|(m, _)| *m >= threshold)
                .map(|(_, e)| *e)
                .fold(0.0, f64::max);
            eprintln!("  shear >= {threshold} N: direction max {worst:.2} deg");
        }
        for threshold in [0.002, 0.003, 0.004, 0.005] {
            let (n, right) = self
                .torque_signs
                .iter()
                .filter(|(m, _)| *m >= threshold)
                .fold((0, 0), |(n, r), (_, ok)| (n + 1, r + usize::from(*ok)));
            eprintln!("  torque >= {threshold} N m: sign right {right}/{n}");
        }
    }

    fn assert_checks(&self) {
        assert_eq!(
            self.missed_contacts, 0,
            "contacts went undetected: {self:?}"
        );
        assert!(
            self.normal_abs_max_n <= 0.1 * NORMAL_FORCE_FULL_SCALE_N,
            "normal force off by more than 10 % of full scale: {self:?}"
        );
        assert!(
            self.shear_frames > 0 && self.shear_direction_max_deg <= 10.0,
            "shear direction: {self:?}"
        );
        assert!(
            self.torque_frames > 0
                && self.torque_sign_right as f64 >= 0.99 * self.torque_frames as f64,
            "torque sign: {self:?}"
        );
        assert!(self.center_max_mm <= 0.5, "contact centre: {self:?}");
        assert!(self.angle_max_deg <= 3.0, "contact angle: {self:?}");
    }
}

/// Random cable loads over the calibrated ranges, with cable lengths in
/// contact drawn from `lengths_m` (the calibration pressed 6 mm), on a sensor
/// with another noise stream than the calibration's.
fn sweep(loads: usize, seed: u64, lengths_m: std::ops::Range<f64>) -> Sweep {
    let mut gelsight = GelSight::new(seed);
    let mut pipeline = TactilePipeline::new(calibration()).expect("pipeline");
    let mut rng = Pcg64::seed_from_u64(seed);
    let mut s = Sweep::default();
    for _ in 0..loads {
        let length_m = rng.random_range(lengths_m.clone());
        let load = CableLoad::random(&mut rng, 2.0, length_m);
        let (m, truth) = press(&mut gelsight, &mut pipeline, &load);
        s.frames += 1;
        let Some(contact) = m.contact else {
            s.missed_contacts += 1;
            continue;
        };
        let normal_err = m.normal_force_n - truth.normal_force_n;
        s.normal_abs_max_n = s.normal_abs_max_n.max(normal_err.abs());
        s.normal_sq_sum += normal_err * normal_err;
        s.shear_sq_sum += (m.shear_n - truth.shear_n).norm_squared();
        if truth.shear_n.norm() >= SHEAR_DIRECTION_MIN_N {
            s.shear_frames += 1;
            let err = direction_error_rad(
                m.shear_n.y.atan2(m.shear_n.x),
                truth.shear_n.y.atan2(truth.shear_n.x),
            );
            s.shear_direction_max_deg = s.shear_direction_max_deg.max(err.abs().to_degrees());
        }
        let err = direction_error_rad(
            m.shear_n.y.atan2(m.shear_n.x),
            truth.shear_n.y.atan2(truth.shear_n.x),
        );
        s.shear_errors
            .push((truth.shear_n.norm(), err.abs().to_degrees()));
        s.torque_signs.push((
            truth.torque_nm.abs(),
            m.torque_nm.signum() == truth.torque_nm.signum(),
        ));
        s.torque_sq_sum += (m.torque_nm - truth.torque_nm).powi(2);
        if truth.torque_nm.abs() >= TORQUE_SIGN_MIN_NM {
            s.torque_frames += 1;
            if m.torque_nm.signum() == truth.torque_nm.signum() {
                s.torque_sign_right += 1;
            }
        }
        if truth.normal_force_n >= POSE_MIN_NORMAL_N {
            let center_mm = (contact.center_m - truth.contact_center_m).norm() * 1e3;
            s.center_max_mm = s.center_max_mm.max(center_mm);
            let angle = normalize_axis_angle(contact.angle_rad - truth.contact_angle_rad);
            s.angle_max_deg = s.angle_max_deg.max(angle.abs().to_degrees());
        }
    }
    s
}

#[test]
fn accuracy_on_a_sweep_of_random_loads() {
    let s = sweep(150, 2, 0.002..0.008);
    s.report("sweep of 150 loads");
    s.assert_checks();
}

#[test]
#[ignore = "long sweep: cargo test -p cablebt-tactile --release -- --ignored"]
fn accuracy_on_a_long_sweep_of_random_loads() {
    let s = sweep(3000, 3, 0.002..0.008);
    s.report("sweep of 3000 loads");
    s.assert_checks();
}

#[test]
fn accuracy_holds_for_a_cable_across_the_whole_pad() {
    // The physics spreads a straight held cable's contact over the pad's width.
    let s = sweep(300, 8, 0.012..0.018);
    s.report("sweep of 300 loads, 12 to 18 mm of cable");
    s.assert_checks();
}

#[test]
fn normal_force_follows_a_sweep_of_grip_forces() {
    let mut gelsight = GelSight::new(4);
    let mut pipeline = TactilePipeline::new(calibration()).expect("pipeline");
    let mut last = 0.0;
    for step in 1..=20 {
        let normal = 4.0 * step as f64;
        let load = CableLoad {
            center_m: nalgebra::Vector2::new(0.0005, -0.0005),
            angle_rad: 0.1,
            length_m: 0.006,
            normal_force_n: normal,
            shear_n: nalgebra::Vector2::zeros(),
            torque_nm: 0.0,
        };
        let (m, truth) = press(&mut gelsight, &mut pipeline, &load);
        let err = m.normal_force_n - truth.normal_force_n;
        assert!(
            err.abs() <= 0.1 * NORMAL_FORCE_FULL_SCALE_N,
            "{normal} N read as {}",
            m.normal_force_n
        );
        let area = m.contact.map_or(0.0, |c| c.area_m2());
        assert!(area > last, "contact area did not grow at {normal} N");
        last = area;
    }
}

#[test]
fn shear_direction_follows_a_sweep_of_directions() {
    let mut gelsight = GelSight::new(5);
    let mut pipeline = TactilePipeline::new(calibration()).expect("pipeline");
    for k in 0..16 {
        let direction = k as f64 * std::f64::consts::PI / 8.0 - 3.0;
        let load = CableLoad {
            center_m: nalgebra::Vector2::new(-0.001, 0.001),
            angle_rad: -0.7,
            length_m: 0.005,
            normal_force_n: 25.0,
            shear_n: nalgebra::Vector2::new(direction.cos(), direction.sin())
                * SHEAR_DIRECTION_MIN_N,
            torque_nm: 0.0,
        };
        let (m, _) = press(&mut gelsight, &mut pipeline, &load);
        let err = direction_error_rad(m.shear_n.y.atan2(m.shear_n.x), direction);
        assert!(
            err.abs() <= 10f64.to_radians(),
            "shear at {direction} rad read at {:?}",
            m.shear_n
        );
    }
}

#[test]
fn torque_sign_follows_a_sweep_of_torques() {
    let mut gelsight = GelSight::new(6);
    let mut pipeline = TactilePipeline::new(calibration()).expect("pipeline");
    for k in 0..12 {
        let torque = TORQUE_SIGN_MIN_NM * (1.0 + k as f64) * if k % 2 == 0 { 1.0 } else { -1.0 };
        let load = CableLoad {
            center_m: nalgebra::Vector2::new(0.002, 0.0),
            angle_rad: 1.2,
            length_m: 0.006,
            normal_force_n: 10.0 + 5.0 * k as f64,
            shear_n: nalgebra::Vector2::new(1.0, 0.5),
            torque_nm: torque.clamp(-TORQUE_FULL_SCALE_NM, TORQUE_FULL_SCALE_NM),
        };
        let (m, truth) = press(&mut gelsight, &mut pipeline, &load);
        assert_eq!(
            m.torque_nm.signum(),
            truth.torque_nm.signum(),
            "torque {} read as {}",
            truth.torque_nm,
            m.torque_nm
        );
    }
}

#[test]
fn no_contact_reads_no_contact_and_no_force() {
    let mut gelsight = GelSight::new(7);
    let mut pipeline = TactilePipeline::new(calibration()).expect("pipeline");
    for _ in 0..30 {
        let (rgb, _) = gelsight.render(&Default::default(), 0.0);
        let m = pipeline.process(320, 240, &rgb).expect("frame");
        assert!(
            m.contact.is_none(),
            "a contact appeared on an empty pad: {m:?}"
        );
        assert_eq!(m.normal_force_n, 0.0);
        assert_eq!(m.markers_tracked, 63);
    }
}
