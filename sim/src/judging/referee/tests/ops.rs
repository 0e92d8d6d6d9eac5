//! Operations: each rule, the state after release, the route's order.

use super::*;

// ---- the goal layout satisfies every rule ----

#[test]
fn goal_layout_holds_every_fixture_at_once() {
    let f = setup();
    let v = f.referee.judge_task(&f.goal, &[]);
    assert!(v.success, "{:?}", v);
    assert_eq!(v.per_fixture.len(), 5);
}

// ---- pivot ----

#[test]
fn pivot_operation_passes_at_the_asked_wrap_less_ten_degrees_and_fails_at_fifteen() {
    let f = setup();
    let c = pivot_centre(&f, P1);
    let before = snapshot(Vec::new(), plug_of(&f), 0.0);
    let asked = 120.0_f64;
    for (short_deg, should_pass) in [(0.0, true), (9.9, true), (10.0, true), (15.0, false)] {
        // 0.01 degree of margin for the polyline's rounding at exactly 10 short.
        let sweep = (asked - short_deg + if short_deg == 10.0 { 0.01 } else { 0.0 }).to_radians();
        let wrapped = snapshot(
            wrap_path(c, -PI / 2.0, sweep, 0.008, 0.002),
            plug_of(&f),
            1.0,
        );
        let measured = f.referee.wrap(P1, &wrapped).turn_rad.to_degrees();
        let v = f
            .referee
            .judge_operation(&pivot_goal(WrapDirection::Ccw, asked), &before, &[wrapped])
            .unwrap();
        println!(
            "asked {asked} deg, wrapped {measured:.2} deg ({short_deg} short): success {}, {}",
            v.success, v.detail
        );
        assert_eq!(v.success, should_pass, "{short_deg} deg short: {v:?}");
    }
}

#[test]
fn pivot_holds_a_wrap_in_the_asked_direction_by_the_asked_angle() {
    let f = setup();
    let c = pivot_centre(&f, P1);
    let before = snapshot(Vec::new(), plug_of(&f), 0.0);
    let wrapped = snapshot(
        wrap_path(c, -PI / 2.0, PI / 2.0, 0.008, 0.002),
        plug_of(&f),
        1.0,
    );
    let ccw_90 = f
        .referee
        .judge_operation(
            &pivot_goal(WrapDirection::Ccw, 90.0),
            &before,
            std::slice::from_ref(&wrapped),
        )
        .unwrap();
    assert!(ccw_90.success, "{ccw_90:?}");
    let ccw_120 = f
        .referee
        .judge_operation(
            &pivot_goal(WrapDirection::Ccw, 120.0),
            &before,
            std::slice::from_ref(&wrapped),
        )
        .unwrap();
    assert!(!ccw_120.success, "a 90 degree wrap passed a 120 degree ask");
    assert_eq!(
        mode(&ccw_120),
        Some(FailureMode::MotionError),
        "{ccw_120:?}"
    );
    let cw = f
        .referee
        .judge_operation(&pivot_goal(WrapDirection::Cw, 90.0), &before, &[wrapped])
        .unwrap();
    assert!(!cw.success, "a CCW wrap passed a CW ask");
}

#[test]
fn pivot_fails_a_cable_passing_by_without_wrapping() {
    let f = setup();
    let c = pivot_centre(&f, P1);
    // Straight past the peg at 9 mm, peg on the left: it sweeps but does not turn.
    let line: Vec<Point3<f64>> = (0..60)
        .map(|k| Point3::new(c.x - 0.06 + 0.002 * f64::from(k), c.y - 0.009, 0.002))
        .collect();
    let v = f
        .referee
        .judge_operation(
            &pivot_goal(WrapDirection::Ccw, 30.0),
            &snapshot(Vec::new(), plug_of(&f), 0.0),
            &[snapshot(line, plug_of(&f), 1.0)],
        )
        .unwrap();
    assert!(!v.success);
    assert_eq!(mode(&v), Some(FailureMode::MotionError), "{v:?}");
}

