//! What every benchmark trial shares: how a sweep is run (seed, trials, tactile
//! or not, shard, threads, control loop) and the record of one simulated trial.

use std::path::PathBuf;
use std::time::Instant;

use cablebt_core::Task;
use cablebt_sim::judging::referee::FailureMode;

use super::{FixtureRecord, Report, ReportHeader, Shard, TrialRecord, TrialSpec, run_trials};
use crate::config::ControlConfig;
use crate::run::{SimRunOptions, SimRunOutcome, TreeSet};
use crate::simulation::TouchSource;

/// The node transitions of one trial, when the sweep keeps traces.
#[derive(Debug, Default)]
pub(crate) struct TrialTrace {
    lines: Option<Vec<String>>,
}

impl TrialTrace {
    /// Keeps a line of its own (the board the trial runs on).
    pub(crate) fn note(&mut self, line: impl FnOnce() -> String) {
        if let Some(lines) = &mut self.lines {
            lines.push(line());
        }
    }

    /// Keeps `event`'s line (node transitions only).
    pub(crate) fn record(&mut self, event: &crate::events::Event) {
        if let (Some(lines), Some(line)) = (&mut self.lines, event.node_line()) {
            lines.push(line);
        }
    }
}

/// How a benchmark sweep runs.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchRun {
    /// The sweep's base seed: trial `i` of every row has seed `seed + i`.
    pub seed: u64,
    /// Trials a row.
    pub trials: usize,
    /// With tactile sensing (the tactile trees, perception on the simulated
    /// GelSight frames) or without (the baseline trees, no tactile source).
    pub tactile: bool,
    /// The part of the sweep this process runs.
    pub shard: Shard,
    /// Trials run at once (at least one).
    pub threads: usize,
    /// The control loop of every trial (never real time; its
    /// `max_duration_s` bounds a trial's simulated time).
    pub control: ControlConfig,
    /// The trees' parameter file, or `None` for the shipped `trees/params.toml`.
    pub params: Option<PathBuf>,
    /// Where each trial writes its trace, or nowhere: `ROW-seedS.log` (the
    /// nodes' changes of status, then the referee's reason) and `ROW-seedS.jsonl`
    /// (the simulator's recorded snapshots, as `cablebt run --history-json`).
    pub trace_dir: Option<PathBuf>,
}

impl BenchRun {
    /// `trials` a row from `seed`, the whole sweep on every core, the control
    /// loop at 250 Hz with trials aborted after 300 s of simulated time.
    pub fn new(seed: u64, trials: usize, tactile: bool) -> BenchRun {
        BenchRun {
            seed,
            trials,
            tactile,
            shard: Shard::default(),
            threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
            control: ControlConfig {
                rate_hz: 250.0,
                realtime: false,
                max_duration_s: 300.0,
                // Trials run unpaced, side by side on every core: a wall-clock
                // watchdog of 1 s catches a hang without tripping on a busy core.
                watchdog_periods: 250.0,
            },
            params: None,
            trace_dir: None,
        }
    }

    /// The seed of trial `index` of a row.
    pub fn trial_seed(&self, index: usize) -> u64 {
        self.seed.wrapping_add(index as u64)
    }

    /// The specs of `rows`, `trials` each, in row order.
    pub fn specs(&self, rows: &[String]) -> Vec<TrialSpec> {
        rows.iter()
            .flat_map(|row| {
                (0..self.trials).map(move |index| TrialSpec {
                    row: row.clone(),
                    index,
                    seed: self.trial_seed(index),
                })
            })
            .collect()
    }

    pub(crate) fn touch(&self) -> TouchSource {
        if self.tactile {
            TouchSource::Perception
        } else {
            TouchSource::None
        }
    }

    pub(crate) fn trees(&self) -> TreeSet {
        if self.tactile {
            TreeSet::Tactile
        } else {
            TreeSet::Baseline
        }
    }

    /// A trial's trace, kept only when the sweep writes traces.
    pub(crate) fn trace(&self) -> TrialTrace {
        TrialTrace {
            lines: self.trace_dir.as_ref().map(|_| Vec::new()),
        }
    }

    /// Writes `trace` of trial `spec` (its outcome's history and the
    /// judgement's reason) to the trace folder; a failure to write is logged,
    /// never fatal to the sweep.
    pub(crate) fn write_trace(
        &self,
        spec: &TrialSpec,
        trace: TrialTrace,
        outcome: &SimRunOutcome,
        reason: Option<&str>,
    ) {
        let (Some(dir), Some(mut lines)) = (&self.trace_dir, trace.lines) else {
            return;
        };
        let stem = dir.join(format!("{}-seed{}", spec.row, spec.seed));
        lines.push(format!(
            "execution: {} after {:.2} s simulated{}",
            outcome.execution.state,
            outcome.execution.elapsed_s,
            outcome
                .execution
                .failure_reason
                .as_deref()
                .map(|r| format!(": {r}"))
                .unwrap_or_default()
        ));
        lines.push(format!("referee: {}", reason.unwrap_or("success")));
        let log = stem.with_extension("log");
        let jsonl = stem.with_extension("jsonl");
        let written = std::fs::create_dir_all(dir)
            .and_then(|()| std::fs::write(&log, lines.join("\n") + "\n"))
            .and_then(|()| crate::run::write_history(&jsonl, outcome.history.samples()));
        if let Err(e) = written {
            tracing::warn!(
                "cannot write the trace of {} seed {} to {}: {e}",
                spec.row,
                spec.seed,
                dir.display()
            );
        }
    }

