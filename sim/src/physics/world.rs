//! The simulated cell's physical world and its fixed step.
//!
//! [`World::step`] advances `SimConfig::dt_s` (1 ms) of simulated time:
//! 1. the arm and the gripper advance their own dynamics (the arm with the
//!    wrench measured over the previous step);
//! 2. contacts are detected once for the step ([`crate::physics::contacts`]);
//! 3. `SimConfig::substeps` XPBD substeps each predict, project bend-twist,
//!    shear, stretch (direct), contacts with friction and the grip's friction,
//!    then update velocities ([`crate::physics::cable`]);
//! 4. resting nodes fall asleep and are woken by force or proximity;
//! 5. the wrench on the tool and the contact on the gel pad are summed up.
//!
//! # The grip
//! While the gripper presses with grip force and the cable lies between the
//! finger pads, the nodes inside the pinch are held only by friction: a static
//! phase moves them rigidly with the fingers and compares the force the rest of
//! the cable exerts on them (the constraints' reactions) with the static limit
//! `mu_s * 2 * F_grip` (two pads); above it they slide, free in the pad plane
//! with kinetic friction `mu_k * 2 * F_grip` shared among them, until the slip
//! stops. Nodes enter and leave the pinch as the cable moves.
//!
//! # Sleeping
//! A node slower than [`SLEEP_SPEED_M_PER_S`] for [`SLEEP_AFTER_STEPS`] steps
//! and away from the fingers and the plug sleeps: it is held still and the
//! substeps skip its segments. It falls asleep on its own when it rests on a
//! static shape, or with its whole island (every node between two anchors or
//! sleeping runs, and the plug if the island reaches it) when all of the island
//! is calm: a span between supports or an overhang carried by its stiffness is
//! in equilibrium too, as rigid-body engines put islands to sleep.
//!
//! A sleeping run's end wakes when the awake cable next to it moves faster than
//! [`WAKE_SPEED_M_PER_S`], or when the force the awake cable exerts on it
//! changes, from the one it settled in, by more than the run's static friction
//! (or lifts it by more than its weight); any node wakes when the fingers or the
//! plug come near or a holder takes it. The change and not the force itself: a
//! resting cable keeps elastic stress (a bend held by friction further along),
//! which the sleeping side balances.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector2, Vector3};
use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};
use parry3d_f64::query::contact;
use parry3d_f64::shape::{Cuboid, Shape};
use rand_pcg::Pcg64;

use cablebt_core::spec;
use cablebt_hw::{ArmMode, Wrench};

use crate::physics::arm::ArmModel;
use crate::physics::cable::{Cable, Mobility, RodParams};
use crate::physics::contacts::{Body, Contact, Detector, FingerPoses, Friction, Other};
use crate::physics::gripper::GripperModel;
use crate::physics::statics::Statics;
use crate::snapshot::{PadContact, PadContactPoint, PadElementShape, PlacedFixture, WorldSnapshot};

/// Nodes slower than this may fall asleep, m/s.
pub const SLEEP_SPEED_M_PER_S: f64 = 1e-3;
/// Steps a node must stay slow before it sleeps.
pub const SLEEP_AFTER_STEPS: u32 = 100;
/// A sleeping run's end wakes when the force on it exceeds the static friction
/// of the run, counted over at most this many nodes.
pub const WAKE_FRICTION_NODES: usize = 30;
/// Force on a sleeping run's end tolerated beyond its friction, N.
pub const WAKE_FORCE_TOLERANCE_N: f64 = 0.01;
/// Force on a sleeping run's end that wakes it whatever it settled in, N (a
/// resting cable's own stress at a run's end stays within a few tenths of
/// this).
pub const WAKE_ABSOLUTE_FORCE_N: f64 = 0.5;
/// Steps a sleeping run's end waits, after it first meets awake cable, before
/// it takes the force on it as its reference: the neighbours settle first
/// against the newly held node (only their speed can wake it meanwhile).
pub const WAKE_REFERENCE_STEPS: u32 = 20;
/// An awake node next to a sleeping one wakes it when faster than this, m/s.
pub const WAKE_SPEED_M_PER_S: f64 = 2e-3;
/// Distance within which the fingers or the plug wake a node, m.
pub const WAKE_DISTANCE_M: f64 = 0.015;

/// How the world steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimConfig {
    /// The fixed step, s.
    pub dt_s: f64,
    /// XPBD substeps a step.
    pub substeps: usize,
    /// Gravity in B, m/s^2.
    pub gravity: Vector3<f64>,
    /// Whether resting nodes sleep.
    pub sleeping: bool,
    /// Contact prediction margin beyond each part's own motion, m.
    pub contact_margin_m: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            dt_s: 0.001,
            substeps: 8,
            gravity: Vector3::new(0.0, 0.0, -9.81),
            sleeping: true,
            contact_margin_m: 0.001,
        }
    }
}

/// Everything a world is built from (a scenario, or a test's own setup).
#[derive(Debug, Clone)]
pub struct WorldSetup {
    /// Fixtures as they stand.
    pub fixtures: Vec<PlacedFixture>,
    /// The cable's nodes in B, equally spaced at `params.segment_length_m`.
    pub cable_nodes_in_board_m: Vec<Point3<f64>>,
    /// The first material frame's d1 (made normal to the first segment).
    pub first_d1: Vector3<f64>,
    /// Whether node 0 is clamped (its frame held at the first segment's).
    pub clamped: bool,
    /// Whether the plug sits at the last node.
    pub plug: bool,
    /// Rod parameters.
    pub params: RodParams,
    /// Friction coefficients.
    pub friction: Friction,
    /// The TCP's starting pose in B.
    pub tcp_in_board: Isometry3<f64>,
    /// The gripper's starting width, m.
    pub gripper_width_m: f64,
    /// The trial's gripper force error.
    pub gripper_force_error: f64,
    /// Stepping.
    pub config: SimConfig,
    /// Seed of the arm's repeatability noise.
    pub seed: u64,
}

