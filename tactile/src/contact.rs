//! Contact: background subtraction against the gel without markers, a
//! threshold, the largest contact region, the strip of its convex hull.

use nalgebra::Vector2;
use opencv::core::{BORDER_CONSTANT, CMP_LT, CV_8U, Mat, Point, Scalar, Size, Vector};
use opencv::imgproc;
use opencv::prelude::*;
use serde::{Deserialize, Serialize};

use crate::TactileError;
use crate::image::{HEIGHT, PIXELS, WIDTH, normalize_axis_angle, pixel_to_pad_m};
use crate::lighting::{LightingTracker, REFRESH_STEP};
use crate::regions::Regions;
use cablebt_core::spec::tactile as spec;

/// Thresholds of the contact and marker segmentation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentationParams {
    /// A pixel is in contact when the grey level (OpenCV's RGB to grey weights)
    /// of its per-channel difference from the gel exceeds this, grey levels
    /// (13: about 5 sigma of that difference under the spec's pixel noise).
    pub contact_threshold: u16,
    /// A pixel belongs to a marker when its grey level is below this fraction
    /// of the gel's.
    pub marker_dark_ratio: f64,
    /// Pixels within this many of a marker pixel are left out of the contact
    /// (the markers' soft rims), px.
    pub marker_guard_px: i32,
    /// Smallest contact region that counts, px.
    pub min_contact_px: usize,
}

impl Default for SegmentationParams {
    fn default() -> Self {
        Self {
            contact_threshold: 13,
            marker_dark_ratio: 0.6,
            marker_guard_px: 2,
            min_contact_px: 40,
        }
    }
}

/// The measured contact, in the pad frame P: the imprint's convex hull (a
/// pressed cable leaves a strip with round ends, a flat face a rectangle),
/// its centre, principal axis and extents.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactEllipse {
    /// Centre (the hull's centroid), m.
    pub center_m: Vector2<f64>,
    /// Principal axis from +x toward +y, rad, in (-pi/2, pi/2].
    pub angle_rad: f64,
    /// Half the imprint's extent along the axis, m.
    pub semi_major_m: f64,
    /// Half its extent across the axis, m.
    pub semi_minor_m: f64,
    /// The imprint's area (its convex hull, markers' notches filled), m^2.
    pub imprint_area_m2: f64,
    /// Pixels classified as contact in the region (markers' pixels excluded).
    pub pixels: usize,
}

impl ContactEllipse {
    /// The imprint's area, m^2.
    pub fn area_m2(&self) -> f64 {
        self.imprint_area_m2
    }

    /// The area pressed along the cable: the imprint less its round ends (a
    /// strip `w` wide with half-discs at its ends covers `L w + pi w^2 / 4`,
    /// and `L w` is what grows linearly with the force), m^2.
    pub fn pressed_area_m2(&self) -> f64 {
        let round_ends = std::f64::consts::PI * self.semi_minor_m * self.semi_minor_m;
        (self.imprint_area_m2 - round_ends).max(0.0)
    }
}

/// The gel without markers, derived from a reference frame, and the buffers of
/// the per-frame segmentation (OpenCV's vectorised kernels for the per-pixel
/// work, runs of the sparse masks for the regions).
pub(crate) struct Segmenter {
    params: SegmentationParams,
    /// The reference's gel with the markers closed over, RGB8.
    reference_gel_rgb: Mat,
    /// The lights' gains the gel below is scaled by, and their tracker.
    applied_gain: [f64; 3],
    lighting: LightingTracker,
    /// The gel's colour at the tracked lighting, RGB8.
    gel_rgb: Mat,
    /// Its grey level (OpenCV's RGB to grey weights), per pixel.
    gel_grey: Mat,
    /// Grey level below which a pixel is a marker's, per pixel.
    dark_below: Mat,
    /// The frame's grey level.
    grey: Mat,
    /// |frame - gel| per channel, then its grey level.
    diff_rgb: Mat,
    diff_grey: Mat,
    /// 255 where a marker darkens the gel.
    marker_mask: Mat,
    /// 255 where the colour differs from the gel (and is not a marker).
    contact_raw: Mat,
    changed: Mat,
    guard: Mat,
    union: Mat,
    regions: Regions,
    pieces: Regions,
    member: Vec<u8>,
    /// Pixels of the contact's edge band, and a mark on each (cleared after).
    edge_band: Vec<u32>,
    in_band: Vec<u8>,
    guard_kernel: Mat,
    boundary: Vector<Point>,
    hull: Vector<Point>,
}

