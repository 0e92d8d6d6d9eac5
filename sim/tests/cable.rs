//! The cable's material and contacts: the elastic-plastic set (the spec's
//! springback check over the drawn yield range), a wrap held by tension, and
//! the cable's contact with itself and with its plug.
//!
//! Each test builds a small world of its own; the loops are bounded and every
//! figure is printed (`--nocapture`).

use nalgebra::{Point3, Vector3};

use cablebt_core::{FixtureType, spec};
use cablebt_sim::PlacedFixture;
use cablebt_sim::physics::cable::RodParams;
use cablebt_sim::physics::world::{World, WorldSetup, straight_nodes};

mod common;
use common::hold;

fn peg(x: f64, y: f64) -> PlacedFixture {
    common::placed(FixtureType::Pivot, x, y, 0.0)
}

/// How far the cable's tangent turns counter-clockwise from segment `first` to
/// segment `last`, rad.
fn tangent_turn(world: &World, first: usize, last: usize) -> f64 {
    let heading = |j: usize| {
        let d = world.cable.x[j + 1] - world.cable.x[j];
        d.y.atan2(d.x)
    };
    (first + 1..=last)
        .map(|j| cablebt_core::frames::wrap_angle(heading(j) - heading(j - 1)))
        .sum()
}

/// Distance in the board plane from the peg's axis to the nearest node, m.
fn nearest_to_axis(world: &World, centre: &Vector3<f64>) -> f64 {
    world
        .cable
        .x
        .iter()
        .map(|p| ((p.x - centre.x).powi(2) + (p.y - centre.y).powi(2)).sqrt())
        .fold(f64::INFINITY, f64::min)
}

/// A straight cable on the board running past a peg (the peg on its left, the
/// cable 0.5 mm off the shaft); `yield_per_m` its yield curvature. Node 0 is
/// clamped if `clamped`.
fn cable_past_peg(yield_per_m: f64, segments: usize, clamped: bool) -> (World, Vector3<f64>) {
    let r = 0.5 * spec::cable::DIAMETER_M;
    let peg_y = 0.20 + spec::pivot::SHAFT_RADIUS_M + r + 0.0005;
    let nodes = straight_nodes(Point3::new(0.10, 0.20, r), Vector3::x(), segments);
    let mut setup = WorldSetup::bare(nodes);
    let ei = spec::cable::BENDING_STIFFNESS_NOMINAL_NM2;
    setup.params = RodParams::cable(ei, spec::cable::TORSION_OVER_BENDING * ei)
        .with_yield_curvature(yield_per_m);
    setup.fixtures = vec![peg(0.20, peg_y)];
    setup.clamped = clamped;
    (World::new(setup), Vector3::new(0.20, peg_y, 0.0))
}

/// Sweeps the last node counter-clockwise round the peg at 0.5 rad/s, its
/// distance from the axis steered so that the cable pulls back with about
/// `tension_n`, until the cable's tangent has turned `wrap` (from segment
/// `first` to the last); returns the turn reached.
fn wrap_free_end(
    world: &mut World,
    centre: &Vector3<f64>,
    first: usize,
    wrap: f64,
    tension_n: f64,
) -> f64 {
    let last_node = world.cable.nodes() - 1;
    let last_seg = world.cable.segments() - 1;
    let holder = world.holders.len();
    world.holders.push(hold(world, last_node));
    let start = world.cable.x[last_node] - centre;
    let mut angle = start.y.atan2(start.x);
    let mut radius = (start.x * start.x + start.y * start.y).sqrt();
    let z = world.cable.x[last_node].z;
    let dt = world.config.dt_s;
    for _ in 0..20_000 {
        if tangent_turn(world, first, last_seg) >= wrap {
            break;
        }
        let pull = world.holders[holder].force_n.norm();
        radius += 0.02 * dt * ((tension_n - pull) / tension_n).clamp(-1.0, 1.0);
        angle += 0.5 * dt;
        world.holders[holder].target_in_board_m =
            centre + Vector3::new(radius * angle.cos(), radius * angle.sin(), z);
        world.step();
    }
    // Held there a moment.
    for _ in 0..200 {
        world.step();
    }
    tangent_turn(world, first, last_seg)
}

/// Tension the free end is wrapped with, N: enough to lay the cable on the
/// shaft (its bending length `sqrt(EI / T)` under 6 mm, against the 8 mm
/// centreline radius).
const WRAP_TENSION_N: f64 = 15.0;

