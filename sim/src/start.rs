//! A held start: the trial begins with the cable already in the fingers, as a
//! previous primitive would have left it (the benches' per-primitive trials).
//!
//! Only the initial state changes; the physics and the referee are the same as
//! for any other trial.
//!
//! # The layout
//! [`Scenario::draw_held`] draws every noise of the trial as
//! [`Scenario::draw`] does, then replaces the starting layout: the cable leaves
//! the START clamp's exit heading the clamp's +x (straight for
//! [`STRAIGHT_LEAD_M`]), then steers (curvature at most 1 /
//! [`MIN_BEND_RADIUS_M`]) through the given waypoints to the grasp point, the
//! middle of the gel pad of the TCP pose given (or the height in the pad
//! given), rising on the way as a taut
//! line would (its height interpolated linearly between the exit, the
//! waypoints and the grasp point by horizontal distance). It passes straight
//! through the fingers for [`THROUGH_FINGERS_M`], drops back to the board over
//! [`DROP_M`] (a half cosine in height) and continues on the board as a random
//! smooth curve grown like the ordinary starting layout (the same wander and
//! steering, avoiding edges, fixtures and its own earlier part, the plug's
//! footprint included), drawn from the trial's layout stream, best of
//! [`MAX_LAYOUT_ATTEMPTS`](crate::scenario::MAX_LAYOUT_ATTEMPTS) when none is clean. Nodes stay exactly one segment
//! length apart in 3-D.
//!
//! # The grasp
//! [`SimCell::new`](crate::SimCell::new) with a held start puts the TCP at the
//! given pose with the fingers open [`GRASP_START_GAP_M`] wider than the
//! cable, closes them with the given grasp force (the gripper's own grasp, at
//! [`GRASP_SPEED_M_PER_S`]), and lets the world run [`HELD_SETTLE_S`] with the
//! arm holding still before the clock starts at 0; the sensors then run for
//! [`SENSOR_WARMUP_S`] (history recorded) so the first GelSight frames have
//! arrived when the trial begins.

use nalgebra::{Isometry3, Point2, Point3, Vector2, Vector3};
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use cablebt_core::{Task, spec};

use crate::physics::world::{Holder, World};
use crate::scenario::{
    MIN_BEND_RADIUS_M, SELF_CLEARANCE_M, STRAIGHT_LEAD_M, Stream, Wander, best_of_drawn,
    cable_segment_count, cable_segment_length_m, clamp_exit_in_board, clearance, plug_violations,
    stream,
};
use crate::snapshot::Scenario;

/// Length of cable that runs straight through the fingers past the grasp
/// point (half the fingers' 20 mm plus a margin), m.
pub const THROUGH_FINGERS_M: f64 = 0.015;
/// Arc length over which the cable drops from the grasp back to the board, m.
pub const DROP_M: f64 = 0.05;
/// Gap between each finger and the cable when the held start's grasp begins, m.
pub const GRASP_START_GAP_M: f64 = 0.0005;
/// Finger speed of the held start's grasp, m/s.
pub const GRASP_SPEED_M_PER_S: f64 = 0.05;
/// Longest time the held start's grasp may take to close, s.
pub const GRASP_TIMEOUT_S: f64 = 0.5;
/// How long the world runs after the grasp before the clock starts, s.
pub const HELD_SETTLE_S: f64 = 0.3;
/// Nodes this close to the grasp point are held where they were laid while
/// the fingers close on them, m (half the pad's 20 mm length).
pub const PLACING_HOLD_RADIUS_M: f64 = 0.010;
/// How long the sensors then run on the held cable before the cell is handed
/// out (the GelSight's 75 ms latency and a few frames), s: a held trial's
/// clock starts at this time, the recorded history at 0.
pub const SENSOR_WARMUP_S: f64 = 0.2;

