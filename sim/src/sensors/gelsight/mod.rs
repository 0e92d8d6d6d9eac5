//! GelSight synthesis: RGB frames of the gel pad from the contact on it.
//!
//! [`GelSight::render`] turns a [`PadContact`] (contact elements in the pad frame
//! P, each with a normal force, a traction and a footprint) into a 320 x 240 RGB8
//! frame and the [`TactileGroundTruth`] behind it. [`GelSightStream`] schedules
//! captures at the spec's 60 Hz and delivers each frame 75 ms after capture;
//! its frames carry the ground truth only when asked to (the oracle).
//!
//! # The model
//! - **Background**: a gel lit by three coloured lights (red from +x, green and
//!   blue from the two other sides, 120 degrees apart), so its colour drifts
//!   smoothly across the pad. Precomputed once.
//! - **Lighting drift** ([`noise::LightingDrift`]): each light's brightness is
//!   `1 + 0.05 (w sin(2 pi t / T1) + (1 - w) sin(2 pi t / T2))` with the sign,
//!   `w` and the periods (60 to 300 s) drawn per trial, so it stays within the
//!   spec's +-5 % and is 1 at the start. The lit gel, the imprint's colour and
//!   the markers' (a fraction of the gel's) follow it.
//! - **Imprint** ([`imprint`]): the union of the elements' footprints
//!   ([`PadElementShape`](crate::snapshot::PadElementShape)). A line element (a
//!   stretch of pressed cable) leaves a capsule along its stretch whose width
//!   grows linearly with its force per length, `w = k F / (2 h)` for a stretch
//!   `2 h` long (`k = imprint_area_per_newton_m2`, so the area is linear in force,
//!   as the spec says), up to twice the cable's diameter (the gel bulging round
//!   a deeply pressed cable; `spec::sim_model`): a cable pressed over 14 mm
//!   leaves a 14 mm strip, a short press a short blob. A patch element (a cell
//!   of a flat face) leaves its whole rectangle. A point element leaves a disc of
//!   area `k F`. Inside the union the gel brightens by `imprint_tint` in every
//!   channel, plus a shading term that follows the imprint's slope (a cylinder's
//!   profile across a line; a flat face leaves the gel flat) as seen by each
//!   coloured light; the shading sums to zero over the three channels. Edges are
//!   anti-aliased over one pixel.
//! - **Markers**: the 9 x 7 grid of the spec (2.0 mm pitch, 0.5 mm radius), black
//!   dots that darken the gel to `marker_darkness` of its colour. Each marker is
//!   displaced by the sum over the contact elements of two decaying point-load
//!   kernels, Boussinesq- and Cerruti-like:
//!   - normal load `F_i` pushes markers radially away from the element,
//!     `u = k_n F_i * 2 c_n d / (|d|^2 + c_n^2)` (peak `k_n F_i` at `|d| = c_n`);
//!   - traction `T_i` drags them along it, `u = k_s T_i * c_s / sqrt(|d|^2 + c_s^2)`.
//!
//!   A torque is carried by tractions that turn about the contact centre, so the
//!   sum of the shear kernels turns the grid (curl) with the torque's sign.
//!   Each marker then gets the spec's jitter (sigma 0.3 px per axis) from its
//!   own stream.
//! - **Noise** ([`noise`]): the spec's pixel noise (sigma 3 grey levels), fresh
//!   each frame: every row of every frame adds two windows, at offsets drawn
//!   afresh for that row, of two independent precomputed Gaussian tables
//!   (each of variance 4.5 after rounding, clipped at 4 sigma). So no frame's
//!   noise is a copy or a shift of another's, and a frame costs 480 draws.
//!
//! Everything random comes from the seed given to [`GelSight::new`], each kind
//! (pixel noise, jitter, lighting) from its own stream (`scenario::stream`).
//!
//! # Ground truth
//! Computed from the elements alone: `contact` when the total normal force is
//! positive; `normal_force_n` the sum of normal forces; `shear_n` the sum of
//! tractions; `contact_center_m` the normal-force-weighted centroid;
//! `torque_nm` the moment of the tractions about that centroid, positive
//! counter-clockwise on screen (`sum (d_y T_x - d_x T_y)`, P's y pointing down the
//! rows); `contact_angle_rad` the principal axis of the force-weighted second
//! moment of the elements (their spread plus each footprint's own);
//! `contact_area_m2` the imprint's area on the pad (its covered pixels).
//!
//! # Pixel coordinates
//! Pixel `(col, row)` has its centre at `x = (col - 159.5) * 0.0625 mm`,
//! `y = (row - 119.5) * 0.0625 mm` in P: the origin is the image centre.
//!
//! # Cost
//! A frame is one copy of the (drifted) background, the imprint's footprints
//! rasterised over their bounding boxes, 63 precomputed marker stamps (integer
//! arithmetic at 1/8-pixel phases) and one pass of table noise.

