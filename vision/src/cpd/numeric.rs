//! The two kernels CPD's EM loop spends its time in, written so the compiler
//! vectorises them: `exp(-a)` over a posterior column, and the Cholesky
//! factorisation of the M-step's symmetric system.

/// Most `a` whose `exp(-a)` is kept; `exp(-40)` (4e-18) is far below any
/// posterior that matters, and skipping beyond it keeps the E-step sparse
/// once the variance is small.
pub(crate) const EXP_CUTOFF: f64 = 40.0;

/// `exp(-a)` for `a` in `[0, EXP_CUTOFF]`, to within 2 ulp of `f64::exp`.
///
/// Branch-free so that a loop over a column vectorises: `a = k ln 2 - r`
/// with `k` rounded by the 1.5 * 2^52 trick, `ln 2` split in two (Cody and
/// Waite; `k ln2_hi` is exact for `|k| < 2^11`), `exp(r)` by its Taylor
/// series to degree 13 (truncation under 1e-17 for `|r| <= ln 2 / 2`), and
/// `2^k` built in the exponent bits.
#[inline(always)]
pub(crate) fn exp_neg(a: f64) -> f64 {
    const LOG2_E: f64 = std::f64::consts::LOG2_E;
    const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
    const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
    const ROUND: f64 = 6_755_399_441_055_744.0; // 1.5 * 2^52
    let x = -a;
    let t = x * LOG2_E + ROUND;
    let k = t - ROUND;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    // 1/n!, n = 0..=13, by Estrin's scheme (a shallow dependency chain:
    // a point has a few pairs once the variance is small, and then the
    // latency of one exp is what counts).
    const C: [f64; 14] = [
        1.0,
        1.0,
        0.5,
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 120.0,
        1.0 / 720.0,
        1.0 / 5_040.0,
        1.0 / 40_320.0,
        1.0 / 362_880.0,
        1.0 / 3_628_800.0,
        1.0 / 39_916_800.0,
        1.0 / 479_001_600.0,
        1.0 / 6_227_020_800.0,
    ];
    let r2 = r * r;
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    let q: [f64; 7] = std::array::from_fn(|i| C[2 * i] + C[2 * i + 1] * r);
    let s0 = q[0] + q[1] * r2;
    let s1 = q[2] + q[3] * r2;
    let s2 = q[4] + q[5] * r2;
    let u0 = s0 + s1 * r4;
    let u1 = s2 + q[6] * r4;
    let p = u0 + u1 * r8;
    // The low mantissa bits of `t` hold 2^51 + k; shifted into the exponent
    // with the bias, the rest falls off the top.
    let scale = f64::from_bits(t.to_bits().wrapping_add(1023) << 52);
    p * scale
}

/// Overwrites `column[i] = a_i` with `exp(-a_i)`, zero past the cutoff, and
/// returns the column's sum.
#[inline]
pub(crate) fn exp_column(column: &mut [f64]) -> f64 {
    for v in column.iter_mut() {
        let a = *v;
        let e = exp_neg(a.min(EXP_CUTOFF));
        *v = if a > EXP_CUTOFF { 0.0 } else { e };
    }
    sum(column)
}

/// A sum in four lanes (vectorises; the order differs from a plain fold
/// only by rounding).
#[inline]
pub(crate) fn sum(v: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let chunks = v.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for k in 0..4 {
            acc[k] += c[k];
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for r in rest {
        s += r;
    }
    s
}

/// A dot product in four lanes (vectorises; the order differs from a
/// plain fold only by rounding).
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (x, y) in ra.iter().zip(rb) {
        s += x * y;
    }
    s
}