/// The cable held in the fingers at the start of a trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HeldStart {
    /// The TCP's pose at the start, in B. The cable passes through the middle of
    /// the gel pad along T's x.
    pub tcp_in_board: Isometry3<f64>,
    /// The grasp force the gripper closes with, N (in the gripper's range).
    pub grip_force_n: f64,
    /// Points in B the cable passes near between the clamp exit and the grasp,
    /// in order (their height is the centreline's there).
    pub waypoints_in_board_m: Vec<Point3<f64>>,
    /// Where the cable passes between the pads along T's z, m (T's z points
    /// from the wrist to the fingertips, at 0: a point above the tips is
    /// negative). The pad's middle by default; a follow on the board leaves
    /// it low in the pad, resting on the board.
    #[serde(default = "pad_centre_z_in_tcp_m")]
    pub cable_z_in_tcp_m: f64,
}

/// The middle of the gel pad along T's z, m (the held start's default).
pub fn pad_centre_z_in_tcp_m() -> f64 {
    spec::sim_model::PAD_CENTRE_Z_IN_TCP_M
}

/// Why a held start cannot be drawn.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StartError {
    /// The grasp force is outside the gripper's range.
    #[error("held start: grip_force_n {0} N is outside the gripper's range [{min}, {max}] N", min = spec::gripper::MIN_FORCE_N, max = spec::gripper::MAX_FORCE_N)]
    GripForce(f64),
    /// The TCP does not point down onto the board.
    #[error("held start: tcp_in_board must point down (T's z within 30 deg of -B's z)")]
    NotDown,
    /// The grasp point is off the board or below the cable's radius.
    #[error("held start: the grasp point ({x:.3}, {y:.3}, {z:.3}) m is not above the board")]
    GraspOffBoard {
        /// x in B, m.
        x: f64,
        /// y in B, m.
        y: f64,
        /// z in B, m.
        z: f64,
    },
    /// The way to the grasp point takes more cable than there is.
    #[error("held start: the way from the clamp to the grasp point needs more than the cable")]
    TooFar,
}

/// The grasp point of a held start, in B: on T's z axis between the pads, at
/// [`HeldStart::cable_z_in_tcp_m`].
pub fn grasp_point_in_board(held: &HeldStart) -> Point3<f64> {
    held.tcp_in_board * Point3::new(0.0, 0.0, held.cable_z_in_tcp_m)
}

impl Scenario {
    /// Draws one trial of `task` with `seed`, as [`Scenario::draw`], but
    /// starting with the cable held as `held` says (see the module's doc).
    pub fn draw_held(task: &Task, seed: u64, held: &HeldStart) -> Result<Scenario, StartError> {
        let range = spec::gripper::MIN_FORCE_N..=spec::gripper::MAX_FORCE_N;
        if !range.contains(&held.grip_force_n) {
            return Err(StartError::GripForce(held.grip_force_n));
        }
        if (held.tcp_in_board.rotation * Vector3::z()).z > -(30f64.to_radians().cos()) {
            return Err(StartError::NotDown);
        }
        let g = grasp_point_in_board(held);
        let r = 0.5 * spec::cable::DIAMETER_M;
        let on_board = (0.0..=spec::board::SIZE_X_M).contains(&g.x)
            && (0.0..=spec::board::SIZE_Y_M).contains(&g.y)
            && g.z >= r;
        if !on_board {
            return Err(StartError::GraspOffBoard {
                x: g.x,
                y: g.y,
                z: g.z,
            });
        }
        let mut scenario = Scenario::draw(task, seed);
        let prefix = way_to_grasp(&scenario, held)?;
        scenario.initial_centreline_in_board_m =
            rest_of_layout(&scenario, prefix, &mut stream(seed, Stream::Layout));
        scenario.held_start = Some(held.clone());
        Ok(scenario)
    }
}

/// The heading change toward `target` from `p` heading `heading`, at most `max`.
fn steer(p: Point2<f64>, heading: f64, target: Point2<f64>, max: f64) -> f64 {
    let d = target - p;
    let want = d.y.atan2(d.x);
    let mut turn = want - heading;
    while turn > std::f64::consts::PI {
        turn -= std::f64::consts::TAU;
    }
    while turn < -std::f64::consts::PI {
        turn += std::f64::consts::TAU;
    }
    turn.clamp(-max, max)
}

