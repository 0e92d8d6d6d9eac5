//! pivot: from the hand-off 5 cm before the peg, grip firmly and go down (the
//! held cable under the cap), loosen to a sliding grip and slide beside the peg
//! on the cable's side, go round the peg until the cable is felt against the
//! shaft (its tension), on round past the outgoing direction (the radius a loop
//! on the tension), grip, and pull away from the peg until the wrap resists,
//! handing off with the cable gripped.

use std::f64::consts::{FRAC_PI_2, PI};
use std::sync::atomic::Ordering;

use cablebt_hw::mock::MockRig;
use cablebt_hw::{ArmCall, GripperCall, GripperStatus};
use cablebt_skills::{NodeStatus, PortValue, Tree, TreeDef};
use nalgebra::{Isometry3, Vector2};
use parking_lot::Mutex;

use super::{Cable, DT, heading};
use crate::harness::{
    activations, assert_within_speed_limits, holding_at, pose_literal, reached, run, shipped,
    tcp_in_board, times_reached, tool_down_at,
};

use ArmCall::StreamPose;

/// The peg's axis in these worlds.
const PEG: Vector2<f64> = Vector2::new(0.30, 0.25);

/// How the peg and the cable behave.
#[derive(Clone, Copy, Default)]
struct World {
    /// The cable never meets the shaft.
    no_peg: bool,
    /// Once round, the cable has slipped off the peg: nothing resists a pull.
    slips_off: bool,
    /// The cable slips out of the fingers half way round after meeting the shaft.
    lose_cable_half_way: bool,
}

/// The pad: the cable anchored at the previous fixture; low by the peg and
/// past its far side (less than 0.2 rad before the incoming direction, seen
/// from the peg, the wrap's way `s`) the cable meets the shaft: the loose
/// fingers feel it drag (2 N). Once round, a firm
/// grip feels 400 N/m of pull beyond 2 mm of slack outward from where it
/// gripped, up to 1.1 N (the shaft holds the cable), unless it slipped off.
fn script(mock: &MockRig, s: f64, w: World) -> Cable {
    let cable = Cable::from(Vector2::new(0.10, 0.25));
    // (met the shaft, radius where the check's grip closed)
    let state = Mutex::new((false, None::<f64>));
    let lost = cable.lost.clone();
    cable.script(mock, move |_, arm, g, st| {
        let p = tcp_in_board(arm).translation.vector;
        let v = p.xy() - PEG;
        let phi = v.y.atan2(v.x);
        let mut state = state.lock();
        if !w.no_peg && p.z < 0.002 && (-0.2..0.5).contains(&(s * phi)) && v.norm() < 0.06 {
            state.0 = true;
        }
        if state.0 && w.lose_cable_half_way && s * phi > 1.0 {
            lost.store(true, Ordering::SeqCst);
            st.contact = false;
            st.normal_force_n = 0.0;
            return;
        }
        if !state.0 {
            return;
        }
        if g.status == GripperStatus::Holding {
            let r0 = *state.1.get_or_insert(v.norm());
            st.shear_n.x = if w.slips_off {
                0.0
            } else {
                (400.0 * (v.norm() - r0 - 0.002)).clamp(0.0, 1.1)
            };
        } else {
            st.contact = true;
            st.shear_n.x = 2.0;
        }
    });
    cable
}

fn pivot_with(
    wrap: &str,
    next: &str,
    w: World,
    extra: &[(&str, &str)],
) -> (MockRig, Tree, TreeDef, NodeStatus) {
    let mock = MockRig::new();
    let s = if wrap == "ccw" { 1.0 } else { -1.0 };
    let start = tool_down_at(0.25, 0.25, 0.02, 0.0);
    holding_at(&mock, &start);
    script(&mock, s, w);
    let start_literal = pose_literal(&start);
    let mut ports = vec![
        ("fixture", "0.30;0.25;0"),
        ("prev_fixture", "0.10;0.25;0"),
        ("next_fixture", next),
        ("wrap", wrap),
        ("start_pose", start_literal.as_str()),
        ("end_pose", "{end}"),
    ];
    ports.extend_from_slice(extra);
    let (mut tree, def) = shipped(&mock, "pivot", &ports);
    let (status, _) = run(&mock, &mut tree, DT, 120.0);
    (mock, tree, def, status)
}