/// Cholesky factorisation in place of the symmetric positive definite
/// `m x m` matrix `a` (column-major; only the lower triangle is read and
/// written): `a = L L^T` with `L` left in the lower triangle. Left-looking
/// by columns, each column updated by four earlier ones per pass so the
/// inner loop is a contiguous, vectorised sweep. `None` when a pivot is not
/// positive.
pub(crate) fn cholesky_in_place(a: &mut [f64], m: usize) -> Option<()> {
    for j in 0..m {
        let (left, right) = a.split_at_mut(j * m);
        let col = &mut right[j..m];
        let mut k = 0;
        while k + 4 <= j {
            let c: [&[f64]; 4] = std::array::from_fn(|q| &left[(k + q) * m + j..(k + q + 1) * m]);
            let (l0, l1, l2, l3) = (c[0][0], c[1][0], c[2][0], c[3][0]);
            for ((((v, a0), a1), a2), a3) in col.iter_mut().zip(c[0]).zip(c[1]).zip(c[2]).zip(c[3])
            {
                *v -= (a0 * l0 + a1 * l1) + (a2 * l2 + a3 * l3);
            }
            k += 4;
        }
        for k in k..j {
            let c = &left[k * m + j..(k + 1) * m];
            let l = c[0];
            for (v, a) in col.iter_mut().zip(c) {
                *v -= a * l;
            }
        }
        let pivot = col[0];
        if pivot.is_nan() || pivot <= 0.0 {
            return None;
        }
        let l = pivot.sqrt();
        col[0] = l;
        let inv = 1.0 / l;
        for v in &mut col[1..] {
            *v *= inv;
        }
    }
    Some(())
}

/// Solves `L L^T v = b` in place for three right-hand sides (`b` as three
/// columns of length `m`), `L` from [`cholesky_in_place`].
pub(crate) fn cholesky_solve(l: &[f64], m: usize, b: &mut [Vec<f64>; 3]) {
    // L z = b, column-oriented.
    for k in 0..m {
        let diag = l[k * m + k];
        let below = &l[k * m + k + 1..(k + 1) * m];
        for col in b.iter_mut() {
            let zk = col[k] / diag;
            col[k] = zk;
            for (bi, lik) in col[k + 1..].iter_mut().zip(below) {
                *bi -= lik * zk;
            }
        }
    }
    // L^T v = z: row k of L^T is column k of L.
    for k in (0..m).rev() {
        let diag = l[k * m + k];
        let below = &l[k * m + k + 1..(k + 1) * m];
        for col in b.iter_mut() {
            let d = dot(&col[k + 1..], below);
            col[k] = (col[k] - d) / diag;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_neg_matches_the_library_exp() {
        let mut worst = 0.0f64;
        for i in 0..=400_000 {
            let a = EXP_CUTOFF * f64::from(i) / 400_000.0;
            let want = (-a).exp();
            let rel = ((exp_neg(a) - want) / want).abs();
            worst = worst.max(rel);
        }
        println!("exp_neg: worst relative error {worst:.2e} over [0, 40]");
        assert!(worst < 5e-16, "worst relative error {worst:e}");
    }

    #[test]
    fn cholesky_solves_a_symmetric_system() {
        let m = 7;
        // A = B B^T + I, SPD.
        let b: Vec<f64> = (0..m * m)
            .map(|i| ((i * 37 % 11) as f64) / 5.0 - 1.0)
            .collect();
        let mut a = vec![0.0; m * m];
        for i in 0..m {
            for j in 0..m {
                let s: f64 = (0..m).map(|k| b[i * m + k] * b[j * m + k]).sum();
                a[j * m + i] = s + if i == j { 1.0 } else { 0.0 };
            }
        }
        let full = a.clone();
        let rhs: [Vec<f64>; 3] = std::array::from_fn(|c| (0..m).map(|i| (i + c) as f64).collect());
        let mut x = rhs.clone();
        assert!(cholesky_in_place(&mut a, m).is_some());
        cholesky_solve(&a, m, &mut x);
        for c in 0..3 {
            for i in 0..m {
                let ax: f64 = (0..m).map(|j| full[j * m + i] * x[c][j]).sum();
                assert!((ax - rhs[c][i]).abs() < 1e-9, "row {i} rhs {c}: {ax}");
            }
        }
        let mut not_pd = vec![1.0, 2.0, 2.0, 1.0];
        assert!(cholesky_in_place(&mut not_pd, 2).is_none());
    }
}
