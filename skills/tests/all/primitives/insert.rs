//! insert: follow to the connector, grasp, above the socket; attempts from a
//! start point re-sampled near the socket (the centre first): down until a force
//! along the cable, rotary exploration under force control until the force drops
//! with a strong torque (the plug fell in), push; a failed attempt retreats, and
//! after `max_attempts` the insertion fails.

use cablebt_hw::mock::{ArmCommand, GripperCommand, MockRig};
use cablebt_hw::{ArmCall, ArmMode, GripperCall};
use cablebt_skills::{NodeStatus, Tree, TreeDef};
use nalgebra::{Isometry3, Vector2};
use parking_lot::Mutex;

use super::{Cable, DT, displacement};
use crate::harness::{
    activations, assert_within_speed_limits, count_reached, holding_at, pose_literal, reached, run,
    shipped, streamed_in_board, tcp_in_board, times_reached, tool_down_at,
};

use ArmCall::{EndForceMode, SetForceMode, Stop, StreamPose};

/// How the socket at (0.45, 0.20) answers.
#[derive(Clone, Copy)]
struct Socket {
    /// The rotary exploration number this many (1-based) lets the plug fall in.
    falls_in_on: Option<u32>,
    /// The cable's own tension behind the grasp is felt at the socket too.
    standing_tension_n: f64,
}

/// The cable from (0.30, 0.20) held at (0.35, 0.20, 2 cm). Within 1 cm of the
/// socket below 4.5 cm the plug touches the housing (1 N along the cable); on
/// the exploration `falls_in_on`, 0.3 s in, the force drops and a torque holds it.
fn insert(socket: Socket, extra: &[(&str, &str)]) -> (MockRig, Tree, TreeDef, NodeStatus) {
    let mock = MockRig::new();
    let start = tool_down_at(0.35, 0.20, 0.02, 0.0);
    holding_at(&mock, &start);
    let cable = Cable::from(Vector2::new(0.30, 0.20));
    let entries = Mutex::new((false, 0u32, 0.0f64));
    cable.script(&mock, move |t, arm, _, st| {
        let p = tcp_in_board(arm).translation.vector;
        if p.x > 0.42 {
            // Past the follow: the scripted cable's pull is not felt (unless asked).
            st.shear_n.x = if st.contact {
                socket.standing_tension_n
            } else {
                0.0
            };
        }
        let near = (p.xy() - Vector2::new(0.45, 0.20)).norm() < 0.01;
        if near && p.z < 0.045 {
            st.shear_n.x += 1.0;
        }
        let mut e = entries.lock();
        if arm.mode == ArmMode::ForceMode {
            if !e.0 {
                *e = (true, e.1 + 1, t);
            }
        } else {
            e.0 = false;
        }
        if e.0 && socket.falls_in_on.is_some_and(|n| e.1 >= n) && t - e.2 > 0.3 {
            st.shear_rate_n_per_s = -10.0;
            st.torque_nm = 0.006;
        }
    });
    let start = pose_literal(&start);
    let mut ports = vec![
        ("fixture", "0.45;0.20;0"),
        ("prev_fixture", "0.30;0.20;0"),
        ("next_fixture", "0.45;0.20;0"),
        ("start_pose", start.as_str()),
        ("end_pose", "{end}"),
    ];
    ports.extend_from_slice(extra);
    if !extra.iter().any(|(k, _)| *k == "explore_s") {
        ports.push(("explore_s", "1.0"));
    }
    let (mut tree, def) = shipped(&mock, "insert", &ports);
    let (status, _) = run(&mock, &mut tree, DT, 60.0);
    (mock, tree, def, status)
}

const SECOND_TIME: Socket = Socket {
    falls_in_on: Some(2),
    standing_tension_n: 0.0,
};

fn arm_calls_from(mock: &MockRig, t_s: f64) -> Vec<ArmCall> {
    let mut out: Vec<ArmCall> = Vec::new();
    for c in mock.arm.commands().iter().filter(|c| c.t_s >= t_s) {
        if out.last() != Some(&c.command.call()) {
            out.push(c.command.call());
        }
    }
    out
}

/// Each attempt's start point (the end of "to the start point").
fn starts(mock: &MockRig, tree: &mut Tree, def: &TreeDef) -> Vec<Isometry3<f64>> {
    activations(mock, &tree.drain_trace(), def, "to the start point")
        .iter()
        .map(|a| *a.last().unwrap())
        .collect()
}

