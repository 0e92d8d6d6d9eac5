//! Drawing one trial of the cell from a task and a seed.
//!
//! [`Scenario::draw`] turns the task's nominal board into the board as it
//! physically stands for one trial: every noise source of the spec's "Noise a
//! real cell has" table is drawn here, from the seed, and nowhere else.
//!
//! Each kind of draw has its own random stream derived from the seed
//! ([`stream`]), so a change to how one quantity is drawn never shifts the others.
//!
//! # The cable's starting layout
//! The cable starts as a smooth planar curve resting on the board (centreline at
//! the cable's radius above it), leaving the START clamp's exit point heading the
//! clamp's +x. It is grown node by node at the rod's segment length from a
//! curvature profile:
//! - the first [`STRAIGHT_LEAD_M`] leave the clamp straight;
//! - after that the curvature is a sum of three sinusoids in arc length with
//!   random wavelengths, phases and amplitudes (a smooth random wander), plus a
//!   steering term that looks [`LOOK_AHEAD_M`] ahead and turns toward the side
//!   with more clearance when the look-ahead point nears a board edge, a fixture
//!   or the cable's own earlier part;
//! - the curvature is limited to 1 / [`MIN_BEND_RADIUS_M`].
//!
//! A drawn curve is accepted when every node lies on the board at least
//! [`EDGE_MARGIN_M`] in from the edges, at least [`FIXTURE_CLEARANCE_M`] from
//! every fixture's footprint (START only from [`STRAIGHT_LEAD_M`] on, where the
//! cable has left it), never within [`SELF_CLEARANCE_M`] of its own nodes further
//! than [`SELF_CLEARANCE_M`] * 4 away along it, and the plug's footprint
//! beyond the last node obeys the same rules. Up to [`MAX_LAYOUT_ATTEMPTS`] curves
//! are drawn from the stream; if none passes (a crowded board) the one with the
//! fewest violating nodes is kept and a warning is logged.

use nalgebra::{Isometry3, Point2, Point3, Translation3, UnitQuaternion, Vector2, Vector3};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64;

use cablebt_core::frames::{board_from_camera_nominal, fixture_point_in_board};
use cablebt_core::spec;
use cablebt_core::{Fixture, FixtureType, Pose2D, Task, WrapDirection};

use crate::snapshot::{CableParams, PlacedFixture, Scenario};

/// Length the cable leaves the clamp straight before it starts to wander, m.
pub const STRAIGHT_LEAD_M: f64 = 0.02;
/// How far ahead the layout looks for obstacles, m.
pub const LOOK_AHEAD_M: f64 = 0.05;
/// Tightest bend of the starting layout, m.
pub const MIN_BEND_RADIUS_M: f64 = 0.04;
/// Smallest distance of any node from a board edge, m.
pub const EDGE_MARGIN_M: f64 = 0.01;
/// Smallest distance of any node from a fixture's footprint, m.
pub const FIXTURE_CLEARANCE_M: f64 = 0.006;
/// Smallest distance between two parts of the cable that are far apart along it, m.
pub const SELF_CLEARANCE_M: f64 = 0.008;
/// How many curves are drawn before settling for the best.
pub const MAX_LAYOUT_ATTEMPTS: usize = 200;

/// Number of rod segments the cable is cut into: the fewest that keep every
/// segment at most `spec::cable::MAX_SEGMENT_M` long.
pub fn cable_segment_count() -> usize {
    (spec::cable::LENGTH_M / spec::cable::MAX_SEGMENT_M - 1e-9).ceil() as usize
}

/// Length of one rod segment, m.
pub fn cable_segment_length_m() -> f64 {
    spec::cable::LENGTH_M / cable_segment_count() as f64
}

