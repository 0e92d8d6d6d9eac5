//! Safe ends, each way an execution can end: success, tree failure, cancel,
//! time limit, device error, a panicking node, shutdown. For every one the
//! mock's log shows the arm stopped as the last arm command (force mode ended
//! first when the end came in force mode) and, where the gripper held the
//! cable when the end came, no gripper command after it: the gripper keeps
//! holding.
//!
//! The ends strike while the gripper holds the cable (the baseline trees on
//! the scripted mock, which run the whole example task to success): a first
//! run finds the longest hold, and each stopped run ends in its middle. Force
//! mode at the end is checked wherever it is on (the panicking node in force
//! mode is `safety`'s test).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use cablebt::ControlConfig;
use cablebt::events::{ExecutionState, Fault};
use cablebt::execution::{Cell, Execution};
use cablebt::plan::SkillSet;
use cablebt_hw::mock::{ArmCommand, GripperCommand, MockRig};
use cablebt_hw::{Arm, ArmMode, Clock, Gripper, GripperStatus, HwError};

use crate::harness::{fast, scripted_mock};

fn example_task() -> cablebt_core::Task {
    cablebt_core::taskfile::parse_task_json(include_str!("../../examples/task.json")).unwrap()
}

fn wait_until_ended(execution: &Arc<Execution>) -> ExecutionState {
    let deadline = Instant::now() + Duration::from_secs(120);
    while !execution.state().is_terminal() {
        assert!(Instant::now() < deadline, "the execution never ended");
        std::thread::sleep(Duration::from_millis(2));
    }
    execution.state()
}

/// The middle of the longest time the gripper holds in a whole run on the
/// scripted mock (from a grasp to the next gripper command), rig s.
fn middle_of_the_longest_hold_s() -> f64 {
    let mock = scripted_mock();
    let cell = Cell::new(mock.rig(), SkillSet::baseline().unwrap(), fast());
    let execution = cell.start(&example_task()).unwrap();
    assert_eq!(wait_until_ended(&execution), ExecutionState::Succeeded);
    cell.shutdown();
    let commands = mock.gripper.commands();
    let (from_s, to_s) = commands
        .windows(2)
        .filter(|w| matches!(w[0].command, GripperCommand::Grasp { .. }))
        .map(|w| (w[0].t_s, w[1].t_s))
        .max_by(|a, b| (a.1 - a.0).total_cmp(&(b.1 - b.0)))
        .expect("the run grasps and lets go");
    println!("the longest hold: {from_s:.3} s to {to_s:.3} s");
    0.5 * (from_s + to_s)
}

/// The rig's clock, which, when first asked to advance to `at_s` or later,
/// says so and waits (up to 2 s) until the test has acted: the end strikes at
/// that moment, between two ticks.
struct Pause {
    inner: Arc<dyn Clock>,
    at_s: f64,
    reached: AtomicBool,
    go: AtomicBool,
}

impl Clock for Pause {
    fn now_s(&self) -> f64 {
        self.inner.now_s()
    }

    fn advance_to(&self, t_s: f64) -> Result<(), HwError> {
        if t_s >= self.at_s && !self.reached.swap(true, Ordering::SeqCst) {
            let deadline = Instant::now() + Duration::from_secs(2);
            while !self.go.load(Ordering::SeqCst) && Instant::now() < deadline {
                std::thread::sleep(Duration::from_micros(200));
            }
        }
        self.inner.advance_to(t_s)
    }
}

impl Pause {
    fn wait_reached(&self) {
        let deadline = Instant::now() + Duration::from_secs(120);
        while !self.reached.load(Ordering::SeqCst) {
            assert!(
                Instant::now() < deadline,
                "the run never reached {} s",
                self.at_s
            );
            std::thread::sleep(Duration::from_millis(1));
        }
    }
}

/// What the mock shows at the end: checks the arm and the gripper, prints them.
/// An arm command's name, for the printout.
fn name(command: &ArmCommand) -> &'static str {
    match command {
        ArmCommand::StreamPose(_) => "StreamPose",
        ArmCommand::SetForceMode(_) => "SetForceMode",
        ArmCommand::EndForceMode => "EndForceMode",
        ArmCommand::Stop => "Stop",
        ArmCommand::ResetProtectiveStop => "ResetProtectiveStop",
    }
}

