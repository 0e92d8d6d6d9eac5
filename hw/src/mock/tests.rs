use nalgebra::{Isometry3, Translation3, Vector2, Vector3};

use super::*;
use crate::{
    Arm, ArmCall, ArmMode, Camera, Clock, Device, ErrorKind, ForceModeCommand, Gripper,
    GripperCall, OpState, TactileSensor, TactileStateSource, Twist, Wrench,
};

fn comm_error(device: Device) -> HwError {
    HwError::Communication {
        device,
        detail: "injected".into(),
    }
}

fn shifted(pose: &Isometry3<f64>, dx_m: f64) -> Isometry3<f64> {
    Translation3::new(dx_m, 0.0, 0.0) * pose
}

fn force_mode() -> ForceModeCommand {
    ForceModeCommand {
        task_frame_in_base: MockRig::home_tcp_in_base(),
        selection: [false, false, true, false, false, false],
        wrench_in_task: Wrench {
            force_n: Vector3::new(0.0, 0.0, 5.0),
            torque_nm: Vector3::zeros(),
        },
        compliant_speed_limit: Twist {
            linear_m_per_s: Vector3::new(0.0, 0.0, 0.02),
            angular_rad_per_s: Vector3::zeros(),
        },
    }
}

#[test]
fn arm_records_every_accepted_command_with_its_time() {
    let mock = MockRig::new();
    let rig = mock.rig();
    let home = MockRig::home_tcp_in_base();
    rig.arm.stream_pose(&shifted(&home, 0.001)).unwrap();
    rig.clock.advance_to(0.5).unwrap();
    rig.arm.stream_pose(&shifted(&home, 0.002)).unwrap();
    rig.arm.set_force_mode(&force_mode()).unwrap();
    rig.clock.advance_to(1.0).unwrap();
    rig.arm.end_force_mode().unwrap();
    rig.arm.stop().unwrap();
    rig.arm.reset_protective_stop().unwrap();

    let commands = mock.arm.commands();
    let times: Vec<f64> = commands.iter().map(|c| c.t_s).collect();
    assert_eq!(times, [0.0, 0.5, 0.5, 1.0, 1.0, 1.0]);
    assert_eq!(
        commands[1].command,
        ArmCommand::StreamPose(shifted(&home, 0.002))
    );
    assert_eq!(commands[2].command, ArmCommand::SetForceMode(force_mode()));
    mock.arm.assert_sequence(&[
        ArmCall::StreamPose,
        ArmCall::SetForceMode,
        ArmCall::EndForceMode,
        ArmCall::Stop,
        ArmCall::ResetProtectiveStop,
    ]);
    assert_eq!(mock.arm.streamed_poses().len(), 2);
    assert_eq!(mock.arm.take_commands().len(), 6);
    assert!(mock.arm.commands().is_empty());
}

#[test]
#[should_panic(expected = "differ from the expected")]
fn assert_sequence_fails_on_a_missing_call() {
    let mock = MockRig::new();
    mock.arm.stream_pose(&MockRig::home_tcp_in_base()).unwrap();
    mock.arm
        .assert_sequence(&[ArmCall::StreamPose, ArmCall::Stop]);
}

#[test]
fn instant_arm_is_at_the_target_at_once_and_modes_follow_commands() {
    let mock = MockRig::new();
    let target = shifted(&MockRig::home_tcp_in_base(), 0.01);
    assert_eq!(mock.arm.state().unwrap().mode, ArmMode::Idle);
    mock.arm.stream_pose(&target).unwrap();
    let state = mock.arm.state().unwrap();
    assert_eq!(state.tcp_in_base, target);
    assert_eq!(state.mode, ArmMode::PoseStreaming);
    mock.arm.set_force_mode(&force_mode()).unwrap();
    assert_eq!(mock.arm.state().unwrap().mode, ArmMode::ForceMode);
    assert_eq!(mock.arm.force_mode(), Some(force_mode()));
    mock.arm.stream_pose(&target).unwrap();
    assert_eq!(mock.arm.state().unwrap().mode, ArmMode::ForceMode);
    mock.arm.end_force_mode().unwrap();
    assert_eq!(mock.arm.state().unwrap().mode, ArmMode::Idle);
    assert_eq!(mock.arm.force_mode(), None);
}