#[test]
fn a_diverged_cable_is_not_judged_and_its_wrap_is_measured_over_the_rest() {
    // A simulation that diverged leaves nodes that are not numbers. The wrap
    // is measured over the rest (no panic, no endless loop), and the state
    // is not judged, saying why.
    let f = setup();
    let c = pivot_centre(&f, P1);
    let nan = Point3::new(f64::NAN, f64::NAN, f64::NAN);
    let wrap = wrap_path(c, -PI / 2.0, PI / 2.0, 0.008, 0.002);
    let mut head = vec![nan; 20];
    head.extend(wrap.iter().copied());
    let mut tail = wrap;
    tail.extend(std::iter::repeat_n(nan, 20));
    for line in [head, tail] {
        let after = snapshot(line, plug_of(&f), 1.0);
        let turn = f.referee.wrap(P1, &after).turn_rad;
        assert!((turn - PI / 2.0).abs() < 0.02, "turn {turn}");
        let before = snapshot(Vec::new(), plug_of(&f), 0.0);
        let goal = pivot_goal(WrapDirection::Ccw, 90.0);
        let v = f.referee.judge_operation(&goal, &before, &[after]).unwrap();
        assert!(!v.success, "{v:?}");
        let why = v.not_judged.unwrap_or_default();
        assert!(why.contains("diverged: 20 of"), "{why}");
    }
}

#[test]
fn pivot_over_the_cap_is_not_a_wrap_and_is_a_snag() {
    let f = setup();
    let c = pivot_centre(&f, P1);
    // The same 90 degree turn, lying on the cap's top.
    let on_cap = wrap_path(
        c,
        -PI / 2.0,
        PI / 2.0,
        0.008,
        spec::pivot::CAP_TOP_M + 0.002,
    );
    let v = f
        .referee
        .judge_operation(
            &pivot_goal(WrapDirection::Ccw, 60.0),
            &snapshot(Vec::new(), plug_of(&f), 0.0),
            &[snapshot(on_cap, plug_of(&f), 1.0)],
        )
        .unwrap();
    assert!(!v.success, "a cable over the cap passed");
    assert_eq!(mode(&v), Some(FailureMode::CableStuck), "{v:?}");
    assert!(v.failure.unwrap().1.contains("cap"));
}

#[test]
fn pivot_must_stay_wrapped_after_release() {
    let f = setup();
    let c = pivot_centre(&f, P1);
    let mut held = snapshot(
        wrap_path(c, -PI / 2.0, PI / 2.0, 0.008, 0.002),
        plug_of(&f),
        1.0,
    );
    held.grasped_arc_length_m = Some(0.3);
    // Released, the cable springs off the peg to a straight line 20 mm away.
    let off: Vec<Point3<f64>> = (0..60)
        .map(|k| Point3::new(c.x - 0.06 + 0.002 * f64::from(k), c.y - 0.02, 0.002))
        .collect();
    let released = snapshot(off, plug_of(&f), 2.0);
    let v = f
        .referee
        .judge_operation(
            &pivot_goal(WrapDirection::Ccw, 60.0),
            &snapshot(Vec::new(), plug_of(&f), 0.0),
            &[held, released],
        )
        .unwrap();
    assert!(!v.success);
    assert_eq!(mode(&v), Some(FailureMode::CableEscaped), "{v:?}");
}

// ---- slot ----

fn slot_frame(f: &Fixture) -> Isometry3<f64> {
    board_from_fixture(&f.scenario.fixtures[S1].actual_pose)
}

/// A straight cable along the slot's local x from x0 to x1 at (y, z) in F.
fn along_slot(f: &Fixture, x0: f64, x1: f64, y: f64, z: f64) -> Vec<Point3<f64>> {
    let frame = slot_frame(f);
    let n = ((x1 - x0) / 0.002).round() as usize;
    (0..=n)
        .map(|k| frame * Point3::new(x0 + (x1 - x0) * k as f64 / n as f64, y, z))
        .collect()
}

fn judge_slot(f: &Fixture, history: &[WorldSnapshot]) -> Verdict {
    f.referee
        .judge_operation(
            &OperationGoal::Slot {
                fixture_id: "s1".into(),
            },
            &snapshot(Vec::new(), plug_of(f), 0.0),
            history,
        )
        .unwrap()
}

