//! slot: above the slot along its axis, straight down; on an in-plane torque
//! spike wiggle across the slot while descending until the torque clears, then
//! straight down again; a bounded number of wiggles; let go.

use cablebt_hw::mock::{GripperCommand, MockRig};
use cablebt_hw::{ArmCall, GripperCall};
use cablebt_skills::{NodeStatus, PortValue, Tree, TreeDef};
use nalgebra::Vector3;
use parking_lot::Mutex;

use super::DT;
use crate::harness::{
    activations, arm_calls, assert_within_speed_limits, count_reached, gripper_calls,
    gripper_commands, holding_at, pad_from_gripper, pose_literal, reached, run, shipped,
    tcp_in_board, tool_down_at,
};

use ArmCall::{Stop, StreamPose};

/// The slot at (0.30, 0.20) along B's x, the cable held from (0.25, 0.20, 5 cm).
/// Below `wall_z` the cable presses on a wall (0.006 N m) until the wiggle has
/// moved it `clear_m` sideways (never, if `None`).
fn slot(
    wall_z: Option<f64>,
    clear_m: Option<f64>,
    extra: &[(&str, &str)],
) -> (MockRig, Tree, TreeDef, NodeStatus) {
    let mock = MockRig::new();
    let start = tool_down_at(0.25, 0.20, 0.05, 0.0);
    holding_at(&mock, &start);
    let resolved = Mutex::new(false);
    mock.touch.script_fn(move |_, arm, g| {
        let mut st = pad_from_gripper(g);
        let p = tcp_in_board(arm).translation.vector;
        let Some(wall_z) = wall_z else { return st };
        let mut r = resolved.lock();
        if p.z < wall_z && clear_m.is_some_and(|c| (p.y - 0.20).abs() > c) {
            *r = true;
        }
        if p.z < wall_z && !*r {
            st.torque_nm = 0.006;
        }
        st
    });
    let mut ports = vec![
        ("fixture", "0.30;0.20;0"),
        ("prev_fixture", "0.15;0.20;0"),
        ("next_fixture", "0.45;0.20;0"),
        ("end_pose", "{end}"),
    ];
    let start = pose_literal(&start);
    ports.push(("start_pose", start.as_str()));
    ports.extend_from_slice(extra);
    let (mut tree, def) = shipped(&mock, "slot", &ports);
    let (status, _) = run(&mock, &mut tree, DT, 60.0);
    (mock, tree, def, status)
}

/// Where the TCP holds the cable: 3 cm past the slot's far end along its axis.
fn held_x() -> f64 {
    0.30 + cablebt_core::spec::slot::HALF_LENGTH_M + 0.03
}

#[test]
fn slot_goes_straight_down_when_nothing_is_in_the_way() {
    let (mock, mut tree, def, status) = slot(None, None, &[]);
    assert_eq!(status, NodeStatus::Success, "{:?}", tree.failure_reason());
    assert_eq!(
        arm_calls(&mock),
        vec![StreamPose],
        "above, then down, never stopped"
    );
    assert_eq!(
        gripper_calls(&mock),
        vec![GripperCall::Release, GripperCall::Stop],
        "already held firmly; let go once in the slot"
    );
    let trace = tree.drain_trace();
    let down = &activations(&mock, &trace, &def, "down into the slot")[0];
    assert!(
        down.iter()
            .all(|p| (p.translation.x - held_x()).abs() < 1e-9
                && (p.translation.y - 0.20).abs() < 1e-9),
        "straight down along the slot's axis"
    );
    assert!(activations(&mock, &trace, &def, "wiggle down").is_empty());
    let Some(PortValue::Pose3(end)) = tree.blackboard("end") else {
        panic!("no end pose")
    };
    assert!((end.translation.vector - Vector3::new(held_x(), 0.20, 0.012)).norm() < 1e-3);
    assert_within_speed_limits(&mock);
}

