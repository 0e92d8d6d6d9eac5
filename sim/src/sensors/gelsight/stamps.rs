//! Marker discs precomputed at sub-pixel phases.

use nalgebra::Vector2;

use super::{HEIGHT, WIDTH};
use cablebt_core::spec::tactile as spec;

/// Marker radius, px.
fn marker_radius_px() -> f64 {
    spec::MARKER_RADIUS_M / spec::M_PER_PX
}

/// Sub-pixel phases of the precomputed marker stamps, per axis.
pub(super) const STAMP_PHASES: usize = 8;

/// One marker's anti-aliased disc at one sub-pixel phase: pixel offsets from
/// the centre's pixel and what fraction (of 256) of the gel's colour is left.
#[derive(Debug, Clone, Default)]
pub(super) struct Stamp {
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
pub(super) struct MarkerStamps {
    stamps: Vec<Stamp>,
}

impl MarkerStamps {
    pub(super) fn new(darkness: f64) -> MarkerStamps {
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
    pub(super) fn stamp(&self, rgb: &mut [u8], center_px: &Vector2<f64>) {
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
    use crate::sensors::gelsight::FRAME_BYTES;
    use rand::Rng;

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
}
