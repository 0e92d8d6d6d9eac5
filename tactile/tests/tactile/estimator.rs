//! The estimator: frames at 60 Hz arriving 75 ms late, a 250 Hz control loop
//! reading an interpolated state with its age, stale data refused; and the
//! events the condition nodes read.

use nalgebra::Vector2;

use cablebt_hw::{ErrorKind, TactileStateSource};
use cablebt_sim::PadContact;
use cablebt_tactile::{EventThresholds, TactileEstimator, TactileEvents, TurnSense};
use cablebt_tactile_bench::{BenchSensor, CableLoad};

use crate::harness::calibration;

const CONTROL_DT_S: f64 = 0.004;

fn load(normal_n: f64, shear_n: Vector2<f64>, torque_nm: f64) -> CableLoad {
    CableLoad {
        center_m: Vector2::new(0.0, 0.0005),
        angle_rad: 0.0,
        length_m: 0.006,
        normal_force_n: normal_n,
        shear_n,
        torque_nm,
    }
}

/// Runs a 250 Hz loop from 0 to `end_s` with the load `at(t)` on the pad;
/// calls `check(t, result)` every cycle.
fn run(
    end_s: f64,
    at: impl Fn(f64) -> PadContact,
    mut check: impl FnMut(f64, Result<cablebt_hw::TactileState, cablebt_hw::HwError>),
) -> std::sync::Arc<BenchSensor> {
    let sensor = BenchSensor::new(21, 0.0);
    let estimator = TactileEstimator::new(sensor.clone(), calibration()).expect("estimator");
    let cycles = (end_s / CONTROL_DT_S).round() as usize;
    for k in 0..=cycles {
        let t = k as f64 * CONTROL_DT_S;
        sensor.advance(t, &at(t));
        check(t, estimator.tactile_state(t));
    }
    sensor
}

#[test]
fn state_is_interpolated_in_time_with_its_age() {
    // Grip force ramps 5 -> 45 N over a second.
    let ramp = |t: f64| 5.0 + 40.0 * t.min(1.0);
    let mut states = Vec::new();
    run(
        1.0,
        |t| load(ramp(t), Vector2::zeros(), 0.0).pad_contact(),
        |t, result| {
            if t < 0.075 - 1e-9 {
                let err = result.expect_err("a state before the first frame arrived");
                assert_eq!(err.kind(), ErrorKind::StaleData);
            } else {
                let state = result.unwrap_or_else(|e| panic!("no state at {t} s: {e}"));
                states.push((t, state));
            }
        },
    );
    let mut last_stamp = f64::NEG_INFINITY;
    for (t, state) in &states {
        assert!(state.stamp_s >= last_stamp, "stamp went back at {t} s");
        last_stamp = state.stamp_s;
        assert!((state.age_s - (t - state.stamp_s)).abs() < 1e-12);
        assert!(state.age_s <= 0.1, "age {} s at {t} s", state.age_s);
        if *t > 0.2 && *t < 1.0 {
            // Steady flow: the stamp trails by latency plus one frame.
            assert!(
                (state.age_s - (0.075 + 1.0 / 60.0)).abs() < 1e-6,
                "age {} at {t}",
                state.age_s
            );
        }
    }
}

/// The interpolated normal force on a 5 to 45 N ramp within 1 N of the ramp,
/// and its rate within 6 N/s of 40 N/s, at every tick, on the simulator's
/// honest imprint (a strip whose width grows with force, fresh pixel noise,
/// 0.3 px marker jitter).
#[test]
fn normal_force_and_its_rate_follow_a_ramp() {
    let ramp = |t: f64| 5.0 + 40.0 * t.min(1.0);
    let (mut worst_rate_err, mut worst_force_err): (f64, f64) = (0.0, 0.0);
    run(
        1.0,
        |t| load(ramp(t), Vector2::zeros(), 0.0).pad_contact(),
        |t, result| {
            if t > 0.2
                && t < 1.0
                && let Ok(state) = result
            {
                worst_rate_err = worst_rate_err.max((state.normal_force_rate_n_per_s - 40.0).abs());
                worst_force_err =
                    worst_force_err.max((state.normal_force_n - ramp(state.stamp_s)).abs());
            }
        },
    );
    eprintln!(
        "on a 40 N/s ramp: interpolated force worst error {worst_force_err:.3} N, \
         rate worst error {worst_rate_err:.1} N/s"
    );
    assert!(
        worst_force_err < 1.0,
        "interpolated force off by {worst_force_err} N"
    );
    assert!(worst_rate_err < 6.0, "rate off by {worst_rate_err} N/s");
}

#[test]
fn data_older_than_100_ms_is_a_stale_data_fault() {
    let sensor = BenchSensor::new(22, 0.0);
    let estimator = TactileEstimator::new(sensor.clone(), calibration()).expect("estimator");
    let contact = load(20.0, Vector2::zeros(), 0.0).pad_contact();
    let mut t = 0.0;
    while t < 0.5 {
        sensor.advance(t, &contact);
        t += CONTROL_DT_S;
    }
    assert!(estimator.tactile_state(t).is_ok());
    sensor.set_capturing(false);
    let mut stale_at = None;
    for _ in 0..100 {
        t += CONTROL_DT_S;
        sensor.advance(t, &contact);
        if let Err(e) = estimator.tactile_state(t) {
            assert_eq!(e.kind(), ErrorKind::StaleData);
            stale_at = Some(t);
            break;
        }
    }
    let stale_at = stale_at.expect("the estimator never reported stale data after frames stopped");
    // The last frame was captured at or before 0.5 s - 75 ms... plus the
    // in-flight frames delivered after the stop; stale once 100 ms old.
    assert!(
        stale_at > 0.5 && stale_at < 0.5 + 0.1 + 0.02,
        "stale only at {stale_at} s"
    );
    sensor.set_capturing(true);
    let mut recovered = false;
    for _ in 0..50 {
        t += CONTROL_DT_S;
        sensor.advance(t, &contact);
        if estimator.tactile_state(t).is_ok() {
            recovered = true;
            break;
        }
    }
    assert!(
        recovered,
        "the estimator never recovered after frames came back"
    );
}

