//! follow and its loop follow_to: grip, pull along the cable until taut,
//! loosen, slide steered by the felt cable; a failed grasp reopens and backs up
//! along the path before retrying, and gives up after `max_regrasps`.

use std::sync::atomic::Ordering;

use cablebt_hw::mock::{GripperCommand, MockRig};
use cablebt_hw::{ArmCall, Gripper, GripperCall};
use cablebt_skills::{NodeStatus, PortValue, Tree, TreeDef};
use nalgebra::{Vector2, Vector3};

use super::{Cable, DT, displacement, heading, walked};
use crate::harness::{
    Activations, activations, arm_calls, assert_within_speed_limits, count_reached, gripper_calls,
    gripper_commands, holding_at, named_trace, pose_literal, run, run_hooked, shipped,
    tcp_in_board, times_reached, tool_down_at,
};

use ArmCall::{Stop, StreamPose};

/// The shipped follow from a START at (0.10, 0.20) toward (0.27, 0.20) (it ends
/// 5 cm short, 8 cm past the grasp), the
/// mock arm at home, gripper open, the cable from the clamp.
fn follow(mock: &MockRig, cable: &Cable, extra: &[(&str, &str)]) -> (Tree, TreeDef) {
    mock.gripper.set_part(Some(0.004));
    cable.script(mock, |_, _, _, _| {});
    let home = tool_down_at(0.30, 0.225, 0.15, 0.0);
    let home = pose_literal(&home);
    let mut ports = vec![
        ("fixture", "0.10;0.20;0"),
        ("prev_fixture", "0.10;0.20;0"),
        ("next_fixture", "0.27;0.20;0"),
        ("start_pose", home.as_str()),
        ("end_pose", "{end}"),
    ];
    ports.extend_from_slice(extra);
    shipped(mock, "follow", &ports)
}

/// follow_to from (0.15, 0.20, 1 mm) heading along B's x, holding the cable,
/// to `dx` further along.
fn follow_to(mock: &MockRig, cable: &Cable, dx: f64, extra: &[(&str, &str)]) -> (Tree, TreeDef) {
    let start = tool_down_at(0.15, 0.20, 0.001, 0.0);
    holding_at(mock, &start);
    cable.script(mock, |_, _, _, _| {});
    let target = pose_literal(&tool_down_at(0.15 + dx, 0.20, 0.001, 0.0));
    let mut ports = vec![("target", target.as_str())];
    ports.extend_from_slice(extra);
    shipped(mock, "follow_to", &ports)
}

