//! The referee on physics: a history recorded while the world steps, mode C
//! filed from it, and a grasp judged only after the runner's release.
#![allow(clippy::expect_used, clippy::unwrap_used)] // test helpers outside #[test] fns

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};

use cablebt_core::frames::base_from_board;
use cablebt_core::{Fixture, FixtureType, Pose2D, Task, spec};
use cablebt_hw::{OpState, Rig};
use cablebt_sim::history::History;
use cablebt_sim::judging::referee::{FailureMode, Referee, fingers_clear};
use cablebt_sim::physics::world::{World, WorldSetup, straight_nodes};
use cablebt_sim::release::release_and_clear;
use cablebt_sim::scenario::{cable_segment_length_m, reference_task};
use cablebt_sim::{PlacedFixture, Scenario, SimCell};

mod common;
use common::hold;

/// Steps the world until `t_s`, moving every holder by `velocity` each step,
/// recording the history as the cell does.
fn run_until(world: &mut World, history: &mut History, t_s: f64, velocity: Vector3<f64>) {
    let dt = world.config.dt_s;
    while world.time_s < t_s - 1e-3 * dt {
        for h in world.holders.iter_mut() {
            h.target_in_board_m += velocity * dt;
        }
        world.step();
        history.record_if_due(world);
    }
}

/// A short cable pressed into a slot by two pairs of holders and let go
/// holds at 10 s; holders then lift its middle out and lay it 40 mm aside,
/// and at 20 s it no longer holds. From the recorded history the referee
/// files mode C (held, then lost), with the time it first held.
#[test]
fn a_slot_that_holds_at_10_s_and_is_pulled_out_by_20_s_is_mode_c() {
    let pose = Pose2D {
        x: 0.30,
        y: 0.20,
        yaw: 0.0,
    };
    let slot = PlacedFixture {
        id: "s1".into(),
        kind: FixtureType::Slot,
        nominal_pose: pose,
        actual_pose: pose,
        wrap: None,
    };
    // The referee of a board with that one slot.
    let mut scenario = Scenario::draw(
        &Task {
            board_id: "mode-c".into(),
            route: vec![Fixture {
                id: "s1".into(),
                kind: Some(FixtureType::Slot),
                pose,
                wrap: None,
            }],
        },
        1,
    );
    scenario.fixtures = vec![slot.clone()];
    let referee = Referee::new(&scenario);

    let segments = 20;
    let l = cable_segment_length_m();
    let start = Point3::new(0.30 - 0.5 * segments as f64 * l, 0.20, 0.032);
    let mut world = World::new(WorldSetup {
        fixtures: vec![slot.clone()],
        ..WorldSetup::bare(straight_nodes(start, Vector3::x(), segments))
    });
    let mut history = History::default();
    history.record_if_due(&world);
    // Pressed down into the channel, held 1 cm beyond the walls' ends.
    let near =
        ((0.5 * segments as f64 * l - spec::slot::HALF_LENGTH_M - 0.01) / l).floor() as usize;
    world.holders = vec![
        hold(&world, near - 1),
        hold(&world, near),
        hold(&world, segments - near),
        hold(&world, segments - near + 1),
    ];
    let floor = spec::slot::FLOOR_Z_M + 0.5 * spec::cable::DIAMETER_M;
    let press_s = (0.032 - floor) / 0.01;
    run_until(
        &mut world,
        &mut history,
        press_s,
        Vector3::new(0.0, 0.0, -0.01),
    );
    world.holders.clear();
    run_until(&mut world, &mut history, 10.0, Vector3::zeros());
    let at_10 = referee.holds(0, &world.snapshot());
    println!("t = 10 s: {}", at_10.detail);
    assert!(
        at_10.holds,
        "the pressed cable is not in the slot: {}",
        at_10.detail
    );

    // At 12 s holders take the middle, lift it 45 mm, carry it 40 mm aside,
    // lower it onto the board and let go at 20 s.
    run_until(&mut world, &mut history, 12.0, Vector3::zeros());
    let mid = segments / 2;
    world.holders = vec![
        hold(&world, mid - 1),
        hold(&world, mid),
        hold(&world, mid + 1),
    ];
    run_until(
        &mut world,
        &mut history,
        14.0,
        Vector3::new(0.0, 0.0, 0.0225),
    );
    run_until(&mut world, &mut history, 16.0, Vector3::new(0.0, 0.02, 0.0));
    run_until(
        &mut world,
        &mut history,
        18.0,
        Vector3::new(0.0, 0.0, -0.0225),
    );
    run_until(&mut world, &mut history, 20.0, Vector3::zeros());
    world.holders.clear();
    let at_20 = referee.holds(0, &world.snapshot());
    println!("t = 20 s: {}", at_20.detail);
    assert!(
        !at_20.holds,
        "the cable was not pulled out: {}",
        at_20.detail
    );
    run_until(&mut world, &mut history, 21.0, Vector3::zeros());

    let s = history.samples();
    let rate_hz = (s.len() - 1) as f64 / (s[s.len() - 1].time_s - s[0].time_s);
    let end = world.snapshot();
    let clear = fingers_clear(&end);
    let verdict = referee.judge_task(&end, s);
    println!(
        "history: {} snapshots, {rate_hz:.1} Hz; {}; verdict {:?}",
        s.len(),
        clear.detail,
        verdict.failure
    );
    assert!(rate_hz >= 10.0, "history at {rate_hz} Hz");
    assert!(clear.clear);
    assert!(!verdict.success);
    let (mode, reason) = verdict.failure.clone().expect("a failure");
    assert_eq!(mode, FailureMode::CableEscaped, "{reason}");
    let first = verdict.per_fixture[0].first_held_s.expect("held once");
    println!("slot s1 first held at t = {first:.2} s");
    assert!(first < 10.0, "first held at {first} s");
    // Without the history (the final state only) it could not be C.
    let blind = referee.judge_task(&end, &[]);
    println!("final state only: {:?}", blind.failure);
    assert_ne!(blind.failure.map(|f| f.0), Some(FailureMode::CableEscaped));
}

