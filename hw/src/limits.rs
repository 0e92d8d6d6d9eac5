//! Safety limits as decorators: they wrap any backend and refuse a command that
//! leaves the workspace or moves too fast, before it reaches the device.
//!
//! A refused call returns the error and sends nothing to the wrapped device. The
//! checks:
//! - [`LimitedArm`]: `stream_pose` targets inside the TCP workspace box
//!   ([`spec::workspace`], given in B, checked after converting the target from R
//!   with [`frames::base_from_board`]), else [`HwError::OutOfWorkspace`] naming the
//!   axis (`tcp_in_board.x`, `.y`, `.z`); and no faster than
//!   [`spec::arm::MAX_LINEAR_SPEED_M_PER_S`] and
//!   [`spec::arm::MAX_ANGULAR_SPEED_RAD_PER_S`], else [`HwError::SpeedLimit`] (see
//!   [`ArmLimits`] for how the speed is judged). `set_force_mode` with compliant
//!   speed limits above the same limits is refused with [`HwError::SpeedLimit`], a
//!   target force above [`spec::arm::PROTECTIVE_STOP_FORCE_N`] with
//!   [`HwError::InvalidArgument`]. Motion in force mode's compliant axes is the
//!   device's to bound: it cannot be checked before it happens.
//! - [`LimitedGripper`]: widths outside the WSG-50's range are
//!   [`HwError::OutOfWorkspace`] (`width_m`), speeds above its maximum
//!   [`HwError::SpeedLimit`] (`finger_speed_m_per_s`), forces outside its range and
//!   non-positive or non-finite values [`HwError::InvalidArgument`].

use std::sync::Arc;

use cablebt_core::{frames, spec};
use nalgebra::Isometry3;
use parking_lot::Mutex;

use crate::{
    Arm, ArmState, Clock, Device, ForceModeCommand, Gripper, GripperState, HwError, Operation, Rig,
};

/// The arm's limits. [`Default`] takes them from the spec.
///
/// # How a streamed target's speed is judged
/// The implied speed is the distance (and the rotation angle) from the previous
/// accepted target to the new one, over the clock's time between the two calls.
/// That time is taken as at least `min_interval_s` (streaming faster than the
/// arm's 500 Hz counts as 500 Hz) and at most `max_interval_s` (a pause does not
/// excuse a jump: after a pause a target may lie at most `max_interval_s` worth
/// of motion away). With no previous target (the first one, or after `stop`,
/// `end_force_mode`, `reset_protective_stop` or a call the device refused) the
/// reference is the measured pose, `max_interval_s` earlier. A target is refused
/// when a speed exceeds its limit by more than the fraction `speed_tolerance`,
/// which absorbs rounding and the jitter of a real loop's clock readings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmLimits {
    /// The board frame B in the robot base frame R.
    pub base_from_board: Isometry3<f64>,
    /// Lower corner of the TCP's box in B, m.
    pub tcp_min_in_board_m: [f64; 3],
    /// Upper corner of the TCP's box in B, m.
    pub tcp_max_in_board_m: [f64; 3],
    /// Largest TCP speed, m/s.
    pub max_linear_speed_m_per_s: f64,
    /// Largest TCP angular speed, rad/s.
    pub max_angular_speed_rad_per_s: f64,
    /// Fraction by which a streamed target's speed may exceed the limits.
    pub speed_tolerance: f64,
    /// Shortest time counted between two targets, s.
    pub min_interval_s: f64,
    /// Longest time counted between two targets, s.
    pub max_interval_s: f64,
}

/// [`ArmLimits::speed_tolerance`] by default (choice: 10 %, a 2 ms cycle read
/// 0.2 ms short).
pub const DEFAULT_SPEED_TOLERANCE: f64 = 0.10;

/// [`ArmLimits::max_interval_s`] by default, s (choice: a control loop slower
/// than 10 Hz is not streaming; at the speed limit that is a 10 mm step).
pub const DEFAULT_MAX_INTERVAL_S: f64 = 0.1;