#[test]
fn first_order_arm_lags_then_reaches_the_target_within_its_speed_limit() {
    let mock = MockRig::new();
    mock.arm.set_tracking(Tracking::FirstOrder {
        time_constant_s: 0.01,
        max_linear_speed_m_per_s: 0.1,
        max_angular_speed_rad_per_s: 0.5,
    });
    let home = MockRig::home_tcp_in_base();
    mock.arm.stream_pose(&shifted(&home, 0.05)).unwrap();
    mock.clock.advance_to(0.1).unwrap();
    let state = mock.arm.state().unwrap();
    let moved_m = state.tcp_in_base.translation.vector.x - home.translation.vector.x;
    // Rate-limited at 0.1 m/s: 0.01 m after 0.1 s.
    assert!((moved_m - 0.01).abs() < 1e-6, "moved {moved_m} m");
    assert!((state.tcp_twist_in_base.linear_m_per_s.x - 0.1).abs() < 1e-6);
    mock.clock.advance_to(1.0).unwrap();
    let state = mock.arm.state().unwrap();
    let moved_m = state.tcp_in_base.translation.vector.x - home.translation.vector.x;
    assert!(
        (moved_m - 0.05).abs() < 1e-9,
        "never reached the target: {moved_m}"
    );
    assert!(state.tcp_twist_in_base.linear_m_per_s.norm() < 1e-6);
}

#[test]
fn first_order_arm_turns_no_faster_than_its_angular_limit() {
    let mock = MockRig::new();
    mock.arm.set_tracking(Tracking::FirstOrder {
        time_constant_s: 0.01,
        max_linear_speed_m_per_s: 0.1,
        max_angular_speed_rad_per_s: 0.5,
    });
    let home = MockRig::home_tcp_in_base();
    let turned = home * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.3);
    mock.arm.stream_pose(&turned).unwrap();
    mock.clock.advance_to(0.2).unwrap();
    let angle = home
        .rotation
        .angle_to(&mock.arm.state().unwrap().tcp_in_base.rotation);
    assert!((angle - 0.1).abs() < 1e-6, "turned {angle} rad in 0.2 s");
    mock.clock.advance_to(2.0).unwrap();
    let angle = turned
        .rotation
        .angle_to(&mock.arm.state().unwrap().tcp_in_base.rotation);
    assert!(angle < 1e-9, "never reached the turned target: {angle}");
}

#[test]
fn scripted_wrench_follows_its_timeline() {
    let mock = MockRig::new();
    let push = Wrench {
        force_n: Vector3::new(0.0, 0.0, 10.0),
        torque_nm: Vector3::zeros(),
    };
    mock.arm
        .script_wrench(Timeline::linear().at(1.0, Wrench::default()).at(2.0, push));
    mock.clock.advance_to(0.5).unwrap();
    assert_eq!(
        mock.arm.state().unwrap().tcp_wrench_in_base,
        Wrench::default()
    );
    mock.clock.advance_to(1.5).unwrap();
    let fz = mock.arm.state().unwrap().tcp_wrench_in_base.force_n.z;
    assert!((fz - 5.0).abs() < 1e-9);
    assert_eq!(mock.arm.state().unwrap().mode, ArmMode::Idle);
}

