//! GelSight frames on the spec's schedule: 60 Hz, each delivered 75 ms late.

use std::collections::VecDeque;
use std::sync::Arc;

use cablebt_core::spec::tactile as spec;
use cablebt_hw::{TactileFrame, TactileGroundTruth};

use super::GelSight;
use crate::snapshot::PadContact;

/// Frames at the spec's rate, each delivered the spec's latency after capture.
///
/// The physics calls [`GelSightStream::capture_if_due`] after each step with the
/// step's time and pad contact; the sensor device calls
/// [`GelSightStream::latest_frame`] with the rig's time.
///
/// The stream keeps the ground truth behind each frame for the oracle
/// ([`GelSightStream::latest_ground_truth`]); the frames themselves carry it
/// only after [`GelSightStream::set_frames_carry_ground_truth`] (never by
/// default: perception must not see it).
#[derive(Debug, Clone)]
pub struct GelSightStream {
    gelsight: GelSight,
    next_capture_s: f64,
    next_seq: u64,
    in_flight: VecDeque<(TactileFrame, TactileGroundTruth)>,
    latest: Option<(TactileFrame, TactileGroundTruth)>,
    frames_carry_ground_truth: bool,
}

impl GelSightStream {
    /// A stream from a sensor seeded with `seed`, whose first capture is due at
    /// `start_s`.
    pub fn new(seed: u64, start_s: f64) -> GelSightStream {
        GelSightStream {
            gelsight: GelSight::new(seed),
            next_capture_s: start_s,
            next_seq: 0,
            in_flight: VecDeque::new(),
            latest: None,
            frames_carry_ground_truth: false,
        }
    }

    /// The sensor behind the stream.
    pub fn gelsight(&self) -> &GelSight {
        &self.gelsight
    }

    /// Whether delivered frames carry the ground truth (the oracle's choice;
    /// off by default).
    pub fn set_frames_carry_ground_truth(&mut self, carry: bool) {
        self.frames_carry_ground_truth = carry;
    }

    /// When the next frame is due to be captured, s.
    pub fn next_capture_s(&self) -> f64 {
        self.next_capture_s
    }

    /// Captures a frame of `contact` if one is due at `now_s` (stamped `now_s`);
    /// returns whether it did. Frames are due on the spec's 60 Hz ticks; a step
    /// that spans several ticks captures one frame.
    pub fn capture_if_due(&mut self, now_s: f64, contact: &PadContact) -> bool {
        if now_s < self.next_capture_s {
            return false;
        }
        let period_s = 1.0 / spec::FRAME_RATE_HZ;
        let (rgb, truth) = self.gelsight.render(contact, now_s);
        self.in_flight.push_back((
            TactileFrame {
                seq: self.next_seq,
                captured_at_s: now_s,
                delivered_at_s: now_s + spec::LATENCY_S,
                width: spec::WIDTH_PX,
                height: spec::HEIGHT_PX,
                rgb: Arc::new(rgb),
                ground_truth: None,
            },
            truth,
        ));
        self.next_seq += 1;
        while self.next_capture_s <= now_s {
            self.next_capture_s += period_s;
        }
        true
    }

    /// Lets the next due capture pass without a frame (a sensor not imaging).
    pub fn skip_capture(&mut self) {
        self.next_capture_s += 1.0 / spec::FRAME_RATE_HZ;
    }

    fn deliver(&mut self, now_s: f64) {
        while self
            .in_flight
            .front()
            .is_some_and(|(frame, _)| frame.delivered_at_s <= now_s)
        {
            self.latest = self.in_flight.pop_front();
        }
    }

    /// The newest frame delivered by `now_s`, or `None` before the first.
    pub fn latest_frame(&mut self, now_s: f64) -> Option<TactileFrame> {
        self.deliver(now_s);
        let carry = self.frames_carry_ground_truth;
        self.latest.as_ref().map(|(frame, truth)| {
            let mut frame = frame.clone();
            if carry {
                frame.ground_truth = Some(*truth);
            }
            frame
        })
    }

    /// The newest frame delivered by `now_s` (as [`GelSightStream::latest_frame`]
    /// returns it) and the ground truth behind it: for the oracle only.
    pub fn latest_ground_truth(
        &mut self,
        now_s: f64,
    ) -> Option<(TactileFrame, TactileGroundTruth)> {
        let frame = self.latest_frame(now_s)?;
        let truth = self.latest.as_ref().map(|(_, truth)| *truth)?;
        Some((frame, truth))
    }
}
