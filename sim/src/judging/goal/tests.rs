//! Tests of the goal layout (and helpers other modules' tests share).

use super::*;
use crate::sensors::camera::{Solid, fixture_solids};
use cablebt_core::{Fixture, Pose2D, Task, WrapDirection};

pub(crate) fn nominal_scenario(task: Task) -> Scenario {
    let fixtures = task
        .route
        .iter()
        .map(|f| PlacedFixture {
            id: f.id.clone(),
            kind: f.kind.unwrap_or(FixtureType::Pivot),
            nominal_pose: f.pose,
            actual_pose: f.pose,
            wrap: f.wrap,
        })
        .collect();
    Scenario {
        task,
        seed: 0,
        fixtures,
        cable: crate::snapshot::CableParams {
            bending_stiffness_nm2: 5e-4,
            torsional_stiffness_nm2: 3.75e-4,
            friction_board: 0.4,
            friction_fixture: 0.3,
            friction_finger: 1.0,
            yield_curvature_per_m: cablebt_core::spec::cable::YIELD_CURVATURE_NOMINAL_PER_M,
        },
        board_from_camera_true: cablebt_core::frames::board_from_camera_nominal(),
        board_from_camera_calibrated: cablebt_core::frames::board_from_camera_nominal(),
        initial_centreline_in_board_m: Vec::new(),
        gripper_force_error: 0.0,
        plug_roll_flipped: false,
        held_start: None,
    }
}

pub(crate) fn fx(id: &str, kind: FixtureType, x: f64, y: f64, yaw: f64) -> Fixture {
    Fixture {
        id: id.into(),
        kind: Some(kind),
        pose: Pose2D { x, y, yaw },
        wrap: None,
    }
}

pub(crate) fn pivot(id: &str, x: f64, y: f64, wrap: WrapDirection) -> Fixture {
    Fixture {
        wrap: Some(wrap),
        ..fx(id, FixtureType::Pivot, x, y, 0.0)
    }
}

pub(crate) fn sample_task() -> Task {
    Task {
        board_id: "goal-test".into(),
        route: vec![
            fx("start", FixtureType::Start, 0.06, 0.10, 0.0),
            pivot("p1", 0.20, 0.12, WrapDirection::Ccw),
            fx("s1", FixtureType::Slot, 0.25, 0.27, 1.2),
            pivot("p2", 0.40, 0.37, WrapDirection::Cw),
            fx("conn", FixtureType::Connector, 0.53, 0.16, -0.9),
        ],
    }
}

fn max_turn_between_segments(points: &[Point3<f64>]) -> f64 {
    points
        .windows(3)
        .map(|w| (w[1] - w[0]).angle(&(w[2] - w[1])))
        .fold(0.0, f64::max)
}

#[test]
fn goal_is_the_cable_length_smooth_and_starts_at_the_clamp() {
    let scenario = nominal_scenario(sample_task());
    let goal = goal_layout(&scenario).unwrap();
    let c = &goal.centreline_in_board_m;
    let len = polyline_length_m(c);
    assert!((len - 1.0).abs() < 2e-4, "length {len}");
    assert!(goal.slack_m > 0.05, "slack {}", goal.slack_m);
    let exit = Point3::new(0.08, 0.10, 0.002);
    assert!((c[0] - exit).norm() < 1e-9, "starts at {:?}", c[0]);
    // Leaves the clamp heading +x.
    let d = (c[1] - c[0]).normalize();
    // The first chord of a 25 mm turn is 0.02 rad off the tangent.
    assert!(d.x > 0.999, "leaves heading {d:?}");
    // Tangent-continuous: at 1 mm spacing the tightest bend (the 8 mm wrap)
    // turns 1/8 rad a step.
    let turn = max_turn_between_segments(c);
    assert!(turn < 0.2, "a kink of {turn} rad");
}

#[test]
fn goal_ends_in_the_inserted_plug() {
    let scenario = nominal_scenario(sample_task());
    let goal = goal_layout(&scenario).unwrap();
    let c = &goal.centreline_in_board_m;
    let end = *c.last().unwrap();
    let back = goal.plug_shell_in_board * Point3::new(0.0, 0.0, -0.032);
    assert!(
        (end - back).norm() < 1e-9,
        "ends at {end:?}, overmould back {back:?}"
    );
    let into = (c[c.len() - 1] - c[c.len() - 2]).normalize();
    assert!(into.z < -0.999, "enters the plug heading {into:?}");
    let tip = goal.plug_shell_in_board.translation.vector;
    assert!((tip.z - 0.013).abs() < 1e-12);
    let conn = &scenario.fixtures[4].actual_pose;
    assert!((tip.x - conn.x).abs() < 1e-12 && (tip.y - conn.y).abs() < 1e-12);
}

