//! The scripted mock backend: a test says what the sensors report over time and
//! checks what was commanded.
//!
//! [`MockRig`] builds one mock of each device on one shared [`MockClock`]. Time
//! moves only when the clock is advanced; nothing reads the wall clock, so a test
//! runs the same every time.
//!
//! ```
//! use cablebt_hw::mock::{MockRig, Timeline};
//! use cablebt_hw::{ArmCall, Clock, TactileState};
//!
//! let mock = MockRig::new();
//! let touching = TactileState { contact: true, ..Default::default() };
//! mock.touch.script(Timeline::step().at(0.0, TactileState::default()).at(1.0, touching));
//! let rig = mock.rig();
//! assert!(!rig.touch.tactile_state(0.5).unwrap().contact);
//! rig.clock.advance_to(1.0).unwrap();
//! assert!(rig.touch.tactile_state(1.0).unwrap().contact);
//! rig.arm.stream_pose(&MockRig::home_tcp_in_base()).unwrap();
//! mock.arm.assert_sequence(&[ArmCall::StreamPose]);
//! ```

mod arm;
mod clock;
mod gripper;
mod sensors;
mod timeline;

use std::sync::Arc;

use cablebt_core::{frames, spec};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use parking_lot::Mutex;

pub use arm::{ArmCommand, MockArm, TimedArmCommand, Tracking, WrenchFn};
pub(crate) use clock::Advance;
pub use clock::MockClock;
pub use gripper::{GripperCommand, MockGripper, TimedGripperCommand};
pub use sensors::{FrameFn, FrameImage, MockCamera, MockTactileSensor, MockTouch, TouchFn};
pub use timeline::{Interpolate, Interpolation, Timeline};

use crate::{GripperStatus, HwError, Rig, TactileState};

/// Injected failures waiting for their call.
pub(crate) struct FailQueue<C> {
    queue: Mutex<Vec<(C, HwError)>>,
}

impl<C> Default for FailQueue<C> {
    fn default() -> Self {
        FailQueue {
            queue: Mutex::new(Vec::new()),
        }
    }
}

impl<C: PartialEq> FailQueue<C> {
    /// The next call `call` fails with `error` (after earlier ones queued for it).
    pub(crate) fn push(&self, call: C, error: HwError) {
        self.queue.lock().push((call, error));
    }

    /// Takes the oldest failure queued for `call`, as an `Err`.
    pub(crate) fn take(&self, call: C) -> Result<(), HwError> {
        let mut queue = self.queue.lock();
        match queue.iter().position(|(c, _)| *c == call) {
            Some(i) => Err(queue.remove(i).1),
            None => Ok(()),
        }
    }
}

/// Panics unless `calls`, with runs of equal calls collapsed, equal `expected`.
#[track_caller]
fn assert_calls<C: PartialEq + std::fmt::Debug + Copy>(device: &str, calls: &[C], expected: &[C]) {
    let mut collapsed: Vec<C> = Vec::new();
    for call in calls {
        if collapsed.last() != Some(call) {
            collapsed.push(*call);
        }
    }
    assert_eq!(
        collapsed, expected,
        "{device}: the commanded calls (runs collapsed) differ from the expected ones"
    );
}

/// One mock of each device, sharing one [`MockClock`].
///
/// The fields are the concrete mocks, for scripting and checking; [`MockRig::rig`]
/// hands the same devices out as the trait objects a control loop uses.
#[derive(Debug, Clone)]
pub struct MockRig {
    /// The shared time.
    pub clock: Arc<MockClock>,
    /// The arm.
    pub arm: Arc<MockArm>,
    /// The gripper.
    pub gripper: Arc<MockGripper>,
    /// Raw tactile frames.
    pub tactile: Arc<MockTactileSensor>,
    /// The tactile state.
    pub touch: Arc<MockTouch>,
    /// The camera.
    pub camera: Arc<MockCamera>,
}

impl Default for MockRig {
    fn default() -> Self {
        Self::new()
    }
}

/// [`MockRig::cell_like`]'s tracking time constant, s (choice: a stiff servo).
pub const CELL_LIKE_TIME_CONSTANT_S: f64 = 0.01;