impl Segmenter {
    /// Prepares the segmentation against `reference_rgb` (a frame without
    /// contact, markers at rest).
    pub(crate) fn new(
        reference_rgb: &[u8],
        params: SegmentationParams,
    ) -> Result<Segmenter, TactileError> {
        let gel_rgb = close_markers(reference_rgb)?;
        let mut gel_grey = Mat::default();
        imgproc::cvt_color_def(&gel_rgb, &mut gel_grey, imgproc::COLOR_RGB2GRAY)?;
        let mut dark_below = Mat::default();
        gel_grey.convert_to(&mut dark_below, CV_8U, params.marker_dark_ratio, 0.0)?;
        // The reference's markers, grown by how far they move under load:
        // the lighting is tracked on the gel outside them.
        let flat = Mat::new_rows_cols_with_data(HEIGHT as i32, 3 * WIDTH as i32, reference_rgb)?;
        let mut reference_grey = Mat::default();
        imgproc::cvt_color_def(
            &flat.reshape(3, HEIGHT as i32)?,
            &mut reference_grey,
            imgproc::COLOR_RGB2GRAY,
        )?;
        let mut reference_markers = Mat::default();
        opencv::core::compare(&reference_grey, &dark_below, &mut reference_markers, CMP_LT)?;
        let clearance = 2 * crate::lighting::MARKER_CLEARANCE_PX + 1;
        let mut near_marker = Mat::default();
        imgproc::dilate(
            &reference_markers,
            &mut near_marker,
            &imgproc::get_structuring_element(
                imgproc::MORPH_RECT,
                Size::new(clearance, clearance),
                Point::new(-1, -1),
            )?,
            Point::new(-1, -1),
            1,
            BORDER_CONSTANT,
            Scalar::all(0.0),
        )?;
        let lighting = LightingTracker::new(reference_rgb, near_marker.data_bytes()?, WIDTH);
        let side = 2 * params.marker_guard_px.max(0) + 1;
        Ok(Segmenter {
            params,
            reference_gel_rgb: gel_rgb.clone(),
            applied_gain: [1.0; 3],
            lighting,
            gel_rgb,
            gel_grey,
            dark_below,
            grey: Mat::default(),
            diff_rgb: Mat::default(),
            diff_grey: Mat::default(),
            marker_mask: Mat::default(),
            contact_raw: Mat::default(),
            changed: Mat::default(),
            guard: Mat::default(),
            union: Mat::default(),
            regions: Regions::default(),
            pieces: Regions::default(),
            member: Vec::new(),
            edge_band: Vec::new(),
            in_band: vec![0; PIXELS],
            guard_kernel: imgproc::get_structuring_element(
                imgproc::MORPH_RECT,
                Size::new(side, side),
                Point::new(-1, -1),
            )?,
            boundary: Vector::new(),
            hull: Vector::new(),
        })
    }

    /// The gel's grey level at each pixel (markers closed over).
    pub(crate) fn gel_grey(&self) -> Result<&[u8], TactileError> {
        Ok(self.gel_grey.data_bytes()?)
    }

    /// The last classified frame's grey level at each pixel.
    pub(crate) fn grey(&self) -> Result<&[u8], TactileError> {
        Ok(self.grey.data_bytes()?)
    }

    /// 255 on the last classified frame's marker pixels.
    pub(crate) fn marker_mask(&self) -> Result<&[u8], TactileError> {
        Ok(self.marker_mask.data_bytes()?)
    }