#[test]
fn slot_holds_a_cable_on_the_channel_floor() {
    let f = setup();
    let v = judge_slot(
        &f,
        &[snapshot(
            along_slot(&f, -0.06, 0.06, 0.0, 0.007),
            plug_of(&f),
            1.0,
        )],
    );
    assert!(v.success, "{v:?}");
}

#[test]
fn slot_fails_a_cable_above_the_limit_height() {
    let f = setup();
    // z = 0.023 > 0.022: resting in the chamfer, not in the channel.
    let v = judge_slot(
        &f,
        &[snapshot(
            along_slot(&f, -0.06, 0.06, 0.0, 0.023),
            plug_of(&f),
            1.0,
        )],
    );
    assert!(!v.success, "{v:?}");
}

#[test]
fn slot_needs_forty_of_the_fifty_millimetres() {
    let f = setup();
    // In the channel from x = -0.025 to 0.010 only (35 mm), then out sideways.
    let mut c = along_slot(&f, -0.06, 0.010, 0.0, 0.007);
    let frame = slot_frame(&f);
    for k in 1..30 {
        c.push(frame * Point3::new(0.010 + 0.002 * f64::from(k), 0.002 * f64::from(k), 0.03));
    }
    let v = judge_slot(&f, &[snapshot(c, plug_of(&f), 1.0)]);
    assert!(!v.success, "35 mm in the channel passed");
    // Partly in: caught at the channel.
    assert_eq!(mode(&v), Some(FailureMode::CableStuck), "{v:?}");
    let c40 = along_slot(&f, -0.06, 0.017, 0.0, 0.007);
    assert!(
        judge_slot(&f, &[snapshot(c40, plug_of(&f), 1.0)]).success,
        "42 mm in the channel failed"
    );
}

#[test]
fn slot_cable_on_a_wall_top_is_stuck() {
    let f = setup();
    let on_wall = along_slot(&f, -0.06, 0.06, 0.007, spec::slot::WALL_HEIGHT_M + 0.002);
    let v = judge_slot(&f, &[snapshot(on_wall, plug_of(&f), 1.0)]);
    assert_eq!(mode(&v), Some(FailureMode::CableStuck), "{v:?}");
    assert!(v.failure.unwrap().1.contains("wall"));
}

#[test]
fn slot_in_then_out_is_an_escape_and_far_away_is_motion_error() {
    let f = setup();
    let inside = snapshot(along_slot(&f, -0.06, 0.06, 0.0, 0.007), plug_of(&f), 1.0);
    let lifted = snapshot(along_slot(&f, -0.06, 0.06, 0.0, 0.05), plug_of(&f), 2.0);
    let v = judge_slot(&f, &[inside, lifted]);
    assert_eq!(mode(&v), Some(FailureMode::CableEscaped), "{v:?}");
    let far = snapshot(along_slot(&f, -0.06, 0.06, 0.08, 0.002), plug_of(&f), 1.0);
    let v = judge_slot(&f, &[far]);
    assert_eq!(mode(&v), Some(FailureMode::MotionError), "{v:?}");
}

// ---- insert ----

fn judge_insert(f: &Fixture, plug: Isometry3<f64>) -> Verdict {
    f.referee
        .judge_operation(
            &OperationGoal::Insert {
                fixture_id: "conn".into(),
            },
            &snapshot(Vec::new(), plug, 0.0),
            &[snapshot(
                f.goal.cable_centreline_in_board_m.clone(),
                plug,
                1.0,
            )],
        )
        .unwrap()
}

/// The inserted shell moved by (dx, dy) and raised by dz in the connector's frame.
pub(super) fn shifted_plug(
    f: &Fixture,
    dx: f64,
    dy: f64,
    dz: f64,
    turn_rad: f64,
) -> Isometry3<f64> {
    let frame = board_from_fixture(&f.scenario.fixtures[CONN].actual_pose);
    let in_f = frame.inverse() * plug_of(f);
    let moved = Isometry3::from_parts(
        Translation3::new(dx, dy, dz),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), turn_rad),
    ) * in_f;
    frame * moved
}

