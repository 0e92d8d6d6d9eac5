//! The insert tree's attempts against a scripted socket: re-sampling up to the
//! bound, the wrong-way plug's half turn, the latch and the push.

use std::sync::Arc;

use cablebt_core::frames;
use cablebt_hw::mock::{ArmCommand, GripperCommand, MockRig};
use cablebt_hw::{Arm, ArmCall, PointCloud};
use cablebt_skills::leaves::insert::plug_in_tool;
use cablebt_skills::{NodeStatus, PortValue, Tree, TreeDef};
use nalgebra::{Isometry3, Point3, Vector2, Vector3};
use parking_lot::Mutex;

use super::cloud;
use crate::harness::{
    activations, arm_calls, count_reached, gripper_commands, holding_at, pad_from_gripper,
    pose_literal, reached, run_hooked, tcp_in_board, tool_down_at,
};
use crate::primitives::{DT, displacement};

use ArmCall::{EndForceMode, SetForceMode, Stop, StreamPose};

/// The socket the scripted world has at (0.40, 0.20), along B's x, and the
/// plug held by its overmould (the grasp's pitch and depth of the shipped
/// parameters). The plug's tip is where the TCP and [`plug_in_tool`] put it.
///
/// - Over the housing's top face the tip stops at the face; within
///   `capture_m` of `hole` (the opening's true centre, which the task does not
///   know exactly) it goes down the receptacle, to its floor if the plug is
///   the right way round, to the key 1 mm in if not. The right way round is
///   T's y against B's x when `right_when_y_against_x`, along it otherwise.
/// - The pad feels the push along the plug: 1000 N/m (the gel and the grasp)
///   per metre the tip is pressed past a stop, or, in force mode, the force
///   commanded while the tip rests on a stop and nothing while it sinks. Its
///   rate is the change between two times. The tip caught in the mouth of
///   the receptacle (the right way round) twists the pad: 0.01 N m.
/// - The mock arm is not compliant, so the test's hook is: in force mode the
///   TCP sinks below the streamed target at the compliant speed limit until
///   the tip meets a stop.
#[derive(Clone, Copy)]
struct Socket {
    hole: Vector2<f64>,
    capture_m: f64,
    right_when_y_against_x: bool,
}

const SOCKET: Vector2<f64> = Vector2::new(0.40, 0.20);
const STIFFNESS_N_PER_M: f64 = 1000.0;
/// The shipped parameters' finger opening that lets go of the plug, m.
const RELEASE_WIDTH_M: f64 = 0.03;
/// trees/params.toml's `escape_max_width_m`.
const ESCAPE_MAX_WIDTH_M: f64 = 0.1;

/// What the hook shares with the pad's script.
#[derive(Default)]
struct World {
    /// The force commanded in force mode, N.
    press_n: Option<f64>,
    /// How far the TCP has sunk below the streamed target, m.
    sunk_m: f64,
    /// The pose the hook last put the TCP at, in B.
    set: Option<Isometry3<f64>>,
    /// The streamed target it sank from, in B.
    base: Option<Isometry3<f64>>,
    /// The last reading's time, shear and rate.
    last: Option<(f64, f64, f64)>,
}

fn tip_in_tool() -> Vector3<f64> {
    let pitch = 0.17;
    let depth = 0.0015;
    plug_in_tool(pitch, depth).1
}

impl Socket {
    fn right_way(&self, tcp: &Isometry3<f64>) -> bool {
        let y_along_x = (tcp.rotation * Vector3::y()).x > 0.0;
        y_along_x != self.right_when_y_against_x
    }

    fn in_hole(&self, tip: &Point3<f64>) -> bool {
        (tip.xy().coords - self.hole).norm() < self.capture_m
    }