impl WorldSetup {
    /// A bare world around a cable through `nodes`: no fixtures, no plug, no
    /// clamp, nominal stiffness, mid-range friction, the gripper parked open high
    /// above the board's far corner.
    pub fn bare(nodes: Vec<Point3<f64>>) -> WorldSetup {
        let ei = spec::cable::BENDING_STIFFNESS_NOMINAL_NM2;
        WorldSetup {
            fixtures: Vec::new(),
            cable_nodes_in_board_m: nodes,
            first_d1: Vector3::z(),
            clamped: false,
            plug: false,
            params: RodParams::cable(ei, spec::cable::TORSION_OVER_BENDING * ei),
            friction: Friction {
                board: 0.4,
                fixture: 0.3,
                finger: 1.0,
                kinetic_ratio: spec::sim_model::KINETIC_OVER_STATIC_FRICTION,
            },
            tcp_in_board: tcp_down_at(Vector3::new(0.55, 0.40, 0.28)),
            gripper_width_m: 0.08,
            gripper_force_error: 0.0,
            config: SimConfig::default(),
            seed: 0,
        }
    }
}

/// `count + 1` nodes from `start` along `direction` at the cable's segment length.
pub fn straight_nodes(
    start: Point3<f64>,
    direction: Vector3<f64>,
    count: usize,
) -> Vec<Point3<f64>> {
    let l = crate::scenario::cable_segment_length_m();
    let d = direction.normalize();
    (0..=count).map(|i| start + d * (l * i as f64)).collect()
}

/// A kinematic hold on a node (tests and fixtures of experiments): the node is
/// moved to `target` each substep and the force needed is recorded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Holder {
    /// The node.
    pub node: usize,
    /// Where it is held, in B.
    pub target_in_board_m: Vector3<f64>,
    /// Force the cable exerts on the holder, averaged over the last step, N.
    pub force_n: Vector3<f64>,
}

/// The friction grip of the fingers on the cable.
#[derive(Debug, Clone, Default)]
pub struct Grip {
    /// Whether the fingers pinch the cable.
    pub active: bool,
    /// Whether the pinched nodes slide.
    pub sliding: bool,
    /// Per node: inside the pinch.
    pub member: Vec<bool>,
    /// The nodes inside the pinch, in order.
    pub members: Vec<usize>,
    /// Per node: force it exerts on the fingers (both), averaged over the last step, N, in B.
    pub node_force_n: Vec<Vector3<f64>>,
    accum: Vec<Vector3<f64>>,
    /// Slip of the cable through the fingers over the trial, m (along the pad plane).
    pub slip_m: f64,
    /// Direction the cable slides relative to the fingers, in B.
    pub slide_dir: Vector3<f64>,
}

#[derive(Debug, Clone, Default)]
struct Sleep {
    /// Wakes by cause: lifted, pushed, near a mover.
    wakes: [u64; 3],
    /// Mean force the constraints exerted on each sleeping node over the step, N.
    force: Vec<Vector3<f64>>,
    asleep: Vec<bool>,
    calm: Vec<u32>,
    supported: Vec<bool>,
    /// Per sleeping run end next to awake cable: the steps it has been one, and
    /// the force the awake cable exerted on it [`WAKE_REFERENCE_STEPS`] steps
    /// after it became one (the equilibrium it sleeps in).
    reference_force: Vec<(u32, Option<Vector3<f64>>)>,
    plug_calm: u32,
    plug_supported: bool,
}

/// The world.
#[derive(Debug)]
pub struct World {
    /// Stepping.
    pub config: SimConfig,
    /// Simulated time, s.
    pub time_s: f64,
    /// Steps taken.
    pub steps: u64,
    /// The cable and plug.
    pub cable: Cable,
    /// Board, table and fixtures.
    pub statics: Statics,
    /// The fixtures as they stand.
    pub fixtures: Vec<PlacedFixture>,
    /// Friction coefficients.
    pub friction: Friction,
    /// The arm.
    pub arm: ArmModel,
    /// The gripper.
    pub gripper: GripperModel,
    /// The grip.
    pub grip: Grip,
    /// Kinematic holds (tests).
    pub holders: Vec<Holder>,
    /// Extra forces on nodes (tests), N, in B.
    pub external_forces: Vec<(usize, Vector3<f64>)>,
    contacts: Vec<Contact>,
    detector: Detector,
    sleep: Sleep,
    pad_contact: PadContact,
    /// The external wrench on the tool over the last step, in B about the TCP.
    pub tcp_wrench_in_board: Wrench,
    /// Largest finger penetration into a rigid body over the last step, m.
    pub finger_penetration_m: f64,
    /// Whether the grip slid when the mobilities were last assigned.
    mobility_sliding: bool,
    /// Whether sleep, the plug's state or the grip changed since the
    /// mobilities were last assigned.
    mobility_dirty: bool,
    /// The held nodes when the mobilities were last assigned.
    mobility_holders: Vec<usize>,
    scratch: StepScratch,
}

/// Buffers a step fills and drops, kept to spare the allocations.
#[derive(Debug, Default)]
struct StepScratch {
    seg_awake: Vec<bool>,
    skip_finger: Vec<bool>,
    boundary: Vec<usize>,
}

/// Finger box half extents, m.
pub fn finger_half_extents() -> Vector3<f64> {
    Vector3::from(spec::gripper_geometry::FINGER_SIZE_M) * 0.5
}

/// The two finger boxes for a TCP pose and an opening.
pub fn finger_poses(tcp_in_board: &Isometry3<f64>, width_m: f64) -> FingerPoses {
    let h = finger_half_extents();
    let y = 0.5 * width_m + h.y;
    FingerPoses {
        pose: [
            tcp_in_board * Translation3::new(0.0, y, -h.z),
            tcp_in_board * Translation3::new(0.0, -y, -h.z),
        ],
        half_extents: h,
    }
}

/// Pad frame coordinates (P) of a point given in T.
pub fn pad_coordinates(point_in_tcp: &Vector3<f64>) -> Vector2<f64> {
    Vector2::new(
        point_in_tcp.x,
        point_in_tcp.z - spec::sim_model::PAD_CENTRE_Z_IN_TCP_M,
    )
}

/// A stretch of cable pressed on the pad along `along` (any length; a point
/// when it has none), whose imprint is at most `2 radius_m` wide.
fn line_element(along: Vector2<f64>, half_length_m: f64, radius_m: f64) -> PadElementShape {
    match along.try_normalize(1e-12) {
        Some(axis_in_pad) => PadElementShape::Line {
            axis_in_pad,
            half_length_m,
            max_half_width_m: radius_m,
        },
        None => PadElementShape::Point,
    }
}

fn inside_pad(p: &Vector2<f64>) -> bool {
    let [sx, sy] = spec::sim_model::PAD_SIZE_M;
    p.x.abs() <= 0.5 * sx && p.y.abs() <= 0.5 * sy
}

