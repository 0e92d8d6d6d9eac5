//! Value types the devices read back and take as commands.

use std::sync::Arc;

use nalgebra::{Isometry3, Point3, Vector2, Vector3};
use serde::{Deserialize, Serialize};

/// A force and a torque, expressed in one frame (named where it is used).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Wrench {
    /// Force, N.
    pub force_n: Vector3<f64>,
    /// Torque, N m.
    pub torque_nm: Vector3<f64>,
}

/// A linear and an angular velocity, expressed in one frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Twist {
    /// Linear velocity, m/s.
    pub linear_m_per_s: Vector3<f64>,
    /// Angular velocity, rad/s.
    pub angular_rad_per_s: Vector3<f64>,
}

/// What the arm is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ArmMode {
    /// Holding still, taking commands.
    Idle,
    /// Servoing to streamed pose targets.
    PoseStreaming,
    /// Hybrid force-position control (see [`ForceModeCommand`]).
    ForceMode,
    /// Stopped by a protective stop; must be reset before it moves again.
    ProtectiveStop,
}

/// The arm's state as read back.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ArmState {
    /// When this was measured, s on the rig's clock.
    pub stamp_s: f64,
    /// Measured TCP pose in the robot base frame R.
    pub tcp_in_base: Isometry3<f64>,
    /// Measured TCP velocity, in R.
    pub tcp_twist_in_base: Twist,
    /// External wrench on the TCP as the arm's force-torque sensing sees it, in R
    /// (the force the environment exerts on the tool).
    pub tcp_wrench_in_base: Wrench,
    /// What the arm is doing.
    pub mode: ArmMode,
}

/// Hybrid force-position control, as URScript's `force_mode`.
///
/// Along and about the axes of `task_frame_in_base` whose `selection` entry is
/// true, the arm is compliant: it moves to exert `wrench_in_task` on the
/// environment, no faster than `compliant_speed_limit`. Along the others it follows
/// the latest streamed pose target.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ForceModeCommand {
    /// The task frame the selection and the wrench refer to, in R.
    pub task_frame_in_base: Isometry3<f64>,
    /// Compliant axes: x, y, z, rx, ry, rz of the task frame.
    pub selection: [bool; 6],
    /// Target wrench for the compliant axes, in the task frame (force the tool
    /// exerts on the environment).
    pub wrench_in_task: Wrench,
    /// Largest speeds along the compliant axes: linear m/s, angular rad/s.
    pub compliant_speed_limit: Twist,
}

/// What the gripper is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum GripperStatus {
    /// Not moving, not holding.
    Idle,
    /// Fingers moving.
    Moving,
    /// Holding a part at the grasp force.
    Holding,
    /// A grasp closed without meeting a part.
    NoPart,
    /// The device reported a fault.
    Fault,
}

/// The gripper's state as read back.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GripperState {
    /// When this was measured, s.
    pub stamp_s: f64,
    /// Opening between the fingers, m.
    pub width_m: f64,
    /// Finger speed, m/s (positive opening).
    pub speed_m_per_s: f64,
    /// Grip force the fingers exert, N (the device's own estimate).
    pub force_n: f64,
    /// What it is doing.
    pub status: GripperStatus,
}

/// One raw GelSight frame.
#[derive(Debug, Clone, PartialEq)]
pub struct TactileFrame {
    /// Increases by one a frame.
    pub seq: u64,
    /// When the gel was imaged, s on the rig's clock.
    pub captured_at_s: f64,
    /// When the frame reached the host (capture plus latency), s.
    pub delivered_at_s: f64,
    /// Image width, px.
    pub width: u32,
    /// Image height, px.
    pub height: u32,
    /// Pixels, RGB8, row-major, `width * height * 3` bytes. Shared, so frames are
    /// cheap to pass around.
    pub rgb: Arc<Vec<u8>>,
    /// What really touched the pad, where the backend knows it (the simulator).
    /// For tests and calibration only: perception never reads it.
    pub ground_truth: Option<TactileGroundTruth>,
}

/// The physical contact behind a frame, in the pad frame P.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct TactileGroundTruth {
    /// Whether anything touches the pad.
    pub contact: bool,
    /// Normal force on the pad, N.
    pub normal_force_n: f64,
    /// Tangential force on the pad, N, in P.
    pub shear_n: Vector2<f64>,
    /// Torque about the pad normal, N m, positive counter-clockwise on screen.
    pub torque_nm: f64,
    /// Centre of the contact in P, m.
    pub contact_center_m: Vector2<f64>,
    /// Orientation of the contact's major axis, rad, from +x toward +y, in (-pi/2, pi/2].
    pub contact_angle_rad: f64,
    /// Contact area, m^2.
    pub contact_area_m2: f64,
}

/// What the tactile conditions of the primitives read: the contact on the pad
/// estimated from GelSight frames (or scripted in a test), in the pad frame P.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct TactileState {
    /// The capture time this state describes (interpolated between frames), s.
    pub stamp_s: f64,
    /// How old the data is at the time it was asked for, s.
    pub age_s: f64,
    /// Whether something (the cable) touches the pad.
    pub contact: bool,
    /// Normal (grip) force, N.
    pub normal_force_n: f64,
    /// Shear force the contact exerts on the gel, N, in P.
    pub shear_n: Vector2<f64>,
    /// In-plane torque, N m, positive counter-clockwise on screen.
    pub torque_nm: f64,
    /// Rate of change of the normal force, N/s.
    pub normal_force_rate_n_per_s: f64,
    /// Rate of change of the shear force's magnitude, N/s.
    pub shear_rate_n_per_s: f64,
    /// Rate of change of the torque, N m/s.
    pub torque_rate_nm_per_s: f64,
    /// Contact centre in P, m (the cable's offset in the pad).
    pub contact_center_m: Vector2<f64>,
    /// Contact major-axis angle, rad, from +x toward +y, in (-pi/2, pi/2] (the
    /// cable's orientation in the pad).
    pub contact_angle_rad: f64,
    /// Contact area, m^2.
    pub contact_area_m2: f64,
    /// Markers matched to the reference grid in the newest frame.
    pub markers_tracked: u32,
}

/// A coloured point cloud as the camera delivers it.
#[derive(Debug, Clone, PartialEq)]
pub struct PointCloud {
    /// When it was captured, s.
    pub stamp_s: f64,
    /// Points in the camera frame C, m.
    pub points_in_camera_m: Vec<Point3<f32>>,
    /// sRGB colour of each point, same order.
    pub colours: Vec<[u8; 3]>,
    /// The camera frame in the board frame, as calibrated for this capture (not
    /// the nominal mount).
    pub board_from_camera: Isometry3<f64>,
}