fn down_at(p: Vector3<f64>, yaw: f64) -> Isometry3<f64> {
    let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    Isometry3::from_parts(
        p.into(),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw) * down,
    )
}

/// Streams the TCP (in B) toward `target` at `speed`, 2 ms a cycle.
fn move_to(rig: &Rig, target: &Isometry3<f64>, speed: f64, max_s: f64) {
    let base = base_from_board();
    let mut tcp = base.inverse() * rig.arm.state().unwrap().tcp_in_base;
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
        rig.arm.stream_pose(&(base * tcp)).unwrap();
        let t = rig.clock.now_s() + 0.002;
        rig.clock.advance_to(t).unwrap();
        if f >= 1.0 {
            rig.clock.advance_to(t + 0.15).unwrap();
            return;
        }
        assert!(t < t_end, "the TCP never reached its target");
    }
}

/// A cable grasped through the rig: the cell's history records the run at
/// 20 Hz; the task judged while the fingers hold the cable is not yet
/// judged; after `release_and_clear` the fingers are clear and it is.
#[test]
fn a_grasped_cable_is_judged_only_after_the_runners_release() {
    let scenario = Scenario::draw(&reference_task(), 5);
    let cell = SimCell::new(scenario.clone());
    let rig = cell.rig_without_touch();
    let snap = cell.snapshot();
    let line = &snap.cable_centreline_in_board_m;
    let k = (0.5 / cable_segment_length_m()).round() as usize;
    let d = line[k + 1] - line[k - 1];
    let yaw = d.y.atan2(d.x);
    let p = line[k].coords;
    move_to(&rig, &down_at(Vector3::new(p.x, p.y, 0.03), yaw), 0.1, 5.0);
    let open = rig.gripper.move_to(0.03, 0.2).unwrap();
    while !open.poll().is_done() {
        let t = rig.clock.now_s() + 0.002;
        rig.clock.advance_to(t).unwrap();
    }
    move_to(
        &rig,
        &down_at(Vector3::new(p.x, p.y, 0.0008), yaw),
        0.05,
        3.0,
    );
    let grasp = rig.gripper.grasp(15.0, 0.05).unwrap();
    while !grasp.poll().is_done() {
        let t = rig.clock.now_s() + 0.002;
        rig.clock.advance_to(t).unwrap();
    }
    assert_eq!(grasp.poll(), OpState::Succeeded);
    let referee = Referee::new(&scenario);
    let held = cell.snapshot();
    let v = referee.judge_task(&held, cell.history().samples());
    println!("held: {:?}", v.not_judged);
    assert!(v.not_judged.is_some() && !v.success, "{v:?}");

    let arm = rig.arm.state().unwrap();
    println!(
        "before release: arm {:?}, TCP z {:.4} m, wrench {:?}",
        arm.mode, held.tcp_in_board.translation.z, arm.tcp_wrench_in_base.force_n
    );
    let report = release_and_clear(&cablebt_hw::limits::limit_rig(rig.clone())).unwrap();
    let end = cell.snapshot();
    let clear = fingers_clear(&end);
    let history = cell.history();
    let s = history.samples();
    let gaps: Vec<f64> = s.windows(2).map(|w| w[1].time_s - w[0].time_s).collect();
    let max_gap = gaps.iter().copied().fold(0.0, f64::max);
    let v = referee.judge_task(&end, s);
    println!(
        "release: {report:?}; {}; history {} snapshots to t = {:.2} s, largest gap {:.3} s; verdict {:?} / {:?}",
        clear.detail,
        s.len(),
        end.time_s,
        max_gap,
        v.not_judged,
        v.failure
    );
    assert!(report.notes.is_empty(), "{:?}", report.notes);
    assert!(clear.clear, "{}", clear.detail);
    assert!(v.not_judged.is_none(), "{v:?}");
    assert!(max_gap <= 0.1 + 1e-9, "a gap of {max_gap} s in the history");
    assert!(s.iter().all(|x| x.pad_contact.points.is_empty()));
}

