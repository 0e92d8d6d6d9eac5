//! The plug: keyed in the receptacle, and graspable.
//!
//! Each test builds a small world of its own and prints what it measured.

use nalgebra::{Point3, Vector3};

use cablebt_core::{FixtureType, spec};
use cablebt_sim::PlacedFixture;
use cablebt_sim::physics::world::{World, WorldSetup, straight_nodes};

mod common;
use common::{grasp_within, hold, placed};

/// A plug hanging straight down on a short cable above the connector, its
/// shell's y along F's `y_sign` y; the cable's top two nodes held.
fn hanging_plug(connector: &PlacedFixture, y_sign: f64) -> World {
    let frame = cablebt_core::frames::board_from_fixture(&connector.actual_pose);
    let segments = 6;
    let [_, _, sl] = spec::plug::SHELL_SIZE_M;
    let [_, _, ol] = spec::plug::OVERMOULD_SIZE_M;
    let tip_z = spec::connector::HEIGHT_M + 0.008;
    let attach = frame * Point3::origin();
    let attach = Point3::new(attach.x, attach.y, tip_z + sl + ol);
    let l = cablebt_sim::scenario::cable_segment_length_m();
    let top = attach + Vector3::z() * (segments as f64 * l);
    let nodes = straight_nodes(top, -Vector3::z(), segments);
    let mut setup = WorldSetup::bare(nodes);
    setup.fixtures = vec![connector.clone()];
    setup.plug = true;
    let yaw = connector.actual_pose.yaw;
    setup.first_d1 = Vector3::new(-yaw.sin(), yaw.cos(), 0.0) * y_sign;
    let mut world = World::new(setup);
    world.holders = vec![hold(&world, 0), hold(&world, 1)];
    world
}

/// Lowers the holders at 10 mm/s until they feel more than `press_n` or have
/// gone down `travel_m`, then lets the plug settle.
fn press_down(world: &mut World, travel_m: f64, press_n: f64) {
    let start = world.holders[0].target_in_board_m.z;
    for _ in 0..4000 {
        let push: f64 = world.holders.iter().map(|h| h.force_n.z).sum();
        if push > press_n || start - world.holders[0].target_in_board_m.z >= travel_m {
            break;
        }
        for h in world.holders.iter_mut() {
            h.target_in_board_m.z -= 0.01 * world.config.dt_s;
        }
        world.step();
    }
    for _ in 0..300 {
        world.step();
    }
}

/// Depth of the shell's tip below the housing's top face, m.
fn depth(world: &World, connector: &PlacedFixture) -> f64 {
    let shell = world.snapshot().plug_shell_in_board;
    let frame = cablebt_core::frames::board_from_fixture(&connector.actual_pose);
    let tip_in_f = frame.inverse() * (shell * Point3::origin());
    spec::connector::HEIGHT_M - tip_in_f.z
}

/// USB-A is keyed: the right way round (the contact carrier away from the
/// tongue) the plug goes the receptacle's 12 mm deep; turned 180 degrees
/// about its axis it stops on the tongue 1 mm in.
#[test]
fn the_plug_enters_only_the_right_way_round() {
    let connector = placed(FixtureType::Connector, 0.30, 0.20, 0.3);
    let full = spec::connector::RECEPTACLE_DEPTH_M;
    let on_tongue = spec::connector::TONGUE_TOP_BELOW_FACE_M;
    for (label, y_sign, expected) in [("right way", 1.0, full), ("flipped", -1.0, on_tongue)] {
        let mut world = hanging_plug(&connector, y_sign);
        press_down(&mut world, 0.030, 5.0);
        let d = depth(&world, &connector);
        let push: f64 = world.holders.iter().map(|h| h.force_n.z).sum();
        println!(
            "{label}: shell tip {d:.5} m deep (expected {expected:.4} m), holders pushed with {push:.2} N"
        );
        assert!(
            (d - expected).abs() < 0.0003,
            "{label}: the shell went {d} m deep, not {expected} m"
        );
    }
}

