//! GelSight synthesis: RGB frames of the gel pad from the contact on it.
//!
//! [`GelSight::render`] turns a [`PadContact`] (contact elements in the pad frame
//! P, each with a normal force and a traction) into a 320 x 240 RGB8 frame and the
//! [`TactileGroundTruth`] behind it. [`GelSightStream`] schedules captures at the
//! spec's 60 Hz and delivers each frame 75 ms after capture.
//!
//! # The model
//! - **Background**: a gel lit by three coloured lights (red from +x, green and
//!   blue from the two other sides, 120 degrees apart), so its colour drifts
//!   smoothly across the pad. Precomputed once.
//! - **Imprint**: the cable pressed into a slightly domed gel leaves an elliptical
//!   contact ([`GelSightModel`]). Its area is linear in the total normal force,
//!   `area = imprint_area_per_newton_m2 * F` (the spec: "contact area grows about
//!   linearly with normal force"), with a fixed aspect ratio
//!   `imprint_aspect_ratio` (long along the cable). Its centre is the
//!   normal-force-weighted centroid of the elements; its major axis is the
//!   principal axis of their force-weighted spread (the cable's direction), or
//!   +x when the elements do not spread (a single element). The contact brightens
//!   the gel by `imprint_tint` in every channel, plus a shading term that follows
//!   the imprint's slope as seen by each coloured light (the GelSight look); the
//!   shading sums to zero over the three channels, so the summed change is the
//!   tint everywhere inside. The edge is anti-aliased over one pixel.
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
//!   Each marker then gets the spec's jitter (sigma 0.3 px per axis).
//! - **Noise**: the spec's pixel noise (sigma 3 grey levels, clipped at 4 sigma),
//!   added from a precomputed table of Gaussian values at a random offset per
//!   frame, so a frame costs no per-pixel random draws.
//!
//! Everything random comes from the seed given to [`GelSight::new`].
//!
//! # Ground truth
//! Computed from the elements alone: `contact` when the total normal force is
//! positive; `normal_force_n` the sum of normal forces; `shear_n` the sum of
//! tractions; `contact_center_m` the normal-force-weighted centroid;
//! `torque_nm` the moment of the tractions about that centroid, positive
//! counter-clockwise on screen (`sum (d_y T_x - d_x T_y)`, P's y pointing down the
//! rows); `contact_angle_rad` and `contact_area_m2` those of the imprint ellipse
//! (its whole area, also where it runs off the pad).
//!
//! # Pixel coordinates
//! Pixel `(col, row)` has its centre at `x = (col - 159.5) * 0.0625 mm`,
//! `y = (row - 119.5) * 0.0625 mm` in P: the origin is the image centre.
//!
//! # Cost
//! A frame is one copy of the precomputed background, the imprint's rows (its
//! colour change is linear along a row), 63 precomputed marker stamps (integer
//! arithmetic at 1/8-pixel phases) and one pass of table noise: a median of
//! 0.09 ms of CPU time in a release build on an idle core, 0.12 ms on a busy
//! machine (`cargo bench -p cablebt-tactile --bench pipeline`,
//! `gelsight_render_cpu`).

use std::collections::VecDeque;
use std::sync::Arc;

use nalgebra::Vector2;
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64;

use cablebt_core::spec::tactile as spec;
use cablebt_hw::{TactileFrame, TactileGroundTruth};

use crate::snapshot::PadContact;

/// Image width, px.
pub const WIDTH: usize = spec::WIDTH_PX as usize;
/// Image height, px.
pub const HEIGHT: usize = spec::HEIGHT_PX as usize;
/// Bytes in one RGB8 frame.
pub const FRAME_BYTES: usize = WIDTH * HEIGHT * 3;

/// Length of the precomputed noise table (values); larger than a frame so each
/// frame reads a different window of it.
const NOISE_TABLE_LEN: usize = FRAME_BYTES + (1 << 18);

/// Smallest total normal force that counts as contact, N.
const MIN_CONTACT_FORCE_N: f64 = 1e-6;

/// Smallest force-weighted spread of the elements (standard deviation along the
/// principal axis, m) that sets the imprint's orientation; below it the imprint
/// lies along +x.
const MIN_ORIENTING_SPREAD_M: f64 = 1e-4;

