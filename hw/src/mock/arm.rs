//! The mock arm: follows streamed poses, records every command, reports a
//! scripted wrench.

use std::sync::Arc;

use cablebt_core::spec;
use nalgebra::{Isometry3, UnitQuaternion};
use parking_lot::Mutex;

use crate::{
    Arm, ArmCall, ArmMode, ArmState, Clock, Device, ForceModeCommand, HwError, Twist, Wrench,
};

use super::{FailQueue, MockClock, Timeline, assert_calls};

/// How the mock arm's measured pose follows the streamed target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Tracking {
    /// The pose is the target from the moment it is streamed; the measured twist
    /// is always zero.
    Instant,
    /// First-order tracking with rate limits: each 2 ms step moves the pose the
    /// fraction `1 - exp(-dt / time_constant_s)` of the way to the target, but no
    /// faster than the two speed limits. The twist is the last step's motion.
    FirstOrder {
        /// Time constant of the approach, s.
        time_constant_s: f64,
        /// Largest TCP speed, m/s.
        max_linear_speed_m_per_s: f64,
        /// Largest TCP angular speed, rad/s.
        max_angular_speed_rad_per_s: f64,
    },
}

/// Integration step of [`Tracking::FirstOrder`], s (the arm's 500 Hz servo cycle).
const TRACKING_STEP_S: f64 = 1.0 / spec::arm::MAX_STREAM_RATE_HZ;

/// One command the mock arm accepted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ArmCommand {
    /// [`Arm::stream_pose`] with its target.
    StreamPose(Isometry3<f64>),
    /// [`Arm::set_force_mode`] with its command.
    SetForceMode(ForceModeCommand),
    /// [`Arm::end_force_mode`].
    EndForceMode,
    /// [`Arm::stop`].
    Stop,
    /// [`Arm::reset_protective_stop`].
    ResetProtectiveStop,
}

impl ArmCommand {
    /// Which call this command came from.
    pub fn call(&self) -> ArmCall {
        match self {
            ArmCommand::StreamPose(_) => ArmCall::StreamPose,
            ArmCommand::SetForceMode(_) => ArmCall::SetForceMode,
            ArmCommand::EndForceMode => ArmCall::EndForceMode,
            ArmCommand::Stop => ArmCall::Stop,
            ArmCommand::ResetProtectiveStop => ArmCall::ResetProtectiveStop,
        }
    }
}

/// An accepted command and the mock time it arrived.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimedArmCommand {
    /// Mock time of the call, s.
    pub t_s: f64,
    /// The command.
    pub command: ArmCommand,
}

/// A scripted wrench: mock time and the measured TCP pose in R to the external
/// wrench on the TCP in R. Called with the arm's lock held: it must not call the arm.
pub type WrenchFn = dyn Fn(f64, &Isometry3<f64>) -> Wrench + Send + Sync;

struct Inner {
    synced_s: f64,
    tcp_in_base: Isometry3<f64>,
    twist: Twist,
    wrench: Wrench,
    target: Isometry3<f64>,
    mode: ArmMode,
    force_mode: Option<ForceModeCommand>,
    tracking: Tracking,
    wrench_script: Arc<WrenchFn>,
    protective_stop_at_s: Option<f64>,
    stopped_because: Option<String>,
    commands: Vec<TimedArmCommand>,
}

/// A scripted arm.
///
/// # What it models
/// - The measured pose follows the latest streamed target as its [`Tracking`]
///   says. Force mode is recorded and reported as [`ArmMode::ForceMode`], but the
///   mock is not compliant: it keeps tracking the streamed target on every axis.
/// - The measured wrench is scripted ([`MockArm::script_wrench`]; zero by default).
///   A wrench whose force exceeds [`spec::arm::PROTECTIVE_STOP_FORCE_N`] triggers a
///   protective stop, as does [`MockArm::protective_stop_at`]. In a protective stop
///   the arm holds its pose, reports [`ArmMode::ProtectiveStop`] and refuses
///   `stream_pose`, `set_force_mode` and `end_force_mode` with
///   [`HwError::ProtectiveStop`] until `reset_protective_stop`; `stop` is accepted.
/// - `stop` holds the pose reached at once (no deceleration) and leaves force mode;
///   `end_force_mode` holds the pose reached.
/// - Every accepted command is recorded with its mock time ([`MockArm::commands`]).
///   A refused call (protective stop, non-finite pose, [`MockArm::fail_next`]) is
///   not recorded and changes nothing.
pub struct MockArm {
    clock: Arc<MockClock>,
    inner: Mutex<Inner>,
    fails: FailQueue<ArmCall>,
}