/// The spec's springback check on a cable of yield `yield_per_m`: its free end
/// wrapped about 165 degrees round a shaft (centreline curvature 125 1/m), let
/// go; the fraction of the turn kept after 3 s.
fn springback(yield_per_m: f64) -> (f64, f64, f64) {
    let (mut world, centre) = cable_past_peg(yield_per_m, 24, true);
    let last_seg = world.cable.segments() - 1;
    let held = wrap_free_end(
        &mut world,
        &centre,
        0,
        spec::cable::SPRINGBACK_CHECK_WRAP_RAD,
        WRAP_TENSION_N,
    );
    // The wrap's curvature: the largest bend between neighbouring segments.
    let l = world.cable.params.segment_length_m;
    let curvature = (1..world.cable.segments())
        .map(|j| {
            let a = (world.cable.x[j] - world.cable.x[j - 1]).normalize();
            let b = (world.cable.x[j + 1] - world.cable.x[j]).normalize();
            a.angle(&b) / l
        })
        .fold(0.0, f64::max);
    world.holders.clear();
    let steps = (spec::cable::SPRINGBACK_CHECK_AFTER_S / world.config.dt_s).round() as usize;
    for _ in 0..steps {
        world.step();
    }
    let kept = tangent_turn(&world, 0, last_seg);
    (held, kept / held, curvature)
}

/// The spec's check: a nominal cable keeps between 5 % and 40 % of its turn.
#[test]
fn nominal_cable_keeps_part_of_a_wrap_when_let_go() {
    let (held, kept, curvature) = springback(spec::cable::YIELD_CURVATURE_NOMINAL_PER_M);
    println!(
        "nominal yield {} 1/m: wrapped {:.1} deg (sharpest bend {curvature:.0} 1/m), kept {:.1} % after {} s",
        spec::cable::YIELD_CURVATURE_NOMINAL_PER_M,
        held.to_degrees(),
        100.0 * kept,
        spec::cable::SPRINGBACK_CHECK_AFTER_S
    );
    assert!(
        held > spec::cable::SPRINGBACK_CHECK_WRAP_RAD - 5f64.to_radians(),
        "the wrap reached only {} deg",
        held.to_degrees()
    );
    let (lo, hi) = spec::cable::SPRINGBACK_CHECK_KEPT_FRACTION;
    assert!(
        (lo..=hi).contains(&kept),
        "a nominal cable kept {:.1} % of its turn, outside [{:.0} %, {:.0} %]",
        100.0 * kept,
        100.0 * lo,
        100.0 * hi
    );
}

/// The kept fraction over the drawn yield range runs from about 50 % down to
/// about none, never rising with the yield.
#[test]
fn kept_fraction_falls_over_the_drawn_yield_range() {
    let (lo, hi) = spec::cable::YIELD_CURVATURE_RANGE_PER_M;
    let mut previous = f64::INFINITY;
    let mut kept_at = Vec::new();
    for i in 0..5 {
        let y = lo + (hi - lo) * i as f64 / 4.0;
        let (held, kept, curvature) = springback(y);
        println!(
            "yield {y:>5.1} 1/m: wrapped {:.1} deg (sharpest bend {curvature:.0} 1/m), kept {:.1} %",
            held.to_degrees(),
            100.0 * kept
        );
        assert!(
            (-0.02..=0.55).contains(&kept),
            "yield {y} 1/m kept {:.1} % of its turn",
            100.0 * kept
        );
        assert!(
            kept <= previous + 0.03,
            "yield {y} 1/m kept {:.1} %, more than the softer cable's {:.1} %",
            100.0 * kept,
            100.0 * previous
        );
        previous = kept;
        kept_at.push(kept);
    }
    assert!(
        kept_at[0] > 0.25,
        "the softest drawn cable kept only {:.1} %",
        100.0 * kept_at[0]
    );
    assert!(
        kept_at[4] < 0.05,
        "the hardest drawn cable kept {:.1} %",
        100.0 * kept_at[4]
    );
}

