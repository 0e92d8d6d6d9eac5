//! The simulated cell through its `hw` rig: determinism and the device contracts.
#![allow(clippy::expect_used, clippy::unwrap_used)] // test helpers outside #[test] fns

use std::sync::Arc;

use nalgebra::{Isometry3, UnitQuaternion, Vector3};

use cablebt_core::frames::base_from_board;
use cablebt_core::spec;
use cablebt_hw::{ArmMode, ErrorKind, OpState, Operation, Rig};
use cablebt_sim::scenario::{cable_segment_length_m, reference_task};
use cablebt_sim::{Scenario, SimCell};

fn down_at(p: Vector3<f64>, yaw: f64) -> Isometry3<f64> {
    let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    Isometry3::from_parts(
        p.into(),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw) * down,
    )
}

/// Streams the TCP (in B) toward `target` at `speed` until it is reached,
/// advancing the clock 2 ms a cycle; at most `max_s` of simulated time.
fn move_to(rig: &Rig, target: &Isometry3<f64>, speed: f64, max_s: f64) {
    let base = base_from_board();
    let mut tcp = base.inverse() * rig.arm.state().expect("arm state").tcp_in_base;
    let t_end = rig.clock.now_s() + max_s;
    loop {
        let d = target.translation.vector - tcp.translation.vector;
        let step = speed * 0.002;
        let f = if d.norm() > step {
            step / d.norm()
        } else {
            1.0
        };
        tcp.translation.vector += d * f;
        tcp.rotation = tcp.rotation.slerp(&target.rotation, f.min(1.0));
        rig.arm.stream_pose(&(base * tcp)).expect("stream");
        let t = rig.clock.now_s() + 0.002;
        rig.clock.advance_to(t).expect("advance");
        if f >= 1.0 {
            // Let the arm's tracking catch up.
            rig.clock.advance_to(t + 0.15).expect("advance");
            return;
        }
        assert!(
            t < t_end,
            "the TCP never reached its target within {max_s} s"
        );
    }
}

fn wait(rig: &Rig, op: &Operation, max_s: f64) -> OpState {
    let t_end = rig.clock.now_s() + max_s;
    while !op.poll().is_done() {
        let t = rig.clock.now_s() + 0.002;
        rig.clock.advance_to(t).expect("advance");
        assert!(
            t < t_end,
            "the gripper operation never finished within {max_s} s"
        );
    }
    op.poll()
}

/// Grasps the cable `arc_m` from the clamp the way a primitive would; returns
/// the grasp's outcome.
fn grasp_cable(cell: &SimCell, rig: &Rig, arc_m: f64, force_n: f64) -> OpState {
    let snap = cell.snapshot();
    let line = &snap.cable_centreline_in_board_m;
    let k = (arc_m / cable_segment_length_m()).round() as usize;
    let d = line[k + 1] - line[k - 1];
    let yaw = d.y.atan2(d.x);
    let p = line[k].coords;
    move_to(rig, &down_at(Vector3::new(p.x, p.y, 0.03), yaw), 0.1, 5.0);
    let open = rig.gripper.move_to(0.03, 0.2).expect("open");
    assert_eq!(wait(rig, &open, 1.0), OpState::Succeeded);
    move_to(
        rig,
        &down_at(Vector3::new(p.x, p.y, 0.0008), yaw),
        0.05,
        3.0,
    );
    let grasp = rig.gripper.grasp(force_n, 0.05).expect("grasp");
    wait(rig, &grasp, 2.0)
}

