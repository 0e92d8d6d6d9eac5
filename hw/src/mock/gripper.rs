//! The mock gripper: motions that take their time in mock time, a scripted part
//! between the fingers, every command recorded.

use std::sync::Arc;

use cablebt_core::spec;
use parking_lot::Mutex;

use crate::{
    Clock, Device, Gripper, GripperCall, GripperState, GripperStatus, HwError, OpCompleter,
    OpState, Operation,
};

use super::{Advance, FailQueue, MockClock, assert_calls};

/// One command the mock gripper accepted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GripperCommand {
    /// [`Gripper::move_to`].
    MoveTo {
        /// Target width, m.
        width_m: f64,
        /// Finger speed, m/s.
        speed_m_per_s: f64,
    },
    /// [`Gripper::grasp`].
    Grasp {
        /// Grip force, N.
        force_n: f64,
        /// Finger speed, m/s.
        speed_m_per_s: f64,
    },
    /// [`Gripper::release`].
    Release {
        /// Target width, m.
        width_m: f64,
        /// Finger speed, m/s.
        speed_m_per_s: f64,
    },
    /// [`Gripper::stop`].
    Stop,
}

impl GripperCommand {
    /// Which call this command came from.
    pub fn call(&self) -> GripperCall {
        match self {
            GripperCommand::MoveTo { .. } => GripperCall::MoveTo,
            GripperCommand::Grasp { .. } => GripperCall::Grasp,
            GripperCommand::Release { .. } => GripperCall::Release,
            GripperCommand::Stop => GripperCall::Stop,
        }
    }
}

/// An accepted command and the mock time it arrived.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimedGripperCommand {
    /// Mock time of the call, s.
    pub t_s: f64,
    /// The command.
    pub command: GripperCommand,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum MotionKind {
    Move,
    Grasp { force_n: f64, meets_part: bool },
}

struct Motion {
    from_width_m: f64,
    to_width_m: f64,
    start_s: f64,
    speed_m_per_s: f64,
    kind: MotionKind,
    completer: OpCompleter,
}

impl Motion {
    fn width_at(&self, t_s: f64) -> f64 {
        let travel_m = self.speed_m_per_s * (t_s - self.start_s).max(0.0);
        let distance_m = self.to_width_m - self.from_width_m;
        if travel_m >= distance_m.abs() {
            self.to_width_m
        } else {
            self.from_width_m + travel_m.copysign(distance_m)
        }
    }

    fn end_s(&self) -> f64 {
        self.start_s + (self.to_width_m - self.from_width_m).abs() / self.speed_m_per_s
    }
}

struct Inner {
    synced_s: f64,
    width_m: f64,
    force_n: f64,
    status: GripperStatus,
    motion: Option<Motion>,
    part_width_m: Option<f64>,
    commands: Vec<TimedGripperCommand>,
}

/// A scripted gripper.
///
/// # What it models
/// - Fingers move at the commanded speed: a motion over distance `d` at speed `v`
///   finishes `d / v` seconds of mock time after the call. Operations finish when
///   the [`MockClock`] reaches that time; a cancel takes effect at the next clock
///   advance or gripper call, leaving the fingers where they are then.
/// - A part between the fingers is scripted by its width ([`MockGripper::set_part`]).
///   A grasp starting at or above that width closes on it: at the part's width it
///   holds at the commanded force ([`GripperStatus::Holding`], force read back
///   exactly). With no part, or starting below its width, the grasp closes to
///   the smallest width and ends [`GripperStatus::NoPart`]; its operation fails
///   with [`HwError::NotReady`].
/// - `move_to` and `release` let go of a held part (force 0) and ignore the part
///   otherwise (no collision). `stop` halts the fingers and keeps a held force.
/// - Arguments outside the WSG-50's ranges are refused with
///   [`HwError::InvalidArgument`], as the trait's contract says.
/// - Every accepted command is recorded with its mock time; a refused call is not.
pub struct MockGripper {
    clock: Arc<MockClock>,
    inner: Mutex<Inner>,
    fails: FailQueue<GripperCall>,
}

impl std::fmt::Debug for MockGripper {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MockGripper").finish_non_exhaustive()
    }
}