/// Which quantity a random stream draws.
#[derive(Debug, Clone, Copy)]
#[repr(u64)]
pub enum Stream {
    /// Fixture placement.
    Placement = 1,
    /// Camera calibration.
    Camera = 2,
    /// Cable properties.
    Cable = 3,
    /// Gripper force error.
    Gripper = 4,
    /// The cable's starting layout.
    Layout = 5,
    /// Arm repeatability during the trial (drawn by the physics).
    Arm = 6,
    /// Camera captures during the trial (drawn by the camera model).
    CameraCapture = 7,
    /// Tactile image noise during the trial (drawn by the GelSight model).
    Tactile = 8,
    /// The cable's yield curvature (its own stream, so adding it left every
    /// other draw as it was).
    CableYield = 9,
    /// The arm's wrench read-back: bias, its drift and noise (drawn by the arm).
    ArmWrench = 10,
    /// GelSight marker centre jitter (drawn by the GelSight model).
    TactileJitter = 11,
    /// GelSight lighting drift (drawn by the GelSight model).
    TactileLighting = 12,
    /// The camera's true mount off the nominal one.
    CameraMount = 13,
    /// The plug's roll in the starting layout (which wide face it lies on).
    PlugRoll = 16,
}

/// The random stream for one kind of draw of the trial with `seed`.
pub fn stream(seed: u64, which: Stream) -> Pcg64 {
    Pcg64::new(
        ((seed as u128) << 64) | 0x5851_f42d_4c95_7f2d,
        (which as u128).wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1,
    )
}

impl Scenario {
    /// Draws one trial of `task` with `seed`: fixture placement, camera
    /// calibration error, cable properties, gripper force error, the cable's
    /// starting layout and the wide face the plug lies on. The same task and seed always give the same scenario.
    ///
    /// The task is taken as validated; a route entry without a fixture type is
    /// left out of the board (with a warning), since nothing physical stands for it.
    pub fn draw(task: &Task, seed: u64) -> Scenario {
        let fixtures = place_fixtures(&task.route, &mut stream(seed, Stream::Placement));
        let (board_from_camera_true, board_from_camera_calibrated) = draw_camera(
            &mut stream(seed, Stream::CameraMount),
            &mut stream(seed, Stream::Camera),
        );
        let mut cable = draw_cable(&mut stream(seed, Stream::Cable));
        cable.yield_curvature_per_m = stream(seed, Stream::CableYield).random_range(
            spec::cable::YIELD_CURVATURE_RANGE_PER_M.0..=spec::cable::YIELD_CURVATURE_RANGE_PER_M.1,
        );
        let gripper_force_error = stream(seed, Stream::Gripper).random_range(
            -spec::gripper::FORCE_ERROR_FRACTION..=spec::gripper::FORCE_ERROR_FRACTION,
        );
        let initial_centreline_in_board_m =
            draw_layout(&fixtures, &mut stream(seed, Stream::Layout));
        let plug_roll_flipped = stream(seed, Stream::PlugRoll).random_bool(0.5);
        Scenario {
            task: task.clone(),
            seed,
            fixtures,
            cable,
            board_from_camera_true,
            board_from_camera_calibrated,
            initial_centreline_in_board_m,
            gripper_force_error,
            plug_roll_flipped,
            held_start: None,
        }
    }

    /// The START fixture of the board, if the task has one.
    pub fn start_fixture(&self) -> Option<&PlacedFixture> {
        self.fixtures.iter().find(|f| f.kind == FixtureType::Start)
    }
}

/// A zero-mean Gaussian draw with standard deviation `sigma`.
pub fn gaussian(rng: &mut impl Rng, sigma: f64) -> f64 {
    let z: f64 = StandardNormal.sample(rng);
    sigma * z
}

fn place_fixtures(route: &[Fixture], rng: &mut Pcg64) -> Vec<PlacedFixture> {
    let xy = spec::noise::FIXTURE_XY_SIGMA_M;
    let yaw = spec::noise::FIXTURE_YAW_SIGMA_RAD;
    let mut placed = Vec::with_capacity(route.len());
    for fixture in route {
        // Draw for every entry so a missing kind does not shift the others.
        let (dx, dy, dyaw) = (gaussian(rng, xy), gaussian(rng, xy), gaussian(rng, yaw));
        let Some(kind) = fixture.kind else {
            tracing::warn!(id = %fixture.id, "route entry without a fixture type left off the board");
            continue;
        };
        placed.push(PlacedFixture {
            id: fixture.id.clone(),
            kind,
            nominal_pose: fixture.pose,
            actual_pose: Pose2D {
                x: fixture.pose.x + dx,
                y: fixture.pose.y + dy,
                yaw: fixture.pose.yaw + dyaw,
            },
            wrap: fixture.wrap,
        });
    }
    placed
}

