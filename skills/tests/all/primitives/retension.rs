//! The re-tension between two primitives: a held span still felt taut is left
//! alone; a slack one is gripped and pulled away from the fixture it comes from
//! until the tension is back; a hand-off without the cable in the fingers does
//! not fail the task (the next primitive's own checks report it).

use std::sync::atomic::Ordering;

use cablebt_hw::GripperCall;
use cablebt_hw::mock::MockRig;
use cablebt_skills::{NodeStatus, Tree};
use nalgebra::Vector2;

use super::{Cable, DT};
use crate::harness::{gripper_calls, holding_at, run, shipped, streamed_in_board, tool_down_at};

/// The span from a fixture at (0.10, 0.20) held 5 cm out along B's x, 1 mm up.
fn retension(mock: &MockRig, cable: &Cable) -> Tree {
    holding_at(mock, &tool_down_at(0.15, 0.20, 0.001, 0.0));
    cable.script(mock, |_, _, _, _| {});
    shipped(mock, "retension", &[("prev_fixture", "0.10;0.20;0")]).0
}

#[test]
fn a_span_still_taut_is_left_alone() {
    let mock = MockRig::new();
    // 3 mm stretched at 400 N/m: 1.1 N (the cap), over the 0.5 N of taut.
    let cable = Cable {
        slack_m: -0.003,
        ..Cable::from(Vector2::new(0.10, 0.20))
    };
    let mut tree = retension(&mock, &cable);
    let (status, _) = run(&mock, &mut tree, DT, 5.0);
    assert_eq!(status, NodeStatus::Success, "{:?}", tree.failure_reason());
    assert!(streamed_in_board(&mock).is_empty(), "the arm moved");
    assert!(gripper_calls(&mock).is_empty(), "the gripper was commanded");
}

#[test]
fn a_slack_span_is_gripped_and_pulled_away_from_its_fixture_until_taut() {
    let mock = MockRig::new();
    // 5 mm of slack, then 1 N at 2.5 mm past taut: a 7.5 mm pull.
    let cable = Cable::from(Vector2::new(0.10, 0.20));
    let mut tree = retension(&mock, &cable);
    let (status, _) = run(&mock, &mut tree, DT, 10.0);
    assert_eq!(status, NodeStatus::Success, "{:?}", tree.failure_reason());
    // Already held at 5 N, felt over the grip force: the grip stays as it is.
    let calls = gripper_calls(&mock);
    assert!(calls.iter().all(|c| *c == GripperCall::Grasp), "{calls:?}");
    let poses = streamed_in_board(&mock);
    let (first, last) = (poses.first().unwrap().1, poses.last().unwrap().1);
    let moved = last.translation.vector - first.translation.vector;
    println!(
        "pulled {:.2} mm along x, {:.2} mm across",
        moved.x * 1e3,
        moved.y * 1e3
    );
    assert!(
        (0.0065..0.0085).contains(&moved.x) && moved.y.abs() < 1e-4 && moved.z.abs() < 1e-4,
        "the pull away from the fixture stops once taut: {moved:?}"
    );
}

#[test]
fn a_hand_off_without_the_cable_does_not_fail_the_task() {
    let mock = MockRig::new();
    let cable = Cable::from(Vector2::new(0.10, 0.20));
    cable.lost.store(true, Ordering::SeqCst);
    let mut tree = retension(&mock, &cable);
    let (status, _) = run(&mock, &mut tree, DT, 10.0);
    assert_eq!(status, NodeStatus::Success, "{:?}", tree.failure_reason());
    assert!(streamed_in_board(&mock).is_empty(), "pulled on nothing");
}
