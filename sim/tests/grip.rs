//! The grip: friction per pinched node over the contact patch, held nodes
//! meeting static shapes, and the gripper's body against fixtures.
//!
//! Each test builds a small world of its own and prints what it measured.

use nalgebra::{Point3, Vector3};

use cablebt_core::{FixtureType, spec};
use cablebt_hw::ArmMode;
use cablebt_sim::physics::world::{World, WorldSetup, straight_nodes, tcp_down_at};

mod common;
use common::{grasp, placed};

/// A straight cable along B's x pinched at its middle node, without gravity,
/// the fingers pointing down (pad normal along B's y).
fn pinched_cable(grip_n: f64, mu: f64) -> (World, usize) {
    let segments = 16;
    let z = 0.1;
    let nodes = straight_nodes(Point3::new(0.2, 0.2, z), Vector3::x(), segments);
    let held = segments / 2;
    let mid = nodes[held];
    let mut setup = WorldSetup::bare(nodes);
    setup.friction.finger = mu;
    // Ten times the stiffest drawn cable: the couple bends the cable outside
    // the grasp less, so that it does not curl onto the fingers' faces
    // (which would carry part of the couple by their own contacts).
    setup.params.bending_stiffness_nm2 = 1e-2;
    setup.params.torsional_stiffness_nm2 = 0.75e-2;
    setup.tcp_in_board = tcp_down_at(Vector3::new(
        mid.x,
        mid.y,
        z + spec::sim_model::PAD_CENTRE_Z_IN_TCP_M,
    ));
    setup.gripper_width_m = 0.012;
    setup.config.gravity = Vector3::zeros();
    let mut world = World::new(setup);
    grasp(&mut world, grip_n);
    (world, held)
}

/// Angle of the grasped nodes' chord in the pad plane (T's x-z), rad.
fn chord_angle(world: &World, members: &[usize]) -> f64 {
    let inv = world.arm.physical_tcp_in_board().inverse();
    let a = inv * Point3::from(world.cable.x[members[0]]);
    let b = inv * Point3::from(world.cable.x[*members.last().unwrap_or(&0)]);
    (b.z - a.z).atan2(b.x - a.x)
}

/// Applies a couple about the pad normal through two forces on the nodes two
/// segments beyond the grasp's centre; returns the grasped nodes' turn in the
/// fingers after `steps`, with the couple `couple_nm(step)`.
fn apply_couple(
    world: &mut World,
    held: usize,
    steps: usize,
    couple_nm: impl Fn(usize) -> f64,
    stop_at_rad: Option<f64>,
) -> (f64, Option<f64>) {
    let members = world.grip.members.clone();
    let start = chord_angle(world, &members);
    let mut turned_at = None;
    let mut turn = 0.0;
    for step in 0..steps {
        let m = couple_nm(step);
        // Forces along B's z: their moment about the pad normal (B's y) is
        // the force times their distance along B's x, however the cable bends.
        let arm = world.cable.x[held + 2].x - world.cable.x[held - 2].x;
        let f = m / arm;
        world.external_forces = vec![
            (held + 2, Vector3::new(0.0, 0.0, f)),
            (held - 2, Vector3::new(0.0, 0.0, -f)),
        ];
        world.step();
        turn = (chord_angle(world, &members) - start).abs();
        if let Some(limit) = stop_at_rad
            && turn > limit
        {
            turned_at = Some(m);
            break;
        }
    }
    (turn, turned_at)
}

