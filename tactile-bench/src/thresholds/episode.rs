//! One calibration episode: a seeded simulated cell, the perception on its
//! GelSight frames as the touch source, and the cable grasped, loosened, slid
//! along and lifted the way the trees do it, through quiet contexts in which
//! no condition should fire.
//!
//! The first version of this script gripped with the gripper's 15 N and 5 N
//! force grasps 4 cm from the clamp and lifted the firmly held cable 5 mm:
//! the cable, clamped 4 cm away and unable to slip through a 15 N grip, was
//! pulled, 6 of 100 episodes ended in the arm's protective stop about 0.3 s
//! into that lift (at about 10 s), and the shear it read (up to 16 N) was a
//! pull, not a quiet hold. The grips are now the trees' (a tactile grip force
//! over the gripper's least force grasp), the grasp is far enough along the
//! cable that a small lift needs no pull, and the lift is the trees' own.

use std::sync::Arc;

use nalgebra::{Isometry3, Point2, UnitQuaternion, Vector2, Vector3};

use cablebt_core::Task;
use cablebt_core::frames::base_from_board;
use cablebt_core::spec::gripper as gripper_spec;
use cablebt_hw::{
    ArmMode, OpState, Operation, Rig, TactileSensor, TactileState, TactileStateSource,
};
use cablebt_sim::scenario::footprint_distance_m;
use cablebt_sim::{Scenario, SimCell};
use cablebt_tactile::TactileEstimator;

use super::params::ParamValues;
use super::signals::{CONTROL_PERIOD_S, Context, Read};
use super::{EpisodeResult, ThresholdError};
use crate::calibrate_simulated;

/// Speed of the moves through free air to and from the cable, m/s.
const TRAVEL_SPEED_M_PER_S: f64 = 0.1;
/// Height of the travel to the grasp point and of the approach over it, m
/// (over the pivot's 40 mm cap: a straight line from the start pose down to
/// 3 cm over a grasp 10 cm along the cable ran the fingers into a fixture, a
/// protective stop at about 2.4 s on 21 of 100 episodes).
const APPROACH_HEIGHT_M: f64 = 0.08;
/// Finger speed of `CloseUntilGripForce` and `OpenUntilGripForce` (their
/// ports' defaults in the trees' XML), m/s.
const CLOSE_SPEED_M_PER_S: f64 = 0.01;
const OPEN_SPEED_M_PER_S: f64 = 0.005;
/// `CloseUntilGripForce`'s wait for the tactile force once the gripper holds
/// (its `settle_s` default), s.
const GRIP_SETTLE_S: f64 = 0.2;
/// `OpenUntilGripForce`'s least opening before a low reading counts, m.
const MIN_OPENING_M: f64 = 0.0002;
/// The grasp point: the first centreline node at least this far along the
/// cable from the clamp exit (a lift there needs no pull from the clamp), m,
/// and this far from every fixture's footprint, m.
const GRASP_ARC_M: f64 = 0.10;
const FINGER_CLEARANCE_M: f64 = 0.04;
/// How far the loosened grip slides along the cable, m.
const SLIDE_LENGTH_M: f64 = 0.012;
/// Time a command's transient is left out of a quiet phase, s (the state lags
/// the world by 92 ms, the grip force settles in tens of ms).
const SETTLE_S: f64 = 0.4;
/// Length of the holds, s.
const HOLD_S: f64 = 1.0;
/// Longest wait for a gripper operation, s.
const OP_TIMEOUT_S: f64 = 3.0;

/// The trees' grips, speeds and heights the script uses, from the parameter
/// file (the shipped values when a key is missing).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ScriptParams {
    /// Finger opening before the grasp, m (`follow.open_width_m`).
    pub open_width_m: f64,
    /// Tactile grip force that ends closing, N (`pivot.grip_force_n`); the
    /// grasp's force limit is the gripper's least, as the trees' default.
    pub grip_force_n: f64,
    /// Tactile grip force that ends loosening, N (`pivot.release_force_n`).
    pub release_force_n: f64,
    /// Widest opening of the loosened grip, m (`pivot.slide_width_m`).
    pub slide_width_m: f64,
    /// Slide speed, m/s (`follow.slide_speed_m_per_s`).
    pub slide_speed_m_per_s: f64,
    /// TCP height of the grasp and the slide on the board, m
    /// (`slot.board_height_m`).
    pub board_height_m: f64,
    /// Lift of the held cable, m (`pivot.cross_lift_m`).
    pub lift_m: f64,
    /// Speed of the lift, m/s (`pivot.descend_speed_m_per_s`).
    pub lift_speed_m_per_s: f64,
}

