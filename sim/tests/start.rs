//! The held start: a trial that begins with the cable in the fingers, taut from
//! the clamp, as a previous follow would leave it.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use nalgebra::{Point2, Point3, Vector3};

use cablebt_core::{Fixture, FixtureType, Pose2D, Task, WrapDirection, spec};
use cablebt_sim::SimCell;
use cablebt_sim::judging::referee::{OperationGoal, Referee};
use cablebt_sim::release::release_and_clear;
use cablebt_sim::scenario::{cable_segment_count, cable_segment_length_m, clamp_exit_in_board};
use cablebt_sim::start::{HeldStart, grasp_point_in_board, pad_centre_z_in_tcp_m};
use cablebt_sim::{Scenario, physics::world::tcp_down_at};

fn board() -> Task {
    let fixture = |id: &str, kind, x, y, wrap| Fixture {
        id: id.into(),
        kind: Some(kind),
        pose: Pose2D { x, y, yaw: 0.0 },
        wrap,
    };
    Task {
        board_id: "held".into(),
        route: vec![
            fixture("start", FixtureType::Start, 0.06, 0.15, None),
            fixture(
                "peg",
                FixtureType::Pivot,
                0.26,
                0.16,
                Some(WrapDirection::Ccw),
            ),
        ],
    }
}

/// The TCP 5 cm before the peg on the line from the clamp exit, 2 cm up,
/// T's x along that line.
fn held(scenario: &Scenario) -> HeldStart {
    let (exit, _) = clamp_exit_in_board(&scenario.fixtures);
    let peg = Point2::new(0.26, 0.16);
    let d = (peg - Point2::new(exit.x, exit.y)).normalize();
    let at = peg - d * 0.05;
    let heading = d.y.atan2(d.x);
    let tcp = nalgebra::Isometry3::from_parts(
        Vector3::new(at.x, at.y, 0.02).into(),
        nalgebra::UnitQuaternion::from_axis_angle(&Vector3::z_axis(), heading)
            * tcp_down_at(Vector3::zeros()).rotation,
    );
    HeldStart {
        tcp_in_board: tcp,
        grip_force_n: 8.0,
        waypoints_in_board_m: Vec::new(),
        cable_z_in_tcp_m: pad_centre_z_in_tcp_m(),
    }
}

fn distance_to_segment(p: &Point3<f64>, a: &Point3<f64>, b: &Point3<f64>) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
    (p - (a + ab * t)).norm()
}