/// A wrap pulled from both sides with a modest tension stays wound round the
/// shaft: it holds by tension, not by the set.
#[test]
fn wrap_holds_under_tension_from_both_sides() {
    let (mut world, centre) = cable_past_peg(spec::cable::YIELD_CURVATURE_NOMINAL_PER_M, 24, false);
    let last_seg = world.cable.segments() - 1;
    world.holders.push(hold(&world, 0));
    let wrap = wrap_free_end(&mut world, &centre, 0, 165f64.to_radians(), 0.2);
    // Both holders pull outward from the peg until the cable pulls back with
    // 0.5 N, and keep that tension for 2 s.
    let tension = 0.5;
    let dt = world.config.dt_s;
    let mut low = f64::INFINITY;
    for step in 0..3000 {
        for i in 0..2 {
            let hd = &mut world.holders[i];
            let away = hd.target_in_board_m - centre;
            let away = Vector3::new(away.x, away.y, 0.0).normalize();
            let speed = 0.005 * (tension - hd.force_n.norm()).clamp(-1.0, 1.0);
            hd.target_in_board_m += away * (speed * dt);
        }
        world.step();
        if step >= 1000 {
            low = low.min(tangent_turn(&world, 0, last_seg));
        }
    }
    let forces = [
        world.holders[0].force_n.norm(),
        world.holders[1].force_n.norm(),
    ];
    let gap = nearest_to_axis(&world, &centre)
        - spec::pivot::SHAFT_RADIUS_M
        - 0.5 * spec::cable::DIAMETER_M;
    println!(
        "wrapped {:.1} deg; under {:.2} N and {:.2} N for 2 s the turn stayed above {:.1} deg; nearest node {:.2} mm off the shaft",
        wrap.to_degrees(),
        forces[0],
        forces[1],
        low.to_degrees(),
        1e3 * gap
    );
    assert!(
        low >= wrap - 10f64.to_radians(),
        "the wrap unwound to {} deg from {} deg",
        low.to_degrees(),
        wrap.to_degrees()
    );
    assert!(gap < 0.001, "the cable left the shaft ({gap} m off)");
    assert!(
        forces.iter().all(|f| *f > 0.2 && *f < 1.0),
        "the tension was not held near {tension} N: {forces:?}"
    );
}