#[test]
fn protective_stop_at_a_time_refuses_motion_until_reset() {
    let mock = MockRig::new();
    let home = MockRig::home_tcp_in_base();
    mock.arm.protective_stop_at(1.0);
    mock.clock.advance_to(0.9).unwrap();
    mock.arm.stream_pose(&shifted(&home, 0.001)).unwrap();
    assert_eq!(mock.arm.state().unwrap().mode, ArmMode::PoseStreaming);
    mock.clock.advance_to(1.0).unwrap();
    assert_eq!(mock.arm.state().unwrap().mode, ArmMode::ProtectiveStop);
    let refused = mock.arm.stream_pose(&shifted(&home, 0.002)).unwrap_err();
    assert_eq!(refused.kind(), ErrorKind::ProtectiveStop);
    assert_eq!(
        mock.arm.set_force_mode(&force_mode()).unwrap_err().kind(),
        ErrorKind::ProtectiveStop
    );
    mock.arm.stop().unwrap();
    assert_eq!(mock.arm.state().unwrap().mode, ArmMode::ProtectiveStop);
    mock.arm.reset_protective_stop().unwrap();
    assert_eq!(mock.arm.state().unwrap().mode, ArmMode::Idle);
    mock.arm.stream_pose(&shifted(&home, 0.002)).unwrap();
    mock.arm.assert_sequence(&[
        ArmCall::StreamPose,
        ArmCall::Stop,
        ArmCall::ResetProtectiveStop,
        ArmCall::StreamPose,
    ]);
}

#[test]
fn a_scripted_stop_halts_a_tracking_arm_where_it_was_at_that_time() {
    let mock = MockRig::new();
    mock.arm.set_tracking(Tracking::FirstOrder {
        time_constant_s: 0.01,
        max_linear_speed_m_per_s: 0.1,
        max_angular_speed_rad_per_s: 0.5,
    });
    let home = MockRig::home_tcp_in_base();
    mock.arm.stream_pose(&shifted(&home, 0.05)).unwrap();
    mock.arm.protective_stop_at(0.1);
    mock.clock.advance_to(0.5).unwrap();
    let state = mock.arm.state().unwrap();
    let moved_m = state.tcp_in_base.translation.vector.x - home.translation.vector.x;
    assert!((moved_m - 0.01).abs() < 1e-6, "moved {moved_m} m");
    assert_eq!(state.tcp_twist_in_base, Twist::default());
}

#[test]
fn contact_force_over_the_limit_stops_the_arm() {
    let mock = MockRig::new();
    let over = spec::arm::PROTECTIVE_STOP_FORCE_N + 1.0;
    mock.arm.script_wrench_fn(move |t_s, _| Wrench {
        force_n: Vector3::new(0.0, 0.0, if t_s >= 2.0 { over } else { 0.0 }),
        torque_nm: Vector3::zeros(),
    });
    mock.clock.advance_to(1.9).unwrap();
    assert_eq!(mock.arm.state().unwrap().mode, ArmMode::Idle);
    mock.clock.advance_to(2.0).unwrap();
    assert_eq!(mock.arm.state().unwrap().mode, ArmMode::ProtectiveStop);
}

#[test]
fn arm_fail_next_fails_once_and_has_no_effect() {
    let mock = MockRig::new();
    let home = MockRig::home_tcp_in_base();
    mock.arm
        .fail_next(ArmCall::StreamPose, comm_error(Device::Arm));
    mock.arm.state().unwrap();
    let err = mock.arm.stream_pose(&shifted(&home, 0.01)).unwrap_err();
    assert_eq!(err, comm_error(Device::Arm));
    assert_eq!(mock.arm.state().unwrap().tcp_in_base, home);
    assert!(mock.arm.commands().is_empty());
    mock.arm.stream_pose(&shifted(&home, 0.01)).unwrap();
    mock.arm.fail_next(ArmCall::State, comm_error(Device::Arm));
    assert!(mock.arm.state().is_err());
    assert!(mock.arm.state().is_ok());
}

#[test]
fn gripper_motion_takes_distance_over_speed_in_mock_time() {
    let mock = MockRig::new();
    let op = mock.gripper.move_to(0.050, 0.1).unwrap();
    // 0.110 -> 0.050 m at 0.1 m/s: 0.6 s.
    mock.clock.advance_to(0.3).unwrap();
    assert_eq!(op.poll(), OpState::Running);
    let state = mock.gripper.state().unwrap();
    assert!((state.width_m - 0.080).abs() < 1e-9);
    assert_eq!(state.status, GripperStatus::Moving);
    assert!((state.speed_m_per_s + 0.1).abs() < 1e-12);
    mock.clock.advance_to(0.6).unwrap();
    assert_eq!(op.poll(), OpState::Succeeded);
    let state = mock.gripper.state().unwrap();
    assert_eq!(state.width_m, 0.050);
    assert_eq!(state.status, GripperStatus::Idle);
    assert_eq!(state.speed_m_per_s, 0.0);
}