#[test]
fn goal_lies_on_the_board_between_fixtures_and_in_the_slot_channel() {
    let scenario = nominal_scenario(sample_task());
    let c = goal_centreline(&scenario).unwrap();
    let slot = board_from_fixture(&scenario.fixtures[2].actual_pose);
    let in_slot: Vec<Point3<f64>> = c
        .iter()
        .map(|p| slot.inverse_transform_point(p))
        .filter(|q| q.x.abs() < 0.025 && q.y.abs() < 0.01)
        .collect();
    assert!(in_slot.len() > 45, "{} points in the slot", in_slot.len());
    for q in &in_slot {
        assert!(
            q.y.abs() < 1e-6 && (q.z - 0.007).abs() < 1e-9,
            "in slot at {q:?}"
        );
    }
    // Away from slots and the connector, the cable is on the board.
    let conn = Point2::new(0.53, 0.16);
    let slot_c = Point2::new(0.25, 0.27);
    for p in &c {
        let far = (p.xy() - conn).norm() > 0.09 && (p.xy() - slot_c).norm() > 0.05;
        if far {
            assert!((p.z - 0.002).abs() < 1e-9, "off the board at {p:?}");
        }
    }
}

#[test]
fn goal_wraps_each_pivot_in_its_direction_at_the_shaft() {
    let scenario = nominal_scenario(sample_task());
    let goal = goal_layout(&scenario).unwrap();
    let c = &goal.centreline_in_board_m;
    for (index, sign) in [(1, 1.0), (3, -1.0)] {
        let pose = scenario.fixtures[index].actual_pose;
        let centre = Point2::new(pose.x, pose.y);
        let near: Vec<usize> = (0..c.len())
            .filter(|&i| (c[i].xy() - centre).norm() < 0.0081)
            .collect();
        assert!(
            near.len() > 5,
            "pivot {index}: {} points on the wrap",
            near.len()
        );
        // Winding about the shaft across the wrap has the task's sign.
        let (a, b) = (
            c[near[0]].xy() - centre,
            c[*near.last().unwrap()].xy() - centre,
        );
        let swept = a.x * b.y - a.y * b.x;
        assert!(
            swept * sign > 0.0 || a.angle(&b) > 3.0,
            "pivot {index} winds the wrong way"
        );
        for &i in &near {
            // Points lie on chords of the finely sampled arc: within 10 um of it.
            assert!((c[i].xy() - centre).norm() > 0.008 - 1e-5);
        }
    }
    assert_eq!(goal.pivot_wraps.len(), 2);
    assert!(goal.pivot_wraps.iter().all(|w| w.angle_rad > 0.2));
}

#[test]
fn goal_keeps_clear_of_every_fixture() {
    let scenario = nominal_scenario(sample_task());
    let c = goal_centreline(&scenario).unwrap();
    let violations = clearance_violations(&scenario, &c);
    assert!(violations.is_empty(), "{violations:?}");
}

#[test]
fn an_overlong_route_is_refused() {
    let mut task = sample_task();
    task.route[1].pose = Pose2D {
        x: 0.55,
        y: 0.42,
        yaw: 0.0,
    };
    task.route[3].pose = Pose2D {
        x: 0.05,
        y: 0.42,
        yaw: 0.0,
    };
    let err = goal_layout(&nominal_scenario(task)).unwrap_err();
    assert!(matches!(err, GoalError::TooLong { .. }), "{err}");
}

/// Nodes of the centreline that come closer than the cable's radius to a
/// fixture solid (the first 3 mm, which leave the clamp, excepted).
pub(crate) fn clearance_violations(scenario: &Scenario, c: &[Point3<f64>]) -> Vec<String> {
    let solids: Vec<Solid> = scenario
        .fixtures
        .iter()
        .enumerate()
        .flat_map(|(i, f)| fixture_solids(f, i))
        .collect();
    let mut out = Vec::new();
    let mut s = 0.0;
    for (i, p) in c.iter().enumerate() {
        if i > 0 {
            s += (c[i] - c[i - 1]).norm();
        }
        if s < 0.003 {
            continue;
        }
        for solid in &solids {
            let d = solid.distance_to_point_in_board(p);
            if d < 0.002 - 1e-4 {
                out.push(format!(
                    "node {i} at {p:?} is {d:.4} m from {:?}",
                    solid.part
                ));
            }
        }
    }
    out.truncate(10);
    out
}
