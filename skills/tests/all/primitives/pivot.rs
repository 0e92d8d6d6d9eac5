//! pivot: follow to a waypoint by the peg, grip firmly, tilt back, down until
//! the board's clockwise torque (back up and descend again once if not found),
//! sweep about the start until the peg's tension, wrap about the peg in the
//! task's direction; all under a guard that the cable stays in the fingers.

use std::f64::consts::FRAC_PI_2;

use cablebt_hw::mock::MockRig;
use cablebt_hw::{ArmCall, GripperCall};
use cablebt_skills::{NodeStatus, PortValue, Tree, TreeDef};
use nalgebra::{Isometry3, Vector2};
use parking_lot::Mutex;

use super::{Cable, DT};
use crate::harness::{
    activations, assert_within_speed_limits, count_reached, holding_at, pose_literal, reached, run,
    shipped, tcp_in_board, times_reached, tool_down_at,
};

use ArmCall::{Stop, StreamPose};

/// The peg at (0.30, 0.25), the cable coming from (0.10, 0.25), the TCP holding
/// it at (0.25, 0.25, 2 cm).
#[derive(Clone, Copy, Default)]
struct World {
    /// The cable slips out of the fingers where it would meet the peg.
    lose_cable_at_peg: bool,
    /// The board is felt only on the second descent.
    board_after_retry: bool,
    /// The board is never felt.
    no_board: bool,
    /// The peg is never felt.
    no_peg: bool,
}

/// The pad: the anchored cable; a clockwise torque once the tilted fingertips
/// bring the cable onto the board (TCP below 12 mm); a tension of 2 N once the
/// low sweep brings the cable within 1 cm of the peg's side (`s` the wrap's sign).
fn script(mock: &MockRig, s: f64, w: World) -> Cable {
    let cable = Cable::from(Vector2::new(0.10, 0.25));
    let phase = Mutex::new((false, false));
    let lost = cable.lost.clone();
    cable.script(mock, move |_, arm, _, st| {
        let p = tcp_in_board(arm).translation.vector;
        let mut ph = phase.lock();
        if p.z < 0.0055 {
            ph.0 = true;
        }
        if ph.0 && p.z > 0.029 {
            ph.1 = true;
        }
        let board = !w.no_board && (!w.board_after_retry || ph.1);
        if p.z < 0.012 && board {
            st.torque_nm = -0.005;
        }
        if p.z < 0.015 && s * (p.y - 0.25) > -0.01 && !w.no_peg {
            if w.lose_cable_at_peg {
                lost.store(true, std::sync::atomic::Ordering::SeqCst);
                st.contact = false;
                st.normal_force_n = 0.0;
            } else {
                st.shear_n.x = st.shear_n.x.max(2.0);
            }
        }
    });
    cable
}

