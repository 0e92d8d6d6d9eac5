//! The simulated cell behind the `hw` traits.
//!
//! [`SimCell`] owns the [`World`] (behind one `Arc<Mutex<_>>`) with the sensors
//! that read it: the GelSight stream (a frame every 1/60 s of simulated time,
//! delivered 75 ms later) and the Kinect model. [`SimCell::rig_with_touch`]
//! hands out one backend per device trait, all sharing that state, with the
//! caller's tactile perception on top ([`SimCell::rig_with_ground_truth_touch`]
//! is the oracle, chosen by name; [`SimCell::rig_without_touch`] has none); [`Clock::advance_to`] is the
//! only thing that steps the physics, so a tree ticks against the simulator
//! exactly as against the real cell.
//!
//! Frames: the world works in the board frame B; the devices speak the robot
//! base frame R (`cablebt_core::frames::base_from_board`, axes parallel).

use std::collections::VecDeque;
use std::sync::Arc;

use nalgebra::{Isometry3, Vector3};
use parking_lot::Mutex;
use rand_pcg::Pcg64;

use cablebt_core::frames::base_from_board;
use cablebt_core::spec;
use cablebt_hw::{
    Arm, ArmMode, ArmState, Camera, Clock, Device, ForceModeCommand, Gripper, GripperState,
    HwError, Operation, PointCloud, Rig, TactileFrame, TactileGroundTruth, TactileSensor,
    TactileState, TactileStateSource, Twist, Wrench,
};

use crate::history::History;
use crate::physics::cable::RodParams;
use crate::physics::contacts::Friction;
use crate::physics::world::{SimConfig, World, WorldSetup, tcp_down_at};
use crate::scenario::{Stream, stream};
use crate::sensors::camera::{CameraScene, KinectModel};
use crate::sensors::gelsight::GelSightStream;
use crate::snapshot::{Scenario, WorldSnapshot};

/// Where the TCP waits at the start, in B: above the board's near middle,
/// pointing down, 0.25 m up.
pub const HOME_TCP_IN_BOARD_M: [f64; 3] = [0.30, 0.05, 0.25];
/// The gripper's opening at the start, m.
pub const HOME_GRIPPER_WIDTH_M: f64 = 0.08;
/// Longest time the cable is left to settle before t = 0, s.
pub const SETTLE_MAX_S: f64 = 1.5;

/// The world and the sensors that read it.
#[derive(Debug)]
pub struct CellState {
    /// The physics.
    pub world: World,
    /// The trial.
    pub scenario: Scenario,
    /// The GelSight frames.
    pub tactile: GelSightStream,
    /// The Kinect (static part rendered once).
    pub kinect: KinectModel,
    /// Noise of camera captures.
    pub camera_rng: Pcg64,
    /// Clouds captured so far.
    pub camera_captures: u64,
    /// GelSight frames synthesised so far.
    pub tactile_frames: u64,
    /// The physical state recorded for the referee as the world steps.
    pub history: History,
}

impl CellState {
    /// One physics step, then the tactile capture due in it.
    pub fn step(&mut self) {
        self.world.step();
        self.history.record_if_due(&self.world);
        let now = self.world.time_s;
        let contact = self.world.pad_contact().clone();
        if self.tactile.capture_if_due(now, &contact) {
            self.tactile_frames += 1;
        }
    }
}

/// The simulated cell.
#[derive(Debug, Clone)]
pub struct SimCell {
    state: Arc<Mutex<CellState>>,
}

/// The first material frame's d1 whose parallel transport along `nodes` ends
/// with the last frame's d1 along `want` (made normal to the last tangent), so
/// the plug lies on one of its wide faces (spec: the plug lies on the board;
/// sim README: "the plug lies on either wide face"). Along a layout flat on
/// the board the transport keeps d1 vertical and this is `want` itself; along
/// a held start's path, which rises to the fingers and drops back while it
/// turns, the transport twists d1 about the tangent and the plug would start
/// on its edge, half inside the board, and be thrown off it.
fn first_d1_for_last(nodes: &[nalgebra::Point3<f64>], want: Vector3<f64>) -> Vector3<f64> {
    let x: Vec<Vector3<f64>> = nodes.iter().map(|p| p.coords).collect();
    let q = crate::physics::cable::transported_frames(&x, &want);
    let (Some(first), Some(last)) = (q.first(), q.last()) else {
        return want;
    };
    let t_last = last * Vector3::z();
    let d1_last = last * Vector3::x();
    let Some(target) = (want - t_last * want.dot(&t_last)).try_normalize(1e-9) else {
        return want;
    };
    // Transport commutes with turning d1 about the tangent: turning the
    // first d1 by an angle turns the last one by the same angle.
    let angle = t_last
        .dot(&d1_last.cross(&target))
        .atan2(d1_last.dot(&target));
    let t_first = nalgebra::Unit::new_normalize(first * Vector3::z());
    nalgebra::UnitQuaternion::from_axis_angle(&t_first, angle) * (first * Vector3::x())
}

