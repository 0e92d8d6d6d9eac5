//! A rig that counts the time spent inside device calls, so a benchmark can
//! tell a tree's own cost from the devices'.
//!
//! [`timed_rig`] wraps every device of a rig; each call through the wrapper adds
//! its wall-clock duration to one shared [`DeviceTime`]. The control loop's
//! [`Clock::advance_to`] is counted too (it is the physics, or the sleep, between
//! ticks), so a caller that times a tick reads the counter before and after it.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use nalgebra::Isometry3;

use crate::{
    Arm, ArmState, Camera, Clock, ForceModeCommand, Gripper, GripperState, HwError, Operation,
    PointCloud, Rig, TactileFrame, TactileSensor, TactileState, TactileStateSource,
};

/// Time spent inside device calls, shared by every device of a timed rig.
#[derive(Debug, Default)]
pub struct DeviceTime {
    nanos: AtomicU64,
    calls: AtomicU64,
}

impl DeviceTime {
    /// Nanoseconds spent inside device calls so far.
    pub fn nanos(&self) -> u64 {
        self.nanos.load(Ordering::Relaxed)
    }

    /// Device calls so far.
    pub fn calls(&self) -> u64 {
        self.calls.load(Ordering::Relaxed)
    }

    fn time<T>(&self, call: impl FnOnce() -> T) -> T {
        let started = Instant::now();
        let out = call();
        let nanos = u64::try_from(started.elapsed().as_nanos()).unwrap_or(u64::MAX);
        self.nanos.fetch_add(nanos, Ordering::Relaxed);
        self.calls.fetch_add(1, Ordering::Relaxed);
        out
    }
}

struct Timed<D: ?Sized> {
    inner: Arc<D>,
    time: Arc<DeviceTime>,
}

impl<D: ?Sized> Timed<D> {
    fn wrap(inner: Arc<D>, time: &Arc<DeviceTime>) -> Arc<Self> {
        Arc::new(Timed {
            inner,
            time: time.clone(),
        })
    }
}

impl Arm for Timed<dyn Arm> {
    fn state(&self) -> Result<ArmState, HwError> {
        self.time.time(|| self.inner.state())
    }
    fn stream_pose(&self, tcp_in_base: &Isometry3<f64>) -> Result<(), HwError> {
        self.time.time(|| self.inner.stream_pose(tcp_in_base))
    }
    fn set_force_mode(&self, command: &ForceModeCommand) -> Result<(), HwError> {
        self.time.time(|| self.inner.set_force_mode(command))
    }
    fn end_force_mode(&self) -> Result<(), HwError> {
        self.time.time(|| self.inner.end_force_mode())
    }
    fn stop(&self) -> Result<(), HwError> {
        self.time.time(|| self.inner.stop())
    }
    fn reset_protective_stop(&self) -> Result<(), HwError> {
        self.time.time(|| self.inner.reset_protective_stop())
    }
}

impl Gripper for Timed<dyn Gripper> {
    fn state(&self) -> Result<GripperState, HwError> {
        self.time.time(|| self.inner.state())
    }
    fn move_to(&self, width_m: f64, speed_m_per_s: f64) -> Result<Operation, HwError> {
        self.time
            .time(|| self.inner.move_to(width_m, speed_m_per_s))
    }
    fn grasp(&self, force_n: f64, speed_m_per_s: f64) -> Result<Operation, HwError> {
        self.time.time(|| self.inner.grasp(force_n, speed_m_per_s))
    }
    fn release(&self, width_m: f64, speed_m_per_s: f64) -> Result<Operation, HwError> {
        self.time
            .time(|| self.inner.release(width_m, speed_m_per_s))
    }
    fn stop(&self) -> Result<(), HwError> {
        self.time.time(|| self.inner.stop())
    }
}

impl TactileSensor for Timed<dyn TactileSensor> {
    fn latest_frame(&self) -> Result<Option<TactileFrame>, HwError> {
        self.time.time(|| self.inner.latest_frame())
    }
}

impl TactileStateSource for Timed<dyn TactileStateSource> {
    fn tactile_state(&self, now_s: f64) -> Result<TactileState, HwError> {
        self.time.time(|| self.inner.tactile_state(now_s))
    }
}

impl Camera for Timed<dyn Camera> {
    fn capture(&self) -> Result<PointCloud, HwError> {
        self.time.time(|| self.inner.capture())
    }
}

impl Clock for Timed<dyn Clock> {
    fn now_s(&self) -> f64 {
        self.time.time(|| self.inner.now_s())
    }
    fn advance_to(&self, t_s: f64) -> Result<(), HwError> {
        self.time.time(|| self.inner.advance_to(t_s))
    }
}

/// `rig` with every device call timed into the returned [`DeviceTime`].
pub fn timed_rig(rig: Rig) -> (Rig, Arc<DeviceTime>) {
    let time = Arc::new(DeviceTime::default());
    let timed = Rig {
        arm: Timed::wrap(rig.arm, &time),
        gripper: Timed::wrap(rig.gripper, &time),
        tactile: Timed::wrap(rig.tactile, &time),
        touch: Timed::wrap(rig.touch, &time),
        camera: Timed::wrap(rig.camera, &time),
        clock: Timed::wrap(rig.clock, &time),
    };
    (timed, time)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mock::MockRig;

    #[test]
    fn every_device_call_is_counted() {
        let (rig, time) = timed_rig(MockRig::new().rig());
        assert_eq!(time.calls(), 0);
        rig.arm.state().ok();
        rig.gripper.state().ok();
        rig.tactile.latest_frame().ok();
        rig.touch.tactile_state(0.0).ok();
        let _ = rig.clock.now_s();
        rig.clock.advance_to(0.01).ok();
        assert_eq!(time.calls(), 6);
        assert!(time.nanos() > 0);
    }
}