/// Below 3 cm the cable hits a wall until the wiggle has moved it 1.5 mm sideways.
#[test]
fn slot_wiggles_on_a_torque_spike_until_it_clears_then_descends() {
    let (mock, mut tree, def, status) = slot(Some(0.03), Some(0.0015), &[]);
    assert_eq!(status, NodeStatus::Success, "{:?}", tree.failure_reason());
    // above and down; stopped by the spike; wiggle down; stopped when it clears; down again.
    assert_eq!(
        arm_calls(&mock),
        vec![StreamPose, Stop, StreamPose, Stop, StreamPose]
    );
    assert_eq!(
        gripper_calls(&mock),
        vec![GripperCall::Release, GripperCall::Stop],
        "let go once in the slot"
    );
    let trace = tree.drain_trace();
    let downs = activations(&mock, &trace, &def, "down into the slot");
    assert_eq!(downs.len(), 2);
    let hit = downs[0].last().unwrap().translation.z;
    assert!(
        (0.0295..0.03).contains(&hit),
        "stopped at the wall, {hit} m"
    );
    let wiggle = &activations(&mock, &trace, &def, "wiggle down")[0];
    let side = wiggle
        .iter()
        .map(|p| (p.translation.y - 0.20).abs())
        .fold(0.0, f64::max);
    assert!(
        (0.0015..=0.0021).contains(&side),
        "wiggled {side} m across the slot"
    );
    assert!(
        wiggle
            .iter()
            .all(|p| (p.translation.x - held_x()).abs() < 1e-9),
        "the wiggle is across the slot only"
    );
    assert!(
        wiggle
            .windows(2)
            .all(|w| w[1].translation.z < w[0].translation.z),
        "descending all the while"
    );
    let Some(PortValue::Pose3(end)) = tree.blackboard("end") else {
        panic!("no end pose")
    };
    assert!(
        (end.translation.vector - Vector3::new(held_x(), 0.20, 0.012)).norm() < 0.001,
        "{end}"
    );
    assert_within_speed_limits(&mock);
    assert!(reached(
        &trace,
        &def,
        "cable hits a wall",
        NodeStatus::Success
    ));
    assert!(
        reached(&trace, &def, "wiggle down", NodeStatus::Idle),
        "the wiggle was halted when the torque cleared"
    );
}

/// A wall the wiggle never clears: `max_wiggles` wiggles of at most 5 mm down
/// each, then Failure with the count, still holding the cable.
#[test]
fn slot_gives_up_after_max_wiggles_without_letting_go() {
    let (mock, mut tree, def, status) = slot(Some(0.03), None, &[("max_wiggles", "3")]);
    assert_eq!(status, NodeStatus::Failure);
    let reason = tree.failure_reason().unwrap();
    assert!(
        reason.starts_with("RetryUntilSuccessful \"descend, wiggling on torque\"")
            && reason.contains("gave up after 3 attempts"),
        "{reason}"
    );
    let trace = tree.drain_trace();
    let wiggles = activations(&mock, &trace, &def, "wiggle down");
    assert_eq!(wiggles.len(), 3);
    for w in &wiggles {
        let dz = w[0].translation.z - w.last().unwrap().translation.z;
        assert!(dz <= 0.005 + 1e-9 && dz > 0.0049, "wiggled {dz} m down");
    }
    assert_eq!(
        count_reached(&trace, &def, "wiggle down", NodeStatus::Success),
        3,
        "each wiggle ran its whole descent"
    );
    assert!(
        !gripper_commands(&mock)
            .iter()
            .any(|c| matches!(c, GripperCommand::Release { .. })),
        "the cable is not let go"
    );
    assert!(tree.blackboard("end").is_none());
}

