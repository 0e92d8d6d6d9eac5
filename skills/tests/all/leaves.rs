//! The generic leaves on the mock rig: conditions on scripted tactile states,
//! motions under the speed limits, halts that stop the devices, hardware errors
//! and stale data turned into failures with their reasons.

use cablebt_hw::mock::{GripperCommand, MockRig, Timeline};
use cablebt_hw::{ArmCall, Device, GripperCall, HwError, TactileState};
use cablebt_skills::{NodeLibrary, NodeStatus, PortValue, Tree, TreeLibrary};
use nalgebra::{Vector2, Vector3};

use crate::harness::{arm_calls, gripper_calls, gripper_commands, run, streamed_in_board, tick_n};

/// A tree of `body` with the standard leaves on `mock`.
pub fn leaf_tree(mock: &MockRig, body: &str) -> Tree {
    let nodes = NodeLibrary::standard();
    let names: Vec<&str> = nodes
        .specs()
        .filter(|s| s.needs_model())
        .map(|s| s.name.as_str())
        .collect();
    let text = format!(
        "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"main\">\n{body}\n</BehaviorTree>\n<TreeNodesModel>\n{}</TreeNodesModel>\n</root>\n",
        nodes.model_xml(&names)
    );
    let trees = TreeLibrary::from_sources(&[("leaf.xml".into(), text)], &nodes)
        .unwrap_or_else(|e| panic!("{e}"));
    Tree::new(&trees.tree_def("main").unwrap(), &nodes, mock.rig()).unwrap()
}

pub fn touching(f: impl FnOnce(&mut TactileState)) -> TactileState {
    let mut s = TactileState {
        contact: true,
        normal_force_n: 1.0,
        contact_area_m2: 5e-5,
        ..TactileState::default()
    };
    f(&mut s);
    s
}

