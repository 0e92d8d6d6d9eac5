//! Thresholds from the episodes' peaks, their false-trigger rates, the
//! trees' thresholds checked on the held-out episodes, the tables.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

use cablebt_core::Task;

use super::params::{PARAM_CHECKS, ParamValues};
use super::signals::{Context, SIGNALS};
use super::{EpisodeResult, MAX_FALSE_TRIGGER_RATE, ScriptParams, ThresholdOptions};

/// One signal's row of the table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SignalRow {
    /// The signal's key.
    pub signal: String,
    /// The contexts its peaks are taken over.
    pub contexts: Vec<Context>,
    /// Its noise: the median over the calibration episodes of its largest
    /// standard deviation within a quiet phase.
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
    /// The largest held-out peak.
    pub held_out_max_peak: f64,
    /// Whether the rate is under [`MAX_FALSE_TRIGGER_RATE`].
    pub pass: bool,
    /// Whether a tree's condition compares this signal with a threshold
    /// ([`PARAM_CHECKS`]); the others are the perception's steadiness, shown
    /// for information.
    pub read_by_trees: bool,
}

/// One of the trees' thresholds checked on the held-out episodes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParamRow {
    /// `section.key` in the parameter file.
    pub key: String,
    /// The condition reading it.
    pub condition: String,
    /// The signal it is compared with.
    pub signal: String,
    /// The quiet contexts it is read in.
    pub contexts: Vec<Context>,
    /// Its value in the parameter file (`None`: the file lacks it).
    pub value: Option<f64>,
    /// The calibrated threshold over the same contexts (quantile x margin).
    pub calibrated: f64,
    /// The largest held-out peak over those contexts.
    pub held_out_max_peak: f64,
    /// Held-out episodes whose peak exceeds the value.
    pub false_triggers: usize,
    /// Held-out episodes counted.
    pub held_out: usize,
    /// `false_triggers / held_out` (1 when the value is missing).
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
    /// One row for each of the trees' thresholds.
    pub params: Vec<ParamRow>,
    /// The board's id.
    pub board_id: String,
    /// The options of the run.
    pub options: ThresholdOptions,
    /// The script's grips, speeds and heights.
    pub script: ScriptParams,
    /// Calibration episodes that ran through.
    pub calibration_episodes: usize,
    /// Held-out episodes that ran through.
    pub held_out_episodes: usize,
    /// Episodes that did not run through: seed and why.
    pub invalid: Vec<(u64, String)>,
    /// Quiet reads over all valid episodes.
    pub quiet_reads: usize,
    /// Stale tactile reads within the quiet phases (counted as no contact).
    pub stale_reads: usize,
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

/// Exceedances of `threshold` among `peaks`, and their rate (1 without peaks).
fn false_triggers(peaks: &[f64], threshold: f64) -> (usize, f64) {
    let n = peaks.iter().filter(|&&p| p > threshold).count();
    let rate = if peaks.is_empty() {
        1.0
    } else {
        n as f64 / peaks.len() as f64
    };
    (n, rate)
}

fn max(values: &[f64]) -> f64 {
    values.iter().copied().fold(0.0, f64::max)
}

fn context_names(contexts: &[Context]) -> String {
    let names: Vec<&str> = contexts.iter().map(|c| c.name()).collect();
    names.join(", ")
}

