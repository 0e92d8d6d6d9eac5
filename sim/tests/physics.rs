//! Physics validation of the simulator against analytic results.
//!
//! Each test builds a small world of its own (a short cable, one fixture) so the
//! suite stays fast; the loops are bounded and the assert messages say what never
//! happened.

use nalgebra::{Point3, Vector3};

use cablebt_core::{FixtureType, spec};
use cablebt_sim::PlacedFixture;
use cablebt_sim::physics::world::{World, WorldSetup, straight_nodes, tcp_down_at};

mod common;
use common::{grasp, hold, placed};

/// Tip deflection of a clamped horizontal overhang under its own weight
/// matches Euler-Bernoulli, `q L^4 / (8 EI)`, within 10 %.
#[test]
fn cantilever_tip_deflection_matches_euler_bernoulli() {
    for ei in [2e-4, 5e-4, 1e-3] {
        let segments = 15;
        let nodes = straight_nodes(Point3::new(0.2, 0.2, 0.2), Vector3::x(), segments);
        let mut setup = WorldSetup::bare(nodes);
        setup.clamped = true;
        setup.params.bending_stiffness_nm2 = ei;
        setup.params.torsional_stiffness_nm2 = 0.75 * ei;
        let mut world = World::new(setup);
        let z0 = world.cable.x[segments].z;
        // 3 s to settle, then the mean tip height over 0.5 s.
        for _ in 0..3000 {
            world.step();
        }
        let mut tip_z = 0.0;
        for _ in 0..500 {
            world.step();
            tip_z += world.cable.x[segments].z / 500.0;
        }
        let length = segments as f64 * world.cable.params.segment_length_m;
        let q = spec::cable::LINEAR_DENSITY_KG_PER_M * 9.81;
        let expected = q * length.powi(4) / (8.0 * ei);
        let measured = z0 - tip_z;
        let speed = world.cable.v[segments].norm();
        println!(
            "EI {ei}: tip deflection {measured:.5} m, Euler-Bernoulli {expected:.5} m, tip speed {speed:.2e}"
        );
        assert!(
            speed < 1e-2,
            "EI {ei}: the overhang never came to rest (tip speed {speed} m/s)"
        );
        assert!(
            (measured - expected).abs() < 0.1 * expected,
            "EI {ei}: tip deflection {measured} m is not within 10 % of {expected} m"
        );
    }
}

/// A straight cable held across the finger pads by a grasp of `F` starts to
/// slide through them when an axial pull exceeds `2 mu F` (two pads), within 10 %.
#[test]
fn gripped_cable_slides_at_twice_mu_times_grip_force() {
    for (grip_n, mu) in [(10.0, 1.0), (5.0, 0.8), (15.0, 1.2)] {
        let segments = 24;
        let z = 0.1;
        let nodes = straight_nodes(Point3::new(0.2, 0.2, z), Vector3::x(), segments);
        let mid = nodes[segments / 2];
        let mut setup = WorldSetup::bare(nodes);
        setup.friction.finger = mu;
        setup.tcp_in_board = tcp_down_at(Vector3::new(
            mid.x + 0.003,
            mid.y,
            z + spec::sim_model::PAD_CENTRE_Z_IN_TCP_M,
        ));
        setup.gripper_width_m = 0.012;
        // No gravity: the cable hangs in the fingers alone.
        setup.config.gravity = Vector3::zeros();
        let mut world = World::new(setup);
        grasp(&mut world, grip_n);
        let tcp = world.arm.physical_tcp_in_board();
        let held = segments / 2;
        let start_in_tcp = tcp.inverse() * Point3::from(world.cable.x[held]);
        let limit = 2.0 * mu * grip_n;
        let ramp_n_per_s = limit / 1.0;
        let mut slid_at = None;
        for step in 0..2000 {
            let pull = ramp_n_per_s * step as f64 * 1e-3;
            world.external_forces = vec![(segments, Vector3::new(pull, 0.0, 0.0))];
            world.step();
            let now_in_tcp =
                world.arm.physical_tcp_in_board().inverse() * Point3::from(world.cable.x[held]);
            if (now_in_tcp - start_in_tcp).norm() > 0.0005 {
                slid_at = Some(pull);
                break;
            }
        }
        let slid_at = slid_at.expect("the cable never slid through the fingers");
        println!("grip {grip_n} N, mu {mu}: slid at {slid_at:.2} N, 2 mu F = {limit:.2} N");
        assert!(
            (slid_at - limit).abs() < 0.1 * limit,
            "grip {grip_n} N, mu {mu}: slid at {slid_at} N, not within 10 % of {limit} N"
        );
    }
}

