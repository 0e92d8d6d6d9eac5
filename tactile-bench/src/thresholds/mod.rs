//! The threshold calibration run: the conditions' thresholds from the
//! perception's own noise on the simulated cell.
//!
//! Each episode is a seeded simulated cell (`SimCell`, the board's nominal
//! poses with the seed's placement and sensor noise) whose touch source is
//! the perception on its GelSight frames (calibrated on the simulated sensor
//! of the same seed, as the root crate's simulated cell does), scripted
//! through phases in which no condition should fire: the cable lying on the
//! board is grasped at its clamp exit (fingertips 0.75 mm over the board) and
//! held firmly, held lightly, slid along slowly with the light grip, gripped
//! firmly again and lifted into free air and held there. Each quiet phase's
//! reads (250 Hz, after a settling time after each command) give each
//! [`Signal`]'s per-episode peak.
//!
//! A signal's threshold is a quantile of the calibration episodes' peaks
//! times a margin; its false-trigger rate is the fraction of *held-out*
//! episodes (a second seed range) whose peak exceeds it, which must stay
//! under [`MAX_FALSE_TRIGGER_RATE`].

mod episode;

pub use episode::{run_episode, run_episode_with};
mod report;

use std::sync::atomic::{AtomicUsize, Ordering};

use serde::{Deserialize, Serialize};

use cablebt_core::Task;
use cablebt_hw::TactileState;
use cablebt_tactile::TactileError;

pub use report::{SignalRow, ThresholdReport};

/// The largest false-trigger rate a threshold may have on the held-out
/// episodes.
pub const MAX_FALSE_TRIGGER_RATE: f64 = 0.02;

/// Seeds of the held-out episodes start this far above the calibration's.
pub const HELD_OUT_SEED_OFFSET: u64 = 1_000_000;

/// A condition signal the primitives read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Signal {
    /// |shear along the cable's axis on the pad|, N (tension).
    ShearAlongCable,
    /// Rate of the shear's magnitude, N/s (tension rising).
    ShearRate,
    /// |in-plane torque|, N m.
    Torque,
    /// |torque rate|, N m/s (collisions).
    TorqueRate,
    /// |normal force - the phase's median|, N (the grip changed).
    NormalForceChange,
    /// |normal-force rate|, N/s (collisions).
    NormalForceRate,
    /// |contact area / the phase's median - 1| (the contact's shape changed:
    /// cable or the plug's overmould).
    ContactAreaChange,
    /// Longest run of reads without contact while the cable is held, s
    /// (contact lost).
    ContactDropout,
}

/// Every signal, in the table's order.
pub const SIGNALS: [Signal; 8] = [
    Signal::ShearAlongCable,
    Signal::ShearRate,
    Signal::Torque,
    Signal::TorqueRate,
    Signal::NormalForceChange,
    Signal::NormalForceRate,
    Signal::ContactAreaChange,
    Signal::ContactDropout,
];

impl Signal {
    /// The key in the thresholds' JSON.
    pub fn name(self) -> &'static str {
        match self {
            Signal::ShearAlongCable => "shear_along_cable_n",
            Signal::ShearRate => "shear_rate_n_per_s",
            Signal::Torque => "torque_nm",
            Signal::TorqueRate => "torque_rate_nm_per_s",
            Signal::NormalForceChange => "normal_force_change_n",
            Signal::NormalForceRate => "normal_force_rate_n_per_s",
            Signal::ContactAreaChange => "contact_area_change_fraction",
            Signal::ContactDropout => "contact_dropout_s",
        }
    }
}

/// Why the calibration run could not run.
#[derive(Debug, thiserror::Error)]
pub enum ThresholdError {
    /// The perception could not be set up on an episode's sensor.
    #[error("tactile perception: {0}")]
    Tactile(#[from] TactileError),
    /// A bad option.
    #[error("{field}: {detail}")]
    Option {
        /// The option.
        field: &'static str,
        /// What is wrong with it.
        detail: String,
    },
}

/// What one episode measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeResult {
    /// The scenario's seed.
    pub seed: u64,
    /// Whether the script ran through (grasped, no protective stop).
    pub valid: bool,
    /// Why not, when it did not.
    pub note: Option<String>,
    /// Each signal's peak over the quiet phases, in [`SIGNALS`]' order.
    pub peaks: Vec<f64>,
    /// Each signal's standard deviation within a quiet phase (the largest
    /// of the phases'), in [`SIGNALS`]' order.
    pub stds: Vec<f64>,
    /// Each quiet phase's name and its signals' peaks (in [`SIGNALS`]' order).
    pub phases: Vec<(String, Vec<f64>)>,
    /// Quiet reads recorded.
    pub reads: usize,
    /// Reads that failed as stale (counted as reads without contact).
    pub stale_reads: usize,
    /// Simulated time of the episode, s.
    pub sim_time_s: f64,
}