fn interpolate(a: &Isometry3<f64>, b: &Isometry3<f64>, t: f64) -> Isometry3<f64> {
    a.lerp_slerp(b, t)
}

/// The TCP pointing straight down (T z = -B z, T x = B x) at `position`.
pub fn tcp_down_at(position: Vector3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(
        position.into(),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    )
}

impl World {
    /// A world from `setup`.
    pub fn new(setup: WorldSetup) -> World {
        let cable = Cable::new(
            setup.params,
            &setup.cable_nodes_in_board_m,
            &setup.first_d1,
            None,
            setup.plug,
        );
        let mut cable = cable;
        if setup.clamped {
            cable.clamp_frame = Some(cable.q[0]);
            cable.mobility[0] = Mobility::Fixed;
        }
        let n = cable.nodes();
        let rng: Pcg64 = crate::scenario::stream(setup.seed, crate::scenario::Stream::Arm);
        World {
            config: setup.config,
            time_s: 0.0,
            steps: 0,
            statics: Statics::new(&setup.fixtures),
            fixtures: setup.fixtures,
            friction: setup.friction,
            arm: ArmModel::new(
                setup.tcp_in_board,
                rng,
                crate::scenario::stream(setup.seed, crate::scenario::Stream::ArmWrench),
            ),
            gripper: GripperModel::new(setup.gripper_width_m, setup.gripper_force_error),
            grip: Grip {
                member: vec![false; n],
                node_force_n: vec![Vector3::zeros(); n],
                accum: vec![Vector3::zeros(); n],
                ..Grip::default()
            },
            holders: Vec::new(),
            external_forces: Vec::new(),
            contacts: Vec::new(),
            detector: Detector::new(),
            sleep: Sleep {
                asleep: vec![false; n],
                force: vec![Vector3::zeros(); n],
                calm: vec![0; n],
                supported: vec![false; n],
                reference_force: vec![(0, None); n],
                ..Sleep::default()
            },
            pad_contact: PadContact::default(),
            tcp_wrench_in_board: Wrench::default(),
            finger_penetration_m: 0.0,
            mobility_sliding: false,
            mobility_dirty: true,
            mobility_holders: Vec::new(),
            scratch: StepScratch::default(),
            cable,
        }
    }

    /// Whether node `k` sleeps.
    pub fn is_asleep(&self, k: usize) -> bool {
        self.sleep.asleep.get(k).copied().unwrap_or(false)
    }

    /// Sleep bookkeeping of node `k`: asleep, calm steps, resting on something.
    pub fn sleep_state(&self, k: usize) -> (bool, u32, bool) {
        (
            self.sleep.asleep[k],
            self.sleep.calm[k],
            self.sleep.supported[k],
        )
    }

    /// How many times nodes were woken: lifted, pushed, by a moving neighbour or a mover nearby.
    pub fn wake_counts(&self) -> [u64; 3] {
        self.sleep.wakes
    }

    /// How many nodes sleep.
    pub fn asleep_count(&self) -> usize {
        self.sleep.asleep.iter().filter(|a| **a).count()
    }

    /// Wakes every node and the plug.
    pub fn wake_all(&mut self) {
        for k in 0..self.sleep.asleep.len() {
            self.wake(k);
        }
        if let Some(p) = &mut self.cable.plug {
            p.awake = true;
            self.mobility_dirty = true;
        }
        self.sleep.plug_calm = 0;
    }

    fn wake(&mut self, k: usize) {
        if self.sleep.asleep[k] {
            self.sleep.asleep[k] = false;
            self.mobility_dirty = true;
        }
        self.sleep.calm[k] = 0;
    }

    /// The contacts of the current step.
    pub fn contacts(&self) -> &[Contact] {
        &self.contacts
    }

    /// What touches the gel pad, from the last step.
    pub fn pad_contact(&self) -> &PadContact {
        &self.pad_contact
    }

    /// Width at which the fingers would touch a part between them, if the cable
    /// lies between the finger pads.
    fn part_between_fingers(&self, tcp: &Isometry3<f64>, width_m: f64) -> Option<f64> {
        let h = finger_half_extents();
        let r = self.cable.params.radius_m;
        let inv = tcp.inverse();
        // The gap's box lies in this ball: nodes outside it need no transform.
        let centre = (tcp * Point3::new(0.0, 0.0, -h.z)).coords;
        let half_gap = 0.5 * width_m + 0.5 * r;
        let reach2 = h.x * h.x + h.z * h.z + half_gap * half_gap;
        let between = self.cable.x.iter().any(|x| {
            if (x - centre).norm_squared() > reach2 {
                return false;
            }
            let t = inv * Point3::from(*x);
            t.x.abs() <= h.x
                && t.z <= 0.0
                && t.z >= -2.0 * h.z
                && t.y.abs() <= 0.5 * width_m + 0.5 * r
        });
        between.then_some(2.0 * r)
    }

    /// Updates which nodes the fingers pinch; returns whether that changed.
    fn update_grip_membership(&mut self, tcp: &Isometry3<f64>) -> bool {
        let pinching = self.gripper.pinching();
        if !pinching && !self.grip.active {
            return false;
        }
        let h = finger_half_extents();
        let r = self.cable.params.radius_m;
        let inv = tcp.inverse();
        // The pinch box (T: |x| <= h.x, -2 h.z <= z <= 0, |y| <= 2 r) lies in
        // this ball: nodes outside it need no transform.
        let centre = (tcp * Point3::new(0.0, 0.0, -h.z)).coords;
        let reach2 = h.x * h.x + h.z * h.z + 4.0 * r * r;
        let was_active = self.grip.active;
        let mut changed = false;
        self.grip.active = false;
        for k in 0..self.cable.nodes() {
            if !self.grip.member[k] && (self.cable.x[k] - centre).norm_squared() > reach2 {
                continue;
            }
            let inside = pinching && !self.cable.is_plug_node(k) && k != 0 && {
                let t = inv * Point3::from(self.cable.x[k]);
                t.x.abs() <= h.x && t.z <= 0.0 && t.z >= -2.0 * h.z && t.y.abs() <= 2.0 * r
            };
            if inside && !self.grip.member[k] {
                // Entering the pinch: onto the fingers' mid-plane.
                let mut t = inv * Point3::from(self.cable.x[k]);
                t.y = 0.0;
                self.cable.x[k] = (tcp * t).coords;
                if self.sleep.asleep[k] {
                    self.wake(k);
                }
            }
            changed |= inside != self.grip.member[k];
            self.grip.member[k] = inside;
            self.grip.active |= inside;
        }
        if changed {
            let member = &self.grip.member;
            self.grip.members.clear();
            self.grip
                .members
                .extend((0..member.len()).filter(|&k| member[k]));
        }
        if !self.grip.active || !was_active {
            changed |= self.grip.sliding;
            self.grip.sliding = false;
        }
        self.mobility_dirty |= changed;
        changed
    }