mod imprint;
pub mod noise;
mod stamps;
mod stream;
#[cfg(test)]
mod tests;

use nalgebra::Vector2;
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64;

use cablebt_core::spec::tactile as spec;
use cablebt_hw::TactileGroundTruth;

use crate::scenario::{Stream, stream};
use crate::snapshot::PadContact;

use imprint::ImprintBuffer;
use noise::{LightingDrift, PixelNoise};
use stamps::MarkerStamps;
pub use stream::GelSightStream;

/// Image width, px.
pub const WIDTH: usize = spec::WIDTH_PX as usize;
/// Image height, px.
pub const HEIGHT: usize = spec::HEIGHT_PX as usize;
/// Bytes in one RGB8 frame.
pub const FRAME_BYTES: usize = WIDTH * HEIGHT * 3;

/// The constants of the synthetic sensor (choices of the simulator; the spec
/// gives only the image geometry, markers and noise).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GelSightModel {
    /// Imprint area per newton of normal force, m^2/N (0.5 mm^2/N: 40 mm^2 at
    /// the gripper's 80 N, a 14 mm strip 2.9 mm wide).
    pub imprint_area_per_newton_m2: f64,
    /// Brightening inside the imprint, grey levels in every channel.
    pub imprint_tint: f64,
    /// Amplitude of the slope shading inside the imprint, grey levels.
    pub imprint_shading: f64,
    /// Marker colour as a fraction of the gel colour under it.
    pub marker_darkness: f64,
    /// Peak radial marker displacement per newton of normal force, m/N.
    pub spread_per_newton_m: f64,
    /// Distance of the peak radial displacement from a normal load, m.
    pub spread_length_m: f64,
    /// Marker displacement per newton of traction right under it, m/N.
    pub shift_per_newton_m: f64,
    /// Decay length of the traction kernel, m.
    pub shift_length_m: f64,
    /// Pixel noise, grey levels (one sigma); the spec's by default.
    pub pixel_noise_sigma: f64,
    /// Marker centre jitter, px (one sigma per axis); the spec's by default.
    pub marker_jitter_sigma_px: f64,
    /// Largest lighting drift over a trial, a fraction; the spec's by default.
    pub lighting_drift_fraction: f64,
}

impl Default for GelSightModel {
    fn default() -> Self {
        Self {
            imprint_area_per_newton_m2: 0.5e-6,
            imprint_tint: 40.0,
            imprint_shading: 18.0,
            marker_darkness: 0.2,
            // 6 px peak spreading at 80 N.
            spread_per_newton_m: 4.7e-6,
            spread_length_m: 0.003,
            // 8 px shift under 10 N of shear.
            shift_per_newton_m: 5.0e-5,
            shift_length_m: 0.003,
            pixel_noise_sigma: spec::PIXEL_NOISE_SIGMA,
            marker_jitter_sigma_px: spec::MARKER_JITTER_SIGMA_PX,
            lighting_drift_fraction: spec::LIGHTING_DRIFT_FRACTION,
        }
    }
}

