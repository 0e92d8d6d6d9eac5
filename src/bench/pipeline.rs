//! Table II: every board of a folder run end to end, trials each, from the
//! drawn starting layout; success is the referee's whole-task verdict after
//! the runner's release, and a failure is filed under its mode (A to D).
//!
//! Two modes ([`PipelineMode`]): `gt` runs the board's own task (its
//! fixtures at their nominal poses, Table II's GT rows); `vision` renders the
//! trial's scene with the simulated Kinect (the camera's true mount drawn off
//! the nominal as the spec's noise table says), parses it with
//! `cablebt-vision` given only the nominal camera pose, and runs the parsed
//! task on the true board (Table II's Vision + Tactile row). A scene that
//! does not parse is a failure of its own kind, [`PARSE_FAILURE_MODE`], its
//! reason the parser's error; every parse is also checked against the
//! trial's true fixtures ([`ParseCheck`]), apart from whether the run
//! succeeds.

use std::path::{Path, PathBuf};
use std::time::Instant;

use cablebt_core::Task;
use cablebt_core::taskfile::read_task_file;

use cablebt_core::{FixtureType, frames::board_from_camera_nominal};
use cablebt_sim::Scenario;

use super::trial::{BenchRun, Judgement, errored, record};
use super::{BenchError, ParseCheck, Report, TrialRecord, TrialSpec};
use crate::run::{SimTrial, run_trial_on_sim};

/// What a pipeline trial runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PipelineMode {
    /// The board's own task (ground truth).
    #[default]
    Gt,
    /// The task parsed from the rendered scene.
    Vision,
}

impl std::str::FromStr for PipelineMode {
    type Err = BenchError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "gt" => Ok(Self::Gt),
            "vision" => Ok(Self::Vision),
            other => Err(BenchError::Input {
                problem: format!("--mode: expected gt or vision, got {other:?}"),
            }),
        }
    }
}

impl PipelineMode {
    /// The benchmark's name in the report.
    pub fn benchmark(self) -> &'static str {
        match self {
            Self::Gt => "pipeline",
            Self::Vision => "pipeline-vision",
        }
    }

    /// A board's row name in the report.
    pub fn row(self, board: &str) -> String {
        match self {
            Self::Gt => board.to_owned(),
            Self::Vision => format!("{board} (vision)"),
        }
    }
}

/// The failure mode a report gives a trial whose scene did not parse.
pub const PARSE_FAILURE_MODE: &str = "parse";

/// A parse counts as right within this of every fixture's true position, m ...
pub const PARSE_POSITION_BOUND_M: f64 = 0.003;
/// ... and this of every START's, SLOT's and CONNECTOR's true yaw, rad (the
/// issue's 3 mm and 3 degrees).
pub const PARSE_YAW_BOUND_RAD: f64 = 3.0 * std::f64::consts::PI / 180.0;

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

/// Runs one trial of `board`, its board's own task.
pub fn run_trial(run: &BenchRun, board: &Board, spec: &TrialSpec) -> TrialRecord {
    run_task(run, board, &board.task, spec, Instant::now())
}