/// The clamp at (0.10, 0.20); the grasp 3.2 cm out at (0.132, 0.20), the target
/// 8 cm further: four 2 cm slides. The first pull takes up 5 mm of slack and
/// stops where the tension crosses 1 N (2.5 mm past taut at 400 N/m); every later
/// pull only the 2.5 mm.
#[test]
fn follow_grips_pulls_until_taut_loosens_and_slides_to_the_target() {
    let mock = MockRig::new();
    let cable = Cable::from(Vector2::new(0.10, 0.20));
    let (mut tree, def) = follow(&mock, &cable, &[]);
    let (status, t_end) = run(&mock, &mut tree, DT, 60.0);
    assert_eq!(status, NodeStatus::Success, "{:?}", tree.failure_reason());
    let trace = tree.drain_trace();

    // Open, then four cycles of grip (5 N grasp, slowly) and loosen (release
    // toward 5.5 mm, stopped once light), then hold.
    let mut expected = vec![GripperCall::MoveTo];
    for _ in 0..4 {
        expected.extend([GripperCall::Grasp, GripperCall::Release, GripperCall::Stop]);
    }
    expected.push(GripperCall::Grasp);
    assert_eq!(gripper_calls(&mock), expected);
    for c in gripper_commands(&mock) {
        match c {
            GripperCommand::MoveTo { width_m, .. } => assert!((width_m - 0.016).abs() < 1e-12),
            GripperCommand::Grasp {
                force_n,
                speed_m_per_s,
            } => assert!(force_n == 5.0 && speed_m_per_s == 0.01, "{c:?}"),
            GripperCommand::Release { width_m, .. } => {
                assert!((width_m - 0.005).abs() < 1e-12, "{c:?}")
            }
            GripperCommand::Stop => {}
        }
    }
    // The approach and the first pull stream without a break; each pull is
    // stopped by the tension; slides, the next pulls and the draw stream on.
    let mut arm = vec![StreamPose];
    for _ in 0..4 {
        arm.extend([Stop, StreamPose]);
    }
    assert_eq!(arm_calls(&mock), arm);

    assert_eq!(count_reached(&trace, &def, "taut", NodeStatus::Success), 4);
    assert_eq!(
        count_reached(&trace, &def, "pull along the cable", NodeStatus::Idle),
        4,
        "every pull was halted by the tension"
    );
    let pulls = activations(&mock, &trace, &def, "pull along the cable");
    let lengths: Vec<f64> = pulls.iter().map(|p| displacement(p).norm()).collect();
    println!("pulls {lengths:?} m, ended at {t_end:.2} s");
    assert!((lengths[0] - 0.0075).abs() < 1e-4, "first pull {lengths:?}");
    assert!(
        lengths[1..].iter().all(|l| (l - 0.0025).abs() < 1e-4),
        "{lengths:?}"
    );
    for p in &pulls {
        let d = displacement(p).normalize();
        assert!((d - Vector3::x()).norm() < 1e-9, "pulled along {d}");
    }
    let slides = activations(&mock, &trace, &def, "slide along the felt cable");
    assert_eq!(slides.len(), 4);
    let last = slides.len() - 1;
    for (i, s) in slides.iter().enumerate() {
        let d = displacement(s);
        // Every slide is a whole step but the last, which ends at the target
        // (the pulls have taken the TCP part of the way).
        if i < last {
            assert!((d.norm() - 0.02).abs() < 1e-4, "slide {i}: {d}");
        } else {
            assert!(d.norm() > 0.0 && d.norm() <= 0.02 + 1e-4, "last slide: {d}");
        }
        assert!(
            d.y.abs() < 1e-9 && d.z.abs() < 1e-9,
            "straight along the cable {d}"
        );
    }
    // It ends at the target 8 cm out from the grasp, holding, and hands the pose on.
    let Some(PortValue::Pose3(end)) = tree.blackboard("end") else {
        panic!("no end pose handed off")
    };
    assert!(
        (end.translation.vector - Vector3::new(0.22, 0.20, 0.0003)).norm() < 0.001,
        "{end}"
    );
    assert_eq!(
        mock.gripper.state().unwrap().status,
        cablebt_hw::GripperStatus::Holding
    );
    assert_within_speed_limits(&mock);
}

/// A cable with 5 cm of slack: no pull of 1 cm makes it taut, so each pull runs
/// its whole `pull_max_m` and the loop goes on.
#[test]
fn follow_pulls_at_most_pull_max_when_the_cable_stays_slack() {
    let mock = MockRig::new();
    let mut cable = Cable::from(Vector2::new(0.10, 0.20));
    cable.slack_m = 0.05;
    let (mut tree, def) = follow_to(&mock, &cable, 0.04, &[("pull_max_m", "0.008")]);
    let (status, _) = run(&mock, &mut tree, DT, 60.0);
    assert_eq!(status, NodeStatus::Success, "{:?}", tree.failure_reason());
    let trace = tree.drain_trace();
    assert_eq!(count_reached(&trace, &def, "taut", NodeStatus::Success), 0);
    let pulls = activations(&mock, &trace, &def, "pull along the cable");
    assert_eq!(pulls.len(), 2);
    for p in &pulls {
        let l = displacement(p).norm();
        assert!((l - 0.008).abs() < 1e-4, "pulled {l} m");
    }
    assert_eq!(
        count_reached(&trace, &def, "pull along the cable", NodeStatus::Success),
        2
    );
    assert!(
        !arm_calls(&mock).contains(&Stop),
        "nothing halted a motion: {:?}",
        arm_calls(&mock)
    );
    // Already holding: the first grip sends nothing; then loosen, grip, loosen, hold.
    assert_eq!(
        gripper_calls(&mock),
        vec![
            GripperCall::Release,
            GripperCall::Stop,
            GripperCall::Grasp,
            GripperCall::Release,
            GripperCall::Stop,
            GripperCall::Grasp
        ]
    );
}

