//! Shared calibration and helpers.

use std::path::PathBuf;
use std::sync::OnceLock;

use cablebt_hw::TactileGroundTruth;
use cablebt_sim::sensors::gelsight::GelSight;
use cablebt_tactile::{Calibration, TactileMeasurement, TactilePipeline};
use cablebt_tactile_bench::{CableLoad, calibrate_simulated};

/// The seed of the sensor the tests calibrate.
pub const SENSOR_SEED: u64 = 1;

/// The calibration of sensor [`SENSOR_SEED`], fitted once per test run.
pub fn calibration() -> &'static Calibration {
    static CALIBRATION: OnceLock<Calibration> = OnceLock::new();
    CALIBRATION.get_or_init(|| calibrate_simulated(SENSOR_SEED).expect("simulated calibration"))
}

/// Presses `load` in three steps from nothing, as a cable is gripped, and
/// returns the last frame's measurement and truth; then releases.
pub fn press(
    gelsight: &mut GelSight,
    pipeline: &mut TactilePipeline,
    load: &CableLoad,
) -> (TactileMeasurement, TactileGroundTruth) {
    for step in [1.0 / 3.0, 2.0 / 3.0] {
        let (rgb, _) = gelsight.render(&load.scaled(step).pad_contact(), 0.0);
        pipeline.process(320, 240, &rgb).expect("ramp frame");
    }
    let (rgb, truth) = gelsight.render(&load.pad_contact(), 0.0);
    let measurement = pipeline.process(320, 240, &rgb).expect("loaded frame");
    let (rgb, _) = gelsight.render(&Default::default(), 0.0);
    pipeline.process(320, 240, &rgb).expect("release frame");
    (measurement, truth)
}

/// A fresh folder under the system's temp dir.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("cablebt-tactile-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// Signed difference of two directions, rad, in (-pi, pi].
pub fn direction_error_rad(a: f64, b: f64) -> f64 {
    use std::f64::consts::PI;
    let d = (a - b).rem_euclid(2.0 * PI);
    if d > PI { d - 2.0 * PI } else { d }
}
