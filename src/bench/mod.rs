//! Benchmark trials, their reports and the shards of a large sweep.
//!
//! A benchmark is a list of [`TrialSpec`]s (a row of the table, the trial's
//! index in that row and its seed), run on every core by [`run_trials`] with a
//! progress bar. Each trial gives a [`TrialRecord`]; a [`Report`] keeps every
//! record, so reports of shards of one sweep join into exactly the report the
//! whole sweep would have given ([`Report::merge`]), medians included.
//!
//! Shards: with `--shard K/N`, trial `i` (counted over the whole sweep, in the
//! order the specs are listed) runs in shard `i mod N`; seeds do not depend on
//! the shard, so a batch system (a Slurm array, Kubernetes indexed jobs) splits
//! a sweep without changing a single trial.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;

use serde::{Deserialize, Serialize};

mod fixtures;
mod markdown;
pub mod pipeline;
pub mod primitives;
mod trial;

pub use fixtures::FixtureRecord;
pub use pipeline::PARSE_FAILURE_MODE;
pub use trial::{BenchRun, reason_class};

/// The failure modes of the paper's Table II, as reports name them.
pub const FAILURE_MODES: [&str; 4] = ["A", "B", "C", "D"];

/// One trial to run.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct TrialSpec {
    /// The table row it counts in (a primitive, a board).
    pub row: String,
    /// Its index within the row, from 0.
    pub index: usize,
    /// The seed of its scenario.
    pub seed: u64,
}

/// What one trial gave.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialRecord {
    /// The table row.
    pub row: String,
    /// Its index within the row.
    pub index: usize,
    /// The seed of its scenario.
    pub seed: u64,
    /// Whether the referee judged it a success.
    pub success: bool,
    /// The failure mode ("A" to "D"), for a failure the referee filed.
    pub failure_mode: Option<String>,
    /// Why it failed, in one line.
    pub reason: Option<String>,
    /// Simulated time the trial took, s.
    pub sim_time_s: f64,
    /// Wall-clock time the trial took, s.
    pub wall_time_s: f64,
    /// How the tree's execution ended, one line (state, simulated time, its
    /// own failure reason).
    #[serde(default)]
    pub execution: Option<String>,
    /// How the trial's scene parsed (vision trials only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parse: Option<ParseCheck>,
    /// How many of the task's fixtures the referee found holding at the end,
    /// after the release, of how many (`None`: the trial never ran). How far
    /// along the route a failed trial got, from the physical state only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fixtures_held: Option<(usize, usize)>,
    /// Every fixture of the route at the end, in order (`None`: the trial
    /// never ran, or a report written before this was kept).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fixtures: Option<Vec<FixtureRecord>>,
}

/// A vision trial's parse, checked against the trial's true fixtures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParseCheck {
    /// Types, order and wraps right and every pose within 3 mm and 3 degrees.
    pub ok: bool,
    /// Worst position error over the fixtures, m (NaN when it did not parse).
    pub max_position_m: f64,
    /// Worst yaw error over START, SLOTs and CONNECTOR, rad (NaN likewise).
    pub max_yaw_rad: f64,
    /// What is wrong with it, if anything (the parser's error for a failed
    /// parse).
    pub problem: Option<String>,
    /// Time the parse took, s.
    pub parse_s: f64,
}

/// Which part of a sweep this process runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This shard, from 0.
    pub index: usize,
    /// How many shards the sweep is split into.
    pub count: usize,
}

impl Default for Shard {
    fn default() -> Self {
        Shard { index: 0, count: 1 }
    }
}

/// Why a shard or a report cannot be used.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum BenchError {
    /// `--shard` is not `K/N` with `K < N`.
    #[error("shard: expected K/N with 0 <= K < N (e.g. 0/4), got {given:?}")]
    Shard {
        /// What was given.
        given: String,
    },
    /// Reports of different sweeps cannot be merged.
    #[error("reports: {problem}")]
    Mismatch {
        /// What differs.
        problem: String,
    },
    /// A benchmark's input cannot be used (a boards folder, a row name).
    #[error("{problem}")]
    Input {
        /// What is wrong, naming the file or the option.
        problem: String,
    },
    /// Two shards ran the same trial.
    #[error("reports: trial {index} of row {row:?} appears twice")]
    Duplicate {
        /// The row.
        row: String,
        /// The trial's index.
        index: usize,
    },
}

