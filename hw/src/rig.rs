//! A rig: one backend for each device, shared by the control loop and the server.

use std::sync::Arc;

use crate::{Arm, Camera, Clock, Gripper, TactileSensor, TactileStateSource};

/// One of each device, as the control loop and the skills use them.
///
/// `tactile` gives raw frames (for recording and inspection); `touch` is the
/// perception on top of them that the tactile conditions read.
#[derive(Clone)]
pub struct Rig {
    /// The arm.
    pub arm: Arc<dyn Arm>,
    /// The gripper.
    pub gripper: Arc<dyn Gripper>,
    /// Raw tactile frames.
    pub tactile: Arc<dyn TactileSensor>,
    /// The tactile state the conditions read.
    pub touch: Arc<dyn TactileStateSource>,
    /// The overhead camera.
    pub camera: Arc<dyn Camera>,
    /// The rig's time.
    pub clock: Arc<dyn Clock>,
}

impl std::fmt::Debug for Rig {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Rig").finish_non_exhaustive()
    }
}
