//! Thresholds from the episodes' peaks, their false-trigger rates, the table.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

use cablebt_core::Task;

use super::{EpisodeResult, MAX_FALSE_TRIGGER_RATE, SIGNALS, ThresholdOptions};

/// One signal's row of the table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SignalRow {
    /// The signal's key.
    pub signal: String,
    /// Its noise: the median over the calibration episodes of its standard
    /// deviation within a quiet phase.
    pub noise_std: f64,
    /// The median of the calibration episodes' peaks.
    pub median_peak: f64,
    /// The largest calibration peak.
    pub max_peak: f64,
    /// The chosen quantile of the calibration peaks.
    pub quantile_peak: f64,
    /// The threshold: the quantile times the margin.
    pub threshold: f64,
    /// Held-out episodes whose peak exceeds the threshold.
    pub false_triggers: usize,
    /// Held-out episodes counted.
    pub held_out: usize,
    /// `false_triggers / held_out`.
    pub false_trigger_rate: f64,
    /// Whether the rate is under [`MAX_FALSE_TRIGGER_RATE`].
    pub pass: bool,
}

/// What the calibration run found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ThresholdReport {
    /// The thresholds, keyed by signal name.
    pub thresholds: BTreeMap<String, f64>,
    /// One row a signal.
    pub rows: Vec<SignalRow>,
    /// The board's id.
    pub board_id: String,
    /// The options of the run.
    pub options: ThresholdOptions,
    /// Calibration episodes that ran through.
    pub calibration_episodes: usize,
    /// Held-out episodes that ran through.
    pub held_out_episodes: usize,
    /// Episodes that did not run through: seed and why.
    pub invalid: Vec<(u64, String)>,
    /// Quiet reads over all valid episodes.
    pub quiet_reads: usize,
    /// The episodes, calibration then held out.
    pub episodes: Vec<EpisodeResult>,
}

/// The `q` quantile (nearest rank) of `values`, 0 when empty.
fn quantile(values: &[f64], q: f64) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return 0.0;
    }
    let rank = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len());
    v[rank - 1]
}

impl ThresholdReport {
    /// Thresholds from the `calibration` episodes' peaks, checked on the
    /// `held_out` ones.
    pub fn from_episodes(
        board: &Task,
        options: &ThresholdOptions,
        calibration: Vec<EpisodeResult>,
        held_out: Vec<EpisodeResult>,
    ) -> ThresholdReport {
        let valid = |e: &&EpisodeResult| e.valid;
        let cal: Vec<&EpisodeResult> = calibration.iter().filter(valid).collect();
        let out: Vec<&EpisodeResult> = held_out.iter().filter(valid).collect();
        let mut rows = Vec::new();
        let mut thresholds = BTreeMap::new();
        for (k, signal) in SIGNALS.iter().enumerate() {
            let peaks: Vec<f64> = cal.iter().map(|e| e.peaks[k]).collect();
            let stds: Vec<f64> = cal.iter().map(|e| e.stds[k]).collect();
            let quantile_peak = quantile(&peaks, options.quantile);
            let threshold = quantile_peak * options.margin;
            let false_triggers = out.iter().filter(|e| e.peaks[k] > threshold).count();
            let rate = if out.is_empty() {
                1.0
            } else {
                false_triggers as f64 / out.len() as f64
            };
            thresholds.insert(signal.name().to_string(), threshold);
            rows.push(SignalRow {
                signal: signal.name().to_string(),
                noise_std: quantile(&stds, 0.5),
                median_peak: quantile(&peaks, 0.5),
                max_peak: peaks.iter().copied().fold(0.0, f64::max),
                quantile_peak,
                threshold,
                false_triggers,
                held_out: out.len(),
                false_trigger_rate: rate,
                pass: rate < MAX_FALSE_TRIGGER_RATE,
            });
        }
        let invalid = calibration
            .iter()
            .chain(&held_out)
            .filter(|e| !e.valid)
            .map(|e| (e.seed, e.note.clone().unwrap_or_default()))
            .collect();
        ThresholdReport {
            thresholds,
            rows,
            board_id: board.board_id.clone(),
            options: *options,
            calibration_episodes: cal.len(),
            held_out_episodes: out.len(),
            invalid,
            quiet_reads: cal.iter().chain(&out).map(|e| e.reads).sum(),
            episodes: calibration.into_iter().chain(held_out).collect(),
        }
    }

    /// Whether every signal's false-trigger rate is under the limit.
    pub fn all_pass(&self) -> bool {
        self.rows.iter().all(|r| r.pass)
    }

    /// The table, Markdown.
    pub fn table(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(
            out,
            "| signal | noise (std) | peak p50 | peak max | peak q{:.2} | threshold (x{:.2}) | false triggers (held out) | rate | < {:.0} % |",
            self.options.quantile,
            self.options.margin,
            100.0 * MAX_FALSE_TRIGGER_RATE
        );
        let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|");
        for r in &self.rows {
            let _ = writeln!(
                out,
                "| {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {}/{} | {:.1} % | {} |",
                r.signal,
                r.noise_std,
                r.median_peak,
                r.max_peak,
                r.quantile_peak,
                r.threshold,
                r.false_triggers,
                r.held_out,
                100.0 * r.false_trigger_rate,
                if r.pass { "yes" } else { "NO" }
            );
        }
        let _ = writeln!(
            out,
            "\n{} calibration episodes (seeds {}..), {} held out (seeds {}..), {} quiet reads at 250 Hz; {} episodes did not run through",
            self.calibration_episodes,
            self.options.seed,
            self.held_out_episodes,
            self.options.seed.wrapping_add(super::HELD_OUT_SEED_OFFSET),
            self.quiet_reads,
            self.invalid.len()
        );
        for (seed, why) in &self.invalid {
            let _ = writeln!(out, "  seed {seed}: {why}");
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantile_is_the_nearest_rank() {
        let v: Vec<f64> = (1..=50).map(f64::from).collect();
        assert_eq!(quantile(&v, 1.0), 50.0);
        assert_eq!(quantile(&v, 0.95), 48.0);
        assert_eq!(quantile(&v, 0.5), 25.0);
        assert_eq!(quantile(&[], 0.5), 0.0);
    }
}