    /// The height the tip stops at, or `None` off the housing.
    fn stop_z(&self, tcp: &Isometry3<f64>) -> Option<f64> {
        use cablebt_core::spec::connector::{
            HALF_EXTENTS_M, HEIGHT_M, RECEPTACLE_DEPTH_M, TONGUE_TOP_BELOW_FACE_M,
        };
        let tip = tcp * Point3::from(tip_in_tool());
        let d = tip.xy().coords - SOCKET;
        if self.in_hole(&tip) {
            Some(if self.right_way(tcp) {
                HEIGHT_M - RECEPTACLE_DEPTH_M
            } else {
                HEIGHT_M - TONGUE_TOP_BELOW_FACE_M
            })
        } else if d.x.abs() < HALF_EXTENTS_M[0] && d.y.abs() < HALF_EXTENTS_M[1] {
            Some(HEIGHT_M)
        } else {
            None
        }
    }

    /// Scripts the pad and returns the hook that makes force mode compliant.
    fn script(self, mock: &MockRig) -> impl FnMut(&MockRig, f64) + use<> {
        let world = Arc::new(Mutex::new(World::default()));
        let w = world.clone();
        mock.touch.script_fn(move |t, arm, g| {
            let mut s = pad_from_gripper(g);
            let tcp = tcp_in_board(arm);
            let tip = tcp * Point3::from(tip_in_tool());
            let mut w = w.lock();
            let pressed = self.stop_z(&tcp).map_or(0.0, |z| (z - tip.z).max(0.0));
            let shear = match w.press_n {
                Some(f)
                    if pressed > 1e-7 || self.stop_z(&tcp).is_some_and(|z| tip.z <= z + 1e-7) =>
                {
                    f.max(STIFFNESS_N_PER_M * pressed)
                }
                Some(_) => 0.0,
                None => STIFFNESS_N_PER_M * pressed,
            };
            let shear = shear.min(5.0);
            let rate = match w.last {
                Some((t0, _, r)) if (t - t0).abs() < 1e-9 => r,
                Some((t0, s0, _)) => (shear - s0) / (t - t0),
                None => 0.0,
            };
            w.last = Some((t, shear, rate));
            if s.contact {
                s.shear_n.x = shear;
                s.shear_rate_n_per_s = rate;
                if self.in_hole(&tip)
                    && self.right_way(&tcp)
                    && tip.z < cablebt_core::spec::connector::HEIGHT_M
                {
                    s.torque_nm = 0.01;
                }
            }
            s
        });
        move |mock: &MockRig, _t| {
            let mut w = world.lock();
            let Some(fm) = mock.arm.force_mode() else {
                w.press_n = None;
                w.sunk_m = 0.0;
                w.set = None;
                w.base = None;
                return;
            };
            w.press_n = Some(-fm.wrench_in_task.force_n.z);
            let Ok(state) = mock.arm.state() else { return };
            let measured = tcp_in_board(&state);
            // Unchanged since the hook put it there: nothing new was streamed
            // (or the same pose again), so the TCP sinks on from the same target.
            let target = match (w.set, w.base) {
                (Some(set), Some(base)) if set == measured => base,
                _ => measured,
            };
            w.base = Some(target);
            let tip = target * Point3::from(tip_in_tool());
            let room = self
                .stop_z(&target)
                .map_or(f64::INFINITY, |z| (tip.z - z).max(0.0));
            w.sunk_m = (w.sunk_m + fm.compliant_speed_limit.linear_m_per_s.z * DT).min(room);
            let mut at = target;
            at.translation.z -= w.sunk_m;
            w.set = Some(at);
            mock.arm.teleport(frames::base_from_board() * at);
        }
    }
}

/// The socket's housing and a plug at (0.30, 0.30) along +x in the camera's cloud.
fn board_in_view(mock: &MockRig) {
    let board_from_camera = frames::board_from_camera_nominal();
    let pts = cloud(SOCKET, Vector2::new(0.30, 0.30), Vector3::zeros());
    let camera_from_board = board_from_camera.inverse();
    mock.camera.set_cloud(PointCloud {
        stamp_s: 0.0,
        points_in_camera_m: pts
            .iter()
            .map(|(p, _)| (camera_from_board * p).cast::<f32>())
            .collect(),
        colours: pts.iter().map(|(_, c)| *c).collect(),
        board_from_camera,
    });
}