impl std::fmt::Debug for MockArm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MockArm").finish_non_exhaustive()
    }
}

impl MockArm {
    /// An arm at rest at `tcp_in_base`, tracking instantly, with zero wrench.
    pub fn new(clock: Arc<MockClock>, tcp_in_base: Isometry3<f64>) -> Arc<MockArm> {
        let synced_s = clock.now_s();
        Arc::new(MockArm {
            clock,
            inner: Mutex::new(Inner {
                synced_s,
                tcp_in_base,
                twist: Twist::default(),
                wrench: Wrench::default(),
                target: tcp_in_base,
                mode: ArmMode::Idle,
                force_mode: None,
                tracking: Tracking::Instant,
                wrench_script: Arc::new(|_, _| Wrench::default()),
                protective_stop_at_s: None,
                stopped_because: None,
                commands: Vec::new(),
            }),
            fails: FailQueue::default(),
        })
    }

    /// Sets how the pose follows targets from now on.
    pub fn set_tracking(&self, tracking: Tracking) {
        let mut inner = self.sync();
        inner.tracking = tracking;
    }

    /// Puts the TCP at `tcp_in_base` at once, at rest (test setup; not recorded).
    pub fn teleport(&self, tcp_in_base: Isometry3<f64>) {
        let mut inner = self.sync();
        inner.tcp_in_base = tcp_in_base;
        inner.target = tcp_in_base;
        inner.twist = Twist::default();
    }

    /// Scripts the measured wrench (in R) over mock time.
    pub fn script_wrench(&self, timeline: Timeline<Wrench>) {
        self.script_wrench_fn(move |t_s, _| timeline.value_at(t_s));
    }

    /// Scripts the measured wrench (in R) as a function of mock time and the
    /// measured TCP pose in R (e.g. a contact force once the TCP is below a height).
    /// The function must not call the arm.
    pub fn script_wrench_fn(
        &self,
        script: impl Fn(f64, &Isometry3<f64>) -> Wrench + Send + Sync + 'static,
    ) {
        let mut inner = self.sync();
        inner.wrench_script = Arc::new(script);
    }

    /// The arm stops protectively once mock time reaches `t_s`.
    pub fn protective_stop_at(&self, t_s: f64) {
        let mut inner = self.sync();
        inner.protective_stop_at_s = Some(t_s);
    }

    /// The next call of kind `call` fails with `error` and has no effect.
    pub fn fail_next(&self, call: ArmCall, error: HwError) {
        self.fails.push(call, error);
    }

    /// Every accepted command so far, oldest first.
    pub fn commands(&self) -> Vec<TimedArmCommand> {
        self.inner.lock().commands.clone()
    }

    /// Every accepted command so far, removing them from the record.
    pub fn take_commands(&self) -> Vec<TimedArmCommand> {
        std::mem::take(&mut self.inner.lock().commands)
    }

    /// The streamed targets so far with their times.
    pub fn streamed_poses(&self) -> Vec<(f64, Isometry3<f64>)> {
        self.inner
            .lock()
            .commands
            .iter()
            .filter_map(|c| match c.command {
                ArmCommand::StreamPose(pose) => Some((c.t_s, pose)),
                _ => None,
            })
            .collect()
    }

    /// The force mode in effect, if any.
    pub fn force_mode(&self) -> Option<ForceModeCommand> {
        self.sync().force_mode
    }