    /// The sliding pinch's plane turns with the fingers.
    fn turn_pinch_plane(&mut self, tcp: &Isometry3<f64>) {
        let normal = tcp.rotation * Vector3::y();
        for &k in &self.grip.members {
            if !self.holders.iter().any(|hd| hd.node == k) {
                self.cable.mobility[k] = Mobility::Plane(normal);
            }
        }
    }

    /// The mobilities and held frames the grip, sleep, the clamp and the
    /// holders give now.
    fn fresh_mobility(&self, tcp: &Isometry3<f64>) -> (Vec<Mobility>, Vec<bool>) {
        let mut mobility = vec![Mobility::Free; self.cable.nodes()];
        let mut q_fixed = vec![false; self.cable.segments()];
        self.fill_mobility(tcp, &mut mobility, &mut q_fixed);
        (mobility, q_fixed)
    }

    fn fill_mobility(&self, tcp: &Isometry3<f64>, mobility: &mut [Mobility], q_fixed: &mut [bool]) {
        let n = mobility.len();
        let normal = tcp.rotation * Vector3::y();
        let (member, asleep) = (&self.grip.member[..n], &self.sleep.asleep[..n]);
        let pinched = if self.grip.sliding {
            Mobility::Plane(normal)
        } else {
            Mobility::Fixed
        };
        for ((m, pinch), sleeps) in mobility.iter_mut().zip(member).zip(asleep) {
            *m = if *pinch {
                pinched
            } else if *sleeps {
                Mobility::Fixed
            } else {
                Mobility::Free
            };
        }
        if self.cable.clamp_frame.is_some() && n > 0 {
            mobility[0] = Mobility::Fixed;
        }
        for h in &self.holders {
            if h.node < n {
                mobility[h.node] = Mobility::Fixed;
            }
        }
        let any_holders = !self.holders.is_empty();
        let sliding = self.grip.sliding;
        for (j, fixed) in q_fixed.iter_mut().enumerate() {
            let both_fixed = matches!(mobility[j], Mobility::Fixed)
                && matches!(mobility[j + 1], Mobility::Fixed);
            *fixed = both_fixed && {
                let gripped = member[j] && member[j + 1] && !sliding;
                let sleeping = asleep[j] && asleep[j + 1];
                let clamp_sleep = j == 0 && asleep.get(1).copied().unwrap_or(false);
                let held = any_holders
                    && self.holders.iter().any(|h| h.node == j)
                    && self.holders.iter().any(|h| h.node == j + 1);
                gripped || sleeping || clamp_sleep || held
            };
        }
    }

    fn assign_mobility(&mut self, tcp: &Isometry3<f64>) {
        self.mobility_sliding = self.grip.sliding;
        self.mobility_dirty = false;
        self.mobility_holders.clear();
        self.mobility_holders
            .extend(self.holders.iter().map(|hd| hd.node));
        let mut mobility = std::mem::take(&mut self.cable.mobility);
        let mut q_fixed = std::mem::take(&mut self.cable.q_fixed);
        self.fill_mobility(tcp, &mut mobility, &mut q_fixed);
        self.cable.mobility = mobility;
        self.cable.q_fixed = q_fixed;
        self.cable.refresh_busy();
    }

    /// Debug builds check that mobilities kept from an earlier substep are
    /// the ones [`World::assign_mobility`] would give now.
    fn debug_check_mobility(&self, tcp: &Isometry3<f64>) {
        if cfg!(debug_assertions) {
            let (mobility, q_fixed) = self.fresh_mobility(tcp);
            debug_assert!(
                mobility == self.cable.mobility && q_fixed == self.cable.q_fixed,
                "kept mobilities are stale at t = {} s",
                self.time_s
            );
        }
    }

