//! slot: swing aside about the previous fixture, down to the board, loosen
//! and slide along the cable (radially from the previous fixture) beside the
//! slot to past its far end, grip, pull the span taut, lift over the walls,
//! swing until the span passes the slot's mouth, lower onto the walls, onto the
//! slot's axis past its far end, straighten, straight down; on an in-plane
//! torque spike wiggle across the slot while descending until the torque
//! clears, then straight down again; a bounded number of wiggles; a tug across
//! the slot that the walls must resist (the cable seated), a bounded redo when
//! they do not; hand off gripping.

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

use ArmCall::Stop;

/// The slot at (0.30, 0.20) along B's x, the previous fixture at (0.15, 0.20),
/// the cable held from (0.25, 0.20, 5 cm). Below `wall_z` the cable presses on
/// a wall (0.02 N m), over the axis past the far end, until the wiggle has moved it `clear_m` sideways (never,
/// if `None`).
fn slot(
    wall_z: Option<f64>,
    clear_m: Option<f64>,
    extra: &[(&str, &str)],
) -> (MockRig, Tree, TreeDef, NodeStatus) {
    slot_seated(true, wall_z, clear_m, extra)
}

/// As [`slot`]; `seated` says whether the cable down past the far end is in
/// the channel (a tug across then meets the walls).
fn slot_seated(
    seated: bool,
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
        // Down past the far end, the cable in the channel: a tug across the
        // slot meets the walls, felt as tension along the cable.
        let off = (p.y - 0.20).abs();
        if p.x > 0.33 && p.z < 0.012 && off > 0.004 && off < 0.012 && seated {
            st.shear_n.x = 1.0;
        }
        let Some(wall_z) = wall_z else { return st };
        // Over the slot's axis past its far end (not the slide beside it).
        let over_axis = p.x > 0.33 && (p.y - 0.20).abs() < 0.005;
        let mut r = resolved.lock();
        if over_axis && p.z < wall_z && clear_m.is_some_and(|c| (p.y - 0.20).abs() > c) {
            *r = true;
        }
        if over_axis && p.z < wall_z && !*r {
            st.torque_nm = 0.02;
        }
        st
    });
    let (mut tree, def) = shipped_slot(&mock, &start, extra);
    let (status, _) = run(&mock, &mut tree, DT, 120.0);
    (mock, tree, def, status)
}

/// The shipped slot at (0.30, 0.20) along B's x, the previous fixture at
/// (0.15, 0.20), the next at (0.45, 0.20), starting from `start`.
fn shipped_slot(
    mock: &MockRig,
    start: &nalgebra::Isometry3<f64>,
    extra: &[(&str, &str)],
) -> (Tree, TreeDef) {
    let start = pose_literal(start);
    let mut ports = vec![
        ("fixture", "0.30;0.20;0"),
        ("prev_fixture", "0.15;0.20;0"),
        ("next_fixture", "0.45;0.20;0"),
        ("end_pose", "{end}"),
        ("start_pose", start.as_str()),
    ];
    ports.extend_from_slice(extra);
    shipped(mock, "slot", &ports)
}

/// Where the descent ends: 2 cm past the slot's far end on its axis.
fn held_x() -> f64 {
    0.30 + cablebt_core::spec::slot::HALF_LENGTH_M + 0.02
}

/// Where these scripts' slot hands off: they feel no tension at the bottom,
/// so the pull that takes up the slack there runs its whole 2 cm along the axis.
fn handed_off_x() -> f64 {
    held_x() + 0.02
}