impl ThresholdReport {
    /// Thresholds from the `calibration` episodes' peaks, checked on the
    /// `held_out` ones, and the trees' thresholds in `params` checked on them.
    pub fn from_episodes(
        board: &Task,
        options: &ThresholdOptions,
        script: &ScriptParams,
        params: &ParamValues,
        calibration: Vec<EpisodeResult>,
        held_out: Vec<EpisodeResult>,
    ) -> ThresholdReport {
        let valid = |e: &&EpisodeResult| e.valid;
        let cal: Vec<&EpisodeResult> = calibration.iter().filter(valid).collect();
        let out: Vec<&EpisodeResult> = held_out.iter().filter(valid).collect();
        let peaks_of = |set: &[&EpisodeResult], k: usize, contexts: &[Context]| -> Vec<f64> {
            set.iter().map(|e| e.peak_over(k, contexts)).collect()
        };
        let mut rows = Vec::new();
        let mut thresholds = BTreeMap::new();
        for (k, signal) in SIGNALS.iter().enumerate() {
            let contexts = signal.contexts();
            let peaks = peaks_of(&cal, k, contexts);
            let held = peaks_of(&out, k, contexts);
            let stds: Vec<f64> = cal.iter().map(|e| e.std_over(k, contexts)).collect();
            let quantile_peak = quantile(&peaks, options.quantile);
            let threshold = quantile_peak * options.margin;
            let (n, rate) = false_triggers(&held, threshold);
            thresholds.insert(signal.name().to_string(), threshold);
            rows.push(SignalRow {
                signal: signal.name().to_string(),
                contexts: contexts.to_vec(),
                noise_std: quantile(&stds, 0.5),
                median_peak: quantile(&peaks, 0.5),
                max_peak: max(&peaks),
                quantile_peak,
                threshold,
                false_triggers: n,
                held_out: held.len(),
                false_trigger_rate: rate,
                held_out_max_peak: max(&held),
                pass: rate < MAX_FALSE_TRIGGER_RATE,
                read_by_trees: PARAM_CHECKS.iter().any(|c| c.signal == *signal),
            });
        }
        let param_rows = PARAM_CHECKS
            .iter()
            .map(|check| {
                let k = SIGNALS
                    .iter()
                    .position(|s| *s == check.signal)
                    .unwrap_or_default();
                let peaks = peaks_of(&cal, k, check.contexts);
                let held = peaks_of(&out, k, check.contexts);
                let value = params.get(check.key).copied();
                let (n, rate) = match value {
                    Some(v) => false_triggers(&held, v),
                    None => (0, 1.0),
                };
                ParamRow {
                    key: check.key.to_string(),
                    condition: check.condition.to_string(),
                    signal: check.signal.name().to_string(),
                    contexts: check.contexts.to_vec(),
                    value,
                    calibrated: quantile(&peaks, options.quantile) * options.margin,
                    held_out_max_peak: max(&held),
                    false_triggers: n,
                    held_out: held.len(),
                    false_trigger_rate: rate,
                    pass: rate < MAX_FALSE_TRIGGER_RATE,
                }
            })
            .collect();
        let invalid = calibration
            .iter()
            .chain(&held_out)
            .filter(|e| !e.valid)
            .map(|e| (e.seed, e.note.clone().unwrap_or_default()))
            .collect();
        ThresholdReport {
            thresholds,
            rows,
            params: param_rows,
            board_id: board.board_id.clone(),
            options: *options,
            script: *script,
            calibration_episodes: cal.len(),
            held_out_episodes: out.len(),
            invalid,
            quiet_reads: cal.iter().chain(&out).map(|e| e.reads).sum(),
            stale_reads: cal.iter().chain(&out).map(|e| e.stale_reads).sum(),
            episodes: calibration.into_iter().chain(held_out).collect(),
        }
    }

    /// Whether every calibrated threshold of a signal the trees read has a
    /// false-trigger rate under the limit.
    pub fn all_pass(&self) -> bool {
        self.rows.iter().all(|r| r.pass || !r.read_by_trees)
    }

    /// Whether every episode ran through (no protective stop, every grasp
    /// held).
    pub fn all_ran_through(&self) -> bool {
        self.invalid.is_empty()
    }

    /// The trees' thresholds whose false-trigger rate is 2 % or more.
    pub fn failing_params(&self) -> Vec<&ParamRow> {
        self.params.iter().filter(|r| !r.pass).collect()
    }

