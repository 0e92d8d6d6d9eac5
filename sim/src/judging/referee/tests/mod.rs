//! The referee's unit tests on hand-built snapshots of the sample task.

mod ops;
mod task;

use super::*;
use crate::judging::goal::goal_layout;
use crate::judging::goal::tests::{nominal_scenario, sample_task};
use crate::snapshot::{Scenario, WorldSnapshot};
use cablebt_core::WrapDirection;
use cablebt_core::frames::board_from_fixture;
use cablebt_core::spec;
use nalgebra::{Isometry3, Point2, Point3, Vector2};
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use std::f64::consts::PI;

// The sample task: start, p1 (CCW) at (0.20, 0.12), s1 slot at (0.25, 0.27)
// yaw 1.2, p2 (CW) at (0.40, 0.37), conn at (0.53, 0.16) yaw -0.9.
const P1: usize = 1;
const S1: usize = 2;
const P2: usize = 3;
const CONN: usize = 4;

fn snapshot(centreline: Vec<Point3<f64>>, plug: Isometry3<f64>, t: f64) -> WorldSnapshot {
    WorldSnapshot {
        time_s: t,
        cable_centreline_in_board_m: centreline,
        plug_shell_in_board: plug,
        tcp_in_board: Isometry3::translation(0.3, 0.2, 0.2),
        gripper_width_m: 0.03,
        grasped_arc_length_m: None,
        pad_contact: Default::default(),
        protective_stop: false,
    }
}

struct Fixture {
    scenario: Scenario,
    referee: Referee,
    goal: WorldSnapshot,
}

fn setup() -> Fixture {
    let scenario = nominal_scenario(sample_task());
    let layout = goal_layout(&scenario).unwrap();
    let goal = snapshot(
        layout.centreline_in_board_m,
        layout.plug_shell_in_board,
        10.0,
    );
    Fixture {
        referee: Referee::new(&scenario),
        scenario,
        goal,
    }
}

/// A cable wrapping a circle: in along a tangent, round by `sweep` (signed,
/// + counter-clockwise), out along a tangent, 2 mm point spacing, at height z.
fn wrap_path(
    centre: Point2<f64>,
    start_angle: f64,
    sweep: f64,
    radius: f64,
    z: f64,
) -> Vec<Point3<f64>> {
    let dir = sweep.signum();
    let on = |a: f64| centre + Vector2::new(a.cos(), a.sin()) * radius;
    let tangent = |a: f64| Vector2::new(-a.sin(), a.cos()) * dir;
    let mut pts = Vec::new();
    let (a0, a1) = (start_angle, start_angle + sweep);
    for k in (1..=25).rev() {
        let p = on(a0) - tangent(a0) * (0.002 * f64::from(k));
        pts.push(Point3::new(p.x, p.y, z));
    }
    let n = ((radius * sweep.abs()) / 0.002).ceil() as usize;
    for k in 0..=n {
        let p = on(a0 + sweep * k as f64 / n as f64);
        pts.push(Point3::new(p.x, p.y, z));
    }
    for k in 1..=25 {
        let p = on(a1) + tangent(a1) * (0.002 * f64::from(k));
        pts.push(Point3::new(p.x, p.y, z));
    }
    pts
}

fn pivot_centre(f: &Fixture, i: usize) -> Point2<f64> {
    let p = f.scenario.fixtures[i].actual_pose;
    Point2::new(p.x, p.y)
}

fn plug_of(f: &Fixture) -> Isometry3<f64> {
    f.goal.plug_shell_in_board
}

fn pivot_goal(direction: WrapDirection, deg: f64) -> OperationGoal {
    OperationGoal::Pivot {
        fixture_id: "p1".into(),
        direction,
        angle_rad: deg.to_radians(),
    }
}

fn mode(v: &Verdict) -> Option<FailureMode> {
    v.failure.as_ref().map(|f| f.0)
}