/// Runs `task` on the trial's world of `board`.
fn run_task(
    run: &BenchRun,
    board: &Board,
    task: &Task,
    spec: &TrialSpec,
    started: Instant,
) -> TrialRecord {
    let mut trial = SimTrial::of(run.options(board.task.clone(), spec.seed));
    trial.trees = run.trees();
    trial.params = run.params.clone();
    let mut trace = run.trace();
    trace.note(|| {
        format!(
            "board: {}",
            serde_json::to_string(&board.task).unwrap_or_default()
        )
    });
    let outcome = match run_trial_on_sim(task, &trial, |e| trace.record(e)) {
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
    run.write_trace(spec, trace, &outcome, judged.reason.as_deref());
    record(spec, &outcome, judged, started)
}

/// Checks a parsed task against the scenario's true fixtures: types and
/// order exact, wraps right, poses within [`PARSE_POSITION_BOUND_M`] and
/// [`PARSE_YAW_BOUND_RAD`].
pub fn check_parse(task: &Task, scenario: &Scenario, parse_s: f64) -> ParseCheck {
    let mut check = ParseCheck {
        ok: false,
        max_position_m: 0.0,
        max_yaw_rad: 0.0,
        problem: None,
        parse_s,
    };
    let kinds: Vec<_> = task.route.iter().map(|f| f.kind).collect();
    let truth: Vec<_> = scenario.fixtures.iter().map(|f| Some(f.kind)).collect();
    if kinds != truth {
        check.problem = Some(format!("types/order {kinds:?}, truth {truth:?}"));
        return check;
    }
    for (f, t) in task.route.iter().zip(&scenario.fixtures) {
        let d = (f.pose.x - t.actual_pose.x).hypot(f.pose.y - t.actual_pose.y);
        check.max_position_m = check.max_position_m.max(d);
        if t.kind == FixtureType::Pivot {
            if f.wrap != t.wrap && check.problem.is_none() {
                check.problem = Some(format!("{}: wrap {:?}, truth {:?}", t.id, f.wrap, t.wrap));
            }
        } else {
            let y = cablebt_core::frames::wrap_angle(f.pose.yaw - t.actual_pose.yaw).abs();
            check.max_yaw_rad = check.max_yaw_rad.max(y);
        }
    }
    if check.problem.is_none() {
        if check.max_position_m > PARSE_POSITION_BOUND_M {
            check.problem = Some(format!(
                "position off by {:.2} mm",
                check.max_position_m * 1e3
            ));
        } else if check.max_yaw_rad > PARSE_YAW_BOUND_RAD {
            check.problem = Some(format!(
                "yaw off by {:.2} deg",
                check.max_yaw_rad.to_degrees()
            ));
        }
    }
    check.ok = check.problem.is_none();
    check
}

/// Renders, parses and runs one Vision + Tactile trial of `board`.
pub fn run_vision_trial(run: &BenchRun, board: &Board, spec: &TrialSpec) -> TrialRecord {
    let started = Instant::now();
    // The trial's world, as the run below draws it from the same board and seed.
    let scenario = Scenario::draw(&board.task, spec.seed);
    let dir = std::env::temp_dir().join(format!(
        "cablebt-bench-vision-{}-{}-{}",
        std::process::id(),
        board.name,
        spec.index
    ));
    let scene = cablebt_sim::sensors::render::render_scenario(&scenario, &dir)
        .map_err(|e| format!("rendering the scene: {e}"))
        .and_then(|_| {
            cablebt_vision::read_scene(&dir).map_err(|e| format!("reading the scene: {e}"))
        });
    if let Err(e) = std::fs::remove_dir_all(&dir) {
        tracing::warn!("cannot remove {}: {e}", dir.display());
    }
    let mut scene = match scene {
        Ok(scene) => scene,
        Err(problem) => return errored(spec, problem, started),
    };
    // The parser knows the camera's nominal mount only.
    scene.board_from_camera = board_from_camera_nominal();
    let parse_started = Instant::now();
    let parsed = cablebt_vision::parse_scene(
        &scene,
        &board.task.board_id,
        &cablebt_vision::VisionParams::default(),
    );
    let parse_s = parse_started.elapsed().as_secs_f64();
    let parsed = match parsed {
        Ok(parsed) => parsed,
        Err(e) => {
            return TrialRecord {
                failure_mode: Some(PARSE_FAILURE_MODE.to_owned()),
                reason: Some(format!("parse failed: {e}")),
                parse: Some(ParseCheck {
                    ok: false,
                    max_position_m: f64::NAN,
                    max_yaw_rad: f64::NAN,
                    problem: Some(e.to_string()),
                    parse_s,
                }),
                ..errored(spec, String::new(), started)
            };
        }
    };
    let check = check_parse(&parsed.task, &scenario, parse_s);
    tracing::info!(
        board = %board.name,
        seed = spec.seed,
        ok = check.ok,
        position_mm = check.max_position_m * 1e3,
        yaw_deg = check.max_yaw_rad.to_degrees(),
        "parsed the scene"
    );
    TrialRecord {
        parse: Some(check),
        ..run_task(run, board, &parsed.task, spec, started)
    }
}

/// Table II over every board in `dir`, the boards' own tasks.
pub fn run(run: &BenchRun, dir: &Path) -> Result<Report, BenchError> {
    run_mode(run, dir, PipelineMode::Gt)
}

/// Table II over every board in `dir`, in `mode`.
pub fn run_mode(run: &BenchRun, dir: &Path, mode: PipelineMode) -> Result<Report, BenchError> {
    let boards = read_boards(dir)?;
    let names: Vec<String> = boards.iter().map(|b| mode.row(&b.name)).collect();
    let specs = run.specs(&names);
    Ok(run.sweep(mode.benchmark(), specs, |spec| {
        match boards.iter().find(|b| mode.row(&b.name) == spec.row) {
            Some(board) => match mode {
                PipelineMode::Gt => run_trial(run, board, spec),
                PipelineMode::Vision => run_vision_trial(run, board, spec),
            },
            None => errored(spec, format!("no board {:?}", spec.row), Instant::now()),
        }
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn truth_task(scenario: &Scenario) -> Task {
        Task {
            board_id: scenario.task.board_id.clone(),
            route: scenario
                .fixtures
                .iter()
                .map(|f| cablebt_core::Fixture {
                    id: f.id.clone(),
                    kind: Some(f.kind),
                    pose: f.actual_pose,
                    wrap: f.wrap,
                })
                .collect(),
        }
    }

    #[test]
    fn modes_parse_and_name_their_rows() {
        assert_eq!("vision".parse(), Ok(PipelineMode::Vision));
        assert_eq!("gt".parse(), Ok(PipelineMode::Gt));
        let err = "sim".parse::<PipelineMode>().unwrap_err();
        assert!(err.to_string().contains("--mode"), "{err}");
        assert_eq!(PipelineMode::Vision.row("board1"), "board1 (vision)");
        assert_eq!(PipelineMode::Vision.benchmark(), "pipeline-vision");
        assert_eq!(PipelineMode::Gt.benchmark(), "pipeline");
    }

    #[test]
    fn a_parse_is_right_only_within_the_bounds() {
        let task =
            read_task_file(&Path::new(env!("CARGO_MANIFEST_DIR")).join("boards/board1.json"))
                .unwrap();
        let scenario = Scenario::draw(&task, 3);
        let exact = truth_task(&scenario);
        assert!(check_parse(&exact, &scenario, 0.1).ok);
        let mut turned = exact.clone();
        turned.route[0].pose.yaw += 4f64.to_radians();
        let check = check_parse(&turned, &scenario, 0.1);
        println!("{check:?}");
        assert!(!check.ok && check.problem.as_deref().unwrap_or("").contains("yaw"));
        let mut moved = exact.clone();
        moved.route[1].pose.x += 0.004;
        assert!(!check_parse(&moved, &scenario, 0.1).ok);
        let mut swapped = exact.clone();
        swapped.route.swap(1, 2);
        let check = check_parse(&swapped, &scenario, 0.1);
        assert!(!check.ok && check.problem.as_deref().unwrap_or("").contains("order"));
    }
}