#[test]
fn slot_slides_beside_the_slot_swings_over_and_goes_straight_down() {
    let (mock, mut tree, def, status) = slot(None, None, &[]);
    assert_eq!(status, NodeStatus::Success, "{:?}", tree.failure_reason());
    assert_eq!(
        arm_calls(&mock).iter().filter(|c| **c == Stop).count(),
        1,
        "stopped only where the tug meets the walls: {:?}",
        arm_calls(&mock)
    );
    assert_eq!(
        gripper_calls(&mock),
        vec![GripperCall::Release, GripperCall::Stop, GripperCall::Grasp],
        "already held firmly; loosen to slide, grip again, and hand off still gripping"
    );
    let trace = tree.drain_trace();
    let slide = &activations(&mock, &trace, &def, "slide beside the slot")[0];
    // Radial from the clamp's exit (0.17, 0.20), T's x along the line, the
    // fingers (10.5 mm across, 10 mm along) clear of the walls.
    let exit = nalgebra::Vector2::new(0.17, 0.20);
    let first = slide[0].translation.vector.xy();
    let last = slide.last().unwrap().translation.vector.xy();
    let line = (last - first).normalize();
    let radial = (first - exit).normalize();
    let yaw = cablebt_skills::geometry::heading_of(slide.last().unwrap());
    println!(
        "slide from {first} to {last}, {:.1} deg off the axis, T's x at {:.1} deg",
        line.y.atan2(line.x).to_degrees(),
        yaw.to_degrees()
    );
    assert!(
        slide.iter().all(|p| (p.translation.z - 0.001).abs() < 1e-6),
        "the slide runs on the board"
    );
    assert!((line - radial).norm() < 1e-3, "radial from the exit");
    assert!((yaw - line.y.atan2(line.x)).abs() < 1e-3, "T's x along it");
    for p in slide {
        let q = p.translation.vector.xy();
        let near = nalgebra::Vector2::new(q.x.clamp(0.275, 0.325), q.y.clamp(0.188, 0.212));
        assert!(
            (q - near).norm() > 0.0105,
            "the fingers clear the walls at {q}"
        );
    }
    assert!(
        (last - exit).norm() > held_x() - 0.17,
        "slid out past the far end's distance"
    );
    let swing = &activations(&mock, &trace, &def, "swing over the mouth")[0];
    assert!(
        swing.iter().all(|p| p.translation.z > 0.025 + 0.01),
        "the swing runs over the walls"
    );
    let mouth = swing.last().unwrap().translation.vector;
    assert!(
        (mouth.y - 0.20).abs() < 1e-6,
        "the span passes the mouth's middle: {mouth}"
    );
    let down = &activations(&mock, &trace, &def, "down into the slot")[0];
    let end = down.last().unwrap().translation.vector;
    assert!(
        (end - Vector3::new(held_x(), 0.20, 0.006)).norm() < 1e-6,
        "down on the axis past the far end: {end}"
    );
    assert!(activations(&mock, &trace, &def, "wiggle down").is_empty());
    let Some(PortValue::Pose3(end)) = tree.blackboard("end") else {
        panic!("no end pose")
    };
    assert!((end.translation.vector - Vector3::new(handed_off_x(), 0.20, 0.006)).norm() < 1e-3);
    assert_within_speed_limits(&mock);
}