/// [`MockRig::cell_like`]'s tracking speed limits as a multiple of the spec's
/// primitive limits (choice: a UR5e can move faster than primitives may ask).
pub const CELL_LIKE_SPEED_FACTOR: f64 = 2.0;

impl MockRig {
    /// A quiet rig at time 0: the arm at [`MockRig::home_tcp_in_base`] tracking
    /// instantly with zero wrench, the gripper idle and fully open with no part,
    /// no contact on the pad, blank tactile frames, an empty point cloud.
    pub fn new() -> MockRig {
        let clock = MockClock::new();
        let arm = MockArm::new(clock.clone(), Self::home_tcp_in_base());
        let gripper = MockGripper::new(clock.clone(), spec::gripper::MAX_WIDTH_M);
        let touch = MockTouch::new(arm.clone(), gripper.clone());
        MockRig {
            tactile: MockTactileSensor::new(clock.clone()),
            camera: MockCamera::new(clock.clone()),
            clock,
            arm,
            gripper,
            touch,
        }
    }

    /// A rig that reacts to commands the way the cell does in its simplest
    /// respects, so a server can run whole trees against it. Exactly this, and
    /// nothing more (it is not a simulator: no cable, no contact with the board):
    /// - the arm tracks streamed targets with [`Tracking::FirstOrder`], time
    ///   constant [`CELL_LIKE_TIME_CONSTANT_S`], no faster than
    ///   [`CELL_LIKE_SPEED_FACTOR`] times the spec's speed limits; the wrench is zero;
    /// - a grasp meets the cable at its diameter ([`spec::cable::DIAMETER_M`]) and
    ///   holds it, from any width above that;
    /// - while the gripper holds, the pad reports contact with normal force equal
    ///   to the gripper's force, the cable straight across the pad's centre (angle
    ///   0, no shear, no torque, area = diameter x pad width); otherwise no contact.
    ///   All markers are tracked and the data is fresh (age 0).
    pub fn cell_like() -> MockRig {
        let mock = MockRig::new();
        let factor = CELL_LIKE_SPEED_FACTOR;
        mock.arm.set_tracking(Tracking::FirstOrder {
            time_constant_s: CELL_LIKE_TIME_CONSTANT_S,
            max_linear_speed_m_per_s: factor * spec::arm::MAX_LINEAR_SPEED_M_PER_S,
            max_angular_speed_rad_per_s: factor * spec::arm::MAX_ANGULAR_SPEED_RAD_PER_S,
        });
        mock.gripper.set_part(Some(spec::cable::DIAMETER_M));
        let (cols, rows) = spec::tactile::MARKER_GRID;
        let pad_width_m = f64::from(spec::tactile::WIDTH_PX) * spec::tactile::M_PER_PX;
        mock.touch.script_fn(move |_, _, gripper| {
            let idle = TactileState {
                markers_tracked: cols * rows,
                ..TactileState::default()
            };
            if gripper.status == GripperStatus::Holding {
                TactileState {
                    contact: true,
                    normal_force_n: gripper.force_n,
                    contact_area_m2: spec::cable::DIAMETER_M * pad_width_m,
                    ..idle
                }
            } else {
                idle
            }
        });
        mock
    }

    /// The devices as the trait objects of a [`Rig`].
    pub fn rig(&self) -> Rig {
        Rig {
            arm: self.arm.clone(),
            gripper: self.gripper.clone(),
            tactile: self.tactile.clone(),
            touch: self.touch.clone(),
            camera: self.camera.clone(),
            clock: self.clock.clone(),
        }
    }

    /// Where the mock arm starts: the TCP 0.15 m above the board's centre, tool
    /// facing down (T's z along -B z, T's x along B x).
    pub fn home_tcp_in_base() -> Isometry3<f64> {
        let above_centre_in_board = Isometry3::from_parts(
            Translation3::new(
                spec::board::SIZE_X_M / 2.0,
                spec::board::SIZE_Y_M / 2.0,
                0.15,
            ),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
        );
        frames::base_from_board() * above_centre_in_board
    }
}

#[cfg(test)]
mod tests;
