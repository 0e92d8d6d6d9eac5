//! The simulated cell as a rig backend: a [`SimCell`] built from a board file and a
//! seed, with the tactile state the conditions read computed from its GelSight
//! frames by the real perception (`cablebt-tactile`), or, for debugging only,
//! taken from the simulator's ground truth.

use std::sync::Arc;

use cablebt_core::Task;
use cablebt_hw::{Rig, TactileSensor, TactileStateSource};
use cablebt_sim::{Scenario, SimCell};
use cablebt_tactile::TactileEstimator;
use cablebt_tactile_bench::calibrate_simulated;
use serde::{Deserialize, Serialize};

use crate::error::ApiError;

/// Where the simulated cell's tactile state comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TouchSource {
    /// The perception pipeline on the simulated GelSight frames, calibrated on the
    /// simulated sensor first, exactly as on the real cell.
    #[default]
    Perception,
    /// The simulator's ground truth of the pad contact, with the sensor's latency.
    /// An oracle for debugging skills; never for reported results.
    GroundTruth,
    /// No tactile sensing: the rig's touch source fails every read (the
    /// baseline of the paper, run with the trees of `trees/baseline/`).
    None,
}

impl TouchSource {
    /// Whether the cell has a tactile state for the trees to read.
    pub fn is_tactile(self) -> bool {
        self != TouchSource::None
    }
}

/// A simulated cell and the rig that drives it.
pub struct SimulatedCell {
    /// The simulator (for snapshots and the referee).
    pub sim: SimCell,
    /// Its devices, as the control loop uses them.
    pub rig: Rig,
}

impl std::fmt::Debug for SimulatedCell {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimulatedCell").finish_non_exhaustive()
    }
}

impl SimulatedCell {
    /// The cell of `board` (the fixtures' nominal poses) with the noise `seed`
    /// draws, its tactile state from `touch`.
    pub fn new(board: &Task, seed: u64, touch: TouchSource) -> Result<SimulatedCell, ApiError> {
        SimulatedCell::from_scenario(Scenario::draw(board, seed), touch)
    }

    /// The cell of a drawn `scenario` (its seed also seeds the simulated
    /// sensor's calibration), its tactile state from `touch`.
    pub fn from_scenario(
        scenario: Scenario,
        touch: TouchSource,
    ) -> Result<SimulatedCell, ApiError> {
        let seed = scenario.seed;
        let sim = SimCell::new(scenario);
        let rig = match touch {
            TouchSource::None => sim.rig_without_touch(),
            TouchSource::GroundTruth => sim.rig_with_ground_truth_touch(),
            TouchSource::Perception => {
                let sensor: Arc<dyn TactileSensor> = sim.tactile_sensor();
                // The simulated sensor's calibration rig presses known loads on the
                // same gel model (same seed); the pipeline never sees ground truth.
                let calibration = calibrate_simulated(seed).map_err(|e| ApiError::Backend {
                    detail: format!("calibrating the simulated GelSight: {e}"),
                })?;
                let estimator =
                    TactileEstimator::new(sensor, &calibration).map_err(|e| ApiError::Backend {
                        detail: format!("starting tactile perception: {e}"),
                    })?;
                let touch: Arc<dyn TactileStateSource> = Arc::new(estimator);
                sim.rig_with_touch(touch)
            }
        };
        Ok(SimulatedCell { sim, rig })
    }
}