#[test]
fn insert_holds_fully_in_and_at_ten_millimetres() {
    let f = setup();
    assert!(judge_insert(&f, plug_of(&f)).success);
    // Raised 1.5 mm: 10.5 mm deep.
    assert!(judge_insert(&f, shifted_plug(&f, 0.0, 0.0, 0.0015, 0.0)).success);
    // Within the clearance sideways.
    assert!(judge_insert(&f, shifted_plug(&f, 0.0002, -0.0002, 0.0, 0.0)).success);
}

#[test]
fn insert_fails_shallow_off_centre_or_turned_as_mode_a() {
    let f = setup();
    for (what, plug) in [
        ("8 mm deep", shifted_plug(&f, 0.0, 0.0, 0.004, 0.0)),
        ("1 mm off along x", shifted_plug(&f, 0.001, 0.0, 0.0, 0.0)),
        (
            "turned a quarter",
            shifted_plug(&f, 0.0, 0.0, 0.0, PI / 2.0),
        ),
        ("lying on top", shifted_plug(&f, 0.0, 0.0, 0.013, 0.0)),
    ] {
        let v = judge_insert(&f, plug);
        assert!(!v.success, "{what} passed");
        assert_eq!(
            mode(&v),
            Some(FailureMode::InsertionFailed),
            "{what}: {v:?}"
        );
    }
}

// ---- follow ----

fn grasped(f: &Fixture, s: Option<f64>, t: f64) -> WorldSnapshot {
    let mut snap = f.goal.clone();
    snap.grasped_arc_length_m = s;
    snap.time_s = t;
    snap
}

/// The goal state after the fingers opened (wider than while holding) and
/// lifted clear.
fn released(f: &Fixture, t: f64) -> WorldSnapshot {
    let mut snap = grasped(f, None, t);
    snap.gripper_width_m = 0.05;
    snap
}

#[test]
fn follow_succeeds_when_the_grasp_slides_the_asked_arc_length() {
    let f = setup();
    let goal = OperationGoal::Follow { arc_length_m: 0.10 };
    let before = grasped(&f, Some(0.20), 0.0);
    let mut history: Vec<WorldSnapshot> = (1..=10)
        .map(|k| grasped(&f, Some(0.20 + 0.01 * f64::from(k)), f64::from(k)))
        .collect();
    history.push(released(&f, 11.0));
    let v = f.referee.judge_operation(&goal, &before, &history).unwrap();
    assert!(v.success, "{v:?}");
}

#[test]
fn an_operation_judged_while_the_cable_is_still_held_is_not_yet_a_success() {
    let f = setup();
    let goal = OperationGoal::Follow { arc_length_m: 0.10 };
    let before = grasped(&f, Some(0.20), 0.0);
    let held: Vec<WorldSnapshot> = (1..=10)
        .map(|k| grasped(&f, Some(0.20 + 0.01 * f64::from(k)), f64::from(k)))
        .collect();
    let v = f.referee.judge_operation(&goal, &before, &held).unwrap();
    println!("held: {v:?}");
    assert!(!v.success && v.failure.is_none(), "{v:?}");
    assert!(
        v.not_judged
            .as_deref()
            .is_some_and(|r| r.contains("still hold"))
    );
    // A slot pressed home but still under the fingers: not yet judged either.
    let frame = slot_frame(&f);
    let mut pressing = snapshot(along_slot(&f, -0.06, 0.06, 0.0, 0.007), plug_of(&f), 1.0);
    let over = frame * Point3::new(0.0, 0.0, 0.007 + R_CABLE + 0.0005);
    pressing.tcp_in_board = Isometry3::from_parts(
        over.coords.into(),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI),
    );
    pressing.gripper_width_m = 0.008;
    let v = judge_slot(&f, std::slice::from_ref(&pressing));
    let gap = fingers_clear(&pressing).gap_m;
    println!("fingers {:.1} mm over a slotted cable: {v:?}", gap * 1e3);
    assert!(!v.success && v.not_judged.is_some(), "{v:?}");
    // The same cable once the fingers are lifted clear: a success.
    let mut lifted = pressing.clone();
    lifted.tcp_in_board.translation.vector.z += 0.08;
    lifted.time_s = 2.0;
    let v = judge_slot(&f, &[pressing, lifted]);
    assert!(v.success && v.not_judged.is_none(), "{v:?}");
}