/// `strike_s`: when the end came (no gripper command may follow it);
/// `holding`: the gripper held the cable then (and must still).
fn assert_safe_end(what: &str, mock: &MockRig, strike_s: Option<f64>, holding: bool) {
    let arm: Vec<(f64, ArmCommand)> = mock
        .arm
        .commands()
        .into_iter()
        .map(|c| (c.t_s, c.command))
        .collect();
    let tail: Vec<&'static str> = arm
        .iter()
        .rev()
        .take(3)
        .rev()
        .map(|(_, c)| name(c))
        .collect();
    let gripper = mock.gripper.commands();
    let gripper_state = mock.gripper.state().unwrap();
    let late_gripper: Vec<_> = strike_s
        .map(|t| gripper.iter().filter(|c| c.t_s > t).collect())
        .unwrap_or_default();
    println!(
        "{what}: last arm commands {tail:?}, arm mode {:?}, gripper {:?} at {:.1} N, \
         gripper commands after the end: {}",
        mock.arm.state().unwrap().mode,
        gripper_state.status,
        gripper_state.force_n,
        late_gripper.len()
    );
    assert_ne!(mock.arm.state().unwrap().mode, ArmMode::ForceMode, "{what}");
    let n = arm.len();
    assert!(n >= 2, "{what}: {arm:?}");
    assert_eq!(arm[n - 1].1, ArmCommand::Stop, "{what}: {tail:?}");
    // In force mode when the end came: it is ended before the stop.
    let last_set = arm
        .iter()
        .rposition(|(_, c)| matches!(c, ArmCommand::SetForceMode(_)));
    let last_end = arm
        .iter()
        .rposition(|(_, c)| *c == ArmCommand::EndForceMode);
    if let Some(set) = last_set
        && last_end.is_none_or(|end| end < set || end == n - 2)
    {
        assert_eq!(arm[n - 2].1, ArmCommand::EndForceMode, "{what}: {tail:?}");
    }
    if holding {
        assert_eq!(
            gripper_state.status,
            GripperStatus::Holding,
            "{what}: the gripper let go"
        );
    }
    if strike_s.is_some() {
        assert!(
            late_gripper.is_empty(),
            "{what}: gripper commanded after the end: {late_gripper:?}"
        );
    }
}

/// A paused cell: the scripted mock with the baseline trees, its clock paused
/// at `at_s`, and `faults_json` (a config's `faults` section) injected.
fn cell_at(
    at_s: f64,
    faults_json: Option<&str>,
    control: ControlConfig,
) -> (MockRig, Cell, Arc<Pause>) {
    let mock = scripted_mock();
    let mut rig = mock.rig();
    if let Some(faults) = faults_json {
        let config = cablebt::ServerConfig::from_json(&format!(
            r#"{{"backend": {{"type": "mock"}}, "faults": {faults}}}"#
        ))
        .unwrap();
        rig = config.inject_faults(rig).unwrap();
    }
    let pause = Arc::new(Pause {
        inner: rig.clock.clone(),
        at_s,
        reached: AtomicBool::new(false),
        go: AtomicBool::new(faults_json.is_some()),
    });
    rig.clock = pause.clone();
    let cell = Cell::new(rig, SkillSet::baseline().unwrap(), control);
    (mock, cell, pause)
}