#[test]
fn grasp_meets_the_scripted_part_and_holds_at_the_commanded_force() {
    let mock = MockRig::new();
    mock.gripper.set_part(Some(0.004));
    let op = mock.gripper.grasp(20.0, 0.1).unwrap();
    mock.clock.advance_to(1.0).unwrap();
    assert_eq!(
        op.poll(),
        OpState::Running,
        "finished before reaching the part"
    );
    mock.clock.advance_to(1.06).unwrap();
    assert_eq!(op.poll(), OpState::Succeeded);
    let state = mock.gripper.state().unwrap();
    assert_eq!(state.status, GripperStatus::Holding);
    assert_eq!(state.width_m, 0.004);
    assert_eq!(state.force_n, 20.0);

    let op = mock.gripper.release(0.05, 0.1).unwrap();
    assert_eq!(mock.gripper.state().unwrap().force_n, 0.0);
    mock.clock.advance_by(0.46).unwrap();
    assert_eq!(op.poll(), OpState::Succeeded);
    mock.gripper
        .assert_sequence(&[GripperCall::Grasp, GripperCall::Release]);
    let commands = mock.gripper.commands();
    assert_eq!(
        commands[0].command,
        GripperCommand::Grasp {
            force_n: 20.0,
            speed_m_per_s: 0.1
        }
    );
    assert_eq!(commands[1].t_s, 1.06);
}

#[test]
fn grasp_on_nothing_ends_no_part_and_fails() {
    let mock = MockRig::new();
    let op = mock.gripper.grasp(20.0, 0.42).unwrap();
    mock.clock.advance_to(1.0).unwrap();
    match op.poll() {
        OpState::Failed(e) => assert_eq!(e.kind(), ErrorKind::NotReady),
        other => panic!("grasp on nothing ended {other:?}"),
    }
    let state = mock.gripper.state().unwrap();
    assert_eq!(state.status, GripperStatus::NoPart);
    assert_eq!(state.width_m, spec::gripper::MIN_WIDTH_M);
}

#[test]
fn a_newer_motion_preempts_and_cancel_and_stop_halt_the_fingers() {
    let mock = MockRig::new();
    let first = mock.gripper.move_to(0.0, 0.1).unwrap();
    mock.clock.advance_to(0.1).unwrap();
    let second = mock.gripper.move_to(0.11, 0.1).unwrap();
    assert_eq!(first.poll(), OpState::Cancelled);
    mock.clock.advance_to(0.15).unwrap();
    second.cancel();
    assert_eq!(
        second.poll(),
        OpState::Running,
        "cancelled before the backend saw it"
    );
    mock.clock.advance_to(0.15).unwrap();
    assert_eq!(second.poll(), OpState::Cancelled);
    let width_m = mock.gripper.state().unwrap().width_m;
    assert!((width_m - 0.105).abs() < 1e-9, "cancel left {width_m}");
    let third = mock.gripper.move_to(0.0, 0.1).unwrap();
    mock.clock.advance_to(0.25).unwrap();
    mock.gripper.stop().unwrap();
    assert_eq!(third.poll(), OpState::Cancelled);
    let state = mock.gripper.state().unwrap();
    assert!((state.width_m - 0.095).abs() < 1e-9);
    assert_eq!(state.status, GripperStatus::Idle);
}