impl EpisodeResult {
    fn new(seed: u64) -> EpisodeResult {
        EpisodeResult {
            seed,
            valid: true,
            note: None,
            peaks: vec![0.0; SIGNALS.len()],
            stds: vec![0.0; SIGNALS.len()],
            phases: Vec::new(),
            reads: 0,
            stale_reads: 0,
            sim_time_s: 0.0,
        }
    }

    /// Folds one quiet phase's reads into the peaks.
    fn add_phase(&mut self, name: &str, reads: &[TactileState]) {
        self.reads += reads.len();
        let mut phase_peaks = vec![0.0; SIGNALS.len()];
        for (k, signal) in episode::all_signals().enumerate() {
            let values = episode::signal_values(signal, reads);
            if values.is_empty() {
                continue;
            }
            let peak = values.iter().copied().fold(0.0, f64::max);
            phase_peaks[k] = peak;
            self.peaks[k] = self.peaks[k].max(peak);
            let n = values.len() as f64;
            let mean = values.iter().sum::<f64>() / n;
            let std = (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
            self.stds[k] = self.stds[k].max(std);
        }
        self.phases.push((name.to_string(), phase_peaks));
    }
}

/// How thresholds are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ThresholdOptions {
    /// Calibration episodes (and as many held out).
    pub episodes: usize,
    /// Seed of the first calibration episode; the held-out ones start at
    /// `seed + HELD_OUT_SEED_OFFSET`.
    pub seed: u64,
    /// Quantile of the calibration episodes' peaks, in (0, 1].
    pub quantile: f64,
    /// Factor on that quantile.
    pub margin: f64,
}

impl Default for ThresholdOptions {
    fn default() -> Self {
        Self {
            episodes: 50,
            seed: 1,
            quantile: 0.95,
            margin: 1.5,
        }
    }
}

/// Runs the episodes of `seeds` on `board` on every core; `on_done` is
/// called after each (a progress bar). Results in the seeds' order.
pub fn run_episodes(
    board: &Task,
    seeds: &[u64],
    on_done: &(dyn Fn(&EpisodeResult) + Sync),
) -> Result<Vec<EpisodeResult>, ThresholdError> {
    let next = AtomicUsize::new(0);
    let workers = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(seeds.len().max(1));
    let mut results: Vec<Option<Result<EpisodeResult, ThresholdError>>> =
        (0..seeds.len()).map(|_| None).collect();
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..workers)
            .map(|_| {
                scope.spawn(|| {
                    let mut done = Vec::new();
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        let Some(&seed) = seeds.get(i) else { break };
                        let result = episode::run_episode(board, seed);
                        if let Ok(r) = &result {
                            on_done(r);
                        }
                        done.push((i, result));
                    }
                    done
                })
            })
            .collect();
        for handle in handles {
            if let Ok(done) = handle.join() {
                for (i, result) in done {
                    results[i] = Some(result);
                }
            }
        }
    });
    results
        .into_iter()
        .map(|r| {
            r.unwrap_or_else(|| {
                Err(ThresholdError::Option {
                    field: "episodes",
                    detail: "an episode's worker panicked".into(),
                })
            })
        })
        .collect()
}

/// The whole run: `options.episodes` calibration episodes, as many held out,
/// thresholds and their false-trigger rates.
pub fn calibrate_thresholds(
    board: &Task,
    options: &ThresholdOptions,
    on_done: &(dyn Fn(&EpisodeResult) + Sync),
) -> Result<ThresholdReport, ThresholdError> {
    if options.episodes == 0 {
        return Err(ThresholdError::Option {
            field: "episodes",
            detail: "at least one episode is needed".into(),
        });
    }
    if !(options.quantile > 0.0 && options.quantile <= 1.0) {
        return Err(ThresholdError::Option {
            field: "quantile",
            detail: format!("must lie in (0, 1], got {}", options.quantile),
        });
    }
    if !(options.margin.is_finite() && options.margin >= 1.0) {
        return Err(ThresholdError::Option {
            field: "margin",
            detail: format!("must be at least 1, got {}", options.margin),
        });
    }
    let n = options.episodes as u64;
    let mut seeds: Vec<u64> = (0..n).map(|i| options.seed.wrapping_add(i)).collect();
    seeds.extend((0..n).map(|i| options.seed.wrapping_add(HELD_OUT_SEED_OFFSET + i)));
    let mut all = run_episodes(board, &seeds, on_done)?;
    let held_out = all.split_off(options.episodes);
    Ok(ThresholdReport::from_episodes(
        board, options, all, held_out,
    ))
}