impl Default for ArmLimits {
    fn default() -> Self {
        ArmLimits {
            base_from_board: frames::base_from_board(),
            tcp_min_in_board_m: spec::workspace::TCP_MIN_IN_BOARD_M,
            tcp_max_in_board_m: spec::workspace::TCP_MAX_IN_BOARD_M,
            max_linear_speed_m_per_s: spec::arm::MAX_LINEAR_SPEED_M_PER_S,
            max_angular_speed_rad_per_s: spec::arm::MAX_ANGULAR_SPEED_RAD_PER_S,
            speed_tolerance: DEFAULT_SPEED_TOLERANCE,
            min_interval_s: 1.0 / spec::arm::MAX_STREAM_RATE_HZ,
            max_interval_s: DEFAULT_MAX_INTERVAL_S,
        }
    }
}

const BOARD_AXES: [&str; 3] = ["tcp_in_board.x", "tcp_in_board.y", "tcp_in_board.z"];

impl ArmLimits {
    /// Checks that `tcp_in_base` lies in the workspace box.
    pub fn check_workspace(&self, tcp_in_base: &Isometry3<f64>) -> Result<(), HwError> {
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
        let tcp_in_board = self.base_from_board.inverse() * tcp_in_base;
        for (i, axis) in BOARD_AXES.into_iter().enumerate() {
            let value = tcp_in_board.translation.vector[i];
            let (min, max) = (self.tcp_min_in_board_m[i], self.tcp_max_in_board_m[i]);
            if value < min || value > max {
                let limit = if value < min { min } else { max };
                return Err(HwError::OutOfWorkspace {
                    device: Device::Arm,
                    axis,
                    value,
                    limit,
                });
            }
        }
        Ok(())
    }

    /// Checks the move from `from` to `to` in `interval_s` against the speed limits.
    pub fn check_speed(
        &self,
        from: &Isometry3<f64>,
        to: &Isometry3<f64>,
        interval_s: f64,
    ) -> Result<(), HwError> {
        let interval_s = interval_s.clamp(self.min_interval_s, self.max_interval_s);
        let allowance = 1.0 + self.speed_tolerance;
        let linear = (to.translation.vector - from.translation.vector).norm() / interval_s;
        if linear > self.max_linear_speed_m_per_s * allowance {
            return Err(HwError::SpeedLimit {
                device: Device::Arm,
                quantity: "tcp_linear_speed_m_per_s",
                value: linear,
                limit: self.max_linear_speed_m_per_s,
            });
        }
        let angular = from.rotation.angle_to(&to.rotation) / interval_s;
        if angular > self.max_angular_speed_rad_per_s * allowance {
            return Err(HwError::SpeedLimit {
                device: Device::Arm,
                quantity: "tcp_angular_speed_rad_per_s",
                value: angular,
                limit: self.max_angular_speed_rad_per_s,
            });
        }
        Ok(())
    }

    /// Checks a force-mode command's compliant speed limits and target force.
    pub fn check_force_mode(&self, command: &ForceModeCommand) -> Result<(), HwError> {
        let limit = &command.compliant_speed_limit;
        let sel = command.selection;
        let linear: Vec<f64> = (0..3)
            .filter(|i| sel[*i])
            .map(|i| limit.linear_m_per_s[i])
            .collect();
        let angular: Vec<f64> = (0..3)
            .filter(|i| sel[i + 3])
            .map(|i| limit.angular_rad_per_s[i])
            .collect();
        let force: Vec<f64> = (0..3)
            .filter(|i| sel[*i])
            .map(|i| command.wrench_in_task.force_n[i])
            .collect();
        let all = linear
            .iter()
            .chain(&angular)
            .chain(&force)
            .chain(command.wrench_in_task.torque_nm.iter());
        if let Some(bad) = all.copied().find(|v| !v.is_finite()) {
            return Err(HwError::InvalidArgument {
                device: Device::Arm,
                field: "force_mode",
                value: bad,
                detail: "not finite".into(),
            });
        }
        if let Some(negative) = linear.iter().chain(&angular).copied().find(|v| *v < 0.0) {
            return Err(HwError::InvalidArgument {
                device: Device::Arm,
                field: "force_mode.compliant_speed_limit",
                value: negative,
                detail: "a speed limit must not be negative".into(),
            });
        }
        let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let checks = [
            (
                "compliant_linear_speed_m_per_s",
                norm(&linear),
                self.max_linear_speed_m_per_s,
            ),
            (
                "compliant_angular_speed_rad_per_s",
                norm(&angular),
                self.max_angular_speed_rad_per_s,
            ),
        ];
        for (quantity, value, limit) in checks {
            if value > limit {
                return Err(HwError::SpeedLimit {
                    device: Device::Arm,
                    quantity,
                    value,
                    limit,
                });
            }
        }
        let force_n = norm(&force);
        if force_n > spec::arm::PROTECTIVE_STOP_FORCE_N {
            return Err(HwError::InvalidArgument {
                device: Device::Arm,
                field: "force_mode.wrench_in_task.force_n",
                value: force_n,
                detail: format!(
                    "above the protective-stop force {} N",
                    spec::arm::PROTECTIVE_STOP_FORCE_N
                ),
            });
        }
        Ok(())
    }
}