impl Default for ScriptParams {
    fn default() -> Self {
        ScriptParams {
            open_width_m: 0.024,
            grip_force_n: 2.0,
            release_force_n: 0.3,
            slide_width_m: 0.005,
            slide_speed_m_per_s: 0.006,
            board_height_m: 0.001,
            lift_m: 0.008,
            lift_speed_m_per_s: 0.01,
        }
    }
}

impl ScriptParams {
    /// The script's values from `params` (`section.key`), defaults for the
    /// keys it lacks.
    pub fn from_params(params: &ParamValues) -> ScriptParams {
        let d = ScriptParams::default();
        let get = |key: &str, default: f64| params.get(key).copied().unwrap_or(default);
        ScriptParams {
            open_width_m: get("follow.open_width_m", d.open_width_m),
            grip_force_n: get("pivot.grip_force_n", d.grip_force_n),
            release_force_n: get("pivot.release_force_n", d.release_force_n),
            slide_width_m: get("pivot.slide_width_m", d.slide_width_m),
            slide_speed_m_per_s: get("follow.slide_speed_m_per_s", d.slide_speed_m_per_s),
            board_height_m: get("slot.board_height_m", d.board_height_m),
            lift_m: get("pivot.cross_lift_m", d.lift_m),
            lift_speed_m_per_s: get("pivot.descend_speed_m_per_s", d.lift_speed_m_per_s),
        }
    }
}

/// Runs the calibration episode of `seed` on `board` (the module's script,
/// the shipped trees' values) and returns its signals' peaks.
pub fn run_episode(board: &Task, seed: u64) -> Result<EpisodeResult, ThresholdError> {
    run_episode_with(board, seed, &ScriptParams::default(), false)
}

/// [`run_episode`] with the `script`'s values, and with the simulator's
/// ground-truth touch (an oracle, to tell the perception's noise from the
/// world's) when `ground_truth`.
pub fn run_episode_with(
    board: &Task,
    seed: u64,
    script: &ScriptParams,
    ground_truth: bool,
) -> Result<EpisodeResult, ThresholdError> {
    let cell = SimCell::new(Scenario::draw(board, seed));
    let rig = if ground_truth {
        cell.rig_with_ground_truth_touch()
    } else {
        let sensor: Arc<dyn TactileSensor> = cell.tactile_sensor();
        let calibration = calibrate_simulated(seed)?;
        let touch: Arc<dyn TactileStateSource> =
            Arc::new(TactileEstimator::new(sensor, &calibration)?);
        cell.rig_with_touch(touch)
    };
    let mut run = Script::new(&cell, rig, seed, *script);
    let outcome = run.run(&cell);
    let mut result = run.result;
    result.sim_time_s = cell.time_s();
    if let Err(reason) = outcome {
        result.valid = false;
        result.note = Some(reason);
    }
    Ok(result)
}

/// The scripted episode's state.
struct Script {
    rig: Rig,
    params: ScriptParams,
    base: Isometry3<f64>,
    tcp: Isometry3<f64>,
    t: f64,
    /// The last control cycle's reading.
    last: Read,
    /// The quiet phase being recorded: its context, when it started and its reads.
    phase: Option<(Context, f64, Vec<Read>)>,
    result: EpisodeResult,
}

impl Script {
    fn new(cell: &SimCell, rig: Rig, seed: u64, params: ScriptParams) -> Script {
        let t = rig.clock.now_s();
        Script {
            rig,
            params,
            base: base_from_board(),
            tcp: cell.snapshot().tcp_in_board,
            t,
            last: Read::default(),
            phase: None,
            result: EpisodeResult::new(seed),
        }
    }

