//! The mock sensors: scripted tactile state, scripted tactile frames, a fixed
//! point cloud.

use std::sync::Arc;

use cablebt_core::{frames, spec};
use parking_lot::Mutex;

use crate::{
    ArmState, Camera, Clock, Device, GripperState, HwError, PointCloud, TactileFrame,
    TactileGroundTruth, TactileSensor, TactileState, TactileStateSource,
};

use super::{FailQueue, MockArm, MockClock, MockGripper, Timeline};

/// A scripted tactile state: the time asked for, the arm's and the gripper's state
/// at the current mock time, to the state perception would report.
pub type TouchFn = dyn Fn(f64, &ArmState, &GripperState) -> TactileState + Send + Sync;

/// A scripted [`TactileStateSource`].
///
/// # What it models
/// - The state is the script's value at the `now_s` asked for, either a
///   [`Timeline`] of keyframes or a function of time and the arm's and gripper's
///   states, so the sensor can react to commands ([`MockTouch::script_fn`]).
/// - The script's `age_s` is kept (0 unless it says otherwise) and `stamp_s` is set
///   to `now_s - age_s`. An age above [`spec::tactile::STALE_AFTER_S`] is refused
///   with [`HwError::StaleData`], so a script makes data stale by giving it an age.
/// - [`MockTouch::silent_during`] freezes the data: inside the window the state is
///   the script's value at the window's start, ageing as time goes on, and turns
///   stale 100 ms in.
pub struct MockTouch {
    arm: Arc<MockArm>,
    gripper: Arc<MockGripper>,
    script: Mutex<Arc<TouchFn>>,
    silent: Mutex<Vec<(f64, f64)>>,
    fails: FailQueue<()>,
}

impl std::fmt::Debug for MockTouch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MockTouch").finish_non_exhaustive()
    }
}

impl MockTouch {
    /// A touch source reading `arm` and `gripper`, reporting no contact.
    pub fn new(arm: Arc<MockArm>, gripper: Arc<MockGripper>) -> Arc<MockTouch> {
        Arc::new(MockTouch {
            arm,
            gripper,
            script: Mutex::new(Arc::new(|_, _, _| TactileState::default())),
            silent: Mutex::new(Vec::new()),
            fails: FailQueue::default(),
        })
    }

    /// Scripts the state as keyframes over time.
    pub fn script(&self, timeline: Timeline<TactileState>) {
        self.script_fn(move |t_s, _, _| timeline.value_at(t_s));
    }

    /// Scripts the state as a function of the time asked for and the arm's and
    /// gripper's states. The function may not call the touch source itself.
    pub fn script_fn(
        &self,
        script: impl Fn(f64, &ArmState, &GripperState) -> TactileState + Send + Sync + 'static,
    ) {
        *self.script.lock() = Arc::new(script);
    }

    /// No new data arrives for `from_s <= t < until_s`.
    pub fn silent_during(&self, from_s: f64, until_s: f64) {
        self.silent.lock().push((from_s, until_s));
    }

    /// The next call fails with `error`.
    pub fn fail_next(&self, error: HwError) {
        self.fails.push((), error);
    }
}

impl TactileStateSource for MockTouch {
    fn tactile_state(&self, now_s: f64) -> Result<TactileState, HwError> {
        self.fails.take(())?;
        let data_s = self
            .silent
            .lock()
            .iter()
            .filter(|(from, until)| (*from..*until).contains(&now_s))
            .map(|(from, _)| *from)
            .fold(now_s, f64::min);
        let arm = self.arm.snapshot();
        let gripper = self.gripper.snapshot();
        let script = self.script.lock().clone();
        let mut state = script(data_s, &arm, &gripper);
        state.age_s += now_s - data_s;
        state.stamp_s = now_s - state.age_s;
        if state.age_s > spec::tactile::STALE_AFTER_S {
            return Err(HwError::StaleData {
                device: Device::Tactile,
                age_s: state.age_s,
                limit_s: spec::tactile::STALE_AFTER_S,
            });
        }
        Ok(state)
    }
}

/// What a scripted frame shows.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameImage {
    /// Image width, px.
    pub width: u32,
    /// Image height, px.
    pub height: u32,
    /// RGB8 pixels, row-major.
    pub rgb: Arc<Vec<u8>>,
    /// The contact behind it, if the script knows it.
    pub ground_truth: Option<TactileGroundTruth>,
}

impl FrameImage {
    /// A uniform grey frame of the spec's size, no ground truth.
    pub fn blank() -> FrameImage {
        let (width, height) = (spec::tactile::WIDTH_PX, spec::tactile::HEIGHT_PX);
        FrameImage {
            width,
            height,
            rgb: Arc::new(vec![128; (width * height * 3) as usize]),
            ground_truth: None,
        }
    }
}

