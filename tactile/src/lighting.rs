//! The lighting's slow drift: each light's brightness relative to the
//! reference frame's, tracked on the gel the contact and markers leave bare.
//!
//! The spec lets each light drift by up to 5 % over a trial, and the reference
//! frame is taken once. Against an unchanged reference a 5 % brighter gel
//! differs by about 7.5 grey levels everywhere, which moves the imprint's
//! sub-pixel edge and with it the area (0.2 N at 20 N), and eats half the
//! contact threshold's margin over the pixel noise. So every frame, on a
//! sparse grid of gel pixels away from the markers' rest positions, the
//! pixels that look like bare gel (each channel within [`INLIER_GREY`] of the
//! gel at the current gain: not an imprint, not a marker moved over them)
//! give each channel's gain as the ratio of their sums; the gain follows it
//! by at most [`MAX_STEP`] a frame (the spec's drift takes tens of seconds,
//! so one odd frame cannot pull it away), and the segmentation's gel is
//! rescaled when the gain has moved by [`REFRESH_STEP`].

/// Grid step of the sample pixels, px.
const SAMPLE_STEP_PX: usize = 8;
/// A sample pixel this close to a marker pixel of the reference is left out,
/// px (the dots' soft rims; a dot moved over a sample under load is far
/// darker than the gel and fails the inlier test).
pub(crate) const MARKER_CLEARANCE_PX: i32 = 3;
/// A channel within this of the gel at the current gain is bare gel, grey
/// levels (about 3 sigma of the spec's pixel noise; an imprint brightens the
/// gel by tens of levels).
const INLIER_GREY: f64 = 10.0;
/// Largest change of a gain in one frame.
const MAX_STEP: f64 = 0.002;
/// The gel is rescaled when a gain has moved this far from the one applied.
pub(crate) const REFRESH_STEP: f64 = 0.002;
/// Fewest bare sample pixels that update the gain (the contact may cover most
/// of the pad).
const MIN_SAMPLES: usize = 100;

/// Each light's gain relative to the reference, tracked frame by frame.
#[derive(Debug, Clone)]
pub(crate) struct LightingTracker {
    /// Sample pixels (indices into the frame's pixels) and the reference gel's
    /// colour at each.
    samples: Vec<(u32, [u8; 3])>,
    gain: [f64; 3],
}

impl LightingTracker {
    /// Samples the reference frame `reference_rgb` on a grid, where
    /// `near_marker` (one byte a pixel) is 0. (Its own pixels, not the gel
    /// with the markers closed over: the closing's maximum filter lifts the
    /// gel by the reference's residual noise, about 1 %.)
    pub(crate) fn new(reference_rgb: &[u8], near_marker: &[u8], width: usize) -> LightingTracker {
        let height = near_marker.len() / width.max(1);
        let mut samples = Vec::new();
        for row in (SAMPLE_STEP_PX / 2..height).step_by(SAMPLE_STEP_PX) {
            for col in (SAMPLE_STEP_PX / 2..width).step_by(SAMPLE_STEP_PX) {
                let i = row * width + col;
                if near_marker[i] == 0 && 3 * i + 2 < reference_rgb.len() {
                    samples.push((
                        i as u32,
                        [
                            reference_rgb[3 * i],
                            reference_rgb[3 * i + 1],
                            reference_rgb[3 * i + 2],
                        ],
                    ));
                }
            }
        }
        LightingTracker {
            samples,
            gain: [1.0; 3],
        }
    }

    /// Each light's gain relative to the reference, as last tracked.
    pub(crate) fn gain(&self) -> [f64; 3] {
        self.gain
    }

    /// Tracks the gain on frame `rgb` (RGB8, the reference's size).
    pub(crate) fn update(&mut self, rgb: &[u8]) {
        let (mut frame_sum, mut gel_sum, mut n) = ([0.0f64; 3], [0.0f64; 3], 0usize);
        for &(i, gel) in &self.samples {
            let base = 3 * i as usize;
            let Some(pixel) = rgb.get(base..base + 3) else {
                continue;
            };
            let bare = (0..3).all(|c| {
                (f64::from(pixel[c]) - f64::from(gel[c]) * self.gain[c]).abs() <= INLIER_GREY
            });
            if bare {
                for c in 0..3 {
                    frame_sum[c] += f64::from(pixel[c]);
                    gel_sum[c] += f64::from(gel[c]);
                }
                n += 1;
            }
        }
        if n < MIN_SAMPLES {
            return;
        }
        for c in 0..3 {
            if gel_sum[c] > 0.0 {
                let measured = frame_sum[c] / gel_sum[c];
                self.gain[c] += (measured - self.gain[c]).clamp(-MAX_STEP, MAX_STEP);
            }
        }
    }
}
