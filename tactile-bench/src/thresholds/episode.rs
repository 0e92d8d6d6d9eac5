//! One calibration episode: a seeded simulated cell, the perception on its
//! GelSight frames as the touch source, and a scripted grasp of the cable at
//! its clamp exit through quiet phases in which no condition should fire.

use std::sync::Arc;

use nalgebra::{Isometry3, Point2, UnitQuaternion, Vector2, Vector3};

use cablebt_core::Task;
use cablebt_core::frames::base_from_board;
use cablebt_hw::{
    ArmMode, OpState, Operation, Rig, TactileSensor, TactileState, TactileStateSource,
};
use cablebt_sim::scenario::footprint_distance_m;
use cablebt_sim::{Scenario, SimCell};
use cablebt_tactile::TactileEstimator;

use super::{EpisodeResult, SIGNALS, Signal, ThresholdError};
use crate::calibrate_simulated;

/// Control loop period, s (the skill server's 250 Hz).
const CONTROL_PERIOD_S: f64 = 0.004;
/// Speed of the moves through free air to and from the cable, m/s.
const TRAVEL_SPEED_M_PER_S: f64 = 0.1;
/// Speed of the slow moves with the cable held, m/s.
const SLOW_SPEED_M_PER_S: f64 = 0.005;
/// Height of the fingertips (the TCP) over the board when grasping, m.
const GRASP_HEIGHT_M: f64 = 0.00075;
/// Height of the approach over the grasp point, m.
const APPROACH_HEIGHT_M: f64 = 0.03;
/// Finger opening before descending, m.
const OPEN_WIDTH_M: f64 = 0.012;
/// The firm grip and the light grip the slide uses, N.
const FIRM_GRIP_N: f64 = 15.0;
const LIGHT_GRIP_N: f64 = 5.0;
/// Closing speed of the grasps, m/s.
const GRASP_SPEED_M_PER_S: f64 = 0.05;
/// The grasp point: the first centreline node this far from every fixture's
/// footprint (the fingers are 20 mm long along the cable), m.
const FINGER_CLEARANCE_M: f64 = 0.04;
/// How far the slide goes along the cable, m (the cable leaves the clamp
/// straight for 2 cm, then bends on at least a 4 cm radius).
const SLIDE_LENGTH_M: f64 = 0.008;
/// How high the held cable is lifted into free air, m.
const LIFT_HEIGHT_M: f64 = 0.005;
/// Time a command's transient is left out of a quiet phase, s (the state lags
/// the world by 92 ms, the grip force settles in tens of ms).
const SETTLE_S: f64 = 0.4;
/// Length of the holds, s.
const HOLD_S: f64 = 1.5;
/// Longest wait for a gripper operation, s.
const OP_TIMEOUT_S: f64 = 3.0;

/// Runs the calibration episode of `seed` on `board` (the module's script)
/// and returns its signals' peaks.
pub fn run_episode(board: &Task, seed: u64) -> Result<EpisodeResult, ThresholdError> {
    run_episode_with(board, seed, false)
}