/// The next node one segment length (in 3-D) from `p` at height `z0`, heading
/// `heading`, whose height `z_at` gives from its position.
fn next_node(
    p: Point2<f64>,
    z0: f64,
    heading: f64,
    l: f64,
    z_at: impl Fn(Point2<f64>) -> f64,
) -> (Point2<f64>, f64) {
    let dir = Vector2::new(heading.cos(), heading.sin());
    let mut h = l;
    let mut q = p + dir * h;
    for _ in 0..4 {
        let dz = (z_at(q) - z0).clamp(-0.9 * l, 0.9 * l);
        h = (l * l - dz * dz).sqrt();
        q = p + dir * h;
    }
    // Exactly one segment length in 3-D.
    let v = Vector3::new(q.x - p.x, q.y - p.y, z_at(q) - z0);
    let v = v.normalize() * l;
    (p + Vector2::new(v.x, v.y), z0 + v.z)
}

/// The nodes from the clamp exit to the one nearest the grasp point, and the
/// heading there.
struct Prefix {
    nodes: Vec<Point3<f64>>,
    heading: f64,
}

fn way_to_grasp(scenario: &Scenario, held: &HeldStart) -> Result<Prefix, StartError> {
    let l = cable_segment_length_m();
    let n = cable_segment_count();
    let r = 0.5 * spec::cable::DIAMETER_M;
    let kappa_max = 1.0 / MIN_BEND_RADIUS_M;
    let (exit, mut heading) = clamp_exit_in_board(&scenario.fixtures);
    let grasp = grasp_point_in_board(held);
    let mut targets: Vec<Point3<f64>> = held.waypoints_in_board_m.clone();
    targets.push(grasp);
    let mut nodes = vec![exit];
    let mut from = exit;
    let mut k = 0;
    let flat = |p: &Point3<f64>| Point2::new(p.x, p.y);
    while nodes.len() <= n {
        let last = nodes.len() - 1;
        let p = nodes[last];
        let target = targets[k];
        let is_grasp = k + 1 == targets.len();
        let arc = last as f64 * l;
        let turn = if arc < STRAIGHT_LEAD_M {
            0.0
        } else {
            steer(flat(&p), heading, flat(&target), kappa_max * l)
        };
        heading += turn;
        let (a, b) = (flat(&from), flat(&target));
        let span = (b - a).norm().max(1e-9);
        let z_at = |q: Point2<f64>| {
            let t = ((q - a).dot(&(b - a)) / (span * span)).clamp(0.0, 1.0);
            (from.z + t * (target.z - from.z)).max(r)
        };
        let (q, z) = if arc < STRAIGHT_LEAD_M {
            let dir = Vector2::new(heading.cos(), heading.sin());
            (flat(&p) + dir * l, p.z)
        } else {
            next_node(flat(&p), p.z, heading, l, z_at)
        };
        let q3 = Point3::new(q.x, q.y, z);
        let before = (flat(&p) - b).norm();
        let after = (q - b).norm();
        if is_grasp {
            if after >= before {
                // p was the nearest node: the grasp is there.
                return Ok(Prefix { nodes, heading });
            }
        } else if after < 0.01 {
            from = target;
            k += 1;
        }
        nodes.push(q3);
        if k == 0 && arc < STRAIGHT_LEAD_M && (arc + l) >= STRAIGHT_LEAD_M {
            // The rise toward the first target starts where the lead ends.
            from = q3;
        }
    }
    Err(StartError::TooFar)
}

/// The prefix, then straight through the fingers, the drop to the board and a
/// random smooth curve on it: the best of the drawn candidates.
fn rest_of_layout(scenario: &Scenario, prefix: Prefix, rng: &mut Pcg64) -> Vec<Point3<f64>> {
    best_of_drawn(
        rng,
        |wander| grow_rest(scenario, &prefix, wander),
        "held start: no clean layout beyond the grasp found; using the best drawn",
    )
}