#[test]
fn a_held_start_holds_the_cable_taut_from_the_clamp_and_the_referee_reads_it() {
    let task = board();
    let plain = Scenario::draw(&task, 4);
    let request = held(&plain);
    let scenario = Scenario::draw_held(&task, 4, &request).unwrap();
    assert_eq!(scenario, Scenario::draw_held(&task, 4, &request).unwrap());
    assert_eq!(scenario.fixtures, plain.fixtures, "only the layout changes");

    // The layout: exactly one segment apart, from the exit, through the grasp.
    let line = &scenario.initial_centreline_in_board_m;
    let l = cable_segment_length_m();
    assert_eq!(line.len(), cable_segment_count() + 1);
    for w in line.windows(2) {
        assert!(((w[1] - w[0]).norm() - l).abs() < 1e-9);
    }
    let grasp = grasp_point_in_board(&request);
    let (k, miss) = line
        .iter()
        .enumerate()
        .map(|(k, p)| (k, (p - grasp).norm()))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap();
    println!(
        "grasp node {k} ({:.3} m along), {:.2} mm from the pad centre",
        k as f64 * l,
        miss * 1e3
    );
    assert!(miss < 0.5 * l + 1e-3, "the layout misses the grasp point");

    let cell = SimCell::new(scenario.clone());
    let start = cell.snapshot();
    let held_at = start
        .grasped_arc_length_m
        .expect("the fingers hold the cable");
    let pressed: f64 = start
        .pad_contact
        .points
        .iter()
        .map(|p| p.normal_force_n)
        .sum();
    println!(
        "after settling: held at {:.3} m along, pad normal force {pressed:.2} N, opening {:.2} mm",
        held_at,
        start.gripper_width_m * 1e3
    );
    assert!((held_at - k as f64 * l).abs() < 0.015, "held at {held_at}");
    assert!(pressed > 0.5, "the pad feels {pressed} N");
    assert!(start.gripper_width_m < spec::cable::DIAMETER_M);
    let frame = cell.tactile_sensor().latest_frame().unwrap();
    assert!(
        frame.is_some(),
        "no GelSight frame has arrived at the start"
    );

    // Taut: the span from the exit to the grasp stays near the straight line.
    let exit = start.cable_centreline_in_board_m[0];
    let grasp_node = start.cable_centreline_in_board_m[k];
    let sag = start.cable_centreline_in_board_m[..k]
        .iter()
        .map(|p| distance_to_segment(p, &exit, &grasp_node))
        .fold(0.0, f64::max);
    println!(
        "largest distance of the span from the straight line: {:.2} mm",
        sag * 1e3
    );
    assert!(sag < 0.01);

    // The arm holds still for a second: the grip keeps the cable where it was.
    let rig = cell.rig_without_touch();
    rig.clock.advance_to(1.0).unwrap();
    let later = cell.snapshot();
    let slip = (later.grasped_arc_length_m.expect("still held") - held_at).abs();
    println!("slip over 1 s held still: {:.2} mm", slip * 1e3);
    assert!(slip < 0.003);

    // The referee reads the start as held: a follow of nothing succeeds, a
    // follow of 5 cm is a grasp that made no progress (B), judged after the
    // release.
    let release = release_and_clear(&rig).unwrap();
    assert!(release.notes.is_empty(), "{:?}", release.notes);
    let referee = Referee::new(&scenario);
    let history = cell.history();
    let none = referee
        .judge_operation_in(&OperationGoal::Follow { arc_length_m: 0.0 }, &history, 0.0)
        .unwrap();
    assert!(none.success && none.not_judged.is_none(), "{none:?}");
    let some = referee
        .judge_operation_in(&OperationGoal::Follow { arc_length_m: 0.05 }, &history, 0.0)
        .unwrap();
    println!("follow of 5 cm: {some:?}");
    assert!(!some.success);
    assert_eq!(some.failure.map(|f| f.0.letter()), Some('B'));
}

#[test]
fn a_held_start_is_refused_with_the_field_named() {
    let task = board();
    let plain = Scenario::draw(&task, 1);
    let mut bad = held(&plain);
    bad.grip_force_n = 1.0;
    let err = Scenario::draw_held(&task, 1, &bad).unwrap_err();
    assert!(err.to_string().contains("grip_force_n"), "{err}");
    let mut up = held(&plain);
    up.tcp_in_board = nalgebra::Isometry3::translation(0.2, 0.2, 0.05);
    let err = Scenario::draw_held(&task, 1, &up).unwrap_err();
    assert!(err.to_string().contains("tcp_in_board"), "{err}");
}

/// The plug of a held start lies where the layout put it, on a wide face:
/// the frames transported along the path that rises to the fingers and drops
/// back once left it on its edge, half inside the board, and the first steps
/// threw it (seeds 1 to 8 of the insert row: 0.2 to 0.8 m away, mostly off
/// the board).
#[test]
fn a_held_start_leaves_the_plug_on_the_board_on_a_wide_face() {
    for seed in 1..=3 {
        let probe = Scenario::draw(&board(), seed);
        let scenario = Scenario::draw_held(&board(), seed, &held(&probe)).unwrap();
        let laid = *scenario.initial_centreline_in_board_m.last().unwrap();
        let cell = SimCell::new(scenario);
        let s = cell.snapshot();
        let end = *s.cable_centreline_in_board_m.last().unwrap();
        let moved = (end.xy() - laid.xy()).norm();
        // The plug's y (its thickness) is vertical, its axis level.
        let y = s.plug_shell_in_board.rotation * Vector3::y();
        let tip_z = s.plug_shell_in_board.translation.z;
        println!(
            "seed {seed}: plug's end moved {:.2} mm, |y.z| {:.4}, tip at {:.2} mm",
            moved * 1e3,
            y.z.abs(),
            tip_z * 1e3
        );
        assert!(moved < 0.002, "seed {seed}: moved {:.1} mm", moved * 1e3);
        assert!(y.z.abs() > 0.99, "seed {seed}: plug on its edge ({y:?})");
        let axis_z = 0.5 * spec::plug::OVERMOULD_SIZE_M[1];
        assert!(
            (tip_z - axis_z).abs() < 0.001,
            "seed {seed}: tip at {tip_z}"
        );
    }
}