#[test]
fn gripper_refuses_out_of_range_arguments_and_records_nothing() {
    let mock = MockRig::new();
    for result in [
        mock.gripper.move_to(0.2, 0.1),
        mock.gripper.move_to(0.05, 0.0),
        mock.gripper.move_to(0.05, 1.0),
        mock.gripper.grasp(100.0, 0.1),
        mock.gripper.grasp(1.0, 0.1),
        mock.gripper.release(-0.01, 0.1),
        mock.gripper.release(f64::NAN, 0.1),
    ] {
        assert_eq!(result.unwrap_err().kind(), ErrorKind::InvalidArgument);
    }
    assert!(mock.gripper.commands().is_empty());
    mock.gripper
        .fail_next(GripperCall::Grasp, comm_error(Device::Gripper));
    assert!(mock.gripper.grasp(20.0, 0.1).is_err());
    assert!(mock.gripper.commands().is_empty());
    assert!(mock.gripper.grasp(20.0, 0.1).is_ok());
}

#[test]
fn touch_timeline_and_stale_age_come_from_the_script() {
    let mock = MockRig::new();
    let touching = TactileState {
        contact: true,
        normal_force_n: 4.0,
        ..TactileState::default()
    };
    let stale = TactileState {
        age_s: 0.2,
        ..touching
    };
    mock.touch.script(
        Timeline::step()
            .at(0.0, TactileState::default())
            .at(1.0, touching)
            .at(2.0, stale),
    );
    assert!(!mock.touch.tactile_state(0.5).unwrap().contact);
    let state = mock.touch.tactile_state(1.5).unwrap();
    assert!(state.contact);
    assert_eq!((state.stamp_s, state.age_s), (1.5, 0.0));
    let err = mock.touch.tactile_state(2.5).unwrap_err();
    assert_eq!(err.kind(), ErrorKind::StaleData);
}

#[test]
fn silent_touch_freezes_then_turns_stale() {
    let mock = MockRig::new();
    mock.touch
        .script(Timeline::linear().at(0.0, TactileState::default()).at(
            10.0,
            TactileState {
                normal_force_n: 10.0,
                ..TactileState::default()
            },
        ));
    mock.touch.silent_during(1.0, 2.0);
    let state = mock.touch.tactile_state(1.05).unwrap();
    assert!((state.normal_force_n - 1.0).abs() < 1e-9);
    assert!((state.age_s - 0.05).abs() < 1e-9);
    assert_eq!(state.stamp_s, 1.0);
    assert_eq!(
        mock.touch.tactile_state(1.2).unwrap_err().kind(),
        ErrorKind::StaleData
    );
    let state = mock.touch.tactile_state(2.0).unwrap();
    assert!((state.normal_force_n - 2.0).abs() < 1e-9);
}

#[test]
fn reactive_touch_feels_the_gripper_close_on_the_cable() {
    let mock = MockRig::new();
    mock.gripper.set_part(Some(spec::cable::DIAMETER_M));
    mock.touch.script_fn(|_, _, gripper| TactileState {
        contact: gripper.width_m <= spec::cable::DIAMETER_M,
        normal_force_n: gripper.force_n,
        ..TactileState::default()
    });
    let _grasp = mock.gripper.grasp(15.0, 0.1).unwrap();
    mock.clock.advance_to(0.5).unwrap();
    assert!(!mock.touch.tactile_state(0.5).unwrap().contact);
    mock.clock.advance_to(2.0).unwrap();
    let state = mock.touch.tactile_state(2.0).unwrap();
    assert!(state.contact, "the pad never felt the cable");
    assert_eq!(state.normal_force_n, 15.0);
}

#[test]
fn tactile_frames_arrive_at_the_frame_rate_after_the_latency() {
    let mock = MockRig::new();
    mock.tactile.script_frames(|seq, _| FrameImage {
        width: 1,
        height: 1,
        rgb: Arc::new(vec![seq as u8; 3]),
        ground_truth: None,
    });
    assert_eq!(mock.tactile.latest_frame().unwrap(), None);
    mock.clock.advance_to(0.074).unwrap();
    assert_eq!(mock.tactile.latest_frame().unwrap(), None);
    mock.clock.advance_to(0.075).unwrap();
    let first = mock.tactile.latest_frame().unwrap().unwrap();
    assert_eq!((first.seq, first.captured_at_s), (0, 0.0));
    mock.clock.advance_to(0.075 + 10.5 / 60.0).unwrap();
    let frame = mock.tactile.latest_frame().unwrap().unwrap();
    assert_eq!(frame.seq, 10);
    assert!((frame.captured_at_s - 10.0 / 60.0).abs() < 1e-12);
    assert!((frame.delivered_at_s - frame.captured_at_s - 0.075).abs() < 1e-12);
    assert_eq!(frame.rgb[0], 10);
}