    /// The parameter file as the report names it.
    pub(crate) fn params_name(&self) -> Option<String> {
        self.params.as_ref().map(|p| p.display().to_string())
    }

    pub(crate) fn options(&self, board: Task, seed: u64) -> SimRunOptions {
        SimRunOptions {
            board,
            seed,
            touch: self.touch(),
            control: self.control,
        }
    }

    /// Runs this shard's part of `specs` with `trial` and reports it.
    pub(crate) fn sweep<F>(&self, benchmark: &str, specs: Vec<TrialSpec>, trial: F) -> Report
    where
        F: Fn(&TrialSpec) -> TrialRecord + Sync,
    {
        let mine = self.shard.select(specs);
        let started = Instant::now();
        let records = run_trials(&mine, self.threads, trial);
        Report::new(
            ReportHeader {
                benchmark: benchmark.to_owned(),
                seed: self.seed,
                trials_per_row: self.trials,
                tactile: self.tactile,
                shard: self.shard,
                params: self.params_name(),
            },
            records,
            started.elapsed().as_secs_f64(),
        )
    }
}

/// The referee's judgement of one trial, as a record keeps it.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Judgement {
    pub success: bool,
    pub failure_mode: Option<FailureMode>,
    pub reason: Option<String>,
}

/// The record of a trial whose simulated run ended (`outcome`) and was judged.
pub(crate) fn record(
    spec: &TrialSpec,
    outcome: &SimRunOutcome,
    judgement: Judgement,
    started: Instant,
) -> TrialRecord {
    let e = &outcome.execution;
    let release = match &outcome.release {
        Ok(r) if r.notes.is_empty() => String::new(),
        Ok(r) => format!("; release: {}", r.notes.join("; ")),
        Err(err) => format!("; release failed: {err}"),
    };
    TrialRecord {
        row: spec.row.clone(),
        index: spec.index,
        seed: spec.seed,
        success: judgement.success,
        failure_mode: judgement.failure_mode.map(|m| m.letter().to_string()),
        reason: judgement.reason,
        sim_time_s: e.elapsed_s,
        wall_time_s: started.elapsed().as_secs_f64(),
        execution: Some(format!(
            "{} after {:.2} s simulated{}{release}",
            e.state,
            e.elapsed_s,
            e.failure_reason
                .as_deref()
                .map(|r| format!(": {r}"))
                .unwrap_or_default()
        )),
        parse: None,
        fixtures_held: Some((
            outcome
                .verdict
                .per_fixture
                .iter()
                .filter(|f| f.holds)
                .count(),
            outcome.verdict.per_fixture.len(),
        )),
        fixtures: Some(
            outcome
                .verdict
                .per_fixture
                .iter()
                .map(FixtureRecord::from)
                .collect(),
        ),
    }
}

/// The record of a trial that could not be run at all (no mode: the referee
/// never saw it).
pub(crate) fn errored(spec: &TrialSpec, problem: String, started: Instant) -> TrialRecord {
    TrialRecord {
        row: spec.row.clone(),
        index: spec.index,
        seed: spec.seed,
        success: false,
        failure_mode: None,
        reason: Some(format!("trial not run: {problem}")),
        sim_time_s: 0.0,
        wall_time_s: started.elapsed().as_secs_f64(),
        execution: None,
        parse: None,
        fixtures_held: None,
        fixtures: None,
    }
}

/// A failure reason with its figures masked (`#`), so alike failures count
/// together: "the grasp moved 3.2 mm" and "the grasp moved 7.9 mm" are one
/// class. Digits that belong to a name ("peg1") stay.
pub fn reason_class(reason: &str) -> String {
    let chars: Vec<char> = reason.chars().collect();
    let mut out = String::with_capacity(reason.len());
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let prev_is_word = i > 0 && (chars[i - 1].is_alphanumeric() || chars[i - 1] == '_');
        let signed = c == '-' && chars.get(i + 1).is_some_and(char::is_ascii_digit);
        if (c.is_ascii_digit() || signed) && !prev_is_word {
            i += 1;
            while i < chars.len()
                && (chars[i].is_ascii_digit()
                    || (chars[i] == '.' && chars.get(i + 1).is_some_and(char::is_ascii_digit)))
            {
                i += 1;
            }
            out.push('#');
        } else {
            out.push(c);
            i += 1;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reasons_mask_their_figures_but_not_names() {
        assert_eq!(
            reason_class("the grasp moved -3.25 mm along the cable of 50.0 mm asked at peg1"),
            "the grasp moved # mm along the cable of # mm asked at peg1"
        );
        assert_eq!(reason_class("t = 12.00 s"), "t = # s");
    }

    #[test]
    fn trial_seeds_follow_the_index_in_every_row() {
        let run = BenchRun::new(40, 3, true);
        let specs = run.specs(&["a".into(), "b".into()]);
        let seeds: Vec<u64> = specs.iter().map(|s| s.seed).collect();
        assert_eq!(seeds, vec![40, 41, 42, 40, 41, 42]);
    }
}