/// A world set up from a scenario (before settling).
pub fn setup_from_scenario(scenario: &Scenario, config: SimConfig) -> WorldSetup {
    let mut nodes = scenario.initial_centreline_in_board_m.clone();
    // The plug lies on its overmould: raise the last two nodes to its axis.
    let axis_z = 0.5 * spec::plug::OVERMOULD_SIZE_M[1];
    let n = nodes.len();
    for node in nodes.iter_mut().skip(n.saturating_sub(2)) {
        node.z = axis_z;
    }
    let c = scenario.cable;
    WorldSetup {
        fixtures: scenario.fixtures.clone(),
        cable_nodes_in_board_m: nodes.clone(),
        // The plug's y is the last frame's d1: up, or down when turned over.
        first_d1: {
            let want = if scenario.plug_roll_flipped {
                -Vector3::z()
            } else {
                Vector3::z()
            };
            // Only a held start's path leaves the board's plane (an ordinary
            // layout keeps its frames, bit for bit).
            if scenario.held_start.is_some() {
                first_d1_for_last(&nodes, want)
            } else {
                want
            }
        },
        clamped: scenario.start_fixture().is_some(),
        plug: true,
        params: RodParams::cable(c.bending_stiffness_nm2, c.torsional_stiffness_nm2)
            .with_yield_curvature(c.yield_curvature_per_m),
        friction: Friction {
            board: c.friction_board,
            fixture: c.friction_fixture,
            finger: c.friction_finger,
            kinetic_ratio: spec::sim_model::KINETIC_OVER_STATIC_FRICTION,
        },
        tcp_in_board: match &scenario.held_start {
            Some(held) => held.tcp_in_board,
            None => tcp_down_at(Vector3::from(HOME_TCP_IN_BOARD_M)),
        },
        gripper_width_m: match &scenario.held_start {
            Some(_) => crate::start::grasp_start_width_m(),
            None => HOME_GRIPPER_WIDTH_M,
        },
        gripper_force_error: scenario.gripper_force_error,
        config,
        seed: scenario.seed,
    }
}

impl SimCell {
    /// The cell of `scenario` with the default stepping (1 ms, 8 substeps,
    /// sleeping on). The cable is first left to settle on the board (up to
    /// [`SETTLE_MAX_S`], until it sleeps) so the trial starts from rest; the
    /// clock then starts at 0. With a held start (`Scenario::held_start`) the
    /// fingers close on the cable instead and the world runs a moment
    /// ([`crate::start`]).
    pub fn new(scenario: Scenario) -> SimCell {
        SimCell::with_config(scenario, SimConfig::default())
    }

    /// The cell of `scenario` with `config`.
    pub fn with_config(scenario: Scenario, config: SimConfig) -> SimCell {
        let mut world = World::new(setup_from_scenario(&scenario, config));
        if let Some(held) = &scenario.held_start {
            // Fingers closed on the cable where it was laid, then a moment to settle.
            crate::start::grasp_and_settle(&mut world, held);
        } else {
            let settle_steps = (SETTLE_MAX_S / config.dt_s).ceil() as usize;
            for _ in 0..settle_steps {
                world.step();
                if config.sleeping && world.asleep_count() + 1 >= world.cable.nodes() {
                    break;
                }
            }
        }
        world.time_s = 0.0;
        world.steps = 0;
        let kinect = KinectModel::new(&scenario);
        let mut history = History::default();
        history.record_if_due(&world);
        let mut state = CellState {
            world,
            tactile: GelSightStream::new(scenario.seed, 0.0),
            kinect,
            camera_rng: stream(scenario.seed, Stream::CameraCapture),
            camera_captures: 0,
            tactile_frames: 0,
            history,
            scenario,
        };
        if state.scenario.held_start.is_some() {
            // The sensors run a moment on the held cable, so the first
            // GelSight frames have arrived when the cell is handed out.
            while state.world.time_s < crate::start::SENSOR_WARMUP_S {
                state.step();
            }
        }
        SimCell {
            state: Arc::new(Mutex::new(state)),
        }
    }

    /// One physics step (and the tactile capture due in it).
    pub fn step(&self) {
        self.state.lock().step();
    }