/// The shipped insert tree with the shipped parameter file's `[insert]`, and
/// `ports`, through the speed and workspace limits of `mock`.
fn shipped_with_params(mock: &MockRig, ports: &[(&str, &str)]) -> (Tree, TreeDef) {
    use cablebt_skills::{NodeLibrary, ParamSet, TreeLibrary, TreeParams};
    let nodes = NodeLibrary::standard();
    let params = TreeParams::builtin().unwrap_or_else(|e| panic!("{e}"));
    let trees = TreeLibrary::builtin(&nodes)
        .unwrap_or_else(|e| panic!("{e}"))
        .with_params(&params, ParamSet::Tactile)
        .unwrap_or_else(|e| panic!("{e}"));
    let def = trees
        .instantiate("insert", ports)
        .unwrap_or_else(|e| panic!("{e}"));
    let tree = Tree::new(&def, &nodes, cablebt_hw::limits::limit_rig(mock.rig()))
        .unwrap_or_else(|e| panic!("{e}"));
    (tree, def)
}

/// Runs the shipped insert tree against `socket`, from the held start.
fn insert_into(socket: Socket, extra: &[(&str, &str)]) -> (MockRig, Tree, TreeDef, NodeStatus) {
    let mock = MockRig::new();
    let start = tool_down_at(0.35, 0.20, 0.02, 0.0);
    holding_at(&mock, &start);
    mock.gripper
        .set_part(Some(cablebt_core::spec::plug::OVERMOULD_SIZE_M[0]));
    board_in_view(&mock);
    let hook = socket.script(&mock);
    let start = pose_literal(&start);
    let mut ports = vec![
        ("fixture", "0.40;0.20;0"),
        ("prev_fixture", "0.20;0.20;0"),
        ("next_fixture", "0.40;0.20;0"),
        ("start_pose", start.as_str()),
        ("end_pose", "{end}"),
    ];
    ports.extend_from_slice(extra);
    let (mut tree, def) = shipped_with_params(&mock, &ports);
    let (status, t) = run_hooked(&mock, &mut tree, DT, 200.0, hook);
    println!("{status:?} after {t:.1} s: {:?}", tree.failure_reason());
    if std::env::var("INSERT_TRACE").is_ok() {
        for e in crate::harness::named_trace(&tree.drain_trace(), &def) {
            println!("{e:?}");
        }
    }
    (mock, tree, def, status)
}

/// The harness's `assert_within_speed_limits` for the position moves: the targets
/// streamed in force mode leave out the compliant axis (the TCP sank below
/// them), so a move that starts where the TCP sank to is not a jump.
fn assert_position_moves_within_limits(mock: &MockRig) {
    let board_from_base = cablebt_skills::geometry::board_from_base();
    let mut in_force = false;
    let mut prev: Option<(f64, Isometry3<f64>, bool)> = None;
    let (mut lin, mut ang) = (0.0f64, 0.0f64);
    for c in mock.arm.commands() {
        match c.command {
            ArmCommand::SetForceMode(_) => in_force = true,
            ArmCommand::EndForceMode | ArmCommand::Stop => in_force = false,
            ArmCommand::StreamPose(p) => {
                let p = board_from_base * p;
                if let Some((t0, p0, f0)) = prev
                    && !f0
                    && !in_force
                {
                    let dt = c.t_s - t0;
                    assert!(dt > 0.0, "two targets streamed at the same time {}", c.t_s);
                    lin = lin.max((p.translation.vector - p0.translation.vector).norm() / dt);
                    ang = ang.max(p0.rotation.angle_to(&p.rotation) / dt);
                }
                prev = Some((c.t_s, p, in_force));
            }
            ArmCommand::ResetProtectiveStop => {}
        }
    }
    println!("fastest position move {lin:.3} m/s, {ang:.3} rad/s");
    assert!(
        lin <= cablebt_core::spec::arm::MAX_LINEAR_SPEED_M_PER_S * (1.0 + 1e-9),
        "{lin} m/s"
    );
    assert!(
        ang <= cablebt_core::spec::arm::MAX_ANGULAR_SPEED_RAD_PER_S * (1.0 + 1e-9),
        "{ang} rad/s"
    );
}

