//! Whole tasks: each failure mode, release, the route's order.

use super::ops::shifted_plug;
use super::*;

// ---- whole task: each failure mode ----

/// The goal state with the cable lifted to z wherever it passes within
/// `radius` of fixture `index`'s centre.
fn lifted_near(f: &Fixture, index: usize, radius: f64, z: f64, t: f64) -> WorldSnapshot {
    let p = f.scenario.fixtures[index].actual_pose;
    let mut snap = f.goal.clone();
    snap.time_s = t;
    for q in &mut snap.cable_centreline_in_board_m {
        if (q.xy() - Point2::new(p.x, p.y)).norm() < radius {
            q.z = z;
        }
    }
    snap
}

fn task_mode(v: &TaskVerdict) -> Option<FailureMode> {
    v.failure.as_ref().map(|f| f.0)
}

#[test]
fn task_mode_a_everything_routed_but_the_plug_not_in() {
    let f = setup();
    let mut end = f.goal.clone();
    end.plug_shell_in_board = shifted_plug(&f, 0.0, 0.0, 0.006, 0.0);
    let v = f.referee.judge_task(&end, &[]);
    assert!(!v.success);
    assert_eq!(task_mode(&v), Some(FailureMode::InsertionFailed), "{v:?}");
    assert!(v.per_fixture[..CONN].iter().all(|x| x.holds));
}

#[test]
fn task_mode_b_the_cable_caught_on_a_cap() {
    let f = setup();
    let end = lifted_near(
        &f,
        P2,
        spec::pivot::CAP_RADIUS_M,
        spec::pivot::CAP_TOP_M + 0.002,
        10.0,
    );
    let v = f.referee.judge_task(&end, &[]);
    assert_eq!(task_mode(&v), Some(FailureMode::CableStuck), "{v:?}");
    assert!(!v.per_fixture[P2].holds);
}

#[test]
fn task_mode_b_a_protective_stop_while_a_fixture_never_held() {
    let f = setup();
    let p = f.scenario.fixtures[P2].actual_pose;
    // Near p2 the cable is pushed 25 mm aside (not wrapped), and the arm stopped.
    let mut end = f.goal.clone();
    for q in &mut end.cable_centreline_in_board_m {
        if (q.xy() - Point2::new(p.x, p.y)).norm() < 0.02 {
            q.y -= 0.025;
        }
    }
    let mut stop = end.clone();
    stop.time_s = 5.0;
    stop.protective_stop = true;
    let v = f.referee.judge_task(&end, &[stop]);
    assert_eq!(task_mode(&v), Some(FailureMode::CableStuck), "{v:?}");
}

#[test]
fn task_mode_c_the_cable_left_a_slot_it_had_held() {
    let f = setup();
    let history: Vec<WorldSnapshot> = (0..=10)
        .map(|k| {
            let mut s = f.goal.clone();
            s.time_s = 0.1 * f64::from(k);
            s
        })
        .collect();
    let end = lifted_near(&f, S1, 0.035, 0.05, 5.0);
    let v = f.referee.judge_task(&end, &history);
    assert_eq!(task_mode(&v), Some(FailureMode::CableEscaped), "{v:?}");
    assert!(v.failure.unwrap().1.contains("s1"));
    // Held only for an instant (under the confirmation window) it is not an escape.
    let v = f.referee.judge_task(&end, &history[..2]);
    assert_ne!(task_mode(&v), Some(FailureMode::CableEscaped), "{v:?}");
}

#[test]
fn task_mode_d_the_cable_never_reached_the_route() {
    let f = setup();
    // The cable lies straight out of the clamp, the plug on the board.
    let line: Vec<Point3<f64>> = (0..=500)
        .map(|k| Point3::new(0.08 + 0.001 * f64::from(k), 0.04, 0.002))
        .collect();
    let plug = Isometry3::translation(0.6, 0.04, 0.004);
    let v = f.referee.judge_task(&snapshot(line, plug, 10.0), &[]);
    assert_eq!(task_mode(&v), Some(FailureMode::MotionError), "{v:?}");
    assert!(v.failure.unwrap().1.contains("p1"));
}

