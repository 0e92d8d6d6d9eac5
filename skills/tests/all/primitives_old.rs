//! Each first-version primitive subtree ticked against the mock rig: scripted
//! tactile states drive its state transitions, and the commands sent to the arm
//! and the gripper are checked. Every run goes through the speed and workspace
//! limits.

use std::f64::consts::{FRAC_PI_2, PI};

use cablebt_hw::mock::{GripperCommand, MockRig};
use cablebt_hw::{ArmCall, ArmMode, GripperCall, GripperStatus};
use cablebt_skills::{NodeStatus, PortValue};
use nalgebra::Vector2;
use parking_lot::Mutex;

use crate::harness::{
    arm_calls, assert_within_speed_limits, gripper_calls, gripper_commands, holding_at,
    pad_from_gripper, pose_literal, reached, run, shipped, streamed_after, streamed_in_board,
    tcp_in_board, tool_down_at,
};

use ArmCall::{EndForceMode, SetForceMode, Stop, StreamPose};

const DT: f64 = 0.004;

/// Follow from a START at (0.10, 0.20): the cable is anchored at the clamp's exit
/// with 5 cm of slack, then pulls back at 40 N/m. The first pull stops when the
/// tension crosses 0.8 N, the gripper loosens and slides; the second cycle finds
/// the cable already taut, loosens, slides the rest and arrives.
#[test]
fn follow_grips_pulls_until_taut_loosens_and_slides_until_it_arrives() {
    let mock = MockRig::new();
    mock.gripper.set_part(Some(0.004));
    let anchor = Vector2::new(0.12, 0.20);
    mock.touch.script_fn(move |_, arm, g| {
        let mut s = pad_from_gripper(g);
        let tcp = tcp_in_board(arm).translation.vector.xy();
        let d = (tcp - anchor).norm();
        if g.status == GripperStatus::Holding && d > 0.05 {
            s.shear_n.x = 40.0 * (d - 0.05);
        }
        s
    });
    let home = tool_down_at(0.30, 0.225, 0.15, 0.0);
    let (mut tree, def) = shipped(
        &mock,
        "follow",
        &[
            ("fixture", "0.10;0.20;0"),
            ("prev_fixture", "0.10;0.20;0"),
            ("next_fixture", "0.30;0.20;0"),
            ("start_pose", &pose_literal(&home)),
            ("end_pose", "{end}"),
            ("step_m", "0.02"),
        ],
    );
    let (status, _) = run(&mock, &mut tree, DT, 60.0);
    assert_eq!(status, NodeStatus::Success, "{:?}", tree.failure_reason());
    assert_eq!(
        gripper_calls(&mock),
        vec![
            GripperCall::MoveTo,
            GripperCall::Grasp,
            GripperCall::Release,
            GripperCall::Stop,
            GripperCall::Grasp,
            GripperCall::Release,
            GripperCall::Stop
        ],
        "open, then two cycles of grip and loosen"
    );
    assert_eq!(
        arm_calls(&mock),
        vec![StreamPose, Stop, StreamPose],
        "the pull is stopped by tension, then slides"
    );
    // The pull stopped where the tension crossed 0.8 N: 7 cm from the anchor.
    let stop_t = mock
        .arm
        .commands()
        .iter()
        .find(|c| c.command.call() == Stop)
        .unwrap()
        .t_s;
    let at_stop = streamed_in_board(&mock)
        .into_iter()
        .rfind(|(t, _)| *t <= stop_t)
        .unwrap()
        .1;
    let d = (at_stop.translation.vector.xy() - anchor).norm();
    assert!(
        (0.070..0.0705).contains(&d),
        "pull stopped {d} m from the anchor"
    );
    // It ends at the target 8 cm out from the grasp, and hands the pose on.
    let Some(PortValue::Pose3(end)) = tree.blackboard("end") else {
        panic!("no end pose handed off")
    };
    assert!(
        (end.translation.vector - nalgebra::Vector3::new(0.22, 0.20, 0.02)).norm() < 0.003,
        "{end}"
    );
    assert_within_speed_limits(&mock);
    let trace = tree.drain_trace();
    assert!(reached(&trace, &def, "taut", NodeStatus::Success));
    assert!(
        reached(&trace, &def, "pull toward the target", NodeStatus::Idle),
        "the pull was halted"
    );
}