/// [`run_episode`], with the simulator's ground-truth touch (an oracle, to
/// tell the perception's noise from the world's) when `ground_truth`.
pub fn run_episode_with(
    board: &Task,
    seed: u64,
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
    let mut script = Script::new(&cell, rig, seed);
    let outcome = script.run(&cell);
    let mut result = script.result;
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
    base: Isometry3<f64>,
    tcp: Isometry3<f64>,
    t: f64,
    /// The quiet phase being recorded: its name, when it started and its reads.
    phase: Option<(&'static str, f64, Vec<TactileState>)>,
    result: EpisodeResult,
}

impl Script {
    fn new(cell: &SimCell, rig: Rig, seed: u64) -> Script {
        let t = rig.clock.now_s();
        Script {
            rig,
            base: base_from_board(),
            tcp: cell.snapshot().tcp_in_board,
            t,
            phase: None,
            result: EpisodeResult::new(seed),
        }
    }

    /// The script: approach, open, descend, grasp firm, hold; grasp light,
    /// hold, slide along the cable; grasp firm, lift into free air, hold.
    fn run(&mut self, cell: &SimCell) -> Result<(), String> {
        let grasp_pose = grasp_pose(cell)?;
        let mut above = grasp_pose;
        above.translation.vector.z = APPROACH_HEIGHT_M;
        self.move_to(&above, TRAVEL_SPEED_M_PER_S)?;
        let op = self.gripper(|g| g.move_to(OPEN_WIDTH_M, 0.1))?;
        self.wait(op)?;
        self.move_to(&grasp_pose, TRAVEL_SPEED_M_PER_S / 4.0)?;
        let op = self.gripper(|g| g.grasp(FIRM_GRIP_N, GRASP_SPEED_M_PER_S))?;
        self.wait(op)
            .map_err(|e| format!("the grasp failed: {e}"))?;
        self.quiet("hold firm", |s| s.hold(HOLD_S))?;
        let op = self.gripper(|g| g.grasp(LIGHT_GRIP_N, GRASP_SPEED_M_PER_S))?;
        self.wait(op)
            .map_err(|e| format!("the light grasp failed: {e}"))?;
        self.quiet("hold light", |s| s.hold(HOLD_S))?;
        let along = grasp_pose.rotation * Vector3::x();
        let mut slid = self.tcp;
        slid.translation.vector += along * SLIDE_LENGTH_M;
        self.quiet("slide light", |s| s.move_to(&slid, SLOW_SPEED_M_PER_S))?;
        let op = self.gripper(|g| g.grasp(FIRM_GRIP_N, GRASP_SPEED_M_PER_S))?;
        self.wait(op)
            .map_err(|e| format!("the regrasp failed: {e}"))?;
        let mut lifted = self.tcp;
        lifted.translation.vector.z += LIFT_HEIGHT_M;
        self.quiet("lift in free air", |s| {
            s.move_to(&lifted, 2.0 * SLOW_SPEED_M_PER_S)?;
            s.hold(HOLD_S)
        })?;
        Ok(())
    }

    /// Runs `motion` as a quiet phase `name`: its reads (after the settling
    /// time) give the episode's peaks.
    fn quiet(
        &mut self,
        name: &'static str,
        motion: impl FnOnce(&mut Script) -> Result<(), String>,
    ) -> Result<(), String> {
        self.phase = Some((name, self.t, Vec::new()));
        let outcome = motion(self);
        if let Some((name, _, reads)) = self.phase.take() {
            self.result.add_phase(name, &reads);
        }
        outcome
    }

    /// One control cycle: read the touch (recorded in a quiet phase), stream
    /// the TCP, advance the clock.
    fn tick(&mut self) -> Result<(), String> {
        let state = self.rig.touch.tactile_state(self.t);
        if let Some((_, started, reads)) = &mut self.phase
            && self.t >= *started + SETTLE_S
        {
            match state {
                Ok(state) => reads.push(state),
                // A stale read is a read without contact to the conditions.
                Err(_) => {
                    self.result.stale_reads += 1;
                    reads.push(TactileState::default());
                }
            }
        }
        if matches!(
            self.rig.arm.state().map(|s| s.mode),
            Ok(ArmMode::ProtectiveStop)
        ) {
            return Err(format!("protective stop at {:.2} s", self.t));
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

/// Where the fingers close on the cable: over the first centreline node from
/// the clamp exit that leaves the fingers clear of every fixture, T's x along
/// the cable, pointing down, the fingertips just over the board. (The script
/// is the experimenter: it puts the fingers on the cable where it lies.)
fn grasp_pose(cell: &SimCell) -> Result<Isometry3<f64>, String> {
    let line = cell.snapshot().cable_centreline_in_board_m;
    let scenario = cell.scenario();
    let clear = |k: usize| {
        let q = Point2::new(line[k].x, line[k].y);
        scenario
            .fixtures
            .iter()
            .all(|f| footprint_distance_m(f, q) > FINGER_CLEARANCE_M)
    };
    let k = (1..line.len().saturating_sub(1))
        .find(|&k| clear(k))
        .ok_or("no stretch of cable clear of the fixtures")?;
    let p = line[k];
    let d = line[k + 1] - line[k - 1];
    let heading = Vector2::new(d.x, d.y);
    let yaw = heading.y.atan2(heading.x);
    let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let rotation = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw) * down;
    Ok(Isometry3::from_parts(
        Vector3::new(p.x, p.y, GRASP_HEIGHT_M).into(),
        rotation,
    ))
}

/// The value of `signal` in each read of a quiet phase.
pub(super) fn signal_values(signal: Signal, reads: &[TactileState]) -> Vec<f64> {
    let median = |values: Vec<f64>| -> f64 {
        let mut v = values;
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(0.0)
    };
    let held: Vec<&TactileState> = reads.iter().filter(|s| s.contact).collect();
    match signal {
        Signal::ShearAlongCable => held
            .iter()
            .map(|s| {
                let axis = Vector2::new(s.contact_angle_rad.cos(), s.contact_angle_rad.sin());
                s.shear_n.dot(&axis).abs()
            })
            .collect(),
        Signal::ShearRate => held.iter().map(|s| s.shear_rate_n_per_s).collect(),
        Signal::Torque => held.iter().map(|s| s.torque_nm.abs()).collect(),
        Signal::TorqueRate => held.iter().map(|s| s.torque_rate_nm_per_s.abs()).collect(),
        Signal::NormalForceChange => {
            let m = median(held.iter().map(|s| s.normal_force_n).collect());
            held.iter().map(|s| (s.normal_force_n - m).abs()).collect()
        }
        Signal::NormalForceRate => held
            .iter()
            .map(|s| s.normal_force_rate_n_per_s.abs())
            .collect(),
        Signal::ContactAreaChange => {
            let m = median(held.iter().map(|s| s.contact_area_m2).collect());
            held.iter()
                .map(|s| {
                    if m > 0.0 {
                        (s.contact_area_m2 / m - 1.0).abs()
                    } else {
                        0.0
                    }
                })
                .collect()
        }
        Signal::ContactDropout => {
            // The longest run of reads without contact, s.
            let (mut run, mut longest) = (0usize, 0usize);
            for s in reads {
                run = if s.contact { 0 } else { run + 1 };
                longest = longest.max(run);
            }
            vec![longest as f64 * CONTROL_PERIOD_S]
        }
    }
}

/// Every signal, for iteration.
pub(super) fn all_signals() -> impl Iterator<Item = Signal> {
    SIGNALS.iter().copied()
}
