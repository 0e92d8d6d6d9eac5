//! Safe ends: whatever ends an execution, the running nodes are halted and the
//! arm is left stopped with force mode ended; the gripper keeps holding.

use std::sync::Arc;
use std::time::{Duration, Instant};

use cablebt::events::ExecutionState;
use cablebt::execution::{Cell, Execution};
use cablebt::plan::SkillSet;
use cablebt_hw::mock::{ArmCommand, MockRig};
use cablebt_hw::{
    Arm, ArmMode, ForceModeCommand, HwError, TactileState, TactileStateSource, Twist, Wrench,
};
use nalgebra::{Isometry3, Vector3};

use crate::harness::{fast, script_whole_task};

/// A touch source whose every read panics: a node that panics mid-tick.
struct PanickingTouch;

impl TactileStateSource for PanickingTouch {
    fn tactile_state(&self, _now_s: f64) -> Result<TactileState, HwError> {
        panic!("injected: the tactile node fell over");
    }
}

fn wait_until_ended(execution: &Arc<Execution>) -> ExecutionState {
    let deadline = Instant::now() + Duration::from_secs(60);
    while !execution.state().is_terminal() {
        assert!(Instant::now() < deadline, "the execution never ended");
        std::thread::sleep(Duration::from_millis(5));
    }
    execution.state()
}

fn example_task() -> cablebt_core::Task {
    cablebt_core::taskfile::parse_task_json(include_str!("../../examples/task.json")).unwrap()
}

#[test]
fn a_node_that_panics_in_force_mode_aborts_and_leaves_the_arm_stopped_out_of_force_mode() {
    let mock = MockRig::cell_like();
    script_whole_task(&mock);
    // The arm is in force mode when the node panics.
    mock.arm
        .set_force_mode(&ForceModeCommand {
            task_frame_in_base: Isometry3::identity(),
            selection: [false, false, true, false, false, false],
            wrench_in_task: Wrench {
                force_n: Vector3::new(0.0, 0.0, 2.0),
                torque_nm: Vector3::zeros(),
            },
            compliant_speed_limit: Twist {
                linear_m_per_s: Vector3::new(0.0, 0.0, 0.01),
                angular_rad_per_s: Vector3::zeros(),
            },
        })
        .unwrap();
    let mut rig = mock.rig();
    rig.touch = Arc::new(PanickingTouch);
    let cell = Cell::new(rig, SkillSet::standard().unwrap(), fast());
    let execution = cell.start(&example_task()).unwrap();
    assert_eq!(wait_until_ended(&execution), ExecutionState::Aborted);
    let reason = execution.snapshot().failure_reason.unwrap_or_default();
    assert!(reason.contains("a node panicked: injected"), "{reason}");

    let commands: Vec<ArmCommand> = mock.arm.commands().into_iter().map(|c| c.command).collect();
    let n = commands.len();
    assert!(n >= 2, "{commands:?}");
    assert_eq!(
        commands[n - 2..],
        [ArmCommand::EndForceMode, ArmCommand::Stop],
        "the last arm commands: {:?}",
        &commands[n.saturating_sub(5)..]
    );
    assert_ne!(mock.arm.state().unwrap().mode, ArmMode::ForceMode);
    // Nothing opened the gripper at the end: it keeps what it holds.
    cell.shutdown();
}

#[test]
fn a_cancelled_execution_ends_with_the_arm_stopped() {
    let mock = MockRig::cell_like();
    script_whole_task(&mock);
    let cell = Cell::new(
        mock.rig(),
        SkillSet::standard().unwrap(),
        crate::harness::realtime(),
    );
    let execution = cell.start(&example_task()).unwrap();
    // Let it move first.
    let deadline = Instant::now() + Duration::from_secs(20);
    while !mock
        .arm
        .commands()
        .iter()
        .any(|c| matches!(c.command, ArmCommand::StreamPose(_)))
    {
        assert!(Instant::now() < deadline, "the arm never moved");
        std::thread::sleep(Duration::from_millis(5));
    }
    cell.cancel(execution.id()).unwrap();
    assert_eq!(wait_until_ended(&execution), ExecutionState::Canceled);
    let last = mock.arm.commands().last().map(|c| c.command);
    assert_eq!(last, Some(ArmCommand::Stop));
    cell.shutdown();
}