/// The pad for the pivot: the held cable, a clockwise torque once the tilted
/// fingertips bring the cable onto the board (TCP below 12 mm), and a tension
/// once the low sweep brings the cable within 1 cm of the peg's side.
fn pivot_world(mock: &MockRig, s: f64, lose_cable_at_peg: bool, board_after_retry: bool) {
    let phase = Mutex::new((false, false));
    mock.touch.script_fn(move |_, arm, g| {
        let mut st = pad_from_gripper(g);
        let p = tcp_in_board(arm).translation.vector;
        let mut ph = phase.lock();
        if p.z < 0.0055 {
            ph.0 = true;
        }
        if ph.0 && p.z > 0.029 {
            ph.1 = true;
        }
        let board_ok = !board_after_retry || ph.1;
        if p.z < 0.012 && board_ok {
            st.torque_nm = -0.005;
        }
        if p.z < 0.015 && s * (p.y - 0.25) > -0.01 {
            if lose_cable_at_peg {
                st.contact = false;
                st.normal_force_n = 0.0;
            } else {
                st.shear_n.x = 2.0;
            }
        }
        st
    });
}

fn pivot(
    wrap: &str,
    next: &str,
    lose: bool,
    retry: bool,
) -> (
    MockRig,
    cablebt_skills::Tree,
    cablebt_skills::TreeDef,
    NodeStatus,
) {
    let mock = MockRig::new();
    let s = if wrap == "ccw" { 1.0 } else { -1.0 };
    let start = tool_down_at(0.15, 0.25, 0.02, 0.0);
    holding_at(&mock, &start);
    pivot_world(&mock, s, lose, retry);
    let (mut tree, def) = shipped(
        &mock,
        "pivot",
        &[
            ("fixture", "0.30;0.25;0"),
            ("prev_fixture", "0.10;0.25;0"),
            ("next_fixture", next),
            ("wrap", wrap),
            ("start_pose", &pose_literal(&start)),
            ("end_pose", "{end}"),
            ("descend_m", "0.025"),
        ],
    );
    let (status, _) = run(&mock, &mut tree, DT, 60.0);
    (mock, tree, def, status)
}

fn swept_about(poses: &[nalgebra::Isometry3<f64>], c: Vector2<f64>) -> f64 {
    let angle = |p: &nalgebra::Isometry3<f64>| {
        let v = p.translation.vector.xy() - c;
        v.y.atan2(v.x)
    };
    poses
        .windows(2)
        .map(|w| cablebt_core::frames::wrap_angle(angle(&w[1]) - angle(&w[0])))
        .sum()
}

#[test]
fn pivot_tucks_on_board_contact_sweeps_until_the_peg_and_wraps_counter_clockwise() {
    let (mock, mut tree, def, status) = pivot("ccw", "0.30;0.40;0", false, false);
    assert_eq!(status, NodeStatus::Success, "{:?}", tree.failure_reason());
    // follow to the waypoint and tilt; descend, stopped by the board; sweep, stopped by the peg; wrap.
    assert_eq!(
        arm_calls(&mock),
        vec![StreamPose, Stop, StreamPose, Stop, StreamPose]
    );
    assert!(
        gripper_calls(&mock).is_empty(),
        "the cable stays held: {:?}",
        gripper_calls(&mock)
    );
    let wrap = streamed_after(&mock, Stop, 1);
    let turned = swept_about(&wrap, Vector2::new(0.30, 0.25));
    assert!(
        (turned - (FRAC_PI_2 + 0.3)).abs() < 0.05,
        "wrapped {turned} rad about the peg"
    );
    let down = streamed_after(&mock, Stop, 0);
    assert!(
        down.first().unwrap().translation.z < 0.012 + 0.001,
        "the sweep runs low, under the cap"
    );
    assert_within_speed_limits(&mock);
    let trace = tree.drain_trace();
    assert!(reached(&trace, &def, "board contact", NodeStatus::Success));
    assert!(reached(&trace, &def, "peg contact", NodeStatus::Success));
    assert!(matches!(tree.blackboard("end"), Some(PortValue::Pose3(_))));
}

