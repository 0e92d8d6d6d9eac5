//! The simulator's record of a run for the referee: light snapshots of the
//! physical state at [`spec::referee::HISTORY_INTERVAL_S`] of simulated time.
//!
//! Each sample is a [`WorldSnapshot`] as the physics reports it (cable
//! centreline, plug shell frame, TCP, opening, grasp arc length, protective
//! stop, time) without the pad contact, which the referee never reads. It
//! comes from the physical state only, never from what a controller says.
//!
//! Memory stays bounded: at most [`spec::referee::HISTORY_CAPACITY`] samples;
//! when full, the older half is thinned to every second sample, so the recent
//! half stays at the full rate and the oldest samples grow sparser (after a
//! run of `n` capacities the oldest are `2^n` intervals apart).

use cablebt_core::spec;

use crate::physics::world::World;
use crate::snapshot::WorldSnapshot;

/// The recorded history of one run, in time order.
#[derive(Debug, Clone, PartialEq)]
pub struct History {
    samples: Vec<WorldSnapshot>,
    interval_s: f64,
    capacity: usize,
    next_due_s: f64,
    thinned: usize,
}

impl Default for History {
    fn default() -> Self {
        History::new(
            spec::referee::HISTORY_INTERVAL_S,
            spec::referee::HISTORY_CAPACITY,
        )
    }
}

impl History {
    /// An empty history sampling every `interval_s` of simulated time and
    /// keeping at most `capacity` samples (at least 4).
    pub fn new(interval_s: f64, capacity: usize) -> History {
        History {
            samples: Vec::new(),
            interval_s,
            capacity: capacity.max(4),
            next_due_s: f64::NEG_INFINITY,
            thinned: 0,
        }
    }

    /// Records the world's state if a sample is due at its time (the first
    /// call always records). Returns whether it recorded.
    pub fn record_if_due(&mut self, world: &World) -> bool {
        // A thousandth of a step's slack, so a sample due on the step grid is
        // not put off by rounding.
        if world.time_s < self.next_due_s - 1e-3 * world.config.dt_s {
            return false;
        }
        self.record(world.snapshot());
        true
    }

    /// Records `snapshot` (its pad contact dropped), thinning the older half
    /// when full. A snapshot earlier than the last recorded one is ignored.
    pub fn record(&mut self, mut snapshot: WorldSnapshot) {
        if self
            .samples
            .last()
            .is_some_and(|s| snapshot.time_s < s.time_s)
        {
            return;
        }
        snapshot.pad_contact.points.clear();
        self.next_due_s = snapshot.time_s + self.interval_s;
        if self.samples.len() >= self.capacity {
            self.thin();
        }
        self.samples.push(snapshot);
    }

    /// Keeps every second sample of the older half.
    fn thin(&mut self) {
        let half = self.samples.len() / 2;
        let mut k = 0;
        self.samples.retain(|_| {
            let keep = k >= half || k % 2 == 0;
            k += 1;
            keep
        });
        self.thinned += 1;
    }

    /// Every sample, in time order.
    pub fn samples(&self) -> &[WorldSnapshot] {
        &self.samples
    }

    /// The last sample at or before `t_s`.
    pub fn at_or_before(&self, t_s: f64) -> Option<&WorldSnapshot> {
        let k = self.samples.partition_point(|s| s.time_s <= t_s);
        k.checked_sub(1).map(|k| &self.samples[k])
    }

    /// The samples after `t_s`, in time order.
    pub fn after(&self, t_s: f64) -> &[WorldSnapshot] {
        let k = self.samples.partition_point(|s| s.time_s <= t_s);
        &self.samples[k..]
    }

    /// The samples from `t0_s` to `t1_s`, both included.
    pub fn between(&self, t0_s: f64, t1_s: f64) -> &[WorldSnapshot] {
        let a = self.samples.partition_point(|s| s.time_s < t0_s);
        let b = self.samples.partition_point(|s| s.time_s <= t1_s);
        &self.samples[a..b.max(a)]
    }

    /// Number of samples held.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// Whether nothing has been recorded.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// The sampling interval, s.
    pub fn interval_s(&self) -> f64 {
        self.interval_s
    }

    /// How many times the older half was thinned.
    pub fn thinned(&self) -> usize {
        self.thinned
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Isometry3;

    fn at(t: f64) -> WorldSnapshot {
        WorldSnapshot {
            time_s: t,
            cable_centreline_in_board_m: Vec::new(),
            plug_shell_in_board: Isometry3::identity(),
            tcp_in_board: Isometry3::identity(),
            gripper_width_m: 0.05,
            grasped_arc_length_m: None,
            pad_contact: Default::default(),
            protective_stop: false,
        }
    }

    #[test]
    fn thinning_keeps_the_recent_half_at_full_rate_and_memory_bounded() {
        let mut h = History::new(0.1, 100);
        for k in 0..1000 {
            h.record(at(0.1 * f64::from(k)));
        }
        let s = h.samples();
        let last_gap = s[s.len() - 1].time_s - s[s.len() - 2].time_s;
        let first_gap = s[1].time_s - s[0].time_s;
        println!(
            "1000 samples at 10 Hz into 100: {} kept, thinned {} times, oldest gap {first_gap:.2} s, newest {last_gap:.2} s",
            h.len(),
            h.thinned()
        );
        assert!(h.len() <= 100);
        assert!((last_gap - 0.1).abs() < 1e-9);
        assert!(first_gap > 0.1);
        assert!(s.windows(2).all(|w| w[0].time_s < w[1].time_s));
        assert_eq!(s[0].time_s, 0.0);
        assert!(
            h.samples()
                .last()
                .is_some_and(|x| (x.time_s - 99.9).abs() < 1e-9)
        );
        let mid = h.between(94.95, 96.05);
        assert_eq!(
            mid.len(),
            11,
            "{:?}",
            mid.iter().map(|x| x.time_s).collect::<Vec<_>>()
        );
        assert!(
            h.at_or_before(95.05)
                .is_some_and(|x| (x.time_s - 95.0).abs() < 1e-9)
        );
        assert_eq!(h.after(99.85).len(), 1);
    }
}