/// Two runs of one scenario and seed, driven identically, give bit-identical
/// states and tactile frames.
#[test]
fn two_runs_of_one_scenario_give_bit_identical_states() {
    let scenario = Scenario::draw(&reference_task(), 5);
    let run = || {
        let cell = SimCell::new(scenario.clone());
        let rig = cell.rig_without_touch();
        let grasp = grasp_cable(&cell, &rig, 0.5, 12.0);
        let tcp = cell.snapshot().tcp_in_board;
        move_to(
            &rig,
            &(Isometry3::translation(0.0, 0.03, 0.03) * tcp),
            0.08,
            3.0,
        );
        let frame = rig
            .tactile
            .latest_frame()
            .expect("frame")
            .expect("a frame by now");
        (grasp, cell.snapshot(), frame.rgb, frame.seq)
    };
    let (grasp_a, a, rgb_a, seq_a) = run();
    let (grasp_b, b, rgb_b, seq_b) = run();
    assert_eq!(grasp_a, grasp_b);
    assert_eq!(seq_a, seq_b);
    assert_eq!(rgb_a, rgb_b, "tactile frames differ between runs");
    let json_a = serde_json::to_string(&a).expect("json");
    let json_b = serde_json::to_string(&b).expect("json");
    assert_eq!(json_a, json_b, "states differ between runs");
    for (p, q) in a
        .cable_centreline_in_board_m
        .iter()
        .zip(&b.cable_centreline_in_board_m)
    {
        assert_eq!(p.coords.map(f64::to_bits), q.coords.map(f64::to_bits));
    }
}

/// A grasp through the rig holds the cable by friction: the snapshot names the
/// held arc length, the gel pad carries the grip force, the oracle touch sees
/// it 75 ms late, and lifting carries the cable along.
#[test]
fn grasp_through_the_rig_pinches_the_cable_and_lifts_it() {
    let scenario = Scenario::draw(&reference_task(), 5);
    let cell = SimCell::new(scenario.clone());
    let rig = cell.rig_with_ground_truth_touch();
    let outcome = grasp_cable(&cell, &rig, 0.5, 15.0);
    assert_eq!(
        outcome,
        OpState::Succeeded,
        "the grasp never took hold of the cable"
    );
    let state = rig.gripper.state().expect("gripper");
    assert_eq!(state.status, cablebt_hw::GripperStatus::Holding);
    assert!(
        (state.force_n - 15.0).abs() < 1e-9,
        "read-back force {}",
        state.force_n
    );
    // The jaws close past the cable's diameter by how far 15 N (within the
    // trial's 5 % force error) sinks it into the pads.
    let sunk = |f: f64| spec::cable::DIAMETER_M - cablebt_sim::physics::gripper::indentation_m(f);
    assert!(
        state.width_m > sunk(15.0 * 1.05) - 1e-6 && state.width_m < sunk(15.0 * 0.95) + 1e-6,
        "held at width {} m",
        state.width_m
    );
    let snap = cell.snapshot();
    let arc = snap
        .grasped_arc_length_m
        .expect("the fingers should hold the cable");
    assert!(
        (arc - 0.5).abs() < 0.02,
        "held at arc {arc} m, not near 0.5 m"
    );
    let normal: f64 = snap
        .pad_contact
        .points
        .iter()
        .map(|p| p.normal_force_n)
        .sum();
    let actual = 15.0 * (1.0 + scenario.gripper_force_error);
    assert!(
        normal > 0.3 * actual && normal <= actual + 1e-9,
        "pad normal force {normal} N vs grip {actual} N"
    );
    // The oracle sees the contact once a frame captured after the grasp arrives.
    let now = rig.clock.now_s();
    rig.clock.advance_to(now + 0.1).expect("advance");
    let touch = rig.touch.tactile_state(rig.clock.now_s()).expect("touch");
    assert!(touch.contact, "the ground-truth touch never saw the grasp");
    assert!(
        touch.age_s >= spec::tactile::LATENCY_S - 1e-9
            && touch.age_s <= spec::tactile::STALE_AFTER_S
    );
    // Lift 3 cm: the held point comes along.
    let tcp = cell.snapshot().tcp_in_board;
    move_to(
        &rig,
        &(Isometry3::translation(0.0, 0.0, 0.03) * tcp),
        0.05,
        2.0,
    );
    let snap = cell.snapshot();
    assert!(
        snap.grasped_arc_length_m.is_some(),
        "the cable slipped out of the fingers while lifting"
    );
    let k = (0.5 / cable_segment_length_m()).round() as usize;
    assert!(
        snap.cable_centreline_in_board_m[k].z > 0.02,
        "the held point stayed on the board"
    );
}