    /// Advances one fixed step.
    pub fn step(&mut self) {
        let dt = self.config.dt_s;
        let substeps = self.config.substeps.max(1);
        let h = dt / substeps as f64;
        let gravity = self.config.gravity;

        // 1. Devices.
        let tcp0 = self.arm.physical_tcp_in_board();
        let width0 = self.gripper.width_m;
        let part = self.part_between_fingers(&tcp0, width0);
        self.arm.step(dt, self.tcp_wrench_in_board);
        self.gripper.step(dt, part);
        let tcp1 = self.arm.physical_tcp_in_board();
        let width1 = self.gripper.width_m;
        let fingers1 = finger_poses(&tcp1, width1);

        // 2. Wake near the fingers and the plug, and what a holder took.
        if self.config.sleeping {
            self.wake_near_movers(&tcp0, &tcp1, width0.max(width1));
        }
        for i in 0..self.holders.len() {
            let k = self.holders[i].node;
            if k < self.cable.nodes() && self.sleep.asleep[k] {
                self.sleep.wakes[1] += 1;
                self.wake(k);
            }
        }
        self.update_grip_membership(&tcp0);

        // 3. Contacts for the step.
        let mut scratch = std::mem::take(&mut self.scratch);
        let asleep = &self.sleep.asleep;
        scratch.seg_awake.clear();
        scratch
            .seg_awake
            .extend(asleep.windows(2).map(|w| !(w[0] && w[1])));
        let member = &self.grip.member;
        scratch.skip_finger.clear();
        scratch
            .skip_finger
            .extend(member.windows(2).map(|w| w[0] || w[1]));
        let (seg_awake, skip_finger) = (&scratch.seg_awake, &scratch.skip_finger);
        let finger_travel = (tcp1.translation.vector - tcp0.translation.vector).norm()
            + (width1 - width0).abs()
            + tcp1.rotation.angle_to(&tcp0.rotation) * 0.06;
        let mut contacts = std::mem::take(&mut self.contacts);
        self.detector.detect(
            &self.cable,
            seg_awake,
            &self.statics,
            Some(&fingers1),
            skip_finger,
            &self.friction,
            self.config.contact_margin_m + finger_travel,
            dt,
            &mut contacts,
        );

        for a in self.grip.accum.iter_mut() {
            *a = Vector3::zeros();
        }
        let mut holder_accum = vec![Vector3::zeros(); self.holders.len()];
        let holder_start: Vec<Vector3<f64>> = self
            .holders
            .iter()
            .map(|hd| self.cable.x[hd.node])
            .collect();

        let n_nodes = self.cable.nodes();
        scratch.boundary.clear();
        for k in 0..n_nodes {
            let asleep = &self.sleep.asleep;
            if (asleep[k] && ((k > 0 && !asleep[k - 1]) || (k + 1 < n_nodes && !asleep[k + 1])))
                || self.cable.is_plug_node(k)
            {
                scratch.boundary.push(k);
            }
        }
        let boundary = &scratch.boundary;

        // 4. Substeps.
        for s in 0..substeps {
            let a = s as f64 / substeps as f64;
            let b = (s + 1) as f64 / substeps as f64;
            let tcp_a = interpolate(&tcp0, &tcp1, a);
            let tcp_b = interpolate(&tcp0, &tcp1, b);
            let width_a = width0 + (width1 - width0) * a;
            let width_b = width0 + (width1 - width0) * b;
            let fingers_a = finger_poses(&tcp_a, width_a);
            let fingers_b = finger_poses(&tcp_b, width_b);
            // Mobility changes within a step only where the fingers pinch.
            if s == 0 {
                let changed = self.update_grip_membership(&tcp_a);
                let holders_moved = self.holders.len() != self.mobility_holders.len()
                    || self
                        .holders
                        .iter()
                        .zip(&self.mobility_holders)
                        .any(|(hd, k)| hd.node != *k);
                if changed
                    || holders_moved
                    || self.mobility_dirty
                    || self.grip.sliding != self.mobility_sliding
                {
                    self.assign_mobility(&tcp_a);
                } else {
                    if self.grip.sliding {
                        self.turn_pinch_plane(&tcp_a);
                    }
                    self.debug_check_mobility(&tcp_a);
                }
            } else if self.grip.active || self.gripper.pinching() {
                let changed = self.update_grip_membership(&tcp_a);
                if changed || self.grip.sliding != self.mobility_sliding {
                    self.assign_mobility(&tcp_a);
                } else {
                    if self.grip.sliding {
                        self.turn_pinch_plane(&tcp_a);
                    }
                    self.debug_check_mobility(&tcp_a);
                }
            }

            for (k, f) in &self.external_forces {
                if *k < self.cable.nodes() {
                    let w = self.cable.base_inv_mass(*k);
                    self.cable.v[*k] += f * (h * w);
                }
            }
            for &k in &self.grip.members {
                self.cable.owner_moves(k);
            }
            for hd in &self.holders {
                if hd.node < self.cable.nodes() {
                    self.cable.owner_moves(hd.node);
                }
            }
            self.cable
                .predict(h, &gravity, spec::sim_model::AIR_DAMPING_PER_S);

            // Owners move their fixed nodes.
            let pad_motion = tcp_b * tcp_a.inverse();
            if self.grip.active {
                let normal = tcp_b.rotation * Vector3::y();
                let mid = tcp_b.translation.vector;
                for &k in &self.grip.members {
                    if self.grip.sliding {
                        // Keep the pinched nodes on the fingers' mid-plane.
                        let d = normal.dot(&(self.cable.x[k] - mid));
                        self.cable.x[k] -= normal * d;
                    } else {
                        self.cable.x[k] = (pad_motion * Point3::from(self.cable.x[k])).coords;
                    }
                }
                for &j in &self.grip.members {
                    if j + 1 < self.cable.nodes()
                        && self.grip.member[j + 1]
                        && self.cable.q_fixed[j]
                    {
                        self.cable.q[j] = pad_motion.rotation * self.cable.q[j];
                    }
                }
            }
            for (i, hd) in self.holders.iter().enumerate() {
                if hd.node < self.cable.nodes() {
                    self.cable.x[hd.node] =
                        holder_start[i] + (hd.target_in_board_m - holder_start[i]) * b;
                }
            }

            if self.grip.active && self.grip.sliding {
                self.grip_kinetic_friction(h);
            }
            self.cable.solve_bend_twist(h);
            self.cable.solve_shear();
            self.cable.solve_stretch(h);
            crate::physics::contacts::solve(
                &mut self.cable,
                &mut contacts,
                Some(&fingers_b),
                Some(&fingers_a),
            );
            self.cable.update_velocities(h);
            if self.grip.active {
                self.grip_after_substep(h, &gravity, &tcp_b, &pad_motion);
            }
            for (i, hd) in self.holders.iter().enumerate() {
                holder_accum[i] += self.cable.reaction[hd.node] / (h * h);
            }
            if self.config.sleeping {
                // Only the ends of sleeping runs (and the plug) feel the awake cable.
                let scale = 1.0 / (h * h * substeps as f64);
                for &k in boundary {
                    self.sleep.force[k] += self.cable.reaction[k] * scale;
                }
            }
        }
        if self.config.sleeping {
            self.wake_by_force(&gravity);
        }
        for a in self.grip.accum.iter_mut() {
            *a /= substeps as f64;
        }
        self.grip.node_force_n.clone_from(&self.grip.accum);
        for (i, hd) in self.holders.iter_mut().enumerate() {
            hd.force_n = holder_accum[i] / substeps as f64;
        }

        self.cable.plastic_flow();

        // 5. Sleep, wrench, pad contact.
        self.mark_support(&contacts);
        if self.config.sleeping {
            self.fall_asleep();
        }
        self.scratch = scratch;
        self.contacts = contacts;
        self.sum_wrench_and_pad(&tcp1, &fingers1, substeps as f64 * h * h);
        self.time_s += dt;
        self.steps += 1;
    }

    /// Kinetic friction on sliding pinched nodes: a force `mu_k * 2 F / n` on
    /// each, against the slide, applied before the constraints like any force.
    fn grip_kinetic_friction(&mut self, h: f64) {
        let count = self.grip.members.len();
        if count == 0 {
            return;
        }
        let mu_k = self.friction.finger * self.friction.kinetic_ratio;
        let per_node = mu_k * 2.0 * self.gripper.actual_force_n() / count as f64;
        let impulse = -self.grip.slide_dir * (per_node * h * h);
        for &k in &self.grip.members {
            self.cable.apply(k, &impulse);
            // The fingers feel the opposite of the friction on the cable.
            self.grip.accum[k] -= impulse / (h * h);
        }
    }