/// A cable lying on the board stays put: it drifts less than 0.1 mm over 10 s,
/// with and without sleeping.
#[test]
fn cable_resting_on_the_board_stays_put() {
    for sleeping in [false, true] {
        let segments = 30;
        let r = 0.5 * spec::cable::DIAMETER_M;
        // Straight and unstressed (the rod's rest shape is straight; a bent
        // cable without plastic memory would uncurl where friction cannot hold it).
        let nodes = straight_nodes(
            Point3::new(0.1, 0.1, r),
            Vector3::new(1.0, 0.4, 0.0),
            segments,
        );
        let mut setup = WorldSetup::bare(nodes.clone());
        setup.config.sleeping = sleeping;
        let mut world = World::new(setup);
        let mut worst: f64 = 0.0;
        for _ in 0..10_000 {
            world.step();
        }
        for (k, p) in nodes.iter().enumerate() {
            let d = (world.cable.x[k] - p.coords).norm();
            worst = worst.max(d);
        }
        println!(
            "sleeping {sleeping}: largest drift {worst:.2e} m, asleep {}",
            world.asleep_count()
        );
        assert!(
            worst < 1e-4,
            "sleeping {sleeping}: the cable drifted {worst} m in 10 s"
        );
    }
}

/// Lowers the holders by `speed` until `stop_height` or until the cable pushes
/// back on them with more than `press_n` (a force-limited press).
fn press_down(world: &mut World, speed: f64, stop_height: f64, press_n: f64, max_steps: usize) {
    for _ in 0..max_steps {
        let push: f64 = world.holders.iter().map(|h| h.force_n.z).sum();
        let lowest = world
            .holders
            .iter()
            .map(|h| h.target_in_board_m.z)
            .fold(f64::INFINITY, f64::min);
        if push > press_n || lowest <= stop_height {
            break;
        }
        for h in world.holders.iter_mut() {
            h.target_in_board_m.z -= speed * world.config.dt_s;
        }
        world.step();
    }
    // Let it settle where the press stopped.
    for _ in 0..300 {
        world.step();
    }
}

/// Depth of the shell's tip below the connector's top face, and whether every
/// shell corner lies inside the receptacle's walls (in F).
fn insertion(world: &World, connector: &PlacedFixture) -> (f64, bool) {
    let shell = world.snapshot().plug_shell_in_board;
    let frame = cablebt_core::frames::board_from_fixture(&connector.actual_pose);
    let [sx, sy, _] = spec::plug::SHELL_SIZE_M;
    let tip_in_f = frame.inverse() * (shell * Point3::origin());
    let depth = spec::connector::HEIGHT_M - tip_in_f.z;
    let tol = 2e-4;
    let inside = [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)]
        .iter()
        .all(|(a, b)| {
            let c = frame.inverse() * (shell * Point3::new(a * 0.5 * sx, b * 0.5 * sy, 0.0));
            c.x.abs() <= 0.5 * spec::connector::RECEPTACLE_X_M + tol
                && c.y.abs() <= 0.5 * spec::connector::RECEPTACLE_Y_M + tol
        });
    (depth, inside)
}