#[test]
fn camera_returns_the_scripted_cloud_stamped_now() {
    let mock = MockRig::new();
    let mut cloud = mock.camera.capture().unwrap();
    assert!(cloud.points_in_camera_m.is_empty());
    cloud
        .points_in_camera_m
        .push(nalgebra::Point3::new(0.0, 0.0, 0.85));
    cloud.colours.push([240, 240, 240]);
    mock.camera.set_cloud(cloud.clone());
    mock.clock.advance_to(3.0).unwrap();
    let captured = mock.camera.capture().unwrap();
    assert_eq!(captured.stamp_s, 3.0);
    assert_eq!(captured.points_in_camera_m, cloud.points_in_camera_m);
    mock.camera.fail_next(comm_error(Device::Camera));
    assert!(mock.camera.capture().is_err());
    assert_eq!(mock.camera.capture_times_s(), [0.0, 3.0]);
}

#[test]
fn clock_is_monotonic_and_refuses_non_finite_times() {
    let mock = MockRig::new();
    mock.clock.advance_to(2.0).unwrap();
    mock.clock.advance_to(1.0).unwrap();
    assert_eq!(mock.clock.now_s(), 2.0);
    assert_eq!(
        mock.clock.advance_to(f64::NAN).unwrap_err().kind(),
        ErrorKind::InvalidArgument
    );
    mock.clock.fail_next(comm_error(Device::Clock));
    assert!(mock.clock.advance_to(3.0).is_err());
    assert_eq!(mock.clock.now_s(), 2.0);
}

#[test]
fn cell_like_rig_grips_the_cable_and_feels_the_grip_force() {
    let mock = MockRig::cell_like();
    let rig = mock.rig();
    assert!(!rig.touch.tactile_state(0.0).unwrap().contact);
    let grasp = rig.gripper.grasp(20.0, 0.1).unwrap();
    let mut t_s = 0.0;
    while grasp.poll() == OpState::Running && t_s < 5.0 {
        t_s += 0.01;
        rig.clock.advance_to(t_s).unwrap();
    }
    assert_eq!(
        grasp.poll(),
        OpState::Succeeded,
        "the grasp never held the cable"
    );
    assert!((rig.gripper.state().unwrap().width_m - spec::cable::DIAMETER_M).abs() < 1e-12);
    let state = rig.touch.tactile_state(t_s).unwrap();
    assert!(state.contact);
    assert_eq!(state.normal_force_n, 20.0);
    assert_eq!(state.contact_center_m, Vector2::zeros());
    assert_eq!(state.markers_tracked, 63);

    // The arm follows a stream within the spec's speed.
    let home = MockRig::home_tcp_in_base();
    let v_m_per_s = spec::arm::MAX_LINEAR_SPEED_M_PER_S;
    let start_s = t_s;
    for i in 1..=100 {
        let dt_s = 0.002 * f64::from(i);
        rig.arm
            .stream_pose(&shifted(&home, v_m_per_s * dt_s))
            .unwrap();
        rig.clock.advance_to(start_s + dt_s).unwrap();
    }
    let state = rig.arm.state().unwrap();
    let lag_m = home.translation.vector.x + v_m_per_s * 0.2 - state.tcp_in_base.translation.x;
    // First-order lag of a ramp: speed x time constant.
    assert!(
        (lag_m - v_m_per_s * CELL_LIKE_TIME_CONSTANT_S).abs() < 2e-4,
        "lag {lag_m} m"
    );
    assert!((state.tcp_twist_in_base.linear_m_per_s.x - v_m_per_s).abs() < 1e-3);

    let release = rig.gripper.release(0.05, 0.1).unwrap();
    assert!(!rig.touch.tactile_state(t_s).unwrap().contact);
    drop(release);
}