#[test]
fn every_end_leaves_the_arm_stopped_out_of_force_mode_and_the_gripper_holding() {
    let strike_s = middle_of_the_longest_hold_s();
    println!("the ends strike at {strike_s:.3} s");

    // Success: the arm stopped after the tree's last motion.
    {
        let mock = scripted_mock();
        let cell = Cell::new(mock.rig(), SkillSet::baseline().unwrap(), fast());
        let execution = cell.start(&example_task()).unwrap();
        assert_eq!(wait_until_ended(&execution), ExecutionState::Succeeded);
        assert_safe_end("success", &mock, None, false);
        cell.shutdown();
    }

    // Tree failure: the plain mock has no board to feel and no cable to hold;
    // the first pivot gives up. The gripper is not commanded at the end.
    {
        let mock = MockRig::cell_like();
        let cell = Cell::new(mock.rig(), SkillSet::standard().unwrap(), fast());
        let execution = cell.start(&example_task()).unwrap();
        assert_eq!(wait_until_ended(&execution), ExecutionState::Aborted);
        assert_eq!(execution.snapshot().fault, Some(Fault::TreeFailed));
        let ended_s = mock.clock.now_s();
        assert_safe_end("tree failure", &mock, Some(ended_s - 1e-9), false);
        cell.shutdown();
    }

    // Cancel.
    {
        let (mock, cell, pause) = cell_at(strike_s, None, fast());
        let execution = cell.start(&example_task()).unwrap();
        pause.wait_reached();
        cell.cancel(execution.id()).unwrap();
        pause.go.store(true, Ordering::SeqCst);
        assert_eq!(wait_until_ended(&execution), ExecutionState::Canceled);
        assert_safe_end("cancel", &mock, Some(strike_s), true);
        cell.shutdown();
    }

    // Time limit.
    {
        let control = ControlConfig {
            max_duration_s: strike_s,
            ..fast()
        };
        let (mock, cell, _pause) = cell_at(f64::INFINITY, None, control);
        let execution = cell.start(&example_task()).unwrap();
        assert_eq!(wait_until_ended(&execution), ExecutionState::Aborted);
        assert_eq!(execution.snapshot().fault, Some(Fault::TimeLimit));
        assert_safe_end("time limit", &mock, Some(strike_s - 0.01), true);
        cell.shutdown();
    }

    // A device error (the arm's link lost).
    {
        let faults = format!(
            r#"{{"failures": [{{"call": {{"arm": "state"}}, "when": {{"from": {{"at_s": {strike_s}}}}},
                "kind": "Communication", "detail": "RTDE link lost"}}]}}"#
        );
        let (mock, cell, _pause) = cell_at(f64::INFINITY, Some(&faults), fast());
        let execution = cell.start(&example_task()).unwrap();
        assert_eq!(wait_until_ended(&execution), ExecutionState::Aborted);
        let snapshot = execution.snapshot();
        println!(
            "device error: {:?} {:?}",
            snapshot.fault, snapshot.failure_reason
        );
        assert_eq!(snapshot.fault, Some(Fault::Communication));
        assert_safe_end("device error", &mock, Some(strike_s), true);
        cell.shutdown();
    }

    // A node that panics (a driver call).
    {
        let faults = format!(
            r#"{{"panics": [{{"call": {{"arm": "state"}}, "when": {{"from": {{"at_s": {strike_s}}}}}}}]}}"#
        );
        let (mock, cell, _pause) = cell_at(f64::INFINITY, Some(&faults), fast());
        let execution = cell.start(&example_task()).unwrap();
        assert_eq!(wait_until_ended(&execution), ExecutionState::Aborted);
        assert_eq!(execution.snapshot().fault, Some(Fault::NodePanic));
        assert_safe_end("node panic", &mock, Some(strike_s), true);
        cell.shutdown();
    }

    // Shutdown: the run is released once the shutdown has begun.
    {
        let (mock, cell, pause) = cell_at(strike_s, None, fast());
        let cell = Arc::new(cell);
        let execution = cell.start(&example_task()).unwrap();
        pause.wait_reached();
        let stopping = {
            let cell = cell.clone();
            std::thread::spawn(move || cell.shutdown())
        };
        std::thread::sleep(Duration::from_millis(50));
        pause.go.store(true, Ordering::SeqCst);
        stopping.join().unwrap();
        assert_eq!(execution.state(), ExecutionState::Aborted);
        assert_eq!(execution.snapshot().fault, Some(Fault::Shutdown));
        assert_safe_end("shutdown", &mock, Some(strike_s), true);
    }
}