/// The constants of the synthetic sensor (choices of the simulator; the spec
/// gives only the image geometry, markers and noise).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GelSightModel {
    /// Imprint area per newton of normal force, m^2/N (0.5 mm^2/N: 40 mm^2 at
    /// the gripper's 80 N, still inside the 20 x 15 mm pad).
    pub imprint_area_per_newton_m2: f64,
    /// Ratio of the imprint's major to minor axis (a 4 mm cylinder on a domed
    /// gel: long along the cable).
    pub imprint_aspect_ratio: f64,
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
}

impl Default for GelSightModel {
    fn default() -> Self {
        Self {
            imprint_area_per_newton_m2: 0.5e-6,
            imprint_aspect_ratio: 3.0,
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
        }
    }
}

/// The elliptical imprint of a contact, in P.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Imprint {
    center_m: Vector2<f64>,
    angle_rad: f64,
    semi_major_m: f64,
    semi_minor_m: f64,
}

/// The synthetic GelSight: renders frames from pad contacts.
#[derive(Debug, Clone)]
pub struct GelSight {
    model: GelSightModel,
    /// The lit gel without markers, RGB8.
    background: Vec<u8>,
    /// The lit gel with the markers at rest, RGB8, no noise.
    reference: Vec<u8>,
    /// Gaussian pixel noise, grey levels.
    noise: Vec<i8>,
    /// Marker rest positions in P, m, row-major over the grid.
    marker_rest_m: Vec<Vector2<f64>>,
    /// Marker centres in the last rendered frame, pixel coordinates.
    marker_last_px: Vec<Vector2<f64>>,
    stamps: MarkerStamps,
    rng: Pcg64,
}

impl GelSight {
    /// A sensor with the default model; `seed` drives its noise.
    pub fn new(seed: u64) -> GelSight {
        Self::with_model(seed, GelSightModel::default())
    }

    /// A sensor with the given model constants.
    pub fn with_model(seed: u64, model: GelSightModel) -> GelSight {
        let mut rng = Pcg64::seed_from_u64(seed);
        let background = lit_gel();
        let marker_rest_m = marker_rest_positions_m();
        let stamps = MarkerStamps::new(model.marker_darkness);
        let mut reference = background.clone();
        for rest in &marker_rest_m {
            stamps.stamp(&mut reference, &pad_to_pixel(rest));
        }
        let noise = noise_table(&mut rng, model.pixel_noise_sigma);
        let marker_last_px = marker_rest_m.iter().map(pad_to_pixel).collect();
        GelSight {
            model,
            background,
            reference,
            noise,
            marker_rest_m,
            marker_last_px,
            stamps,
            rng,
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
    /// over many frames): what a calibration takes as its reference. RGB8,
    /// 320 x 240, row-major.
    pub fn reference_frame(&self) -> Vec<u8> {
        self.reference.clone()
    }

    /// Renders the frame the gel shows under `contact` at `captured_at_s`, with
    /// the spec's noise, and the ground truth behind it.
    ///
    /// The time only stamps the frame's truth; the image depends on the
    /// contact and the noise stream.
    pub fn render(
        &mut self,
        contact: &PadContact,
        captured_at_s: f64,
    ) -> (Vec<u8>, TactileGroundTruth) {
        let _ = captured_at_s;
        let mut rgb = self.background.clone();
        let imprint = imprint_of(contact, &self.model);
        let truth = ground_truth(contact, imprint.as_ref());
        if let Some(imprint) = &imprint {
            shade_imprint(&mut rgb, imprint, &self.model);
        }
        let jitter = Normal::new(0.0, self.model.marker_jitter_sigma_px).ok();
        for (rest, last_px) in self.marker_rest_m.iter().zip(&mut self.marker_last_px) {
            let moved = rest + marker_displacement_m(rest, contact, &self.model);
            let mut px = pad_to_pixel(&moved);
            if let Some(jitter) = &jitter {
                px.x += jitter.sample(&mut self.rng);
                px.y += jitter.sample(&mut self.rng);
            }
            self.stamps.stamp(&mut rgb, &px);
            *last_px = px;
        }
        // Sensor noise comes last, on the imaged gel.
        let offset = self.rng.random_range(0..=NOISE_TABLE_LEN - FRAME_BYTES);
        add_noise(&mut rgb, &self.noise[offset..offset + FRAME_BYTES]);
        (rgb, truth)
    }
}

/// Frames at the spec's rate, each delivered the spec's latency after capture.
///
/// The physics calls [`GelSightStream::capture_if_due`] after each step with the
/// step's time and pad contact; the sensor device calls
/// [`GelSightStream::latest_frame`] with the rig's time.
#[derive(Debug, Clone)]
pub struct GelSightStream {
    gelsight: GelSight,
    next_capture_s: f64,
    next_seq: u64,
    in_flight: VecDeque<TactileFrame>,
    latest: Option<TactileFrame>,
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
        }
    }

