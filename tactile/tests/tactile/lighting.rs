//! The lighting drifts by up to the spec's 5 % a light over a trial while the
//! reference frame stays the one taken at the start: the perception tracks
//! each light's gain on the bare gel, so the drift neither makes contact nor
//! moves the forces.

use nalgebra::Vector2;

use cablebt_sim::sensors::gelsight::GelSight;
use cablebt_tactile::TactilePipeline;
use cablebt_tactile_bench::CableLoad;

use crate::harness::calibration;

/// Scales each channel of `rgb` by `gain` (a drifted light).
fn drift(rgb: &mut [u8], gain: [f64; 3]) {
    for (i, v) in rgb.iter_mut().enumerate() {
        *v = (f64::from(*v) * gain[i % 3]).round().min(255.0) as u8;
    }
}

/// Mean and standard deviation.
fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    (
        m,
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n).sqrt(),
    )
}

#[test]
fn lighting_drift_of_5_percent_is_tracked_and_leaves_the_forces() {
    let load = CableLoad {
        center_m: Vector2::new(0.0, 0.0005),
        angle_rad: 0.0,
        length_m: 0.006,
        normal_force_n: 20.0,
        shear_n: Vector2::new(1.0, 0.5),
        torque_nm: 0.01,
    };
    let mut undrifted = None;
    for gain in [
        [1.0, 1.0, 1.0],
        [1.05, 1.05, 1.05],
        [0.95, 0.95, 0.95],
        [1.05, 0.95, 1.05],
    ] {
        let mut gelsight = GelSight::new(21);
        let mut pipeline = TactilePipeline::new(calibration()).expect("pipeline");
        // The drift builds up over a trial; 60 frames (1 s) is far faster
        // than the spec's, and the tracker follows.
        let mut spurious = 0;
        let mut tracked = [0.0; 3];
        for k in 0..60 {
            let f = f64::from(k) / 59.0;
            let now = gain.map(|g| 1.0 + (g - 1.0) * f);
            let (mut rgb, _) = gelsight.render(&Default::default(), 0.0);
            drift(&mut rgb, now);
            let m = pipeline.process(320, 240, &rgb).expect("frame");
            spurious += usize::from(m.contact.is_some());
            tracked = m.lighting_gain;
        }
        let mut normal = Vec::new();
        let mut shear = Vec::new();
        for _ in 0..30 {
            let (mut rgb, _) = gelsight.render(&load.pad_contact(), 0.0);
            drift(&mut rgb, gain);
            let m = pipeline.process(320, 240, &rgb).expect("frame");
            assert!(m.contact.is_some(), "gain {gain:?}: the grip went unseen");
            normal.push(m.normal_force_n);
            shear.push(m.shear_n.x);
        }
        let (normal_mean, normal_std) = mean_std(&normal);
        let (shear_mean, _) = mean_std(&shear);
        eprintln!(
            "lighting gain {gain:?}: tracked {tracked:.4?}, {spurious}/60 contact-free frames \
             showed contact; 20 N grip reads {normal_mean:.3} +- {normal_std:.3} N, shear x {shear_mean:.3} N"
        );
        assert_eq!(spurious, 0, "gain {gain:?}: contact on a bare gel");
        for (t, g) in tracked.iter().zip(gain) {
            assert!(
                (t - g).abs() < 0.005,
                "gain {gain:?} tracked as {tracked:?}"
            );
        }
        let reference = *undrifted.get_or_insert(normal_mean);
        assert!(
            (normal_mean - reference).abs() < 0.15,
            "gain {gain:?}: the grip reads {normal_mean} N, {reference} N undrifted"
        );
    }
}