/// The devices keep their contracts: ranges refused, frames at 60 Hz delivered
/// 75 ms late with growing seq, a push into the board trips the protective stop.
#[test]
fn devices_keep_their_contracts() {
    let cell = SimCell::new(Scenario::draw(&reference_task(), 2));
    let rig = cell.rig_without_touch();
    for result in [
        rig.gripper.move_to(0.2, 0.1).map(|_| ()),
        rig.gripper.grasp(100.0, 0.1).map(|_| ()),
        rig.gripper.grasp(10.0, 1.0).map(|_| ()),
    ] {
        assert_eq!(
            result.err().map(|e| e.kind()),
            Some(ErrorKind::InvalidArgument)
        );
    }
    assert!(
        rig.tactile.latest_frame().expect("frame").is_none(),
        "a frame before any was delivered"
    );
    rig.clock.advance_to(0.2).expect("advance");
    let frame = rig
        .tactile
        .latest_frame()
        .expect("frame")
        .expect("frames by 0.2 s");
    assert!((frame.delivered_at_s - frame.captured_at_s - spec::tactile::LATENCY_S).abs() < 1e-9);
    assert!(frame.delivered_at_s <= 0.2 + 1e-9 && frame.delivered_at_s > 0.2 - 1.0 / 60.0 - 1e-9);
    assert_eq!((frame.width, frame.height), (320, 240));
    rig.clock.advance_to(0.25).expect("advance");
    let next = rig.tactile.latest_frame().expect("frame").expect("frame");
    assert!(next.seq > frame.seq);
    let cloud = rig.camera.capture().expect("cloud");
    assert!(!cloud.points_in_camera_m.is_empty());
    // Push the fingertips into the board far from the cable's start.
    let start = cell.snapshot().tcp_in_board;
    let over = Isometry3::from_parts(Vector3::new(0.05, 0.40, 0.02).into(), start.rotation);
    move_to(&rig, &over, 0.1, 5.0);
    let into = Isometry3::from_parts(Vector3::new(0.05, 0.40, -0.01).into(), start.rotation);
    let base = base_from_board();
    let mut stopped = false;
    for _ in 0..1000 {
        let _ = rig.arm.stream_pose(&(base * into));
        let t = rig.clock.now_s() + 0.002;
        rig.clock.advance_to(t).expect("advance");
        if rig.arm.state().expect("state").mode == ArmMode::ProtectiveStop {
            stopped = true;
            break;
        }
    }
    assert!(
        stopped,
        "pushing into the board never tripped the protective stop"
    );
    assert_eq!(
        rig.arm.stream_pose(&(base * over)).err().map(|e| e.kind()),
        Some(ErrorKind::ProtectiveStop)
    );
    rig.arm.reset_protective_stop().expect("reset");
    assert!(rig.arm.stream_pose(&(base * over)).is_ok());
    // Still pressed into the board, the arm backs out when commanded away
    // without tripping again.
    let stopped_at = cell.snapshot().tcp_in_board.translation.z;
    for _ in 0..250 {
        let _ = rig.arm.stream_pose(&(base * over));
        let t = rig.clock.now_s() + 0.002;
        rig.clock.advance_to(t).expect("advance");
        assert_ne!(
            rig.arm.state().expect("state").mode,
            ArmMode::ProtectiveStop,
            "the arm stopped again while backing out of the board"
        );
    }
    let backed_out = cell.snapshot().tcp_in_board.translation.z;
    assert!(
        backed_out > stopped_at + 0.01,
        "the arm did not back out: z {stopped_at} m -> {backed_out} m"
    );
    let _: Arc<dyn cablebt_hw::Clock> = rig.clock.clone();
}