    /// Panics unless the calls of the accepted commands, with runs of the same
    /// call collapsed to one, are exactly `expected` (so a stream of 500 poses is
    /// one [`ArmCall::StreamPose`]).
    #[track_caller]
    pub fn assert_sequence(&self, expected: &[ArmCall]) {
        let calls: Vec<ArmCall> = self.commands().iter().map(|c| c.command.call()).collect();
        assert_calls("arm", &calls, expected);
    }

    /// The state at the current mock time, ignoring [`MockArm::fail_next`] (for
    /// other mock devices that react to the arm).
    pub(crate) fn snapshot(&self) -> ArmState {
        let inner = self.sync();
        ArmState {
            stamp_s: inner.synced_s,
            tcp_in_base: inner.tcp_in_base,
            tcp_twist_in_base: inner.twist,
            tcp_wrench_in_base: inner.wrench,
            mode: inner.mode,
        }
    }

    /// Locks the state and brings it to the current mock time.
    fn sync(&self) -> parking_lot::MutexGuard<'_, Inner> {
        let now_s = self.clock.now_s();
        let mut inner = self.inner.lock();
        inner.sync_to(now_s);
        inner
    }

    /// Checks the injected failures and the protective stop for a motion call.
    fn begin_motion(&self, call: ArmCall) -> Result<parking_lot::MutexGuard<'_, Inner>, HwError> {
        self.fails.take(call)?;
        let inner = self.sync();
        if let Some(reason) = &inner.stopped_because {
            return Err(HwError::ProtectiveStop {
                device: Device::Arm,
                reason: reason.clone(),
            });
        }
        Ok(inner)
    }
}

impl Inner {
    fn sync_to(&mut self, now_s: f64) {
        if now_s > self.synced_s {
            if self.stopped_because.is_none() {
                // A scripted stop inside the interval ends the motion there.
                let moving_until_s = match self.protective_stop_at_s {
                    Some(t) if t < now_s => t.max(self.synced_s),
                    _ => now_s,
                };
                self.track(moving_until_s - self.synced_s);
            }
            self.synced_s = now_s;
        }
        self.wrench = (self.wrench_script)(now_s, &self.tcp_in_base);
        if self.stopped_because.is_none() {
            if let Some(t) = self.protective_stop_at_s.filter(|t| *t <= now_s) {
                self.protective_stop_at_s = None;
                self.protective_stop(format!("scripted protective stop at {t} s"));
            } else {
                let force_n = self.wrench.force_n.norm();
                if force_n > spec::arm::PROTECTIVE_STOP_FORCE_N {
                    self.protective_stop(format!(
                        "contact force {force_n:.1} N over the limit {} N",
                        spec::arm::PROTECTIVE_STOP_FORCE_N
                    ));
                }
            }
        }
    }

    fn protective_stop(&mut self, reason: String) {
        tracing::debug!(%reason, "mock arm: protective stop");
        self.stopped_because = Some(reason);
        self.mode = ArmMode::ProtectiveStop;
        self.force_mode = None;
        self.target = self.tcp_in_base;
        self.twist = Twist::default();
    }

    /// Moves the pose toward the target over `dt_s`.
    fn track(&mut self, dt_s: f64) {
        let Tracking::FirstOrder {
            time_constant_s,
            max_linear_speed_m_per_s,
            max_angular_speed_rad_per_s,
        } = self.tracking
        else {
            self.twist = Twist::default();
            return;
        };
        if dt_s <= 0.0 {
            return;
        }
        // Equal steps no longer than the servo cycle (no sliver of a step whose
        // motion would make the twist meaningless).
        let steps = (dt_s / TRACKING_STEP_S - 1e-9).ceil().max(1.0);
        let step_s = dt_s / steps;
        for _ in 0..steps as u64 {
            let fraction = 1.0 - (-step_s / time_constant_s.max(1e-9)).exp();
            let to_target = self.target.translation.vector - self.tcp_in_base.translation.vector;
            let mut linear = to_target * fraction;
            let max_linear = max_linear_speed_m_per_s * step_s;
            if linear.norm() > max_linear {
                linear *= max_linear / linear.norm();
            }
            let rotation_to_target = self.target.rotation * self.tcp_in_base.rotation.inverse();
            let angle = rotation_to_target.angle();
            let step_angle = (angle * fraction).min(max_angular_speed_rad_per_s * step_s);
            let rotation = match rotation_to_target.axis() {
                Some(axis) if angle > 0.0 => UnitQuaternion::from_axis_angle(&axis, step_angle),
                _ => UnitQuaternion::identity(),
            };
            self.tcp_in_base.translation.vector += linear;
            self.tcp_in_base.rotation = rotation * self.tcp_in_base.rotation;
            self.twist = Twist {
                linear_m_per_s: linear / step_s,
                angular_rad_per_s: rotation.scaled_axis() / step_s,
            };
            if to_target.norm() < 1e-12 && angle < 1e-12 {
                self.twist = Twist::default();
                break;
            }
        }
    }
}

