//! The tactile samples the control loop puts in the event stream: the
//! perception's readout, with the gripper and the TCP, at a bounded rate of rig
//! time ([`SAMPLE_RATE_HZ`]), not every tick.

use cablebt_hw::Rig;

use crate::events::TactileSample;

/// Tactile samples a second of rig time in an execution's event log (a
/// 250 Hz loop emits one every 25th tick).
pub const SAMPLE_RATE_HZ: f64 = 10.0;

/// Tolerance on the schedule, s: a tick due at the sample time up to rounding
/// takes the sample.
const SCHEDULE_SLACK_S: f64 = 1e-9;

/// When the next sample is due, on a schedule of rig time.
#[derive(Debug)]
pub(crate) struct Sampler {
    period_s: f64,
    due_s: Option<f64>,
    /// Off for the rest of the execution (a read panicked).
    off: bool,
}

impl Sampler {
    /// A sampler at [`SAMPLE_RATE_HZ`]; the first tick takes a sample.
    pub(crate) fn new() -> Sampler {
        Sampler {
            period_s: 1.0 / SAMPLE_RATE_HZ,
            due_s: None,
            off: false,
        }
    }

    /// Whether a sample is due at `now_s`; if so, the schedule moves on (a late
    /// one starts it again from `now_s`, so samples never bunch up).
    pub(crate) fn due(&mut self, now_s: f64) -> bool {
        if self.off || self.due_s.is_some_and(|due| now_s + SCHEDULE_SLACK_S < due) {
            return false;
        }
        let next = self.due_s.unwrap_or(now_s) + self.period_s;
        // A late tick starts the schedule again from now.
        self.due_s = Some(if next + SCHEDULE_SLACK_S < now_s {
            now_s + self.period_s
        } else {
            next
        });
        true
    }

    /// Takes no more samples (a device read panicked: a driver bug that the
    /// tree meets on its own, without a sample's read repeating it).
    pub(crate) fn switch_off(&mut self) {
        self.off = true;
    }
}

/// Reads a sample from `rig` at `now_s`: none when the tactile state cannot be
/// read (stale, not started); the gripper and the arm where they can be.
pub(crate) fn read(rig: &Rig, now_s: f64) -> Option<TactileSample> {
    let tactile = rig.touch.tactile_state(now_s).ok()?;
    let gripper = rig.gripper.state().ok();
    let arm = rig.arm.state().ok();
    Some(TactileSample::of(&tactile, gripper.as_ref(), arm.as_ref()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_250_hz_loop_samples_every_25th_tick() {
        let mut sampler = Sampler::new();
        let period_s = 1.0 / 250.0;
        let taken: Vec<u64> = (1..=100_u64)
            .filter(|k| sampler.due(*k as f64 * period_s))
            .collect();
        println!("ticks sampled: {taken:?}");
        assert_eq!(taken, vec![1, 26, 51, 76]);
    }

    #[test]
    fn a_late_tick_restarts_the_schedule_and_a_switched_off_sampler_is_quiet() {
        let mut sampler = Sampler::new();
        assert!(sampler.due(0.0));
        assert!(!sampler.due(0.05));
        assert!(sampler.due(1.0));
        assert!(!sampler.due(1.05));
        assert!(sampler.due(1.1));
        sampler.switch_off();
        assert!(!sampler.due(5.0));
    }
}