    /// The physical state now.
    pub fn snapshot(&self) -> WorldSnapshot {
        self.state.lock().world.snapshot()
    }

    /// The physical state recorded so far (see [`History`]), for the referee.
    pub fn history(&self) -> History {
        self.state.lock().history.clone()
    }

    /// The trial.
    pub fn scenario(&self) -> Scenario {
        self.state.lock().scenario.clone()
    }

    /// Simulated time, s.
    pub fn time_s(&self) -> f64 {
        self.state.lock().world.time_s
    }

    /// Runs `f` on the locked state (tests, benches, inspection).
    pub fn with_state<R>(&self, f: impl FnOnce(&mut CellState) -> R) -> R {
        f(&mut self.state.lock())
    }

    /// One backend per device, all on this cell, with `touch` as the tactile
    /// state source: the perception on top of the frames (as on the real cell).
    /// Frames carry no ground truth.
    pub fn rig_with_touch(&self, touch: Arc<dyn TactileStateSource>) -> Rig {
        Rig {
            arm: Arc::new(SimArm {
                state: self.state.clone(),
            }),
            gripper: Arc::new(SimGripper {
                state: self.state.clone(),
            }),
            tactile: self.tactile_sensor(),
            touch,
            camera: Arc::new(SimCamera {
                state: self.state.clone(),
            }),
            clock: Arc::new(SimClock {
                state: self.state.clone(),
            }),
        }
    }

    /// One backend per device with no tactile state source: asking the rig's
    /// `touch` for a state fails (tests of devices that need no touch, or a
    /// caller that builds its perception on [`SimCell::tactile_sensor`]).
    pub fn rig_without_touch(&self) -> Rig {
        self.rig_with_touch(Arc::new(NoTouch))
    }

    /// **The oracle**, chosen by name: one backend per device whose `touch` is
    /// [`GroundTruthTouch`], and whose delivered frames from now on carry the
    /// ground truth behind them. For tests and debugging only; never for
    /// reported results.
    pub fn rig_with_ground_truth_touch(&self) -> Rig {
        self.state
            .lock()
            .tactile
            .set_frames_carry_ground_truth(true);
        let touch: Arc<dyn TactileStateSource> = Arc::new(GroundTruthTouch::new(self));
        self.rig_with_touch(touch)
    }

    /// The GelSight device alone (what a perception pipeline reads).
    pub fn tactile_sensor(&self) -> Arc<dyn TactileSensor> {
        Arc::new(SimTactile {
            state: self.state.clone(),
        })
    }
}

/// The tactile state source of a rig without one: every request fails.
#[derive(Debug)]
struct NoTouch;

impl TactileStateSource for NoTouch {
    fn tactile_state(&self, _now_s: f64) -> Result<TactileState, HwError> {
        Err(HwError::Communication {
            device: Device::Tactile,
            detail: "this simulated rig has no tactile state source".into(),
        })
    }
}

fn board_from_base() -> Isometry3<f64> {
    base_from_board().inverse()
}

fn check_pose(pose: &Isometry3<f64>) -> Result<(), HwError> {
    let t = pose.translation.vector;
    let q = pose.rotation.coords;
    if t.iter().chain(q.iter()).all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(HwError::InvalidArgument {
            device: Device::Arm,
            field: "tcp_in_base",
            value: f64::NAN,
            detail: "pose has a non-finite component".into(),
        })
    }
}

fn protective_stop(reason: &Option<String>) -> HwError {
    HwError::ProtectiveStop {
        device: Device::Arm,
        reason: reason.clone().unwrap_or_else(|| "protective stop".into()),
    }
}

/// The simulated arm.
#[derive(Debug)]
pub struct SimArm {
    state: Arc<Mutex<CellState>>,
}

impl Arm for SimArm {
    fn state(&self) -> Result<ArmState, HwError> {
        let s = self.state.lock();
        let arm = &s.world.arm;
        let base = base_from_board();
        // The read-back, not the physics' true wrench.
        let wrench = arm.measured_wrench_in_board();
        Ok(ArmState {
            stamp_s: s.world.time_s,
            tcp_in_base: base * arm.tcp_in_board,
            tcp_twist_in_base: Twist {
                linear_m_per_s: base.rotation * arm.twist_in_board.linear_m_per_s,
                angular_rad_per_s: base.rotation * arm.twist_in_board.angular_rad_per_s,
            },
            tcp_wrench_in_base: Wrench {
                force_n: base.rotation * wrench.force_n,
                torque_nm: base.rotation * wrench.torque_nm,
            },
            mode: arm.mode,
        })
    }