    /// The tables (calibrated signals, then the trees' thresholds), Markdown.
    pub fn table(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(
            out,
            "| signal | read by trees | contexts | noise (std) | peak p50 | peak max | peak q{:.2} | threshold (x{:.2}) | held-out max | false triggers (held out) | rate | < {:.0} % |",
            self.options.quantile,
            self.options.margin,
            100.0 * MAX_FALSE_TRIGGER_RATE
        );
        let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|---|---|---|");
        for r in &self.rows {
            let _ = writeln!(
                out,
                "| {} | {} | {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {}/{} | {:.1} % | {} |",
                r.signal,
                if r.read_by_trees { "yes" } else { "no" },
                context_names(&r.contexts),
                r.noise_std,
                r.median_peak,
                r.max_peak,
                r.quantile_peak,
                r.threshold,
                r.held_out_max_peak,
                r.false_triggers,
                r.held_out,
                100.0 * r.false_trigger_rate,
                if r.pass { "yes" } else { "NO" }
            );
        }
        let _ = writeln!(
            out,
            "\nThe trees' thresholds (trees/params.toml) on the held-out episodes, over the contexts their conditions are read in:\n"
        );
        let _ = writeln!(
            out,
            "| parameter | value | signal | contexts | calibrated | held-out max | false triggers (held out) | rate | < {:.0} % |",
            100.0 * MAX_FALSE_TRIGGER_RATE
        );
        let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|");
        for r in &self.params {
            let value = r.value.map_or("missing".to_string(), |v| format!("{v}"));
            let _ = writeln!(
                out,
                "| {} | {} | {} | {} | {:.4} | {:.4} | {}/{} | {:.1} % | {} |",
                r.key,
                value,
                r.signal,
                context_names(&r.contexts),
                r.calibrated,
                r.held_out_max_peak,
                r.false_triggers,
                r.held_out,
                100.0 * r.false_trigger_rate,
                if r.pass { "yes" } else { "NO" }
            );
        }
        let _ = writeln!(
            out,
            "\n{} calibration episodes (seeds {}..), {} held out (seeds {}..), {} quiet reads at 250 Hz ({} stale); {} episodes did not run through",
            self.calibration_episodes,
            self.options.seed,
            self.held_out_episodes,
            self.options.seed.wrapping_add(super::HELD_OUT_SEED_OFFSET),
            self.quiet_reads,
            self.stale_reads,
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

    /// An episode whose every phase peaks at `torque` N m (other signals 0).
    fn episode(seed: u64, torque: f64) -> EpisodeResult {
        let k = SIGNALS
            .iter()
            .position(|s| *s == crate::thresholds::Signal::Torque)
            .unwrap_or_default();
        let mut e = EpisodeResult::new(seed);
        for context in crate::thresholds::CONTEXTS {
            let mut peaks = vec![0.0; SIGNALS.len()];
            peaks[k] = torque;
            e.phases.push(super::super::PhasePeaks {
                context,
                peaks,
                stds: vec![0.0; SIGNALS.len()],
            });
        }
        e
    }

    #[test]
    fn the_trees_thresholds_are_checked_on_the_held_out_peaks() {
        let board = cablebt_sim::scenario::reference_task();
        let options = ThresholdOptions {
            episodes: 4,
            ..ThresholdOptions::default()
        };
        let cal = (0..4).map(|i| episode(i, 0.004)).collect();
        // One held-out episode of four peaks at 0.010 N m.
        let out = vec![
            episode(10, 0.003),
            episode(11, 0.010),
            episode(12, 0.004),
            episode(13, 0.002),
        ];
        let mut params = ParamValues::new();
        params.insert("slot.torque_spike_nm".into(), 0.012);
        params.insert("slot.torque_clear_nm".into(), 0.006);
        let report = ThresholdReport::from_episodes(
            &board,
            &options,
            &ScriptParams::default(),
            &params,
            cal,
            out,
        );
        let row = |key: &str| report.params.iter().find(|r| r.key == key).cloned();
        let spike = row("slot.torque_spike_nm").unwrap_or_else(|| panic!("no row"));
        let clear = row("slot.torque_clear_nm").unwrap_or_else(|| panic!("no row"));
        println!("{}", report.table());
        assert!(spike.pass && spike.false_triggers == 0, "{spike:?}");
        assert!(!clear.pass && clear.false_triggers == 1, "{clear:?}");
        assert!((clear.calibrated - 0.006).abs() < 1e-12, "{clear:?}");
        // A key the file lacks fails its check, naming it.
        let missing = row("insert.fell_in_torque_nm").unwrap_or_else(|| panic!("no row"));
        assert!(missing.value.is_none() && !missing.pass);
        // The calibrated torque threshold (0.006) is exceeded by one held-out
        // episode: a signal the trees read, so the run does not pass.
        assert!(!report.all_pass());
        assert!(report.table().contains("slot.torque_clear_nm | 0.006 |"));
    }
}
