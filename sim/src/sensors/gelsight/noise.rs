//! The lit gel, its lighting drift and the pixel noise.

use nalgebra::Vector2;
use rand::Rng;
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64;

use super::{FRAME_BYTES, HEIGHT, WIDTH};
use cablebt_core::spec::sim_model;

/// Values in each noise table beyond one row, so a row's window can start
/// anywhere in the first `2^18`.
const TABLE_SPAN: usize = 1 << 18;
/// Bytes in one image row.
const ROW_BYTES: usize = WIDTH * 3;

/// Fresh pixel noise: each row of each frame adds a window of each of two
/// independent Gaussian tables, at offsets drawn afresh for that row.
#[derive(Debug, Clone)]
pub struct PixelNoise {
    tables: [Vec<i8>; 2],
    row: Vec<i8>,
    rng: Pcg64,
}

impl PixelNoise {
    /// Noise of standard deviation `sigma` (grey levels) from `rng`, its own
    /// stream: the tables come from it, then every frame's offsets.
    pub fn new(mut rng: Pcg64, sigma: f64) -> PixelNoise {
        // Each table's rounded values carry variance s^2 + 1/12; two of them sum
        // to sigma^2.
        let table_sigma = (0.5 * sigma * sigma - 1.0 / 12.0).max(0.0).sqrt();
        let tables = [
            noise_table(&mut rng, table_sigma),
            noise_table(&mut rng, table_sigma),
        ];
        PixelNoise {
            tables,
            row: vec![0; ROW_BYTES],
            rng,
        }
    }

    /// Adds one frame's noise to `rgb` (clamped to 0..=255).
    pub fn add_to(&mut self, rgb: &mut [u8]) {
        for row in rgb.chunks_exact_mut(ROW_BYTES) {
            let a = self.rng.random_range(0..TABLE_SPAN);
            let b = self.rng.random_range(0..TABLE_SPAN);
            let (ta, tb) = (
                &self.tables[0][a..a + ROW_BYTES],
                &self.tables[1][b..b + ROW_BYTES],
            );
            for ((n, x), y) in self.row.iter_mut().zip(ta).zip(tb) {
                *n = x.saturating_add(*y);
            }
            add_noise(row, &self.row);
        }
    }
}

/// Gaussian noise values with standard deviation `sigma`, clipped at 4 sigma.
fn noise_table(rng: &mut Pcg64, sigma: f64) -> Vec<i8> {
    let len = TABLE_SPAN + ROW_BYTES;
    let limit = (4.0 * sigma).min(63.0);
    match Normal::new(0.0, sigma) {
        Ok(normal) => (0..len)
            .map(|_| {
                let value: f64 = normal.sample(rng);
                value.round().clamp(-limit, limit) as i8
            })
            .collect(),
        Err(_) => vec![0; len],
    }
}

/// Adds signed noise to pixels with saturation.
pub(super) fn add_noise(rgb: &mut [u8], noise: &[i8]) {
    // Offset to signed bytes, add with saturation, offset back: the same as
    // clamping `pixel + noise` to 0..=255, in a form that vectorises.
    for (pixel, noise) in rgb.iter_mut().zip(noise) {
        *pixel = (((*pixel ^ 0x80) as i8).saturating_add(*noise) as u8) ^ 0x80;
    }
}

/// Each light's slow brightness drift over a trial.
#[derive(Debug, Clone)]
pub struct LightingDrift {
    /// Per light: amplitude (signed), weight of the first sine, two angular
    /// frequencies, rad/s.
    terms: [(f64, f64, f64, f64); 3],
}

impl LightingDrift {
    /// A drift of at most `fraction` drawn from `rng` (its own stream).
    pub fn new(rng: &mut Pcg64, fraction: f64) -> LightingDrift {
        let (lo, hi) = sim_model::TACTILE_LIGHTING_PERIOD_RANGE_S;
        let tau = 2.0 * std::f64::consts::PI;
        let terms = [(); 3].map(|_| {
            let sign = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            let w = rng.random_range(0.0..=1.0);
            let w1 = tau / rng.random_range(lo..=hi);
            let w2 = tau / rng.random_range(lo..=hi);
            (sign * fraction, w, w1, w2)
        });
        LightingDrift { terms }
    }

    /// Each light's gain at `t_s` (1 at the start).
    pub fn gain(&self, t_s: f64) -> [f64; 3] {
        self.terms
            .map(|(a, w, w1, w2)| 1.0 + a * (w * (w1 * t_s).sin() + (1.0 - w) * (w2 * t_s).sin()))
    }
}

/// `out = background * gain` per channel (gains in 1/256), saturating.
pub(super) fn apply_gain(background: &[u8], out: &mut [u8], gain_q8: [u16; 3]) {
    for (o, b) in out.chunks_exact_mut(3).zip(background.chunks_exact(3)) {
        for ((o, b), g) in o.iter_mut().zip(b).zip(gain_q8) {
            *o = ((u32::from(*b) * u32::from(g) + 128) >> 8).min(255) as u8;
        }
    }
}

/// The lit gel: a base colour with each light's smooth falloff across the pad.
pub(super) fn lit_gel() -> Vec<u8> {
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
pub(super) fn light_directions() -> [Vector2<f64>; 3] {
    let s = 3f64.sqrt() / 2.0;
    [
        Vector2::new(1.0, 0.0),
        Vector2::new(-0.5, s),
        Vector2::new(-0.5, -s),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