fn pivot(wrap: &str, next: &str, w: World) -> (MockRig, Tree, TreeDef, NodeStatus) {
    let mock = MockRig::new();
    let s = if wrap == "ccw" { 1.0 } else { -1.0 };
    let start = tool_down_at(0.25, 0.25, 0.02, 0.0);
    holding_at(&mock, &start);
    script(&mock, s, w);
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

/// The arm's calls from time `t_s` on, runs collapsed.
fn arm_calls_from(mock: &MockRig, t_s: f64) -> Vec<ArmCall> {
    let mut out: Vec<ArmCall> = Vec::new();
    for c in mock.arm.commands().iter().filter(|c| c.t_s >= t_s) {
        if out.last() != Some(&c.command.call()) {
            out.push(c.command.call());
        }
    }
    out
}

fn gripper_calls_from(mock: &MockRig, t_s: f64) -> Vec<GripperCall> {
    mock.gripper
        .commands()
        .iter()
        .filter(|c| c.t_s >= t_s)
        .map(|c| c.command.call())
        .collect()
}

/// The signed angle swept about `c` by the targets.
fn swept_about(poses: &[Isometry3<f64>], c: Vector2<f64>) -> f64 {
    let angle = |p: &Isometry3<f64>| {
        let v = p.translation.vector.xy() - c;
        v.y.atan2(v.x)
    };
    poses
        .windows(2)
        .map(|w| cablebt_core::frames::wrap_angle(angle(&w[1]) - angle(&w[0])))
        .sum()
}

/// When the firm grip took over from the follow.
fn gripped_at(tree: &mut Tree, def: &TreeDef) -> (Vec<cablebt_skills::TraceEvent>, f64) {
    let trace = tree.drain_trace();
    let t = times_reached(&trace, def, "grip firmly", NodeStatus::Success)[0];
    (trace, t)
}

#[test]
fn pivot_tucks_on_board_contact_sweeps_until_the_peg_and_wraps_counter_clockwise() {
    let (mock, mut tree, def, status) = pivot("ccw", "0.30;0.40;0", World::default());
    assert_eq!(status, NodeStatus::Success, "{:?}", tree.failure_reason());
    let (trace, t0) = gripped_at(&mut tree, &def);
    assert!(reached(&trace, &def, "follow to", NodeStatus::Success));
    // Tilt and descend, stopped by the board; sweep, stopped by the peg; wrap.
    assert_eq!(
        arm_calls_from(&mock, t0),
        vec![StreamPose, Stop, StreamPose, Stop, StreamPose]
    );
    assert!(
        gripper_calls_from(&mock, t0).is_empty(),
        "the cable stays held: {:?}",
        gripper_calls_from(&mock, t0)
    );
    // The follow ended at the waypoint 3 cm past the peg, 2 cm to its right
    // (the peg is left of the cable for a counter-clockwise wrap), 3 cm up.
    let draw = activations(&mock, &trace, &def, "draw the cable to the target");
    let way = draw[0].last().unwrap();
    assert!(
        (way.translation.vector - nalgebra::Vector3::new(0.33, 0.23, 0.03)).norm() < 1e-6,
        "{way}"
    );
    let tilt = activations(&mock, &trace, &def, "tilt back");
    let tilted = tilt[0].last().unwrap();
    assert!(
        (way.rotation.angle_to(&tilted.rotation) - 0.3).abs() < 1e-6,
        "tilted {} rad",
        way.rotation.angle_to(&tilted.rotation)
    );
    // Down until the board: stopped where the torque appeared, under 12 mm.
    let down = &activations(&mock, &trace, &def, "down")[0];
    let low = down.last().unwrap().translation.z;
    assert!((0.0115..0.012).contains(&low), "board found at {low} m");
    // The sweep runs low (under the cap), about the start, counter-clockwise,
    // until the peg; the wrap turns a quarter turn and 0.3 rad about the peg.
    let sweep = &activations(&mock, &trace, &def, "sweep about the start")[0];
    assert!(sweep.iter().all(|p| (p.translation.z - low).abs() < 1e-9));
    let swept = swept_about(sweep, Vector2::new(0.25, 0.25));
    assert!(swept > 0.0 && swept < 0.8, "swept {swept} rad");
    assert!(reached(&trace, &def, "peg contact", NodeStatus::Success));
    let wrap = &activations(&mock, &trace, &def, "wrap about the peg")[0];
    let turned = swept_about(wrap, Vector2::new(0.30, 0.25));
    assert!(
        (turned - (FRAC_PI_2 + 0.3)).abs() < 0.05,
        "wrapped {turned} rad about the peg"
    );
    assert!(reached(&trace, &def, "board contact", NodeStatus::Success));
    assert!(matches!(tree.blackboard("end"), Some(PortValue::Pose3(_))));
    assert_within_speed_limits(&mock);
}

#[test]
fn pivot_wraps_clockwise_when_asked() {
    let (mock, mut tree, def, status) = pivot("cw", "0.30;0.10;0", World::default());
    assert_eq!(status, NodeStatus::Success, "{:?}", tree.failure_reason());
    let (trace, _) = gripped_at(&mut tree, &def);
    let wrap = &activations(&mock, &trace, &def, "wrap about the peg")[0];
    let turned = swept_about(wrap, Vector2::new(0.30, 0.25));
    assert!(
        (turned + (FRAC_PI_2 + 0.3)).abs() < 0.05,
        "wrapped {turned} rad about the peg"
    );
    let sweep = &activations(&mock, &trace, &def, "sweep about the start")[0];
    assert!(
        swept_about(sweep, Vector2::new(0.25, 0.25)) < 0.0,
        "sweeps clockwise"
    );
    // The waypoint is on the other side of the peg.
    let way = activations(&mock, &trace, &def, "draw the cable to the target")[0]
        .last()
        .copied()
        .unwrap();
    assert!((way.translation.y - 0.27).abs() < 1e-6, "{way}");
}

#[test]
fn pivot_backs_up_and_descends_again_when_the_board_is_not_found() {
    let w = World {
        board_after_retry: true,
        ..World::default()
    };
    let (mock, mut tree, def, status) = pivot("ccw", "0.30;0.40;0", w);
    assert_eq!(status, NodeStatus::Success, "{:?}", tree.failure_reason());
    let (trace, t0) = gripped_at(&mut tree, &def);
    // Tilt and the whole first descent; back up; the second descent, stopped by
    // the board; sweep; wrap.
    assert_eq!(
        arm_calls_from(&mock, t0),
        vec![StreamPose, Stop, StreamPose, Stop, StreamPose]
    );
    let downs = activations(&mock, &trace, &def, "down");
    assert_eq!(downs.len(), 2);
    let first_low = downs[0].last().unwrap().translation.z;
    assert!(
        (first_low - 0.005).abs() < 1e-4,
        "the first descent went its whole 25 mm, to {first_low}"
    );
    let back = &activations(&mock, &trace, &def, "back up")[0];
    assert!(
        (back.last().unwrap().translation.z - 0.03).abs() < 1e-9,
        "backed up to the tilt pose"
    );
    assert_eq!(
        count_reached(&trace, &def, "back up", NodeStatus::Success),
        1
    );
    assert!(downs[1].last().unwrap().translation.z > 0.0115);
    assert_within_speed_limits(&mock);
}

#[test]
fn pivot_fails_after_two_descents_without_the_board() {
    let w = World {
        no_board: true,
        ..World::default()
    };
    let (mock, mut tree, def, status) = pivot("ccw", "0.30;0.40;0", w);
    assert_eq!(status, NodeStatus::Failure);
    let reason = tree.failure_reason().unwrap();
    assert!(
        reason.starts_with("RetryUntilSuccessful \"find the board\"")
            && reason.contains("gave up after 2 attempts"),
        "{reason}"
    );
    let (trace, _) = gripped_at(&mut tree, &def);
    let downs = activations(&mock, &trace, &def, "down");
    assert_eq!(downs.len(), 2);
    assert!(
        downs
            .iter()
            .all(|d| (d.last().unwrap().translation.z - 0.005).abs() < 1e-4)
    );
    assert!(
        activations(&mock, &trace, &def, "sweep about the start").is_empty(),
        "no sweep without the board"
    );
}

#[test]
fn pivot_fails_when_the_sweep_never_meets_the_peg() {
    let w = World {
        no_peg: true,
        ..World::default()
    };
    let (mock, mut tree, def, status) = pivot("ccw", "0.30;0.40;0", w);
    assert_eq!(status, NodeStatus::Failure);
    let (trace, _) = gripped_at(&mut tree, &def);
    let sweep = &activations(&mock, &trace, &def, "sweep about the start")[0];
    let swept = swept_about(sweep, Vector2::new(0.25, 0.25));
    assert!(
        (swept - 0.8).abs() < 0.01,
        "swept the whole 0.8 rad: {swept}"
    );
    assert!(
        activations(&mock, &trace, &def, "wrap about the peg").is_empty(),
        "no wrap without the peg"
    );
    assert!(tree.blackboard("end").is_none(), "no hand-off");
}

#[test]
fn pivot_stops_the_sweep_and_fails_when_the_cable_slips_out() {
    let w = World {
        lose_cable_at_peg: true,
        ..World::default()
    };
    let (mock, mut tree, def, status) = pivot("ccw", "0.30;0.40;0", w);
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
    let trace = tree.drain_trace();
    assert!(reached(
        &trace,
        &def,
        "sweep about the start",
        NodeStatus::Idle
    ));
    assert!(!reached(
        &trace,
        &def,
        "wrap about the peg",
        NodeStatus::Running
    ));
}

/// The issue: wrap "keeping the tension (closed loop on the shear along the
/// cable)". Here the cable goes slack half way round the peg; a closed-loop wrap
/// moves out from the peg until the tension is back. Today the wrap is an open
/// arc of fixed radius.
#[test]
#[ignore = "not yet in the tree: the wrap is an open-loop arc, not closed on the tension"]
fn pivot_keeps_the_tension_while_wrapping() {
    let mock = MockRig::new();
    let start = tool_down_at(0.25, 0.25, 0.02, 0.0);
    holding_at(&mock, &start);
    let cable = Cable::from(Vector2::new(0.10, 0.25));
    cable.script(&mock, |_, arm, _, st| {
        let p = tcp_in_board(arm).translation.vector;
        if p.z < 0.012 {
            st.torque_nm = -0.005;
        }
        // Against the peg while low and left of it, then slack once round past
        // its far side (y > 0.26), unless pulled out past 4 cm from its axis.
        let r = (p.xy() - Vector2::new(0.30, 0.25)).norm();
        if p.z < 0.015 && p.y > 0.24 {
            st.shear_n.x = if p.y > 0.26 && r < 0.04 { 0.0 } else { 2.0 };
        }
    });
    let (mut tree, def) = shipped(
        &mock,
        "pivot",
        &[
            ("fixture", "0.30;0.25;0"),
            ("prev_fixture", "0.10;0.25;0"),
            ("next_fixture", "0.30;0.40;0"),
            ("wrap", "ccw"),
            ("start_pose", &pose_literal(&start)),
            ("end_pose", "{end}"),
            ("descend_m", "0.025"),
        ],
    );
    let (status, _) = run(&mock, &mut tree, DT, 60.0);
    assert_eq!(status, NodeStatus::Success, "{:?}", tree.failure_reason());
    let trace = tree.drain_trace();
    let wrap = &activations(&mock, &trace, &def, "wrap about the peg")[0];
    let radius = |p: &Isometry3<f64>| (p.translation.vector.xy() - Vector2::new(0.30, 0.25)).norm();
    let grew = radius(wrap.last().unwrap()) - radius(&wrap[0]);
    assert!(
        grew > 0.005,
        "the wrap moved out {grew} m to keep the cable taut"
    );
}

/// The issue: "check by touch (a pull that meets resistance) that the wrap
/// holds before handing off". A wrap that slipped off the peg (no resistance to
/// a pull) must fail the pivot. Today pivot hands off after the arc.
#[test]
#[ignore = "not yet in the tree: no tug after the wrap to check that it holds"]
fn pivot_checks_by_a_tug_that_the_wrap_holds() {
    let mock = MockRig::new();
    let start = tool_down_at(0.25, 0.25, 0.02, 0.0);
    holding_at(&mock, &start);
    let cable = Cable::from(Vector2::new(0.10, 0.25));
    let wrapped = Mutex::new(false);
    cable.script(&mock, move |_, arm, _, st| {
        let p = tcp_in_board(arm).translation.vector;
        if p.z < 0.012 {
            st.torque_nm = -0.005;
        }
        let mut w = wrapped.lock();
        if p.y > 0.28 {
            *w = true;
        }
        // The peg resists while the cable goes round it; once round, it has
        // slipped off: nothing resists any more.
        st.shear_n.x = if *w {
            0.0
        } else if p.z < 0.015 && p.y > 0.24 {
            2.0
        } else {
            st.shear_n.x
        };
    });
    let (mut tree, def) = shipped(
        &mock,
        "pivot",
        &[
            ("fixture", "0.30;0.25;0"),
            ("prev_fixture", "0.10;0.25;0"),
            ("next_fixture", "0.30;0.40;0"),
            ("wrap", "ccw"),
            ("start_pose", &pose_literal(&start)),
            ("end_pose", "{end}"),
            ("descend_m", "0.025"),
        ],
    );
    let (status, _) = run(&mock, &mut tree, DT, 60.0);
    assert_eq!(
        status,
        NodeStatus::Failure,
        "a wrap that does not hold is not handed off"
    );
    let trace = tree.drain_trace();
    let t_wrap = times_reached(&trace, &def, "wrap about the peg", NodeStatus::Success)[0];
    assert!(
        mock.arm
            .commands()
            .iter()
            .any(|c| c.t_s > t_wrap && c.command.call() == StreamPose),
        "a tug after the wrap"
    );
}