/// The plug's roll in the starting layout is drawn per trial from its own
/// stream: over 20 seeds it lies on either wide face, and in the cell the
/// shell's y points up or down accordingly.
#[test]
fn the_plug_lies_on_either_wide_face_by_seed() {
    use cablebt_sim::scenario::reference_task;
    use cablebt_sim::{Scenario, SimCell};
    let task = reference_task();
    let flipped: Vec<bool> = (1..=20)
        .map(|seed| Scenario::draw(&task, seed).plug_roll_flipped)
        .collect();
    let count = flipped.iter().filter(|f| **f).count();
    println!("plug turned over in {count} of 20 seeds: {flipped:?}");
    assert!(
        count > 0 && count < 20,
        "the plug lay on the same face in all 20 seeds"
    );
    for seed in [
        1 + flipped.iter().position(|f| !*f).unwrap_or(0) as u64,
        1 + flipped.iter().position(|f| *f).unwrap_or(0) as u64,
    ] {
        let scenario = Scenario::draw(&task, seed);
        let cell = SimCell::new(scenario.clone());
        let shell = cell.snapshot().plug_shell_in_board;
        let y_up = (shell.rotation * Vector3::y()).z;
        println!(
            "seed {seed}: flipped {}, shell y . B z = {y_up:.3}",
            scenario.plug_roll_flipped
        );
        assert!(
            (y_up > 0.9 && !scenario.plug_roll_flipped)
                || (y_up < -0.9 && scenario.plug_roll_flipped),
            "seed {seed}: the shell's y points {y_up} up, flipped {}",
            scenario.plug_roll_flipped
        );
    }
}

/// The fingers close across a plug lying on the board, on its overmould's
/// width, and lift it: the plug rises with the fingers, held by friction, and
/// the pad contact is the overmould's face over the pad, a wide rectangle.
#[test]
fn a_grasp_of_the_overmould_lifts_the_plug() {
    use cablebt_sim::physics::world::tcp_down_at;
    let axis_z = 0.5 * spec::plug::OVERMOULD_SIZE_M[1];
    let segments = 8;
    let nodes = straight_nodes(Point3::new(0.2, 0.2, axis_z), Vector3::x(), segments);
    let end = nodes[segments];
    let mut setup = WorldSetup::bare(nodes);
    setup.plug = true;
    let [_, _, ol] = spec::plug::OVERMOULD_SIZE_M;
    // Over the overmould's centre, the finger tips 1 mm above the board.
    let centre_x = end.x + 0.5 * ol;
    setup.tcp_in_board = tcp_down_at(Vector3::new(centre_x, end.y, 0.001));
    setup.gripper_width_m = 0.030;
    let mut world = World::new(setup);
    for _ in 0..300 {
        world.step();
    }
    let z0 = world.snapshot().plug_shell_in_board.translation.vector.z;
    grasp_within(&mut world, 10.0, 1000);
    let width = world.gripper.width_m;
    let mut tcp = world.arm.physical_tcp_in_board();
    for step in 0..2000 {
        if step < 1500 {
            tcp.translation.vector.z += 0.02 * world.config.dt_s;
        }
        world.arm.stream(tcp);
        world.step();
    }
    let z1 = world.snapshot().plug_shell_in_board.translation.vector.z;
    let lift = world.arm.physical_tcp_in_board().translation.vector.z - 0.001;
    let pad = world.pad_contact();
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for p in &pad.points {
        x0 = x0.min(p.position_in_pad_m.x);
        x1 = x1.max(p.position_in_pad_m.x);
        y0 = y0.min(p.position_in_pad_m.y);
        y1 = y1.max(p.position_in_pad_m.y);
    }
    let normal: f64 = pad.points.iter().map(|p| p.normal_force_n).sum();
    println!(
        "overmould grasped at width {width:.4} m; fingers rose {lift:.4} m, plug rose {:.4} m, \
         held {}, force on the fingers {:?} N; pad: {} elements over {:.1} x {:.1} mm, normal {normal:.2} N",
        z1 - z0,
        world.plug_grip.held,
        world.plug_grip.force_n.as_slice(),
        pad.points.len(),
        (x1 - x0) * 1e3,
        (y1 - y0) * 1e3
    );
    assert!(
        (width - spec::plug::OVERMOULD_SIZE_M[0]).abs() < 0.001,
        "the fingers closed to {width} m, not on the overmould's width"
    );
    assert!(
        (z1 - z0 - lift).abs() < 0.002 && lift > 0.025,
        "the plug rose {} m with the fingers rising {lift} m",
        z1 - z0
    );
    assert!(
        pad.points.len() > 200 && x1 - x0 > 0.010 && y1 - y0 > 0.005,
        "the pad contact is no wide rectangle: {} elements over {} x {} m",
        pad.points.len(),
        x1 - x0,
        y1 - y0
    );
}

