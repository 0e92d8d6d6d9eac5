//! The one error type every device reports, with a kind that skills and the
//! server act on.

/// Which device an error came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Device {
    /// The arm (UR5e).
    Arm,
    /// The gripper (WSG-50).
    Gripper,
    /// The fingertip tactile sensor (GelSight) or its perception.
    Tactile,
    /// The overhead camera (Azure Kinect).
    Camera,
    /// The rig's clock.
    Clock,
}

impl std::fmt::Display for Device {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Device::Arm => "arm",
            Device::Gripper => "gripper",
            Device::Tactile => "tactile sensor",
            Device::Camera => "camera",
            Device::Clock => "clock",
        })
    }
}

/// A device error. Match on [`HwError::kind`] to decide what to do.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum HwError {
    /// The device did not answer, or answered nonsense.
    #[error("{device}: communication failed: {detail}")]
    Communication {
        /// The device.
        device: Device,
        /// What happened.
        detail: String,
    },
    /// The arm stopped itself (contact force over the limit, or a commanded stop
    /// that must be cleared); no motion until it is reset.
    #[error("{device}: protective stop: {reason}")]
    ProtectiveStop {
        /// The device.
        device: Device,
        /// Why it stopped.
        reason: String,
    },
    /// A commanded target lies outside the allowed volume or range.
    #[error("{device}: {axis} = {value} is outside the workspace (limit {limit})")]
    OutOfWorkspace {
        /// The device.
        device: Device,
        /// Which coordinate, e.g. `tcp_in_board.z` or `width_m`.
        axis: &'static str,
        /// The commanded value, SI units.
        value: f64,
        /// The limit it crossed, SI units.
        limit: f64,
    },
    /// A commanded motion is faster than allowed.
    #[error("{device}: {quantity} = {value} exceeds the speed limit {limit}")]
    SpeedLimit {
        /// The device.
        device: Device,
        /// Which speed, e.g. `tcp_linear_speed_m_per_s`.
        quantity: &'static str,
        /// The commanded value, SI units.
        value: f64,
        /// The limit, SI units.
        limit: f64,
    },
    /// The newest data is older than its consumer may use.
    #[error("{device}: data is {age_s:.3} s old (limit {limit_s:.3} s)")]
    StaleData {
        /// The device.
        device: Device,
        /// Age of the newest data, s.
        age_s: f64,
        /// Largest usable age, s.
        limit_s: f64,
    },
    /// An argument is out of its documented range (not a workspace matter).
    #[error("{device}: {field} = {value}: {detail}")]
    InvalidArgument {
        /// The device.
        device: Device,
        /// The argument's name.
        field: &'static str,
        /// Its value, SI units.
        value: f64,
        /// What is wrong.
        detail: String,
    },
    /// The device is not in a state to take the call (e.g. protective stop not
    /// cleared, an operation already running that cannot be preempted).
    #[error("{device}: not ready: {detail}")]
    NotReady {
        /// The device.
        device: Device,
        /// What is wrong.
        detail: String,
    },
}

/// What kind of error, for deciding Failure or retry in a tree and the gRPC code
/// at the server's edge.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub enum ErrorKind {
    /// See [`HwError::Communication`].
    Communication,
    /// See [`HwError::ProtectiveStop`].
    ProtectiveStop,
    /// See [`HwError::OutOfWorkspace`].
    OutOfWorkspace,
    /// See [`HwError::SpeedLimit`].
    SpeedLimit,
    /// See [`HwError::StaleData`].
    StaleData,
    /// See [`HwError::InvalidArgument`].
    InvalidArgument,
    /// See [`HwError::NotReady`].
    NotReady,
}

impl HwError {
    /// The error's kind.
    pub fn kind(&self) -> ErrorKind {
        match self {
            HwError::Communication { .. } => ErrorKind::Communication,
            HwError::ProtectiveStop { .. } => ErrorKind::ProtectiveStop,
            HwError::OutOfWorkspace { .. } => ErrorKind::OutOfWorkspace,
            HwError::SpeedLimit { .. } => ErrorKind::SpeedLimit,
            HwError::StaleData { .. } => ErrorKind::StaleData,
            HwError::InvalidArgument { .. } => ErrorKind::InvalidArgument,
            HwError::NotReady { .. } => ErrorKind::NotReady,
        }
    }

    /// The device the error came from.
    pub fn device(&self) -> Device {
        match self {
            HwError::Communication { device, .. }
            | HwError::ProtectiveStop { device, .. }
            | HwError::OutOfWorkspace { device, .. }
            | HwError::SpeedLimit { device, .. }
            | HwError::StaleData { device, .. }
            | HwError::InvalidArgument { device, .. }
            | HwError::NotReady { device, .. } => *device,
        }
    }

    /// Whether retrying the same call later may succeed (a passing fault), as
    /// opposed to one that needs a different command or a person.
    pub fn is_transient(&self) -> bool {
        matches!(self.kind(), ErrorKind::Communication | ErrorKind::StaleData)
    }
}