/// A scripted frame: frame number and capture time to what it shows.
pub type FrameFn = dyn Fn(u64, f64) -> FrameImage + Send + Sync;

/// A scripted [`TactileSensor`].
///
/// # What it models
/// - Frame `seq` (0, 1, 2, ...) is captured at `seq / rate_hz` and delivered
///   `latency_s` later (by default the spec's 60 Hz and 75 ms); `latest_frame`
///   returns the newest frame delivered by the current mock time.
/// - Its content comes from a script ([`MockTactileSensor::script_frames`]; a blank
///   grey frame by default).
pub struct MockTactileSensor {
    clock: Arc<MockClock>,
    timing: Mutex<(f64, f64)>,
    frames: Mutex<Arc<FrameFn>>,
    fails: FailQueue<()>,
}

impl std::fmt::Debug for MockTactileSensor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MockTactileSensor").finish_non_exhaustive()
    }
}

impl MockTactileSensor {
    /// A sensor at the spec's rate and latency, showing blank frames.
    pub fn new(clock: Arc<MockClock>) -> Arc<MockTactileSensor> {
        let blank = FrameImage::blank();
        Arc::new(MockTactileSensor {
            clock,
            timing: Mutex::new((spec::tactile::FRAME_RATE_HZ, spec::tactile::LATENCY_S)),
            frames: Mutex::new(Arc::new(move |_, _| blank.clone())),
            fails: FailQueue::default(),
        })
    }

    /// Sets the frame rate and the latency from capture to delivery.
    pub fn set_timing(&self, rate_hz: f64, latency_s: f64) {
        *self.timing.lock() = (rate_hz, latency_s);
    }

    /// Scripts what each frame shows, from its `seq` and capture time.
    pub fn script_frames(&self, frames: impl Fn(u64, f64) -> FrameImage + Send + Sync + 'static) {
        *self.frames.lock() = Arc::new(frames);
    }

    /// The next call fails with `error`.
    pub fn fail_next(&self, error: HwError) {
        self.fails.push((), error);
    }
}

impl TactileSensor for MockTactileSensor {
    fn latest_frame(&self) -> Result<Option<TactileFrame>, HwError> {
        self.fails.take(())?;
        let (rate_hz, latency_s) = *self.timing.lock();
        let captured_by_s = self.clock.now_s() - latency_s;
        if captured_by_s < 0.0 {
            return Ok(None);
        }
        // The small margin keeps a frame delivered exactly now from rounding away.
        let seq = (captured_by_s * rate_hz + 1e-9).floor() as u64;
        let captured_at_s = seq as f64 / rate_hz;
        let frames = self.frames.lock().clone();
        let image = frames(seq, captured_at_s);
        Ok(Some(TactileFrame {
            seq,
            captured_at_s,
            delivered_at_s: captured_at_s + latency_s,
            width: image.width,
            height: image.height,
            rgb: image.rgb,
            ground_truth: image.ground_truth,
        }))
    }
}

/// A scripted [`Camera`]: returns the cloud it was given, stamped with the mock
/// time of the capture, and records when it was asked.
pub struct MockCamera {
    clock: Arc<MockClock>,
    cloud: Mutex<PointCloud>,
    captures_s: Mutex<Vec<f64>>,
    fails: FailQueue<()>,
}

impl std::fmt::Debug for MockCamera {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MockCamera").finish_non_exhaustive()
    }
}

impl MockCamera {
    /// A camera at the nominal mount that sees nothing (an empty cloud).
    pub fn new(clock: Arc<MockClock>) -> Arc<MockCamera> {
        Arc::new(MockCamera {
            clock,
            cloud: Mutex::new(PointCloud {
                stamp_s: 0.0,
                points_in_camera_m: Vec::new(),
                colours: Vec::new(),
                board_from_camera: frames::board_from_camera_nominal(),
            }),
            captures_s: Mutex::new(Vec::new()),
            fails: FailQueue::default(),
        })
    }

    /// The cloud every capture from now on returns.
    pub fn set_cloud(&self, cloud: PointCloud) {
        *self.cloud.lock() = cloud;
    }

    /// Mock times of the successful captures so far.
    pub fn capture_times_s(&self) -> Vec<f64> {
        self.captures_s.lock().clone()
    }

    /// The next capture fails with `error`.
    pub fn fail_next(&self, error: HwError) {
        self.fails.push((), error);
    }
}

impl Camera for MockCamera {
    fn capture(&self) -> Result<PointCloud, HwError> {
        self.fails.take(())?;
        let now_s = self.clock.now_s();
        self.captures_s.lock().push(now_s);
        let mut cloud = self.cloud.lock().clone();
        cloud.stamp_s = now_s;
        Ok(cloud)
    }
}