/// A plug hanging straight down on a short cable held above it, lowered onto
/// the connector the right way round (the keyed case is in `plug.rs`): it goes
/// in when aligned, and jams on the housing's top face
/// when 0.5 mm off across the 0.25 mm clearance, or turned 5 degrees.
#[test]
fn plug_enters_the_receptacle_only_when_aligned() {
    let connector = placed(FixtureType::Connector, 0.30, 0.20, 0.3);
    let frame = cablebt_core::frames::board_from_fixture(&connector.actual_pose);
    for (label, offset_x, yaw_deg, should_enter) in [
        ("aligned", 0.0, 0.0f64, true),
        ("0.5 mm off", 0.0005, 0.0, false),
        ("5 degrees off", 0.0, 5.0, false),
    ] {
        let segments = 6;
        let [_, _, sl] = spec::plug::SHELL_SIZE_M;
        let [_, _, ol] = spec::plug::OVERMOULD_SIZE_M;
        let tip_z = spec::connector::HEIGHT_M + 0.008;
        let attach = frame * Point3::new(offset_x, 0.0, 0.0);
        let attach = Point3::new(attach.x, attach.y, tip_z + sl + ol);
        let l = cablebt_sim::scenario::cable_segment_length_m();
        let top = attach + Vector3::z() * (segments as f64 * l);
        let nodes = straight_nodes(top, -Vector3::z(), segments);
        let mut setup = WorldSetup::bare(nodes);
        setup.fixtures = vec![connector.clone()];
        setup.plug = true;
        // The shell's width along the receptacle's x, turned by the test's
        // yaw, its y (the last frame's d1) along F's y: the right way round.
        let yaw = connector.actual_pose.yaw + yaw_deg.to_radians();
        setup.first_d1 = Vector3::new(-yaw.sin(), yaw.cos(), 0.0);
        let mut world = World::new(setup);
        world.holders = vec![hold(&world, 0), hold(&world, 1)];
        press_down(&mut world, 0.01, 0.0, 5.0, 4000);
        let (depth, inside) = insertion(&world, &connector);
        println!("{label}: shell depth {depth:.4} m, inside the walls {inside}");
        let entered = depth >= spec::success::INSERT_MIN_DEPTH_M && inside;
        assert_eq!(
            entered,
            should_enter,
            "{label}: the plug {} (depth {depth} m, inside {inside})",
            if should_enter {
                "never went in"
            } else {
                "went in though it should jam"
            }
        );
    }
}

/// A straight cable held above a slot on both sides and pressed down lands in
/// the channel when aligned with it, and rests on the walls when 3 mm off.
#[test]
fn cable_pressed_over_the_slot_lands_in_the_channel_only_when_aligned() {
    let slot = placed(FixtureType::Slot, 0.30, 0.20, 0.0);
    for (label, offset_y, should_land) in [("aligned", 0.0, true), ("3 mm off", 0.003, false)] {
        let segments = 20;
        let l = cablebt_sim::scenario::cable_segment_length_m();
        let start = Point3::new(0.30 - 0.5 * segments as f64 * l, 0.20 + offset_y, 0.032);
        let nodes = straight_nodes(start, Vector3::x(), segments);
        let mut world = World::new(WorldSetup {
            fixtures: vec![slot.clone()],
            ..WorldSetup::bare(nodes)
        });
        // Held like a gripper holds it: two nodes on each side, 1 cm beyond the
        // walls' ends, which also fixes the cable's direction there.
        let near =
            ((0.5 * segments as f64 * l - spec::slot::HALF_LENGTH_M - 0.01) / l).floor() as usize;
        world.holders = vec![
            hold(&world, near - 1),
            hold(&world, near),
            hold(&world, segments - near),
            hold(&world, segments - near + 1),
        ];
        let floor = spec::slot::FLOOR_Z_M + 0.5 * spec::cable::DIAMETER_M;
        press_down(&mut world, 0.01, floor, 0.5, 4000);
        let frame = cablebt_core::frames::board_from_fixture(&slot.actual_pose);
        // Length of centreline inside the channel, sampled every 0.5 mm.
        let line = &world.cable.x;
        let mut inside = 0.0;
        for j in 0..segments {
            for i in 0..14 {
                let p = line[j] + (line[j + 1] - line[j]) * ((i as f64 + 0.5) / 14.0);
                let f = frame.inverse() * Point3::from(p);
                if f.x.abs() <= spec::slot::HALF_LENGTH_M
                    && f.y.abs() <= spec::success::SLOT_MAX_ABS_Y_M
                    && f.z <= spec::success::SLOT_MAX_Z_M
                {
                    inside += l / 14.0;
                }
            }
        }
        let lowest_over_slot = line
            .iter()
            .filter(|p| (p.x - 0.30).abs() < spec::slot::HALF_LENGTH_M)
            .map(|p| p.z)
            .fold(f64::INFINITY, f64::min);
        println!(
            "{label}: {inside:.4} m inside the channel, lowest point over the slot z = {lowest_over_slot:.4}"
        );
        let landed = inside >= spec::success::SLOT_MIN_INSIDE_LENGTH_M;
        assert_eq!(
            landed, should_land,
            "{label}: inside length {inside} m, lowest z {lowest_over_slot}"
        );
        if !should_land {
            assert!(
                lowest_over_slot > spec::slot::WALL_HEIGHT_M - spec::slot::CHAMFER_DEPTH_M,
                "{label}: the cable sank to z = {lowest_over_slot} instead of resting on the walls"
            );
        }
    }
}

