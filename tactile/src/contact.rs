//! Contact: background subtraction against the gel without markers, a
//! threshold, the largest contact region, an ellipse fit.

use nalgebra::Vector2;
use opencv::core::{Mat, Point, Point2f, Size, Vector, BORDER_CONSTANT, CV_32S};
use opencv::imgproc;
use opencv::prelude::*;
use serde::{Deserialize, Serialize};

use crate::image::{normalize_axis_angle, pixel_to_pad_m, HEIGHT, PIXELS, WIDTH};
use crate::TactileError;
use cablebt_core::spec::tactile as spec;

/// Thresholds of the contact and marker segmentation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentationParams {
    /// A pixel is in contact when its colour differs from the gel's by more than
    /// this, summed over the three channels, grey levels (40: about 10 sigma of
    /// the spec's pixel noise summed over three channels).
    pub contact_threshold: u16,
    /// A pixel belongs to a marker when its summed brightness is below this
    /// fraction of the gel's.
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
            contact_threshold: 40,
            marker_dark_ratio: 0.6,
            marker_guard_px: 2,
            min_contact_px: 40,
        }
    }
}

/// The fitted contact ellipse, in the pad frame P.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactEllipse {
    /// Centre, m.
    pub center_m: Vector2<f64>,
    /// Major axis from +x toward +y, rad, in (-pi/2, pi/2].
    pub angle_rad: f64,
    /// Semi-major axis, m.
    pub semi_major_m: f64,
    /// Semi-minor axis, m.
    pub semi_minor_m: f64,
    /// Pixels classified as contact in the region (markers' pixels excluded).
    pub pixels: usize,
}

impl ContactEllipse {
    /// The ellipse's area, m^2.
    pub fn area_m2(&self) -> f64 {
        std::f64::consts::PI * self.semi_major_m * self.semi_minor_m
    }
}

/// The gel without markers, derived from a reference frame, and the buffers of
/// the per-frame segmentation.
pub(crate) struct Segmenter {
    params: SegmentationParams,
    /// The gel's colour with the markers closed over, RGB8.
    gel_rgb: Vec<u8>,
    /// Its summed brightness, per pixel.
    gel_sum: Vec<u16>,
    /// 255 where a marker darkens the gel.
    pub(crate) marker_mask: Vec<u8>,
    /// 255 where the colour differs from the gel (and is not a marker).
    contact_raw: Vec<u8>,
    guard: Mat,
    union: Vec<u8>,
    labels: Mat,
    stats: Mat,
    centroids: Mat,
    guard_kernel: Mat,
    boundary: Vector<Point2f>,
}

impl Segmenter {
    /// Prepares the segmentation against `reference_rgb` (a frame without
    /// contact, markers at rest).
    pub(crate) fn new(
        reference_rgb: &[u8],
        params: SegmentationParams,
    ) -> Result<Segmenter, TactileError> {
        let gel_rgb = close_markers(reference_rgb)?;
        let gel_sum = gel_rgb
            .chunks_exact(3)
            .map(|p| u16::from(p[0]) + u16::from(p[1]) + u16::from(p[2]))
            .collect();
        let side = 2 * params.marker_guard_px.max(0) + 1;
        Ok(Segmenter {
            params,
            gel_rgb,
            gel_sum,
            marker_mask: vec![0; PIXELS],
            contact_raw: vec![0; PIXELS],
            guard: Mat::default(),
            union: vec![0; PIXELS],
            labels: Mat::default(),
            stats: Mat::default(),
            centroids: Mat::default(),
            guard_kernel: imgproc::get_structuring_element(
                imgproc::MORPH_RECT,
                Size::new(side, side),
                Point::new(-1, -1),
            )?,
            boundary: Vector::new(),
        })
    }

    /// The gel's summed brightness at each pixel (markers closed over).
    pub(crate) fn gel_sum(&self) -> &[u16] {
        &self.gel_sum
    }

