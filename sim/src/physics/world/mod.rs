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
//! finger pads, the nodes inside the pinch are held only by friction, per node
//! and pad: each node's share `F / n` of the grip force presses it on each pad,
//! its cone is `mu_s F / n` a pad. A sticking grip moves the nodes rigidly with
//! the fingers (from where the closing fingers' contacts left them; nothing
//! projects them onto the fingers' mid-plane) and sums the force the rest of the
//! cable, their weight and static shapes exert on them into the resultant in the
//! pad plane and the moment about the pad normal; the cones summed over the patch
//! bound both (`mu_s 2 F`, `mu_s 2 F / n * sum |r_k|`) and the ellipse through
//! the two is the limit surface. Beyond it the nodes slide, each against its own
//! slip with kinetic friction `mu_k 2 F / n`, free in their planes between the
//! pads, until the slip stops. A held node pushed into a static shape meets it
//! with the arm's contact stiffness; the push reaches the fingers (wrench, pad
//! traction) through the friction. Nodes enter and leave the pinch as the cable
//! moves. The frames between pinched nodes follow them through shear; their
//! twist about the cable's axis is not held by the grip.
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
use parry3d_f64::shape::{Cuboid, Cylinder, Shape};
use rand_pcg::Pcg64;

use cablebt_core::spec;
use cablebt_hw::{ArmMode, Wrench};

use crate::physics::arm::ArmModel;
use crate::physics::cable::{Cable, Mobility, RodParams};
use crate::physics::cable_contacts::CableContacts;
use crate::physics::contacts::{Body, Contact, Detector, FingerPoses, Friction, Other};
use crate::physics::gripper::GripperModel;
use crate::physics::statics::Statics;
use crate::snapshot::{PadContact, PadContactPoint, PadElementShape, PlacedFixture, WorldSnapshot};

pub use plug_grip::{PLUG_PAD_GRID_M, PlugGrip, plug_grasp_boxes};

mod grip;
mod plug_grip;
mod sleep;
mod step;
mod wrench;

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
    /// Per node: the push of static shapes on a held (sticking) node this
    /// substep, N (a penalty on the penetration the fingers drive it into).
    penalty: Vec<Vector3<f64>>,
    /// Per node: its slide relative to the pads this substep before the
    /// kinetic friction took its share, m (in the pad plane).
    drive_m: Vec<Vector3<f64>>,
    /// Slip of the cable through the fingers over the trial, m (mean over the
    /// pinched nodes, along the pad plane).
    pub slip_m: f64,
    /// Per node: the direction it slides relative to the fingers, in B (while
    /// the grip slides).
    pub slide_dir: Vec<Vector3<f64>>,
    /// Per node: where it sat between the pads along T's y when it entered
    /// the pinch, m (the contacts of the closing fingers placed it there; a
    /// sliding node stays in that plane).
    pub offset_m: Vec<f64>,
    /// The resultant force (pad plane) and moment (about the pad normal, at the
    /// patch's centre) the cable exerted on the fingers over the last step,
    /// as fractions of the patch's static limits (the limit surface is the
    /// unit circle of these two).
    pub load_fraction: (f64, f64),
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
    /// The fingers' hold on the plug.
    pub plug_grip: PlugGrip,
    /// Kinematic holds (tests).
    pub holders: Vec<Holder>,
    /// Extra forces on nodes (tests), N, in B.
    pub external_forces: Vec<(usize, Vector3<f64>)>,
    contacts: Vec<Contact>,
    detector: Detector,
    /// The cable's contacts with itself and its plug.
    pub cable_contacts: CableContacts,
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

/// The WSG-50's body (a box above the fingers) and the wrist (a cylinder
/// along T's z above the body) for a TCP pose, as the camera draws them
/// (`spec::gripper_geometry`): shapes and their poses in B.
pub fn gripper_body(
    tcp_in_board: &Isometry3<f64>,
) -> (Cuboid, Isometry3<f64>, Cylinder, Isometry3<f64>) {
    use spec::gripper_geometry::*;
    let fz = FINGER_SIZE_M[2];
    let [bx, by, bz] = BODY_SIZE_M;
    let body = Cuboid::new(Vector3::new(0.5 * bx, 0.5 * by, 0.5 * bz));
    let body_pose = tcp_in_board * Translation3::new(0.0, 0.0, -fz - 0.5 * bz);
    // parry's cylinders run along their local y: turn y onto T's z.
    let wrist = Cylinder::new(0.5 * WRIST_LENGTH_M, WRIST_RADIUS_M);
    let wrist_pose = tcp_in_board
        * Isometry3::from_parts(
            Translation3::new(0.0, 0.0, -fz - bz - 0.5 * WRIST_LENGTH_M),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2),
        );
    (body, body_pose, wrist, wrist_pose)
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
                slide_dir: vec![Vector3::zeros(); n],
                offset_m: vec![0.0; n],
                node_force_n: vec![Vector3::zeros(); n],
                accum: vec![Vector3::zeros(); n],
                penalty: vec![Vector3::zeros(); n],
                drive_m: vec![Vector3::zeros(); n],
                ..Grip::default()
            },
            plug_grip: PlugGrip::default(),
            holders: Vec::new(),
            external_forces: Vec::new(),
            contacts: Vec::new(),
            detector: Detector::new(),
            cable_contacts: CableContacts::new(),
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