    /// Classifies each pixel of `rgb` (320 x 240 RGB8) as marker, contact or gel:
    /// a marker where its grey level is below `marker_dark_ratio` of the gel's,
    /// contact where the grey level of its per-channel difference from the gel
    /// exceeds `contact_threshold` (and it is no marker).
    pub(crate) fn classify(&mut self, rgb: &[u8]) -> Result<(), TactileError> {
        // The bytes as a 240 x 960 single-channel image, viewed as 240 x 320 RGB.
        let flat = Mat::new_rows_cols_with_data(HEIGHT as i32, 3 * WIDTH as i32, rgb)?;
        let frame = flat.reshape(3, HEIGHT as i32)?;
        self.lighting.update(rgb);
        let gain = self.lighting.gain();
        if gain
            .iter()
            .zip(&self.applied_gain)
            .any(|(g, a)| (g - a).abs() >= REFRESH_STEP)
        {
            self.rescale_gel(gain)?;
        }
        imgproc::cvt_color_def(&frame, &mut self.grey, imgproc::COLOR_RGB2GRAY)?;
        opencv::core::compare(&self.grey, &self.dark_below, &mut self.marker_mask, CMP_LT)?;
        opencv::core::absdiff(&frame, &self.gel_rgb, &mut self.diff_rgb)?;
        imgproc::cvt_color_def(&self.diff_rgb, &mut self.diff_grey, imgproc::COLOR_RGB2GRAY)?;
        imgproc::threshold(
            &self.diff_grey,
            &mut self.changed,
            f64::from(self.params.contact_threshold),
            255.0,
            imgproc::THRESH_BINARY,
        )?;
        // Saturating: 255 - 255 = 0 on markers.
        opencv::core::subtract_def(&self.changed, &self.marker_mask, &mut self.contact_raw)?;
        Ok(())
    }

    /// Each light's gain relative to the reference, as tracked.
    pub(crate) fn lighting_gain(&self) -> [f64; 3] {
        self.lighting.gain()
    }

    /// The gel, its grey level and the marker threshold at the lights' `gain`.
    fn rescale_gel(&mut self, gain: [f64; 3]) -> Result<(), TactileError> {
        opencv::core::multiply(
            &self.reference_gel_rgb,
            &Scalar::new(gain[0], gain[1], gain[2], 0.0),
            &mut self.gel_rgb,
            1.0,
            -1,
        )?;
        imgproc::cvt_color_def(&self.gel_rgb, &mut self.gel_grey, imgproc::COLOR_RGB2GRAY)?;
        self.gel_grey.convert_to(
            &mut self.dark_below,
            CV_8U,
            self.params.marker_dark_ratio,
            0.0,
        )?;
        self.applied_gain = gain;
        Ok(())
    }