/// The force modes commanded, in order: (downward force, selection).
fn force_modes(mock: &MockRig) -> Vec<(f64, [bool; 6])> {
    mock.arm
        .commands()
        .iter()
        .filter_map(|c| match c.command {
            ArmCommand::SetForceMode(f) => Some((-f.wrench_in_task.force_n.z, f.selection)),
            _ => None,
        })
        .collect()
}

/// Where each activation of "to the start point" ended: the start commanded.
fn starts(
    mock: &MockRig,
    trace: &[cablebt_skills::TraceEvent],
    def: &TreeDef,
) -> Vec<Isometry3<f64>> {
    activations(mock, trace, def, "to the start point")
        .iter()
        .filter_map(|a| a.last().copied())
        .collect()
}

/// The plug's tip, in B, for a TCP pose.
fn tip_of(p: &Isometry3<f64>) -> Vector3<f64> {
    (p * Point3::from(tip_in_tool())).coords
}

/// Whether `p` has the plug's tip `hover_m` over the socket's opening.
fn tip_over_socket(p: &Isometry3<f64>) {
    let tip = tip_of(p);
    let want = Vector3::new(
        SOCKET.x,
        SOCKET.y,
        cablebt_core::spec::connector::HEIGHT_M + 0.02,
    );
    assert!((tip - want).norm() < 1e-9, "tip at {tip:?}, not {want:?}");
}

