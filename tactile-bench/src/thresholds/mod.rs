//! The threshold calibration run: the conditions' thresholds from the
//! perception's own noise on the simulated cell, and the trees' thresholds
//! (`trees/params.toml`) checked against it.
//!
//! Each episode is a seeded simulated cell (`SimCell`, the board's nominal
//! poses with the seed's placement and sensor noise) whose touch source is
//! the perception on its GelSight frames (calibrated on the simulated sensor
//! of the same seed, as the root crate's simulated cell does), scripted the
//! way the trees hold and move the cable, through [`Context`]s in which no
//! condition should fire: the cable lying on the board is grasped as the
//! trees' `CloseUntilGripForce` does (the gripper's least grasp force, stopped
//! when the tactile grip force passes the trees' grip force) and held at rest;
//! loosened as `OpenUntilGripForce` does and held; slid along at the trees'
//! slide speed with that loosened grip; gripped again and lifted a little
//! (no pull) and held in the air. Each context's reads (250 Hz, after a
//! settling time after each command) give each [`Signal`]'s per-episode peak
//! over the contexts in which the trees read that signal.
//!
//! A signal's threshold is a quantile of the calibration episodes' peaks
//! times a margin; its false-trigger rate is the fraction of *held-out*
//! episodes (a second seed range) whose peak exceeds it, which must stay
//! under [`MAX_FALSE_TRIGGER_RATE`]. Each threshold the trees use is checked
//! the same way on the held-out episodes, over the contexts its condition is
//! read in ([`PARAM_CHECKS`]).

mod episode;
mod params;
mod report;
mod signals;

pub use episode::{ScriptParams, run_episode, run_episode_with};
pub use params::{PARAM_CHECKS, ParamCheck, ParamValues};
pub use report::{ParamRow, SignalRow, ThresholdReport};
pub use signals::{CONTEXTS, Context, SIGNALS, Signal};

use std::sync::atomic::{AtomicUsize, Ordering};

use serde::{Deserialize, Serialize};

use cablebt_core::Task;
use cablebt_tactile::TactileError;

/// The largest false-trigger rate a threshold may have on the held-out
/// episodes.
pub const MAX_FALSE_TRIGGER_RATE: f64 = 0.02;

/// Seeds of the held-out episodes start this far above the calibration's.
pub const HELD_OUT_SEED_OFFSET: u64 = 1_000_000;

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

/// One quiet phase of an episode: its context and each signal's peak in it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PhasePeaks {
    /// The context.
    pub context: Context,
    /// Each signal's peak in the phase, in [`SIGNALS`]' order (0 when the
    /// phase had no read of it).
    pub peaks: Vec<f64>,
    /// Each signal's standard deviation in the phase, in [`SIGNALS`]' order.
    pub stds: Vec<f64>,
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
    /// Each signal's peak over the contexts the trees read it in
    /// ([`Signal::contexts`]), in [`SIGNALS`]' order.
    pub peaks: Vec<f64>,
    /// The quiet phases, in the script's order.
    pub phases: Vec<PhasePeaks>,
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
            phases: Vec::new(),
            reads: 0,
            stale_reads: 0,
            sim_time_s: 0.0,
        }
    }

    /// Folds one quiet phase's reads into the peaks.
    fn add_phase(&mut self, context: Context, reads: &[signals::Read]) {
        self.reads += reads.len();
        let mut peaks = vec![0.0; SIGNALS.len()];
        let mut stds = vec![0.0; SIGNALS.len()];
        for (k, signal) in SIGNALS.iter().enumerate() {
            let values = signals::signal_values(*signal, reads);
            if values.is_empty() {
                continue;
            }
            let peak = values.iter().copied().fold(0.0, f64::max);
            peaks[k] = peak;
            let n = values.len() as f64;
            let mean = values.iter().sum::<f64>() / n;
            stds[k] = (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
            if signal.contexts().contains(&context) {
                self.peaks[k] = self.peaks[k].max(peak);
            }
        }
        self.phases.push(PhasePeaks {
            context,
            peaks,
            stds,
        });
    }

    /// Signal `k`'s peak over the phases of `contexts`.
    pub fn peak_over(&self, k: usize, contexts: &[Context]) -> f64 {
        self.phases
            .iter()
            .filter(|p| contexts.contains(&p.context))
            .map(|p| p.peaks.get(k).copied().unwrap_or(0.0))
            .fold(0.0, f64::max)
    }

    /// Signal `k`'s largest within-phase standard deviation over `contexts`.
    pub fn std_over(&self, k: usize, contexts: &[Context]) -> f64 {
        self.phases
            .iter()
            .filter(|p| contexts.contains(&p.context))
            .map(|p| p.stds.get(k).copied().unwrap_or(0.0))
            .fold(0.0, f64::max)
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
            quantile: 1.0,
            margin: 1.5,
        }
    }
}

/// Runs the episodes of `seeds` on `board` with the `script`'s grips and
/// speeds on every core; `on_done` is called after each (a progress bar).
/// Results in the seeds' order.
pub fn run_episodes(
    board: &Task,
    script: &ScriptParams,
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
                        let result = episode::run_episode_with(board, seed, script, false);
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
/// thresholds and their false-trigger rates, and the trees' thresholds in
/// `params` (`section.key` of the parameter file; the script's grips and
/// speeds come from there too) checked on the held-out episodes.
pub fn calibrate_thresholds(
    board: &Task,
    options: &ThresholdOptions,
    params: &ParamValues,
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
    let script = ScriptParams::from_params(params);
    let mut all = run_episodes(board, &script, &seeds, on_done)?;
    let held_out = all.split_off(options.episodes);
    Ok(ThresholdReport::from_episodes(
        board, options, &script, params, all, held_out,
    ))
}