    fn stream_pose(&self, tcp_in_base: &Isometry3<f64>) -> Result<(), HwError> {
        check_pose(tcp_in_base)?;
        let mut s = self.state.lock();
        let target = board_from_base() * tcp_in_base;
        if s.world.arm.stream(target) {
            Ok(())
        } else {
            Err(protective_stop(&s.world.arm.stop_reason))
        }
    }

    fn set_force_mode(&self, command: &ForceModeCommand) -> Result<(), HwError> {
        check_pose(&command.task_frame_in_base)?;
        let mut s = self.state.lock();
        let task = board_from_base() * command.task_frame_in_base;
        if s.world.arm.set_force_mode(task, *command) {
            Ok(())
        } else {
            Err(protective_stop(&s.world.arm.stop_reason))
        }
    }

    fn end_force_mode(&self) -> Result<(), HwError> {
        let mut s = self.state.lock();
        if s.world.arm.mode == ArmMode::ProtectiveStop {
            return Err(protective_stop(&s.world.arm.stop_reason));
        }
        s.world.arm.end_force_mode();
        Ok(())
    }

    fn stop(&self) -> Result<(), HwError> {
        self.state.lock().world.arm.stop();
        Ok(())
    }

    fn reset_protective_stop(&self) -> Result<(), HwError> {
        self.state.lock().world.arm.reset_protective_stop();
        Ok(())
    }
}

fn gripper_range(
    field: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
    lo_open: bool,
) -> Result<(), HwError> {
    let ok = value.is_finite() && value <= hi && if lo_open { value > lo } else { value >= lo };
    if ok {
        Ok(())
    } else {
        Err(HwError::InvalidArgument {
            device: Device::Gripper,
            field,
            value,
            detail: format!("must lie in {}{lo}, {hi}]", if lo_open { "(" } else { "[" }),
        })
    }
}

fn check_width_speed(width_m: f64, speed: f64) -> Result<(), HwError> {
    gripper_range(
        "width_m",
        width_m,
        spec::gripper::MIN_WIDTH_M,
        spec::gripper::MAX_WIDTH_M,
        false,
    )?;
    gripper_range(
        "speed_m_per_s",
        speed,
        0.0,
        spec::gripper::MAX_SPEED_M_PER_S,
        true,
    )
}

/// The simulated gripper.
#[derive(Debug)]
pub struct SimGripper {
    state: Arc<Mutex<CellState>>,
}

impl Gripper for SimGripper {
    fn state(&self) -> Result<GripperState, HwError> {
        let s = self.state.lock();
        let g = &s.world.gripper;
        Ok(GripperState {
            stamp_s: s.world.time_s,
            width_m: g.width_m,
            speed_m_per_s: g.speed_m_per_s,
            force_n: g.force_cmd_n,
            status: g.status,
        })
    }

    fn move_to(&self, width_m: f64, speed_m_per_s: f64) -> Result<Operation, HwError> {
        check_width_speed(width_m, speed_m_per_s)?;
        let (op, done) = Operation::new();
        self.state
            .lock()
            .world
            .gripper
            .start_move(width_m, speed_m_per_s, done);
        Ok(op)
    }

    fn grasp(&self, force_n: f64, speed_m_per_s: f64) -> Result<Operation, HwError> {
        gripper_range(
            "force_n",
            force_n,
            spec::gripper::MIN_FORCE_N,
            spec::gripper::MAX_FORCE_N,
            false,
        )?;
        gripper_range(
            "speed_m_per_s",
            speed_m_per_s,
            0.0,
            spec::gripper::MAX_SPEED_M_PER_S,
            true,
        )?;
        let (op, done) = Operation::new();
        self.state
            .lock()
            .world
            .gripper
            .start_grasp(force_n, speed_m_per_s, done);
        Ok(op)
    }

    fn release(&self, width_m: f64, speed_m_per_s: f64) -> Result<Operation, HwError> {
        // The WSG-50 releases by a position move to the opening.
        self.move_to(width_m, speed_m_per_s)
    }

    fn stop(&self) -> Result<(), HwError> {
        self.state.lock().world.gripper.stop();
        Ok(())
    }
}

/// The simulated GelSight: frames synthesised from the pad contact.
#[derive(Debug)]
pub struct SimTactile {
    state: Arc<Mutex<CellState>>,
}

impl TactileSensor for SimTactile {
    fn latest_frame(&self) -> Result<Option<TactileFrame>, HwError> {
        let mut s = self.state.lock();
        let now = s.world.time_s;
        Ok(s.tactile.latest_frame(now))
    }
}

