//! Table II's GT rows: every board of a folder run end to end, trials each,
//! from the drawn starting layout; success is the referee's whole-task verdict
//! after the runner's release, and a failure is filed under its mode (A to D).

use std::path::{Path, PathBuf};
use std::time::Instant;

use cablebt_core::Task;
use cablebt_core::taskfile::read_task_file;

use super::trial::{BenchRun, Judgement, errored, record};
use super::{BenchError, Report, TrialRecord, TrialSpec};
use crate::run::{SimTrial, run_trial_on_sim};

/// A board of the sweep: its row name (the file's stem) and its task.
#[derive(Debug, Clone)]
pub struct Board {
    /// The row's name.
    pub name: String,
    /// The file it was read from.
    pub path: PathBuf,
    /// The task (the board's fixtures at their nominal poses).
    pub task: Task,
}

/// Every `*.json` board file in `dir`, in name order; a file that is not a
/// task is refused naming it.
pub fn read_boards(dir: &Path) -> Result<Vec<Board>, BenchError> {
    let problem = |what: String| BenchError::Input { problem: what };
    let entries = std::fs::read_dir(dir)
        .map_err(|e| problem(format!("--boards: reading {}: {e}", dir.display())))?;
    let mut paths: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && p.extension().is_some_and(|e| e == "json"))
        .collect();
    paths.sort();
    if paths.is_empty() {
        return Err(problem(format!(
            "--boards: no *.json board files in {}",
            dir.display()
        )));
    }
    paths
        .into_iter()
        .map(|path| {
            let task = read_task_file(&path).map_err(|e| problem(format!("{e}")))?;
            let name = path.file_stem().map_or_else(
                || path.display().to_string(),
                |s| s.to_string_lossy().into(),
            );
            Ok(Board { name, path, task })
        })
        .collect()
}

/// Runs one trial of `board`.
pub fn run_trial(run: &BenchRun, board: &Board, spec: &TrialSpec) -> TrialRecord {
    let started = Instant::now();
    let mut trial = SimTrial::of(run.options(board.task.clone(), spec.seed));
    trial.trees = run.trees();
    trial.params = run.params.clone();
    let outcome = match run_trial_on_sim(&board.task, &trial, |_| {}) {
        Ok(o) => o,
        Err(e) => return errored(spec, e.to_string(), started),
    };
    let v = &outcome.verdict;
    let reason = match (&v.not_judged, &v.failure) {
        (Some(why), _) => Some(format!("not judged: {why}")),
        (None, Some((_, why))) => Some(why.clone()),
        _ => None,
    };
    let judged = Judgement {
        success: v.success,
        failure_mode: v.failure.as_ref().map(|f| f.0),
        reason,
    };
    record(spec, &outcome, judged, started)
}

/// Table II over every board in `dir`.
pub fn run(run: &BenchRun, dir: &Path) -> Result<Report, BenchError> {
    let boards = read_boards(dir)?;
    let names: Vec<String> = boards.iter().map(|b| b.name.clone()).collect();
    let specs = run.specs(&names);
    Ok(run.sweep("pipeline", specs, |spec| {
        match boards.iter().find(|b| b.name == spec.row) {
            Some(board) => run_trial(run, board, spec),
            None => errored(spec, format!("no board {:?}", spec.row), Instant::now()),
        }
    }))
}