/// Two steered slides with the contact centre `pad_x` along the pad's x while
/// loosened; the slides' and pulls' targets.
fn steered(pad_x: f64) -> (Activations, Activations) {
    let mock = MockRig::new();
    let mut cable = Cable::from(Vector2::new(0.10, 0.20));
    cable.loose_centre_m = Vector2::new(pad_x, 0.0);
    let (mut tree, def) = follow_to(
        &mock,
        &cable,
        0.04,
        &[
            ("steer_gain_rad_per_s_per_m", "150"),
            ("slide_speed_m_per_s", "0.01"),
        ],
    );
    let (status, _) = run(&mock, &mut tree, DT, 60.0);
    assert_eq!(status, NodeStatus::Success, "{:?}", tree.failure_reason());
    assert_within_speed_limits(&mock);
    let trace = tree.drain_trace();
    (
        activations(&mock, &trace, &def, "slide along the felt cable"),
        activations(&mock, &trace, &def, "pull along the cable"),
    )
}

/// The loosened cable presses the pad 1 mm ahead of its centre (it bends toward
/// T's +y): each 2 s slide turns the tool 0.3 rad that way (150 rad/s/m), and the
/// next pull runs along the turned tool.
#[test]
fn follow_steers_each_slide_toward_the_side_the_contact_centre_shows() {
    let (slides, pulls) = steered(0.001);
    assert_eq!(slides.len(), 2);
    let first = &slides[0];
    let turn = heading(first.last().unwrap()) - heading(&first[0]);
    assert!((turn + 0.3).abs() < 0.01, "turned {turn} rad");
    let t_y = first[0].rotation * Vector3::y();
    let side = displacement(first).dot(&t_y);
    assert!(side > 0.002, "the slide bent {side} m toward T's +y");
    assert!((walked(first) - 0.02).abs() < 1e-4);
    // The second pull goes along the tool as the first slide left it.
    let pull = displacement(&pulls[1]);
    let along = pull.y.atan2(pull.x);
    let left_at = heading(first.last().unwrap());
    assert!(
        (along - left_at).abs() < 1e-6,
        "pulled along {along} rad, the tool heads {left_at} rad"
    );
    let second = &slides[1];
    let total = heading(second.last().unwrap());
    assert!((total + 0.6).abs() < 0.02, "two slides turned {total} rad");

    // Behind the centre: the mirror image.
    let (slides, _) = steered(-0.001);
    let turn = heading(slides[0].last().unwrap()) - heading(&slides[0][0]);
    assert!((turn - 0.3).abs() < 0.01, "turned {turn} rad");
    let t_y = slides[0][0].rotation * Vector3::y();
    assert!(displacement(&slides[0]).dot(&t_y) < -0.002);

    // Centred: straight on.
    let (slides, _) = steered(0.0);
    for s in &slides {
        assert!(heading(s.last().unwrap()).abs() < 1e-12);
        assert!(displacement(s).y.abs() < 1e-12);
    }
}

