//! The tactile state for the control loop: frames from a sensor through the
//! pipeline, interpolated in time, with rates and an age.

use std::collections::VecDeque;
use std::sync::Arc;

use parking_lot::Mutex;

use cablebt_core::spec::tactile as spec;
use cablebt_hw::{Device, HwError, TactileSensor, TactileState, TactileStateSource};

use crate::TactileError;
use crate::calibration::Calibration;
use crate::image::normalize_axis_angle;
use crate::pipeline::{TactileMeasurement, TactilePipeline};

/// Measurements kept for interpolation and rates.
const HISTORY: usize = 10;
/// Window of the least-squares rate of the torque, s (three frame periods:
/// four frames, short for collisions, which turn the cable fast).
const RATE_WINDOW_S: f64 = 3.0 / spec::FRAME_RATE_HZ;
/// Window of the shear and normal-force rates, s (six frame periods: tension
/// and grip force change slowly, and a longer window averages their
/// frame-to-frame noise; the pressed area moves a pixel row at a time).
const SLOW_RATE_WINDOW_S: f64 = 6.0 / spec::FRAME_RATE_HZ;

/// How the estimator turns frames into a state at a given time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorConfig {
    /// The state for `now_s` describes the capture time `now_s - delay_s`
    /// (clamped to the frames at hand): the latency plus one frame period, so
    /// there is always a newer frame to interpolate toward.
    pub delay_s: f64,
    /// Data whose newest frame was captured longer ago than this is refused, s.
    pub stale_after_s: f64,
}

impl Default for EstimatorConfig {
    fn default() -> Self {
        Self {
            delay_s: spec::LATENCY_S + 1.0 / spec::FRAME_RATE_HZ,
            stale_after_s: spec::STALE_AFTER_S,
        }
    }
}

/// A [`TactileStateSource`] on a [`TactileSensor`]: polls the sensor on each
/// call, runs new frames through the [`TactilePipeline`], and answers with the
/// state linearly interpolated to `now_s - delay_s`, its rates, and its age.
///
/// # Contract
/// - `stamp_s` runs smoothly at `now_s - delay_s` while frames arrive on time;
///   it never passes the newest frame's capture time, so when frames stop it
///   holds there and `age_s` grows.
/// - When the newest frame was captured more than `stale_after_s` (the spec's
///   100 ms) before `now_s`, or no frame has come yet, the call fails with
///   [`HwError::StaleData`] (`age_s` infinite before the first frame).
/// - Rates are least-squares slopes over the frames up to the one after the
///   stamp: the last 50 ms for the torque, 100 ms for the shear and the normal force; `contact` and `markers_tracked` come from the frame nearest the
///   stamp, and contact geometry is interpolated only between frames that both
///   show contact.
pub struct TactileEstimator<S: TactileSensor + ?Sized> {
    sensor: Arc<S>,
    config: EstimatorConfig,
    inner: Mutex<Inner>,
}

struct Inner {
    pipeline: TactilePipeline,
    last_seq: Option<u64>,
    history: VecDeque<TactileMeasurement>,
}

impl<S: TactileSensor + ?Sized> TactileEstimator<S> {
    /// An estimator on `sensor` with `calibration` and the default timing.
    pub fn new(sensor: Arc<S>, calibration: &Calibration) -> Result<Self, TactileError> {
        Self::with_config(sensor, calibration, EstimatorConfig::default())
    }

    /// An estimator with the given timing.
    pub fn with_config(
        sensor: Arc<S>,
        calibration: &Calibration,
        config: EstimatorConfig,
    ) -> Result<Self, TactileError> {
        Ok(TactileEstimator {
            sensor,
            config,
            inner: Mutex::new(Inner {
                pipeline: TactilePipeline::new(calibration)?,
                last_seq: None,
                history: VecDeque::with_capacity(HISTORY),
            }),
        })
    }

    /// The newest measurement, if any (for displays).
    pub fn latest_measurement(&self) -> Option<TactileMeasurement> {
        self.inner.lock().history.back().copied()
    }

    fn poll(&self, inner: &mut Inner) -> Result<(), HwError> {
        let Some(frame) = self.sensor.latest_frame()? else {
            return Ok(());
        };
        if inner.last_seq.is_some_and(|seq| frame.seq <= seq) {
            return Ok(());
        }
        // A gap of more than a frame lets the markers move too far to follow.
        if inner.last_seq.is_some_and(|seq| frame.seq > seq + 2) {
            inner.pipeline.reset();
        }
        inner.last_seq = Some(frame.seq);
        let measurement = inner.pipeline.process_frame(&frame)?;
        if inner.history.len() == HISTORY {
            inner.history.pop_front();
        }
        inner.history.push_back(measurement);
        Ok(())
    }
}