#[test]
fn tactile_conditions_answer_on_scripted_states() {
    use NodeStatus::{Failure, Success};
    let cases: Vec<(&str, TactileState, NodeStatus)> = vec![
        (
            r#"<GripForceAbove threshold_n="1.2"/>"#,
            touching(|s| s.normal_force_n = 1.5),
            Success,
        ),
        (
            r#"<GripForceAbove threshold_n="1.2"/>"#,
            touching(|s| s.normal_force_n = 1.0),
            Failure,
        ),
        (
            r#"<GripForceBelow threshold_n="0.3"/>"#,
            touching(|s| s.normal_force_n = 0.2),
            Success,
        ),
        (
            r#"<GripForceBelow threshold_n="0.3"/>"#,
            touching(|s| s.normal_force_n = 0.5),
            Failure,
        ),
        // Tension is the shear along the pad's x, where the fingers hold the
        // cable, whatever the contact ellipse's angle says, of either sign.
        (
            r#"<TensionAbove threshold_n="0.8"/>"#,
            touching(|s| s.shear_n = Vector2::new(1.0, 0.3)),
            Success,
        ),
        (
            r#"<TensionAbove threshold_n="0.8"/>"#,
            touching(|s| s.shear_n = Vector2::new(-1.0, 0.0)),
            Success,
        ),
        (
            r#"<TensionAbove threshold_n="0.8"/>"#,
            touching(|s| {
                s.contact_angle_rad = std::f64::consts::FRAC_PI_2;
                s.shear_n = Vector2::new(0.5, -1.0)
            }),
            Failure,
        ),
        (
            r#"<TensionAbove threshold_n="0.8"/>"#,
            touching(|s| s.shear_n = Vector2::new(0.0, -1.0)),
            Failure,
        ),
        // The tare is subtracted first.
        (
            r#"<TensionAbove threshold_n="0.8" offset_n="1.0"/>"#,
            touching(|s| s.shear_n = Vector2::new(1.5, 0.0)),
            Failure,
        ),
        (
            r#"<TensionAbove threshold_n="0.8" offset_n="0.5"/>"#,
            touching(|s| s.shear_n = Vector2::new(1.5, 0.0)),
            Success,
        ),
        (
            r#"<TensionAbove threshold_n="0.8"/>"#,
            TactileState {
                shear_n: Vector2::new(2.0, 0.0),
                ..Default::default()
            },
            Failure,
        ),
        (
            r#"<TorqueSpike sign="cw" threshold_nm="0.003"/>"#,
            touching(|s| s.torque_nm = -0.004),
            Success,
        ),
        (
            r#"<TorqueSpike sign="ccw" threshold_nm="0.003"/>"#,
            touching(|s| s.torque_nm = -0.004),
            Failure,
        ),
        (
            r#"<TorqueSpike sign="any" threshold_nm="0.003"/>"#,
            touching(|s| s.torque_nm = -0.004),
            Success,
        ),
        (
            r#"<TorqueSpike sign="ccw" threshold_nm="0.003" rate_threshold_nm_per_s="0.05"/>"#,
            touching(|s| s.torque_rate_nm_per_s = 0.08),
            Success,
        ),
        (
            r#"<ForceDrop rate_n_per_s="5"/>"#,
            touching(|s| s.shear_rate_n_per_s = -6.0),
            Success,
        ),
        (
            r#"<ForceDrop rate_n_per_s="5"/>"#,
            touching(|s| s.shear_rate_n_per_s = -4.0),
            Failure,
        ),
        (r#"<ContactLost/>"#, TactileState::default(), Success),
        (r#"<ContactLost/>"#, touching(|_| {}), Failure),
        (
            r#"<ContactLost min_area_m2="1e-4"/>"#,
            touching(|_| {}),
            Success,
        ),
        (
            r#"<ContactCentred tolerance_m="0.002"/>"#,
            touching(|s| s.contact_center_m = Vector2::new(0.004, 0.0015)),
            Success,
        ),
        (
            r#"<ContactCentred tolerance_m="0.002"/>"#,
            touching(|s| s.contact_center_m = Vector2::new(0.0, -0.0025)),
            Failure,
        ),
    ];
    for (body, state, expected) in cases {
        let mock = MockRig::new();
        mock.touch.script(Timeline::constant(state));
        let mut tree = leaf_tree(&mock, body);
        assert_eq!(
            tick_n(&mut tree, 1, 0.01),
            vec![expected],
            "{body} on {state:?}"
        );
        let detail = tree.drain_trace().pop().unwrap().detail;
        assert!(
            detail.is_some(),
            "{body}: a condition reports what it measured"
        );
    }
}

#[test]
fn an_unknown_torque_sign_is_a_port_failure() {
    let mock = MockRig::new();
    let mut tree = leaf_tree(&mock, r#"<TorqueSpike sign="clockwise"/>"#);
    assert_eq!(tick_n(&mut tree, 1, 0.01), vec![NodeStatus::Failure]);
    assert!(
        tree.failure_reason()
            .unwrap()
            .contains("\"clockwise\" is not ccw, cw or any")
    );
}

#[test]
fn stale_tactile_data_fails_a_condition_with_its_age() {
    let mock = MockRig::new();
    mock.touch.script(Timeline::constant(TactileState {
        age_s: 0.15,
        ..touching(|_| {})
    }));
    let mut tree = leaf_tree(&mock, r#"<GripForceAbove name="grip?" threshold_n="0.5"/>"#);
    assert_eq!(tick_n(&mut tree, 1, 0.01), vec![NodeStatus::Failure]);
    assert_eq!(
        tree.failure_reason().as_deref(),
        Some(
            "GripForceAbove \"grip?\" (node 0): StaleData: tactile sensor: data is 0.150 s old (limit 0.100 s)"
        )
    );
}

#[test]
fn a_hardware_error_fails_the_motion_with_its_kind() {
    let mock = MockRig::new();
    mock.arm.fail_next(
        ArmCall::StreamPose,
        HwError::Communication {
            device: Device::Arm,
            detail: "RTDE timeout".into(),
        },
    );
    let mut tree = leaf_tree(&mock, r#"<MoveLine direction="1;0;0" distance_m="0.01"/>"#);
    let (status, _) = run(&mock, &mut tree, 0.004, 1.0);
    assert_eq!(status, NodeStatus::Failure);
    assert_eq!(
        tree.failure_reason().as_deref(),
        Some(
            "MoveLine \"MoveLine\" (node 0): Communication: arm: communication failed: RTDE timeout"
        )
    );
}

#[test]
fn motions_stay_under_the_speed_limit_even_when_asked_for_more() {
    let mock = MockRig::new();
    let mut tree = leaf_tree(
        &mock,
        r#"<MoveLine direction="0;1;0" distance_m="0.05" speed_m_per_s="0.5"/>"#,
    );
    let (status, t_end) = run(&mock, &mut tree, 0.004, 2.0);
    assert_eq!(status, NodeStatus::Success);
    let poses = streamed_in_board(&mock);
    let step = poses
        .windows(2)
        .map(|w| (w[1].1.translation.vector - w[0].1.translation.vector).norm())
        .fold(0.0, f64::max);
    let limit = cablebt_core::spec::arm::MAX_LINEAR_SPEED_M_PER_S * 0.004;
    assert!(
        step <= limit && step > 0.9 * limit,
        "largest step {step} m against {limit} m a tick"
    );
    assert!(
        t_end >= 0.05 / 0.1,
        "5 cm at 0.1 m/s takes at least 0.5 s, took {t_end}"
    );
    let moved = poses.last().unwrap().1.translation.vector - poses[0].1.translation.vector;
    assert!(
        (moved.y - 0.05 + step).abs() < 1e-6 && moved.x.abs() < 1e-12,
        "{moved}"
    );
}

#[test]
fn a_halted_motion_stops_the_arm() {
    let mock = MockRig::new();
    let mut tree = leaf_tree(
        &mock,
        r#"<Timeout msec="200"><MoveLine direction="0;0;1" distance_m="0.05"/></Timeout>"#,
    );
    let (status, _) = run(&mock, &mut tree, 0.004, 1.0);
    assert_eq!(status, NodeStatus::Failure);
    assert_eq!(arm_calls(&mock), vec![ArmCall::StreamPose, ArmCall::Stop]);
}

#[test]
fn a_halted_force_motion_leaves_force_mode_and_stops() {
    let mock = MockRig::new();
    let mut tree = leaf_tree(
        &mock,
        r#"<Timeout msec="300"><HybridForceMotion force_n="3"/></Timeout>"#,
    );
    let (status, _) = run(&mock, &mut tree, 0.004, 1.0);
    assert_eq!(status, NodeStatus::Failure);
    assert_eq!(
        arm_calls(&mock),
        vec![
            ArmCall::SetForceMode,
            ArmCall::StreamPose,
            ArmCall::EndForceMode,
            ArmCall::Stop
        ]
    );
    // The exploration stayed within its spiral and swing.
    let poses = streamed_in_board(&mock);
    let start = poses[0].1;
    for (_, p) in &poses {
        assert!((p.translation.vector - start.translation.vector).norm() <= 2.0 * 0.002 + 1e-9);
        assert!(start.rotation.angle_to(&p.rotation) <= 0.3 + 1e-9);
    }
}

#[test]
fn an_arc_turns_about_its_centre_at_a_constant_radius() {
    let mock = MockRig::new();
    // The mock arm starts at (0.30, 0.225, 0.15) in B.
    let mut tree = leaf_tree(&mock, r#"<MoveArc center="0.25;0.225;0" angle_rad="1.0"/>"#);
    let (status, _) = run(&mock, &mut tree, 0.004, 10.0);
    assert_eq!(status, NodeStatus::Success);
    let c = Vector3::new(0.25, 0.225, 0.15);
    let poses = streamed_in_board(&mock);
    for (_, p) in &poses {
        assert!(((p.translation.vector - c).norm() - 0.05).abs() < 1e-9);
    }
    let end = poses.last().unwrap().1.translation.vector - c;
    assert!(
        (end.y.atan2(end.x) - 1.0).abs() < 1e-9,
        "counter-clockwise by 1 rad"
    );
    let mut tree = leaf_tree(&mock, r#"<MoveArc center="0.25;0.225;0" angle_rad="1.0"/>"#);
    mock.arm.teleport(
        cablebt_core::frames::base_from_board()
            * nalgebra::Isometry3::translation(0.25, 0.2252, 0.1),
    );
    assert_eq!(run(&mock, &mut tree, 0.004, 1.0).0, NodeStatus::Failure);
    assert!(tree.failure_reason().unwrap().contains("too small"));
}

#[test]
fn close_until_grip_force_stops_at_the_tactile_threshold_and_holds() {
    let mock = MockRig::new();
    mock.gripper.set_part(Some(0.004));
    // The pad feels the grip building as the fingers close the last 2 mm.
    mock.touch.script_fn(|_, _, g| {
        let f = ((0.006 - g.width_m) / 0.002).clamp(0.0, 1.0) * 3.0;
        TactileState {
            contact: f > 0.0,
            normal_force_n: f,
            ..Default::default()
        }
    });
    let mut tree = leaf_tree(&mock, r#"<CloseUntilGripForce force_n="1.5"/>"#);
    let (status, _) = run(&mock, &mut tree, 0.004, 20.0);
    assert_eq!(status, NodeStatus::Success);
    assert_eq!(
        gripper_calls(&mock),
        vec![GripperCall::Grasp, GripperCall::Stop],
        "stopped at the threshold"
    );
    let width = cablebt_hw::Gripper::state(&*mock.gripper).unwrap().width_m;
    assert!(
        (width - 0.005).abs() < 0.0001,
        "stopped at {width} m, where the pad reads 1.5 N"
    );
}

#[test]
fn close_until_grip_force_fails_on_no_part_and_stops_when_halted() {
    let mock = MockRig::new();
    let mut tree = leaf_tree(&mock, r#"<CloseUntilGripForce speed_m_per_s="0.1"/>"#);
    let (status, _) = run(&mock, &mut tree, 0.004, 5.0);
    assert_eq!(status, NodeStatus::Failure);
    assert!(
        tree.failure_reason()
            .unwrap()
            .contains("NotReady: gripper: not ready: grasp closed without meeting a part"),
        "{:?}",
        tree.failure_reason()
    );
    assert_eq!(
        gripper_calls(&mock),
        vec![GripperCall::Grasp, GripperCall::Stop]
    );

    let mock = MockRig::new();
    let mut tree = leaf_tree(
        &mock,
        r#"<Timeout msec="100"><CloseUntilGripForce/></Timeout>"#,
    );
    assert_eq!(run(&mock, &mut tree, 0.004, 1.0).0, NodeStatus::Failure);
    assert_eq!(
        gripper_calls(&mock),
        vec![GripperCall::Grasp, GripperCall::Stop],
        "halt holds the gripper where it is"
    );
    let width = cablebt_hw::Gripper::state(&*mock.gripper).unwrap().width_m;
    assert!(width > 0.1, "the fingers stopped early, at {width} m");
}

/// A mock gripper holding a 4 mm part at 20 N, whose tactile grip fades
/// linearly once the fingers open, from the part's width to 0.5 mm beyond it.
fn fading_grip_mock() -> MockRig {
    let mock = MockRig::new();
    mock.gripper.set_part(Some(0.004));
    let rig = mock.rig();
    let _ = rig.gripper.grasp(20.0, 0.1).unwrap();
    cablebt_hw::Clock::advance_to(&*mock.clock, 2.0).unwrap();
    mock.gripper.take_commands();
    mock.touch.script_fn(|_, _, g| {
        let f = if g.status == cablebt_hw::GripperStatus::Holding {
            20.0
        } else {
            ((0.0045 - g.width_m) / 0.0005).clamp(0.0, 1.0)
        };
        TactileState {
            contact: f > 0.0,
            normal_force_n: f,
            ..Default::default()
        }
    });
    mock
}

#[test]
fn open_until_grip_force_releases_until_the_grip_is_light() {
    let mock = fading_grip_mock();
    let mut tree = leaf_tree(&mock, r#"<OpenUntilGripForce force_n="0.3"/>"#);
    assert_eq!(run(&mock, &mut tree, 0.004, 5.0).0, NodeStatus::Success);
    let cmds = gripper_commands(&mock);
    assert!(
        matches!(cmds[..], [GripperCommand::Release { width_m, .. }, GripperCommand::Stop] if (width_m - 0.03).abs() < 1e-12),
        "{cmds:?}"
    );
}

/// Stepping: the fingers open `step_m` at a time and wait `settle_s` for the
/// (late) tactile reading after each step, stopping at the first step whose
/// settled reading is below the threshold, so a grip that fades over a few
/// tenths of a millimetre ends light rather than open.
#[test]
fn open_until_grip_force_in_steps_waits_for_the_reading_after_each_step() {
    let mock = fading_grip_mock();
    let mut tree = leaf_tree(
        &mock,
        r#"<OpenUntilGripForce force_n="0.3" step_m="0.0001" settle_s="0.1" speed_m_per_s="0.01"/>"#,
    );
    assert_eq!(run(&mock, &mut tree, 0.004, 5.0).0, NodeStatus::Success);
    let cmds = mock.gripper.commands();
    let widths: Vec<f64> = cmds
        .iter()
        .map(|c| match c.command {
            GripperCommand::MoveTo { width_m, .. } => width_m,
            ref other => panic!("not a step: {other:?}"),
        })
        .collect();
    // 4.1, 4.2, ... mm: the reading falls below 0.3 N past 4.35 mm.
    assert_eq!(widths.len(), 4, "{widths:?}");
    for (i, w) in widths.iter().enumerate() {
        assert!(
            (w - (0.004 + 0.0001 * (i + 1) as f64)).abs() < 1e-9,
            "{widths:?}"
        );
    }
    for pair in cmds.windows(2) {
        assert!(
            pair[1].t_s - pair[0].t_s >= 0.1,
            "a step came before the reading settled"
        );
    }
}

/// `beyond_m`: once the grip is let go the fingers open that much further, a
/// loose cage round the cable, before the leaf succeeds.
#[test]
fn open_until_grip_force_opens_beyond_the_release_when_asked() {
    let mock = fading_grip_mock();
    let mut tree = leaf_tree(
        &mock,
        r#"<OpenUntilGripForce force_n="0.3" beyond_m="0.0005"/>"#,
    );
    assert_eq!(run(&mock, &mut tree, 0.004, 5.0).0, NodeStatus::Success);
    let cmds = gripper_commands(&mock);
    let stopped_at = match cmds[..] {
        [
            GripperCommand::Release { .. },
            GripperCommand::Stop,
            GripperCommand::MoveTo { width_m, .. },
        ] => width_m - 0.0005,
        _ => panic!("{cmds:?}"),
    };
    assert!(stopped_at > 0.00435, "widened from {stopped_at} m");
    let width = cablebt_hw::Gripper::state(&*mock.gripper).unwrap().width_m;
    assert!(
        (width - (stopped_at + 0.0005)).abs() < 1e-9,
        "ended at {width} m"
    );
}

#[test]
fn sample_near_point_starts_at_the_centre_then_draws_seeded_points_in_the_disc() {
    let draw = |seed: &str| -> Vec<Vector2<f64>> {
        let mock = MockRig::new();
        let mut tree = leaf_tree(
            &mock,
            &format!(
                r#"<Repeat num_cycles="6"><SampleNearPoint center="0.4;0.2;0.06;3.14159;0;0" radius_m="0.003" seed="{seed}" sample="{{s}}"/></Repeat>"#
            ),
        );
        (0..6)
            .map(|_| {
                tick_n(&mut tree, 1, 0.01);
                match tree.blackboard("s") {
                    Some(PortValue::Pose3(p)) => p.translation.vector.xy() - Vector2::new(0.4, 0.2),
                    other => panic!("no sample: {other:?}"),
                }
            })
            .collect()
    };
    let a = draw("3");
    assert_eq!(a[0], Vector2::zeros());
    assert!(a[1..].iter().all(|o| o.norm() <= 0.003 && o.norm() > 0.0));
    assert_eq!(a, draw("3"));
    assert_ne!(a, draw("4"));
}