impl Arm for MockArm {
    fn state(&self) -> Result<ArmState, HwError> {
        self.fails.take(ArmCall::State)?;
        Ok(self.snapshot())
    }

    fn stream_pose(&self, tcp_in_base: &Isometry3<f64>) -> Result<(), HwError> {
        let mut inner = self.begin_motion(ArmCall::StreamPose)?;
        let finite = tcp_in_base.translation.vector.iter().all(|v| v.is_finite())
            && tcp_in_base.rotation.coords.iter().all(|v| v.is_finite());
        if !finite {
            return Err(HwError::InvalidArgument {
                device: Device::Arm,
                field: "tcp_in_base",
                value: f64::NAN,
                detail: "pose target is not finite".into(),
            });
        }
        let t_s = inner.synced_s;
        inner.commands.push(TimedArmCommand {
            t_s,
            command: ArmCommand::StreamPose(*tcp_in_base),
        });
        inner.target = *tcp_in_base;
        if inner.tracking == Tracking::Instant {
            inner.tcp_in_base = *tcp_in_base;
        }
        if inner.force_mode.is_none() {
            inner.mode = ArmMode::PoseStreaming;
        }
        Ok(())
    }

    fn set_force_mode(&self, command: &ForceModeCommand) -> Result<(), HwError> {
        let mut inner = self.begin_motion(ArmCall::SetForceMode)?;
        let t_s = inner.synced_s;
        inner.commands.push(TimedArmCommand {
            t_s,
            command: ArmCommand::SetForceMode(*command),
        });
        inner.force_mode = Some(*command);
        inner.mode = ArmMode::ForceMode;
        Ok(())
    }

    fn end_force_mode(&self) -> Result<(), HwError> {
        let mut inner = self.begin_motion(ArmCall::EndForceMode)?;
        let t_s = inner.synced_s;
        inner.commands.push(TimedArmCommand {
            t_s,
            command: ArmCommand::EndForceMode,
        });
        inner.force_mode = None;
        inner.target = inner.tcp_in_base;
        inner.mode = ArmMode::Idle;
        Ok(())
    }

    fn stop(&self) -> Result<(), HwError> {
        self.fails.take(ArmCall::Stop)?;
        let mut inner = self.sync();
        let t_s = inner.synced_s;
        inner.commands.push(TimedArmCommand {
            t_s,
            command: ArmCommand::Stop,
        });
        inner.target = inner.tcp_in_base;
        inner.twist = Twist::default();
        if inner.stopped_because.is_none() {
            inner.force_mode = None;
            inner.mode = ArmMode::Idle;
        }
        Ok(())
    }

    fn reset_protective_stop(&self) -> Result<(), HwError> {
        self.fails.take(ArmCall::ResetProtectiveStop)?;
        let mut inner = self.sync();
        let t_s = inner.synced_s;
        inner.commands.push(TimedArmCommand {
            t_s,
            command: ArmCommand::ResetProtectiveStop,
        });
        if inner.stopped_because.take().is_some() {
            inner.mode = ArmMode::Idle;
        }
        Ok(())
    }
}
