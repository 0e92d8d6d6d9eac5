//! The per-frame pipeline: contact, markers, field, forces.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use cablebt_core::spec::tactile as spec;
use cablebt_hw::TactileFrame;

use crate::TactileError;
use crate::calibration::{Calibration, ForceScales};
use crate::contact::{ContactEllipse, Segmenter};
use crate::field::{FieldFit, FieldParams, fit_field};
use crate::image::{check_size, pixel_to_pad_m};
use crate::markers::{MarkerDetector, MarkerTracker};

/// What one frame shows, in the pad frame P.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct TactileMeasurement {
    /// When the frame was captured, s (0 when processed without a stamp).
    pub captured_at_s: f64,
    /// The contact strip, or `None` without contact.
    pub contact: Option<ContactEllipse>,
    /// The fitted displacement field, or `None` without contact or with too
    /// few markers.
    pub field: Option<FieldFit>,
    /// Markers matched to the reference grid.
    pub markers_tracked: u32,
    /// Normal force, N (0 without contact).
    pub normal_force_n: f64,
    /// Shear the contact exerts on the gel, N, in P (0 without contact).
    pub shear_n: Vector2<f64>,
    /// In-plane torque about the contact centre, N m, positive counter-clockwise
    /// on screen (0 without contact).
    pub torque_nm: f64,
    /// Each light's brightness relative to the reference frame's, as tracked
    /// on the bare gel (red, green, blue).
    pub lighting_gain: [f64; 3],
}

/// Frames to tactile measurements, for one sensor's calibration.
///
/// A pure function of the frame, the calibration and the marker tracks, which
/// are its only state: feed it a sensor's frames in order. It never reads a
/// frame's ground truth.
pub struct TactilePipeline {
    segmenter: Segmenter,
    detector: MarkerDetector,
    tracker: MarkerTracker,
    field: FieldParams,
    scales: ForceScales,
    detections: Vec<Vector2<f64>>,
    rest_m: Vec<Vector2<f64>>,
    displacement_m: Vec<Vector2<f64>>,
}

impl TactilePipeline {
    /// A pipeline for the sensor `calibration` describes. Finds the reference's
    /// markers and matches them to the spec's grid.
    pub fn new(calibration: &Calibration) -> Result<TactilePipeline, TactileError> {
        let params = &calibration.params;
        let reference = calibration.reference.data();
        let mut segmenter = Segmenter::new(reference, params.segmentation)?;
        let mut detector = MarkerDetector::new(params.markers);
        segmenter.classify(reference)?;
        let mut detections = Vec::new();
        detector.detect(
            segmenter.marker_mask()?,
            segmenter.grey()?,
            segmenter.gel_grey()?,
            &mut detections,
        );
        let tracker = MarkerTracker::from_reference(&detections, params.markers);
        let found = tracker.rest_px().iter().filter(|p| p.is_some()).count();
        if found < tracker.rest_px().len() {
            tracing::warn!(found, "reference frame lacks some of the grid's markers");
        }
        Ok(TactilePipeline {
            segmenter,
            detector,
            tracker,
            field: params.field,
            scales: params.scales,
            detections,
            rest_m: Vec::new(),
            displacement_m: Vec::new(),
        })
    }

    /// The marker tracks.
    pub fn tracker(&self) -> &MarkerTracker {
        &self.tracker
    }

    /// Forgets the marker tracks (after a gap in the frames).
    pub fn reset(&mut self) {
        self.tracker.reset();
    }

    /// Processes a frame from the sensor, stamped with its capture time.
    pub fn process_frame(
        &mut self,
        frame: &TactileFrame,
    ) -> Result<TactileMeasurement, TactileError> {
        let mut measurement = self.process(frame.width, frame.height, &frame.rgb)?;
        measurement.captured_at_s = frame.captured_at_s;
        Ok(measurement)
    }

    /// Processes one RGB8 frame of the sensor's size.
    pub fn process(
        &mut self,
        width: u32,
        height: u32,
        rgb: &[u8],
    ) -> Result<TactileMeasurement, TactileError> {
        check_size(width, height, rgb.len())?;
        self.segmenter.classify(rgb)?;
        let contact = self.segmenter.contact()?;
        self.detector.detect(
            self.segmenter.marker_mask()?,
            self.segmenter.grey()?,
            self.segmenter.gel_grey()?,
            &mut self.detections,
        );
        self.tracker.update(&self.detections);
        let mut measurement = TactileMeasurement {
            contact,
            markers_tracked: self.tracker.tracked() as u32,
            lighting_gain: self.segmenter.lighting_gain(),
            ..TactileMeasurement::default()
        };
        self.rest_m.clear();
        self.displacement_m.clear();
        for (rest, now) in self.tracker.rest_px().iter().zip(self.tracker.current_px()) {
            if let (Some(rest), Some(now)) = (rest, now) {
                self.rest_m.push(pixel_to_pad_m(rest));
                self.displacement_m.push((now - rest) * spec::M_PER_PX);
            }
        }
        let Some(contact) = contact else {
            return Ok(measurement);
        };
        measurement.field = fit_field(&self.rest_m, &self.displacement_m, &contact, &self.field);
        let (normal, shear, torque) = self.scales.forces(&contact, measurement.field.as_ref());
        measurement.normal_force_n = normal;
        measurement.shear_n = shear;
        measurement.torque_nm = torque;
        Ok(measurement)
    }

    /// The tracked markers' rest positions and displacements in the latest
    /// frame, m, in P (what the field fit used).
    pub fn displacements_m(&self) -> (&[Vector2<f64>], &[Vector2<f64>]) {
        (&self.rest_m, &self.displacement_m)
    }
}