/// The cable slips out of the fingers during the second slide (past x = 0.195):
/// the next grasp closes on nothing, so the fingers reopen and back up 1 cm along
/// the path already followed, where the cable is again, and the grasp is retried.
#[test]
fn follow_failed_grasp_reopens_and_backs_up_before_retrying() {
    let mock = MockRig::new();
    let cable = Cable::from(Vector2::new(0.10, 0.20));
    let lost = cable.lost.clone();
    let (mut tree, def) = follow_to(&mock, &cable, 0.08, &[]);
    let mut phase = 0;
    let (status, _) = run_hooked(&mock, &mut tree, DT, 60.0, |m, _| {
        let x = tcp_in_board(&cablebt_hw::Arm::state(&*m.arm).unwrap())
            .translation
            .x;
        if phase == 0 && x > 0.195 {
            phase = 1;
            m.gripper.set_part(None);
            lost.store(true, Ordering::SeqCst);
        } else if phase == 1 && x < 0.1925 {
            phase = 2;
            m.gripper.set_part(Some(0.004));
            lost.store(false, Ordering::SeqCst);
        }
    });
    assert_eq!(status, NodeStatus::Success, "{:?}", tree.failure_reason());
    let trace = tree.drain_trace();
    assert_eq!(count_reached(&trace, &def, "grip", NodeStatus::Failure), 1);
    assert_eq!(
        count_reached(&trace, &def, "back up along the path", NodeStatus::Success),
        1
    );
    // Second loosen, the grasp that met nothing (stopped on its failure), reopen
    // to 16 mm, the grasp that re-acquired, and on.
    let calls = gripper_calls(&mock);
    assert_eq!(
        &calls[..10],
        &[
            GripperCall::Release,
            GripperCall::Stop,
            GripperCall::Grasp,
            GripperCall::Release,
            GripperCall::Stop,
            GripperCall::Grasp,
            GripperCall::Stop,
            GripperCall::MoveTo,
            GripperCall::Grasp,
            GripperCall::Release,
        ],
        "{calls:?}"
    );
    let cmds = mock.gripper.commands();
    let reopen = cmds
        .iter()
        .find(|c| matches!(c.command, GripperCommand::MoveTo { width_m, .. } if (width_m - 0.016).abs() < 1e-12))
        .expect("reopened to the open width");
    let regrasp = cmds
        .iter()
        .filter(|c| c.command.call() == GripperCall::Grasp)
        .find(|c| c.t_s > reopen.t_s)
        .unwrap();
    let backups = activations(&mock, &trace, &def, "back up along the path");
    let back = &backups[0];
    let d = displacement(back);
    assert!((d.norm() - 0.01).abs() < 1e-4, "backed up {d}");
    assert!(
        (d.normalize() + Vector3::x()).norm() < 1e-9,
        "back along the path: {d}"
    );
    let started = times_reached(&trace, &def, "back up along the path", NodeStatus::Running)[0];
    let ended = times_reached(&trace, &def, "back up along the path", NodeStatus::Success)[0];
    assert!(
        started > reopen.t_s && ended < regrasp.t_s,
        "reopen, then back up, then grasp again: backed up {started}..{ended} s, reopened {} s, grasped {} s",
        reopen.t_s,
        regrasp.t_s
    );
    assert!(
        (ended - started - 0.5).abs() < 0.02,
        "1 cm at 2 cm/s took {} s",
        ended - started
    );
    assert!(
        times_reached(&trace, &def, "grip", NodeStatus::Failure)[0] <= reopen.t_s,
        "reopened after the failed grasp"
    );
    let Some(&end) = crate::harness::streamed_in_board(&mock)
        .last()
        .map(|(_, p)| p)
    else {
        panic!()
    };
    assert!((end.translation.vector - Vector3::new(0.23, 0.20, 0.001)).norm() < 1e-3);
    assert_within_speed_limits(&mock);
}

/// The cable is gone for good after the first slide: `max_regrasps` grasps, each
/// reopened and backed up, then the loop fails with the count, and no slide
/// follows.
#[test]
fn follow_gives_up_after_max_regrasps() {
    let mock = MockRig::new();
    let cable = Cable::from(Vector2::new(0.10, 0.20));
    let lost = cable.lost.clone();
    let (mut tree, def) = follow_to(&mock, &cable, 0.08, &[("max_regrasps", "2")]);
    let (status, _) = run_hooked(&mock, &mut tree, DT, 60.0, |m, _| {
        let x = tcp_in_board(&cablebt_hw::Arm::state(&*m.arm).unwrap())
            .translation
            .x;
        if x > 0.175 && !lost.load(Ordering::SeqCst) {
            m.gripper.set_part(None);
            lost.store(true, Ordering::SeqCst);
        }
    });
    assert_eq!(status, NodeStatus::Failure);
    let reason = tree.failure_reason().unwrap();
    assert!(
        reason.starts_with("RetryUntilSuccessful \"grasp, or back up and re-acquire\"")
            && reason.contains("gave up after 2 attempts"),
        "{reason}"
    );
    let trace = tree.drain_trace();
    assert_eq!(count_reached(&trace, &def, "grip", NodeStatus::Failure), 2);
    let backups = activations(&mock, &trace, &def, "back up along the path");
    assert_eq!(backups.len(), 2);
    let gone: f64 = backups.iter().map(|b| displacement(b).x).sum();
    assert!((gone + 0.02).abs() < 2e-4, "backed up {gone} m in all");
    assert_eq!(
        activations(&mock, &trace, &def, "slide along the felt cable").len(),
        1,
        "no slide after the cable was lost"
    );
    let calls = gripper_calls(&mock);
    assert_eq!(
        &calls[calls.len() - 6..],
        &[
            GripperCall::Grasp,
            GripperCall::Stop,
            GripperCall::MoveTo,
            GripperCall::Grasp,
            GripperCall::Stop,
            GripperCall::MoveTo
        ],
        "{calls:?}"
    );
    assert!(
        !named_trace(&trace, &def)
            .iter()
            .any(|(_, n, s)| n == "hold" && *s != NodeStatus::Idle),
        "never reached the final hold"
    );
}