/// The opening 6 mm off the task's pose: no spiral from any start within
/// 1.5 mm of it comes near. Four attempts, each from a distinct start within
/// the re-sampling radius of the centre (the first the centre itself), each
/// retreating, then Failure with the count.
#[test]
fn insert_resamples_the_start_up_to_max_attempts_then_fails() {
    let socket = Socket {
        hole: SOCKET + Vector2::new(0.006, 0.0),
        capture_m: 0.0003,
        right_when_y_against_x: false,
    };
    let (mock, mut tree, def, status) = insert_into(socket, &[]);
    assert_eq!(status, NodeStatus::Failure);
    let reason = tree.failure_reason().unwrap_or_default();
    assert!(
        reason.contains("attempts, re-sampling the start")
            && reason.contains("gave up after 6 attempts"),
        "{reason}"
    );
    let trace = tree.drain_trace();
    assert_eq!(
        count_reached(&trace, &def, "retreat", NodeStatus::Success),
        6
    );
    // Each unfound opening is pressed x/y-compliant before the depth check.
    assert_eq!(
        count_reached(&trace, &def, "ease into the opening", NodeStatus::Success),
        6
    );
    assert!(!reached(&trace, &def, "withdraw", NodeStatus::Success));
    let starts = starts(&mock, &trace, &def);
    assert_eq!(starts.len(), 6, "{starts:?}");
    // The first start is the centre itself: the plug's tip 2 cm over the
    // opening's nominal centre, pointing down.
    let above = starts[0];
    tip_over_socket(&above);
    let axis = above.rotation * plug_in_tool(0.17, 0.0015).0;
    assert!(axis.z < -1.0 + 1e-9, "the plug points down: {axis:?}");
    let offsets: Vec<Vector2<f64>> = starts
        .iter()
        .map(|p| (p.translation.vector - above.translation.vector).xy())
        .collect();
    for (i, o) in offsets.iter().enumerate() {
        println!("start {i}: offset ({:.2}, {:.2}) mm", o.x * 1e3, o.y * 1e3);
        assert!(
            o.norm() <= 0.0015 + 1e-9,
            "start {i} {:.2} mm off",
            o.norm() * 1e3
        );
        assert!(
            (starts[i].translation.z - above.translation.z).abs() < 1e-9
                && starts[i].rotation.angle_to(&above.rotation) < 1e-9,
            "the start is the plug above the socket, moved in the plane"
        );
    }
    assert!(offsets[0].norm() < 1e-9, "the centre first");
    for i in 0..6 {
        for j in i + 1..6 {
            assert!(
                (offsets[i] - offsets[j]).norm() > 1e-5,
                "starts {i} and {j} coincide"
            );
        }
    }
    // The tip first touched the housing's top face beside the opening and
    // rested on it (the face's height in the tool), then each attempt descended onto the housing
    // and explored (2 N down, z compliant), then eased (2 N down, x and y
    // compliant with no force), all in force mode.
    let modes = force_modes(&mock);
    println!("force modes {modes:?}");
    assert_eq!(modes.len(), 2 + 6 * 3, "{modes:?}");
    assert!(reached(
        &trace,
        &def,
        "the tip on the top face",
        NodeStatus::Success
    ));
    let z_only = [false, false, true, false, false, false];
    let xyz = [true, true, true, false, false, false];
    for (i, (f, sel)) in modes.iter().enumerate() {
        let eased = i >= 2 && (i - 2) % 3 == 2;
        assert!(
            (*f - 2.0).abs() < 1e-9 && *sel == if eased { xyz } else { z_only },
            "mode {i}: {modes:?}"
        );
    }
    // 12 s at 4 mm/s on a 0.5 mm pitch reaches 2.76 mm of the 3 mm allowed.
    for s in activations(&mock, &trace, &def, "spiral keeping the normal force") {
        let c = s[0].translation.vector;
        let r = s
            .iter()
            .map(|p| (p.translation.vector - c).xy().norm())
            .fold(0.0, f64::max);
        assert!(
            r > 0.0025 && r <= 0.003 + 1e-9,
            "spiral out to {:.2} mm",
            r * 1e3
        );
    }
    // The plug is still held: the fingers never opened after the grasp.
    let g = gripper_commands(&mock);
    let grasp = g
        .iter()
        .position(|c| matches!(c, GripperCommand::Grasp { .. }));
    assert!(grasp.is_some_and(|i| i == g.len() - 1), "{g:?}");
    assert_position_moves_within_limits(&mock);
}

/// The plug the wrong way round: the tip stops on the key 1 mm into the
/// opening; the attempt withdraws, the plug turns half a turn about its axis
/// (the TCP's yaw by pi about the tip), and the next attempt goes in.
#[test]
fn insert_turns_a_wrong_way_plug_half_a_turn_and_tries_again() {
    let socket = Socket {
        hole: SOCKET,
        capture_m: 0.005,
        right_when_y_against_x: true,
    };
    let (mock, mut tree, def, status) = insert_into(socket, &[]);
    assert_eq!(status, NodeStatus::Success, "{:?}", tree.failure_reason());
    let trace = tree.drain_trace();
    // Stopped between 0.5 and 2.5 mm below the top face the tip touched.
    assert!(reached(&trace, &def, "in the opening", NodeStatus::Success));
    assert!(reached(
        &trace,
        &def,
        "no deeper than the key",
        NodeStatus::Failure
    ));
    assert_eq!(
        count_reached(&trace, &def, "withdraw", NodeStatus::Success),
        1
    );
    assert_eq!(
        count_reached(
            &trace,
            &def,
            "turn the plug half a turn",
            NodeStatus::Success
        ),
        1
    );
    assert!(!reached(&trace, &def, "retreat", NodeStatus::Success));
    let starts = starts(&mock, &trace, &def);
    assert_eq!(starts.len(), 2, "{starts:?}");
    let turn = starts[0].rotation.rotation_to(&starts[1].rotation);
    let axis = turn
        .axis()
        .map(|a| a.into_inner())
        .unwrap_or_else(Vector3::zeros);
    println!(
        "turned {:.4} rad about ({:.3}, {:.3}, {:.3})",
        turn.angle(),
        axis.x,
        axis.y,
        axis.z
    );
    assert!((turn.angle() - std::f64::consts::PI).abs() < 1e-6);
    assert!(axis.z.abs() > 1.0 - 1e-6, "about the vertical");
    let yaw = |p: &Isometry3<f64>| {
        let y = p.rotation * Vector3::y();
        y.y.atan2(y.x)
    };
    let dyaw = (yaw(&starts[1]) - yaw(&starts[0])).rem_euclid(2.0 * std::f64::consts::PI);
    assert!(
        (dyaw - std::f64::consts::PI).abs() < 1e-6,
        "yaw changed by {dyaw}"
    );
    // About the tip: the tip's start is the same (within the re-sampling).
    let tip = |p: &Isometry3<f64>| (p * Point3::from(tip_in_tool())).coords;
    let moved = (tip(&starts[1]) - tip(&starts[0])).norm();
    assert!(
        moved <= 0.0015 + 1e-9,
        "the tip moved {:.2} mm",
        moved * 1e3
    );
    // The withdraw rose straight up before the turn.
    let w = &activations(&mock, &trace, &def, "withdraw")[0];
    let d = displacement(w);
    assert!(d.z > 0.03 && d.xy().norm() < 1e-9, "{d:?}");
    assert!(reached(&trace, &def, "in deep enough", NodeStatus::Success));
    assert_position_moves_within_limits(&mock);
}