fn grow_rest(scenario: &Scenario, prefix: &Prefix, wander: &Wander) -> (Vec<Point3<f64>>, usize) {
    let l = cable_segment_length_m();
    let n = cable_segment_count();
    let r = 0.5 * spec::cable::DIAMETER_M;
    let kappa_max = 1.0 / MIN_BEND_RADIUS_M;
    let skip = (4.0 * SELF_CLEARANCE_M / l).ceil() as usize;
    let fixtures = &scenario.fixtures;
    let mut nodes = prefix.nodes.clone();
    let mut flat: Vec<Point2<f64>> = nodes.iter().map(|p| Point2::new(p.x, p.y)).collect();
    let grasp_index = nodes.len() - 1;
    let z_grasp = nodes[grasp_index].z;
    let mut heading = prefix.heading;
    let mut violations = 0;
    while nodes.len() <= n {
        let i = nodes.len();
        let past = (i - grasp_index) as f64 * l;
        let arc = i as f64 * l;
        let here = flat[i - 1];
        let kappa = if past <= THROUGH_FINGERS_M {
            0.0
        } else {
            let probe = |turn: f64| {
                let dir = Vector2::new((heading + turn).cos(), (heading + turn).sin());
                clearance(
                    fixtures,
                    &flat,
                    skip,
                    here + dir * crate::scenario::LOOK_AHEAD_M,
                    arc,
                )
            };
            let ahead = probe(0.0);
            let mut k = wander.curvature(arc);
            let danger_zone = 0.03;
            if ahead < danger_zone {
                let (left, right) = (probe(0.6), probe(-0.6));
                let urgency = ((danger_zone - ahead) / danger_zone).clamp(0.0, 1.0);
                let side = if left >= right { 1.0 } else { -1.0 };
                k = (1.0 - urgency) * k + urgency * side * kappa_max;
            }
            k.clamp(-kappa_max, kappa_max)
        };
        heading += kappa * l;
        let z_of = |s: f64| {
            if s >= DROP_M {
                r
            } else {
                r + (z_grasp - r) * 0.5 * (1.0 + (std::f64::consts::PI * s / DROP_M).cos())
            }
        };
        let z = z_of(past);
        let dz = (z - nodes[i - 1].z).clamp(-0.9 * l, 0.9 * l);
        let h = (l * l - dz * dz).sqrt();
        let q = here + Vector2::new(heading.cos(), heading.sin()) * h;
        if past > THROUGH_FINGERS_M && clearance(fixtures, &flat, skip, q, arc) < 0.0 {
            violations += 1;
        }
        flat.push(q);
        nodes.push(Point3::new(q.x, q.y, nodes[i - 1].z + dz));
    }
    violations += plug_violations(fixtures, &flat, skip, heading);
    (nodes, violations)
}

/// The held start's grasp on a freshly built world: fingers closed on the
/// cable with the grasp force, then [`HELD_SETTLE_S`] of stepping. Returns
/// whether the fingers hold the cable at the end.
pub(crate) fn grasp_and_settle(world: &mut World, held: &HeldStart) -> bool {
    // The laid cable is not at rest: while the fingers close, the nodes
    // between the pads are held where they were laid (the hand that put the
    // cable there), so it cannot spring or sag out of the closing fingers.
    let grasp = grasp_point_in_board(held).coords;
    let first_holder = world.holders.len();
    for node in 0..world.cable.nodes() {
        if (world.cable.x[node] - grasp).norm() <= PLACING_HOLD_RADIUS_M {
            world.holders.push(Holder {
                node,
                target_in_board_m: world.cable.x[node],
                force_n: Vector3::zeros(),
            });
        }
    }
    let (op, done) = cablebt_hw::Operation::new();
    world
        .gripper
        .start_grasp(held.grip_force_n, GRASP_SPEED_M_PER_S, done);
    let dt = world.config.dt_s;
    let mut t = 0.0;
    while !op.poll().is_done() && t < GRASP_TIMEOUT_S {
        world.step();
        t += dt;
    }
    world.holders.truncate(first_holder);
    let closed = op.poll() == cablebt_hw::OpState::Succeeded;
    let settle_steps = (HELD_SETTLE_S / dt).ceil() as usize;
    for _ in 0..settle_steps {
        world.step();
    }
    let held_now = closed && world.grip.active;
    if !held_now {
        tracing::warn!(
            closed,
            grip = world.grip.active,
            "held start: the fingers do not hold the cable after settling"
        );
    }
    held_now
}

/// The opening the fingers start at for a held start, m.
pub(crate) fn grasp_start_width_m() -> f64 {
    spec::cable::DIAMETER_M + 2.0 * GRASP_START_GAP_M
}