    /// Finds the largest contact region in the last classified frame and fits
    /// its strip; `None` when no region is large enough.
    pub(crate) fn contact(&mut self) -> Result<Option<ContactEllipse>, TactileError> {
        imgproc::dilate(
            &self.marker_mask,
            &mut self.guard,
            &self.guard_kernel,
            Point::new(-1, -1),
            1,
            BORDER_CONSTANT,
            Scalar::all(0.0),
        )?;
        opencv::core::bitwise_or_def(&self.contact_raw, &self.guard, &mut self.union)?;
        let guard = self.guard.data_bytes()?;
        let union = self.union.data_bytes()?;
        let contact_raw = self.contact_raw.data_bytes()?;
        self.regions.label(union, WIDTH);
        // Contact pixels (off the markers' guard) per region.
        let mut contact_px = vec![0usize; self.regions.regions.len()];
        for (run, &region) in self.regions.runs.iter().zip(&self.regions.run_region) {
            let row = run.row as usize * WIDTH;
            let span = row + run.start as usize..row + run.end as usize;
            contact_px[region as usize] += contact_raw[span.clone()]
                .iter()
                .zip(&guard[span])
                .filter(|(c, g)| **c != 0 && **g == 0)
                .count();
        }
        let Some((best, &pixels)) = contact_px.iter().enumerate().max_by_key(|(_, n)| **n) else {
            return Ok(None);
        };
        if pixels < self.params.min_contact_px {
            return Ok(None);
        }
        let region = self.regions.regions[best];
        let (left, top) = (region.left as usize, region.top as usize);
        let width = (region.right - region.left + 1) as usize;
        let height = (region.bottom - region.top + 1) as usize;
        // The region's own pixels, in its bounding box.
        self.member.clear();
        self.member.resize(width * height, 0);
        for (run, &r) in self.regions.runs.iter().zip(&self.regions.run_region) {
            if r as usize == best {
                let row = (run.row as usize - top) * width;
                self.member[row + run.start as usize - left..row + run.end as usize - left].fill(1);
            }
        }
        // Its contact pixels, and of those the pieces of at least
        // MIN_PIECE_PX (a noise pixel or a marker rim's speck next to a guard
        // would stretch the hull).
        let is_contact = |j: usize| contact_raw[j] != 0 && guard[j] == 0;
        for row in 0..height {
            for col in 0..width {
                let k = row * width + col;
                if self.member[k] != 0 && !is_contact((top + row) * WIDTH + left + col) {
                    self.member[k] = 0;
                }
            }
        }
        self.pieces.label(&self.member, width);
        for (run, &r) in self.pieces.runs.iter().zip(&self.pieces.run_region) {
            if self.pieces.regions[r as usize].area >= MIN_PIECE_PX {
                let row = run.row as usize * width;
                self.member[row + run.start as usize..row + run.end as usize].fill(2);
            }
        }
        // Boundary: contact pixels of the region with a 4-neighbour that is
        // not contact (gel, a marker's guard or the image's edge). Their convex
        // hull is the imprint with the notches markers cut into it filled (a
        // pressed cable or face leaves a convex imprint).
        self.boundary.clear();
        let mut moments = Moments::default();
        let diff = self.diff_grey.data_bytes()?;
        let (mut edge_contact, mut interior_sum, mut interior_n) = (0.0, 0.0, 0.0);
        for row in top..top + height {
            for col in left..left + width {
                let i = row * WIDTH + col;
                if self.member[(row - top) * width + col - left] != 2 {
                    continue;
                }
                moments.add(col as f64, row as f64);
                let on_edge = col == 0
                    || col + 1 == WIDTH
                    || row == 0
                    || row + 1 == HEIGHT
                    || !is_contact(i - 1)
                    || !is_contact(i + 1)
                    || !is_contact(i - WIDTH)
                    || !is_contact(i + WIDTH);
                if on_edge {
                    self.boundary.push(Point::new(col as i32, row as i32));
                    // The edge band: this pixel and its gel neighbours, each once.
                    self.edge_band.push(i as u32);
                    for j in [i.wrapping_sub(1), i + 1, i.wrapping_sub(WIDTH), i + WIDTH] {
                        if j < PIXELS && !is_contact(j) && guard[j] == 0 && self.in_band[j] == 0 {
                            self.in_band[j] = 1;
                            self.edge_band.push(j as u32);
                        }
                    }
                    edge_contact += 1.0;
                } else {
                    interior_sum += f64::from(diff[i]);
                    interior_n += 1.0;
                }
            }
        }
        // Sub-pixel area: the band's coverage read from how far each pixel
        // differs from the gel, as a fraction of the imprint's interior, less
        // the band's contact pixels the hull counts whole (a binary edge moves
        // a whole row at once as a straight strip widens).
        let full = if interior_n > 0.0 {
            interior_sum / interior_n
        } else {
            0.0
        };
        let mut band_coverage = 0.0;
        for &j in &self.edge_band {
            self.in_band[j as usize] = 0;
            if full > 0.0 {
                band_coverage += (f64::from(diff[j as usize]) / full).min(1.0);
            }
        }
        self.edge_band.clear();
        let edge_correction_px = if full > 0.0 {
            band_coverage - edge_contact
        } else {
            0.0
        };
        let fitted = if self.boundary.len() >= 3 {
            imgproc::convex_hull(&self.boundary, &mut self.hull, false, true)?;
            strip_from_hull(
                &self.hull,
                guard,
                edge_correction_px,
                moments.mean(),
                pixels,
            )?
        } else {
            None
        };
        Ok(Some(fitted.unwrap_or_else(|| moments.strip(pixels))))
    }
}