fn pivot(wrap: &str, next: &str, w: World) -> (MockRig, Tree, TreeDef, NodeStatus) {
    pivot_with(wrap, next, w, &[])
}

/// The gripper's commands (not state reads), in order.
fn gripper_calls(mock: &MockRig) -> Vec<GripperCall> {
    mock.gripper
        .commands()
        .iter()
        .map(|c| c.command.call())
        .filter(|c| *c != GripperCall::State)
        .collect()
}

/// The signed angle swept about the peg by the targets.
fn swept_about_peg(poses: &[Isometry3<f64>]) -> f64 {
    let angle = |p: &Isometry3<f64>| {
        let v = p.translation.vector.xy() - PEG;
        v.y.atan2(v.x)
    };
    poses
        .windows(2)
        .map(|w| cablebt_core::frames::wrap_angle(angle(&w[1]) - angle(&w[0])))
        .sum()
}

fn radius(p: &Isometry3<f64>) -> f64 {
    (p.translation.vector.xy() - PEG).norm()
}

/// Where the low wrap ends, seen from the peg, rad from the incoming
/// direction (+x): past the outgoing direction by the extra angle, but no
/// nearer the incoming cable (tangent to the shaft) than the clearance (the
/// shipped defaults: 1.2 rad, 18 mm at a 40 mm radius).
fn wrap_end_rad(turn: f64) -> f64 {
    let r = cablebt_skills::leaves::pivot::wrap_radius_m();
    (turn + 1.2).min(PI - ((0.018 - r) / 0.04f64).asin())
}

#[test]
fn pivot_goes_down_slides_beside_finds_the_peg_wraps_ccw_and_checks_by_a_pull() {
    let (mock, mut tree, def, status) = pivot("ccw", "0.30;0.40;0", World::default());
    let trace = tree.drain_trace();
    if status != NodeStatus::Success {
        for e in &trace {
            let n = &def.nodes()[e.node_id as usize];
            eprintln!("{:.2} {} {:?} {:?}", e.time_s, n.name, e.status, e.detail);
        }
    }
    assert_eq!(status, NodeStatus::Success, "{:?}", tree.failure_reason());
    // Down at the hand-off, still along the way, fingertips 0.5 mm up.
    let down = &activations(&mock, &trace, &def, "down under the cap")[0];
    let low = down.last().unwrap();
    assert!(
        (low.translation.vector - nalgebra::Vector3::new(0.25, 0.25, 0.0005)).norm() < 1e-9,
        "{low}"
    );
    // Beside the peg on its right (the peg left of the cable for CCW), 4 cm
    // from its axis, T's x along the straight cable from the previous fixture.
    let beside = *activations(&mock, &trace, &def, "slide beside the peg")[0]
        .last()
        .unwrap();
    assert!(
        (beside.translation.vector.xy() - Vector2::new(0.30, 0.21)).norm() < 1e-9,
        "{beside}"
    );
    assert!((heading(&beside) - (-0.04f64).atan2(0.20)).abs() < 1e-9);
    // Round the peg counter-clockwise, low, until the shaft is felt ...
    assert!(reached(&trace, &def, "peg contact", NodeStatus::Success));
    let toward = &activations(&mock, &trace, &def, "round toward the peg")[0];
    let before_contact = swept_about_peg(toward);
    assert!(
        before_contact > FRAC_PI_2 - 0.25 && before_contact < FRAC_PI_2 + 0.05,
        "felt the shaft {before_contact} rad round"
    );
    // ... then on round to past the outgoing direction (+y), at the orbit's
    // radius, T's x leaving the shaft tangentially; so short a turn needs no
    // crossing over the incoming cable.
    let wrap = &activations(&mock, &trace, &def, "wrap about the peg")[0];
    assert!(wrap.iter().all(|p| p.translation.z == 0.0005));
    assert!(wrap.iter().all(|p| (radius(p) - 0.04).abs() < 1e-9));
    let total = before_contact + swept_about_peg(wrap);
    let expect = FRAC_PI_2 + wrap_end_rad(FRAC_PI_2);
    assert!((total - expect).abs() < 0.01, "wrapped {total} rad");
    let end = wrap.last().unwrap();
    let r = cablebt_skills::leaves::pivot::wrap_radius_m();
    let radial = {
        let v = end.translation.vector.xy() - PEG;
        v.y.atan2(v.x)
    };
    assert!(
        (cablebt_core::frames::wrap_angle(heading(end) - radial - (r / 0.04).asin())).abs() < 1e-6,
        "T's x along the tangent from the shaft"
    );
    // Grip, and a pull away from the peg that meets the wrap's resistance
    // before its 10 mm.
    assert!(reached(&trace, &def, "resists", NodeStatus::Success));
    let pull = &activations(&mock, &trace, &def, "pull away from the peg")[0];
    let pulled = radius(pull.last().unwrap()) - 0.04;
    assert!(
        pulled > 0.003 && pulled < 0.008,
        "pulled {pulled} m before it resisted"
    );
    let over =
        swept_about_peg(&activations(&mock, &trace, &def, "wrap over the incoming cable")[0]);
    assert!(over.abs() < 1e-9, "no crossing: {over} rad");
    // Gripper: (already holding firmly) loosen into the cage for the slide
    // (let go, stop past the light force), grip beside the peg, loosen to the
    // sliding grip for the wrap, grip to cross (and so to check), and keep
    // holding.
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
    assert!(matches!(tree.blackboard("end"), Some(PortValue::Pose3(_))));
    assert_within_speed_limits(&mock);
}