/// A pure couple about the pad normal turns the cable in the grasp once it
/// exceeds what friction over the patch holds: each pinched node's cone
/// (`mu F / n` on each pad) at its distance from the patch's centre; below it
/// the grasp holds, above it the cable turns.
#[test]
fn a_couple_turns_the_cable_in_the_grasp_at_the_friction_limit() {
    for (grip_n, mu) in [(5.0, 1.0), (10.0, 0.8)] {
        let (mut world, held) = pinched_cable(grip_n, mu);
        let members = world.grip.members.clone();
        let n = members.len() as f64;
        let centre = members
            .iter()
            .map(|&k| world.cable.x[k])
            .sum::<Vector3<f64>>()
            / n;
        let levers: f64 = members
            .iter()
            .map(|&k| (world.cable.x[k] - centre).norm())
            .sum();
        let expected = mu * 2.0 * grip_n / n * levers;
        let patch = spec::gripper_geometry::FINGER_SIZE_M[0];
        let continuous = mu * grip_n * patch / 2.0;
        // Ramp the couple to twice the limit over 4 s; the onset is a turn
        // of 0.5 mrad (a sticking grasp does not turn at all).
        let (mut ramp_world, _) = pinched_cable(grip_n, mu);
        let (_, turned_at) = apply_couple(
            &mut ramp_world,
            held,
            4000,
            |step| 2.0 * expected * step as f64 / 4000.0,
            Some(0.0005),
        );
        let turned_at = turned_at.expect("the couple never turned the cable in the grasp");
        // Held at 80 % of the limit for 1 s; at 120 % until it has turned
        // 0.2 rad (or 1 s).
        let (below, _) = apply_couple(&mut world, held, 1000, |_| 0.8 * expected, None);
        let (mut above_world, _) = pinched_cable(grip_n, mu);
        let (above, _) = apply_couple(&mut above_world, held, 1000, |_| 1.2 * expected, Some(0.2));
        println!(
            "grip {grip_n} N, mu {mu}, {} nodes pinched: turned at {turned_at:.4} N m, \
             limit from the nodes' cones {expected:.4} N m (uniform 20 mm patch mu F L / 2 = \
             {continuous:.4} N m); at 80 % turned {:.2} mrad in 1 s, at 120 % {:.1} mrad (stopped at 200)",
            members.len(),
            below * 1e3,
            above * 1e3
        );
        assert!(
            (turned_at - expected).abs() < 0.1 * expected,
            "grip {grip_n} N: turned at {turned_at} N m, not within 10 % of {expected} N m"
        );
        assert!(
            below < 0.005,
            "grip {grip_n} N: 80 % of the limit turned the cable {below} rad"
        );
        assert!(
            above > 0.1,
            "grip {grip_n} N: 120 % of the limit turned the cable only {above} rad"
        );
    }
}

/// A held cable lowered onto a fixture's top: the fixture's push reaches the
/// fingers through the grip (the arm's measured wrench and the pad's traction
/// rise), until the cable slides up in the fingers at the friction limit.
#[test]
fn a_held_cable_pressed_on_a_fixture_raises_the_arm_wrench() {
    let start = placed(FixtureType::Start, 0.30, 0.20, 0.0);
    let top = spec::start::HEIGHT_M;
    let r = 0.5 * spec::cable::DIAMETER_M;
    let z = top + r + 0.0005;
    let segments = 12;
    let nodes = straight_nodes(Point3::new(0.27, 0.20, z), Vector3::x(), segments);
    let held = segments / 2;
    let mid = nodes[held];
    let mut setup = WorldSetup::bare(nodes);
    setup.fixtures = vec![start];
    // The cable's centre 1 mm above the finger tips: it meets the fixture
    // 1 mm before the fingers would.
    setup.tcp_in_board = tcp_down_at(Vector3::new(mid.x, mid.y, z - 0.001));
    setup.gripper_width_m = 0.012;
    let grip_n = 10.0;
    // The free cable floats while the fingers close, then weighs.
    setup.config.gravity = Vector3::zeros();
    let mut world = World::new(setup);
    grasp(&mut world, grip_n);
    world.config.gravity = Vector3::new(0.0, 0.0, -9.81);
    for _ in 0..200 {
        world.step();
    }
    let before = world.tcp_wrench_in_board.force_n.z;
    let pad_before: f64 = world
        .pad_contact()
        .points
        .iter()
        .map(|p| p.traction_n.norm())
        .sum();
    // Lower the TCP by 1.2 mm at 5 mm/s (the cable would go 0.7 mm into the
    // clamp's top; the finger tips stay 0.3 mm above it).
    let mut tcp = world.arm.physical_tcp_in_board();
    let mut peak: f64 = 0.0;
    let mut pad_peak: f64 = 0.0;
    for step in 0..1000 {
        if step < 240 {
            tcp.translation.vector.z -= 0.005 * world.config.dt_s;
        }
        world.arm.stream(tcp);
        world.step();
        peak = peak.max(world.tcp_wrench_in_board.force_n.z);
        let pad: f64 = world
            .pad_contact()
            .points
            .iter()
            .map(|p| p.traction_n.norm())
            .sum();
        pad_peak = pad_peak.max(pad);
    }
    let limit = 2.0 * world.friction.finger * grip_n;
    println!(
        "pressed on the clamp: arm force z {before:.3} N before, peak {peak:.2} N \
         (2 mu F = {limit:.1} N), pad traction {pad_before:.3} N before, peak {pad_peak:.2} N, \
         slip in the fingers {:.2} mm, arm {:?}",
        world.grip.slip_m * 1e3,
        world.arm.mode
    );
    assert!(
        peak > 5.0,
        "the fixture's push never reached the arm (peak {peak} N)"
    );
    assert!(
        peak < 1.2 * limit,
        "the arm felt {peak} N, beyond what the grip's friction can pass ({limit} N)"
    );
    assert!(
        pad_peak > 2.5,
        "the pad's traction never showed the push (peak {pad_peak} N)"
    );
}