impl MockGripper {
    /// An idle gripper open at `width_m`, with no part between the fingers.
    pub fn new(clock: Arc<MockClock>, width_m: f64) -> Arc<MockGripper> {
        let gripper = Arc::new(MockGripper {
            inner: Mutex::new(Inner {
                synced_s: clock.now_s(),
                width_m,
                force_n: 0.0,
                status: GripperStatus::Idle,
                motion: None,
                part_width_m: None,
                commands: Vec::new(),
            }),
            clock: clock.clone(),
            fails: FailQueue::default(),
        });
        let weak = Arc::downgrade(&gripper);
        clock.listen(weak);
        gripper
    }

    /// Scripts the part that a grasp starting from now meets: `Some(width)` or
    /// nothing (`None`).
    pub fn set_part(&self, part_width_m: Option<f64>) {
        self.sync().part_width_m = part_width_m;
    }

    /// The next call of kind `call` fails with `error` and has no effect.
    pub fn fail_next(&self, call: GripperCall, error: HwError) {
        self.fails.push(call, error);
    }

    /// Every accepted command so far, oldest first.
    pub fn commands(&self) -> Vec<TimedGripperCommand> {
        self.inner.lock().commands.clone()
    }

    /// Every accepted command so far, removing them from the record.
    pub fn take_commands(&self) -> Vec<TimedGripperCommand> {
        std::mem::take(&mut self.inner.lock().commands)
    }

    /// Panics unless the calls of the accepted commands, with runs of the same
    /// call collapsed to one, are exactly `expected`.
    #[track_caller]
    pub fn assert_sequence(&self, expected: &[GripperCall]) {
        let calls: Vec<GripperCall> = self.commands().iter().map(|c| c.command.call()).collect();
        assert_calls("gripper", &calls, expected);
    }

    /// The state at the current mock time, ignoring [`MockGripper::fail_next`].
    pub(crate) fn snapshot(&self) -> GripperState {
        let inner = self.sync();
        let speed_m_per_s = match &inner.motion {
            Some(m) => m.speed_m_per_s.copysign(m.to_width_m - m.from_width_m),
            None => 0.0,
        };
        GripperState {
            stamp_s: inner.synced_s,
            width_m: inner.width_m,
            speed_m_per_s,
            force_n: inner.force_n,
            status: inner.status,
        }
    }

    fn sync(&self) -> parking_lot::MutexGuard<'_, Inner> {
        let now_s = self.clock.now_s();
        let mut inner = self.inner.lock();
        inner.sync_to(now_s);
        inner
    }

    /// Starts a motion to `to_width_m`, preempting a running one.
    fn start(
        &self,
        command: GripperCommand,
        to_width_m: f64,
        speed_m_per_s: f64,
        kind: MotionKind,
    ) -> Result<Operation, HwError> {
        check_range(
            "speed_m_per_s",
            speed_m_per_s,
            0.0,
            spec::gripper::MAX_SPEED_M_PER_S,
        )?;
        if speed_m_per_s <= 0.0 {
            return Err(invalid("speed_m_per_s", speed_m_per_s, "must be positive"));
        }
        let mut inner = self.sync();
        let t_s = inner.synced_s;
        inner.commands.push(TimedGripperCommand { t_s, command });
        if let Some(old) = inner.motion.take() {
            old.completer.finish(OpState::Cancelled);
        }
        let (to_width_m, kind) = match kind {
            MotionKind::Grasp { force_n, .. } => match inner.part_width_m {
                Some(part_m) if inner.width_m >= part_m - 1e-12 => (
                    part_m,
                    MotionKind::Grasp {
                        force_n,
                        meets_part: true,
                    },
                ),
                _ => (
                    spec::gripper::MIN_WIDTH_M,
                    MotionKind::Grasp {
                        force_n,
                        meets_part: false,
                    },
                ),
            },
            MotionKind::Move => (to_width_m, MotionKind::Move),
        };
        let (op, completer) = Operation::new();
        inner.force_n = 0.0;
        inner.status = GripperStatus::Moving;
        inner.motion = Some(Motion {
            from_width_m: inner.width_m,
            to_width_m,
            start_s: t_s,
            speed_m_per_s,
            kind,
            completer,
        });
        inner.sync_to(t_s);
        Ok(op)
    }
}