/// A cable clamped on the board and pulled around a peg just above the board
/// wraps the shaft and stays under the cap, also after it is let go.
#[test]
fn cable_pulled_around_a_peg_stays_under_the_cap() {
    let r = 0.5 * spec::cable::DIAMETER_M;
    let peg_y = 0.20 + spec::pivot::SHAFT_RADIUS_M + r + 0.0005;
    let peg = placed(FixtureType::Pivot, 0.20, peg_y, 0.0);
    let segments = 30;
    let nodes = straight_nodes(Point3::new(0.10, 0.20, r), Vector3::x(), segments);
    let mut setup = WorldSetup::bare(nodes);
    setup.fixtures = vec![peg.clone()];
    setup.clamped = true;
    let mut world = World::new(setup);
    // Slack enough for the wrap: the held point sits 5 cm from the peg.
    let held = 28;
    let centre = Vector3::new(0.20, peg_y, 0.0);
    let start = world.cable.x[held] - centre;
    let radius = 0.05;
    let a0 = start.y.atan2(start.x);
    world.holders = vec![hold(&world, held)];
    // Then sweep it counter-clockwise round the peg by 150 degrees at 0.5 rad/s.
    // Lift the held point to 10 mm and bring it 5 cm from the peg.
    let first = centre + Vector3::new(radius * a0.cos(), radius * a0.sin(), 0.010);
    let from = world.cable.x[held];
    for step in 0..=400 {
        world.holders[0].target_in_board_m = from + (first - from) * (step as f64 / 400.0);
        world.step();
    }
    let sweep = 150f64.to_radians();
    let steps = (sweep / 0.5 / world.config.dt_s) as usize;
    for step in 0..=steps {
        let a = a0 + sweep * step as f64 / steps as f64;
        world.holders[0].target_in_board_m =
            centre + Vector3::new(radius * a.cos(), radius * a.sin(), 0.010);
        world.step();
        let highest = highest_near_peg(&world, &centre);
        assert!(
            highest < spec::pivot::SHAFT_HEIGHT_M,
            "while wrapping, the cable rose to z = {highest} near the shaft, over the cap's underside"
        );
    }
    let turned = tangent_turn(&world, held);
    println!("wrapped: tangent turned {:.1} deg", turned.to_degrees());
    assert!(
        turned > 120f64.to_radians(),
        "the cable turned only {} deg round the peg",
        turned.to_degrees()
    );
    // Take up the slack: draw the held point away from the peg until the cable
    // pulls back with 1 N.
    for _ in 0..3000 {
        if world.holders[0].force_n.norm() > 1.0 {
            break;
        }
        let away = world.holders[0].target_in_board_m - centre;
        let away = Vector3::new(away.x, away.y, 0.0).normalize();
        world.holders[0].target_in_board_m += away * (0.02 * world.config.dt_s);
        world.step();
    }
    println!(
        "taut: {:.2} N on the held point",
        world.holders[0].force_n.norm()
    );
    // Pull up and away: the held point rises above the cap's top, as long as
    // the pull stays under 20 N.
    for _ in 0..2000 {
        if world.holders[0].force_n.norm() < 20.0 {
            world.holders[0].target_in_board_m.z += 0.05 * world.config.dt_s;
        }
        world.step();
        let highest = highest_near_peg(&world, &centre);

        assert!(
            highest < spec::pivot::SHAFT_HEIGHT_M,
            "pulled up, the cable rose to z = {highest} near the shaft, over the cap's underside"
        );
    }
    println!(
        "pulled up with {:.2} N on the held point",
        world.holders[0].force_n.norm()
    );
    // Then from almost straight above: the held point goes to 2 cm from the axis
    // and 8 cm up, so the cable runs up the shaft into the cap.
    let from = world.holders[0].target_in_board_m;
    let dir = Vector3::new(from.x - centre.x, from.y - centre.y, 0.0).normalize();
    let to = centre + dir * 0.02 + Vector3::new(0.0, 0.0, 0.08);
    for step in 0..=3000 {
        if world.holders[0].force_n.norm() < 20.0 {
            world.holders[0].target_in_board_m = from + (to - from) * (step as f64 / 3000.0);
        }
        world.step();
        let highest = highest_near_peg(&world, &centre);
        assert!(
            highest < spec::pivot::SHAFT_HEIGHT_M,
            "pulled from above, the cable rose to z = {highest} near the shaft, over the cap's underside"
        );
    }
    let pulled_high = highest_near_peg(&world, &centre);
    println!(
        "pulled up: highest point near the shaft z = {pulled_high:.4} (cap underside at {})",
        spec::pivot::SHAFT_HEIGHT_M
    );
    world.holders.clear();
    for _ in 0..1000 {
        world.step();
    }
    let highest = highest_near_peg(&world, &centre);
    println!("after release: highest point near the shaft z = {highest:.4}");
    assert!(
        highest < spec::pivot::SHAFT_HEIGHT_M,
        "after release the cable rose to z = {highest}, over the cap's underside"
    );
}