/// The gripper's body pressed down onto a fixture ends in a protective stop.
/// The gripper lies on its side (fingers closed, pointing along B's y) so
/// that its 146 mm wide body reaches lower than the fingers, over the
/// connector's housing.
#[test]
fn the_gripper_body_pressed_into_a_fixture_stops_the_arm() {
    use nalgebra::{Isometry3, Matrix3, Rotation3, UnitQuaternion};
    let connector = placed(FixtureType::Connector, 0.30, 0.20, 0.0);
    let nodes = straight_nodes(Point3::new(0.05, 0.05, 0.002), Vector3::x(), 4);
    let mut setup = WorldSetup::bare(nodes);
    setup.fixtures = vec![connector];
    let [_, by, bz] = spec::gripper_geometry::BODY_SIZE_M;
    let fz = spec::gripper_geometry::FINGER_SIZE_M[2];
    // T x = B x, T y = -B z, T z = B y.
    let rot = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[
        Vector3::x(),
        -Vector3::z(),
        Vector3::y(),
    ]));
    let gap = 0.010;
    let tcp_z = spec::connector::HEIGHT_M + 0.5 * by + gap;
    setup.tcp_in_board = Isometry3::from_parts(
        Vector3::new(0.30, 0.20 + fz + 0.5 * bz, tcp_z).into(),
        UnitQuaternion::from_rotation_matrix(&rot),
    );
    setup.gripper_width_m = 0.0;
    let mut world = World::new(setup);
    let mut tcp = world.arm.physical_tcp_in_board();
    let mut stopped_at = None;
    let mut peak: f64 = 0.0;
    for step in 0..1500 {
        tcp.translation.vector.z -= 0.02 * world.config.dt_s;
        world.arm.stream(tcp);
        world.step();
        peak = peak.max(world.tcp_wrench_in_board.force_n.norm());
        if world.arm.mode == ArmMode::ProtectiveStop {
            stopped_at = Some(step);
            break;
        }
    }
    let body_bottom = world.arm.physical_tcp_in_board().translation.vector.z - 0.5 * by;
    println!(
        "body pressed on the housing: stop after {:?} steps, body underside at {:.5} m \
         (housing top {:.4} m), peak force {peak:.1} N, reason {:?}",
        stopped_at,
        body_bottom,
        spec::connector::HEIGHT_M,
        world.arm.stop_reason
    );
    assert!(
        stopped_at.is_some(),
        "pressing the body into the housing never stopped the arm (peak {peak} N)"
    );
    assert!(
        body_bottom < spec::connector::HEIGHT_M + 0.0002,
        "the arm stopped before the body reached the housing (underside at {body_bottom} m)"
    );
}

/// What lifting a cable next to the START clamp measured.
struct Lift {
    /// Nodes pinched before the lift.
    pinched: Vec<usize>,
    /// Largest force on the arm, N.
    peak_n: f64,
    /// `2 mu F`, N.
    limit_n: f64,
    /// How far the middle pinched node moved relative to the fingers, m.
    moved_m: f64,
    /// The protective stop, if any: step and reason.
    stopped: Option<(usize, Option<String>)>,
}

