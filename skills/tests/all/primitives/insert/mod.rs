//! insert (trees/insert.xml): let go of the cable, park clear of the camera,
//! find the plug in the cloud (registered on the socket's housing), grasp its
//! overmould, turn it down above the socket, then attempts from re-sampled
//! start points.
//!
//! Checked here: the plug finder on a synthetic cloud (registration and axis);
//! that without a plug in view the tree lets go, parks, looks and fails without
//! moving on; and, against a scripted socket (`attempts::Socket`), the attempts: a
//! spiral that never finds the opening re-samples the start up to
//! `max_attempts` and fails; a plug the wrong way round stops on the key about
//! 1 mm in, withdraws, turns half a turn and goes in; a latch on the force drop
//! and the torque rise, then the push and the depth check.

mod attempts;

use cablebt_core::{Pose2D, frames};
use cablebt_hw::PointCloud;
use cablebt_hw::mock::{GripperCommand, MockRig};
use cablebt_skills::NodeStatus;
use cablebt_skills::leaves::insert::find_plug;
use nalgebra::{Point3, Vector2, Vector3};

use super::DT;
use crate::harness::{
    gripper_commands, holding_at, pose_literal, reached, run, shipped, streamed_in_board,
    tool_down_at,
};

/// Points on a grid over an axis-aligned rectangle at a height, in B.
fn patch(
    centre: Vector2<f64>,
    half: Vector2<f64>,
    z: f64,
    colour: [u8; 3],
    out: &mut Vec<(Point3<f64>, [u8; 3])>,
) {
    let step = 0.002;
    let (nx, ny) = (
        (half.x / step).floor() as i32,
        (half.y / step).floor() as i32,
    );
    for i in -nx..=nx {
        for j in -ny..=ny {
            let p = centre + Vector2::new(f64::from(i) * step, f64::from(j) * step);
            out.push((Point3::new(p.x, p.y, z), colour));
        }
    }
}

/// A board with the socket's housing at `socket` and a plug whose overmould
/// centre is at `plug` pointing along +x, all seen shifted by `error` (the
/// camera's calibration error).
fn cloud(
    socket: Vector2<f64>,
    plug: Vector2<f64>,
    error: Vector3<f64>,
) -> Vec<(Point3<f64>, [u8; 3])> {
    use cablebt_core::spec;
    let mut pts = Vec::new();
    patch(
        Vector2::new(0.3, 0.225),
        Vector2::new(0.29, 0.22),
        0.0,
        spec::board::COLOUR,
        &mut pts,
    );
    let [hx, hy] = spec::connector::HALF_EXTENTS_M;
    let mut top = Vec::new();
    patch(
        socket,
        Vector2::new(hx, hy),
        spec::connector::HEIGHT_M,
        spec::connector::COLOUR,
        &mut top,
    );
    // The opening has no top face.
    top.retain(|(p, _)| {
        (p.x - socket.x).abs() > 0.5 * spec::connector::RECEPTACLE_X_M
            || (p.y - socket.y).abs() > 0.5 * spec::connector::RECEPTACLE_Y_M
    });
    pts.extend(top);
    let [ox, oy, ol] = spec::plug::OVERMOULD_SIZE_M;
    let [sx, sy, sl] = spec::plug::SHELL_SIZE_M;
    patch(
        plug,
        Vector2::new(0.5 * ol, 0.5 * ox),
        oy,
        spec::plug::OVERMOULD_COLOUR,
        &mut pts,
    );
    patch(
        plug + Vector2::new(0.5 * (ol + sl), 0.0),
        Vector2::new(0.5 * sl, 0.5 * sx),
        0.5 * oy + 0.5 * sy,
        spec::plug::SHELL_COLOUR,
        &mut pts,
    );
    pts.into_iter().map(|(p, c)| (p + error, c)).collect()
}