/// The synthetic GelSight: renders frames from pad contacts.
#[derive(Debug, Clone)]
pub struct GelSight {
    model: GelSightModel,
    /// The lit gel without markers at the start's lighting, RGB8.
    background: Vec<u8>,
    /// The lit gel at the lighting of the last frame, and its per-channel gain
    /// in 1/256 steps.
    drifted: Vec<u8>,
    drifted_gain_q8: [u16; 3],
    /// The lit gel with the markers at rest, RGB8, no noise.
    reference: Vec<u8>,
    noise: PixelNoise,
    lighting: LightingDrift,
    /// Marker rest positions in P, m, row-major over the grid.
    marker_rest_m: Vec<Vector2<f64>>,
    /// Marker centres in the last rendered frame, pixel coordinates.
    marker_last_px: Vec<Vector2<f64>>,
    stamps: MarkerStamps,
    imprint: ImprintBuffer,
    jitter_rng: Pcg64,
}

impl GelSight {
    /// A sensor with the default model; `seed` (the trial's) drives its noise.
    pub fn new(seed: u64) -> GelSight {
        Self::with_model(seed, GelSightModel::default())
    }

    /// A sensor with the given model constants.
    pub fn with_model(seed: u64, model: GelSightModel) -> GelSight {
        let background = noise::lit_gel();
        let marker_rest_m = marker_rest_positions_m();
        let stamps = MarkerStamps::new(model.marker_darkness);
        let mut reference = background.clone();
        for rest in &marker_rest_m {
            stamps.stamp(&mut reference, &pad_to_pixel(rest));
        }
        let marker_last_px = marker_rest_m.iter().map(pad_to_pixel).collect();
        GelSight {
            noise: PixelNoise::new(stream(seed, Stream::Tactile), model.pixel_noise_sigma),
            lighting: LightingDrift::new(
                &mut stream(seed, Stream::TactileLighting),
                model.lighting_drift_fraction,
            ),
            jitter_rng: stream(seed, Stream::TactileJitter),
            model,
            drifted: background.clone(),
            drifted_gain_q8: [256; 3],
            background,
            reference,
            marker_rest_m,
            marker_last_px,
            stamps,
            imprint: ImprintBuffer::default(),
        }
    }

    /// The model constants.
    pub fn model(&self) -> &GelSightModel {
        &self.model
    }

    /// Marker rest positions in P, m, row by row (9 a row, 7 rows).
    pub fn marker_rest_positions_m(&self) -> &[Vector2<f64>] {
        &self.marker_rest_m
    }

    /// Marker centres in the last rendered frame (rest positions before the
    /// first), pixel coordinates (column, row), in grid order. For tests.
    pub fn marker_positions_px(&self) -> &[Vector2<f64>] {
        &self.marker_last_px
    }

    /// The frame without contact and without noise or jitter (as if averaged
    /// over many frames) at the start's lighting: what a calibration takes as
    /// its reference. RGB8, 320 x 240, row-major.
    pub fn reference_frame(&self) -> Vec<u8> {
        self.reference.clone()
    }

    /// The lit gel without markers at the start's lighting (tests).
    pub fn background(&self) -> &[u8] {
        &self.background
    }

    /// Each light's brightness at `t_s` relative to the start.
    pub fn lighting_gain(&self, t_s: f64) -> [f64; 3] {
        self.lighting.gain(t_s)
    }

