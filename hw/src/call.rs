//! Names for the device calls, so a mock or a fault can be told which call to fail.

use serde::{Deserialize, Serialize};

use crate::Device;

/// A call of the [`crate::Arm`] trait.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ArmCall {
    /// [`crate::Arm::state`].
    State,
    /// [`crate::Arm::stream_pose`].
    StreamPose,
    /// [`crate::Arm::set_force_mode`].
    SetForceMode,
    /// [`crate::Arm::end_force_mode`].
    EndForceMode,
    /// [`crate::Arm::stop`].
    Stop,
    /// [`crate::Arm::reset_protective_stop`].
    ResetProtectiveStop,
}

/// A call of the [`crate::Gripper`] trait.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GripperCall {
    /// [`crate::Gripper::state`].
    State,
    /// [`crate::Gripper::move_to`].
    MoveTo,
    /// [`crate::Gripper::grasp`].
    Grasp,
    /// [`crate::Gripper::release`].
    Release,
    /// [`crate::Gripper::stop`].
    Stop,
}

/// Any device call. In a config file: `{ "arm": "stream_pose" }`, `"camera_capture"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Call {
    /// An arm call.
    Arm(ArmCall),
    /// A gripper call.
    Gripper(GripperCall),
    /// [`crate::TactileSensor::latest_frame`].
    TactileLatestFrame,
    /// [`crate::TactileStateSource::tactile_state`].
    TouchTactileState,
    /// [`crate::Camera::capture`].
    CameraCapture,
    /// [`crate::Clock::advance_to`] (`now_s` cannot fail).
    ClockAdvanceTo,
}

impl Call {
    /// The device the call goes to.
    pub fn device(&self) -> Device {
        match self {
            Call::Arm(_) => Device::Arm,
            Call::Gripper(_) => Device::Gripper,
            Call::TactileLatestFrame | Call::TouchTactileState => Device::Tactile,
            Call::CameraCapture => Device::Camera,
            Call::ClockAdvanceTo => Device::Clock,
        }
    }
}

impl ArmCall {
    /// Whether the call commands motion (and so is refused in a protective stop).
    pub fn is_motion(&self) -> bool {
        matches!(
            self,
            ArmCall::StreamPose | ArmCall::SetForceMode | ArmCall::EndForceMode
        )
    }
}