/// How far the cable's tangent turns counter-clockwise between node 0 and `last`, rad.
fn tangent_turn(world: &World, last: usize) -> f64 {
    let heading = |j: usize| {
        let d = world.cable.x[j + 1] - world.cable.x[j];
        d.y.atan2(d.x)
    };
    (1..last)
        .map(|j| cablebt_core::frames::wrap_angle(heading(j) - heading(j - 1)))
        .sum()
}

fn highest_near_peg(world: &World, centre: &Vector3<f64>) -> f64 {
    world
        .cable
        .x
        .iter()
        .filter(|p| {
            ((p.x - centre.x).powi(2) + (p.y - centre.y).powi(2)).sqrt()
                < spec::pivot::CAP_RADIUS_M + 0.002
        })
        .map(|p| p.z)
        .fold(0.0, f64::max)
}

/// A cable on the board that turns a right angle just ahead of loosely caged
/// fingers (8.7 mm apart, the fingertips 0.5 mm up) comes round the finger's
/// end as the fingers slide on past the bend and sideways (as round a peg):
/// the bend is pushed along the board, the chain stretches under 5 % and the
/// fingers meet under 5 N. Measured: rounded edges 4.1 % and 4.1 N; with
/// square corners (`FINGER_EDGE_RADIUS_M` near 0) 6.2 % and 6.0 N, the chain
/// caught in the crook of the two segments about the corner.
#[test]
fn a_cable_turning_just_ahead_of_a_loose_cage_slides_round_the_fingers_end() {
    const SIDE: f64 = 0.7;
    let r = 0.5 * spec::cable::DIAMETER_M;
    let l = cablebt_sim::scenario::cable_segment_length_m();
    // Straight along +x from a clamped end, then a right-angle turn to -y
    // over three nodes, then straight on.
    let mut nodes = vec![Point3::new(0.10, 0.20, r)];
    let mut heading = 0.0f64;
    for k in 0..34 {
        if (16..19).contains(&k) {
            heading -= std::f64::consts::FRAC_PI_2 / 3.0;
        }
        let last = nodes[nodes.len() - 1];
        nodes.push(last + Vector3::new(heading.cos(), heading.sin(), 0.0) * l);
    }
    let bend = nodes[16];
    let mut setup = WorldSetup::bare(nodes);
    setup.clamped = true;
    setup.params.segment_length_m = l;
    // The fingers' front end 5 mm short of the bend, T's x along the cable.
    let start = Vector3::new(bend.x - 0.015, bend.y, 0.0005);
    setup.tcp_in_board = tcp_down_at(start);
    setup.gripper_width_m = 0.0087;
    let mut world = World::new(setup);
    let (mut worst_force, mut worst_stretch) = (0.0f64, 0.0f64);
    // Slide 30 mm on at 10 mm/s, then hold a second.
    let steps = (3.0 / world.config.dt_s) as usize;
    for step in 0..=steps + steps / 3 {
        let s = 0.030 * (step.min(steps) as f64 / steps as f64);
        world
            .arm
            .stream(tcp_down_at(start + Vector3::new(s, SIDE * s, 0.0)));
        world.step();
        worst_force = worst_force.max(world.arm.wrench_in_board.force_n.norm());
        for w in world.cable.x.windows(2) {
            worst_stretch = worst_stretch.max((w[1] - w[0]).norm() / l - 1.0);
        }
        assert!(
            world.arm.stop_reason.is_none(),
            "the arm stopped protectively {:.2} s into the slide: {:?}",
            step as f64 * world.config.dt_s,
            world.arm.stop_reason
        );
    }
    println!(
        "largest force on the fingers {worst_force:.2} N, largest stretch {:.1} %",
        worst_stretch * 100.0
    );
    assert!(worst_force < 5.0, "the fingers met {worst_force} N");
    assert!(
        worst_stretch < 0.05,
        "a segment stretched {:.1} %",
        worst_stretch * 100.0
    );
}