    /// The sensor behind the stream.
    pub fn gelsight(&self) -> &GelSight {
        &self.gelsight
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
        self.in_flight.push_back(TactileFrame {
            seq: self.next_seq,
            captured_at_s: now_s,
            delivered_at_s: now_s + spec::LATENCY_S,
            width: spec::WIDTH_PX,
            height: spec::HEIGHT_PX,
            rgb: Arc::new(rgb),
            ground_truth: Some(truth),
        });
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

    /// The newest frame delivered by `now_s`, or `None` before the first.
    pub fn latest_frame(&mut self, now_s: f64) -> Option<TactileFrame> {
        while self
            .in_flight
            .front()
            .is_some_and(|frame| frame.delivered_at_s <= now_s)
        {
            self.latest = self.in_flight.pop_front();
        }
        self.latest.clone()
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

/// The lit gel: a base colour with each light's smooth falloff across the pad.
fn lit_gel() -> Vec<u8> {
    let mut rgb = vec![0u8; FRAME_BYTES];
    let lights = light_directions();
    let base = [150.0, 145.0, 155.0];
    for row in 0..HEIGHT {
        for col in 0..WIDTH {
            let x = (col as f64 - (WIDTH as f64 - 1.0) / 2.0) / (WIDTH as f64 / 2.0);
            let y = (row as f64 - (HEIGHT as f64 - 1.0) / 2.0) / (HEIGHT as f64 / 2.0);
            let radial = x * x + y * y;
            for channel in 0..3 {
                let toward = lights[channel].x * x + lights[channel].y * y;
                let value = base[channel] + 18.0 * toward - 10.0 * radial;
                rgb[(row * WIDTH + col) * 3 + channel] = value.round().clamp(0.0, 255.0) as u8;
            }
        }
    }
    rgb
}

/// Directions (in P) from which the red, green and blue lights shine.
fn light_directions() -> [Vector2<f64>; 3] {
    let s = 3f64.sqrt() / 2.0;
    [
        Vector2::new(1.0, 0.0),
        Vector2::new(-0.5, s),
        Vector2::new(-0.5, -s),
    ]
}

/// Gaussian noise values with standard deviation `sigma`, clipped at 4 sigma.
fn noise_table(rng: &mut Pcg64, sigma: f64) -> Vec<i8> {
    let limit = (4.0 * sigma).min(127.0);
    match Normal::new(0.0, sigma) {
        Ok(normal) => (0..NOISE_TABLE_LEN)
            .map(|_| {
                let value: f64 = normal.sample(rng);
                value.round().clamp(-limit, limit) as i8
            })
            .collect(),
        Err(_) => vec![0; NOISE_TABLE_LEN],
    }
}

fn add_noise(rgb: &mut [u8], noise: &[i8]) {
    // Offset to signed bytes, add with saturation, offset back: the same as
    // clamping `pixel + noise` to 0..=255, in a form that vectorises.
    for (pixel, noise) in rgb.iter_mut().zip(noise) {
        *pixel = (((*pixel ^ 0x80) as i8).saturating_add(*noise) as u8) ^ 0x80;
    }
}

/// The imprint ellipse of a contact, or `None` without normal force.
fn imprint_of(contact: &PadContact, model: &GelSightModel) -> Option<Imprint> {
    let total_n: f64 = contact
        .points
        .iter()
        .map(|p| p.normal_force_n.max(0.0))
        .sum();
    if total_n <= MIN_CONTACT_FORCE_N {
        return None;
    }
    let center_m = contact
        .points
        .iter()
        .map(|p| p.position_in_pad_m * p.normal_force_n.max(0.0))
        .sum::<Vector2<f64>>()
        / total_n;
    // Force-weighted second moments of the element positions.
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in &contact.points {
        let w = p.normal_force_n.max(0.0) / total_n;
        let d = p.position_in_pad_m - center_m;
        sxx += w * d.x * d.x;
        sxy += w * d.x * d.y;
        syy += w * d.y * d.y;
    }
    let half_diff = (sxx - syy) / 2.0;
    let major_var = (sxx + syy) / 2.0 + (half_diff * half_diff + sxy * sxy).sqrt();
    let angle_rad = if major_var.sqrt() < MIN_ORIENTING_SPREAD_M {
        0.0
    } else {
        normalize_axis_angle(0.5 * (2.0 * sxy).atan2(sxx - syy))
    };
    let area_m2 = model.imprint_area_per_newton_m2 * total_n;
    let rho = model.imprint_aspect_ratio.max(1.0);
    Some(Imprint {
        center_m,
        angle_rad,
        semi_major_m: (area_m2 * rho / std::f64::consts::PI).sqrt(),
        semi_minor_m: (area_m2 / (rho * std::f64::consts::PI)).sqrt(),
    })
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

fn ground_truth(contact: &PadContact, imprint: Option<&Imprint>) -> TactileGroundTruth {
    let Some(imprint) = imprint else {
        return TactileGroundTruth {
            shear_n: contact.points.iter().map(|p| p.traction_n).sum(),
            ..TactileGroundTruth::default()
        };
    };
    let mut truth = TactileGroundTruth {
        contact: true,
        contact_center_m: imprint.center_m,
        contact_angle_rad: imprint.angle_rad,
        contact_area_m2: std::f64::consts::PI * imprint.semi_major_m * imprint.semi_minor_m,
        ..TactileGroundTruth::default()
    };
    for p in &contact.points {
        truth.normal_force_n += p.normal_force_n.max(0.0);
        truth.shear_n += p.traction_n;
        let d = p.position_in_pad_m - imprint.center_m;
        truth.torque_nm += d.y * p.traction_n.x - d.x * p.traction_n.y;
    }
    truth
}

/// Where a marker at rest at `rest_m` moves under `contact`, m, in P.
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

/// Brightens and shades the imprint's pixels: on each row only the span the
/// ellipse (plus its rim) covers; inside, the change is linear along the row.
fn shade_imprint(rgb: &mut [u8], imprint: &Imprint, model: &GelSightModel) {
    let center_px = pad_to_pixel(&imprint.center_m);
    let a_px = imprint.semi_major_m / spec::M_PER_PX;
    let b_px = imprint.semi_minor_m / spec::M_PER_PX;
    if a_px <= 0.0 || b_px <= 0.0 {
        return;
    }
    let (sin, cos) = imprint.angle_rad.sin_cos();
    // s^2(dx, dy) = A dx^2 + B dx dy + C dy^2 (normalised elliptic radius).
    let qa = (cos / a_px).powi(2) + (sin / b_px).powi(2);
    let qb = 2.0 * cos * sin * (1.0 / (a_px * a_px) - 1.0 / (b_px * b_px));
    let qc = (sin / a_px).powi(2) + (cos / b_px).powi(2);
    // Pixels within 2 px of the rim may be partly covered.
    let reach = 1.0 + 2.0 / b_px;
    let reach2 = reach * reach;
    // Fully covered where the rim is at least half a pixel away.
    let inner = (1.0 - 0.5 / b_px).max(0.0);
    let inner2 = inner * inner;
    let half_h = (reach2 * qa / (qa * qc - qb * qb / 4.0)).sqrt();
    let row0 = (center_px.y - half_h).floor().max(0.0) as usize;
    let row1 = (center_px.y + half_h).ceil().min(HEIGHT as f64 - 1.0);
    if row1 < 0.0 {
        return;
    }
    let lights = light_directions();
    for row in row0..=row1 as usize {
        let dy = row as f64 - center_px.y;
        // Solve qa dx^2 + qb dy dx + qc dy^2 = reach^2 for the row's span.
        let disc = (qb * dy).powi(2) - 4.0 * qa * (qc * dy * dy - reach2);
        if disc < 0.0 {
            continue;
        }
        let root = disc.sqrt();
        let dx0 = (-qb * dy - root) / (2.0 * qa);
        let dx1 = (-qb * dy + root) / (2.0 * qa);
        let col0 = (center_px.x + dx0).ceil().max(0.0) as usize;
        let col1 = (center_px.x + dx1).floor().min(WIDTH as f64 - 1.0);
        if col1 < 0.0 || col0 as f64 > col1 {
            continue;
        }
        // Along the row u, v and the shading change linearly with the column.
        let dx0 = col0 as f64 - center_px.x;
        let (u0, du) = ((dx0 * cos + dy * sin) / a_px, cos / a_px);
        let (v0, dv) = ((-dx0 * sin + dy * cos) / b_px, -sin / b_px);
        let shade = |u: f64, v: f64| {
            let slope = Vector2::new(u * cos - v * sin, u * sin + v * cos);
            lights.map(|light| model.imprint_tint + model.imprint_shading * light.dot(&slope))
        };
        let start = shade(u0, v0);
        let step = {
            let next = shade(u0 + du, v0 + dv);
            [next[0] - start[0], next[1] - start[1], next[2] - start[2]]
        };
        let row_pixels = &mut rgb[(row * WIDTH + col0) * 3..(row * WIDTH + col1 as usize + 1) * 3];
        for (k, pixel) in row_pixels.chunks_exact_mut(3).enumerate() {
            let kf = k as f64;
            let (u, v) = (u0 + du * kf, v0 + dv * kf);
            let s2 = u * u + v * v;
            let coverage = if s2 <= inner2 {
                1.0
            } else {
                let s = s2.sqrt().max(1e-9);
                // Distance to the rim in px, to first order: (1 - s) / |grad s|.
                let grad_s = ((u / a_px).powi(2) + (v / b_px).powi(2)).sqrt() / s;
                (0.5 + (1.0 - s) / grad_s.max(1e-9)).clamp(0.0, 1.0)
            };
            if coverage <= 0.0 {
                continue;
            }
            for (channel, value) in pixel.iter_mut().enumerate() {
                let delta = coverage * (start[channel] + step[channel] * kf);
                // Saturating cast; + 0.5 rounds.
                *value = (f64::from(*value) + delta + 0.5) as u8;
            }
        }
    }
}

/// Marker radius, px.
fn marker_radius_px() -> f64 {
    spec::MARKER_RADIUS_M / spec::M_PER_PX
}

/// Sub-pixel phases of the precomputed marker stamps, per axis.
const STAMP_PHASES: usize = 8;

/// One marker's anti-aliased disc at one sub-pixel phase: pixel offsets from
/// the centre's pixel and what fraction (of 256) of the gel's colour is left.
#[derive(Debug, Clone, Default)]
struct Stamp {
    /// Largest |offset| along either axis, px.
    reach: i32,
    offsets: Vec<(i32, i32)>,
    keep_q8: Vec<u16>,
    /// The same disc as runs along rows: (dy, first dx, range in `run_keep`),
    /// with each keep factor repeated for the three channels.
    runs: Vec<(i32, i32, std::ops::Range<usize>)>,
    run_keep: Vec<u16>,
}

/// Marker discs precomputed at 1/8-pixel phases, so a frame stamps markers with
/// integer arithmetic only (the centre is quantised to 1/16 px at worst).
#[derive(Debug, Clone)]
struct MarkerStamps {
    stamps: Vec<Stamp>,
}

impl MarkerStamps {
    fn new(darkness: f64) -> MarkerStamps {
        let r = marker_radius_px();
        let reach = (r + 1.5).ceil() as i32;
        let mut stamps = Vec::with_capacity(STAMP_PHASES * STAMP_PHASES);
        for phase_y in 0..STAMP_PHASES {
            for phase_x in 0..STAMP_PHASES {
                let fx = phase_x as f64 / STAMP_PHASES as f64;
                let fy = phase_y as f64 / STAMP_PHASES as f64;
                let mut stamp = Stamp {
                    reach,
                    ..Stamp::default()
                };
                for dy in -reach..=reach {
                    for dx in -reach..=reach {
                        let d =
                            ((f64::from(dx) - fx).powi(2) + (f64::from(dy) - fy).powi(2)).sqrt();
                        let coverage = (r + 0.5 - d).clamp(0.0, 1.0);
                        if coverage > 0.0 {
                            let keep = 1.0 - (1.0 - darkness) * coverage;
                            stamp.offsets.push((dx, dy));
                            stamp.keep_q8.push((keep * 256.0 + 0.5) as u16);
                        }
                    }
                }
                // The disc is convex: each row's pixels are one run.
                let mut i = 0;
                while i < stamp.offsets.len() {
                    let (dx0, dy) = stamp.offsets[i];
                    let start = stamp.run_keep.len();
                    while i < stamp.offsets.len() && stamp.offsets[i].1 == dy {
                        let keep = stamp.keep_q8[i];
                        stamp.run_keep.extend([keep, keep, keep]);
                        i += 1;
                    }
                    stamp.runs.push((dy, dx0, start..stamp.run_keep.len()));
                }
                stamps.push(stamp);
            }
        }
        MarkerStamps { stamps }
    }

    /// Darkens the marker disc centred at pixel coordinates `center_px`.
    fn stamp(&self, rgb: &mut [u8], center_px: &Vector2<f64>) {
        let q = STAMP_PHASES as f64;
        let (qx, qy) = ((center_px.x * q).round(), (center_px.y * q).round());
        if !(qx.is_finite() && qy.is_finite()) {
            return;
        }
        let (ix, iy) = ((qx / q).floor(), (qy / q).floor());
        let phase_x = (qx - ix * q) as usize;
        let phase_y = (qy - iy * q) as usize;
        let Some(stamp) = self.stamps.get(phase_y * STAMP_PHASES + phase_x) else {
            return;
        };
        let (ix, iy) = (ix as i64, iy as i64);
        let reach = i64::from(stamp.reach);
        if ix >= reach && iy >= reach && ix + reach < WIDTH as i64 && iy + reach < HEIGHT as i64 {
            // The whole disc is on the image: row runs, no per-pixel bounds.
            let centre = iy as usize * WIDTH + ix as usize;
            for (dy, dx0, keep) in &stamp.runs {
                let first = centre as i64 + i64::from(*dy) * WIDTH as i64 + i64::from(*dx0);
                let base = first as usize * 3;
                let keep = &stamp.run_keep[keep.clone()];
                for (value, keep) in rgb[base..base + keep.len()].iter_mut().zip(keep) {
                    *value = ((u16::from(*value) * keep + 128) >> 8) as u8;
                }
            }
            return;
        }
        for (&(dx, dy), &keep) in stamp.offsets.iter().zip(&stamp.keep_q8) {
            let (col, row) = (ix + i64::from(dx), iy + i64::from(dy));
            if col < 0 || row < 0 || col >= WIDTH as i64 || row >= HEIGHT as i64 {
                continue;
            }
            let base = (row as usize * WIDTH + col as usize) * 3;
            for value in &mut rgb[base..base + 3] {
                *value = ((u16::from(*value) * keep + 128) >> 8) as u8;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn row_runs_stamp_the_same_disc_as_single_pixels() {
        let stamps = MarkerStamps::new(0.3);
        let mut rng = rand_pcg::Pcg64::new(3, 5);
        for _ in 0..200 {
            let centre = Vector2::new(
                rng.random_range(10.0..(WIDTH as f64 - 10.0)),
                rng.random_range(10.0..(HEIGHT as f64 - 10.0)),
            );
            let background: Vec<u8> = (0..FRAME_BYTES).map(|i| (i * 7 % 251) as u8).collect();
            let mut fast = background.clone();
            stamps.stamp(&mut fast, &centre);
            // The reference: every offset on its own.
            let q = STAMP_PHASES as f64;
            let (qx, qy) = ((centre.x * q).round(), (centre.y * q).round());
            let (ix, iy) = ((qx / q).floor(), (qy / q).floor());
            let stamp =
                &stamps.stamps[((qy - iy * q) as usize) * STAMP_PHASES + (qx - ix * q) as usize];
            let mut slow = background;
            for (&(dx, dy), &keep) in stamp.offsets.iter().zip(&stamp.keep_q8) {
                let base = ((iy as i64 + i64::from(dy)) as usize * WIDTH
                    + (ix as i64 + i64::from(dx)) as usize)
                    * 3;
                for value in &mut slow[base..base + 3] {
                    *value = ((u16::from(*value) * keep + 128) >> 8) as u8;
                }
            }
            assert!(fast == slow, "marker at {centre:?}");
        }
    }

    #[test]
    fn noise_is_a_clamped_sum_for_every_pixel_and_noise_value() {
        for pixel in 0..=255u8 {
            let mut rgb = vec![pixel; 256];
            let noise: Vec<i8> = (i8::MIN..=i8::MAX).collect();
            add_noise(&mut rgb, &noise);
            for (out, n) in rgb.iter().zip(&noise) {
                let expected = (i16::from(pixel) + i16::from(*n)).clamp(0, 255) as u8;
                assert_eq!(*out, expected, "pixel {pixel} noise {n}");
            }
        }
    }
    use crate::snapshot::PadContactPoint;

    /// A cable lying along `angle_rad` through `center_m`: `n` elements over
    /// `length_m`, sharing `normal_n` and `shear_n`, with tractions across the
    /// cable that make `torque_nm` about the centre.
    fn cable_contact(
        center_m: Vector2<f64>,
        angle_rad: f64,
        normal_n: f64,
        shear_n: Vector2<f64>,
        torque_nm: f64,
    ) -> PadContact {
        let n = 9;
        let length_m = 0.012;
        let axis = Vector2::new(angle_rad.cos(), angle_rad.sin());
        // CCW on screen at +axis is toward -perp where perp = axis turned +90 deg.
        let ccw = Vector2::new(axis.y, -axis.x);
        let offsets: Vec<f64> = (0..n)
            .map(|i| (i as f64 / (n - 1) as f64 - 0.5) * length_m)
            .collect();
        let sum_s2: f64 = offsets.iter().map(|s| s * s).sum();
        PadContact {
            points: offsets
                .iter()
                .map(|&s| PadContactPoint {
                    position_in_pad_m: center_m + axis * s,
                    normal_force_n: normal_n / n as f64,
                    traction_n: shear_n / n as f64 + ccw * (torque_nm * s / sum_s2),
                })
                .collect(),
        }
    }

    fn gel_pixels_changed(gelsight: &GelSight, rgb: &[u8]) -> usize {
        rgb.chunks(3)
            .zip(gelsight.background.chunks(3))
            .filter(|(now, bg)| {
                let delta: i32 = now
                    .iter()
                    .zip(bg.iter())
                    .map(|(a, b)| i32::from(*a) - i32::from(*b))
                    .sum();
                delta > 60
            })
            .count()
    }

    /// Marker centres found by a darkness-weighted centroid around each rest
    /// position, px.
    fn marker_centres_px(gelsight: &GelSight, rgb: &[u8]) -> Vec<Vector2<f64>> {
        gelsight
            .marker_rest_m
            .iter()
            .map(|rest| {
                let c = pad_to_pixel(rest);
                let (mut sw, mut sx, mut sy) = (0.0, 0.0, 0.0);
                for row in (c.y as usize - 14)..=(c.y as usize + 14) {
                    for col in (c.x as usize - 14)..=(c.x as usize + 14) {
                        let i = (row * WIDTH + col) * 3;
                        let now: f64 = rgb[i..i + 3].iter().map(|v| f64::from(*v)).sum();
                        let bg: f64 = gelsight.background[i..i + 3]
                            .iter()
                            .map(|v| f64::from(*v))
                            .sum();
                        let w = (bg - now - 100.0).max(0.0);
                        sw += w;
                        sx += w * col as f64;
                        sy += w * row as f64;
                    }
                }
                Vector2::new(sx / sw, sy / sw)
            })
            .collect()
    }

    fn displacements_px(gelsight: &mut GelSight, contact: &PadContact) -> Vec<Vector2<f64>> {
        let reference = gelsight.reference_frame();
        let rest = marker_centres_px(gelsight, &reference);
        let (rgb, _) = gelsight.render(contact, 0.0);
        let moved = marker_centres_px(gelsight, &rgb);
        moved.iter().zip(&rest).map(|(m, r)| m - r).collect()
    }

    #[test]
    fn contact_area_rises_monotonically_with_normal_force() {
        let mut gelsight = GelSight::new(1);
        let mut last_pixels = 0;
        let mut last_area = 0.0;
        for step in 1..=16 {
            let force_n = 5.0 * step as f64;
            let contact = cable_contact(Vector2::zeros(), 0.3, force_n, Vector2::zeros(), 0.0);
            let (rgb, truth) = gelsight.render(&contact, 0.0);
            let pixels = gel_pixels_changed(&gelsight, &rgb);
            assert!(
                pixels > last_pixels,
                "imprint did not grow from {last_pixels} px at {force_n} N"
            );
            assert!(truth.contact_area_m2 > last_area);
            let expected = gelsight.model.imprint_area_per_newton_m2 * force_n;
            assert!((truth.contact_area_m2 - expected).abs() < 1e-12);
            last_pixels = pixels;
            last_area = truth.contact_area_m2;
        }
    }

    #[test]
    fn mean_marker_shift_follows_shear_direction() {
        let mut gelsight = GelSight::new(2);
        for k in 0..8 {
            let direction_rad = k as f64 * std::f64::consts::PI / 4.0 + 0.2;
            let shear = Vector2::new(direction_rad.cos(), direction_rad.sin()) * 6.0;
            let contact = cable_contact(Vector2::new(0.001, -0.001), -0.4, 20.0, shear, 0.0);
            let mean = displacements_px(&mut gelsight, &contact)
                .iter()
                .sum::<Vector2<f64>>()
                / 63.0;
            let error_rad = (mean.y.atan2(mean.x) - direction_rad + std::f64::consts::PI)
                .rem_euclid(2.0 * std::f64::consts::PI)
                - std::f64::consts::PI;
            assert!(
                error_rad.abs() < 5f64.to_radians(),
                "mean shift {mean:?} is {error_rad} rad off the shear at {direction_rad} rad"
            );
        }
    }

    #[test]
    fn marker_curl_sign_follows_torque_sign() {
        let mut gelsight = GelSight::new(3);
        for &torque_nm in &[0.03, -0.03, 0.01, -0.01] {
            let center = Vector2::new(-0.002, 0.001);
            let contact = cable_contact(center, 0.8, 15.0, Vector2::zeros(), torque_nm);
            let (_, truth) = gelsight.clone().render(&contact, 0.0);
            assert!((truth.torque_nm - torque_nm).abs() < 1e-9, "{truth:?}");
            let center_px = pad_to_pixel(&center);
            let curl: f64 = displacements_px(&mut gelsight, &contact)
                .iter()
                .zip(gelsight.marker_rest_m.clone())
                .map(|(u, rest)| {
                    let r = pad_to_pixel(&rest) - center_px;
                    // CCW on screen: r_y u_x - r_x u_y.
                    r.y * u.x - r.x * u.y
                })
                .sum();
            assert_eq!(
                curl.signum(),
                torque_nm.signum(),
                "curl {curl} has the wrong sign for {torque_nm} N m"
            );
        }
    }

    #[test]
    fn normal_load_spreads_the_markers() {
        let mut gelsight = GelSight::new(4);
        let contact = cable_contact(Vector2::zeros(), 0.0, 60.0, Vector2::zeros(), 0.0);
        let divergence: f64 = displacements_px(&mut gelsight, &contact)
            .iter()
            .zip(gelsight.marker_rest_m.clone())
            .map(|(u, rest)| u.dot(&pad_to_pixel(&rest)) - u.dot(&pad_to_pixel(&Vector2::zeros())))
            .sum();
        assert!(divergence > 0.0, "markers moved inward: {divergence}");
    }

    #[test]
    fn ground_truth_follows_the_elements() {
        let mut gelsight = GelSight::new(5);
        let center = Vector2::new(0.003, -0.002);
        let shear = Vector2::new(1.5, -2.0);
        let contact = cable_contact(center, -1.2, 25.0, shear, -0.02);
        let (_, truth) = gelsight.render(&contact, 0.0);
        assert!(truth.contact);
        assert!((truth.normal_force_n - 25.0).abs() < 1e-9);
        assert!((truth.shear_n - shear).norm() < 1e-9);
        assert!((truth.torque_nm + 0.02).abs() < 1e-9);
        assert!((truth.contact_center_m - center).norm() < 1e-12);
        assert!((truth.contact_angle_rad + 1.2).abs() < 1e-9);
        let (_, none) = gelsight.render(&PadContact::default(), 0.0);
        assert!(!none.contact);
    }

    #[test]
    fn same_seed_same_frames() {
        let contact = cable_contact(Vector2::zeros(), 0.1, 10.0, Vector2::new(1.0, 0.0), 0.01);
        let mut a = GelSight::new(7);
        let mut b = GelSight::new(7);
        let mut c = GelSight::new(8);
        let (fa, _) = a.render(&contact, 0.0);
        let (fb, _) = b.render(&contact, 0.0);
        let (fc, _) = c.render(&contact, 0.0);
        assert_eq!(fa, fb);
        assert_ne!(fa, fc);
        assert_eq!(fa.len(), FRAME_BYTES);
    }

    #[test]
    fn reference_frame_has_no_noise_and_all_markers() {
        let gelsight = GelSight::new(9);
        let reference = gelsight.reference_frame();
        let centres = marker_centres_px(&gelsight, &reference);
        for (c, rest) in centres.iter().zip(&gelsight.marker_rest_m) {
            assert!((c - pad_to_pixel(rest)).norm() < 0.05, "marker at {c:?}");
        }
    }

    #[test]
    fn stream_delivers_at_60_hz_after_the_latency() {
        let mut stream = GelSightStream::new(1, 0.0);
        let contact = PadContact::default();
        let mut captured = 0;
        let mut t = 0.0;
        while t < 1.0 - 1e-9 {
            if stream.capture_if_due(t, &contact) {
                captured += 1;
            }
            t += 0.001;
        }
        assert!((59..=61).contains(&captured), "{captured} frames in 1 s");
        assert!(stream.latest_frame(0.074).is_none());
        let first = stream.latest_frame(0.0755);
        assert_eq!(first.map(|f| f.seq), Some(0));
        let later = stream.latest_frame(0.5).map(|f| f.seq).unwrap_or(0);
        assert!((24..=26).contains(&later), "seq {later} delivered by 0.5 s");
    }
}