/// The contact strip of the convex hull of its pixels' centres: the hull grown
/// by half a pixel (pixel centres lie half a pixel inside the imprint's edge)
/// gives the area; the hull's own moments give the centre and the principal
/// axis; its extents along and across that axis the half-length and
/// half-width. `None` when the hull is degenerate (a line of pixels).
fn strip_from_hull(
    hull: &Vector<Point>,
    guard: &[u8],
    edge_correction_px: f64,
    pixel_mean: Vector2<f64>,
    pixels: usize,
) -> Result<Option<ContactEllipse>, TactileError> {
    let m = imgproc::moments(hull, false)?;
    if m.m00 < 1.0 {
        return Ok(None);
    }
    let center = Vector2::new(m.m10 / m.m00, m.m01 / m.m00);
    let (xx, xy, yy) = (m.mu20 / m.m00, m.mu11 / m.m00, m.mu02 / m.m00);
    let angle = 0.5 * (2.0 * xy).atan2(xx - yy);
    let (axis, across) = (
        Vector2::new(angle.cos(), angle.sin()),
        Vector2::new(-angle.sin(), angle.cos()),
    );
    let (mut s_lo, mut s_hi, mut t_lo, mut t_hi) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    let mut perimeter = 0.0;
    let n = hull.len();
    for k in 0..n {
        let p = hull.get(k)?;
        let q = hull.get((k + 1) % n)?;
        let v = Vector2::new(f64::from(p.x), f64::from(p.y));
        perimeter += (Vector2::new(f64::from(q.x), f64::from(q.y)) - v).norm();
        let d = v - center;
        let (s, t) = (d.dot(&axis), d.dot(&across));
        s_lo = s_lo.min(s);
        s_hi = s_hi.max(s);
        t_lo = t_lo.min(t);
        t_hi = t_hi.max(t);
    }
    // A convex polygon grown by r gains perimeter * r + pi r^2.
    let area_px = m.m00 + 0.5 * perimeter + std::f64::consts::PI * 0.25;
    let half_width = 0.5 * (t_hi - t_lo) + 0.5;
    // Each end of the pressed stretch: half a width inside a round end, or,
    // where the strip runs off the pad (its hull meets the image's edge within
    // a width of that end), the middle of the hull's vertices on the edge.
    let on_border = |p: &Point| {
        p.x <= BORDER_PX
            || p.y <= BORDER_PX
            || p.x >= WIDTH as i32 - 1 - BORDER_PX
            || p.y >= HEIGHT as i32 - 1 - BORDER_PX
    };
    // Per end: the hull's vertices on the edge, their mean along the axis and
    // their extent across it.
    let mut ends = [EdgeChord::default(); 2];
    for k in 0..n {
        let p = hull.get(k)?;
        if on_border(&p) {
            let d = Vector2::new(f64::from(p.x), f64::from(p.y)) - center;
            let s = d.dot(&axis);
            let end = if s < s_lo + 2.0 * half_width {
                &mut ends[0]
            } else if s > s_hi - 2.0 * half_width {
                &mut ends[1]
            } else {
                continue;
            };
            end.add(s, d.dot(&across));
        }
    }
    // The edge cuts the strip across its whole width only where the cable
    // runs off the pad; a round end merely clipped leaves a shorter chord.
    let width = 2.0 * half_width;
    // An end of a narrow strip that stops at a marker's guard may go on under
    // the marker: the
    // stretch is taken to end half-way across the guard (the least error
    // whatever the hidden length).
    let t_mid = 0.5 * (t_lo + t_hi);
    let hidden = |s_end: f64, sign: f64| {
        let at = |k: f64| {
            let p = center + axis * (s_end + sign * k) + across * t_mid;
            let (col, row) = (p.x.round(), p.y.round());
            (col >= 0.0 && row >= 0.0 && col < WIDTH as f64 && row < HEIGHT as f64)
                && guard[row as usize * WIDTH + col as usize] != 0
        };
        // Only a strip narrower than a marker can hide its whole end under one.
        if width > 2.0 * spec::MARKER_RADIUS_M / spec::M_PER_PX
            || !(1..=OCCLUDED_GAP_PX).any(|k| at(f64::from(k)))
        {
            return None;
        }
        let run = (1..=MAX_OCCLUSION_PX)
            .take_while(|k| at(f64::from(*k)) || *k <= OCCLUDED_GAP_PX)
            .count();
        Some(s_end + sign * 0.5 * run as f64)
    };
    let end_lo = ends[0]
        .cut_s(width)
        .or_else(|| hidden(s_lo, -1.0))
        .unwrap_or(s_lo - 0.5 + half_width);
    let end_hi = ends[1]
        .cut_s(width)
        .or_else(|| hidden(s_hi, 1.0))
        .unwrap_or(s_hi + 0.5 - half_width);
    let mid_s = if end_hi > end_lo {
        0.5 * (end_lo + end_hi)
    } else {
        0.5 * (s_lo + s_hi)
    };
    let mid = center + axis * mid_s + across * (pixel_mean - center).dot(&across);
    Ok(Some(ContactEllipse {
        center_m: pixel_to_pad_m(&mid),
        angle_rad: normalize_axis_angle(angle),
        semi_major_m: (0.5 * (s_hi - s_lo) + 0.5) * spec::M_PER_PX,
        semi_minor_m: half_width * spec::M_PER_PX,
        imprint_area_m2: (area_px + edge_correction_px).max(0.0) * spec::M_PER_PX * spec::M_PER_PX,
        pixels,
    }))
}