/// The issue: "confirm by touch that the cable is seated (a lateral tug that
/// the walls resist) before release; a bounded redo when it is not". Here the
/// cable reaches the bottom but lies on the slot's rim: a tug across the slot
/// meets no wall torque, so the slot must not let go. Today it releases at the
/// bottom of the descent unchecked.
#[test]
#[ignore = "not yet in the tree: no seated check (a lateral tug the walls resist) before release, no redo"]
fn slot_checks_the_cable_is_seated_before_letting_go() {
    // No wall anywhere: nothing resists a tug, so the cable is not in the slot.
    let (mock, mut tree, def, status) = slot(None, None, &[]);
    assert_eq!(
        status,
        NodeStatus::Failure,
        "an unseated cable is not handed off"
    );
    let trace = tree.drain_trace();
    let t_down =
        crate::harness::times_reached(&trace, &def, "down into the slot", NodeStatus::Success)[0];
    let tug = crate::harness::streamed_in_board(&mock)
        .into_iter()
        .filter(|(t, _)| *t > t_down)
        .map(|(_, p)| (p.translation.y - 0.20).abs())
        .fold(0.0, f64::max);
    assert!(tug > 0.001, "a lateral tug of {tug} m after the descent");
    assert!(
        !gripper_commands(&mock)
            .iter()
            .any(|c| matches!(c, GripperCommand::Release { .. })),
        "not let go"
    );
}

/// The issue's hand-offs: "a re-tension branch catches a cable that slackened
/// between primitives (the paper's failure mode C)". Here the cable from the
/// previous fixture has 12 cm of slack at the start, 1.5 cm more than the move
/// above the slot takes up; the slot must take the rest up (pull until the
/// tension rises) before it lays the cable into the channel. Today it descends
/// with the cable slack.
#[test]
#[ignore = "not yet in the tree: no re-tension branch before the descent"]
fn slot_retensions_a_slack_cable_before_descending() {
    let mock = MockRig::new();
    let start = tool_down_at(0.25, 0.20, 0.05, 0.0);
    holding_at(&mock, &start);
    let mut cable = super::Cable::from(nalgebra::Vector2::new(0.15, 0.20));
    cable.slack_m = 0.12;
    let felt = std::sync::Arc::new(Mutex::new(Vec::<(f64, f64)>::new()));
    let log = felt.clone();
    cable.script(&mock, move |t, _, _, st| log.lock().push((t, st.shear_n.x)));
    let start = pose_literal(&start);
    let (mut tree, def) = shipped(
        &mock,
        "slot",
        &[
            ("fixture", "0.30;0.20;0"),
            ("prev_fixture", "0.15;0.20;0"),
            ("next_fixture", "0.45;0.20;0"),
            ("start_pose", start.as_str()),
            ("end_pose", "{end}"),
        ],
    );
    let (status, _) = run(&mock, &mut tree, DT, 60.0);
    assert_eq!(status, NodeStatus::Success, "{:?}", tree.failure_reason());
    let trace = tree.drain_trace();
    let t_down =
        crate::harness::times_reached(&trace, &def, "down into the slot", NodeStatus::Running)[0];
    let tension = felt
        .lock()
        .iter()
        .rfind(|(t, _)| *t <= t_down)
        .map(|(_, f)| *f)
        .unwrap_or(0.0);
    assert!(tension > 0.5, "descended with {tension} N on the cable");
}

/// The issue: "plan the entry line from the slot's pose and the previous
/// fixture, bring the cable there by following it". Today the slot carries the
/// held cable to the entry pose in one move, without following it (no loosen
/// and regrip on the way).
#[test]
#[ignore = "not yet in the tree: the slot does not follow the cable to its entry line"]
fn slot_follows_the_cable_to_its_entry_line() {
    let (mock, mut tree, def, status) = slot(None, None, &[]);
    assert_eq!(status, NodeStatus::Success, "{:?}", tree.failure_reason());
    let trace = tree.drain_trace();
    let t_above = crate::harness::times_reached(
        &trace,
        &def,
        "above the slot, along its axis",
        NodeStatus::Running,
    )[0];
    let before: Vec<GripperCall> = mock
        .gripper
        .commands()
        .iter()
        .filter(|c| c.t_s <= t_above)
        .map(|c| c.command.call())
        .collect();
    assert!(
        before.contains(&GripperCall::Release) && before.contains(&GripperCall::Grasp),
        "followed (loosened and regripped) on the way: {before:?}"
    );
}