impl Inner {
    fn sync_to(&mut self, now_s: f64) {
        self.synced_s = self.synced_s.max(now_s);
        let Some(motion) = &self.motion else {
            return;
        };
        self.width_m = motion.width_at(self.synced_s);
        if motion.completer.cancel_requested() {
            motion.completer.finish(OpState::Cancelled);
            self.status = GripperStatus::Idle;
            self.motion = None;
        } else if self.synced_s >= motion.end_s() {
            let state = match motion.kind {
                MotionKind::Move => {
                    self.status = GripperStatus::Idle;
                    OpState::Succeeded
                }
                MotionKind::Grasp {
                    force_n,
                    meets_part: true,
                } => {
                    self.status = GripperStatus::Holding;
                    self.force_n = force_n;
                    OpState::Succeeded
                }
                MotionKind::Grasp {
                    meets_part: false, ..
                } => {
                    self.status = GripperStatus::NoPart;
                    OpState::Failed(HwError::NotReady {
                        device: Device::Gripper,
                        detail: "grasp closed without meeting a part".into(),
                    })
                }
            };
            motion.completer.finish(state);
            self.motion = None;
        }
    }
}

impl Advance for MockGripper {
    fn advance(&self, _now_s: f64) {
        drop(self.sync());
    }
}

fn invalid(field: &'static str, value: f64, detail: &str) -> HwError {
    HwError::InvalidArgument {
        device: Device::Gripper,
        field,
        value,
        detail: detail.into(),
    }
}

fn check_range(field: &'static str, value: f64, min: f64, max: f64) -> Result<(), HwError> {
    if value.is_finite() && (min..=max).contains(&value) {
        Ok(())
    } else {
        Err(invalid(
            field,
            value,
            &format!("must lie in [{min}, {max}]"),
        ))
    }
}

fn check_width(width_m: f64) -> Result<(), HwError> {
    check_range(
        "width_m",
        width_m,
        spec::gripper::MIN_WIDTH_M,
        spec::gripper::MAX_WIDTH_M,
    )
}

impl Gripper for MockGripper {
    fn state(&self) -> Result<GripperState, HwError> {
        self.fails.take(GripperCall::State)?;
        Ok(self.snapshot())
    }

    fn move_to(&self, width_m: f64, speed_m_per_s: f64) -> Result<Operation, HwError> {
        self.fails.take(GripperCall::MoveTo)?;
        check_width(width_m)?;
        let command = GripperCommand::MoveTo {
            width_m,
            speed_m_per_s,
        };
        self.start(command, width_m, speed_m_per_s, MotionKind::Move)
    }

    fn grasp(&self, force_n: f64, speed_m_per_s: f64) -> Result<Operation, HwError> {
        self.fails.take(GripperCall::Grasp)?;
        check_range(
            "force_n",
            force_n,
            spec::gripper::MIN_FORCE_N,
            spec::gripper::MAX_FORCE_N,
        )?;
        let command = GripperCommand::Grasp {
            force_n,
            speed_m_per_s,
        };
        let kind = MotionKind::Grasp {
            force_n,
            meets_part: false,
        };
        self.start(command, 0.0, speed_m_per_s, kind)
    }

    fn release(&self, width_m: f64, speed_m_per_s: f64) -> Result<Operation, HwError> {
        self.fails.take(GripperCall::Release)?;
        check_width(width_m)?;
        let command = GripperCommand::Release {
            width_m,
            speed_m_per_s,
        };
        self.start(command, width_m, speed_m_per_s, MotionKind::Move)
    }

    fn stop(&self) -> Result<(), HwError> {
        self.fails.take(GripperCall::Stop)?;
        let mut inner = self.sync();
        let t_s = inner.synced_s;
        inner.commands.push(TimedGripperCommand {
            t_s,
            command: GripperCommand::Stop,
        });
        if let Some(motion) = inner.motion.take() {
            motion.completer.finish(OpState::Cancelled);
            inner.status = GripperStatus::Idle;
        }
        Ok(())
    }
}