/// A finger driven sideways into the START clamp until the arm stops
/// protectively: the runner's release backs the tool out of the contact
/// before lifting, so the lift is not stopped again and the state can be
/// judged (before, the lift tripped the stop at once and the fingers stayed
/// on the cable: board4, every trial).
#[test]
fn the_release_backs_out_of_a_fixture_a_stop_left_the_fingers_pressed_into() {
    let scenario = Scenario::draw(&reference_task(), 5);
    let cell = SimCell::new(scenario.clone());
    let rig = cell.rig_without_touch();
    let start = scenario
        .fixtures
        .iter()
        .find(|f| f.kind == FixtureType::Start)
        .expect("a START");
    let pose = start.actual_pose;
    let along = Vector3::new(pose.yaw.cos(), pose.yaw.sin(), 0.0);
    let face = Vector3::new(pose.x, pose.y, 0.0) + along * 0.020;
    let half_finger = 0.5 * spec::gripper_geometry::FINGER_SIZE_M[0];
    // Fingers nearly closed, T's x along the clamp's axis, tips 12 mm up, the
    // near finger end 5 mm from the clamp's +x face.
    let close = rig.gripper.move_to(0.008, 0.2).unwrap();
    while !close.poll().is_done() {
        let t = rig.clock.now_s() + 0.002;
        rig.clock.advance_to(t).unwrap();
    }
    let off = face + along * (half_finger + 0.005);
    move_to(
        &rig,
        &down_at(off + Vector3::new(0.0, 0.0, 0.06), pose.yaw),
        0.1,
        5.0,
    );
    move_to(
        &rig,
        &down_at(off + Vector3::new(0.0, 0.0, 0.012), pose.yaw),
        0.05,
        3.0,
    );
    // Into the clamp at 10 mm/s until the arm stops.
    let base = base_from_board();
    let mut tcp = base.inverse() * rig.arm.state().unwrap().tcp_in_base;
    let mut stopped = false;
    for _ in 0..2000 {
        tcp.translation.vector -= along * (0.01 * 0.002);
        if rig.arm.stream_pose(&(base * tcp)).is_err() {
            stopped = true;
            break;
        }
        let t = rig.clock.now_s() + 0.002;
        rig.clock.advance_to(t).unwrap();
    }
    assert!(stopped, "the arm never stopped against the clamp");
    let report = release_and_clear(&cablebt_hw::limits::limit_rig(rig.clone())).unwrap();
    println!("release: {report:?}");
    assert!(report.backed_out_m > 0.0, "{report:?}");
    assert!(report.backed_out_m <= spec::referee::RELEASE_BACKOUT_MAX_M + 1e-9);
    assert!(
        (report.lifted_m - spec::referee::RELEASE_LIFT_M).abs() < 1e-6,
        "{report:?}"
    );
    // Lifted clear, the fingers open wide.
    let width = rig.gripper.state().unwrap().width_m;
    assert!(
        width >= spec::referee::RELEASE_WIDE_OPENING_M - 1e-4,
        "{width}"
    );
}
