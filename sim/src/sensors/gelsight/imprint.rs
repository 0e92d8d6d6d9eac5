//! The imprint: the union of the contact elements' footprints, shaded as a
//! GelSight shows it, and the ground truth of the contact.
//!
//! Each element becomes a footprint in pixel coordinates: a capsule (a line
//! element's stretch widened to its width, or a point's disc) or a rectangle (a
//! patch). Consecutive line elements on one straight stretch with one width are
//! merged into one capsule first, consecutive patch cells along one row into
//! one rectangle (the same union, drawn once). Each footprint is rasterised
//! over the part of each row it can reach into a coverage buffer (anti-aliased
//! over one pixel, union by a sum saturating at 1, so tiles leave no seams) and
//! a slope buffer (the gel's normalised slope where that footprint presses
//! deepest); one pass then brightens and
//! shades the covered pixels.

use nalgebra::{Matrix2, Vector2};

use super::noise::light_directions;
use super::{GelSightModel, HEIGHT, WIDTH, normalize_axis_angle, pad_to_pixel};
use crate::snapshot::{PadContact, PadElementShape};
use cablebt_core::spec::tactile as spec;
use cablebt_hw::TactileGroundTruth;

/// Smallest total normal force that counts as contact, N.
const MIN_CONTACT_FORCE_N: f64 = 1e-6;

/// Smallest force-weighted spread of the contact (standard deviation along the
/// principal axis, m) that sets its orientation; below it the angle is 0.
const MIN_ORIENTING_SPREAD_M: f64 = 1e-4;

/// Narrowest footprint drawn, px (half-width).
const MIN_HALF_WIDTH_PX: f64 = 0.05;

/// One footprint in pixel coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Footprint {
    center_px: Vector2<f64>,
    /// Unit direction of its length.
    axis: Vector2<f64>,
    /// Half-length of its straight part (capsule) or side (rectangle), px.
    half_length_px: f64,
    /// Half-width (capsule radius, rectangle half-side), px.
    half_width_px: f64,
    /// A rectangle (a flat face: coverage only, no slope); else a capsule.
    flat: bool,
}

/// The per-frame buffers of the imprint's rasterisation, and the last
/// imprint's layer: a held contact barely moves between frames, so when the
/// footprints are the same to 1/16 px the layer is applied again instead of
/// rasterised anew.
#[derive(Debug, Clone, Default)]
pub(super) struct ImprintBuffer {
    footprints: Vec<Footprint>,
    /// Per pixel of the union's box: coverage, depth key, slope x, slope y.
    cells: Vec<[f32; 4]>,
    /// The footprints of the last layer, quantised.
    key: Vec<[i64; 6]>,
    key_next: Vec<[i64; 6]>,
    /// The last layer: pixel index and the change of each channel at unit gain.
    layer: Vec<(u32, [f32; 3])>,
    /// The last layer's area, m^2.
    layer_area_m2: f64,
}

/// Steps of the footprints' quantisation: 1/16 px, 1e-4 of a direction.
fn quantise(f: &Footprint) -> [i64; 6] {
    let q = |v: f64, step: f64| (v / step).round() as i64;
    [
        q(f.center_px.x, 1.0 / 16.0),
        q(f.center_px.y, 1.0 / 16.0),
        q(f.axis.y.atan2(f.axis.x), 1e-4),
        q(f.half_length_px, 1.0 / 16.0),
        q(f.half_width_px, 1.0 / 16.0),
        i64::from(f.flat),
    ]
}

impl ImprintBuffer {
    /// Brightens and shades the imprint of `contact` into `rgb` with the
    /// lights' `gain`; returns its area on the pad, m^2.
    pub(super) fn render(
        &mut self,
        rgb: &mut [u8],
        contact: &PadContact,
        model: &GelSightModel,
        gain: &[f64; 3],
    ) -> f64 {
        self.footprints.clear();
        collect_footprints(contact, model, &mut self.footprints);
        self.key_next.clear();
        self.key_next.extend(self.footprints.iter().map(quantise));
        if self.key_next != self.key {
            std::mem::swap(&mut self.key, &mut self.key_next);
            self.rebuild_layer(model);
        }
        let g = gain.map(|g| g as f32);
        for &(i, d) in &self.layer {
            let base = i as usize * 3;
            if let Some(px) = rgb.get_mut(base..base + 3) {
                for ((value, d), g) in px.iter_mut().zip(d).zip(g) {
                    *value = (f32::from(*value) + d * g + 0.5).clamp(0.0, 255.0) as u8;
                }
            }
        }
        self.layer_area_m2
    }