/// A cable lying on the board straight out of the START clamp, gripped with
/// 5 N (mu 1.0), the fingers' near face `gap_m` from the clamp's face, turned
/// `yaw_rad` about the vertical, the finger tips 1 mm above the board; then
/// lifted 20 mm at `speed` and held 0.5 s.
fn lift_next_to_clamp(gap_m: f64, yaw_rad: f64, speed: f64) -> Lift {
    let start = placed(FixtureType::Start, 0.30, 0.20, 0.0);
    let exit = spec::start::CABLE_EXIT_IN_FIXTURE_M;
    let r = 0.5 * spec::cable::DIAMETER_M;
    let face_x = 0.30 + exit[0];
    let nodes = straight_nodes(Point3::new(face_x, 0.20, exit[2]), Vector3::x(), 30);
    let mut setup = WorldSetup::bare(nodes);
    setup.fixtures = vec![start];
    setup.clamped = true;
    let h = spec::gripper_geometry::FINGER_SIZE_M[0] * 0.5;
    setup.tcp_in_board = tcp_down_at(Vector3::new(face_x + gap_m + h, 0.20, r - 0.001))
        * nalgebra::UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw_rad);
    setup.gripper_width_m = 0.012;
    let grip_n = 5.0;
    let mut world = World::new(setup);
    for _ in 0..100 {
        world.step();
    }
    grasp(&mut world, grip_n);
    let pinched = world.grip.members.clone();
    let mid = pinched[pinched.len() / 2];
    let in_tcp = |world: &World| {
        world.arm.physical_tcp_in_board().inverse() * Point3::from(world.cable.x[mid])
    };
    let mid_before = in_tcp(&world);
    let mut tcp = world.arm.physical_tcp_in_board();
    let mut peak_n: f64 = 0.0;
    let mut stopped = None;
    let lift_steps = (0.020 / speed / world.config.dt_s).round() as usize;
    for step in 0..lift_steps + 500 {
        if step < lift_steps {
            tcp.translation.vector.z += speed * world.config.dt_s;
        }
        world.arm.stream(tcp);
        world.step();
        // While the fingers pinch it: once the cable has slipped out past
        // the tips, the grasp goes on closing on nothing and squeezes what is
        // left at the tips (up to 22 N on the arm in the first case, as the
        // jaws meet), which is not the slip this test is about.
        if world.grip.active {
            peak_n = peak_n.max(world.tcp_wrench_in_board.force_n.norm());
        }
        if world.arm.mode == ArmMode::ProtectiveStop {
            stopped = Some((step, world.arm.stop_reason.clone()));
            break;
        }
    }
    Lift {
        pinched,
        peak_n,
        limit_n: 2.0 * world.friction.finger * grip_n,
        moved_m: (in_tcp(&world) - mid_before).norm(),
        stopped,
    }
}

/// A cable gripped next to the START clamp and lifted 20 mm: the short
/// cable to the clamp cannot follow, so the cable slips in the fingers at
/// about `2 mu F` instead of pulling the arm into a protective stop. Cases:
/// the fingers 10 mm from the clamp's face (the follow tree's first grasp),
/// 0.5 mm from it (pinched right next to the fixed node), and 8 mm turned
/// 0.3 rad (the cable crosses the pads, and segments with no pinched end
/// lie on the pad faces: their squeeze is bounded by the grip force; before
/// that bound the arm felt 19.9 N here).
#[test]
fn a_cable_lifted_next_to_the_clamp_slips_in_the_fingers() {
    for (gap_m, yaw_rad, speed, tolerance) in [
        (0.010, 0.0, 0.020, 0.2),
        (0.0005, 0.0, 0.050, 0.2),
        (0.008, 0.3, 0.050, 0.3),
    ] {
        let lift = lift_next_to_clamp(gap_m, yaw_rad, speed);
        println!(
            "lifted {:.1} mm from the clamp's face, yaw {yaw_rad} rad, {:.0} mm/s: pinched {:?}, \
             arm force peak {:.2} N (2 mu F = {:.1} N), the cable moved {:.1} mm in the \
             fingers, stop {:?}",
            gap_m * 1e3,
            speed * 1e3,
            lift.pinched,
            lift.peak_n,
            lift.limit_n,
            lift.moved_m * 1e3,
            lift.stopped
        );
        assert!(
            lift.stopped.is_none(),
            "protective stop while lifting: {:?}",
            lift.stopped
        );
        assert!(
            (lift.peak_n - lift.limit_n).abs() < tolerance * lift.limit_n,
            "the arm's force peaked at {} N, not near 2 mu F = {} N",
            lift.peak_n,
            lift.limit_n
        );
        // The cable slides in (or out of) the fingers rather than lifting with them.
        assert!(
            lift.moved_m > 0.005,
            "the cable moved only {} mm relative to the fingers",
            lift.moved_m * 1e3
        );
    }
}

