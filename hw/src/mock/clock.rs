//! The mock's one time, shared by every mock device.

use std::sync::{Arc, Weak};

use parking_lot::Mutex;

use crate::{Clock, Device, HwError};

use super::FailQueue;

/// A mock device that moves its state on when time passes (the gripper finishes
/// its operations).
pub(crate) trait Advance: Send + Sync {
    /// Time has reached `now_s`.
    fn advance(&self, now_s: f64);
}

/// Mock time: starts at 0 and moves only when [`Clock::advance_to`] is called.
///
/// Every mock device reads its time here; nothing in the mock reads the wall
/// clock. Advancing tells the devices that registered (the gripper), so running
/// operations finish without anyone polling the device.
pub struct MockClock {
    now_s: Mutex<f64>,
    listeners: Mutex<Vec<Weak<dyn Advance>>>,
    fails: FailQueue<()>,
}

impl std::fmt::Debug for MockClock {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MockClock")
            .field("now_s", &*self.now_s.lock())
            .finish_non_exhaustive()
    }
}

impl MockClock {
    /// A clock at time 0.
    pub fn new() -> Arc<MockClock> {
        Arc::new(MockClock {
            now_s: Mutex::new(0.0),
            listeners: Mutex::new(Vec::new()),
            fails: FailQueue::default(),
        })
    }

    /// Moves time on by `dt_s` (a shorthand for `advance_to(now + dt)`).
    pub fn advance_by(&self, dt_s: f64) -> Result<(), HwError> {
        self.advance_to(self.now_s() + dt_s)
    }

    /// The next [`Clock::advance_to`] fails with `error` and time stays put.
    pub fn fail_next(&self, error: HwError) {
        self.fails.push((), error);
    }

    pub(crate) fn listen(&self, device: Weak<dyn Advance>) {
        self.listeners.lock().push(device);
    }
}

impl Clock for MockClock {
    fn now_s(&self) -> f64 {
        *self.now_s.lock()
    }

    /// Moves time to `t_s` at once; a time in the past leaves it unchanged (the
    /// clock is monotonic). A non-finite `t_s` is refused.
    fn advance_to(&self, t_s: f64) -> Result<(), HwError> {
        self.fails.take(())?;
        if !t_s.is_finite() {
            return Err(HwError::InvalidArgument {
                device: Device::Clock,
                field: "t_s",
                value: t_s,
                detail: "time must be finite".into(),
            });
        }
        let now_s = {
            let mut now = self.now_s.lock();
            *now = now.max(t_s);
            *now
        };
        let listeners: Vec<_> = {
            let mut listeners = self.listeners.lock();
            listeners.retain(|l| l.strong_count() > 0);
            listeners.iter().filter_map(Weak::upgrade).collect()
        };
        for device in listeners {
            device.advance(now_s);
        }
        Ok(())
    }
}