/// The camera's true pose is the nominal mount moved by the drawn mount error
/// (`mount_rng`); the calibrated pose is the true one moved by the drawn
/// calibration error (`calibration_rng`). Both errors are a translation and a
/// small rotation expressed in B, applied on the board side.
fn draw_camera(
    mount_rng: &mut Pcg64,
    calibration_rng: &mut Pcg64,
) -> (Isometry3<f64>, Isometry3<f64>) {
    let mount = pose_error(
        mount_rng,
        spec::noise::CAMERA_MOUNT_TRANSLATION_SIGMA_M,
        spec::noise::CAMERA_MOUNT_ROTATION_SIGMA_RAD,
    );
    let calibration = pose_error(
        calibration_rng,
        spec::noise::CAMERA_TRANSLATION_SIGMA_M,
        spec::noise::CAMERA_ROTATION_SIGMA_RAD,
    );
    let board_from_camera_true = mount * board_from_camera_nominal();
    (board_from_camera_true, calibration * board_from_camera_true)
}

/// A Gaussian pose error: `sigma_m` a translation axis, `sigma_rad` a rotation
/// axis (scaled-axis vector), in the frame it is applied in.
fn pose_error(rng: &mut Pcg64, sigma_m: f64, sigma_rad: f64) -> Isometry3<f64> {
    let (t, r) = (sigma_m, sigma_rad);
    let translation = Vector3::new(gaussian(rng, t), gaussian(rng, t), gaussian(rng, t));
    let rotation = Vector3::new(gaussian(rng, r), gaussian(rng, r), gaussian(rng, r));
    Isometry3::from_parts(
        Translation3::from(translation),
        UnitQuaternion::from_scaled_axis(rotation),
    )
}

fn draw_cable(rng: &mut Pcg64) -> CableParams {
    let (ei_lo, ei_hi) = spec::cable::BENDING_STIFFNESS_RANGE_NM2;
    let bending = rng.random_range(ei_lo..=ei_hi);
    let mut uniform = |(lo, hi): (f64, f64)| rng.random_range(lo..=hi);
    CableParams {
        bending_stiffness_nm2: bending,
        torsional_stiffness_nm2: spec::cable::TORSION_OVER_BENDING * bending,
        friction_board: uniform(spec::cable::FRICTION_BOARD_RANGE),
        friction_fixture: uniform(spec::cable::FRICTION_FIXTURE_RANGE),
        friction_finger: uniform(spec::cable::FRICTION_FINGER_RANGE),
        yield_curvature_per_m: spec::cable::YIELD_CURVATURE_NOMINAL_PER_M,
    }
}

/// Signed distance from `point` (in B, on the board plane) to a fixture's
/// footprint: negative inside, m.
pub fn footprint_distance_m(fixture: &PlacedFixture, point: Point2<f64>) -> f64 {
    let pose = fixture.actual_pose;
    let (s, c) = pose.yaw.sin_cos();
    let d = point - Point2::new(pose.x, pose.y);
    // Into F.
    let local = Vector2::new(c * d.x + s * d.y, -s * d.x + c * d.y);
    let half = match fixture.kind {
        FixtureType::Pivot => return local.norm() - spec::pivot::CAP_RADIUS_M,
        FixtureType::Start => Vector2::new(
            spec::start::HALF_EXTENTS_M[0],
            spec::start::HALF_EXTENTS_M[1],
        ),
        FixtureType::Slot => Vector2::new(spec::slot::HALF_LENGTH_M, spec::slot::WALL_OUTER_Y_M),
        FixtureType::Connector => Vector2::new(
            spec::connector::HALF_EXTENTS_M[0],
            spec::connector::HALF_EXTENTS_M[1],
        ),
    };
    let q = local.abs() - half;
    let outside = Vector2::new(q.x.max(0.0), q.y.max(0.0)).norm();
    outside + q.x.max(q.y).min(0.0)
}