    /// Rasterises the footprints into the layer.
    fn rebuild_layer(&mut self, model: &GelSightModel) {
        self.layer.clear();
        self.layer_area_m2 = 0.0;
        if self.footprints.is_empty() {
            return;
        }
        // The union's bounding box, on the image.
        let (mut lo, mut hi) = (
            Vector2::repeat(f64::INFINITY),
            Vector2::repeat(f64::NEG_INFINITY),
        );
        for f in &self.footprints {
            let (a, b) = f.bounds();
            lo = lo.inf(&a);
            hi = hi.sup(&b);
        }
        let col0 = lo.x.floor().max(0.0) as usize;
        let row0 = lo.y.floor().max(0.0) as usize;
        let col1 = hi.x.ceil().min(WIDTH as f64 - 1.0);
        let row1 = hi.y.ceil().min(HEIGHT as f64 - 1.0);
        if col1 < col0 as f64 || row1 < row0 as f64 {
            return;
        }
        let (col1, row1) = (col1 as usize, row1 as usize);
        let w = col1 - col0 + 1;
        let h = row1 - row0 + 1;
        self.cells.clear();
        self.cells.resize(w * h, [0.0; 4]);
        for f in &self.footprints {
            f.rasterise((col0, row0, w, h), &mut self.cells);
        }
        let lights = light_directions();
        let mut covered = 0.0;
        for row in 0..h {
            for col in 0..w {
                let [cov, _, sx, sy] = self.cells[row * w + col].map(f64::from);
                if cov <= 0.0 {
                    continue;
                }
                covered += cov;
                let shade = lights.map(|light| {
                    (cov * (model.imprint_tint
                        + model.imprint_shading * (light.x * sx + light.y * sy)))
                        as f32
                });
                self.layer
                    .push((((row0 + row) * WIDTH + col0 + col) as u32, shade));
            }
        }
        self.layer_area_m2 = covered * spec::M_PER_PX * spec::M_PER_PX;
    }
}

impl Footprint {
    /// Its bounding box (with the anti-aliasing rim), px.
    fn bounds(&self) -> (Vector2<f64>, Vector2<f64>) {
        let (a, r) = (self.axis, self.half_width_px + 1.0);
        let l = self.half_length_px;
        let extent = match self.flat {
            false => Vector2::new(l * a.x.abs() + r, l * a.y.abs() + r),
            true => Vector2::new(
                l * a.x.abs() + (r - 1.0) * a.y.abs() + 1.0,
                l * a.y.abs() + (r - 1.0) * a.x.abs() + 1.0,
            ),
        };
        (self.center_px - extent, self.center_px + extent)
    }

