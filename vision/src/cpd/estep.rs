//! CPD's E-step: the posteriors of the mixture's centroids `T` (M) for every
//! point of `X` (N), kept only as the sums the M-step needs, `P1 = P 1`,
//! `Pt1 = P^T 1` and `P X`.
//!
//! O(MN) pairs, but `exp(-|x - t|^2 / 2 sigma^2)` is zero to f64 past
//! `EXP_CUTOFF`, i.e. past `sqrt(2 EXP_CUTOFF) sigma`, and once the variance
//! is small (after ten iterations or so) a point has a handful of centroids
//! within that. The centroids are grouped in runs of `CHUNK` with a bounding
//! sphere each; a run whose sphere is farther than the cutoff from a point is
//! skipped whole (exactly: each of its pairs is past the cutoff), the others
//! are tested pair by pair, and `exp` runs over the pairs kept.

use super::Columns;
use super::numeric::{EXP_CUTOFF, exp_column};

/// Centroids per bounding sphere.
const CHUNK: usize = 8;

/// The E-step's sums and its scratch, allocated once per registration.
#[derive(Debug)]
pub(crate) struct EStep {
    /// `P 1`, per centroid.
    pub(crate) p1: Vec<f64>,
    /// `P^T 1`, per point.
    pub(crate) pt1: Vec<f64>,
    /// `P X`, per centroid.
    pub(crate) px: Columns,
    spheres: Vec<([f64; 3], f64)>,
    pass: Vec<bool>,
    index: Vec<usize>,
    value: Vec<f64>,
}

impl EStep {
    pub(crate) fn new(m: usize, n: usize) -> Self {
        Self {
            p1: vec![0.0; m],
            pt1: vec![0.0; n],
            px: Columns::zeros(m),
            spheres: Vec::with_capacity(m.div_ceil(CHUNK)),
            pass: vec![false; m.div_ceil(CHUNK)],
            index: vec![0; m],
            value: vec![0.0; m],
        }
    }

    /// The posteriors of `t` for `x` under variance `sigma2` and the
    /// outlier term `c` (in the denominator of every posterior).
    pub(crate) fn run(&mut self, x: &Columns, t: &Columns, sigma2: f64, c: f64) {
        let m = t.0[0].len();
        self.p1.fill(0.0);
        self.px.fill(0.0);
        let [tx, ty, tz] = &t.0;
        self.spheres.clear();
        for start in (0..m).step_by(CHUNK) {
            let end = (start + CHUNK).min(m);
            let k = (end - start) as f64;
            let centre: [f64; 3] =
                std::array::from_fn(|a| t.0[a][start..end].iter().sum::<f64>() / k);
            let radius2 = (start..end)
                .map(|i| {
                    (tx[i] - centre[0]).powi(2)
                        + (ty[i] - centre[1]).powi(2)
                        + (tz[i] - centre[2]).powi(2)
                })
                .fold(0.0, f64::max);
            self.spheres.push((centre, radius2.sqrt()));
        }
        let inv = 1.0 / (2.0 * sigma2);
        // A pair past this distance is past the cutoff; the margin covers
        // rounding in the sphere test, whose skips must be exact.
        let reach = (2.0 * EXP_CUTOFF * sigma2).sqrt() * (1.0 + 1e-9);
        let Self {
            p1,
            pt1,
            px,
            spheres,
            pass,
            index,
            value,
        } = self;
        let [pxx, pxy, pxz] = &mut px.0;
        let (index, value) = (&mut index[..m], &mut value[..m]);
        for (j, pt) in pt1.iter_mut().enumerate() {
            let (x0, x1, x2) = (x.0[0][j], x.0[1][j], x.0[2][j]);
            let mut kept = 0;
            let mut passed = 0;
            for (s, (centre, radius)) in spheres.iter().enumerate() {
                let d2 =
                    (x0 - centre[0]).powi(2) + (x1 - centre[1]).powi(2) + (x2 - centre[2]).powi(2);
                let r = radius + reach;
                pass[s] = d2 <= r * r;
                passed += usize::from(pass[s]);
            }
            if passed * 2 > spheres.len() {
                // Most centroids near (a large variance): every pair, vectorised.
                let value = &mut value[..m];
                for (a, ((t0, t1), t2)) in value.iter_mut().zip(tx.iter().zip(ty).zip(tz)) {
                    let (d0, d1, d2) = (x0 - t0, x1 - t1, x2 - t2);
                    *a = (d0 * d0 + d1 * d1 + d2 * d2) * inv;
                }
                let total = exp_column(value);
                let r = 1.0 / (total + c);
                for (i, e) in value.iter().enumerate() {
                    let p = e * r;
                    p1[i] += p;
                    pxx[i] += p * x0;
                    pxy[i] += p * x1;
                    pxz[i] += p * x2;
                }
                *pt = total * r;
                continue;
            }
            for (s, _) in pass.iter().enumerate().filter(|(_, p)| **p) {
                let start = s * CHUNK;
                let end = (start + CHUNK).min(m);
                for (((i, t0), t1), t2) in (start..end)
                    .zip(&tx[start..end])
                    .zip(&ty[start..end])
                    .zip(&tz[start..end])
                {
                    let (d0, d1, d2) = (x0 - t0, x1 - t1, x2 - t2);
                    let a = (d0 * d0 + d1 * d1 + d2 * d2) * inv;
                    index[kept] = i;
                    value[kept] = a;
                    kept += usize::from(a <= EXP_CUTOFF);
                }
            }
            if kept == 0 {
                // Every posterior of this point is zero: the outlier term has it.
                *pt = 0.0;
                continue;
            }
            let value = &mut value[..kept];
            let total = exp_column(value);
            let r = 1.0 / (total + c);
            for (&i, e) in index[..kept].iter().zip(value.iter()) {
                let p = e * r;
                p1[i] += p;
                pxx[i] += p * x0;
                pxy[i] += p * x1;
                pxz[i] += p * x2;
            }
            *pt = total * r;
        }
    }
}