/// Where the cable leaves the START clamp, in B, and its heading there (yaw).
/// Without a START fixture the cable starts at the board's centre-left.
pub fn clamp_exit_in_board(fixtures: &[PlacedFixture]) -> (Point3<f64>, f64) {
    match fixtures.iter().find(|f| f.kind == FixtureType::Start) {
        Some(start) => {
            let [x, y, z] = spec::start::CABLE_EXIT_IN_FIXTURE_M;
            (
                fixture_point_in_board(&start.actual_pose, Point3::new(x, y, z)),
                start.actual_pose.yaw,
            )
        }
        None => (
            Point3::new(
                0.05,
                spec::board::SIZE_Y_M / 2.0,
                spec::cable::DIAMETER_M / 2.0,
            ),
            0.0,
        ),
    }
}

/// Distance to the nearest obstacle of the layout (board edge, fixture,
/// earlier cable) from `point`; negative means a violation. `own` holds the
/// nodes laid so far; the last `skip` of them are too near along the cable to count.
pub(crate) fn clearance(
    fixtures: &[PlacedFixture],
    own: &[Point2<f64>],
    skip: usize,
    point: Point2<f64>,
    arc_m: f64,
) -> f64 {
    let edge = (point.x - EDGE_MARGIN_M)
        .min(spec::board::SIZE_X_M - EDGE_MARGIN_M - point.x)
        .min(point.y - EDGE_MARGIN_M)
        .min(spec::board::SIZE_Y_M - EDGE_MARGIN_M - point.y);
    let mut best = edge;
    for fixture in fixtures {
        if fixture.kind == FixtureType::Start && arc_m < STRAIGHT_LEAD_M {
            continue;
        }
        best = best.min(footprint_distance_m(fixture, point) - FIXTURE_CLEARANCE_M);
    }
    let far = own.len().saturating_sub(skip);
    for q in &own[..far] {
        best = best.min((point - q).norm() - SELF_CLEARANCE_M);
    }
    best
}

pub(crate) struct Wander {
    wavenumber: [f64; 3],
    phase: [f64; 3],
    amplitude: [f64; 3],
}

impl Wander {
    pub(crate) fn draw(rng: &mut Pcg64) -> Wander {
        let mut w = Wander {
            wavenumber: [0.0; 3],
            phase: [0.0; 3],
            amplitude: [0.0; 3],
        };
        for k in 0..3 {
            let wavelength = rng.random_range(0.15..0.60);
            w.wavenumber[k] = std::f64::consts::TAU / wavelength;
            w.phase[k] = rng.random_range(0.0..std::f64::consts::TAU);
            w.amplitude[k] = rng.random_range(0.0..8.0);
        }
        w
    }

    pub(crate) fn curvature(&self, arc_m: f64) -> f64 {
        (0..3)
            .map(|k| self.amplitude[k] * (self.wavenumber[k] * arc_m + self.phase[k]).sin())
            .sum()
    }
}

/// Grows one candidate layout; returns it in 2-D and the number of violating nodes.
fn grow_layout(
    fixtures: &[PlacedFixture],
    start: Point2<f64>,
    heading0: f64,
    wander: &Wander,
) -> (Vec<Point2<f64>>, usize) {
    let n = cable_segment_count();
    let ds = cable_segment_length_m();
    let skip = (4.0 * SELF_CLEARANCE_M / ds).ceil() as usize;
    let kappa_max = 1.0 / MIN_BEND_RADIUS_M;
    let mut nodes = Vec::with_capacity(n + 1);
    nodes.push(start);
    let mut heading = heading0;
    let mut violations = 0;
    for i in 1..=n {
        let arc = i as f64 * ds;
        let kappa = if arc <= STRAIGHT_LEAD_M {
            0.0
        } else {
            let here = nodes[i - 1];
            let probe = |turn: f64| {
                let dir = Vector2::new((heading + turn).cos(), (heading + turn).sin());
                clearance(
                    fixtures,
                    &nodes,
                    skip,
                    here + dir * LOOK_AHEAD_M,
                    arc + LOOK_AHEAD_M,
                )
            };
            let ahead = probe(0.0);
            let mut k = wander.curvature(arc);
            let danger_zone = 0.03;
            if ahead < danger_zone {
                let left = probe(0.6);
                let right = probe(-0.6);
                let urgency = ((danger_zone - ahead) / danger_zone).clamp(0.0, 1.0);
                let side = if left >= right { 1.0 } else { -1.0 };
                k = (1.0 - urgency) * k + urgency * side * kappa_max;
            }
            k.clamp(-kappa_max, kappa_max)
        };
        heading += kappa * ds;
        let next = nodes[i - 1] + Vector2::new(heading.cos(), heading.sin()) * ds;
        if clearance(fixtures, &nodes, skip, next, arc) < 0.0 {
            violations += 1;
        }
        nodes.push(next);
    }
    violations += plug_violations(fixtures, &nodes, skip, heading);
    (nodes, violations)
}