/// An arm that refuses commands outside its [`ArmLimits`] (see the module docs).
pub struct LimitedArm<A: ?Sized = dyn Arm> {
    inner: Arc<A>,
    clock: Arc<dyn Clock>,
    limits: ArmLimits,
    /// The previous accepted target and the clock's time it was sent.
    last_target: Mutex<Option<(f64, Isometry3<f64>)>>,
}

impl<A: ?Sized> std::fmt::Debug for LimitedArm<A> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LimitedArm")
            .field("limits", &self.limits)
            .finish_non_exhaustive()
    }
}

impl<A: Arm + ?Sized> LimitedArm<A> {
    /// Wraps `inner`, reading the time between targets from `clock`.
    pub fn new(inner: Arc<A>, clock: Arc<dyn Clock>, limits: ArmLimits) -> Self {
        LimitedArm {
            inner,
            clock,
            limits,
            last_target: Mutex::new(None),
        }
    }

    /// The wrapped arm.
    pub fn inner(&self) -> &Arc<A> {
        &self.inner
    }

    /// The limits in force.
    pub fn limits(&self) -> &ArmLimits {
        &self.limits
    }

    fn forget_target<T>(&self, result: Result<T, HwError>) -> Result<T, HwError> {
        *self.last_target.lock() = None;
        result
    }
}

fn refused<T>(error: HwError) -> Result<T, HwError> {
    tracing::warn!(%error, "limits: command refused");
    Err(error)
}

impl<A: Arm + ?Sized> Arm for LimitedArm<A> {
    fn state(&self) -> Result<ArmState, HwError> {
        self.inner.state()
    }

    fn stream_pose(&self, tcp_in_base: &Isometry3<f64>) -> Result<(), HwError> {
        if let Err(error) = self.limits.check_workspace(tcp_in_base) {
            return refused(error);
        }
        let now_s = self.clock.now_s();
        let mut last = self.last_target.lock();
        let (interval_s, from) = match *last {
            Some((t_s, pose)) => (now_s - t_s, pose),
            None => (self.limits.max_interval_s, self.inner.state()?.tcp_in_base),
        };
        if let Err(error) = self.limits.check_speed(&from, tcp_in_base, interval_s) {
            return refused(error);
        }
        match self.inner.stream_pose(tcp_in_base) {
            Ok(()) => {
                *last = Some((now_s, *tcp_in_base));
                Ok(())
            }
            Err(error) => {
                *last = None;
                Err(error)
            }
        }
    }

    fn set_force_mode(&self, command: &ForceModeCommand) -> Result<(), HwError> {
        if let Err(error) = self.limits.check_force_mode(command) {
            return refused(error);
        }
        self.inner.set_force_mode(command)
    }

    fn end_force_mode(&self) -> Result<(), HwError> {
        self.forget_target(self.inner.end_force_mode())
    }

    fn stop(&self) -> Result<(), HwError> {
        self.forget_target(self.inner.stop())
    }

    fn reset_protective_stop(&self) -> Result<(), HwError> {
        self.forget_target(self.inner.reset_protective_stop())
    }
}

/// The gripper's ranges. [`Default`] takes the WSG-50's from the spec.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GripperLimits {
    /// Smallest width, m.
    pub min_width_m: f64,
    /// Largest width, m.
    pub max_width_m: f64,
    /// Fastest finger speed, m/s.
    pub max_speed_m_per_s: f64,
    /// Smallest grip force, N.
    pub min_force_n: f64,
    /// Largest grip force, N.
    pub max_force_n: f64,
}