    /// After a substep: a sticking grip compares the force the cable exerts on
    /// the pinched nodes with the static limit `mu_s * 2 F`; a sliding grip
    /// sticks again once the cable no longer moves along the slide relative to
    /// the fingers.
    fn grip_after_substep(
        &mut self,
        h: f64,
        gravity: &Vector3<f64>,
        tcp: &Isometry3<f64>,
        pad_motion: &Isometry3<f64>,
    ) {
        let normal = tcp.rotation * Vector3::y();
        let mut total = Vector3::zeros();
        let mut slip_velocity = Vector3::zeros();
        let mut count = 0.0;
        for &k in &self.grip.members {
            let m = 1.0 / self.cable.node_inv_mass;
            let f = self.cable.reaction[k] / (h * h)
                + if self.grip.sliding {
                    Vector3::zeros()
                } else {
                    gravity * m
                };
            self.grip.accum[k] += f;
            total += f;
            let carried = (pad_motion * Point3::from(self.cable.x_prev[k])).coords;
            slip_velocity += (self.cable.x[k] - carried) / h;
            count += 1.0;
        }
        if count == 0.0 {
            return;
        }
        if self.grip.sliding {
            let u = slip_velocity / count;
            let u = u - normal * u.dot(&normal);
            self.grip.slip_m += u.norm() * h;
            if u.dot(&self.grip.slide_dir) <= 0.0 {
                self.grip.sliding = false;
            } else {
                self.grip.slide_dir = u.normalize();
            }
        } else {
            let tangential = total - normal * total.dot(&normal);
            let limit = self.friction.finger * 2.0 * self.gripper.actual_force_n();
            if tangential.norm() > limit {
                self.grip.sliding = true;
                self.grip.slide_dir = tangential.normalize();
            }
        }
    }

    /// Wakes a sleeping run's end node when the awake cable next to it moves
    /// faster than [`WAKE_SPEED_M_PER_S`], or when the force the awake cable
    /// exerts on it has changed, since it settled, by more than the static
    /// friction of the whole run (at most [`WAKE_FRICTION_NODES`] nodes) plus
    /// [`WAKE_FORCE_TOLERANCE_N`], or its upward part by more than the node's
    /// weight (it is being peeled off), or when the force exceeds
    /// [`WAKE_ABSOLUTE_FORCE_N`] at all.
    ///
    /// The change, not the force itself: a run falls asleep in equilibrium, and
    /// the elastic stress a resting cable keeps (a bend held by friction further
    /// along, a span between supports, a plug's weight) is balanced by the
    /// sleeping side, which exerts no force the awake side could measure.
    fn wake_by_force(&mut self, gravity: &Vector3<f64>) {
        let g = gravity.norm();
        let up = if g > 0.0 { -gravity / g } else { Vector3::z() };
        let weight = g / self.cable.node_inv_mass;
        let mu = self.friction.board.min(self.friction.fixture);
        let n = self.cable.nodes();
        let mut is_end = vec![false; n];
        let mut k = 0;
        while k < n {
            if !self.sleep.asleep[k] {
                k += 1;
                continue;
            }
            let a = k;
            while k < n && self.sleep.asleep[k] {
                k += 1;
            }
            let b = k - 1;
            let held = (b - a + 1).min(WAKE_FRICTION_NODES) as f64;
            for (e, outside) in [(a, a.checked_sub(1)), (b, Some(b + 1).filter(|o| *o < n))] {
                let Some(o) = outside else { continue };
                is_end[e] = true;
                let f = self.sleep.force[e];
                let moving = self.cable.v[o].norm() > WAKE_SPEED_M_PER_S;
                let (steps, reference) = &mut self.sleep.reference_force[e];
                *steps = steps.saturating_add(1);
                let change = match reference {
                    Some(reference) => f - *reference,
                    None => {
                        if *steps >= WAKE_REFERENCE_STEPS {
                            *reference = Some(f);
                        }
                        Vector3::zeros()
                    }
                };
                let lifted = change.dot(&up) > weight;
                // Whatever the reference, a pull this hard is no resting stress
                // (also while the reference is still being waited for).
                let pushed = change.norm() > mu * weight * held + WAKE_FORCE_TOLERANCE_N
                    || f.norm() > WAKE_ABSOLUTE_FORCE_N;
                if moving || lifted || pushed {
                    if self.sleep.asleep[e] {
                        self.sleep.wakes[if lifted {
                            0
                        } else if pushed {
                            1
                        } else {
                            2
                        }] += 1;
                    }
                    self.wake(e);
                }
            }
        }
        for (reference, end) in self.sleep.reference_force.iter_mut().zip(&is_end) {
            if !end {
                *reference = (0, None);
            }
        }
        let mut forces = std::mem::take(&mut self.sleep.force);
        if let Some(p) = &mut self.cable.plug
            && !p.awake
        {
            let r = forces[n - 1];
            let plug_weight = spec::plug::MASS_KG * g;
            let lift = r.dot(&up);
            let horizontal = (r - up * lift).norm();
            let moving = n >= 2 && self.cable.v[n - 2].norm() > WAKE_SPEED_M_PER_S;
            if moving
                || lift > 2.0 * plug_weight
                || horizontal > mu * plug_weight + WAKE_FORCE_TOLERANCE_N
            {
                p.awake = true;
                self.mobility_dirty = true;
                self.sleep.plug_calm = 0;
            }
        }
        for f in forces.iter_mut() {
            *f = Vector3::zeros();
        }
        self.sleep.force = forces;
    }