    /// The script: approach, open, descend; close until the grip force, hold;
    /// loosen, hold, slide along the cable; close again, hold; lift, hold.
    fn run(&mut self, cell: &SimCell) -> Result<(), String> {
        let p = self.params;
        let grasp_pose = grasp_pose(cell, p.board_height_m)?;
        let mut above = grasp_pose;
        above.translation.vector.z = APPROACH_HEIGHT_M;
        let mut up = self.tcp;
        up.translation.vector.z = up.translation.vector.z.max(APPROACH_HEIGHT_M);
        self.move_to(&up, TRAVEL_SPEED_M_PER_S)?;
        self.move_to(&above, TRAVEL_SPEED_M_PER_S)?;
        let op = self.gripper(|g| g.move_to(p.open_width_m, 0.1))?;
        self.wait(op)?;
        self.move_to(&grasp_pose, TRAVEL_SPEED_M_PER_S / 4.0)?;
        self.close_until(p.grip_force_n)
            .map_err(|e| format!("the grasp failed: {e}"))?;
        self.quiet(Context::HoldFirm, |s| s.hold(HOLD_S + SETTLE_S))?;
        self.open_until(p.release_force_n, p.slide_width_m)
            .map_err(|e| format!("loosening failed: {e}"))?;
        self.quiet(Context::HoldLoose, |s| s.hold(HOLD_S))?;
        let along = grasp_pose.rotation * Vector3::x();
        let mut slid = self.tcp;
        slid.translation.vector += along * SLIDE_LENGTH_M;
        self.quiet(Context::SlideLoose, |s| {
            s.move_to(&slid, p.slide_speed_m_per_s)
        })?;
        self.close_until(p.grip_force_n)
            .map_err(|e| format!("the regrasp failed: {e}"))?;
        self.quiet(Context::HoldFirm, |s| s.hold(HOLD_S))?;
        let mut lifted = self.tcp;
        lifted.translation.vector.z += p.lift_m;
        // At rest first (the insert's tare is read at rest), then the lift.
        self.quiet(Context::LiftHeld, |s| {
            s.hold(SETTLE_S + 0.1)?;
            s.move_to(&lifted, p.lift_speed_m_per_s)?;
            s.hold(HOLD_S)
        })?;
        Ok(())
    }

    /// Runs `motion` as a quiet phase of `context`: its reads (after the
    /// settling time) give the episode's peaks.
    fn quiet(
        &mut self,
        context: Context,
        motion: impl FnOnce(&mut Script) -> Result<(), String>,
    ) -> Result<(), String> {
        self.phase = Some((context, self.t, Vec::new()));
        let outcome = motion(self);
        if let Some((context, _, reads)) = self.phase.take() {
            self.result.add_phase(context, &reads);
        }
        outcome
    }

    /// One control cycle: read the touch and the wrist (recorded in a quiet
    /// phase), stream the TCP, advance the clock.
    fn tick(&mut self) -> Result<(), String> {
        let touch = match self.rig.touch.tactile_state(self.t) {
            Ok(state) => state,
            // A stale read is a read without contact to the conditions.
            Err(_) => {
                if self.phase.is_some() {
                    self.result.stale_reads += 1;
                }
                TactileState::default()
            }
        };
        let arm = self
            .rig
            .arm
            .state()
            .map_err(|e| format!("arm state: {e}"))?;
        if matches!(arm.mode, ArmMode::ProtectiveStop) {
            return Err(format!(
                "protective stop at {:.2} s (wrist force {:.1} N)",
                self.t,
                arm.tcp_wrench_in_base.force_n.norm()
            ));
        }
        self.last = Read {
            touch,
            wrist_force_n: arm.tcp_wrench_in_base.force_n.norm(),
        };
        if let Some((_, started, reads)) = &mut self.phase
            && self.t >= *started + SETTLE_S
        {
            reads.push(self.last);
        }
        self.rig
            .arm
            .stream_pose(&(self.base * self.tcp))
            .map_err(|e| format!("streaming the TCP: {e}"))?;
        self.t += CONTROL_PERIOD_S;
        self.rig
            .clock
            .advance_to(self.t)
            .map_err(|e| format!("advancing the clock: {e}"))
    }

    fn hold(&mut self, seconds: f64) -> Result<(), String> {
        let end = self.t + seconds;
        while self.t < end {
            self.tick()?;
        }
        Ok(())
    }

    /// Moves the TCP in a straight line to `target` at `speed`.
    fn move_to(&mut self, target: &Isometry3<f64>, speed: f64) -> Result<(), String> {
        let step = speed * CONTROL_PERIOD_S;
        loop {
            let d = target.translation.vector - self.tcp.translation.vector;
            let angle = self.tcp.rotation.angle_to(&target.rotation);
            let f_lin = if d.norm() > step {
                step / d.norm()
            } else {
                1.0
            };
            let max_turn = 0.5 * CONTROL_PERIOD_S;
            let f_ang = if angle > max_turn {
                max_turn / angle
            } else {
                1.0
            };
            let f = f_lin.min(f_ang);
            self.tcp.translation.vector += d * f;
            self.tcp.rotation = self.tcp.rotation.slerp(&target.rotation, f);
            self.tick()?;
            if f >= 1.0 {
                return Ok(());
            }
        }
    }