/// A plug lying on the board at the end of a short straight cable, grasped
/// across its overmould with `force_n`, the finger tips 3 mm up.
fn grasped_lying_plug(force_n: f64) -> World {
    use cablebt_sim::physics::world::tcp_down_at;
    let axis_z = 0.5 * spec::plug::OVERMOULD_SIZE_M[1];
    let segments = 8;
    let nodes = straight_nodes(Point3::new(0.2, 0.2, axis_z), Vector3::x(), segments);
    let end = nodes[segments];
    let mut setup = WorldSetup::bare(nodes);
    setup.plug = true;
    let [_, _, ol] = spec::plug::OVERMOULD_SIZE_M;
    let centre_x = end.x + 0.5 * ol;
    setup.tcp_in_board = tcp_down_at(Vector3::new(centre_x, end.y, 0.003));
    setup.gripper_width_m = 0.030;
    let mut world = World::new(setup);
    for _ in 0..300 {
        world.step();
    }
    grasp_within(&mut world, force_n, 1000);
    assert!(world.plug_grip.held, "the overmould is not held");
    world
}

/// Lowers the held plug at 5 mm/s for `down_steps`, then holds the arm there
/// until `steps` have passed; the arm's last target and the lowest the plug's
/// underside came over the board, m.
fn lower_held_plug(
    world: &mut World,
    down_steps: usize,
    steps: usize,
) -> (nalgebra::Isometry3<f64>, f64) {
    let axis_z = 0.5 * spec::plug::OVERMOULD_SIZE_M[1];
    let mut tcp = world.arm.physical_tcp_in_board();
    let mut lowest_bottom = f64::MAX;
    for step in 0..steps {
        if step < down_steps {
            tcp.translation.vector.z -= 0.005 * world.config.dt_s;
        }
        world.arm.stream(tcp);
        world.step();
        let s = world.snapshot().plug_shell_in_board.translation.vector.z;
        lowest_bottom = lowest_bottom.min(s - axis_z);
    }
    (tcp, lowest_bottom)
}

/// A plug held across its overmould and lowered into the board meets it: it
/// slips up in the fingers (or stops the arm) instead of passing through it
/// unfelt (a held plug is asleep; its contacts were once skipped).
#[test]
fn a_held_plug_pushed_into_the_board_meets_it() {
    let mut world = grasped_lying_plug(5.0);
    // Down 2.5 mm at 5 mm/s: the finger tips stay 0.5 mm above the board, the
    // plug's underside would go 2.5 mm into it.
    let (_, lowest_bottom) = lower_held_plug(&mut world, 500, 1000);
    println!(
        "lowest underside of the plug {:.3} mm, held {}, protective stop {}",
        lowest_bottom * 1e3,
        world.plug_grip.held,
        world.snapshot().protective_stop
    );
    assert!(
        lowest_bottom > -0.0005,
        "the held plug went {:.2} mm into the board",
        -lowest_bottom * 1e3
    );
}

