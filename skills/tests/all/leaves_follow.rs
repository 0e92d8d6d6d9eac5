//! The leaves the follow loop is built of, on the mock rig: the tare and the
//! heading it reads, the slides it plans (and the follow and pivot plans), the
//! loosening that always lets go and the slide steered by the felt cable.

use cablebt_hw::mock::{GripperCommand, MockRig, Timeline};
use cablebt_hw::{ArmCall, Gripper, GripperStatus, TactileState};
use cablebt_skills::{NodeStatus, PortValue};
use nalgebra::{Vector2, Vector3};

use crate::harness::{
    arm_calls, gripper_commands, pose_literal, run, streamed_in_board, tick_n, tool_down_at,
};
use crate::leaves::{leaf_tree, touching};

const DT: f64 = 0.004;

#[test]
fn read_tension_writes_the_pad_x_shear_as_a_tare() {
    let mock = MockRig::new();
    mock.touch.script(Timeline::constant(touching(|s| {
        s.shear_n = Vector2::new(-0.7, 0.4)
    })));
    let mut tree = leaf_tree(&mock, r#"<ReadTension tension_n="{tare}"/>"#);
    assert_eq!(tick_n(&mut tree, 1, 0.01), vec![NodeStatus::Success]);
    let Some(PortValue::Float(f)) = tree.blackboard("tare") else {
        panic!("no tare: {:?}", tree.blackboard("tare"))
    };
    assert!((f - 0.7).abs() < 1e-12, "tare {f} N");
    assert!(arm_calls(&mock).is_empty() && gripper_commands(&mock).is_empty());
    // Without contact there is no tension to read, whatever the shear says.
    let mock = MockRig::new();
    mock.touch.script(Timeline::constant(TactileState {
        shear_n: Vector2::new(2.0, 0.0),
        ..TactileState::default()
    }));
    let mut tree = leaf_tree(&mock, r#"<ReadTension tension_n="{tare}"/>"#);
    tick_n(&mut tree, 1, 0.01);
    assert_eq!(tree.blackboard("tare"), Some(PortValue::Float(0.0)));
}

#[test]
fn read_tool_heading_writes_the_tool_x_levelled_into_the_board_plane() {
    let mock = MockRig::new();
    let tilted = tool_down_at(0.3, 0.2, 0.05, 0.6)
        * nalgebra::UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.3);
    mock.arm
        .teleport(cablebt_core::frames::base_from_board() * tilted);
    let mut tree = leaf_tree(&mock, r#"<ReadToolHeading direction="{h}"/>"#);
    assert_eq!(tick_n(&mut tree, 1, 0.01), vec![NodeStatus::Success]);
    let Some(PortValue::Vector3(h)) = tree.blackboard("h") else {
        panic!("no heading")
    };
    let expected = Vector3::new(0.6f64.cos(), 0.6f64.sin(), 0.0);
    assert!((h - expected).norm() < 1e-9, "heading {h}");
    assert!(arm_calls(&mock).is_empty(), "reading moves nothing");
}

/// PlanSlides from the mock's home TCP (0.30, 0.225) to a target `dx` along B's x.
fn slides(dx: f64, step: &str) -> (i64, Vector3<f64>, Vector3<f64>) {
    let mock = MockRig::new();
    let target = tool_down_at(0.30 + dx, 0.225, 0.001, 0.0);
    let mut tree = leaf_tree(
        &mock,
        &format!(
            r#"<PlanSlides target="{}" step_m="{step}" cycles="{{n}}" toward="{{to}}" back="{{back}}"/>"#,
            pose_literal(&target)
        ),
    );
    assert_eq!(tick_n(&mut tree, 1, 0.01), vec![NodeStatus::Success]);
    let (Some(PortValue::Int(n)), Some(PortValue::Vector3(to)), Some(PortValue::Vector3(back))) = (
        tree.blackboard("n"),
        tree.blackboard("to"),
        tree.blackboard("back"),
    ) else {
        panic!("PlanSlides wrote nothing")
    };
    (n, to, back)
}

#[test]
fn plan_slides_counts_whole_steps_in_the_plane_and_points_both_ways() {
    // 8 cm is exactly four 2 cm slides (no fifth from rounding), 5 cm needs three.
    let (n, to, back) = slides(0.08, "0.02");
    assert_eq!(n, 4, "slides for 8 cm in 2 cm steps");
    assert!((to - Vector3::x()).norm() < 1e-12 && (back + Vector3::x()).norm() < 1e-12);
    assert_eq!(slides(0.05, "0.02").0, 3);
    assert_eq!(slides(0.06, "0.03").0, 2);
    let (n, to, _) = slides(-0.045, "0.03");
    assert_eq!(n, 2);
    assert!((to + Vector3::x()).norm() < 1e-12, "toward {to}");
    // Already there: no slides, and the directions fall back to the tool's x.
    let (n, to, back) = slides(0.0, "0.02");
    assert_eq!(n, 0);
    assert!((to - Vector3::x()).norm() < 1e-12 && (back + Vector3::x()).norm() < 1e-12);
}

/// Holding a 4 mm cable at 5 N, with the pad reading `pad` from the gripper's state.
fn holding(mock: &MockRig, pad: impl Fn(&cablebt_hw::GripperState) -> f64 + Send + Sync + 'static) {
    mock.gripper.set_part(Some(0.004));
    let op = mock.rig().gripper.grasp(5.0, 0.1).unwrap();
    mock.clock.advance_by(2.0).unwrap();
    assert_eq!(op.poll(), cablebt_hw::OpState::Succeeded);
    mock.gripper.take_commands();
    mock.touch.script_fn(move |_, _, g| TactileState {
        contact: true,
        normal_force_n: pad(g),
        contact_area_m2: 5e-5,
        ..TactileState::default()
    });
}

#[test]
fn open_until_grip_force_lets_go_even_when_the_reading_is_already_low() {
    // The pad reads 0.1 N while the gripper squeezes at 5 N (a poor reading):
    // it must still release, and stop once 0.2 mm open.
    let mock = MockRig::new();
    holding(&mock, |_| 0.1);
    let mut tree = leaf_tree(
        &mock,
        r#"<OpenUntilGripForce force_n="0.3" max_width_m="0.0055"/>"#,
    );
    assert_eq!(run(&mock, &mut tree, DT, 2.0).0, NodeStatus::Success);
    let cmds = gripper_commands(&mock);
    assert!(
        matches!(cmds[..], [GripperCommand::Release { width_m, .. }, GripperCommand::Stop] if (width_m - 0.0055).abs() < 1e-12),
        "{cmds:?}"
    );
    let g = mock.gripper.state().unwrap();
    assert_ne!(g.status, GripperStatus::Holding, "the grasp was let go");
    assert!(
        (0.0042..0.0043).contains(&g.width_m),
        "stopped {:.3} mm open",
        g.width_m * 1e3
    );
}

#[test]
fn open_until_grip_force_succeeds_at_its_widest_when_the_force_never_falls() {
    // The cable stays pressed on the pad at 1 N however wide the fingers open.
    let mock = MockRig::new();
    holding(&mock, |g| {
        if g.status == GripperStatus::Holding {
            5.0
        } else {
            1.0
        }
    });
    let mut tree = leaf_tree(
        &mock,
        r#"<OpenUntilGripForce force_n="0.3" max_width_m="0.0055"/>"#,
    );
    assert_eq!(run(&mock, &mut tree, DT, 2.0).0, NodeStatus::Success);
    let cmds = gripper_commands(&mock);
    assert!(
        matches!(cmds[..], [GripperCommand::Release { .. }]),
        "opened to the widest, nothing else: {cmds:?}"
    );
    let w = mock.gripper.state().unwrap().width_m;
    assert!((w - 0.0055).abs() < 1e-9, "at {w} m");
    let detail = tree.drain_trace().into_iter().rev().find_map(|e| e.detail);
    assert!(
        detail
            .as_deref()
            .is_some_and(|d| d.starts_with("opened to 5.50 mm")),
        "{detail:?}"
    );
}

/// One steered slide from (0.30, 0.225) heading along B's x, with the contact
/// centre at `pad_x` along the pad's x; the streamed targets.
fn steered_slide(pad_x: f64, steer: &str) -> Vec<nalgebra::Isometry3<f64>> {
    let mock = MockRig::new();
    let start = tool_down_at(0.30, 0.225, 0.02, 0.0);
    mock.arm
        .teleport(cablebt_core::frames::base_from_board() * start);
    mock.touch.script(Timeline::constant(touching(|s| {
        s.contact_center_m = Vector2::new(pad_x, 0.0)
    })));
    // The target lies to the left: a steered slide ignores it and follows the cable.
    let target = tool_down_at(0.30, 0.30, 0.02, 0.0);
    let mut tree = leaf_tree(
        &mock,
        &format!(
            r#"<SlideAlongCable target="{}" step_m="0.02" speed_m_per_s="0.01" max_correction_m="0" steer_gain_rad_per_s_per_m="{steer}"/>"#,
            pose_literal(&target)
        ),
    );
    assert_eq!(run(&mock, &mut tree, DT, 5.0).0, NodeStatus::Success);
    assert_eq!(arm_calls(&mock), vec![ArmCall::StreamPose]);
    streamed_in_board(&mock)
        .into_iter()
        .map(|(_, p)| p)
        .collect()
}

#[test]
fn a_steered_slide_turns_toward_the_side_the_contact_centre_shows() {
    let heading = |p: &nalgebra::Isometry3<f64>| cablebt_skills::geometry::heading_of(p);
    // Contact ahead of the pad centre (pad +x): the cable bends toward T's +y,
    // which for a tool facing down is to the right of its heading.
    let right = steered_slide(0.001, "150");
    let end = right.last().unwrap();
    let turned = heading(end);
    // 150 rad/s/m x 1 mm = 0.15 rad/s for 2 s.
    assert!((turned + 0.3).abs() < 0.01, "turned {turned} rad");
    let t_y = end.rotation * Vector3::y();
    assert!(t_y.y < 0.0, "T's +y points to B's -y here");
    assert!(
        end.translation.y < 0.225 - 0.002,
        "slid to the right: {end}"
    );
    let walked: f64 = right
        .windows(2)
        .map(|w| (w[1].translation.vector - w[0].translation.vector).norm())
        .sum();
    assert!(
        (walked - 0.02).abs() < 1e-3,
        "one 2 cm step, walked {walked} m"
    );
    assert!(
        right
            .windows(2)
            .all(|w| heading(&w[1]) <= heading(&w[0]) + 1e-12),
        "turns one way only"
    );
    // Behind the centre: the other way, by the same amount.
    let left = steered_slide(-0.001, "150");
    let end_l = left.last().unwrap();
    assert!((heading(end_l) - 0.3).abs() < 0.01, "{}", heading(end_l));
    assert!(end_l.translation.y > 0.225 + 0.002, "{end_l}");
    // Centred: straight along the tool's x, not toward the target on the left.
    let straight = steered_slide(0.0, "150");
    let end_s = straight.last().unwrap();
    assert!(heading(end_s).abs() < 1e-12);
    assert!(
        (end_s.translation.vector - Vector3::new(0.32, 0.225, 0.02)).norm() < 1e-6,
        "{end_s}"
    );
    // Without a steering gain the slide goes toward the target, at most a step.
    let to_target = steered_slide(0.001, "0");
    let end_t = to_target.last().unwrap();
    assert!(
        (end_t.translation.vector - Vector3::new(0.30, 0.245, 0.02)).norm() < 1e-6,
        "{end_t}"
    );
}

/// PlanFollow's target for a START at (0.05, 0.20) facing +x and a next
/// fixture `next_x` along B's x, with a least reach of `least` m: the target's
/// x (the grasp is 0.04 past the START's centre).
fn follow_target_x(next_x: f64, least: &str) -> f64 {
    let mock = MockRig::new();
    let mut tree = leaf_tree(
        &mock,
        &format!(
            r#"<PlanFollow fixture="0.05;0.20;0" next_fixture="{next_x};0.20;0" least_reach_m="{least}" grasp_above="{{above}}" grasp="{{grasp}}" target="{{target}}"/>"#
        ),
    );
    assert_eq!(tick_n(&mut tree, 1, 0.01), vec![NodeStatus::Success]);
    let Some(PortValue::Pose3(target)) = tree.blackboard("target") else {
        panic!("PlanFollow wrote no target")
    };
    target.translation.x
}

#[test]
fn plan_follow_stops_short_of_the_next_fixture_but_draws_the_least_reach() {
    // Far from the next fixture: the standoff (0.05) decides.
    assert!((follow_target_x(0.40, "0.01") - 0.35).abs() < 1e-12);
    // A slot 5 cm past the grasp (board4): the standoff leaves no follow at
    // all, the least reach draws the grasp 1 cm on.
    assert!((follow_target_x(0.14, "0") - 0.09).abs() < 1e-12);
    assert!((follow_target_x(0.14, "0.01") - 0.10).abs() < 1e-12);
}

/// PlanPivot's `away` and `over_away` headings, deg, for a CCW peg at
/// (0.20, 0.20) reached along +x from (0.10, 0.20), the next fixture straight
/// ahead of it turned 60 degrees left, with `always_cross`.
fn pivot_ends_deg(always_cross: bool) -> (f64, f64) {
    let mock = MockRig::new();
    let start = tool_down_at(0.16, 0.20, 0.001, 0.0);
    let next = (
        0.20 + 0.1 * 60f64.to_radians().cos(),
        0.20 + 0.1 * 60f64.to_radians().sin(),
    );
    let mut tree = leaf_tree(
        &mock,
        &format!(
            r#"<PlanPivot fixture="0.20;0.20;0" prev_fixture="0.10;0.20;0" next_fixture="{};{};0" wrap="ccw" start_pose="{}" orbit_radius_m="0.04" wrap_extra_rad="0.5" always_cross="{always_cross}" low_pose="{{low}}" beside_pose="{{beside}}" peg_center="{{c}}" cable_from="{{from}}" away="{{away}}" over_away="{{over}}"/>"#,
            next.0,
            next.1,
            pose_literal(&start)
        ),
    );
    assert_eq!(tick_n(&mut tree, 1, 0.01), vec![NodeStatus::Success]);
    let (Some(PortValue::Vector3(away)), Some(PortValue::Vector3(over))) =
        (tree.blackboard("away"), tree.blackboard("over"))
    else {
        panic!("PlanPivot wrote no wrap ends")
    };
    let deg = |v: Vector3<f64>| v.y.atan2(v.x).to_degrees();
    (deg(away), deg(over))
}

#[test]
fn plan_pivot_goes_on_over_the_incoming_cable_only_when_asked_or_reached() {
    // A 60 degree turn with 0.5 rad extra ends the low wrap at about 89 deg,
    // well short of the incoming cable: no crossing unless always_cross.
    let (away, over) = pivot_ends_deg(false);
    assert!(
        (away - (60.0 + 0.5f64.to_degrees())).abs() < 1e-6,
        "away {away}"
    );
    assert!((over - away).abs() < 1e-9, "over {over}");
    // With it the wrap goes on past 180 deg, by the incoming clearance and
    // more, over the incoming cable (atan2 reports that as negative).
    let (away2, over2) = pivot_ends_deg(true);
    assert!((away2 - away).abs() < 1e-9);
    assert!(over2 < 0.0 && over2 + 360.0 > 180.0 + 20.0, "over {over2}");
}