/// The simulated Kinect.
#[derive(Debug)]
pub struct SimCamera {
    state: Arc<Mutex<CellState>>,
}

impl Camera for SimCamera {
    fn capture(&self) -> Result<PointCloud, HwError> {
        let mut s = self.state.lock();
        let scene = CameraScene::from_snapshot(&s.world.snapshot());
        let s = &mut *s;
        let mut cloud = s.kinect.capture(&scene, &mut s.camera_rng);
        cloud.stamp_s = s.world.time_s;
        s.camera_captures += 1;
        Ok(cloud)
    }
}

/// The rig's clock: simulated time; advancing it steps the physics.
#[derive(Debug)]
pub struct SimClock {
    state: Arc<Mutex<CellState>>,
}

impl Clock for SimClock {
    fn now_s(&self) -> f64 {
        self.state.lock().world.time_s
    }

    fn advance_to(&self, t_s: f64) -> Result<(), HwError> {
        if !t_s.is_finite() {
            return Err(HwError::InvalidArgument {
                device: Device::Clock,
                field: "t_s",
                value: t_s,
                detail: "time must be finite".into(),
            });
        }
        let mut s = self.state.lock();
        let dt = s.world.config.dt_s;
        // Steps of the fixed size until the clock has reached t (within a
        // thousandth of a step, so a target on the step grid is not overshot).
        while s.world.time_s < t_s - 1e-3 * dt {
            s.step();
        }
        Ok(())
    }
}

/// A tactile state source that reads the simulator's ground truth behind the
/// delivered GelSight frames: the contact the physics really had at each
/// frame's capture, with the frames' 75 ms latency and the staleness rule.
///
/// **An oracle for tests and debugging only.** It sees what no real sensor
/// does; the perception crate provides the real `TactileStateSource` from the
/// images. Built by [`SimCell::rig_with_ground_truth_touch`] (or
/// [`GroundTruthTouch::new`] directly, which leaves the frames without truth).
#[derive(Debug)]
pub struct GroundTruthTouch {
    state: Arc<Mutex<CellState>>,
    seen: Mutex<VecDeque<(u64, f64, TactileGroundTruth)>>,
}

impl GroundTruthTouch {
    /// The oracle on `cell`.
    pub fn new(cell: &SimCell) -> GroundTruthTouch {
        GroundTruthTouch {
            state: cell.state.clone(),
            seen: Mutex::new(VecDeque::new()),
        }
    }
}

impl TactileStateSource for GroundTruthTouch {
    fn tactile_state(&self, now_s: f64) -> Result<TactileState, HwError> {
        let frame = {
            let mut s = self.state.lock();
            s.tactile.latest_ground_truth(now_s)
        };
        let mut seen = self.seen.lock();
        if let Some((f, truth)) = frame
            && seen.back().is_none_or(|(seq, _, _)| *seq != f.seq)
        {
            seen.push_back((f.seq, f.captured_at_s, truth));
            while seen.len() > 2 {
                seen.pop_front();
            }
        }
        let Some(&(_, stamp_s, truth)) = seen.back() else {
            return Err(HwError::StaleData {
                device: Device::Tactile,
                age_s: f64::INFINITY,
                limit_s: spec::tactile::STALE_AFTER_S,
            });
        };
        let age_s = now_s - stamp_s;
        if age_s > spec::tactile::STALE_AFTER_S {
            return Err(HwError::StaleData {
                device: Device::Tactile,
                age_s,
                limit_s: spec::tactile::STALE_AFTER_S,
            });
        }
        let rate = |f: &dyn Fn(&TactileGroundTruth) -> f64| match (seen.len(), seen.front()) {
            (2, Some(&(_, t0, ref g0))) if stamp_s > t0 => (f(&truth) - f(g0)) / (stamp_s - t0),
            _ => 0.0,
        };
        Ok(TactileState {
            stamp_s,
            age_s,
            contact: truth.contact,
            normal_force_n: truth.normal_force_n,
            shear_n: truth.shear_n,
            torque_nm: truth.torque_nm,
            normal_force_rate_n_per_s: rate(&|g| g.normal_force_n),
            shear_rate_n_per_s: rate(&|g| g.shear_n.norm()),
            torque_rate_nm_per_s: rate(&|g| g.torque_nm),
            contact_center_m: truth.contact_center_m,
            contact_angle_rad: truth.contact_angle_rad,
            contact_area_m2: truth.contact_area_m2,
            markers_tracked: spec::tactile::MARKER_GRID.0 * spec::tactile::MARKER_GRID.1,
        })
    }
}