    fn gripper(
        &self,
        call: impl FnOnce(&dyn cablebt_hw::Gripper) -> Result<Operation, cablebt_hw::HwError>,
    ) -> Result<Operation, String> {
        call(self.rig.gripper.as_ref()).map_err(|e| format!("gripper: {e}"))
    }

    /// As the trees' `CloseUntilGripForce`: a grasp at the gripper's least
    /// force, stopped (the fingers keep their force) once the tactile grip
    /// force exceeds `force_n`.
    fn close_until(&mut self, force_n: f64) -> Result<(), String> {
        let op = self.gripper(|g| g.grasp(gripper_spec::MIN_FORCE_N, CLOSE_SPEED_M_PER_S))?;
        let end = self.t + OP_TIMEOUT_S;
        let mut waited_s = 0.0;
        while self.t < end {
            if self.last.touch.normal_force_n > force_n {
                if !op.poll().is_done() {
                    self.rig
                        .gripper
                        .stop()
                        .map_err(|e| format!("gripper: {e}"))?;
                }
                return Ok(());
            }
            match op.poll() {
                OpState::Running => {}
                OpState::Succeeded => {
                    waited_s += CONTROL_PERIOD_S;
                    if waited_s > GRIP_SETTLE_S {
                        return Err(format!(
                            "the gripper holds, but the tactile grip force stayed at {:.2} N",
                            self.last.touch.normal_force_n
                        ));
                    }
                }
                other => return Err(format!("{other:?}")),
            }
            self.tick()?;
        }
        Err("timed out".into())
    }

    /// As the trees' `OpenUntilGripForce`: opens toward `max_width_m` and
    /// stops once the tactile grip force falls under `force_n`.
    fn open_until(&mut self, force_n: f64, max_width_m: f64) -> Result<(), String> {
        let width = |s: &Script| {
            s.rig
                .gripper
                .state()
                .map(|g| g.width_m)
                .map_err(|e| format!("gripper: {e}"))
        };
        let started = width(self)?;
        let op = self.gripper(|g| {
            g.release(
                max_width_m.min(gripper_spec::MAX_WIDTH_M),
                OPEN_SPEED_M_PER_S,
            )
        })?;
        let end = self.t + OP_TIMEOUT_S;
        while self.t < end {
            if self.last.touch.normal_force_n < force_n && width(self)? > started + MIN_OPENING_M {
                return self.rig.gripper.stop().map_err(|e| format!("gripper: {e}"));
            }
            if op.poll().is_done() {
                return Ok(());
            }
            self.tick()?;
        }
        Err("timed out".into())
    }

    /// Ticks until `op` ends; an error unless it succeeded.
    fn wait(&mut self, op: Operation) -> Result<(), String> {
        let end = self.t + OP_TIMEOUT_S;
        while self.t < end {
            match op.poll() {
                OpState::Running => self.tick()?,
                OpState::Succeeded => return Ok(()),
                other => return Err(format!("{other:?}")),
            }
        }
        Err("timed out".into())
    }
}

/// Where the fingers close on the cable: over the first centreline node at
/// least [`GRASP_ARC_M`] along the cable from the clamp exit that leaves the
/// fingers clear of every fixture, T's x along the cable, pointing down, the
/// fingertips `height_m` over the board. (The script is the experimenter: it
/// puts the fingers on the cable where it lies.)
fn grasp_pose(cell: &SimCell, height_m: f64) -> Result<Isometry3<f64>, String> {
    let line = cell.snapshot().cable_centreline_in_board_m;
    let scenario = cell.scenario();
    let clear = |k: usize| {
        let q = Point2::new(line[k].x, line[k].y);
        scenario
            .fixtures
            .iter()
            .all(|f| footprint_distance_m(f, q) > FINGER_CLEARANCE_M)
    };
    let mut arc_m = 0.0;
    let mut k = None;
    for i in 1..line.len().saturating_sub(1) {
        arc_m += (line[i] - line[i - 1]).norm();
        if arc_m >= GRASP_ARC_M && clear(i) {
            k = Some(i);
            break;
        }
    }
    let k = k.ok_or("no stretch of cable clear of the fixtures")?;
    let p = line[k];
    let d = line[k + 1] - line[k - 1];
    let heading = Vector2::new(d.x, d.y);
    let yaw = heading.y.atan2(heading.x);
    let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let rotation = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw) * down;
    Ok(Isometry3::from_parts(
        Vector3::new(p.x, p.y, height_m).into(),
        rotation,
    ))
}