#[test]
fn task_mode_d_when_the_cable_slipped_from_the_fingers() {
    let f = setup();
    let p = f.scenario.fixtures[P2].actual_pose;
    let mut end = f.goal.clone();
    for q in &mut end.cable_centreline_in_board_m {
        if (q.xy() - Point2::new(p.x, p.y)).norm() < 0.02 {
            q.y -= 0.025;
        }
    }
    let mut held = end.clone();
    held.time_s = 3.0;
    held.grasped_arc_length_m = Some(0.7);
    let mut dropped = end.clone();
    dropped.time_s = 3.1;
    let v = f.referee.judge_task(&end, &[held, dropped]);
    assert_eq!(task_mode(&v), Some(FailureMode::MotionError), "{v:?}");
    let reason = v.failure.map(|f| f.1).unwrap_or_default();
    assert!(reason.contains("left the fingers"), "{reason}");
}

#[test]
fn task_judged_while_the_fingers_hold_the_cable_is_not_yet_judged() {
    let f = setup();
    let mut held = f.goal.clone();
    held.grasped_arc_length_m = Some(0.9);
    let v = f.referee.judge_task(&held, &[]);
    println!("{:?}", v.not_judged);
    assert!(!v.success && v.failure.is_none(), "{v:?}");
    assert!(v.not_judged.is_some());
    // Fingers open but closing round the plug's overmould: not clear either.
    let mut at_plug = f.goal.clone();
    let overmould =
        at_plug.plug_shell_in_board * Point3::new(0.0, 0.0, -spec::plug::SHELL_SIZE_M[2] - 0.01);
    at_plug.tcp_in_board = Isometry3::from_parts(
        overmould.coords.into(),
        at_plug.plug_shell_in_board.rotation,
    );
    at_plug.gripper_width_m = spec::plug::OVERMOULD_SIZE_M[1] + 0.002;
    let gap = fingers_clear(&at_plug).gap_m;
    let v = f.referee.judge_task(&at_plug, &[]);
    println!(
        "fingers {:.1} mm from the plug: {:?}",
        gap * 1e3,
        v.not_judged
    );
    assert!(v.not_judged.is_some(), "{v:?}");
    assert!(f.referee.judge_task(&f.goal, &[]).success);
}

#[test]
fn task_pivot_holds_at_the_taut_wrap_less_ten_degrees_not_fifteen() {
    let f = setup();
    let taut = f.referee.task_wrap_rad(P1).unwrap().to_degrees();
    let c = pivot_centre(&f, P1);
    for (short_deg, should_hold) in [(9.9, true), (10.0, true), (15.0, false)] {
        let margin = if short_deg == 10.0 { 0.01 } else { 0.0 };
        let sweep = (taut - short_deg + margin).to_radians();
        let snap = snapshot(wrap_path(c, 0.0, sweep, 0.008, 0.002), plug_of(&f), 1.0);
        let hold = f.referee.holds(P1, &snap);
        println!(
            "p1 taut wrap {taut:.2} deg, {short_deg} short: {}",
            hold.detail
        );
        assert_eq!(
            hold.holds, should_hold,
            "{short_deg} short: {}",
            hold.detail
        );
    }
}

#[test]
fn task_passing_the_fixtures_out_of_the_routes_order_fails() {
    use crate::judging::goal::tests::fx;
    let route = vec![
        fx("start", FixtureType::Start, 0.06, 0.10, 0.0),
        fx("sa", FixtureType::Slot, 0.22, 0.10, 0.0),
        fx("sb", FixtureType::Slot, 0.36, 0.30, 0.8),
        fx("conn", FixtureType::Connector, 0.53, 0.16, -0.9),
    ];
    let task = |route: Vec<cablebt_core::Fixture>| cablebt_core::Task {
        board_id: "order-test".into(),
        route,
    };
    let in_order = nominal_scenario(task(route.clone()));
    let layout = goal_layout(&in_order).unwrap();
    let end = snapshot(
        layout.centreline_in_board_m,
        layout.plug_shell_in_board,
        10.0,
    );
    let v = Referee::new(&in_order).judge_task(&end, &[]);
    let arcs: Vec<_> = v
        .per_fixture
        .iter()
        .map(|x| (x.id.clone(), x.at_arc_m))
        .collect();
    println!("in order: success {}, engaged at {arcs:?}", v.success);
    assert!(v.success, "{v:?}");
    // The same board with the two slots asked the other way round.
    let swapped = nominal_scenario(task(vec![
        route[0].clone(),
        route[2].clone(),
        route[1].clone(),
        route[3].clone(),
    ]));
    let v = Referee::new(&swapped).judge_task(&end, &[]);
    println!("slots swapped: {:?}", v.failure);
    assert!(!v.success);
    assert!(v.per_fixture.iter().all(|x| x.holds), "{v:?}");
    assert_eq!(task_mode(&v), Some(FailureMode::MotionError), "{v:?}");
    assert!(v.failure.unwrap().1.contains("route's order"));
}