    /// Draws it into the buffers of the box `(col0, row0, w, h)`: coverage by
    /// maximum, slope where it presses deepest.
    fn rasterise(&self, (col0, row0, w, h): (usize, usize, usize, usize), cells: &mut [[f32; 4]]) {
        let (lo, hi) = self.bounds();
        let c_lo = (lo.x.floor().max(col0 as f64) as usize).max(col0);
        let r_lo = (lo.y.floor().max(row0 as f64) as usize).max(row0);
        let c_hi = (hi.x.ceil() as i64).min((col0 + w) as i64 - 1);
        let r_hi = (hi.y.ceil() as i64).min((row0 + h) as i64 - 1);
        if c_hi < c_lo as i64 || r_hi < r_lo as i64 {
            return;
        }
        let (a, p) = (self.axis, Vector2::new(-self.axis.y, self.axis.x));
        let (hl, hw) = (self.half_length_px, self.half_width_px);
        // Only the part of each row the footprint (plus a pixel) can reach.
        let reach_s = hl + if self.flat { 0.0 } else { hw } + 1.0;
        let reach_t = hw + 1.0;
        for row in r_lo..=r_hi as usize {
            let dy = row as f64 - self.center_px.y;
            let Some((lo_s, hi_s)) = row_span(a.x, dy * a.y, reach_s) else {
                continue;
            };
            let Some((lo_t, hi_t)) = row_span(p.x, dy * p.y, reach_t) else {
                continue;
            };
            let first = (self.center_px.x + lo_s.max(lo_t)).ceil().max(c_lo as f64);
            let last = (self.center_px.x + hi_s.min(hi_t)).floor().min(c_hi as f64);
            if last < first {
                continue;
            }
            let row_cells = &mut cells[(row - row0) * w..(row - row0 + 1) * w];
            let (hw2_lim, inv_hw) = ((hw + 0.5) * (hw + 0.5), 1.0 / hw);
            for col in first as usize..=last as usize {
                let dx = col as f64 - self.center_px.x;
                let s = dx * a.x + dy * a.y;
                let t = dx * p.x + dy * p.y;
                let (cov, d, gx, gy) = if self.flat {
                    let (ds, dt) = (s.abs() - hl, t.abs() - hw);
                    if ds > 0.5 || dt > 0.5 {
                        continue;
                    }
                    let cov = (0.5 - ds).clamp(0.0, 1.0) * (0.5 - dt).clamp(0.0, 1.0);
                    (cov, 1.0, 0.0, 0.0)
                } else {
                    let qs = (s.abs() - hl).max(0.0);
                    let r2 = qs * qs + t * t;
                    if r2 > hw2_lim {
                        continue;
                    }
                    // Along the straight part the distance is |t|: no root.
                    let r = if qs == 0.0 { t.abs() } else { r2.sqrt() };
                    let cov = (0.5 + hw - r).clamp(0.0, 1.0);
                    let d = (1.0 - r2 * inv_hw * inv_hw).max(0.0);
                    let qs = qs * s.signum() * inv_hw;
                    let t = t * inv_hw;
                    (cov, d, a.x * qs + p.x * t, a.y * qs + p.y * t)
                };
                let Some(cell) = row_cells.get_mut(col - col0) else {
                    continue;
                };
                // Union: coverage adds up to 1, so footprints that tile (a
                // face's cells, a cable's stretches) leave no seams. The slope
                // is that of the footprint pressing deepest (on the rims, where
                // none presses, the most covering).
                cell[0] = (cell[0] + cov as f32).min(1.0);
                let key = (d + 1e-3 * cov) as f32;
                if key > cell[1] {
                    *cell = [cell[0], key, gx as f32, gy as f32];
                }
            }
        }
    }
}

/// The footprints of the pressing elements, px; consecutive line elements on
/// one straight stretch of one width merged.
fn collect_footprints(contact: &PadContact, model: &GelSightModel, out: &mut Vec<Footprint>) {
    let k = model.imprint_area_per_newton_m2;
    let px = spec::M_PER_PX;
    for e in &contact.points {
        let force = e.normal_force_n;
        if force <= 0.0 || !force.is_finite() {
            continue;
        }
        let center_px = pad_to_pixel(&e.position_in_pad_m);
        let disc_radius_m = (k * force / std::f64::consts::PI).sqrt();
        let footprint = match e.shape {
            PadElementShape::Point => Footprint {
                center_px,
                axis: Vector2::x(),
                half_length_px: 0.0,
                half_width_px: disc_radius_m / px,
                flat: false,
            },
            PadElementShape::Line {
                axis_in_pad,
                half_length_m,
                max_half_width_m,
            } => {
                let axis = axis_in_pad.try_normalize(1e-12).unwrap_or_else(Vector2::x);
                let half_width_m = if half_length_m > 0.0 {
                    k * force / (4.0 * half_length_m)
                } else {
                    disc_radius_m
                };
                Footprint {
                    center_px,
                    axis,
                    half_length_px: half_length_m.max(0.0) / px,
                    half_width_px: half_width_m.min(max_half_width_m.max(0.0)) / px,
                    flat: false,
                }
            }
            PadElementShape::Patch {
                axis_in_pad,
                half_size_m,
            } => {
                let (hl, hw) = (half_size_m.x.max(0.0) / px, half_size_m.y.max(0.0) / px);
                Footprint {
                    center_px,
                    axis: axis_in_pad.try_normalize(1e-12).unwrap_or_else(Vector2::x),
                    half_length_px: hl,
                    half_width_px: hw,
                    flat: true,
                }
            }
        };
        if footprint.half_width_px < MIN_HALF_WIDTH_PX {
            continue;
        }
        if let Some(last) = out.last_mut()
            && last.merges_with(&footprint)
        {
            let l = last.half_length_px + footprint.half_length_px;
            let start = last.center_px - last.axis * last.half_length_px;
            last.center_px = start + last.axis * l;
            last.half_length_px = l;
            continue;
        }
        out.push(footprint);
    }
}