impl std::str::FromStr for Shard {
    type Err = BenchError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || BenchError::Shard {
            given: s.to_owned(),
        };
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = k.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl Shard {
    /// Whether trial `i` of the whole sweep runs in this shard.
    pub fn takes(&self, i: usize) -> bool {
        i % self.count == self.index
    }

    /// The specs of this shard, in the sweep's order.
    pub fn select(&self, specs: Vec<TrialSpec>) -> Vec<TrialSpec> {
        specs
            .into_iter()
            .enumerate()
            .filter(|(i, _)| self.takes(*i))
            .map(|(_, s)| s)
            .collect()
    }
}

/// Runs `trial` on every spec on `threads` threads (at least one), showing a
/// progress bar, and returns the records in the specs' order.
pub fn run_trials<F>(specs: &[TrialSpec], threads: usize, trial: F) -> Vec<TrialRecord>
where
    F: Fn(&TrialSpec) -> TrialRecord + Sync,
{
    let bar = indicatif::ProgressBar::new(specs.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:30} {pos}/{len} trials  {elapsed_precise} (eta {eta})  {msg}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let next = AtomicUsize::new(0);
    let (tx, rx) = mpsc::channel::<(usize, TrialRecord)>();
    let mut slots: Vec<Option<TrialRecord>> = vec![None; specs.len()];
    std::thread::scope(|scope| {
        for _ in 0..threads.max(1).min(specs.len().max(1)) {
            let tx = tx.clone();
            let (next, trial) = (&next, &trial);
            scope.spawn(move || {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(spec) = specs.get(i) else { break };
                    let started = std::time::Instant::now();
                    // A trial that panics (a simulator fault) is recorded as a
                    // failure with its message; the sweep goes on.
                    let record =
                        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| trial(spec)))
                            .unwrap_or_else(|panic| {
                                let message = panic
                                    .downcast_ref::<&str>()
                                    .map(|s| s.to_string())
                                    .or_else(|| panic.downcast_ref::<String>().cloned())
                                    .unwrap_or_else(|| "unknown panic".to_string());
                                trial::errored(
                                    spec,
                                    format!("the trial panicked: {message}"),
                                    started,
                                )
                            });
                    if tx.send((i, record)).is_err() {
                        break;
                    }
                }
            });
        }
        drop(tx);
        let mut failures = 0;
        for (i, record) in rx {
            if !record.success {
                failures += 1;
            }
            bar.set_message(format!("{failures} failed"));
            bar.inc(1);
            slots[i] = Some(record);
        }
    });
    bar.finish_and_clear();
    slots.into_iter().flatten().collect()
}

/// One row of a table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// The row's name (a primitive, a board).
    pub name: String,
    /// Trials run.
    pub trials: usize,
    /// Trials the referee judged a success.
    pub successes: usize,
    /// Failures by mode, every mode present.
    pub failure_modes: BTreeMap<String, usize>,
    /// Failures by reason, the reasons' figures masked ([`reason_class`]) so
    /// that alike failures count together (each trial keeps its own).
    pub failure_reasons: BTreeMap<String, usize>,
    /// Median simulated time a trial, s.
    pub median_sim_time_s: f64,
    /// Median wall-clock time a trial, s.
    pub median_wall_time_s: f64,
    /// Trials whose scene parsed right ([`ParseCheck::ok`]), vision rows only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parses_ok: Option<usize>,
}

/// A benchmark's report: its rows, how it was run, and every trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// What was measured ("primitives", "pipeline").
    pub benchmark: String,
    /// The rows, in the order their trials were listed.
    pub rows: Vec<Row>,
    /// The sweep's base seed.
    pub seed: u64,
    /// Trials asked per row.
    pub trials_per_row: usize,
    /// Whether tactile sensing was used.
    pub tactile: bool,
    /// The trees' parameter file, when not the shipped one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub params: Option<String>,
    /// The shards whose trials this report holds (every one, once merged).
    pub shards: Vec<usize>,
    /// How many shards the sweep was split into.
    pub shard_count: usize,
    /// Wall-clock time of the run, s (summed over merged shards).
    pub wall_time_s: f64,
    /// Every trial, in the sweep's order.
    pub trials: Vec<TrialRecord>,
}