#[test]
fn the_plug_finder_registers_on_the_housing_and_finds_the_axis() {
    let socket = Pose2D {
        x: 0.40,
        y: 0.20,
        yaw: 0.0,
    };
    let plug = Vector2::new(0.20, 0.30);
    let error = Vector3::new(0.004, -0.003, 0.001);
    let seen = find_plug(&cloud(Vector2::new(0.40, 0.20), plug, error), &socket).unwrap();
    let off = (seen.overmould_centre - plug).norm();
    println!(
        "overmould centre off by {:.2} mm, axis ({:.3}, {:.3}), points {:?}, shift {:?}",
        off * 1e3,
        seen.axis.x,
        seen.axis.y,
        seen.points,
        seen.shift
    );
    assert!(off < 0.001, "overmould centre {:.2} mm off", off * 1e3);
    assert!(seen.axis.x > 0.99, "axis {:?}", seen.axis);
    // Without the housing in view there is nothing to register on.
    let mut no_housing = cloud(Vector2::new(0.40, 0.20), plug, error);
    no_housing.retain(|(_, c)| *c != cablebt_core::spec::connector::COLOUR);
    assert!(find_plug(&no_housing, &socket).is_err());
}

#[test]
fn insert_lets_go_parks_looks_and_fails_without_a_plug_in_view() {
    let mock = MockRig::new();
    let start = tool_down_at(0.35, 0.20, 0.02, 0.0);
    holding_at(&mock, &start);
    mock.camera.set_cloud(PointCloud {
        stamp_s: 0.0,
        points_in_camera_m: Vec::new(),
        colours: Vec::new(),
        board_from_camera: frames::board_from_camera_nominal(),
    });
    let start = pose_literal(&start);
    let ports = [
        ("fixture", "0.40;0.20;0"),
        ("prev_fixture", "0.20;0.20;0"),
        ("next_fixture", "0.40;0.20;0"),
        ("start_pose", start.as_str()),
        ("end_pose", "{end}"),
    ];
    let (mut tree, def) = shipped(&mock, "insert", &ports);
    let (status, _) = run(&mock, &mut tree, DT, 60.0);
    assert_eq!(status, NodeStatus::Failure);
    let trace = tree.drain_trace();
    assert!(reached(
        &trace,
        &def,
        "let go of the cable",
        NodeStatus::Success
    ));
    assert!(reached(
        &trace,
        &def,
        "clear of the camera",
        NodeStatus::Success
    ));
    assert!(reached(&trace, &def, "find the plug", NodeStatus::Failure));
    assert!(!reached(
        &trace,
        &def,
        "above the plug",
        NodeStatus::Success
    ));
    // The fingers opened to let go (and never closed again).
    let g = gripper_commands(&mock);
    assert!(
        matches!(g.first(), Some(GripperCommand::MoveTo { width_m, .. }) if *width_m > 0.02),
        "{g:?}"
    );
    assert!(
        !g.iter().any(|c| matches!(c, GripperCommand::Grasp { .. })),
        "{g:?}"
    );
    // The arm ended at the park pose, high above the near edge.
    let last = streamed_in_board(&mock)
        .last()
        .map(|(_, p)| p.translation.vector);
    let last = last.unwrap_or_else(Vector3::zeros);
    println!("parked at ({:.3}, {:.3}, {:.3}) m", last.x, last.y, last.z);
    assert!(
        (last - Vector3::new(0.30, 0.01, 0.25)).norm() < 0.002,
        "{last:?}"
    );
}

/// The plug-down TCP over a socket at `socket`: T's x down, T's z (along the
/// fingers) along B's +x, the tips `height_m` up.
fn plug_down_tcp(socket: Vector2<f64>, height_m: f64) -> nalgebra::Isometry3<f64> {
    let rot = nalgebra::UnitQuaternion::from_matrix(&nalgebra::Matrix3::from_columns(&[
        -Vector3::z(),
        Vector3::y(),
        Vector3::x(),
    ]));
    nalgebra::Isometry3::from_parts(
        nalgebra::Translation3::new(socket.x, socket.y, height_m),
        rot,
    )
}

