//! Markers: detect the dots, match them to the reference grid, track them from
//! frame to frame.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::image::{HEIGHT, WIDTH, pad_m_to_pixel};
use crate::regions::Regions;
use cablebt_core::spec::tactile as spec;

/// How markers are detected and matched.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MarkerParams {
    /// Smallest dot, as a fraction of a whole marker's area.
    pub min_area_fraction: f64,
    /// Largest dot, as a multiple of a whole marker's area.
    pub max_area_fraction: f64,
    /// A detection matches a marker when it lies within this distance of the
    /// marker's predicted position, as a fraction of the grid pitch.
    pub match_radius_pitch: f64,
    /// Markers lost for a frame are predicted from tracked neighbours within
    /// this distance, as a multiple of the pitch.
    pub neighbour_radius_pitch: f64,
}

impl Default for MarkerParams {
    fn default() -> Self {
        Self {
            min_area_fraction: 0.3,
            max_area_fraction: 2.5,
            match_radius_pitch: 0.45,
            neighbour_radius_pitch: 2.5,
        }
    }
}

/// Marker pitch, px.
pub(crate) fn pitch_px() -> f64 {
    spec::MARKER_PITCH_M / spec::M_PER_PX
}

/// The nominal grid of the spec, pixel coordinates, row by row.
pub(crate) fn nominal_grid_px() -> Vec<Vector2<f64>> {
    let (cols, rows) = spec::MARKER_GRID;
    let mut out = Vec::with_capacity((cols * rows) as usize);
    for row in 0..rows {
        for col in 0..cols {
            out.push(pad_m_to_pixel(&Vector2::new(
                (f64::from(col) - f64::from(cols - 1) / 2.0) * spec::MARKER_PITCH_M,
                (f64::from(row) - f64::from(rows - 1) / 2.0) * spec::MARKER_PITCH_M,
            )));
        }
    }
    out
}

/// Finds dark dots of about a marker's size; returns their centres (darkness
/// weighted, sub-pixel), pixel coordinates.
pub(crate) struct MarkerDetector {
    params: MarkerParams,
    regions: Regions,
}

impl MarkerDetector {
    pub(crate) fn new(params: MarkerParams) -> MarkerDetector {
        MarkerDetector {
            params,
            regions: Regions::default(),
        }
    }

    /// Dots in `marker_mask` (non-zero on marker pixels); centres weighted by
    /// how much darker than the gel (`gel_grey`) each pixel of `grey` is.
    pub(crate) fn detect(
        &mut self,
        marker_mask: &[u8],
        grey: &[u8],
        gel_grey: &[u8],
        out: &mut Vec<Vector2<f64>>,
    ) {
        out.clear();
        self.regions.label(marker_mask, WIDTH);
        let r = spec::MARKER_RADIUS_M / spec::M_PER_PX;
        let full = std::f64::consts::PI * r * r;
        let min_area = (self.params.min_area_fraction * full) as usize;
        let max_area = (self.params.max_area_fraction * full) as usize;
        for region in &self.regions.regions {
            if region.area < min_area || region.area > max_area {
                continue;
            }
            // A dot cut by the image's edge has a biased centre.
            if region.left == 0
                || region.top == 0
                || region.right as usize + 1 >= WIDTH
                || region.bottom as usize + 1 >= HEIGHT
            {
                continue;
            }
            // Darkness-weighted centre over the box grown by a pixel (the rim).
            let (mut sw, mut sx, mut sy) = (0i64, 0i64, 0i64);
            let (left, right) = (region.left as usize - 1, region.right as usize + 1);
            for row in region.top as usize - 1..=region.bottom as usize + 1 {
                let span = row * WIDTH + left..=row * WIDTH + right;
                let (mut w_row, mut wx_row) = (0i64, 0i64);
                for (k, (&now, &gel)) in grey[span.clone()].iter().zip(&gel_grey[span]).enumerate()
                {
                    let w = i64::from(gel.saturating_sub(now));
                    w_row += w;
                    wx_row += w * k as i64;
                }
                sw += w_row;
                sx += wx_row + w_row * left as i64;
                sy += w_row * row as i64;
            }
            if sw > 0 {
                let sw = sw as f64;
                out.push(Vector2::new(sx as f64 / sw, sy as f64 / sw));
            }
        }
    }
}