/// Below 1.5 cm the cable hits a wall until the wiggle has moved it 1.5 mm sideways.
#[test]
fn slot_wiggles_on_a_torque_spike_until_it_clears_then_descends() {
    let (mock, mut tree, def, status) = slot(Some(0.015), Some(0.0015), &[]);
    assert_eq!(status, NodeStatus::Success, "{:?}", tree.failure_reason());
    let calls = arm_calls(&mock);
    assert_eq!(
        calls.iter().filter(|c| **c == Stop).count(),
        3,
        "stopped by the spike, when it clears, and where the tug meets the walls: {calls:?}"
    );
    let trace = tree.drain_trace();
    let downs = activations(&mock, &trace, &def, "down into the slot");
    assert_eq!(downs.len(), 2);
    let hit = downs[0].last().unwrap().translation.z;
    assert!(
        (0.0145..0.015).contains(&hit),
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
    let x0 = wiggle[0].translation.x;
    assert!(
        wiggle.iter().all(|p| (p.translation.x - x0).abs() < 1e-9),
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
        (end.translation.vector - Vector3::new(handed_off_x(), 0.20, 0.006)).norm() < 0.001,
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

/// A wall the wiggle never clears, 2 cm up: `max_wiggles` wiggles of at most
/// 5 mm down each (or the bottom, 3 mm above the end of the descent, reached),
/// then Failure with the count, still holding the cable.
#[test]
fn slot_gives_up_after_max_wiggles_without_letting_go() {
    let (mock, mut tree, def, status) = slot(
        Some(0.0199),
        None,
        &[("max_wiggles", "2"), ("max_seat_attempts", "1")],
    );
    assert_eq!(status, NodeStatus::Failure);
    let reason = tree.failure_reason().unwrap();
    assert!(
        reason.starts_with("RetryUntilSuccessful \"descend, wiggling on torque\"")
            && reason.contains("gave up after 2 attempts"),
        "{reason}"
    );
    let trace = tree.drain_trace();
    let wiggles = activations(&mock, &trace, &def, "wiggle down");
    assert_eq!(wiggles.len(), 2);
    for w in &wiggles {
        let dz = w[0].translation.z - w.last().unwrap().translation.z;
        assert!(dz <= 0.005 + 1e-9 && dz > 0.0049, "wiggled {dz} m down");
    }
    assert_eq!(
        count_reached(&trace, &def, "wiggle down", NodeStatus::Success),
        2,
        "each wiggle ran its whole descent"
    );
    let released_after_grip = gripper_commands(&mock)
        .iter()
        .skip_while(|c| !matches!(c, GripperCommand::Grasp { .. }))
        .any(|c| matches!(c, GripperCommand::Release { .. }));
    assert!(!released_after_grip, "the cable is not let go");
    assert!(tree.blackboard("end").is_none());
}

/// The issue: "confirm by touch that the cable is seated (a lateral tug that
/// the walls resist) before release; a bounded redo when it is not". Here the
/// cable reaches the bottom but is not in the channel: a tug across the slot
/// meets no resistance (no tension rises along the cable), so the slot redoes
/// the seating (back up onto the axis, straighten, descend, tug) up to
/// `max_seat_attempts` times, then fails still gripping.
#[test]
fn slot_checks_the_cable_is_seated_before_letting_go() {
    let (mock, mut tree, def, status) =
        slot_seated(false, None, None, &[("max_seat_attempts", "3")]);
    assert_eq!(
        status,
        NodeStatus::Failure,
        "an unseated cable is not handed off"
    );
    let reason = tree.failure_reason().unwrap();
    assert!(
        reason.contains("seat, checked by a tug") && reason.contains("gave up after 3 attempts"),
        "{reason}"
    );
    let trace = tree.drain_trace();
    let tugs = activations(&mock, &trace, &def, "tug across");
    let downs = activations(&mock, &trace, &def, "down into the slot");
    println!("{} tugs, {} descents", tugs.len(), downs.len());
    assert_eq!(tugs.len(), 3, "one tug a seating, bounded");
    assert_eq!(downs.len(), 3, "each redo descends again");
    for t in &tugs {
        let side = (t.last().unwrap().translation.y - 0.20).abs();
        assert!((side - 0.008).abs() < 1e-6, "a lateral tug of {side} m");
    }
    assert!(
        !gripper_commands(&mock)
            .iter()
            .skip_while(|c| !matches!(c, GripperCommand::Grasp { .. }))
            .any(|c| matches!(c, GripperCommand::Release { .. })),
        "not let go"
    );
    assert!(tree.blackboard("end").is_none());
}

/// Seated on the second try: the first tug meets nothing, the redo's does.
#[test]
fn slot_redoes_an_unseated_cable_once_then_hands_off() {
    let mock = MockRig::new();
    let start = tool_down_at(0.25, 0.20, 0.05, 0.0);
    holding_at(&mock, &start);
    // The first tug's whole length (8 mm at 3 mm/s) meets nothing; a tug
    // more than 5 s after it began is resisted.
    let first_out = Mutex::new(None::<f64>);
    mock.touch.script_fn(move |t, arm, g| {
        let mut st = pad_from_gripper(g);
        let p = tcp_in_board(arm).translation.vector;
        let off = (p.y - 0.20).abs();
        let out = p.x > 0.33 && p.z < 0.012 && off > 0.004 && off < 0.012;
        let mut first = first_out.lock();
        if out && first.is_none() {
            *first = Some(t);
        }
        if out && first.is_some_and(|t0| t > t0 + 5.0) {
            st.shear_n.x = 1.0;
        }
        st
    });
    let (mut tree, def) = shipped_slot(&mock, &start, &[]);
    let (status, _) = run(&mock, &mut tree, DT, 200.0);
    assert_eq!(status, NodeStatus::Success, "{:?}", tree.failure_reason());
    let trace = tree.drain_trace();
    let seatings =
        crate::harness::times_reached(&trace, &def, "onto the slot's axis", NodeStatus::Success);
    let tugs = activations(&mock, &trace, &def, "tug across");
    println!("seatings at {seatings:?}, {} tugs", tugs.len());
    assert_eq!(seatings.len(), 2, "one redo");
    assert_eq!(tugs.len(), 2, "a tug a seating");
    let Some(PortValue::Pose3(end)) = tree.blackboard("end") else {
        panic!("no end pose")
    };
    assert!((end.translation.vector - Vector3::new(handed_off_x(), 0.20, 0.006)).norm() < 1e-3);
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
    let (mut tree, def) = shipped_slot(&mock, &start, &[]);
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
/// fixture, bring the cable there by following it": the fingers loosen and
/// slide along the cable on the board, then grip again, before the swing that
/// brings the span onto the entry line (through the slot's mouth).
#[test]
fn slot_follows_the_cable_to_its_entry_line() {
    let (mock, mut tree, def, status) = slot(None, None, &[]);
    assert_eq!(status, NodeStatus::Success, "{:?}", tree.failure_reason());
    let trace = tree.drain_trace();
    let t_above =
        crate::harness::times_reached(&trace, &def, "swing over the mouth", NodeStatus::Running)[0];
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

/// A slot near the board's far edge (y = 0.43 of 0.45): the slide on the
/// previous fixture's side would take the fingers off the workspace, so the
/// plan slides on the other side, and every streamed pose stays inside it.
#[test]
fn slot_near_the_board_edge_slides_on_the_side_inside_the_workspace() {
    let mock = MockRig::new();
    let start = tool_down_at(0.25, 0.43, 0.05, 0.0);
    holding_at(&mock, &start);
    mock.touch.script_fn(|_, arm, g| {
        let mut st = pad_from_gripper(g);
        let p = tcp_in_board(arm).translation.vector;
        if p.x > 0.33 && p.z < 0.012 && (p.y - 0.43).abs() > 0.004 {
            st.shear_n.x = 1.0;
        }
        st
    });
    let start = pose_literal(&start);
    let ports = vec![
        ("fixture", "0.30;0.43;0"),
        ("prev_fixture", "0.15;0.43;0"),
        ("next_fixture", "0.45;0.43;0"),
        ("end_pose", "{end}"),
        ("start_pose", start.as_str()),
    ];
    let (mut tree, def) = shipped(&mock, "slot", &ports);
    let (status, _) = run(&mock, &mut tree, DT, 120.0);
    assert_eq!(status, NodeStatus::Success, "{:?}", tree.failure_reason());
    let trace = tree.drain_trace();
    let slide = &activations(&mock, &trace, &def, "slide beside the slot")[0];
    let end = slide.last().unwrap().translation.y;
    assert!(end < 0.43 - 0.03, "slid beside at y = {end}");
    let max_y = crate::harness::streamed_in_board(&mock)
        .iter()
        .map(|(_, p)| p.translation.y)
        .fold(f64::MIN, f64::max);
    assert!(max_y <= 0.45, "the TCP reached y = {max_y}");
}

/// Down past the far end the span is slack (the descent lets the stiff cable
/// arch up over the near end): the slot pulls along its axis until the
/// tension rises before the tug that checks the seating, and stops there.
#[test]
fn slot_takes_up_the_slack_at_the_bottom_before_the_tug() {
    let mock = MockRig::new();
    let start = tool_down_at(0.25, 0.20, 0.05, 0.0);
    holding_at(&mock, &start);
    // Taut once the fingers are 5 mm farther along the axis than the descent
    // left them; the tug across then meets the walls.
    let taut_x = held_x() + 0.005;
    mock.touch.script_fn(move |_, arm, g| {
        let mut st = pad_from_gripper(g);
        let p = tcp_in_board(arm).translation.vector;
        let off = (p.y - 0.20).abs();
        if p.x > 0.33 && p.z < 0.012 {
            if p.x >= taut_x {
                st.shear_n.x = 2.5;
            }
            if off > 0.004 && off < 0.012 {
                st.shear_n.x += 1.0;
            }
        }
        st
    });
    let (mut tree, def) = shipped_slot(&mock, &start, &[]);
    let (status, _) = run(&mock, &mut tree, DT, 120.0);
    assert_eq!(status, NodeStatus::Success, "{:?}", tree.failure_reason());
    let trace = tree.drain_trace();
    let pull = &activations(&mock, &trace, &def, "pull along the slot")[0];
    let first = pull[0].translation.vector;
    let last = pull.last().unwrap().translation.vector;
    println!("pulled from {first} to {last}, taut from x = {taut_x}");
    assert!(
        (first.x - held_x()).abs() < 1e-3,
        "from the bottom: {first}"
    );
    assert!(
        (last.y - 0.20).abs() < 1e-6 && (last.z - 0.006).abs() < 1e-6,
        "along the axis at the bottom: {last}"
    );
    assert!(
        last.x >= taut_x - 1e-3 && last.x < taut_x + 0.003,
        "stopped once taut, not after the whole pull: {last}"
    );
    let tugs = activations(&mock, &trace, &def, "tug across");
    assert_eq!(tugs.len(), 1, "then one tug, which meets the walls");
}
