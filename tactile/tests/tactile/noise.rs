//! How steady each signal the primitives' conditions read is when nothing
//! changes: a cable held across the pad, read by the estimator at 250 Hz.

use nalgebra::Vector2;

use cablebt_hw::{TactileState, TactileStateSource};
use cablebt_tactile::TactileEstimator;
use cablebt_tactile_bench::{BenchSensor, CableLoad};

use crate::harness::calibration;

/// Population standard deviation.
fn std_of(v: &[f64]) -> f64 {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n).sqrt()
}

/// Each signal's standard deviation over a steady hold of `load`, and how
/// often contact was not reported.
fn hold(load: &CableLoad, seed: u64) -> (Vec<(&'static str, f64, &'static str)>, usize, usize) {
    let sensor = BenchSensor::new(seed, 0.0);
    let estimator = TactileEstimator::new(sensor.clone(), calibration()).expect("estimator");
    let contact = load.pad_contact();
    let mut states: Vec<TactileState> = Vec::new();
    let mut lost = 0;
    for k in 0..=550 {
        let t = k as f64 * 0.004;
        sensor.advance(t, &contact);
        if t < 0.3 {
            continue;
        }
        let state = estimator.tactile_state(t).expect("a state");
        lost += usize::from(!state.contact);
        states.push(state);
    }
    let axis = Vector2::new(load.angle_rad.cos(), load.angle_rad.sin());
    let signal =
        |f: &dyn Fn(&TactileState) -> f64| std_of(&states.iter().map(f).collect::<Vec<_>>());
    let rows = vec![
        ("normal force", signal(&|s| s.normal_force_n), "N"),
        (
            "normal force rate",
            signal(&|s| s.normal_force_rate_n_per_s),
            "N/s",
        ),
        (
            "shear along the cable",
            signal(&|s| s.shear_n.dot(&axis)),
            "N",
        ),
        ("shear rate", signal(&|s| s.shear_rate_n_per_s), "N/s"),
        ("in-plane torque", signal(&|s| s.torque_nm), "N m"),
        ("torque rate", signal(&|s| s.torque_rate_nm_per_s), "N m/s"),
        (
            "contact centre x",
            signal(&|s| s.contact_center_m.x * 1e3),
            "mm",
        ),
        (
            "contact centre y",
            signal(&|s| s.contact_center_m.y * 1e3),
            "mm",
        ),
        (
            "contact angle",
            signal(&|s| s.contact_angle_rad.to_degrees()),
            "deg",
        ),
        ("contact area", signal(&|s| s.contact_area_m2 * 1e6), "mm^2"),
    ];
    (rows, lost, states.len())
}

#[test]
fn every_condition_signal_is_steady_on_a_steady_hold() {
    // A cable across the pad (cut at its edges), slightly turned, as a grasp
    // leaves it; light and firm grip.
    for (grip_n, seed) in [(8.0, 31), (20.0, 32)] {
        let load = CableLoad {
            center_m: Vector2::new(0.0003, -0.0004),
            angle_rad: 0.08,
            length_m: 0.03,
            normal_force_n: grip_n,
            shear_n: Vector2::new(0.08f64.cos(), 0.08f64.sin()) * 1.5,
            torque_nm: 0.004,
        };
        let (rows, lost, reads) = hold(&load, seed);
        eprintln!("steady hold at {grip_n} N, {reads} reads at 250 Hz: contact lost in {lost}");
        for (name, std, unit) in &rows {
            eprintln!("  {name}: std {std:.4} {unit}");
        }
        assert_eq!(lost, 0, "contact flickered on a steady hold");
        let limit = |name: &str| match name {
            "normal force" => 0.2,
            "normal force rate" => 5.0,
            "shear along the cable" => 0.15,
            "shear rate" => 2.0,
            "in-plane torque" => 0.003,
            "torque rate" => 0.08,
            "contact centre x" | "contact centre y" => 0.05,
            "contact angle" => 0.3,
            _ => 0.2,
        };
        for (name, std, unit) in &rows {
            assert!(
                *std <= limit(name),
                "{name} std {std} {unit} on a steady {grip_n} N hold (limit {})",
                limit(name)
            );
        }
    }
}