/// The parameter file sets the follow loop's ports on `follow` (and on pivot
/// and insert, which call follow_to with `_autoremap`): a port given to the
/// primitive reaches the loop, over the loop's own model default.
#[test]
fn follow_passes_its_loop_ports_to_follow_to() {
    let mock = MockRig::new();
    let cable = Cable::from(Vector2::new(0.10, 0.20));
    let (mut tree, def) = follow(&mock, &cable, &[("step_m", "0.04")]);
    let (status, _) = run(&mock, &mut tree, DT, 60.0);
    assert_eq!(status, NodeStatus::Success, "{:?}", tree.failure_reason());
    let trace = tree.drain_trace();
    let slides = activations(&mock, &trace, &def, "slide along the felt cable");
    assert_eq!(slides.len(), 2, "8 cm in steps of 4 cm");
    assert!(
        (displacement(&slides[0]).norm() - 0.04).abs() < 1e-4,
        "step_m=0.04 given to follow reached follow_to"
    );
}

/// The issue: "when contact is lost, reopen, back up along the path already
/// followed and re-acquire the cable". Today a slide runs its whole step after
/// the cable has left the pad, and the loss is found only by the next grasp.
#[test]
#[ignore = "not yet in the tree: the slide is not guarded by contact; a loss mid-slide is found only by the next grasp"]
fn follow_halts_a_slide_when_contact_is_lost() {
    let mock = MockRig::new();
    let cable = Cable::from(Vector2::new(0.10, 0.20));
    let lost = cable.lost.clone();
    let (mut tree, def) = follow_to(&mock, &cable, 0.08, &[]);
    let mut lost_at = None;
    let (status, _) = run_hooked(&mock, &mut tree, DT, 60.0, |m, t| {
        let x = tcp_in_board(&cablebt_hw::Arm::state(&*m.arm).unwrap())
            .translation
            .x;
        if lost_at.is_none() && x > 0.185 {
            lost_at = Some(t);
            m.gripper.set_part(None);
            lost.store(true, Ordering::SeqCst);
        } else if lost_at.is_some() && x < 0.1925 {
            m.gripper.set_part(Some(0.004));
            lost.store(false, Ordering::SeqCst);
        }
    });
    assert_eq!(status, NodeStatus::Success);
    let lost_at = lost_at.unwrap();
    let stop = mock
        .arm
        .commands()
        .iter()
        .find(|c| c.t_s >= lost_at && c.command.call() == Stop)
        .map(|c| c.t_s)
        .expect("the slide was stopped");
    assert!(
        stop - lost_at < 0.1,
        "stopped {} s after the loss",
        stop - lost_at
    );
    let trace = tree.drain_trace();
    assert!(count_reached(&trace, &def, "back up along the path", NodeStatus::Success) >= 1);
}

/// The issue: "after each primitive the cable is left tensioned toward the next
/// fixture". PlanSlides counts slides from the distance alone, but each cycle's
/// pull also advances the TCP, so it overshoots, and "draw the cable to the
/// target" then moves back toward the clamp while holding: the cable slackens.
#[test]
#[ignore = "not yet in the tree: the slides overshoot by the pulls, and the final draw pushes the held cable back toward the clamp"]
fn follow_ends_with_the_cable_tensioned_toward_the_next_fixture() {
    let mock = MockRig::new();
    let cable = Cable::from(Vector2::new(0.10, 0.20));
    let (mut tree, def) = follow(&mock, &cable, &[]);
    let (status, _) = run(&mock, &mut tree, DT, 60.0);
    assert_eq!(status, NodeStatus::Success);
    let trace = tree.drain_trace();
    let draw = &activations(&mock, &trace, &def, "draw the cable to the target")[0];
    let back = draw
        .iter()
        .map(|p| draw[0].translation.x - p.translation.x)
        .fold(0.0, f64::max);
    assert!(
        back < 0.001,
        "the draw moved {back} m back toward the clamp"
    );
    let pad = mock.touch.clone();
    let now = cablebt_hw::Clock::now_s(&*mock.clock);
    let tension = cablebt_hw::TactileStateSource::tactile_state(&*pad, now)
        .unwrap()
        .shear_n
        .x;
    assert!(tension > 0.5, "left at {tension} N");
}