#[test]
fn insert_explores_under_force_retreats_resamples_and_pushes_in() {
    let (mock, mut tree, def, status) = insert(SECOND_TIME, &[]);
    assert_eq!(status, NodeStatus::Success, "{:?}", tree.failure_reason());
    let trace = tree.drain_trace();
    assert!(reached(&trace, &def, "follow to", NodeStatus::Success));
    let t0 = times_reached(
        &trace,
        &def,
        "grasp near the connector",
        NodeStatus::Success,
    )[0];
    assert_eq!(
        arm_calls_from(&mock, t0),
        vec![
            StreamPose, // above the socket, the start point, down
            Stop,       // contact
            SetForceMode,
            StreamPose,
            EndForceMode, // attempt 1: explored to the end
            StreamPose,   // retreat; attempt 2: the start point, down
            Stop,
            SetForceMode,
            StreamPose,
            EndForceMode,
            Stop,       // the exploration halted: it fell in
            StreamPose, // push
        ]
    );
    let force = mock
        .arm
        .commands()
        .into_iter()
        .find_map(|c| match c.command {
            ArmCommand::SetForceMode(f) => Some(f),
            _ => None,
        })
        .unwrap();
    assert_eq!(
        force.selection,
        [false, false, true, false, false, false],
        "compliant along the normal only"
    );
    assert!(
        (force.wrench_in_task.force_n.z + 2.0).abs() < 1e-12,
        "presses down with 2 N"
    );
    let after: Vec<GripperCall> = mock
        .gripper
        .commands()
        .iter()
        .filter(|c| c.t_s >= t0)
        .map(|c| c.command.call())
        .collect();
    assert_eq!(
        after,
        vec![GripperCall::Release, GripperCall::Stop],
        "let go of the plug once in"
    );
    let retreat = &activations(&mock, &trace, &def, "retreat")[0];
    let up = displacement(retreat);
    assert!(
        (up.z - 0.01).abs() < 1e-4 && up.xy().norm() < 1e-9,
        "retreated {up}"
    );
    let push = &activations(&mock, &trace, &def, "push down")[0];
    let depth = -displacement(push).z;
    assert!((depth - 0.008).abs() < 1e-4, "pushed {depth} m");
    assert!(reached(&trace, &def, "fell in", NodeStatus::Success));
    assert!(
        reached(
            &trace,
            &def,
            "rotate keeping the normal force",
            NodeStatus::Idle
        ),
        "exploration halted when the plug fell in"
    );
    let firsts = activations(&mock, &trace, &def, "to the start point");
    let first = firsts[0].last().unwrap();
    let second = firsts[1].last().unwrap();
    assert!(
        (first.translation.vector.xy() - Vector2::new(0.45, 0.20)).norm() < 1e-9,
        "the first attempt starts at the socket's centre"
    );
    let offset = (second.translation.vector.xy() - Vector2::new(0.45, 0.20)).norm();
    assert!(
        offset > 1e-6 && offset <= 0.003 + 1e-12,
        "re-sampled {offset} m from the socket centre"
    );
    assert_within_speed_limits(&mock);
}

#[test]
fn insert_resampling_is_deterministic_for_a_seed() {
    let (a, mut ta, da, _) = insert(SECOND_TIME, &[("seed", "0")]);
    let (b, ..) = insert(SECOND_TIME, &[("seed", "0")]);
    let (c, mut tc, dc, _) = insert(SECOND_TIME, &[("seed", "7")]);
    assert_eq!(
        streamed_in_board(&a),
        streamed_in_board(&b),
        "same seed, same run"
    );
    let sa = starts(&a, &mut ta, &da);
    let sc = starts(&c, &mut tc, &dc);
    assert!(
        (sa[1].translation.vector - sc[1].translation.vector).norm() > 1e-6,
        "another seed re-samples elsewhere"
    );
}