/// Follows each marker of the reference grid from frame to frame.
///
/// Each frame, every marker is predicted where it was last seen or, if it was
/// lost, at its rest position moved by the mean displacement of its tracked
/// neighbours; detections are then matched to predictions closest pair first,
/// each at most once, within the match radius. A marker hidden (under the
/// contact, by noise) stays lost until a dot shows up near its prediction.
#[derive(Debug, Clone)]
pub struct MarkerTracker {
    params: MarkerParams,
    /// Rest positions, px; `None` for a grid marker the reference lacks.
    rest_px: Vec<Option<Vector2<f64>>>,
    /// Positions in the latest frame, px; `None` where lost.
    current_px: Vec<Option<Vector2<f64>>>,
    predicted_px: Vec<Vector2<f64>>,
    pairs: Vec<(f64, usize, usize)>,
    taken: Vec<bool>,
}

impl MarkerTracker {
    /// A tracker over the grid markers found at `rest_px` (grid order, `None`
    /// where the reference has no dot).
    pub fn new(rest_px: Vec<Option<Vector2<f64>>>, params: MarkerParams) -> MarkerTracker {
        MarkerTracker {
            params,
            current_px: rest_px.clone(),
            predicted_px: Vec::with_capacity(rest_px.len()),
            rest_px,
            pairs: Vec::new(),
            taken: Vec::new(),
        }
    }

    /// Matches the reference's detections to the spec's grid: each nominal grid
    /// position takes the nearest detection within half a pitch.
    pub fn from_reference(detections: &[Vector2<f64>], params: MarkerParams) -> MarkerTracker {
        let rest = nominal_grid_px()
            .iter()
            .map(|nominal| {
                detections
                    .iter()
                    .map(|d| ((d - nominal).norm(), *d))
                    .filter(|(dist, _)| *dist < 0.5 * pitch_px())
                    .min_by(|a, b| a.0.total_cmp(&b.0))
                    .map(|(_, d)| d)
            })
            .collect();
        MarkerTracker::new(rest, params)
    }

    /// Rest positions, px, grid order.
    pub fn rest_px(&self) -> &[Option<Vector2<f64>>] {
        &self.rest_px
    }

    /// Positions in the latest frame, px, grid order; `None` where lost.
    pub fn current_px(&self) -> &[Option<Vector2<f64>>] {
        &self.current_px
    }

    /// Markers tracked in the latest frame.
    pub fn tracked(&self) -> usize {
        self.current_px.iter().filter(|p| p.is_some()).count()
    }

    /// Forgets the track: every marker back at rest.
    pub fn reset(&mut self) {
        self.current_px.clone_from(&self.rest_px);
    }

    /// Updates the tracks with one frame's detections, px.
    pub fn update(&mut self, detections: &[Vector2<f64>]) {
        let pitch = pitch_px();
        let neighbour_r2 = (self.params.neighbour_radius_pitch * pitch).powi(2);
        self.predicted_px.clear();
        for (i, rest) in self.rest_px.iter().enumerate() {
            let Some(rest) = rest else {
                self.predicted_px.push(Vector2::zeros());
                continue;
            };
            let predicted = match self.current_px[i] {
                Some(p) => p,
                None => {
                    let (mut sw, mut su) = (0.0, Vector2::zeros());
                    for (other_rest, other_now) in self.rest_px.iter().zip(&self.current_px) {
                        if let (Some(r), Some(p)) = (other_rest, other_now) {
                            let d2 = (r - rest).norm_squared();
                            if d2 < neighbour_r2 {
                                let w = 1.0 / (d2 + 1.0);
                                sw += w;
                                su += (p - r) * w;
                            }
                        }
                    }
                    if sw > 0.0 { rest + su / sw } else { *rest }
                }
            };
            self.predicted_px.push(predicted);
        }
        let gate2 = (self.params.match_radius_pitch * pitch).powi(2);
        self.pairs.clear();
        for (i, (predicted, rest)) in self.predicted_px.iter().zip(&self.rest_px).enumerate() {
            if rest.is_none() {
                continue;
            }
            for (j, d) in detections.iter().enumerate() {
                let d2 = (d - predicted).norm_squared();
                if d2 < gate2 {
                    self.pairs.push((d2, i, j));
                }
            }
        }
        self.pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
        self.taken.clear();
        self.taken.resize(detections.len(), false);
        for p in &mut self.current_px {
            *p = None;
        }
        for &(_, i, j) in &self.pairs {
            if self.current_px[i].is_none() && !self.taken[j] {
                self.current_px[i] = Some(detections[j]);
                self.taken[j] = true;
            }
        }
    }
}