impl Footprint {
    /// Whether `next` continues this capsule: same width and direction, starting
    /// where this one's straight part ends.
    fn merges_with(&self, next: &Footprint) -> bool {
        self.flat == next.flat
            && self.half_length_px > 0.0
            && next.half_length_px > 0.0
            && self.axis.dot(&next.axis) > 0.999_999
            && (self.half_width_px - next.half_width_px).abs() <= 1e-3 * self.half_width_px
            && (self.center_px + self.axis * (self.half_length_px + next.half_length_px)
                - next.center_px)
                .norm()
                < 0.05
    }
}

/// The interval of `dx` where `|coef dx + offset| <= limit` (all of it when
/// `coef` is 0 and the offset is within the limit), or `None`.
fn row_span(coef: f64, offset: f64, limit: f64) -> Option<(f64, f64)> {
    if coef.abs() < 1e-12 {
        return (offset.abs() <= limit).then_some((f64::NEG_INFINITY, f64::INFINITY));
    }
    let (x0, x1) = ((-limit - offset) / coef, (limit - offset) / coef);
    Some((x0.min(x1), x0.max(x1)))
}

/// The ground truth of `contact` whose imprint covers `area_m2` of the pad.
pub(super) fn ground_truth(contact: &PadContact, area_m2: f64) -> TactileGroundTruth {
    let total_n: f64 = contact
        .points
        .iter()
        .map(|p| p.normal_force_n.max(0.0))
        .sum();
    let shear_n = contact.points.iter().map(|p| p.traction_n).sum();
    if total_n <= MIN_CONTACT_FORCE_N {
        return TactileGroundTruth {
            shear_n,
            ..TactileGroundTruth::default()
        };
    }
    let center_m = contact
        .points
        .iter()
        .map(|p| p.position_in_pad_m * p.normal_force_n.max(0.0))
        .sum::<Vector2<f64>>()
        / total_n;
    // Force-weighted second moment: the elements' spread plus each footprint's own.
    let mut m = Matrix2::zeros();
    let mut torque_nm = 0.0;
    for p in &contact.points {
        let d = p.position_in_pad_m - center_m;
        torque_nm += d.y * p.traction_n.x - d.x * p.traction_n.y;
        let wgt = p.normal_force_n.max(0.0) / total_n;
        m += d * d.transpose() * wgt;
        let own = |axis: Vector2<f64>, along2: f64, across2: f64| {
            let axis = axis.try_normalize(1e-12).unwrap_or_else(Vector2::x);
            let perp = Vector2::new(-axis.y, axis.x);
            axis * axis.transpose() * along2 + perp * perp.transpose() * across2
        };
        match p.shape {
            PadElementShape::Point => {}
            PadElementShape::Line {
                axis_in_pad,
                half_length_m,
                ..
            } => m += own(axis_in_pad, half_length_m * half_length_m / 3.0, 0.0) * wgt,
            PadElementShape::Patch {
                axis_in_pad,
                half_size_m,
            } => {
                m += own(
                    axis_in_pad,
                    half_size_m.x * half_size_m.x / 3.0,
                    half_size_m.y * half_size_m.y / 3.0,
                ) * wgt;
            }
        }
    }
    let (sxx, sxy, syy) = (m[(0, 0)], m[(0, 1)], m[(1, 1)]);
    let half_diff = (sxx - syy) / 2.0;
    let major_var = (sxx + syy) / 2.0 + (half_diff * half_diff + sxy * sxy).sqrt();
    let angle_rad = if major_var.sqrt() < MIN_ORIENTING_SPREAD_M {
        0.0
    } else {
        normalize_axis_angle(0.5 * (2.0 * sxy).atan2(sxx - syy))
    };
    TactileGroundTruth {
        contact: true,
        normal_force_n: total_n,
        shear_n,
        torque_nm,
        contact_center_m: center_m,
        contact_angle_rad: angle_rad,
        contact_area_m2: area_m2,
    }
}