/// The plug never falls in: every exploration runs out, retreats and the start
/// is re-sampled, up to `max_attempts`; then the insertion fails, still holding.
#[test]
fn insert_failed_exploration_resamples_up_to_the_bound_then_fails() {
    let never = Socket {
        falls_in_on: None,
        standing_tension_n: 0.0,
    };
    let (mock, mut tree, def, status) =
        insert(never, &[("explore_s", "0.5"), ("max_attempts", "3")]);
    assert_eq!(status, NodeStatus::Failure);
    let reason = tree.failure_reason().unwrap();
    assert!(
        reason.starts_with("RetryUntilSuccessful \"attempts, re-sampling the start\""),
        "{reason}"
    );
    assert!(reason.contains("gave up after 3 attempts"), "{reason}");
    let entries = mock
        .arm
        .commands()
        .iter()
        .filter(|c| c.command.call() == SetForceMode)
        .count();
    assert_eq!(entries, 3, "one exploration an attempt");
    let trace = tree.drain_trace();
    assert_eq!(
        count_reached(&trace, &def, "retreat", NodeStatus::Success),
        3
    );
    assert_eq!(
        count_reached(&trace, &def, "push down", NodeStatus::Running),
        0
    );
    let pts: Vec<Vector2<f64>> = activations(&mock, &trace, &def, "to the start point")
        .iter()
        .map(|a| a.last().unwrap().translation.vector.xy() - Vector2::new(0.45, 0.20))
        .collect();
    assert_eq!(pts.len(), 3);
    assert!(pts[0].norm() < 1e-9, "the centre first");
    assert!(
        pts[1..]
            .iter()
            .all(|o| o.norm() > 1e-6 && o.norm() <= 0.003 + 1e-12),
        "then within 3 mm: {pts:?}"
    );
    assert!((pts[1] - pts[2]).norm() > 1e-6, "each attempt elsewhere");
    // Each exploration pressed and spiralled within 2 mm of its start.
    for (i, e) in activations(&mock, &trace, &def, "rotate keeping the normal force")
        .iter()
        .enumerate()
    {
        let c = e[0].translation.vector.xy();
        assert!(
            e.iter()
                .all(|p| (p.translation.vector.xy() - c).norm() <= 0.004 + 1e-9),
            "exploration {i} strayed"
        );
    }
    let t0 = times_reached(
        &trace,
        &def,
        "grasp near the connector",
        NodeStatus::Success,
    )[0];
    assert!(
        !mock
            .gripper
            .commands()
            .iter()
            .any(|c| c.t_s >= t0 && matches!(c.command, GripperCommand::Release { .. })),
        "the plug is not let go"
    );
}

/// The cable behind the grasp pulls with 0.6 N the whole time (more than the
/// 0.5 N contact threshold): contact must be the housing's force on top of it
/// (`ReadTension` before the descent, `offset_n` on the condition), not the
/// standing tension. Today the descent stops at once, 1.5 cm above the housing.
#[test]
#[ignore = "not yet in the tree: insert does not tare the standing tension before looking for contact"]
fn insert_finds_contact_above_the_standing_tension() {
    let socket = Socket {
        falls_in_on: Some(1),
        standing_tension_n: 0.6,
    };
    let (mock, mut tree, def, status) = insert(socket, &[]);
    assert_eq!(status, NodeStatus::Success, "{:?}", tree.failure_reason());
    let trace = tree.drain_trace();
    let t = times_reached(&trace, &def, "force along the cable", NodeStatus::Success)[0];
    let z = streamed_in_board(&mock)
        .into_iter()
        .rfind(|(ts, _)| *ts < t)
        .map(|(_, p)| p.translation.z)
        .unwrap();
    assert!((0.0445..0.045).contains(&z), "contact found at {z} m");
}