/// How many points of the plug's footprint, lying beyond the last of `nodes`
/// along `heading`, come too near an obstacle of the layout.
pub(crate) fn plug_violations(
    fixtures: &[PlacedFixture],
    nodes: &[Point2<f64>],
    skip: usize,
    heading: f64,
) -> usize {
    let Some(last) = nodes.last() else { return 0 };
    let dir = Vector2::new(heading.cos(), heading.sin());
    let plug_length = spec::plug::SHELL_SIZE_M[2] + spec::plug::OVERMOULD_SIZE_M[2];
    let plug_half_width = spec::plug::OVERMOULD_SIZE_M[0] / 2.0;
    let mut violations = 0;
    let mut d = 0.005;
    while d <= plug_length {
        let p = last + dir * d;
        if clearance(fixtures, nodes, skip, p, spec::cable::LENGTH_M + d) < plug_half_width {
            violations += 1;
        }
        d += 0.005;
    }
    violations
}

/// Grows candidate layouts from fresh wanders until one has no violation, at
/// most [`MAX_LAYOUT_ATTEMPTS`], and returns the one with the fewest (warning
/// with `warning` when even that one has some).
pub(crate) fn best_of_drawn<T>(
    rng: &mut Pcg64,
    mut grow: impl FnMut(&Wander) -> (Vec<T>, usize),
    warning: &str,
) -> Vec<T> {
    let mut best: Option<(Vec<T>, usize)> = None;
    for _ in 0..MAX_LAYOUT_ATTEMPTS {
        let wander = Wander::draw(rng);
        let (nodes, violations) = grow(&wander);
        if best.as_ref().is_none_or(|(_, v)| violations < *v) {
            best = Some((nodes, violations));
        }
        if violations == 0 {
            break;
        }
    }
    let (nodes, violations) = best.unwrap_or((Vec::new(), 0));
    if violations > 0 {
        tracing::warn!(violations, "{warning}");
    }
    nodes
}

fn draw_layout(fixtures: &[PlacedFixture], rng: &mut Pcg64) -> Vec<Point3<f64>> {
    let (exit, heading0) = clamp_exit_in_board(fixtures);
    let start = Point2::new(exit.x, exit.y);
    let nodes = best_of_drawn(
        rng,
        |wander| grow_layout(fixtures, start, heading0, wander),
        "no clean starting layout found; using the best drawn",
    );
    let z = spec::cable::DIAMETER_M / 2.0;
    nodes
        .into_iter()
        .map(|p| Point3::new(p.x, p.y, z))
        .collect()
}