/// Smallest piece of a contact region's contact pixels that shapes its hull,
/// px.
const MIN_PIECE_PX: usize = 12;
/// A guard pixel this close beyond an end of the strip, px, hides that end.
const OCCLUDED_GAP_PX: i32 = 2;
/// Longest stretch of guard looked across beyond a hidden end, px (a marker's
/// diameter and its guard).
const MAX_OCCLUSION_PX: i32 = 24;
/// A hull vertex this close to the image's edge, px, lies on it.
const BORDER_PX: i32 = 1;
/// Fraction of the strip's width the image's edge must cut across for the
/// strip to be taken as running off the pad there.
const CUT_MIN_CHORD: f64 = 0.8;

/// The hull's vertices on the image's edge at one end of the strip.
#[derive(Debug, Clone, Copy)]
struct EdgeChord {
    n: f64,
    sum_s: f64,
    t_lo: f64,
    t_hi: f64,
}

impl Default for EdgeChord {
    fn default() -> Self {
        Self {
            n: 0.0,
            sum_s: 0.0,
            t_lo: f64::MAX,
            t_hi: f64::MIN,
        }
    }
}

impl EdgeChord {
    fn add(&mut self, s: f64, t: f64) {
        self.n += 1.0;
        self.sum_s += s;
        self.t_lo = self.t_lo.min(t);
        self.t_hi = self.t_hi.max(t);
    }

    /// Where the pressed stretch ends along the axis when the edge cuts the
    /// strip across (the chord's middle), px; `None` when it does not.
    fn cut_s(&self, width_px: f64) -> Option<f64> {
        (self.n > 0.0 && self.t_hi - self.t_lo + 1.0 >= CUT_MIN_CHORD * width_px)
            .then(|| self.sum_s / self.n)
    }
}

/// Sums of a region's pixel coordinates and their products, px.
#[derive(Debug, Default)]
struct Moments {
    n: f64,
    sx: f64,
    sy: f64,
    sxx: f64,
    sxy: f64,
    syy: f64,
}

impl Moments {
    /// The pixels' mean, px.
    fn mean(&self) -> Vector2<f64> {
        let n = self.n.max(1.0);
        Vector2::new(self.sx / n, self.sy / n)
    }

    fn add(&mut self, x: f64, y: f64) {
        self.n += 1.0;
        self.sx += x;
        self.sy += y;
        self.sxx += x * x;
        self.sxy += x * y;
        self.syy += y * y;
    }

    /// The strip of the pixels' second moments (the fallback when their hull
    /// is degenerate): a uniform strip of half-length a has variance a^2 / 3
    /// along it.
    fn strip(&self, pixels: usize) -> ContactEllipse {
        let n = self.n.max(1.0);
        let mean = Vector2::new(self.sx / n, self.sy / n);
        let xx = self.sxx / n - mean.x * mean.x;
        let xy = self.sxy / n - mean.x * mean.y;
        let yy = self.syy / n - mean.y * mean.y;
        let half = (xx - yy) / 2.0;
        let root = (half * half + xy * xy).sqrt();
        let major_var = ((xx + yy) / 2.0 + root).max(0.0);
        let minor_var = ((xx + yy) / 2.0 - root).max(0.0);
        ContactEllipse {
            center_m: pixel_to_pad_m(&mean),
            angle_rad: normalize_axis_angle(0.5 * (2.0 * xy).atan2(xx - yy)),
            semi_major_m: (3.0 * major_var).sqrt() * spec::M_PER_PX,
            semi_minor_m: (3.0 * minor_var).sqrt() * spec::M_PER_PX,
            imprint_area_m2: n * spec::M_PER_PX * spec::M_PER_PX,
            pixels,
        }
    }
}

/// The gel's colour without the markers: a morphological closing of each
/// channel with a square a little wider than a marker.
fn close_markers(reference_rgb: &[u8]) -> Result<Mat, TactileError> {
    let side = (2.0 * spec::MARKER_RADIUS_M / spec::M_PER_PX).ceil() as i32 + 5;
    let kernel = imgproc::get_structuring_element(
        imgproc::MORPH_RECT,
        Size::new(side, side),
        Point::new(-1, -1),
    )?;
    let flat = Mat::new_rows_cols_with_data(HEIGHT as i32, 3 * WIDTH as i32, reference_rgb)?;
    let src = flat.reshape(3, HEIGHT as i32)?;
    let mut closed = Mat::default();
    imgproc::morphology_ex(
        &src,
        &mut closed,
        imgproc::MORPH_CLOSE,
        &kernel,
        Point::new(-1, -1),
        1,
        opencv::core::BORDER_REPLICATE,
        Scalar::all(0.0),
    )?;
    Ok(closed)
}