/// A held plug is carried rigidly, so the static world meets it as a stiff
/// penalty and it may stand a fraction of a millimetre inside a surface; let
/// go, it must not spring out of that overlap at speed (projected out in one
/// substep it once left at about 1 m/s, and a plug seated in the receptacle
/// shot out past the springs' hold). Held pressed down on the board, then
/// released: it stays within a few centimetres a second.
#[test]
fn a_released_plug_leaves_its_overlap_without_a_jump() {
    let mut world = grasped_lying_plug(40.0);
    let (tcp, lowest_bottom) = lower_held_plug(&mut world, 200, 400);
    let (op, done) = cablebt_hw::Operation::new();
    world.gripper.start_move(0.030, 0.05, done);
    let mut fastest: f64 = 0.0;
    for _ in 0..200 {
        world.arm.stream(tcp);
        world.step();
        if let Some(p) = &world.cable.plug {
            fastest = fastest.max(p.vel.norm());
        }
    }
    println!(
        "held {:.3} mm into the board at the lowest, released ({:?}): fastest {fastest:.3} m/s",
        -lowest_bottom * 1e3,
        op.poll()
    );
    assert!(!world.plug_grip.held, "the plug is still held");
    assert!(
        fastest < 0.1,
        "the released plug left its overlap at {fastest} m/s"
    );
}

/// A held plug lowered onto its own cable lying on the board does not pass
/// through it: the cable, trapped between the plug and the board, pushes back
/// on the fingers (the held plug is kinematic), so the plug slips up in the
/// fingers or the arm stops. The cable runs along -x at y = 0.23 (held there,
/// as a clamp or a fixture would), turns and comes back along +x 27 mm
/// nearer, through a half turn, to the plug; the plug is picked up by its
/// overmould, carried 30 mm across over the first leg and lowered 12 mm.
#[test]
fn a_held_plug_lowered_onto_its_cable_meets_it() {
    use cablebt_sim::physics::world::tcp_down_at;
    let l = cablebt_sim::scenario::cable_segment_length_m();
    let r = 0.5 * spec::cable::DIAMETER_M;
    let axis_z = 0.5 * spec::plug::OVERMOULD_SIZE_M[1];
    let mut nodes = Vec::new();
    let (x0, y0) = (0.26, 0.23);
    for k in 0..=14 {
        nodes.push(Point3::new(x0 - k as f64 * l, y0, axis_z));
    }
    // A half turn of six segments' length, then back along +x.
    let xc = x0 - 14.0 * l;
    let radius = 6.0 * l / std::f64::consts::PI;
    for k in 1..=6 {
        let phi = std::f64::consts::FRAC_PI_2 + k as f64 * std::f64::consts::PI / 6.0;
        nodes.push(Point3::new(
            xc + radius * phi.cos(),
            y0 - radius + radius * phi.sin(),
            axis_z,
        ));
    }
    for k in 1..=8 {
        nodes.push(Point3::new(xc + k as f64 * l, y0 - 2.0 * radius, axis_z));
    }
    let [_, _, sl] = spec::plug::SHELL_SIZE_M;
    let [_, _, ol] = spec::plug::OVERMOULD_SIZE_M;
    // Settled once with the gripper parked, to find the overmould; then again
    // with the fingers open round it.
    let settled = |tcp: Option<Vector3<f64>>| {
        let mut setup = WorldSetup::bare(nodes.clone());
        setup.plug = true;
        if let Some(at) = tcp {
            setup.tcp_in_board = tcp_down_at(at);
            setup.gripper_width_m = 0.030;
        }
        let mut world = World::new(setup);
        for _ in 0..300 {
            world.step();
        }
        world
    };
    let shell = settled(None).snapshot().plug_shell_in_board;
    let centre = shell * Point3::new(0.0, 0.0, -sl - 0.5 * ol);
    let mut world = settled(Some(Vector3::new(centre.x, centre.y, 0.003)));
    // The first leg held where it lies (as a clamp or a fixture would).
    world.holders = (0..=14).map(|k| hold(&world, k)).collect();
    grasp_within(&mut world, 20.0, 1000);
    assert!(world.plug_grip.held, "the overmould is not held");
    let dt = world.config.dt_s;
    let mut tcp = world.arm.physical_tcp_in_board();
    // Up 15 mm, across 30 mm over the first leg, then down 12 mm at 5 mm/s.
    let moves = [
        (Vector3::z(), 0.015, 0.02),
        (Vector3::y(), 0.03, 0.02),
        (-Vector3::z(), 0.012, 0.005),
    ];
    let mut lowest_bottom = f64::MAX;
    for (dir, dist, speed) in moves {
        for _ in 0..(dist / speed / dt) as usize {
            tcp.translation.vector += dir * (speed * dt);
            world.arm.stream(tcp);
            world.step();
        }
    }
    let mut most_push: f64 = 0.0;
    for _ in 0..300 {
        world.arm.stream(tcp);
        world.step();
        let s = world.snapshot().plug_shell_in_board.translation.vector.z;
        lowest_bottom = lowest_bottom.min(s - axis_z);
        most_push = most_push.max(world.tcp_wrench_in_board.force_n.norm());
    }
    let under = world.cable.x[..=14]
        .iter()
        .map(|p| p.z)
        .fold(f64::INFINITY, f64::min);
    println!(
        "lowest underside of the plug {:.2} mm over the board, the cable under it as low as {:.2} mm, the wrist force up to {most_push:.1} N, held {}, protective stop {}",
        lowest_bottom * 1e3,
        under * 1e3,
        world.plug_grip.held,
        world.snapshot().protective_stop
    );
    assert!(
        lowest_bottom > 2.0 * r - 0.0007,
        "the held plug went down to {:.2} mm, through the 4 mm cable under it",
        lowest_bottom * 1e3
    );
}