/// A cable lying on the board, grasped at 5 N, loosened by opening the jaws
/// until the pads squeeze it lightly, then the fingers slide 30 mm along it
/// (away from the clamp and toward it): the drag the arm feels is the light
/// grip's kinetic friction, `mu_k 2 F`, the pad keeps feeling the cable, and
/// the cable stays on the board between the pads (the friction of a light
/// grip once overshot every substep and pumped the cable up the pads, 11 mm
/// over a 30 mm slide).
#[test]
fn a_light_grip_slides_along_the_cable_with_its_friction() {
    for (light_n, speed) in [(0.3, 0.006), (0.3, -0.006), (2.0, 0.006), (1.0, 0.02)] {
        let slide = light_slide(light_n, speed);
        let mu_k = slide.mu_s * spec::sim_model::KINETIC_OVER_STATIC_FRICTION;
        let expected_n = mu_k * 2.0 * slide.grip_n;
        println!(
            "light grip {:.2} N at {:.0} mm/s: drag median {:.3} N (mu_k 2 F = {expected_n:.3} N), \
             peak {:.3} N, pad normal median {:.3} N, pinched nodes at most {:.2} mm above the board",
            slide.grip_n,
            speed * 1e3,
            slide.drag_median_n,
            slide.peak_n,
            slide.pad_median_n,
            slide.highest_m * 1e3
        );
        assert!((slide.grip_n - light_n).abs() < 0.05 * light_n + 0.02);
        assert!(
            (slide.drag_median_n - expected_n).abs() < 0.1 * expected_n,
            "drag {} N against mu_k 2 F = {expected_n} N",
            slide.drag_median_n
        );
        assert!(
            slide.peak_n < 1.3 * expected_n + 0.1,
            "peak {} N",
            slide.peak_n
        );
        assert!(
            slide.pad_median_n > 0.5 * slide.grip_n,
            "the pad lost the cable"
        );
        assert!(
            slide.highest_m < 0.0005,
            "the cable rose {} m",
            slide.highest_m
        );
    }
}

struct LightSlide {
    grip_n: f64,
    mu_s: f64,
    drag_median_n: f64,
    peak_n: f64,
    pad_median_n: f64,
    /// Highest a pinched node rose above its resting height, m.
    highest_m: f64,
}

fn light_slide(light_n: f64, speed: f64) -> LightSlide {
    let r = 0.5 * spec::cable::DIAMETER_M;
    let nodes = straight_nodes(Point3::new(0.10, 0.20, r), Vector3::x(), 40);
    let mut setup = WorldSetup::bare(nodes);
    setup.clamped = true;
    setup.tcp_in_board = tcp_down_at(Vector3::new(0.22, 0.20, 0.0005));
    setup.gripper_width_m = 0.012;
    let mut world = World::new(setup);
    for _ in 0..100 {
        world.step();
    }
    grasp(&mut world, 5.0);
    let (op, done) = cablebt_hw::Operation::new();
    let jaw = spec::cable::DIAMETER_M - cablebt_sim::physics::gripper::indentation_m(light_n);
    world.gripper.start_move(jaw, 0.005, done);
    for _ in 0..500 {
        world.step();
    }
    assert!(op.poll().is_done());
    let grip_n = world.gripper.actual_force_n();
    let mut tcp = world.arm.physical_tcp_in_board();
    let (mut peak_n, mut highest_m) = (0.0_f64, 0.0_f64);
    let (mut drag, mut pad_n) = (Vec::new(), Vec::new());
    let steps = (0.030 / speed.abs() / world.config.dt_s) as usize;
    for step in 0..steps {
        tcp.translation.vector.x += speed * world.config.dt_s;
        world.arm.stream(tcp);
        world.step();
        assert!(
            world.arm.mode != ArmMode::ProtectiveStop,
            "protective stop at step {step}: {:?}",
            world.arm.stop_reason
        );
        for &k in &world.grip.members {
            highest_m = highest_m.max(world.cable.x[k].z - r);
        }
        if step > steps / 4 {
            let f = world.tcp_wrench_in_board.force_n;
            peak_n = peak_n.max(f.norm());
            drag.push(f.x.abs());
            pad_n.push(
                world
                    .pad_contact()
                    .points
                    .iter()
                    .map(|p| p.normal_force_n)
                    .sum::<f64>(),
            );
        }
    }
    drag.sort_by(f64::total_cmp);
    pad_n.sort_by(f64::total_cmp);
    LightSlide {
        grip_n,
        mu_s: world.friction.finger,
        drag_median_n: drag[drag.len() / 2],
        peak_n,
        pad_median_n: pad_n[pad_n.len() / 2],
        highest_m,
    }
}
