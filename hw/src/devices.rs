//! One trait per device, each with its contract.
//!
//! Every trait takes `&self`, is `Send + Sync` and works as `dyn`: a backend keeps
//! its own interior state. No call blocks for longer than a bus round trip except
//! [`Camera::capture`] (documented) and [`Clock::advance_to`] (the control loop's
//! one way to let time pass). A backend implements the whole trait.

use nalgebra::Isometry3;

use crate::{
    ArmState, ForceModeCommand, GripperState, HwError, Operation, PointCloud, TactileFrame,
    TactileState,
};

/// The arm (UR5e), commanded at its TCP.
///
/// # Contract
/// - Poses are the TCP frame in the robot base frame R, metres and radians.
/// - [`Arm::stream_pose`] is servoing, as RTDE `servoL`: it sets the target the arm
///   tracks from now on and returns at once. Call it every control cycle (up to
///   500 Hz) with targets that move no faster than the spec's speed limits; the
///   arm tracks with its own dynamics and never jumps.
/// - In force mode ([`Arm::set_force_mode`]) the compliant axes follow the wrench
///   and the others follow the streamed target. Calling it again updates the
///   command; [`Arm::end_force_mode`] returns to pure position control at the
///   current pose.
/// - A contact force above the protective limit stops the arm: state
///   [`crate::ArmMode::ProtectiveStop`], and every motion call fails with
///   [`HwError::ProtectiveStop`] until [`Arm::reset_protective_stop`].
/// - [`Arm::stop`] decelerates to rest and holds the pose reached; streaming again
///   resumes motion.
pub trait Arm: Send + Sync {
    /// The latest measured state.
    fn state(&self) -> Result<ArmState, HwError>;
    /// Sets the pose target the TCP servos to.
    fn stream_pose(&self, tcp_in_base: &Isometry3<f64>) -> Result<(), HwError>;
    /// Enters or updates hybrid force-position control.
    fn set_force_mode(&self, command: &ForceModeCommand) -> Result<(), HwError>;
    /// Leaves force mode, holding the current pose.
    fn end_force_mode(&self) -> Result<(), HwError>;
    /// Stops motion and holds the current pose.
    fn stop(&self) -> Result<(), HwError>;
    /// Clears a protective stop; the arm holds where it stopped.
    fn reset_protective_stop(&self) -> Result<(), HwError>;
}

/// The gripper (WSG-50): two fingers, position moves and force-controlled grasps.
///
/// # Contract
/// - Widths 0 to 0.110 m, speeds up to 0.42 m/s, grip forces 5 to 80 N; a value
///   outside is refused with [`HwError::InvalidArgument`], nothing moves.
/// - Motion calls return at once with an [`Operation`]; a newer motion call
///   preempts a running one (which ends [`crate::OpState::Cancelled`]).
/// - [`Gripper::grasp`] closes at `speed` until the fingers meet a part and the
///   force reaches `force_n`, then holds at that force (status
///   [`crate::GripperStatus::Holding`]). It succeeds once holding; closing on
///   nothing ends with status [`crate::GripperStatus::NoPart`] and the operation
///   fails.
/// - [`Gripper::release`] opens to `width_m` at `speed`.
/// - [`Gripper::stop`] halts the fingers where they are; a held force is kept.
pub trait Gripper: Send + Sync {
    /// The latest measured state.
    fn state(&self) -> Result<GripperState, HwError>;
    /// Moves the fingers to `width_m` at `speed_m_per_s`, without force control.
    fn move_to(&self, width_m: f64, speed_m_per_s: f64) -> Result<Operation, HwError>;
    /// Closes at `speed_m_per_s` until holding at `force_n`.
    fn grasp(&self, force_n: f64, speed_m_per_s: f64) -> Result<Operation, HwError>;
    /// Opens to `width_m` at `speed_m_per_s`, letting go of what it holds.
    fn release(&self, width_m: f64, speed_m_per_s: f64) -> Result<Operation, HwError>;
    /// Stops the fingers where they are.
    fn stop(&self) -> Result<(), HwError>;
}

/// The fingertip tactile sensor (GelSight): raw frames.
///
/// # Contract
/// - [`TactileSensor::latest_frame`] returns the newest frame delivered by now
///   (60 Hz, each arriving 75 ms after capture), or `None` before the first. It
///   never blocks and never returns a frame twice as newer: `seq` only grows.
pub trait TactileSensor: Send + Sync {
    /// The newest delivered frame.
    fn latest_frame(&self) -> Result<Option<TactileFrame>, HwError>;
}

/// The tactile state the primitives' conditions read.
///
/// # Contract
/// - `tactile_state(now_s)` returns the state interpolated to the newest time the
///   data supports, with `age_s = now_s - stamp_s`. Data older than the spec's
///   100 ms is refused with [`HwError::StaleData`]. Never blocks.
pub trait TactileStateSource: Send + Sync {
    /// The tactile state for use at `now_s`.
    fn tactile_state(&self, now_s: f64) -> Result<TactileState, HwError>;
}

/// The overhead camera (Azure Kinect): coloured point clouds.
///
/// # Contract
/// - [`Camera::capture`] blocks until a cloud is ready (tens of milliseconds on a
///   real device); call it from outside the control loop.
pub trait Camera: Send + Sync {
    /// Captures one coloured point cloud of the board.
    fn capture(&self) -> Result<PointCloud, HwError>;
}

/// The rig's time.
///
/// # Contract
/// - [`Clock::now_s`] is monotonic.
/// - [`Clock::advance_to`] returns once the rig's time has reached `t_s`: a real
///   rig sleeps until then, the simulator steps its physics to it, the mock moves
///   its script on. It is the control loop's only way to let time pass, so nothing
///   else in a tree or a backend reads the wall clock.
pub trait Clock: Send + Sync {
    /// Seconds since the rig started.
    fn now_s(&self) -> f64;
    /// Lets time pass until `t_s`.
    fn advance_to(&self, t_s: f64) -> Result<(), HwError>;
}