/// Raises the holders at 5 mm/s until they pull up with `pull_n` or have
/// risen `travel_m`, then holds them there for `hold_s`; the most they pulled
/// with, N.
fn pull_up(world: &mut World, travel_m: f64, pull_n: f64, hold_s: f64) -> f64 {
    let start = world.holders[0].target_in_board_m.z;
    let mut most: f64 = 0.0;
    let dt = world.config.dt_s;
    for _ in 0..8000 {
        let pull: f64 = -world.holders.iter().map(|h| h.force_n.z).sum::<f64>();
        most = most.max(pull);
        if pull > pull_n || world.holders[0].target_in_board_m.z - start >= travel_m {
            break;
        }
        for h in world.holders.iter_mut() {
            h.target_in_board_m.z += 0.005 * dt;
        }
        world.step();
    }
    for _ in 0..(hold_s / dt).round() as usize {
        let pull: f64 = -world.holders.iter().map(|h| h.force_n.z).sum::<f64>();
        most = most.max(pull);
        world.step();
    }
    most
}

/// The receptacle's springs hold a seated plug (the project's choice where
/// board-spec.md is silent, after USB 2.0's 10 N least extraction force): a
/// pull of 5 N on its cable leaves it seated, and pulled further the cable
/// draws it out only once the pull passes about 10 N.
#[test]
fn a_seated_plug_stays_until_pulled_past_the_retention() {
    let connector = placed(FixtureType::Connector, 0.30, 0.20, 0.3);
    let retention = spec::sim_model::RECEPTACLE_RETENTION_N;

    let mut world = hanging_plug(&connector, 1.0);
    press_down(&mut world, 0.030, 5.0);
    let seated = depth(&world, &connector);
    let pulled = pull_up(&mut world, 0.015, 5.0, 1.0);
    let after = depth(&world, &connector);
    println!("5 N: seated {seated:.4} m, pulled with up to {pulled:.2} N, then {after:.4} m deep");
    assert!(
        seated > spec::connector::RECEPTACLE_DEPTH_M - 0.0005,
        "not seated: {seated} m"
    );
    assert!(pulled >= 5.0, "the pull reached only {pulled} N");
    assert!(
        after >= spec::success::INSERT_MIN_DEPTH_M,
        "a 5 N pull drew the plug out to {after} m"
    );

    let mut world = hanging_plug(&connector, 1.0);
    press_down(&mut world, 0.030, 5.0);
    let most = pull_up(&mut world, 0.020, f64::INFINITY, 0.5);
    let after = depth(&world, &connector);
    println!("pulled 20 mm: up to {most:.2} N, then {after:.4} m deep");
    assert!(
        after < 0.0,
        "pulled 20 mm up the plug is still {after} m deep"
    );
    assert!(
        (0.8 * retention..1.5 * retention).contains(&most),
        "the plug came out at a pull of {most} N, not about {retention} N"
    );
}