/// The opening 1.2 mm off the task's pose: the tip lands on the top face;
/// the spiral under force control brings it over the opening, the force along
/// the plug drops with a twist, the push takes it down the receptacle and the
/// depth check passes; the fingers let go.
#[test]
fn insert_latches_the_force_drop_and_torque_then_pushes_in() {
    let socket = Socket {
        hole: SOCKET + Vector2::new(0.0, 0.0012),
        capture_m: 0.00035,
        right_when_y_against_x: false,
    };
    let (mock, mut tree, def, status) = insert_into(socket, &[]);
    assert_eq!(status, NodeStatus::Success, "{:?}", tree.failure_reason());
    let trace = tree.drain_trace();
    assert_eq!(starts(&mock, &trace, &def).len(), 1, "one attempt");
    assert!(reached(
        &trace,
        &def,
        "went straight in",
        NodeStatus::Failure
    ));
    // The drop and the torque are felt as the tip falls in; the latch also
    // wants the 0.2 mm dip, which this socket (no GelSight latency: the drop
    // shows before the tool has sunk) gives only after the drop has passed,
    // so here the sinking ends the exploration. On the simulated cell the
    // drop arrives 75 ms late, after the dip.
    assert!(reached(
        &trace,
        &def,
        "sudden force drop",
        NodeStatus::Success
    ));
    assert!(reached(&trace, &def, "strong torque", NodeStatus::Success));
    assert!(
        reached(&trace, &def, "fell in", NodeStatus::Success)
            || reached(&trace, &def, "sank into the opening", NodeStatus::Success)
    );
    assert!(reached(&trace, &def, "deep enough", NodeStatus::Success));
    // Commands to the arm: position moves, the touch on the top face and the
    // rest on it (2 N down, z compliant), the descent and the spiral in force mode (2 N),
    // halted by the latch, the push (5 N, x and y compliant with no force),
    // halted once deep enough, the plug
    // settling between the walls (1 N down, x and y compliant with no force),
    // then position moves: the ease off, out from under the cable, up.
    let modes = force_modes(&mock);
    println!("force modes {modes:?}");
    let z_only = [false, false, true, false, false, false];
    let xyz = [true, true, true, false, false, false];
    assert_eq!(
        modes,
        vec![
            (2.0, z_only),
            (2.0, z_only),
            (2.0, z_only),
            (2.0, z_only),
            (5.0, xyz),
            (1.0, xyz)
        ]
    );
    let calls = arm_calls(&mock);
    println!("arm calls {calls:?}");
    let firsts: Vec<usize> = calls
        .iter()
        .enumerate()
        .filter(|(_, c)| **c == SetForceMode)
        .map(|(i, _)| i)
        .collect();
    let from = firsts.get(2).copied().unwrap_or(0);
    assert_eq!(
        &calls[from..],
        &[
            SetForceMode,
            StreamPose,
            EndForceMode,
            Stop,
            SetForceMode,
            StreamPose,
            EndForceMode,
            Stop,
            SetForceMode,
            StreamPose,
            EndForceMode,
            Stop,
            SetForceMode,
            StreamPose,
            EndForceMode,
            StreamPose
        ]
    );
    let spiral = &activations(&mock, &trace, &def, "spiral keeping the normal force")[0];
    let c = spiral[0].translation.vector;
    let r = spiral
        .last()
        .map_or(0.0, |p| (p.translation.vector - c).xy().norm());
    println!("latched at {:.2} mm out", r * 1e3);
    assert!((r - 0.0012).abs() < 0.0004, "latched {:.2} mm out", r * 1e3);
    let push = &activations(&mock, &trace, &def, "push")[0];
    assert!(
        push.iter()
            .all(|p| (p.translation.vector - push[0].translation.vector).norm() < 1e-12),
        "the push holds the place it fell in"
    );
    // Commands to the gripper: let go of the cable, grasp the overmould,
    // loosen to the gripper's least force, let go of the plug wide.
    let g = gripper_commands(&mock);
    println!("gripper {g:?}");
    assert!(
        matches!(g.first(), Some(GripperCommand::MoveTo { width_m, .. }) if (*width_m - 0.03).abs() < 1e-9)
    );
    let grasps: Vec<f64> = g
        .iter()
        .filter_map(|c| match c {
            GripperCommand::Grasp { force_n, .. } => Some(*force_n),
            _ => None,
        })
        .collect();
    assert_eq!(grasps, vec![30.0, 5.0], "{g:?}");
    // Let go of the plug a little; the camera sees nothing of the cable near
    // the plug (none in this cloud), so it is taken as hidden behind the
    // gripper and the fingers open wide for it to run between them.
    let widths: Vec<f64> =
        g.iter()
            .filter_map(|c| match c {
                GripperCommand::MoveTo { width_m, .. }
                | GripperCommand::Release { width_m, .. } => Some(*width_m),
                _ => None,
            })
            .collect();
    assert_eq!(widths.len(), 3, "{g:?}");
    assert!((widths[1] - RELEASE_WIDTH_M).abs() < 1e-9, "{g:?}");
    assert!((widths[2] - ESCAPE_MAX_WIDTH_M).abs() < 1e-9, "{g:?}");
    // The tip was down the receptacle when the fingers let go (the TCP eased
    // off by 0.2 mm); with the fingers wide no move along or across them;
    // then up.
    let eased = activations(&mock, &trace, &def, "ease off the push")[0]
        .last()
        .copied()
        .unwrap_or_else(Isometry3::identity);
    let below_face =
        cablebt_core::spec::connector::HEIGHT_M - (eased * Point3::from(tip_in_tool())).z;
    println!("tip {:.2} mm down the receptacle", below_face * 1e3);
    assert!(
        below_face > 0.0105 && below_face <= cablebt_core::spec::connector::RECEPTACLE_DEPTH_M,
        "tip {:.2} mm in",
        below_face * 1e3
    );
    assert!(reached(
        &trace,
        &def,
        "look for the cable",
        NodeStatus::Success
    ));
    let Some(PortValue::Pose3(end)) = tree.blackboard("end") else {
        panic!("no end pose")
    };
    let d = end.translation.vector - eased.translation.vector;
    println!(
        "ended ({:.1}, {:.1}, {:.1}) mm from the release",
        d.x * 1e3,
        d.y * 1e3,
        d.z * 1e3
    );
    assert!(d.xy().norm() < 1e-3 && d.z > 0.045, "{d:?}");
    assert_position_moves_within_limits(&mock);
}