/// The issue: "the plug is keyed and lies either face up: a hard stop about
/// 1 mm in means it is the wrong way round, so withdraw, turn it 180° and try
/// again". Here the first entry stops hard 1 mm in; the second, turned half a
/// turn, goes in. Today the push just runs into the stop.
#[test]
#[ignore = "not yet in the tree: no wrong-way detection or 180° flip"]
fn insert_flips_a_wrong_way_plug_and_tries_again() {
    let mock = MockRig::new();
    let start = tool_down_at(0.35, 0.20, 0.02, 0.0);
    holding_at(&mock, &start);
    let cable = Cable::from(Vector2::new(0.30, 0.20));
    let state = Mutex::new((0u32, false, 0.0f64, f64::NAN));
    cable.script(&mock, move |t, arm, _, st| {
        let tcp = tcp_in_board(arm);
        let p = tcp.translation.vector;
        if p.x > 0.42 {
            st.shear_n.x = 0.0;
        }
        if (p.xy() - Vector2::new(0.45, 0.20)).norm() < 0.01 && p.z < 0.045 {
            st.shear_n.x += 1.0;
        }
        let mut s = state.lock();
        if arm.mode == ArmMode::ForceMode {
            if !s.1 {
                *s = (s.0 + 1, true, t, s.3);
            }
        } else if s.1 {
            s.1 = false;
            s.3 = p.z; // where the plug fell in
        }
        if s.1 && t - s.2 > 0.3 {
            st.shear_rate_n_per_s = -10.0;
            st.torque_nm = 0.006;
        }
        // Wrong way round on the first entry: a hard stop 1 mm below where it fell in.
        let yaw = cablebt_skills::geometry::heading_of(&tcp);
        if s.0 == 1 && !s.1 && p.z < s.3 - 0.001 && yaw.abs() < 1.0 {
            st.shear_n.x += 5.0;
        }
    });
    let (mut tree, _) = shipped(
        &mock,
        "insert",
        &[
            ("fixture", "0.45;0.20;0"),
            ("prev_fixture", "0.30;0.20;0"),
            ("next_fixture", "0.45;0.20;0"),
            ("start_pose", &pose_literal(&start)),
            ("end_pose", "{end}"),
            ("explore_s", "1.0"),
        ],
    );
    let (status, _) = run(&mock, &mut tree, DT, 60.0);
    assert_eq!(status, NodeStatus::Success, "{:?}", tree.failure_reason());
    let flipped = streamed_in_board(&mock)
        .iter()
        .any(|(_, p)| cablebt_skills::geometry::heading_of(p).abs() > std::f64::consts::PI - 0.2);
    assert!(flipped, "the plug was turned half a turn");
    assert_eq!(
        mock.arm
            .commands()
            .iter()
            .filter(|c| c.command.call() == SetForceMode)
            .count(),
        2,
        "explored again after the flip"
    );
}

/// The issue: "follow the cable to the plug and feel where the overmould
/// begins (the contact ellipse changes), grasp a known distance behind it".
/// Two cables whose overmould begins 1 cm apart must be grasped 1 cm apart.
/// Today the grasp is at a fixed point before the socket, whatever is felt.
#[test]
#[ignore = "not yet in the tree: the grasp point is planned, not found by feeling the overmould"]
fn insert_grasps_a_known_distance_behind_the_felt_overmould() {
    let grasp_x = |overmould_x: f64| -> f64 {
        let mock = MockRig::new();
        let start = tool_down_at(0.35, 0.20, 0.02, 0.0);
        holding_at(&mock, &start);
        let cable = Cable::from(Vector2::new(0.30, 0.20));
        cable.script(&mock, move |_, arm, _, st| {
            let p = tcp_in_board(arm).translation.vector;
            if st.contact && p.x >= overmould_x {
                // The overmould: a wider, longer imprint.
                st.contact_area_m2 *= 3.0;
                st.contact_angle_rad = std::f64::consts::FRAC_PI_2;
            }
        });
        let start = pose_literal(&start);
        let (mut tree, def) = shipped(
            &mock,
            "insert",
            &[
                ("fixture", "0.45;0.20;0"),
                ("prev_fixture", "0.30;0.20;0"),
                ("next_fixture", "0.45;0.20;0"),
                ("start_pose", start.as_str()),
                ("end_pose", "{end}"),
                ("max_attempts", "1"),
                ("explore_s", "0.2"),
            ],
        );
        run(&mock, &mut tree, DT, 60.0);
        let trace = tree.drain_trace();
        let t = times_reached(
            &trace,
            &def,
            "grasp near the connector",
            NodeStatus::Success,
        )[0];
        streamed_in_board(&mock)
            .into_iter()
            .rfind(|(ts, _)| *ts <= t)
            .map(|(_, p)| p.translation.x)
            .unwrap()
    };
    let (a, b) = (grasp_x(0.41), grasp_x(0.42));
    assert!(
        ((b - a) - 0.01).abs() < 0.002,
        "grasped at {a} and {b} m for overmoulds at 0.41 and 0.42 m"
    );
}