/// Nodes spaced exactly `l` apart (chord) along the polyline `dense`.
fn resample(dense: &[Vector3<f64>], l: f64) -> Vec<Point3<f64>> {
    let mut nodes = vec![dense[0]];
    let mut k = 1;
    while k < dense.len() {
        let last = *nodes.last().unwrap_or(&dense[0]);
        if (dense[k] - last).norm() < l {
            k += 1;
            continue;
        }
        // Between dense[k - 1] and dense[k]: the point at distance l from last.
        let (a, b) = (dense[k - 1], dense[k]);
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..50 {
            let mid = 0.5 * (lo + hi);
            if (a + (b - a) * mid - last).norm() < l {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        nodes.push(a + (b - a) * lo);
    }
    nodes.into_iter().map(Point3::from).collect()
}

/// A dense path: straight runs and horizontal arcs, with a height profile
/// given along the arc length.
struct Path {
    points: Vec<Vector3<f64>>,
    heading: f64,
}

impl Path {
    fn new(start: Vector3<f64>, heading: f64) -> Path {
        Path {
            points: vec![start],
            heading,
        }
    }
    fn last(&self) -> Vector3<f64> {
        self.points[self.points.len() - 1]
    }
    /// `length` m ahead, the height going linearly to `z_end`.
    fn straight(&mut self, length: f64, z_end: f64) {
        let p = self.last();
        let n = (length / 1e-4).ceil() as usize;
        for i in 1..=n {
            let f = i as f64 / n as f64;
            self.points.push(Vector3::new(
                p.x + length * f * self.heading.cos(),
                p.y + length * f * self.heading.sin(),
                p.z + (z_end - p.z) * f,
            ));
        }
    }
    /// An arc of `radius` turning by `turn` (counter-clockwise when positive).
    fn arc(&mut self, radius: f64, turn: f64, z_end: f64) {
        let p = self.last();
        let side = turn.signum();
        let normal = self.heading + side * std::f64::consts::FRAC_PI_2;
        let centre = Vector3::new(
            p.x + radius * normal.cos(),
            p.y + radius * normal.sin(),
            0.0,
        );
        let a0 = normal + std::f64::consts::PI;
        let n = (radius * turn.abs() / 1e-4).ceil() as usize;
        for i in 1..=n {
            let f = i as f64 / n as f64;
            let a = a0 + turn * f;
            let smooth = f * f * (3.0 - 2.0 * f);
            self.points.push(Vector3::new(
                centre.x + radius * a.cos(),
                centre.y + radius * a.sin(),
                p.z + (z_end - p.z) * smooth,
            ));
        }
        self.heading += turn;
    }
}

/// Smallest distance between the centrelines of segments at least `skip + 1`
/// apart along the chain, m.
fn closest_far_segments(world: &World, skip: usize) -> f64 {
    let x = &world.cable.x;
    let n = world.cable.segments();
    let mut best = f64::INFINITY;
    for i in 0..n {
        for j in i + skip + 1..n {
            // Dense sampling is plenty for a printed figure.
            for a in 0..8 {
                let p = x[i] + (x[i + 1] - x[i]) * (a as f64 / 7.0);
                for b in 0..8 {
                    let q = x[j] + (x[j + 1] - x[j]) * (b as f64 / 7.0);
                    best = best.min((p - q).norm());
                }
            }
        }
    }
    best
}

/// Two crossing stretches of one cable, the upper pressed down onto the lower
/// with 1.5 N: the closest approach of their centrelines and the lowest pressed
/// node's height, m; with or without the cable's contacts.
fn press_crossing(contacts: bool) -> (f64, f64) {
    let r = 0.5 * spec::cable::DIAMETER_M;
    let l = cablebt_sim::scenario::cable_segment_length_m();
    let upper_z = 3.0 * r + 0.003;
    // Along +x on the board, a 270-degree turn to the left rising to upper_z,
    // then across the first stretch at right angles (over x = 0.19, y = 0.20).
    let mut path = Path::new(Vector3::new(0.10, 0.20, r), 0.0);
    path.straight(0.12, r);
    path.arc(0.03, 1.5 * std::f64::consts::PI, upper_z);
    path.straight(0.08, upper_z);
    let nodes = resample(&path.points, l);
    let mut world = World::new(WorldSetup::bare(nodes));
    world.cable_contacts.enabled = contacts;
    // Three nodes of the upper stretch nearest the crossing, 0.5 N down on each.
    let mut upper: Vec<usize> = (0..world.cable.nodes())
        .filter(|&k| world.cable.x[k].z > 2.5 * r)
        .collect();
    let crossing = Vector3::new(0.19, 0.20, upper_z);
    upper.sort_by(|&a, &b| {
        (world.cable.x[a] - crossing)
            .norm()
            .total_cmp(&(world.cable.x[b] - crossing).norm())
    });
    upper.truncate(3);
    assert_eq!(upper.len(), 3, "no upper stretch over the crossing");
    let press = Vector3::new(0.0, 0.0, -0.5);
    world.external_forces = upper.iter().map(|&k| (k, press)).collect();
    let mut closest = f64::INFINITY;
    let steps = 2000;
    for step in 0..steps {
        world.step();
        if step % 50 == 0 || step + 1 == steps {
            closest = closest.min(closest_far_segments(&world, 3));
        }
    }
    let crossing_z = upper
        .iter()
        .map(|&k| world.cable.x[k].z)
        .fold(f64::INFINITY, f64::min);
    println!(
        "contacts {contacts}: upper stretch pressed down with {:.1} N: closest centrelines {:.2} mm (diameter {:.1} mm), pressed nodes at z >= {:.2} mm (lower stretch's top at {:.1} mm)",
        -3.0 * press.z,
        1e3 * closest,
        1e3 * spec::cable::DIAMETER_M,
        1e3 * crossing_z,
        1e3 * spec::cable::DIAMETER_M
    );
    (closest, crossing_z)
}

/// Two crossing stretches pressed together do not pass through each other
/// (and do without the cable's contacts).
#[test]
fn crossing_stretches_pressed_together_do_not_pass_through() {
    let r = 0.5 * spec::cable::DIAMETER_M;
    let (closest, crossing_z) = press_crossing(true);
    assert!(
        closest > spec::cable::DIAMETER_M - 0.0005,
        "the stretches came within {closest} m of each other"
    );
    assert!(
        crossing_z > 1.5 * r,
        "the pressed nodes ended at z = {crossing_z}, through the lower stretch"
    );
    let (closest, crossing_z) = press_crossing(false);
    assert!(
        closest < spec::cable::DIAMETER_M - 0.001 || crossing_z < 1.5 * r,
        "without the cable's contacts the stretches still did not meet ({closest} m, z {crossing_z} m)"
    );
}

/// A stretch of cable dropped onto its own plug lying on the board: the
/// plug's top and the lowest centreline height of the stretch over it, m;
/// with or without the cable's contacts.
fn drop_onto_plug(contacts: bool) -> (f64, Option<f64>) {
    let l = cablebt_sim::scenario::cable_segment_length_m();
    // The plug 1 mm above the board, lying on a wide face.
    let axis_z = 0.5 * spec::plug::OVERMOULD_SIZE_M[1] + 0.001;
    let drop_z = 0.015;
    // A stretch at drop_z along +x over y = 0.185, level turns back round to
    // head +y at x = 0.24, then straight down to the plug's height and level
    // for the last 8 mm: the plug (from y = 0.17) lies under the stretch. The
    // turns are level and the descent in one vertical plane, so the transported
    // frames keep d1 vertical.
    let mut path = Path::new(Vector3::new(0.15, 0.185, drop_z), 0.0);
    path.straight(0.15, drop_z);
    path.arc(0.03, -std::f64::consts::PI, drop_z);
    path.straight(0.045, drop_z);
    path.arc(0.015, -std::f64::consts::FRAC_PI_2, drop_z);
    path.straight(0.022, axis_z);
    path.straight(0.008, axis_z);
    let nodes = resample(&path.points, l);
    let mut setup = WorldSetup::bare(nodes);
    setup.plug = true;
    let mut world = World::new(setup);
    world.cable_contacts.enabled = contacts;
    let Some(plug) = world.cable.plug.as_ref() else {
        panic!("no plug");
    };
    let plug_start = plug.com;
    for _ in 0..2000 {
        world.step();
    }
    // The plug's highest corner now.
    let Some(plug) = world.cable.plug.as_ref() else {
        panic!("no plug");
    };
    let plug_centre = plug.com;
    let shell = plug.shell_in_board();
    let plug_top = cablebt_sim::physics::contacts::plug_boxes()
        .iter()
        .map(|(c, h)| {
            (0..8)
                .map(|i| {
                    let corner = Vector3::new(
                        if i & 1 == 0 { -h.x } else { h.x },
                        if i & 2 == 0 { -h.y } else { h.y },
                        if i & 4 == 0 { -h.z } else { h.z },
                    );
                    (shell * Point3::from(c + corner)).z
                })
                .fold(f64::NEG_INFINITY, f64::max)
        })
        .fold(f64::NEG_INFINITY, f64::max);
    // The lowest point of the stretch right over the plug.
    let n_seg = world.cable.segments();
    let over: Vec<f64> = (0..n_seg.saturating_sub(6))
        .map(|k| world.cable.x[k])
        .filter(|p| (p.x - plug_centre.x).abs() < 0.004 && (p.y - plug_centre.y).abs() < 0.008)
        .map(|p| p.z)
        .collect();
    let rest_z = over.iter().copied().fold(f64::INFINITY, f64::min);
    let plug_moved = (plug_centre - plug_start).norm();
    println!(
        "contacts {contacts}: plug top at z = {:.2} mm; the stretch over it rests at centreline z = {:.2} mm ({} nodes over it); the plug moved {:.1} mm",
        1e3 * plug_top,
        1e3 * rest_z,
        over.len(),
        1e3 * plug_moved
    );
    (plug_top, (!over.is_empty()).then_some(rest_z))
}

/// A stretch of cable dropped onto its own plug lying on the board rests on it
/// (and sinks through it without the cable's contacts).
#[test]
fn cable_dropped_onto_the_plug_rests_on_it() {
    let r = 0.5 * spec::cable::DIAMETER_M;
    let (plug_top, rest_z) = drop_onto_plug(true);
    let Some(rest_z) = rest_z else {
        panic!("no node of the stretch lies over the plug");
    };
    assert!(
        rest_z > plug_top + r - 0.001,
        "the stretch sank to z = {rest_z} over the plug whose top is at {plug_top}"
    );
    let (plug_top, rest_z) = drop_onto_plug(false);
    assert!(
        rest_z.is_none_or(|z| z < plug_top),
        "without the cable's contacts the stretch still rests at z = {rest_z:?} over the plug's top at {plug_top}"
    );
}

/// Whether a route's last pivot can hold once the task ends. A task's cable
/// is longer than its route (1 m against 0.63 to 0.80 m between the fixtures'
/// centres on the six standard boards), so once the plug is in, the cable
/// beyond the last fixture lies slack. The cable comes clamped from the START side, is wound round the shaft
/// under the 0.5 N a primitive keeps, and the end beyond it is let go. This
/// prints the turn each nominal cable keeps over the drawn yield range. It
/// asserts only that the turn is kept at most in part: a slack side keeps only
/// the set, never the whole wound turn.
#[test]
#[ignore = "an experiment: prints what a last pivot keeps with a slack side (cargo test --release -p cablebt-sim --test cable -- --ignored --nocapture)"]
fn a_wrap_with_a_slack_side_keeps_only_its_set() {
    let (lo, hi) = spec::cable::YIELD_CURVATURE_RANGE_PER_M;
    for (wrap_deg, tension_n) in [(90.0f64, 0.5), (90.0, 5.0), (90.0, 15.0), (165.0, 15.0)] {
        for y in [lo, 0.5 * (lo + hi), hi] {
            let (mut world, centre) = cable_past_peg(y, 40, true);
            let last_seg = world.cable.segments() - 1;
            let held = wrap_free_end(&mut world, &centre, 0, wrap_deg.to_radians(), tension_n);
            world.holders.clear();
            let steps = (3.0 / world.config.dt_s).round() as usize;
            for _ in 0..steps {
                world.step();
            }
            let kept = tangent_turn(&world, 0, last_seg);
            let gap = nearest_to_axis(&world, &centre)
                - spec::pivot::SHAFT_RADIUS_M
                - 0.5 * spec::cable::DIAMETER_M;
            println!(
                "asked {wrap_deg:.0} deg at {tension_n} N, yield {y:.0} 1/m: wound {:.1} deg, kept {:.1} deg ({:.0} %) 3 s after the far side went slack; nearest node {:.1} mm off the shaft",
                held.to_degrees(),
                kept.to_degrees(),
                100.0 * kept / held,
                1e3 * gap
            );
            assert!(kept < held, "the slack wrap kept all its turn");
        }
    }
}

/// A free straight cable lying on the board, pushed sideways 60 mm at its
/// middle by a finger, its face or its end leading. Board friction (mu 0.4 of
/// 0.25 N/m) can bend a cable of EI 5e-4 N m^2 only gently: a beam on a
/// friction bed, dragged, carries at most about q L^2 / 8 (0.02 N m over this
/// 0.8 m), a curvature under 40 1/m. (The tight turn round a finger's end
/// that the pivot's and slot's slides meet needs more than the bed: the
/// fingers' cage holding the cable's line at the gap's mouth.)
#[test]
fn a_cable_pushed_sideways_by_a_finger_bends_only_gently() {
    use cablebt_sim::physics::world::tcp_down_at;
    let r = 0.5 * spec::cable::DIAMETER_M;
    for (label, yaw) in [
        ("face leading", 0.0),
        ("end leading", std::f64::consts::FRAC_PI_2),
    ] {
        let nodes = straight_nodes(Point3::new(0.10, 0.20, r), Vector3::x(), 114);
        let mut setup = WorldSetup::bare(nodes);
        let mut tcp = tcp_down_at(Vector3::new(0.50, 0.17, 0.0005));
        tcp.rotation =
            nalgebra::UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw) * tcp.rotation;
        setup.tcp_in_board = tcp;
        setup.gripper_width_m = 0.03;
        let mut world = World::new(setup);
        world.arm.stream(tcp);
        for _ in 0..100 {
            world.step();
        }
        let dt = world.config.dt_s;
        let mut t = world.arm.physical_tcp_in_board();
        let mut peak: f64 = 0.0;
        for _ in 0..(0.06 / 0.01 / dt) as usize {
            t.translation.vector.y += 0.01 * dt;
            world.arm.stream(t);
            world.step();
            peak = peak.max(world.tcp_wrench_in_board.force_n.norm());
        }
        for _ in 0..300 {
            world.step();
        }
        let l = world.cable.params.segment_length_m;
        let (mut sharpest, mut at) = (0.0_f64, 0);
        for j in 1..world.cable.segments() {
            let a = world.cable.x[j] - world.cable.x[j - 1];
            let b = world.cable.x[j + 1] - world.cable.x[j];
            let k = a.angle(&b) / l;
            if k > sharpest {
                (sharpest, at) = (k, j);
            }
        }
        let moved: f64 = (0..world.cable.nodes())
            .map(|k| (world.cable.x[k].y - 0.20).abs())
            .fold(0.0, f64::max);
        println!(
            "{label}: sharpest bend {sharpest:.1} 1/m at node {at} ({:.0} mm from the pushed point), most moved {:.1} mm, wrench peak {peak:.2} N",
            (world.cable.x[at].x - 0.50) * 1e3,
            moved * 1e3
        );
        assert!(
            sharpest < 40.0,
            "{label}: the pushed cable bent to {sharpest} 1/m, more than the friction bed can"
        );
        assert!(
            moved > 0.03,
            "{label}: the finger moved the cable only {moved} m"
        );
    }
}