/// How a report's sweep was set up.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportHeader {
    /// What was measured.
    pub benchmark: String,
    /// The sweep's base seed.
    pub seed: u64,
    /// Trials asked per row.
    pub trials_per_row: usize,
    /// Whether tactile sensing was used.
    pub tactile: bool,
    /// This process's shard.
    pub shard: Shard,
    /// The trees' parameter file, when not the shipped one.
    pub params: Option<String>,
}

fn median(mut values: Vec<f64>) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n % 2 == 1 {
        values[n / 2]
    } else {
        (values[n / 2 - 1] + values[n / 2]) / 2.0
    }
}

fn rows_of(trials: &[TrialRecord]) -> Vec<Row> {
    let mut order: Vec<String> = Vec::new();
    let mut by_row: BTreeMap<&str, Vec<&TrialRecord>> = BTreeMap::new();
    for t in trials {
        if !by_row.contains_key(t.row.as_str()) {
            order.push(t.row.clone());
        }
        by_row.entry(t.row.as_str()).or_default().push(t);
    }
    order
        .iter()
        .map(|name| {
            let records = by_row.get(name.as_str()).map(Vec::as_slice).unwrap_or(&[]);
            let mut failure_modes: BTreeMap<String, usize> =
                FAILURE_MODES.iter().map(|m| ((*m).to_owned(), 0)).collect();
            let mut failure_reasons = BTreeMap::new();
            for r in records.iter().filter(|r| !r.success) {
                let mode = r.failure_mode.clone().unwrap_or_else(|| "none".to_owned());
                *failure_modes.entry(mode).or_default() += 1;
                let reason = r
                    .reason
                    .as_deref()
                    .map_or_else(|| "(no reason)".to_owned(), reason_class);
                *failure_reasons.entry(reason).or_default() += 1;
            }
            Row {
                name: name.clone(),
                trials: records.len(),
                successes: records.iter().filter(|r| r.success).count(),
                failure_modes,
                failure_reasons,
                median_sim_time_s: median(records.iter().map(|r| r.sim_time_s).collect()),
                median_wall_time_s: median(records.iter().map(|r| r.wall_time_s).collect()),
                parses_ok: records.iter().any(|r| r.parse.is_some()).then(|| {
                    records
                        .iter()
                        .filter(|r| r.parse.as_ref().is_some_and(|p| p.ok))
                        .count()
                }),
            }
        })
        .collect()
}

impl Report {
    /// The report of `trials`, run as `header` says, in `wall_time_s`.
    pub fn new(header: ReportHeader, trials: Vec<TrialRecord>, wall_time_s: f64) -> Report {
        Report {
            benchmark: header.benchmark,
            rows: rows_of(&trials),
            seed: header.seed,
            trials_per_row: header.trials_per_row,
            tactile: header.tactile,
            params: header.params,
            shards: vec![header.shard.index],
            shard_count: header.shard.count,
            wall_time_s,
            trials,
        }
    }