    /// Renders the frame the gel shows under `contact` at `captured_at_s`, with
    /// the spec's noise, and the ground truth behind it.
    ///
    /// The time sets the lighting drift (none at 0) and stamps nothing else; the
    /// image depends on the contact, the time and the noise streams.
    pub fn render(
        &mut self,
        contact: &PadContact,
        captured_at_s: f64,
    ) -> (Vec<u8>, TactileGroundTruth) {
        let gain = self.lighting.gain(captured_at_s);
        let gain_q8 = gain.map(|g| (g * 256.0).round().clamp(0.0, 65535.0) as u16);
        if gain_q8 != self.drifted_gain_q8 {
            noise::apply_gain(&self.background, &mut self.drifted, gain_q8);
            self.drifted_gain_q8 = gain_q8;
        }
        let mut rgb = self.drifted.clone();
        let area_m2 = self.imprint.render(&mut rgb, contact, &self.model, &gain);
        let truth = imprint::ground_truth(contact, area_m2);
        let jitter = Normal::new(0.0, self.model.marker_jitter_sigma_px).ok();
        for (rest, last_px) in self.marker_rest_m.iter().zip(&mut self.marker_last_px) {
            let moved = rest + marker_displacement_m(rest, contact, &self.model);
            let mut px = pad_to_pixel(&moved);
            if let Some(jitter) = &jitter {
                px.x += jitter.sample(&mut self.jitter_rng);
                px.y += jitter.sample(&mut self.jitter_rng);
            }
            self.stamps.stamp(&mut rgb, &px);
            *last_px = px;
        }
        // Sensor noise comes last, on the imaged gel.
        self.noise.add_to(&mut rgb);
        (rgb, truth)
    }
}

/// Pixel coordinates (column, row; pixel centres at integers) of a point in P, m.
pub fn pad_to_pixel(point_m: &Vector2<f64>) -> Vector2<f64> {
    Vector2::new(
        point_m.x / spec::M_PER_PX + (WIDTH as f64 - 1.0) / 2.0,
        point_m.y / spec::M_PER_PX + (HEIGHT as f64 - 1.0) / 2.0,
    )
}

/// The point in P, m, of pixel coordinates (column, row).
pub fn pixel_to_pad(pixel: &Vector2<f64>) -> Vector2<f64> {
    Vector2::new(
        (pixel.x - (WIDTH as f64 - 1.0) / 2.0) * spec::M_PER_PX,
        (pixel.y - (HEIGHT as f64 - 1.0) / 2.0) * spec::M_PER_PX,
    )
}

/// An axis angle brought into (-pi/2, pi/2].
pub fn normalize_axis_angle(angle_rad: f64) -> f64 {
    use std::f64::consts::PI;
    let mut a = angle_rad % PI;
    if a <= -PI / 2.0 {
        a += PI;
    } else if a > PI / 2.0 {
        a -= PI;
    }
    a
}

/// The marker grid's rest positions in P, m, centred on the pad, row by row.
fn marker_rest_positions_m() -> Vec<Vector2<f64>> {
    let (cols, rows) = spec::MARKER_GRID;
    let mut out = Vec::with_capacity((cols * rows) as usize);
    for row in 0..rows {
        for col in 0..cols {
            out.push(Vector2::new(
                (f64::from(col) - f64::from(cols - 1) / 2.0) * spec::MARKER_PITCH_M,
                (f64::from(row) - f64::from(rows - 1) / 2.0) * spec::MARKER_PITCH_M,
            ));
        }
    }
    out
}

/// Where a marker at rest at `rest_m` moves under `contact`, m, in P: the sum
/// of every element's spreading and shift kernels (the local loads).
fn marker_displacement_m(
    rest_m: &Vector2<f64>,
    contact: &PadContact,
    model: &GelSightModel,
) -> Vector2<f64> {
    let cn2 = model.spread_length_m * model.spread_length_m;
    let cs2 = model.shift_length_m * model.shift_length_m;
    let mut u = Vector2::zeros();
    for p in &contact.points {
        let d = rest_m - p.position_in_pad_m;
        let d2 = d.norm_squared();
        let normal_n = p.normal_force_n.max(0.0);
        u += d * (model.spread_per_newton_m * normal_n * 2.0 * model.spread_length_m / (d2 + cn2));
        u += p.traction_n * (model.shift_per_newton_m * model.shift_length_m / (d2 + cs2).sqrt());
    }
    u
}