    fn wake_near_movers(&mut self, tcp0: &Isometry3<f64>, tcp1: &Isometry3<f64>, width: f64) {
        let cuboid = Cuboid::new(finger_half_extents());
        let mut zones: Vec<Aabb> = Vec::new();
        for tcp in [tcp0, tcp1] {
            let f = finger_poses(tcp, width);
            for pose in &f.pose {
                zones.push(cuboid.compute_aabb(pose).loosened(WAKE_DISTANCE_M));
            }
        }
        if let Some(p) = &self.cable.plug
            && p.awake
        {
            let shell = p.shell_in_board();
            for (centre, half) in crate::physics::contacts::plug_boxes() {
                let pose = shell * Translation3::from(centre);
                zones.push(
                    Cuboid::new(half)
                        .compute_aabb(&pose)
                        .loosened(WAKE_DISTANCE_M),
                );
            }
        }
        let finger_zones = 4;
        let all_zones = zones.iter().skip(1).fold(zones[0], |all, z| all.merged(z));
        let mut plug_near = false;
        for k in 0..self.cable.nodes() {
            let x = Point3::from(self.cable.x[k]);
            if !all_zones.contains_local_point(&x) {
                continue;
            }
            let is_plug = self.cable.is_plug_node(k);
            // The plug's own zone does not wake the plug.
            let zones_here = if is_plug {
                &zones[..finger_zones]
            } else {
                &zones[..]
            };
            if zones_here.iter().any(|z| z.contains_local_point(&x)) {
                if self.sleep.asleep[k] {
                    self.sleep.wakes[2] += 1;
                    self.wake(k);
                }
                self.sleep.calm[k] = 0;
                if is_plug {
                    plug_near = true;
                }
            }
        }
        if plug_near {
            if let Some(p) = &mut self.cable.plug {
                p.awake = true;
                self.mobility_dirty = true;
            }
            self.sleep.plug_calm = 0;
        }
    }

    fn mark_support(&mut self, contacts: &[Contact]) {
        self.sleep.supported.fill(false);
        self.sleep.plug_supported = false;
        for c in contacts {
            if c.impulse_normal <= 0.0 || !matches!(c.other, Other::Static(_)) {
                continue;
            }
            match c.body {
                Body::Node(k) => self.sleep.supported[k] = true,
                Body::Segment { j, t } => {
                    if t < 0.75 {
                        self.sleep.supported[j] = true;
                    }
                    if t > 0.25 {
                        self.sleep.supported[j + 1] = true;
                    }
                }
                Body::Plug(_) => self.sleep.plug_supported = true,
            }
        }
    }

    /// Whether node `k` is held by something other than the cable (the clamp,
    /// the grip, a holder): it never sleeps and bounds the islands.
    fn anchored(&self, k: usize) -> bool {
        (k == 0 && self.cable.clamp_frame.is_some())
            || self.grip.member[k]
            || self.holders.iter().any(|h| h.node == k)
    }

    /// Counts each node's calm steps (slower than [`SLEEP_SPEED_M_PER_S`]) and
    /// puts to sleep, after [`SLEEP_AFTER_STEPS`] calm steps:
    /// - a node that rests on a static shape, on its own (friction holds it);
    /// - a whole island, every node between two anchors or sleeping runs (and
    ///   the plug if the island reaches it), when all of it is calm: it is in
    ///   equilibrium however it is carried (a span between two supports, a
    ///   stretch held up by its own stiffness, a hanging plug), as rigid-body
    ///   engines put islands to sleep.
    fn fall_asleep(&mut self) {
        let n = self.cable.nodes();
        for k in 0..n {
            if self.sleep.asleep[k] || self.cable.is_plug_node(k) || self.anchored(k) {
                continue;
            }
            if self.cable.v[k].norm() < SLEEP_SPEED_M_PER_S {
                self.sleep.calm[k] = self.sleep.calm[k].saturating_add(1);
            } else {
                self.sleep.calm[k] = 0;
            }
            if self.sleep.calm[k] >= SLEEP_AFTER_STEPS && self.sleep.supported[k] {
                self.sleep.asleep[k] = true;
                self.mobility_dirty = true;
                self.cable.v[k] = Vector3::zeros();
            }
        }
        let mut plug_calm = false;
        if let Some(p) = &mut self.cable.plug
            && p.awake
        {
            let calm = p.vel.norm() < SLEEP_SPEED_M_PER_S && p.omega.norm() < 0.01;
            self.sleep.plug_calm = if calm { self.sleep.plug_calm + 1 } else { 0 };
            plug_calm = self.sleep.plug_calm >= SLEEP_AFTER_STEPS;
            if plug_calm && self.sleep.plug_supported {
                p.awake = false;
                self.mobility_dirty = true;
                p.vel = Vector3::zeros();
                p.omega = Vector3::zeros();
            }
        }
        // Islands.
        let plug_still = self.cable.plug.as_ref().is_none_or(|p| !p.awake);
        let mut k = 0;
        while k < n {
            if self.sleep.asleep[k] || self.anchored(k) {
                k += 1;
                continue;
            }
            let a = k;
            while k < n && !self.sleep.asleep[k] && !self.anchored(k) {
                k += 1;
            }
            let calm = (a..k).all(|i| {
                if self.cable.is_plug_node(i) {
                    plug_still || plug_calm
                } else {
                    self.sleep.calm[i] >= SLEEP_AFTER_STEPS
                }
            });
            if !calm {
                continue;
            }
            for i in a..k {
                if self.cable.is_plug_node(i) {
                    if let Some(p) = &mut self.cable.plug {
                        p.awake = false;
                        self.mobility_dirty = true;
                        p.vel = Vector3::zeros();
                        p.omega = Vector3::zeros();
                    }
                } else {
                    self.sleep.asleep[i] = true;
                    self.mobility_dirty = true;
                    self.cable.v[i] = Vector3::zeros();
                }
            }
        }
    }