    /// Joins the reports of shards of one sweep into one report, its trials in
    /// (row, index) order within the rows' first-seen order.
    pub fn merge(reports: Vec<Report>) -> Result<Report, BenchError> {
        let mut reports = reports.into_iter();
        let Some(mut merged) = reports.next() else {
            return Err(BenchError::Mismatch {
                problem: "no reports to merge".into(),
            });
        };
        for r in reports {
            let same = r.benchmark == merged.benchmark
                && r.seed == merged.seed
                && r.trials_per_row == merged.trials_per_row
                && r.tactile == merged.tactile
                && r.params == merged.params
                && r.shard_count == merged.shard_count;
            if !same {
                return Err(BenchError::Mismatch {
                    problem: format!(
                        "{} (seed {}, {} trials, tactile {}, {} shards) and {} (seed {}, {} \
                         trials, tactile {}, {} shards) are not shards of one sweep",
                        merged.benchmark,
                        merged.seed,
                        merged.trials_per_row,
                        merged.tactile,
                        merged.shard_count,
                        r.benchmark,
                        r.seed,
                        r.trials_per_row,
                        r.tactile,
                        r.shard_count
                    ),
                });
            }
            merged.shards.extend(r.shards);
            merged.wall_time_s += r.wall_time_s;
            merged.trials.extend(r.trials);
        }
        merged.shards.sort_unstable();
        merged.shards.dedup();
        let rank: BTreeMap<String, usize> = {
            let mut rank = BTreeMap::new();
            for t in &merged.trials {
                let next = rank.len();
                rank.entry(t.row.clone()).or_insert(next);
            }
            rank
        };
        merged
            .trials
            .sort_by_key(|t| (rank.get(&t.row).copied().unwrap_or(usize::MAX), t.index));
        for pair in merged.trials.windows(2) {
            if pair[0].row == pair[1].row && pair[0].index == pair[1].index {
                return Err(BenchError::Duplicate {
                    row: pair[0].row.clone(),
                    index: pair[0].index,
                });
            }
        }
        merged.rows = rows_of(&merged.trials);
        Ok(merged)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn specs(rows: &[&str], per_row: usize) -> Vec<TrialSpec> {
        rows.iter()
            .flat_map(|r| {
                (0..per_row).map(move |i| TrialSpec {
                    row: (*r).to_owned(),
                    index: i,
                    seed: 100 + i as u64,
                })
            })
            .collect()
    }

    fn fake(spec: &TrialSpec) -> TrialRecord {
        let success = !(spec.seed + spec.row.len() as u64).is_multiple_of(3);
        TrialRecord {
            row: spec.row.clone(),
            index: spec.index,
            seed: spec.seed,
            success,
            failure_mode: (!success).then(|| "B".to_owned()),
            reason: (!success).then(|| format!("stuck at {}", spec.row)),
            sim_time_s: spec.seed as f64,
            wall_time_s: 1.0,
            execution: None,
            parse: None,
            fixtures_held: None,
            fixtures: None,
        }
    }

    fn header(shard: Shard) -> ReportHeader {
        ReportHeader {
            benchmark: "primitives".into(),
            seed: 100,
            trials_per_row: 5,
            tactile: true,
            shard,
            params: None,
        }
    }

    #[test]
    fn shards_parse_and_refuse_what_is_not_k_of_n() {
        assert_eq!("2/4".parse(), Ok(Shard { index: 2, count: 4 }));
        for bad in ["4/4", "1", "a/2", "0/0", "-1/3"] {
            let err = bad.parse::<Shard>().unwrap_err();
            assert!(err.to_string().starts_with("shard:"), "{err}");
        }
    }

    #[test]
    fn trials_run_in_order_on_many_threads() {
        let all = specs(&["follow", "pivot"], 5);
        let records = run_trials(&all, 3, fake);
        assert_eq!(records.len(), 10);
        for (s, r) in all.iter().zip(&records) {
            assert_eq!((&s.row, s.index, s.seed), (&r.row, r.index, r.seed));
        }
    }

    #[test]
    fn shards_merge_into_the_whole_sweeps_report() {
        let all = specs(&["follow", "pivot", "slot"], 5);
        let whole = Report::new(header(Shard::default()), run_trials(&all, 2, fake), 3.0);
        let parts: Vec<Report> = (0..3)
            .map(|k| {
                let shard = Shard { index: k, count: 3 };
                let mine = shard.select(all.clone());
                Report::new(header(shard), run_trials(&mine, 1, fake), 1.0)
            })
            .collect();
        let merged = Report::merge(parts).unwrap();
        assert_eq!(merged.rows, whole.rows);
        assert_eq!(merged.trials, whole.trials);
        assert_eq!(merged.shards, vec![0, 1, 2]);
        let follow = &merged.rows[0];
        assert_eq!(follow.trials, 5);
        assert_eq!(follow.successes + follow.failure_modes["B"], 5);
        assert!(merged.to_markdown().contains("| follow |"));
    }

    #[test]
    fn merging_a_shard_twice_or_another_sweep_is_refused() {
        let all = specs(&["follow"], 4);
        let shard = Shard { index: 0, count: 2 };
        let part = Report::new(
            header(shard),
            run_trials(&shard.select(all.clone()), 1, fake),
            1.0,
        );
        assert!(matches!(
            Report::merge(vec![part.clone(), part.clone()]),
            Err(BenchError::Duplicate { .. })
        ));
        let mut other = part.clone();
        other.seed = 7;
        assert!(matches!(
            Report::merge(vec![part, other]),
            Err(BenchError::Mismatch { .. })
        ));
    }
}