#[test]
fn pivot_wraps_clockwise_on_the_other_side_when_asked() {
    let (mock, mut tree, def, status) = pivot("cw", "0.30;0.10;0", World::default());
    assert_eq!(status, NodeStatus::Success, "{:?}", tree.failure_reason());
    let trace = tree.drain_trace();
    let beside = *activations(&mock, &trace, &def, "slide beside the peg")[0]
        .last()
        .unwrap();
    assert!(
        (beside.translation.vector.xy() - Vector2::new(0.30, 0.29)).norm() < 1e-9,
        "{beside}"
    );
    let toward = swept_about_peg(&activations(&mock, &trace, &def, "round toward the peg")[0]);
    let wrap = swept_about_peg(&activations(&mock, &trace, &def, "wrap about the peg")[0]);
    let expect = -(FRAC_PI_2 + wrap_end_rad(FRAC_PI_2));
    assert!(
        toward < 0.0 && wrap < 0.0 && (toward + wrap - expect).abs() < 0.01,
        "clockwise: {toward} + {wrap} rad vs {expect}"
    );
}

#[test]
fn pivot_fails_when_going_round_never_meets_the_peg() {
    let w = World {
        no_peg: true,
        ..World::default()
    };
    let (mock, mut tree, def, status) = pivot("ccw", "0.30;0.40;0", w);
    assert_eq!(status, NodeStatus::Failure);
    let trace = tree.drain_trace();
    // The whole way round without the tension, then no wrap, no check.
    let toward = swept_about_peg(&activations(&mock, &trace, &def, "round toward the peg")[0]);
    let expect = FRAC_PI_2 + wrap_end_rad(FRAC_PI_2);
    assert!((toward - expect).abs() < 0.01, "went {toward} rad round");
    assert!(activations(&mock, &trace, &def, "wrap about the peg").is_empty());
    assert!(!reached(&trace, &def, "grip to check", NodeStatus::Running));
    assert!(tree.blackboard("end").is_none(), "no hand-off");
}