impl Default for GripperLimits {
    fn default() -> Self {
        GripperLimits {
            min_width_m: spec::gripper::MIN_WIDTH_M,
            max_width_m: spec::gripper::MAX_WIDTH_M,
            max_speed_m_per_s: spec::gripper::MAX_SPEED_M_PER_S,
            min_force_n: spec::gripper::MIN_FORCE_N,
            max_force_n: spec::gripper::MAX_FORCE_N,
        }
    }
}

fn invalid_gripper(field: &'static str, value: f64, detail: String) -> HwError {
    HwError::InvalidArgument {
        device: Device::Gripper,
        field,
        value,
        detail,
    }
}

impl GripperLimits {
    /// Checks a target width.
    pub fn check_width(&self, width_m: f64) -> Result<(), HwError> {
        if !width_m.is_finite() {
            return Err(invalid_gripper("width_m", width_m, "not finite".into()));
        }
        let limit = if width_m < self.min_width_m {
            self.min_width_m
        } else if width_m > self.max_width_m {
            self.max_width_m
        } else {
            return Ok(());
        };
        Err(HwError::OutOfWorkspace {
            device: Device::Gripper,
            axis: "width_m",
            value: width_m,
            limit,
        })
    }

    /// Checks a finger speed.
    pub fn check_speed(&self, speed_m_per_s: f64) -> Result<(), HwError> {
        if !(speed_m_per_s.is_finite() && speed_m_per_s > 0.0) {
            return Err(invalid_gripper(
                "speed_m_per_s",
                speed_m_per_s,
                "must be positive and finite".into(),
            ));
        }
        if speed_m_per_s > self.max_speed_m_per_s {
            return Err(HwError::SpeedLimit {
                device: Device::Gripper,
                quantity: "finger_speed_m_per_s",
                value: speed_m_per_s,
                limit: self.max_speed_m_per_s,
            });
        }
        Ok(())
    }

    /// Checks a grip force.
    pub fn check_force(&self, force_n: f64) -> Result<(), HwError> {
        if force_n.is_finite() && (self.min_force_n..=self.max_force_n).contains(&force_n) {
            return Ok(());
        }
        Err(invalid_gripper(
            "force_n",
            force_n,
            format!("must lie in [{}, {}] N", self.min_force_n, self.max_force_n),
        ))
    }
}

/// A gripper that refuses arguments outside its [`GripperLimits`].
pub struct LimitedGripper<G: ?Sized = dyn Gripper> {
    inner: Arc<G>,
    limits: GripperLimits,
}

impl<G: ?Sized> std::fmt::Debug for LimitedGripper<G> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LimitedGripper")
            .field("limits", &self.limits)
            .finish_non_exhaustive()
    }
}

impl<G: Gripper + ?Sized> LimitedGripper<G> {
    /// Wraps `inner`.
    pub fn new(inner: Arc<G>, limits: GripperLimits) -> Self {
        LimitedGripper { inner, limits }
    }

    /// The wrapped gripper.
    pub fn inner(&self) -> &Arc<G> {
        &self.inner
    }

    fn checked(&self, checks: Result<(), HwError>) -> Result<(), HwError> {
        checks.or_else(refused)
    }

    /// The checks of an opening move (`move_to`, `release`).
    fn checked_opening(&self, width_m: f64, speed_m_per_s: f64) -> Result<(), HwError> {
        self.checked(
            self.limits
                .check_width(width_m)
                .and_then(|()| self.limits.check_speed(speed_m_per_s)),
        )
    }
}

impl<G: Gripper + ?Sized> Gripper for LimitedGripper<G> {
    fn state(&self) -> Result<GripperState, HwError> {
        self.inner.state()
    }

    fn move_to(&self, width_m: f64, speed_m_per_s: f64) -> Result<Operation, HwError> {
        self.checked_opening(width_m, speed_m_per_s)?;
        self.inner.move_to(width_m, speed_m_per_s)
    }

    fn grasp(&self, force_n: f64, speed_m_per_s: f64) -> Result<Operation, HwError> {
        self.checked(
            self.limits
                .check_force(force_n)
                .and_then(|()| self.limits.check_speed(speed_m_per_s)),
        )?;
        self.inner.grasp(force_n, speed_m_per_s)
    }

    fn release(&self, width_m: f64, speed_m_per_s: f64) -> Result<Operation, HwError> {
        self.checked_opening(width_m, speed_m_per_s)?;
        self.inner.release(width_m, speed_m_per_s)
    }