    /// Classifies each pixel of `rgb` as marker, contact or gel.
    pub(crate) fn classify(&mut self, rgb: &[u8]) {
        let threshold = self.params.contact_threshold;
        // ratio in 1/1024 to stay in integers.
        let dark_ratio = (self.params.marker_dark_ratio * 1024.0).round() as u32;
        for (i, (now, gel)) in rgb
            .chunks_exact(3)
            .zip(self.gel_rgb.chunks_exact(3))
            .enumerate()
        {
            let sum = u32::from(now[0]) + u32::from(now[1]) + u32::from(now[2]);
            let dark = sum * 1024 < dark_ratio * u32::from(self.gel_sum[i]);
            let diff = u16::from(now[0].abs_diff(gel[0]))
                + u16::from(now[1].abs_diff(gel[1]))
                + u16::from(now[2].abs_diff(gel[2]));
            self.marker_mask[i] = if dark { 255 } else { 0 };
            self.contact_raw[i] = if !dark && diff > threshold { 255 } else { 0 };
        }
    }

    /// Finds the largest contact region in the last classified frame and fits
    /// its ellipse; `None` when no region is large enough.
    pub(crate) fn contact(&mut self) -> Result<Option<ContactEllipse>, TactileError> {
        let markers = Mat::new_rows_cols_with_data(HEIGHT as i32, WIDTH as i32, &self.marker_mask)?;
        imgproc::dilate(
            &markers,
            &mut self.guard,
            &self.guard_kernel,
            Point::new(-1, -1),
            1,
            BORDER_CONSTANT,
            Scalar::all(0.0),
        )?;
        let guard = self.guard.data_typed::<u8>()?;
        for ((u, &c), &g) in self.union.iter_mut().zip(&self.contact_raw).zip(guard) {
            *u = c | g;
        }
        let union = Mat::new_rows_cols_with_data(HEIGHT as i32, WIDTH as i32, &self.union)?;
        let count = imgproc::connected_components_with_stats(
            &union,
            &mut self.labels,
            &mut self.stats,
            &mut self.centroids,
            8,
            CV_32S,
        )?;
        let labels = self.labels.data_typed::<i32>()?;
        // Contact pixels (off the markers' guard) per region.
        let mut contact_px = vec![0usize; count.max(1) as usize];
        for ((&label, &c), &g) in labels.iter().zip(&self.contact_raw).zip(guard) {
            if c != 0 && g == 0 {
                contact_px[label as usize] += 1;
            }
        }
        let Some((best, &pixels)) = contact_px
            .iter()
            .enumerate()
            .skip(1)
            .max_by_key(|(_, n)| **n)
        else {
            return Ok(None);
        };
        if pixels < self.params.min_contact_px {
            return Ok(None);
        }
        let best = best as i32;
        let left = *self.stats.at_2d::<i32>(best, imgproc::CC_STAT_LEFT)? as usize;
        let top = *self.stats.at_2d::<i32>(best, imgproc::CC_STAT_TOP)? as usize;
        let width = *self.stats.at_2d::<i32>(best, imgproc::CC_STAT_WIDTH)? as usize;
        let height = *self.stats.at_2d::<i32>(best, imgproc::CC_STAT_HEIGHT)? as usize;
        // Boundary: contact pixels of the region next to plain gel (not next to
        // a marker's guard, not at the image's edge).
        self.boundary.clear();
        let (mut n, mut sx, mut sy, mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        for row in top..top + height {
            for col in left..left + width {
                let i = row * WIDTH + col;
                if labels[i] != best || self.contact_raw[i] == 0 || guard[i] != 0 {
                    continue;
                }
                let (x, y) = (col as f64, row as f64);
                n += 1.0;
                sx += x;
                sy += y;
                sxx += x * x;
                sxy += x * y;
                syy += y * y;
                let outside = |j: usize| self.union[j] == 0;
                let on_edge = (col > 0 && outside(i - 1))
                    || (col + 1 < WIDTH && outside(i + 1))
                    || (row > 0 && outside(i - WIDTH))
                    || (row + 1 < HEIGHT && outside(i + WIDTH));
                if on_edge {
                    self.boundary.push(Point2f::new(col as f32, row as f32));
                }
            }
        }
        let moments = Moments {
            n,
            mean: Vector2::new(sx / n, sy / n),
            xx: sxx / n - (sx / n).powi(2),
            xy: sxy / n - (sx / n) * (sy / n),
            yy: syy / n - (sy / n).powi(2),
        };
        let fitted = if self.boundary.len() >= 6 {
            let rect = imgproc::fit_ellipse(&self.boundary)?;
            ellipse_from_rect(&rect, pixels)
        } else {
            None
        };
        Ok(Some(fitted.unwrap_or_else(|| moments.ellipse(pixels))))
    }
}

use opencv::core::Scalar;

/// Second moments of a region's pixels, px.
struct Moments {
    n: f64,
    mean: Vector2<f64>,
    xx: f64,
    xy: f64,
    yy: f64,
}

impl Moments {
    /// The ellipse of equal second moments (the fallback when too little of the
    /// boundary is visible to fit).
    fn ellipse(&self, pixels: usize) -> ContactEllipse {
        let half = (self.xx - self.yy) / 2.0;
        let root = (half * half + self.xy * self.xy).sqrt();
        let major_var = ((self.xx + self.yy) / 2.0 + root).max(0.0);
        let minor_var = ((self.xx + self.yy) / 2.0 - root).max(0.0);
        let _ = self.n;
        ContactEllipse {
            center_m: pixel_to_pad_m(&self.mean),
            angle_rad: normalize_axis_angle(0.5 * (2.0 * self.xy).atan2(self.xx - self.yy)),
            // A uniform ellipse of semi-axis a has variance a^2 / 4 along it.
            semi_major_m: 2.0 * major_var.sqrt() * spec::M_PER_PX,
            semi_minor_m: 2.0 * minor_var.sqrt() * spec::M_PER_PX,
            pixels,
        }
    }
}

/// The contact ellipse of OpenCV's fitted rectangle; the boundary pixels lie
/// half a pixel inside the edge, so each semi-axis gains half a pixel. `None`
/// when the fit is degenerate.
fn ellipse_from_rect(rect: &opencv::core::RotatedRect, pixels: usize) -> Option<ContactEllipse> {
    let (w, h) = (f64::from(rect.size.width), f64::from(rect.size.height));
    let center = Vector2::new(f64::from(rect.center.x), f64::from(rect.center.y));
    let diagonal = ((WIDTH * WIDTH + HEIGHT * HEIGHT) as f64).sqrt();
    if !(w.is_finite() && h.is_finite() && center.x.is_finite() && center.y.is_finite())
        || w.max(h) > 2.0 * diagonal
        || w.min(h) <= 0.0
    {
        return None;
    }
    // OpenCV's angle turns the rectangle's width side from +x toward +y.
    let mut angle_deg = f64::from(rect.angle);
    if h > w {
        angle_deg += 90.0;
    }
    Some(ContactEllipse {
        center_m: pixel_to_pad_m(&center),
        angle_rad: normalize_axis_angle(angle_deg.to_radians()),
        semi_major_m: (w.max(h) / 2.0 + 0.5) * spec::M_PER_PX,
        semi_minor_m: (w.min(h) / 2.0 + 0.5) * spec::M_PER_PX,
        pixels,
    })
}

/// The gel's colour without the markers: a morphological closing of each
/// channel with a square a little wider than a marker.
fn close_markers(reference_rgb: &[u8]) -> Result<Vec<u8>, TactileError> {
    let side = (2.0 * spec::MARKER_RADIUS_M / spec::M_PER_PX).ceil() as i32 + 5;
    let kernel = imgproc::get_structuring_element(
        imgproc::MORPH_RECT,
        Size::new(side, side),
        Point::new(-1, -1),
    )?;
    let pixels: Vec<opencv::core::Vec3b> = reference_rgb
        .chunks_exact(3)
        .map(|p| opencv::core::Vec3b::from([p[0], p[1], p[2]]))
        .collect();
    let src = Mat::new_rows_cols_with_data(HEIGHT as i32, WIDTH as i32, &pixels)?;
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
    Ok(closed.data_bytes()?.to_vec())
}