#[test]
fn pivot_fails_when_the_checking_pull_meets_no_resistance() {
    let w = World {
        slips_off: true,
        ..World::default()
    };
    let (mock, mut tree, def, status) = pivot("ccw", "0.30;0.40;0", w);
    assert_eq!(
        status,
        NodeStatus::Failure,
        "a wrap that does not hold is not handed off"
    );
    let trace = tree.drain_trace();
    let t_wrap = times_reached(&trace, &def, "wrap about the peg", NodeStatus::Success)[0];
    assert!(
        mock.arm
            .commands()
            .iter()
            .any(|c| c.t_s > t_wrap && c.command.call() == StreamPose),
        "a pull after the wrap"
    );
    let pull = &activations(&mock, &trace, &def, "pull away from the peg")[0];
    let pulled = radius(pull.last().unwrap()) - radius(&pull[0]);
    assert!((pulled - 0.01).abs() < 5e-4, "the whole 10 mm: {pulled}");
    assert!(!reached(&trace, &def, "hand-off", NodeStatus::Success));
    assert!(tree.blackboard("end").is_none());
}

#[test]
fn pivot_fails_when_the_cable_is_gone_from_the_fingers() {
    let w = World {
        lose_cable_half_way: true,
        ..World::default()
    };
    let (_mock, mut tree, def, status) = pivot("ccw", "0.30;0.40;0", w);
    assert_eq!(status, NodeStatus::Failure);
    let trace = tree.drain_trace();
    // The grip that closes to cross over the incoming cable finds none.
    assert!(
        reached(&trace, &def, "grip to cross", NodeStatus::Failure),
        "{:?}",
        tree.failure_reason()
    );
    assert!(!reached(
        &trace,
        &def,
        "pull away from the peg",
        NodeStatus::Running
    ));
    assert!(tree.blackboard("end").is_none());
}

/// A turn past the incoming cable: the low wrap stops short of it; the
/// fingers grip, rise over it and go on round past it, the radius a closed
/// loop on the felt tension (here the cable pulls 400 N/m beyond 2 mm of
/// slack outward, so the 1 N target sits 4.5 mm out), and come down beyond it.
#[test]
fn pivot_crosses_over_the_incoming_cable_keeping_the_tension() {
    // The next fixture back up the way (the outgoing way 153 deg round).
    let (mock, mut tree, def, status) = pivot("ccw", "0.20;0.30;0", World::default());
    assert_eq!(status, NodeStatus::Success, "{:?}", tree.failure_reason());
    let trace = tree.drain_trace();
    let r = cablebt_skills::leaves::pivot::wrap_radius_m();
    let low = activations(&mock, &trace, &def, "wrap about the peg")[0]
        .last()
        .copied()
        .unwrap();
    let angle = |p: &Isometry3<f64>| {
        let v = p.translation.vector.xy() - PEG;
        v.y.atan2(v.x)
    };
    let limit = PI - ((0.018 - r) / 0.04f64).asin();
    assert!(
        (angle(&low) - limit).abs() < 1e-6,
        "low wrap ends at {}",
        angle(&low)
    );
    let up = activations(&mock, &trace, &def, "up over the incoming cable")[0]
        .last()
        .copied()
        .unwrap();
    assert!((up.translation.z - 0.0085).abs() < 1e-9);
    let over = &activations(&mock, &trace, &def, "wrap over the incoming cable")[0];
    assert!(over.iter().all(|p| (p.translation.z - 0.0085).abs() < 1e-9));
    let turn = (0.05f64).atan2(-0.10);
    let want = (turn + 1.2).max(PI + ((0.018 + r) / 0.04f64).asin());
    let end = over.last().unwrap();
    let reached_rad = cablebt_core::frames::wrap_angle(angle(end) - want);
    assert!(reached_rad.abs() < 0.01, "ended {reached_rad} rad off");
    let grew = radius(end) - 0.04;
    println!("the crossing moved out {:.2} mm to keep 1 N", grew * 1e3);
    assert!((grew - 0.0045).abs() < 5e-4, "moved out {grew} m");
    let down = activations(&mock, &trace, &def, "down beyond it")[0]
        .last()
        .copied()
        .unwrap();
    assert!((down.translation.z - 0.0005).abs() < 1e-9);
    assert_within_speed_limits(&mock);
}