impl<S: TactileSensor + ?Sized> TactileStateSource for TactileEstimator<S> {
    fn tactile_state(&self, now_s: f64) -> Result<TactileState, HwError> {
        let mut inner = self.inner.lock();
        self.poll(&mut inner)?;
        let history = &inner.history;
        let (Some(oldest), Some(newest)) = (history.front(), history.back()) else {
            return Err(HwError::StaleData {
                device: Device::Tactile,
                age_s: f64::INFINITY,
                limit_s: self.config.stale_after_s,
            });
        };
        let newest_age_s = now_s - newest.captured_at_s;
        if newest_age_s > self.config.stale_after_s {
            return Err(HwError::StaleData {
                device: Device::Tactile,
                age_s: newest_age_s,
                limit_s: self.config.stale_after_s,
            });
        }
        let stamp_s =
            (now_s - self.config.delay_s).clamp(oldest.captured_at_s, newest.captured_at_s);
        Ok(state_at(history, stamp_s, now_s))
    }
}

/// The state at `stamp_s` from measurements in time order spanning it.
pub(crate) fn state_at(
    history: &VecDeque<TactileMeasurement>,
    stamp_s: f64,
    now_s: f64,
) -> TactileState {
    // The pair (a, b) with a.captured <= stamp <= b.captured.
    let upper = history
        .iter()
        .position(|m| m.captured_at_s >= stamp_s)
        .unwrap_or(history.len() - 1);
    let lower = upper.saturating_sub(1);
    let (a, b) = (&history[lower], &history[upper]);
    let span = b.captured_at_s - a.captured_at_s;
    let w = if span > 0.0 {
        ((stamp_s - a.captured_at_s) / span).clamp(0.0, 1.0)
    } else {
        1.0
    };
    let lerp = |x: f64, y: f64| x + (y - x) * w;
    let nearest = if w < 0.5 { a } else { b };
    let mut state = TactileState {
        stamp_s,
        age_s: now_s - stamp_s,
        contact: nearest.contact.is_some(),
        normal_force_n: lerp(a.normal_force_n, b.normal_force_n),
        shear_n: a.shear_n + (b.shear_n - a.shear_n) * w,
        torque_nm: lerp(a.torque_nm, b.torque_nm),
        markers_tracked: nearest.markers_tracked,
        ..TactileState::default()
    };
    match (a.contact, b.contact) {
        (Some(ca), Some(cb)) => {
            state.contact_center_m = ca.center_m + (cb.center_m - ca.center_m) * w;
            let turn = normalize_axis_angle(cb.angle_rad - ca.angle_rad);
            state.contact_angle_rad = normalize_axis_angle(ca.angle_rad + turn * w);
            state.contact_area_m2 = lerp(ca.area_m2(), cb.area_m2());
        }
        (Some(c), None) | (None, Some(c)) => {
            state.contact_center_m = c.center_m;
            state.contact_angle_rad = c.angle_rad;
            state.contact_area_m2 = c.area_m2();
        }
        (None, None) => {}
    }
    // Least-squares slopes over windows ending at the upper frame.
    let window = |length_s: f64| -> Vec<&TactileMeasurement> {
        history
            .iter()
            .take(upper + 1)
            .filter(|m| m.captured_at_s >= b.captured_at_s - length_s - 1e-9)
            .collect()
    };
    state.torque_rate_nm_per_s = slope(&window(RATE_WINDOW_S), |m| m.torque_nm);
    let slow = window(SLOW_RATE_WINDOW_S);
    state.normal_force_rate_n_per_s = slope(&slow, |m| m.normal_force_n);
    state.shear_rate_n_per_s = slope(&slow, |m| m.shear_n.norm());
    state
}

/// Least-squares slope of `value` over time; 0 with fewer than two frames.
fn slope(window: &[&TactileMeasurement], value: impl Fn(&TactileMeasurement) -> f64) -> f64 {
    if window.len() < 2 {
        return 0.0;
    }
    let n = window.len() as f64;
    let mean_t = window.iter().map(|m| m.captured_at_s).sum::<f64>() / n;
    let mean_v = window.iter().map(|m| value(m)).sum::<f64>() / n;
    let (mut stv, mut stt) = (0.0, 0.0);
    for m in window {
        let dt = m.captured_at_s - mean_t;
        stv += dt * (value(m) - mean_v);
        stt += dt * dt;
    }
    if stt > 0.0 { stv / stt } else { 0.0 }
}