/// At 20 Hz the history may catch the instant the fingers start to open, the
/// grasp already gone but the width not yet grown: a width that grows within
/// the opening window makes it a release; one that never grows, a slip.
#[test]
fn a_grasp_that_ends_as_the_fingers_open_is_a_release_not_a_slip() {
    let f = setup();
    let goal = OperationGoal::Follow { arc_length_m: 0.10 };
    let before = grasped(&f, Some(0.20), 0.0);
    let mut history: Vec<WorldSnapshot> = (1..=10)
        .map(|k| grasped(&f, Some(0.20 + 0.01 * f64::from(k)), 0.05 * f64::from(k)))
        .collect();
    let held_width = history[9].gripper_width_m;
    let mut opening = grasped(&f, None, 0.55);
    opening.gripper_width_m = held_width;
    history.push(opening.clone());
    let mut wider = released(&f, 0.60);
    wider.gripper_width_m = held_width + 0.001;
    let mut opened = history.clone();
    opened.push(wider);
    let v = f.referee.judge_operation(&goal, &before, &opened).unwrap();
    assert!(v.success, "opened within the window: {v:?}");
    // The same, but the fingers never open: the cable slipped out.
    let mut late = released(&f, 2.0);
    late.gripper_width_m = held_width;
    history.push(late);
    let v = f.referee.judge_operation(&goal, &before, &history).unwrap();
    assert_eq!(mode(&v), Some(FailureMode::MotionError), "{v:?}");
}

#[test]
fn follow_that_stalls_is_stuck_and_one_that_drops_the_cable_is_motion_error() {
    let f = setup();
    let goal = OperationGoal::Follow { arc_length_m: 0.10 };
    let before = grasped(&f, Some(0.20), 0.0);
    let stalled = vec![
        grasped(&f, Some(0.23), 1.0),
        grasped(&f, Some(0.25), 2.0),
        released(&f, 3.0),
    ];
    let v = f.referee.judge_operation(&goal, &before, &stalled).unwrap();
    assert_eq!(mode(&v), Some(FailureMode::CableStuck), "{v:?}");
    let dropped = vec![
        grasped(&f, Some(0.23), 1.0),
        grasped(&f, None, 2.0),
        grasped(&f, Some(0.31), 3.0),
        released(&f, 4.0),
    ];
    let v = f.referee.judge_operation(&goal, &before, &dropped).unwrap();
    assert_eq!(mode(&v), Some(FailureMode::MotionError), "{v:?}");
}

#[test]
fn an_operation_that_pulls_the_cable_out_of_an_earlier_fixture_is_an_escape() {
    let f = setup();
    // The cable sits in s1 before a follow and is lifted out of it during.
    let before = grasped(&f, Some(0.5), 0.0);
    let mut after = released(&f, 1.0);
    let frame = slot_frame(&f);
    for p in &mut after.cable_centreline_in_board_m {
        let q = frame.inverse_transform_point(p);
        if q.x.abs() < 0.04 && q.y.abs() < 0.01 {
            *p = frame * Point3::new(q.x, q.y, 0.05);
        }
    }
    let v = f
        .referee
        .judge_operation(
            &OperationGoal::Follow { arc_length_m: 0.1 },
            &before,
            &[after],
        )
        .unwrap();
    assert_eq!(mode(&v), Some(FailureMode::CableEscaped), "{v:?}");
}

#[test]
fn unknown_fixture_is_an_error() {
    let f = setup();
    let err = f
        .referee
        .judge_operation(
            &OperationGoal::Slot {
                fixture_id: "p1".into(),
            },
            &f.goal,
            std::slice::from_ref(&f.goal),
        )
        .unwrap_err();
    assert!(matches!(err, RefereeError::UnknownFixture { .. }));
}