    fn stop(&self) -> Result<(), HwError> {
        self.inner.stop()
    }
}

/// Wraps the rig's arm and gripper in the spec's limits; the sensors and the
/// clock are passed through.
pub fn limit_rig(rig: Rig) -> Rig {
    limit_rig_with(rig, ArmLimits::default(), GripperLimits::default())
}

/// Wraps the rig's arm and gripper in the given limits.
pub fn limit_rig_with(rig: Rig, arm: ArmLimits, gripper: GripperLimits) -> Rig {
    Rig {
        arm: Arc::new(LimitedArm::new(rig.arm, rig.clock.clone(), arm)),
        gripper: Arc::new(LimitedGripper::new(rig.gripper, gripper)),
        ..rig
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{Translation3, UnitQuaternion, Vector3};

    use super::*;
    use crate::mock::MockRig;
    use crate::{ErrorKind, Twist, Wrench};

    /// A limited mock rig and the mock behind it.
    fn limited() -> (MockRig, Rig) {
        let mock = MockRig::new();
        let rig = limit_rig(mock.rig());
        (mock, rig)
    }

    /// The home pose moved by `offset_m` in B.
    fn home_plus(offset_m: [f64; 3]) -> Isometry3<f64> {
        Translation3::new(offset_m[0], offset_m[1], offset_m[2]) * MockRig::home_tcp_in_base()
    }

    /// A pose at `p_in_board_m`, tool down.
    fn at_in_board(p_in_board_m: [f64; 3]) -> Isometry3<f64> {
        let home = MockRig::home_tcp_in_base();
        let home_in_board = frames::base_from_board().inverse() * home;
        let [x, y, z] = p_in_board_m;
        let offset = Vector3::new(x, y, z) - home_in_board.translation.vector;
        home_plus([offset.x, offset.y, offset.z])
    }

    #[test]
    fn targets_outside_the_workspace_are_refused_naming_the_axis() {
        let (mock, rig) = limited();
        let cases = [
            ([-0.001, 0.2, 0.1], "tcp_in_board.x", 0.0),
            ([0.601, 0.2, 0.1], "tcp_in_board.x", 0.6),
            ([0.3, -0.001, 0.1], "tcp_in_board.y", 0.0),
            ([0.3, 0.451, 0.1], "tcp_in_board.y", 0.45),
            ([0.3, 0.2, -0.001], "tcp_in_board.z", 0.0),
            ([0.3, 0.2, 0.301], "tcp_in_board.z", 0.3),
        ];
        for (p, expected_axis, expected_limit) in cases {
            match rig.arm.stream_pose(&at_in_board(p)) {
                Err(HwError::OutOfWorkspace { axis, limit, .. }) => {
                    assert_eq!(axis, expected_axis);
                    assert!((limit - expected_limit).abs() < 1e-12);
                }
                other => panic!("{p:?} was not refused: {other:?}"),
            }
        }
        assert!(
            mock.arm.commands().is_empty(),
            "a refused target reached the arm"
        );
        // The box's corners are inside; reaching one at the speed limit is fine.
        let home_in_board = frames::base_from_board().inverse() * MockRig::home_tcp_in_base();
        assert!((home_in_board.translation.z - 0.15).abs() < 1e-12);
        mock.arm.teleport(at_in_board([0.6, 0.45, 0.3]));
        rig.arm.stream_pose(&at_in_board([0.6, 0.45, 0.3])).unwrap();
        assert_eq!(mock.arm.commands().len(), 1);
    }

    #[test]
    fn targets_faster_than_the_limits_are_refused_and_slower_ones_pass() {
        let (mock, rig) = limited();
        let cycle_s = 0.002;
        let v = spec::arm::MAX_LINEAR_SPEED_M_PER_S;
        // A ramp at the limit streams at 500 Hz without a refusal.
        for i in 1..=50 {
            mock.clock.advance_by(cycle_s).unwrap();
            let x = v * cycle_s * f64::from(i);
            rig.arm.stream_pose(&home_plus([x, 0.0, 0.0])).unwrap();
        }
        let last_x = v * cycle_s * 50.0;
        // 20 % too fast over one cycle.
        mock.clock.advance_by(cycle_s).unwrap();
        let too_fast = home_plus([last_x + 1.2 * v * cycle_s, 0.0, 0.0]);
        match rig.arm.stream_pose(&too_fast) {
            Err(HwError::SpeedLimit {
                quantity, value, ..
            }) => {
                assert_eq!(quantity, "tcp_linear_speed_m_per_s");
                assert!((value - 1.2 * v).abs() < 1e-6, "{value}");
            }
            other => panic!("too fast a target was not refused: {other:?}"),
        }
        // 5 % over is within the tolerance.
        let slightly_fast = home_plus([last_x + 1.05 * v * cycle_s, 0.0, 0.0]);
        rig.arm.stream_pose(&slightly_fast).unwrap();
        assert_eq!(
            mock.arm.commands().len(),
            51,
            "the refused target reached the arm"
        );

        // Rotation: 0.5 rad/s allows 1 mrad per cycle.
        let turned =
            |angle: f64| slightly_fast * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), angle);
        mock.clock.advance_by(cycle_s).unwrap();
        rig.arm.stream_pose(&turned(0.001)).unwrap();
        mock.clock.advance_by(cycle_s).unwrap();
        let err = rig.arm.stream_pose(&turned(0.0025)).unwrap_err();
        assert!(
            matches!(
                err,
                HwError::SpeedLimit {
                    quantity: "tcp_angular_speed_rad_per_s",
                    ..
                }
            ),
            "{err:?}"
        );
        assert_eq!(mock.arm.commands().len(), 52);
    }

    #[test]
    fn a_pause_does_not_excuse_a_jump_and_a_first_target_is_judged_from_the_measured_pose() {
        let (mock, rig) = limited();
        // First target: from the measured pose, as if 0.1 s ago: 10 mm (+10 %) allowed.
        assert_eq!(
            rig.arm
                .stream_pose(&home_plus([0.02, 0.0, 0.0]))
                .unwrap_err()
                .kind(),
            ErrorKind::SpeedLimit
        );
        rig.arm.stream_pose(&home_plus([0.01, 0.0, 0.0])).unwrap();
        rig.clock.advance_to(10.0).unwrap();
        assert_eq!(
            rig.arm
                .stream_pose(&home_plus([0.03, 0.0, 0.0]))
                .unwrap_err()
                .kind(),
            ErrorKind::SpeedLimit
        );
        rig.arm.stream_pose(&home_plus([0.02, 0.0, 0.0])).unwrap();
        // After a stop the reference is the measured pose again.
        rig.arm.stop().unwrap();
        mock.arm.teleport(MockRig::home_tcp_in_base());
        assert_eq!(
            rig.arm
                .stream_pose(&home_plus([0.02, 0.0, 0.0]))
                .unwrap_err()
                .kind(),
            ErrorKind::SpeedLimit
        );
        assert_eq!(mock.arm.streamed_poses().len(), 2);
    }

    fn force_mode(linear_limit: [f64; 3], force_z_n: f64) -> ForceModeCommand {
        ForceModeCommand {
            task_frame_in_base: MockRig::home_tcp_in_base(),
            selection: [false, false, true, false, false, true],
            wrench_in_task: Wrench {
                force_n: Vector3::new(100.0, 0.0, force_z_n),
                torque_nm: Vector3::zeros(),
            },
            compliant_speed_limit: Twist {
                linear_m_per_s: Vector3::from(linear_limit),
                angular_rad_per_s: Vector3::new(0.0, 0.0, 0.1),
            },
        }
    }

    #[test]
    fn force_mode_limits_above_the_spec_are_refused() {
        let (mock, rig) = limited();
        // x is not compliant: its limit and force do not count.
        rig.arm
            .set_force_mode(&force_mode([5.0, 0.0, 0.05], 10.0))
            .unwrap();
        let err = rig
            .arm
            .set_force_mode(&force_mode([0.0, 0.0, 0.2], 10.0))
            .unwrap_err();
        assert!(
            matches!(
                err,
                HwError::SpeedLimit {
                    quantity: "compliant_linear_speed_m_per_s",
                    ..
                }
            ),
            "{err:?}"
        );
        let mut fast_turn = force_mode([0.0, 0.0, 0.05], 10.0);
        fast_turn.compliant_speed_limit.angular_rad_per_s.z = 1.0;
        assert_eq!(
            rig.arm.set_force_mode(&fast_turn).unwrap_err().kind(),
            ErrorKind::SpeedLimit
        );
        let err = rig
            .arm
            .set_force_mode(&force_mode([0.0, 0.0, 0.05], 60.0))
            .unwrap_err();
        assert_eq!(err.kind(), ErrorKind::InvalidArgument);
        let err = rig
            .arm
            .set_force_mode(&force_mode([0.0, 0.0, -0.05], 10.0))
            .unwrap_err();
        assert_eq!(err.kind(), ErrorKind::InvalidArgument);
        assert_eq!(
            mock.arm.commands().len(),
            1,
            "a refused force mode reached the arm"
        );
    }

    #[test]
    fn gripper_ranges_are_enforced_before_the_device() {
        let (mock, rig) = limited();
        let kind = |r: Result<Operation, HwError>| r.unwrap_err().kind();
        assert_eq!(
            kind(rig.gripper.move_to(0.111, 0.1)),
            ErrorKind::OutOfWorkspace
        );
        assert_eq!(
            kind(rig.gripper.release(-0.001, 0.1)),
            ErrorKind::OutOfWorkspace
        );
        assert_eq!(kind(rig.gripper.move_to(0.05, 0.5)), ErrorKind::SpeedLimit);
        assert_eq!(
            kind(rig.gripper.move_to(0.05, 0.0)),
            ErrorKind::InvalidArgument
        );
        assert_eq!(
            kind(rig.gripper.move_to(f64::NAN, 0.1)),
            ErrorKind::InvalidArgument
        );
        assert_eq!(
            kind(rig.gripper.grasp(4.9, 0.1)),
            ErrorKind::InvalidArgument
        );
        assert_eq!(
            kind(rig.gripper.grasp(80.1, 0.1)),
            ErrorKind::InvalidArgument
        );
        assert_eq!(kind(rig.gripper.grasp(20.0, 0.43)), ErrorKind::SpeedLimit);
        assert!(
            mock.gripper.commands().is_empty(),
            "a refused command reached the gripper"
        );
        let op = rig.gripper.grasp(80.0, 0.42).unwrap();
        drop(op);
        let op = rig.gripper.move_to(0.0, 0.42).unwrap();
        drop(op);
        assert_eq!(mock.gripper.commands().len(), 2);
    }

    #[test]
    fn a_refusal_by_the_device_resets_the_reference() {
        let (mock, rig) = limited();
        rig.arm.stream_pose(&home_plus([0.005, 0.0, 0.0])).unwrap();
        mock.arm.fail_next(
            crate::ArmCall::StreamPose,
            HwError::Communication {
                device: Device::Arm,
                detail: "injected".into(),
            },
        );
        rig.clock.advance_to(1.0).unwrap();
        assert_eq!(
            rig.arm
                .stream_pose(&home_plus([0.006, 0.0, 0.0]))
                .unwrap_err()
                .kind(),
            ErrorKind::Communication
        );
        // Judged from the measured pose, not the older target 5 mm away.
        mock.arm.teleport(MockRig::home_tcp_in_base());
        assert_eq!(
            rig.arm
                .stream_pose(&home_plus([0.014, 0.0, 0.0]))
                .unwrap_err()
                .kind(),
            ErrorKind::SpeedLimit
        );
        rig.arm.stream_pose(&home_plus([0.008, 0.0, 0.0])).unwrap();
    }

    #[test]
    fn a_ramp_at_the_spec_speed_runs_through_a_limited_cell_like_rig() {
        let mock = MockRig::cell_like();
        let rig = limit_rig(mock.rig());
        let v = spec::arm::MAX_LINEAR_SPEED_M_PER_S;
        let cycle_s = 0.002;
        for i in 1..=500 {
            let t_s = cycle_s * f64::from(i);
            rig.arm
                .stream_pose(&home_plus([v * t_s, 0.0, 0.0]))
                .unwrap();
            rig.clock.advance_to(t_s).unwrap();
        }
        rig.clock.advance_to(1.5).unwrap();
        let reached = rig.arm.state().unwrap().tcp_in_base;
        let error_m =
            (reached.translation.vector - home_plus([v, 0.0, 0.0]).translation.vector).norm();
        assert!(
            error_m < 1e-6,
            "the arm ended {error_m} m from the ramp's end"
        );
        assert_eq!(mock.arm.streamed_poses().len(), 500);
    }
}