#[test]
fn pivot_wraps_clockwise_when_asked() {
    let (mock, tree, _, status) = pivot("cw", "0.30;0.10;0", false, false);
    assert_eq!(status, NodeStatus::Success, "{:?}", tree.failure_reason());
    let turned = swept_about(&streamed_after(&mock, Stop, 1), Vector2::new(0.30, 0.25));
    assert!(
        (turned + (FRAC_PI_2 + 0.3)).abs() < 0.05,
        "wrapped {turned} rad about the peg"
    );
    // The waypoint is on the other side of the peg.
    let first_low = streamed_after(&mock, Stop, 0)[0];
    assert!(first_low.translation.y > 0.25, "{first_low}");
}

#[test]
fn pivot_backs_up_and_descends_again_when_the_board_is_not_found() {
    let (mock, tree, def, status) = pivot("ccw", "0.30;0.40;0", false, true);
    let mut tree = tree;
    assert_eq!(status, NodeStatus::Success, "{:?}", tree.failure_reason());
    let lowest = streamed_in_board(&mock)
        .iter()
        .map(|(_, p)| p.translation.z)
        .fold(f64::MAX, f64::min);
    assert!(
        lowest < 0.006,
        "the first descent went its whole length ({lowest})"
    );
    let trace = tree.drain_trace();
    assert!(
        reached(&trace, &def, "back up", NodeStatus::Success),
        "the recovery branch never ran"
    );
    assert_within_speed_limits(&mock);
}

#[test]
fn pivot_stops_the_sweep_and_fails_when_the_cable_slips_out() {
    let (mock, mut tree, def, status) = pivot("ccw", "0.30;0.40;0", true, false);
    assert_eq!(status, NodeStatus::Failure);
    let reason = tree.failure_reason().unwrap();
    assert!(
        reason.starts_with("ReactiveSequence \"holding the cable\""),
        "{reason}"
    );
    assert_eq!(
        mock.arm.commands().last().unwrap().command.call(),
        Stop,
        "the running sweep was halted"
    );
    assert!(reached(
        &tree.drain_trace(),
        &def,
        "sweep about the start",
        NodeStatus::Idle
    ));
}