/// Leaving the released plug: with no cable in view the opened fingers only
/// lift (the plug runs between them); with the cable's arc over a finger's
/// middle (as on bench seed 1) a straight lift would meet it, and the plan
/// moves the fingers out from under it, clear of the arc and of the plug.
#[test]
fn the_escape_moves_the_fingers_out_from_under_the_cable_and_clear_of_the_plug() {
    use cablebt_core::spec;
    use cablebt_skills::leaves::insert::{EscapeSearch, plan_escape, plug_points};
    let socket = Pose2D {
        x: 0.30,
        y: 0.20,
        yaw: 0.0,
    };
    let centre = Vector2::new(socket.x, socket.y);
    let tcp = plug_down_tcp(centre, spec::connector::HEIGHT_M + 0.0105);
    let search = EscapeSearch {
        width_m: 0.03,
        max_width_m: 0.03,
        retract_m: 0.02,
        side_step_m: 0.02,
        side_max_m: 0.1,
        margin_m: 0.008,
        plug_margin_m: 0.003,
        lift_m: 0.15,
    };
    let plug = plug_points(&socket, 0.011, 0.002);
    let moved = |p: &cablebt_skills::leaves::insert::EscapePlan| {
        (p.aside.translation.vector - tcp.translation.vector).norm()
    };
    let free = plan_escape(&tcp, &[], &plug, &search);
    println!(
        "no cable: moved {:.1} mm, {} hits",
        moved(&free) * 1e3,
        free.hits
    );
    assert_eq!(free.hits, 0);
    assert!(moved(&free) < 1e-9, "{free:?}");
    // Straight up off the plug, then an arc back and over the +y finger's
    // middle (the fingers run back along -x from the tips).
    let dir = Vector2::new(-0.4, 0.9).normalize();
    let mut arc = Vec::new();
    for k in 0..12 {
        arc.push(Point3::new(
            socket.x,
            socket.y,
            0.048 + f64::from(k) * 0.002,
        ));
    }
    for k in 1..60 {
        let d = f64::from(k) * 0.002;
        let p = centre + dir * d;
        arc.push(Point3::new(p.x, p.y, 0.072 - 2.0 * (d - 0.06).max(0.0)));
    }
    let straight = EscapeSearch {
        retract_m: 0.0,
        side_max_m: 0.0,
        ..search
    };
    let stuck = plan_escape(&tcp, &arc, &plug, &straight);
    println!(
        "arc, lifting straight up: {} points within the margin",
        stuck.hits
    );
    assert!(stuck.hits > 0, "{stuck:?}");
    let out = plan_escape(&tcp, &arc, &plug, &search);
    let d = out.aside.translation.vector - tcp.translation.vector;
    println!(
        "arc: back {:.1} mm, then ({:.1}, {:.1}) mm, {} hits, {} ways tried",
        (out.back.translation.vector - tcp.translation.vector).norm() * 1e3,
        d.x * 1e3,
        d.y * 1e3,
        out.hits,
        out.tried
    );
    assert_eq!(out.hits, 0, "{out:?}");
    assert!(d.z.abs() < 1e-12 && d.xy().norm() > 0.005, "{d:?}");
}

/// The cable's departure seen in a synthetic cloud: the white points above
/// the housing on one side of the socket, the board's and the housing's
/// points ignored.
#[test]
fn the_cable_departure_is_the_mean_direction_of_the_cable_above_the_housing() {
    use cablebt_core::spec;
    use cablebt_skills::leaves::insert::cable_departure;
    let socket = Vector2::new(0.40, 0.20);
    let mut pts = cloud(socket, Vector2::new(0.20, 0.30), Vector3::zeros());
    let dir = Vector2::new(0.6, 0.8);
    for k in 1..40 {
        let d = 0.012 + f64::from(k) * 0.002;
        let p = socket + dir * d;
        pts.push((Point3::new(p.x, p.y, 0.06), spec::cable::COLOUR));
    }
    // The cable lying on the board is not the arc.
    for k in 1..40 {
        let p = socket + Vector2::new(-1.0, 0.0) * (0.012 + f64::from(k) * 0.002);
        pts.push((Point3::new(p.x, p.y, 0.002), spec::cable::COLOUR));
    }
    let (seen, n) = cable_departure(&pts, socket, 0.03, 0.01, 0.15);
    let seen = seen.unwrap_or_else(Vector2::zeros);
    println!("seen toward ({:.3}, {:.3}) from {n} points", seen.x, seen.y);
    assert_eq!(n, 39);
    assert!((seen - dir).norm() < 1e-6, "{seen:?}");
    let (none, n) = cable_departure(&pts[..pts.len() - 78], socket, 0.03, 0.01, 0.15);
    assert!(none.is_none() && n == 0);
}