    fn sum_wrench_and_pad(&mut self, tcp: &Isometry3<f64>, fingers: &FingerPoses, sum_h2: f64) {
        let mut force = Vector3::zeros();
        let mut torque = Vector3::zeros();
        let origin = tcp.translation.vector;
        let inv_rot = tcp.rotation.inverse();
        let mut points = Vec::new();
        // The grip.
        if self.grip.active {
            let members: Vec<usize> = (0..self.cable.nodes())
                .filter(|k| self.grip.member[*k])
                .collect();
            for &k in &members {
                let f = self.grip.node_force_n[k];
                force += f;
                torque += (self.cable.x[k] - origin).cross(&f);
            }
            self.grip_pad_elements(tcp, &members, &mut points);
        }
        // Finger contacts.
        let r = self.cable.params.radius_m;
        for c in &self.contacts {
            let Other::Finger(i) = c.other else { continue };
            if c.impulse_normal <= 0.0 {
                continue;
            }
            let n_world = fingers.pose[i].rotation * c.normal_other;
            let on_cable = n_world * c.impulse_normal + c.impulse_friction;
            let f_on_finger = -on_cable / sum_h2;
            let at = (fingers.pose[i] * Point3::from(c.point_other)).coords;
            force += f_on_finger;
            torque += (at - origin).cross(&f_on_finger);
            if i == 0 && c.normal_other.y < -0.5 {
                let t = inv_rot * (at - origin);
                let p = pad_coordinates(&t);
                if inside_pad(&p) {
                    let f_t = inv_rot * f_on_finger;
                    let _ = r;
                    points.push(PadContactPoint {
                        position_in_pad_m: p,
                        normal_force_n: c.impulse_normal / sum_h2,
                        traction_n: Vector2::new(f_t.x, f_t.z),
                        shape: PadElementShape::Point,
                    });
                }
            }
        }
        // Fingers against rigid things.
        let k_env = spec::sim_model::ARM_CONTACT_STIFFNESS_N_PER_M;
        let cuboid = Cuboid::new(fingers.half_extents);
        let mut deepest: f64 = 0.0;
        for pose in &fingers.pose {
            let aabb = cuboid.compute_aabb(pose);
            for s in &self.statics.shapes {
                if !aabb.intersects(&s.aabb) {
                    continue;
                }
                if let Ok(Some(c)) = contact(pose, &cuboid, &s.pose, s.shape.as_ref(), 0.0)
                    && c.dist < 0.0
                {
                    let f = c.normal2.into_inner() * (k_env * -c.dist);
                    force += f;
                    torque += (c.point1.coords - origin).cross(&f);
                    deepest = deepest.max(-c.dist);
                }
            }
        }
        self.finger_penetration_m = deepest;
        self.tcp_wrench_in_board = Wrench {
            force_n: force,
            torque_nm: torque,
        };
        self.pad_contact = PadContact { points };
    }

    fn grip_pad_elements(
        &self,
        tcp: &Isometry3<f64>,
        members: &[usize],
        out: &mut Vec<PadContactPoint>,
    ) {
        let l = self.cable.params.segment_length_m;
        // The widest imprint a stretch of cable leaves on the gel (half of it).
        let r =
            self.cable.params.radius_m * spec::sim_model::GEL_IMPRINT_MAX_WIDTH_OVER_CABLE_DIAMETER;
        let per_seg = (l / 0.0005).ceil() as usize;
        let segs: Vec<usize> = members
            .iter()
            .copied()
            .filter(|k| k + 1 < self.cable.nodes() && self.grip.member[k + 1])
            .collect();
        let force = self.gripper.actual_force_n();
        let inv = tcp.inverse();
        let inv_rot = tcp.rotation.inverse();
        let degree = |k: usize| {
            let mut d: f64 = 0.0;
            if k > 0 && self.grip.member[k - 1] {
                d += 1.0;
            }
            if k + 1 < self.cable.nodes() && self.grip.member[k + 1] {
                d += 1.0;
            }
            d
        };
        if segs.is_empty() {
            // A single pinched node: one element.
            if let Some(&k) = members.first() {
                let t = inv * Point3::from(self.cable.x[k]);
                let p = pad_coordinates(&t.coords);
                if inside_pad(&p) {
                    let f_t = inv_rot * (self.grip.node_force_n[k] * 0.5);
                    // The node stands for the cable from half a segment before
                    // it to half a segment after it, along its tangent.
                    let (ka, kb) = (k.saturating_sub(1), (k + 1).min(self.cable.nodes() - 1));
                    let d = inv_rot * (self.cable.x[kb] - self.cable.x[ka]);
                    out.push(PadContactPoint {
                        position_in_pad_m: p,
                        normal_force_n: force,
                        traction_n: Vector2::new(f_t.x, f_t.z),
                        shape: line_element(Vector2::new(d.x, d.z), 0.5 * l, r),
                    });
                }
            }
            return;
        }
        let total_elems = (segs.len() * per_seg) as f64;
        for &j in &segs {
            let (a, b) = (self.cable.x[j], self.cable.x[j + 1]);
            // Each element stands for its share of the segment, as seen on the pad.
            let along = inv_rot * (b - a);
            let along = Vector2::new(along.x, along.z);
            let shape = line_element(along, 0.5 * along.norm() / per_seg as f64, r);
            let fa = self.grip.node_force_n[j] * 0.5 / (degree(j).max(1.0) * per_seg as f64 * 0.5);
            let fb = self.grip.node_force_n[j + 1] * 0.5
                / (degree(j + 1).max(1.0) * per_seg as f64 * 0.5);
            for i in 0..per_seg {
                let s = (i as f64 + 0.5) / per_seg as f64;
                let p_world = a * (1.0 - s) + b * s;
                let t = inv * Point3::from(p_world);
                let p = pad_coordinates(&t.coords);
                if !inside_pad(&p) {
                    continue;
                }
                let f = fa * (1.0 - s) + fb * s;
                let f_t = inv_rot * f;
                out.push(PadContactPoint {
                    position_in_pad_m: p,
                    normal_force_n: force / total_elems,
                    traction_n: Vector2::new(f_t.x, f_t.z),
                    shape,
                });
            }
        }
    }

    /// The physical state now.
    pub fn snapshot(&self) -> WorldSnapshot {
        let tcp = self.arm.physical_tcp_in_board();
        let grasped = if self.grip.active {
            let members: Vec<usize> = (0..self.cable.nodes())
                .filter(|k| self.grip.member[*k])
                .collect();
            let mean = members.iter().sum::<usize>() as f64 / members.len().max(1) as f64;
            Some(mean * self.cable.params.segment_length_m)
        } else {
            None
        };
        WorldSnapshot {
            time_s: self.time_s,
            cable_centreline_in_board_m: self.cable.x.iter().map(|x| Point3::from(*x)).collect(),
            plug_shell_in_board: self
                .cable
                .plug
                .as_ref()
                .map(|p| p.shell_in_board())
                .unwrap_or_else(|| {
                    Isometry3::translation(
                        self.cable.x[self.cable.nodes() - 1].x,
                        self.cable.x[self.cable.nodes() - 1].y,
                        self.cable.x[self.cable.nodes() - 1].z,
                    )
                }),
            tcp_in_board: tcp,
            gripper_width_m: self.gripper.width_m,
            grasped_arc_length_m: grasped,
            pad_contact: self.pad_contact.clone(),
            protective_stop: self.arm.mode == ArmMode::ProtectiveStop,
        }
    }
}