/// The slot at (0.30, 0.20) along B's x: the cable hits a wall below 3 cm (a
/// torque spike) until the wiggle has moved it 1.5 mm sideways.
#[test]
fn slot_wiggles_on_a_torque_spike_until_it_clears_then_descends() {
    let mock = MockRig::new();
    let start = tool_down_at(0.25, 0.20, 0.05, 0.0);
    holding_at(&mock, &start);
    let resolved = Mutex::new(false);
    mock.touch.script_fn(move |_, arm, g| {
        let mut st = pad_from_gripper(g);
        let p = tcp_in_board(arm).translation.vector;
        let mut r = resolved.lock();
        if p.z < 0.03 && (p.y - 0.20).abs() > 0.0015 {
            *r = true;
        }
        if p.z < 0.03 && !*r {
            st.torque_nm = 0.006;
        }
        st
    });
    let (mut tree, def) = shipped(
        &mock,
        "slot",
        &[
            ("fixture", "0.30;0.20;0"),
            ("prev_fixture", "0.15;0.20;0"),
            ("next_fixture", "0.45;0.20;0"),
            ("start_pose", &pose_literal(&start)),
            ("end_pose", "{end}"),
        ],
    );
    let (status, _) = run(&mock, &mut tree, DT, 60.0);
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
    let wiggle: Vec<_> = streamed_in_board(&mock)
        .into_iter()
        .filter(|(t, _)| {
            let stops: Vec<f64> = mock
                .arm
                .commands()
                .iter()
                .filter(|c| c.command.call() == Stop)
                .map(|c| c.t_s)
                .collect();
            *t > stops[0] && *t < stops[1]
        })
        .collect();
    let side = wiggle
        .iter()
        .map(|(_, p)| (p.translation.y - 0.20).abs())
        .fold(0.0, f64::max);
    assert!(
        (0.0015..=0.0021).contains(&side),
        "wiggled {side} m across the slot"
    );
    assert!(
        wiggle
            .iter()
            .all(|(_, p)| (p.translation.x - 0.355).abs() < 1e-9),
        "the wiggle is across the slot only"
    );
    let Some(PortValue::Pose3(end)) = tree.blackboard("end") else {
        panic!("no end pose")
    };
    assert!(
        (end.translation.vector - nalgebra::Vector3::new(0.355, 0.20, 0.012)).norm() < 0.001,
        "{end}"
    );
    assert_within_speed_limits(&mock);
    let trace = tree.drain_trace();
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

/// The socket at (0.45, 0.20): the plug meets the housing 4.5 cm above the board
/// within 1 cm of its centre (a force along the cable); on the second rotary
/// exploration it falls in after 0.3 s (the force drops and a torque holds it).
fn insert(
    seed: &str,
) -> (
    MockRig,
    cablebt_skills::Tree,
    cablebt_skills::TreeDef,
    NodeStatus,
) {
    let mock = MockRig::new();
    let start = tool_down_at(0.35, 0.20, 0.02, 0.0);
    holding_at(&mock, &start);
    let entries = Mutex::new((false, 0u32, 0.0f64));
    mock.touch.script_fn(move |t, arm, g| {
        let mut st = pad_from_gripper(g);
        let p = tcp_in_board(arm).translation.vector;
        let near = (p.xy() - Vector2::new(0.45, 0.20)).norm() < 0.01;
        if near && p.z < 0.045 {
            st.shear_n.x = 1.0;
        }
        let mut e = entries.lock();
        if arm.mode == ArmMode::ForceMode {
            if !e.0 {
                *e = (true, e.1 + 1, t);
            }
        } else {
            e.0 = false;
        }
        if e.0 && e.1 >= 2 && t - e.2 > 0.3 {
            st.shear_rate_n_per_s = -10.0;
            st.torque_nm = 0.006;
        }
        st
    });
    let (mut tree, def) = shipped(
        &mock,
        "insert",
        &[
            ("fixture", "0.45;0.20;0"),
            ("prev_fixture", "0.30;0.20;0"),
            ("next_fixture", "0.45;0.20;0"),
            ("start_pose", &pose_literal(&start)),
            ("end_pose", "{end}"),
            ("seed", seed),
            ("explore_s", "1.0"),
        ],
    );
    let (status, _) = run(&mock, &mut tree, DT, 60.0);
    (mock, tree, def, status)
}

/// The last target streamed at the hover height: the second attempt's start.
fn second_start(mock: &MockRig) -> nalgebra::Isometry3<f64> {
    streamed_in_board(mock)
        .into_iter()
        .rfind(|(_, p)| (p.translation.z - 0.06).abs() < 1e-9)
        .unwrap()
        .1
}

#[test]
fn insert_explores_under_force_retreats_resamples_and_pushes_in() {
    let (mock, mut tree, def, status) = insert("0");
    assert_eq!(status, NodeStatus::Success, "{:?}", tree.failure_reason());
    assert_eq!(
        arm_calls(&mock),
        vec![
            StreamPose,
            Stop,
            SetForceMode,
            StreamPose,
            EndForceMode,
            StreamPose, // attempt 1: down, explore, retreat
            Stop,
            SetForceMode,
            StreamPose,
            EndForceMode,
            Stop,
            StreamPose, // attempt 2: down, explore until it falls in, push
        ]
    );
    let force = mock
        .arm
        .commands()
        .into_iter()
        .find_map(|c| match c.command {
            cablebt_hw::mock::ArmCommand::SetForceMode(f) => Some(f),
            _ => None,
        })
        .unwrap();
    assert_eq!(
        force.selection,
        [false, false, true, false, false, false],
        "compliant along the normal only"
    );
    assert!(
        (force.wrench_in_task.force_n.z + 2.0).abs() < 1e-12,
        "presses down with 2 N"
    );
    assert_eq!(
        gripper_calls(&mock),
        vec![GripperCall::Release, GripperCall::Stop]
    );
    let offset = (second_start(&mock).translation.vector.xy() - Vector2::new(0.45, 0.20)).norm();
    assert!(
        offset > 1e-6 && offset <= 0.003 + 1e-12,
        "re-sampled {offset} m from the socket centre"
    );
    let trace = tree.drain_trace();
    assert!(reached(&trace, &def, "fell in", NodeStatus::Success));
    assert!(reached(&trace, &def, "retreat", NodeStatus::Success));
    assert!(
        reached(
            &trace,
            &def,
            "rotate keeping the normal force",
            NodeStatus::Idle
        ),
        "exploration halted when the plug fell in"
    );
    let stop = mock
        .arm
        .commands()
        .iter()
        .filter(|c| c.command.call() == Stop)
        .nth(2)
        .unwrap()
        .t_s;
    let all = streamed_in_board(&mock);
    let before = all.iter().rfind(|(t, _)| *t < stop).unwrap().1;
    let depth = before.translation.z - all.last().unwrap().1.translation.z;
    assert!((depth - 0.008).abs() < 1e-6, "pushed {depth} m");
    assert_within_speed_limits(&mock);
}

#[test]
fn insert_resampling_is_deterministic_for_a_seed() {
    let (a, ..) = insert("0");
    let (b, ..) = insert("0");
    let (c, ..) = insert("7");
    assert_eq!(
        streamed_in_board(&a),
        streamed_in_board(&b),
        "same seed, same run"
    );
    assert!(
        (second_start(&a).translation.vector - second_start(&c).translation.vector).norm() > 1e-6,
        "another seed re-samples elsewhere"
    );
}

#[test]
fn insert_gives_up_after_max_attempts_with_a_reason() {
    let mock = MockRig::new();
    let start = tool_down_at(0.35, 0.20, 0.02, 0.0);
    holding_at(&mock, &start);
    // Contact at the socket, but the plug never falls in.
    mock.touch.script_fn(move |_, arm, g| {
        let mut st = pad_from_gripper(g);
        let p = tcp_in_board(arm).translation.vector;
        if (p.xy() - Vector2::new(0.45, 0.20)).norm() < 0.01 && p.z < 0.045 {
            st.shear_n.x = 1.0;
        }
        st
    });
    let (mut tree, _) = shipped(
        &mock,
        "insert",
        &[
            ("fixture", "0.45;0.20;0"),
            ("prev_fixture", "0.30;0.20;0"),
            ("next_fixture", "0.45;0.20;0"),
            ("start_pose", &pose_literal(&start)),
            ("end_pose", "{end}"),
            ("explore_s", "0.5"),
            ("max_attempts", "3"),
        ],
    );
    let (status, _) = run(&mock, &mut tree, DT, 60.0);
    assert_eq!(status, NodeStatus::Failure);
    let reason = tree.failure_reason().unwrap();
    assert!(
        reason.starts_with("RetryUntilSuccessful \"attempts, re-sampling the start\""),
        "{reason}"
    );
    assert!(reason.contains("gave up after 3 attempts"), "{reason}");
    let entries = mock
        .arm
        .commands()
        .iter()
        .filter(|c| c.command.call() == SetForceMode)
        .count();
    assert_eq!(entries, 3);
    assert!(
        !gripper_commands(&mock)
            .iter()
            .any(|c| matches!(c, GripperCommand::Release { .. })),
        "the plug is not let go"
    );
    let _ = PI;
}