#[test]
fn steady_grip_shows_firm_and_no_collision_or_tension() {
    let thresholds = EventThresholds::default();
    let mut seen = 0;
    let (mut max_torque_rate, mut max_force_rate, mut max_shear_rate) = (0f64, 0f64, 0f64);
    run(
        1.0,
        |_| load(20.0, Vector2::new(1.0, 0.5), 0.01).pad_contact(),
        |t, result| {
            let Ok(state) = result else { return };
            if t < 0.2 {
                return;
            }
            seen += 1;
            max_torque_rate = max_torque_rate.max(state.torque_rate_nm_per_s.abs());
            max_force_rate = max_force_rate.max(state.normal_force_rate_n_per_s.abs());
            max_shear_rate = max_shear_rate.max(state.shear_rate_n_per_s.abs());
            let events = TactileEvents::detect(&state, &thresholds);
            assert!(
                events.grip_firm && !events.grip_loose,
                "{t} s: {events:?} {state:?}"
            );
            assert!(
                events.collision.is_none(),
                "{t} s: collision on a steady grip {state:?}"
            );
            assert!(
                !events.tension_rising,
                "{t} s: tension on a steady grip {state:?}"
            );
        },
    );
    eprintln!(
        "steady grip rate noise: torque {max_torque_rate:.4} N m/s, normal {max_force_rate:.2} N/s, shear {max_shear_rate:.3} N/s"
    );
    assert!(seen > 150, "only {seen} states checked");
}

/// A torque step of `torque_nm` at 0.5 s is a collision of its sign.
fn collision_sense(torque_nm: f64) -> Option<TurnSense> {
    let thresholds = EventThresholds::default();
    let mut sense = None;
    let mut early = false;
    run(
        0.8,
        |t| {
            let torque = if t >= 0.5 { torque_nm } else { 0.0 };
            load(15.0, Vector2::zeros(), torque).pad_contact()
        },
        |t, result| {
            let Ok(state) = result else { return };
            if t < 0.2 {
                return;
            }
            if let Some(collision) = TactileEvents::detect(&state, &thresholds).collision {
                if state.stamp_s < 0.5 - 1.0 / 60.0 {
                    early = true;
                }
                sense.get_or_insert(collision.sense);
            }
        },
    );
    assert!(!early, "collision reported before the torque step");
    sense
}

#[test]
fn a_torque_step_is_a_collision_with_its_sense() {
    assert_eq!(
        collision_sense(0.02),
        Some(TurnSense::Ccw),
        "CCW collision never detected"
    );
    assert_eq!(
        collision_sense(-0.02),
        Some(TurnSense::Cw),
        "CW collision never detected"
    );
}

#[test]
fn pulling_along_the_cable_is_rising_tension() {
    let thresholds = EventThresholds::default();
    let mut rising = false;
    run(
        1.0,
        |t| {
            // The cable lies along x; the pull grows at 8 N/s along it from 0.3 s.
            let pull = 8.0 * (t - 0.3).max(0.0);
            load(20.0, Vector2::new(pull.min(6.0), 0.0), 0.0).pad_contact()
        },
        |t, result| {
            let Ok(state) = result else { return };
            let events = TactileEvents::detect(&state, &thresholds);
            if state.stamp_s < 0.3 {
                assert!(!events.tension_rising, "{t} s: tension before the pull");
            }
            if state.stamp_s > 0.45 && state.stamp_s < 1.0 {
                rising |= events.tension_rising;
            }
        },
    );
    assert!(
        rising,
        "rising tension never detected during an 8 N/s pull along the cable"
    );
}

#[test]
fn releasing_the_cable_is_contact_lost() {
    let thresholds = EventThresholds::default();
    let mut lost_at = None;
    run(
        1.0,
        |t| {
            if t < 0.5 {
                load(15.0, Vector2::zeros(), 0.0).pad_contact()
            } else {
                PadContact::default()
            }
        },
        |t, result| {
            let Ok(state) = result else { return };
            let events = TactileEvents::detect(&state, &thresholds);
            if t > 0.2 && t < 0.5 {
                assert!(!events.contact_lost, "{t} s: contact lost while held");
            }
            if events.contact_lost && t > 0.2 && lost_at.is_none() {
                lost_at = Some(t);
            }
        },
    );
    let lost_at = lost_at.expect("contact lost never reported after the release");
    assert!(lost_at < 0.5 + 0.1, "contact lost only at {lost_at} s");
}

#[test]
fn estimator_serves_as_the_rigs_shared_tactile_state_source() {
    fn shared<T: Send + Sync + 'static>() {}
    shared::<TactileEstimator<dyn cablebt_hw::TactileSensor>>();
    let sensor: std::sync::Arc<dyn cablebt_hw::TactileSensor> = BenchSensor::new(23, 0.0);
    let estimator = TactileEstimator::new(sensor, calibration()).expect("estimator");
    let touch: std::sync::Arc<dyn TactileStateSource> = std::sync::Arc::new(estimator);
    let err = touch.tactile_state(0.0).expect_err("no frame yet");
    assert_eq!(err.kind(), ErrorKind::StaleData);
}