/// A six-fixture board (START, PIVOT, SLOT, PIVOT, SLOT, CONNECTOR) that the
/// simulator's own tests and bench use when no board file is given. Its route is
/// about 0.75 m of the cable's 1 m.
pub fn reference_task() -> Task {
    let fixture = |id: &str, kind, x, y, yaw, wrap| Fixture {
        id: id.to_string(),
        kind: Some(kind),
        pose: Pose2D { x, y, yaw },
        wrap,
    };
    Task {
        board_id: "sim-reference-6".to_string(),
        route: vec![
            fixture("start", FixtureType::Start, 0.06, 0.10, 0.0, None),
            fixture(
                "peg1",
                FixtureType::Pivot,
                0.20,
                0.13,
                0.0,
                Some(WrapDirection::Ccw),
            ),
            fixture("slot1", FixtureType::Slot, 0.31, 0.22, 0.7, None),
            fixture(
                "peg2",
                FixtureType::Pivot,
                0.43,
                0.33,
                0.0,
                Some(WrapDirection::Cw),
            ),
            fixture("slot2", FixtureType::Slot, 0.50, 0.21, -1.5, None),
            fixture("conn", FixtureType::Connector, 0.50, 0.07, -1.57, None),
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_task_is_valid() {
        assert_eq!(cablebt_core::validate_task(&reference_task()), Ok(()));
    }

    #[test]
    fn reference_layouts_are_found_without_settling_for_the_best() {
        let task = reference_task();
        for seed in 0..30 {
            let s = Scenario::draw(&task, seed);
            let (exit, yaw) = clamp_exit_in_board(&s.fixtures);
            let mut rng = stream(seed, Stream::Layout);
            let clean = (0..MAX_LAYOUT_ATTEMPTS).any(|_| {
                let wander = Wander::draw(&mut rng);
                grow_layout(&s.fixtures, Point2::new(exit.x, exit.y), yaw, &wander).1 == 0
            });
            assert!(
                clean,
                "seed {seed}: no clean layout in {MAX_LAYOUT_ATTEMPTS} attempts"
            );
        }
    }

    #[test]
    fn same_seed_same_scenario_other_seed_other_scenario() {
        let task = reference_task();
        let a = Scenario::draw(&task, 7);
        let b = Scenario::draw(&task, 7);
        let c = Scenario::draw(&task, 8);
        assert_eq!(a, b);
        assert_ne!(
            a.initial_centreline_in_board_m,
            c.initial_centreline_in_board_m
        );
        assert_ne!(a.fixtures, c.fixtures);
    }

    #[test]
    fn draws_stay_in_the_spec_ranges() {
        let task = reference_task();
        for seed in 0..20 {
            let s = Scenario::draw(&task, seed);
            let (lo, hi) = spec::cable::BENDING_STIFFNESS_RANGE_NM2;
            assert!((lo..=hi).contains(&s.cable.bending_stiffness_nm2));
            assert!(
                (s.cable.torsional_stiffness_nm2 - 0.75 * s.cable.bending_stiffness_nm2).abs()
                    < 1e-15
            );
            assert!(s.gripper_force_error.abs() <= spec::gripper::FORCE_ERROR_FRACTION);
            for f in &s.fixtures {
                assert!((f.actual_pose.x - f.nominal_pose.x).abs() < 0.003);
                assert!((f.actual_pose.yaw - f.nominal_pose.yaw).abs() < 0.05);
            }
            let err = s.board_from_camera_true.inverse() * s.board_from_camera_calibrated;
            assert!(err.translation.vector.norm() < 0.015);
        }
    }

    #[test]
    fn layouts_lie_on_the_board_clear_of_fixtures_and_leave_the_clamp_heading_x() {
        let task = reference_task();
        let ds = cable_segment_length_m();
        for seed in 0..30 {
            let s = Scenario::draw(&task, seed);
            let line = &s.initial_centreline_in_board_m;
            assert_eq!(line.len(), cable_segment_count() + 1);
            let (exit, yaw) = clamp_exit_in_board(&s.fixtures);
            assert!((line[0] - exit).norm() < 1e-12);
            let first = (line[1] - line[0]) / ds;
            assert!((first.x - yaw.cos()).abs() < 1e-9 && (first.y - yaw.sin()).abs() < 1e-9);
            for (i, p) in line.iter().enumerate() {
                assert!((p.z - spec::cable::DIAMETER_M / 2.0).abs() < 1e-12);
                if i > 0 {
                    assert!(((line[i] - line[i - 1]).norm() - ds).abs() < 1e-9);
                }
                assert!(
                    p.x > 0.0
                        && p.y > 0.0
                        && p.x < spec::board::SIZE_X_M
                        && p.y < spec::board::SIZE_Y_M,
                    "seed {seed}: node {i} off the board"
                );
                for f in &s.fixtures {
                    if f.kind == FixtureType::Start && (i as f64) * ds < STRAIGHT_LEAD_M {
                        continue;
                    }
                    let d = footprint_distance_m(f, Point2::new(p.x, p.y));
                    assert!(
                        d > spec::cable::DIAMETER_M / 2.0,
                        "seed {seed}: node {i} in {}",
                        f.id
                    );
                }
            }
        }
    }
}
