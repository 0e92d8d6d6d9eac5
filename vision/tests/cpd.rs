//! Coherent Point Drift against known deformations: a curve bent by a smooth
//! field, with noise, a stretch hidden, and outliers.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers outside #[test] fns

use nalgebra::{DMatrix, Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};

use cablebt_vision::cpd::{CpdParams, CpdResult, register_nonrigid};

/// A 0.3 m curve on the board, `n` points.
fn curve(n: usize) -> Vec<Point3<f64>> {
    (0..n)
        .map(|i| {
            let t = i as f64 / (n - 1) as f64;
            Point3::new(0.1 + 0.3 * t, 0.2 + 0.04 * (6.0 * t).sin(), 0.002)
        })
        .collect()
}

/// The known smooth deformation.
fn deform(p: &Point3<f64>) -> Point3<f64> {
    p + Vector3::new(0.008 * (8.0 * p.y).sin(), 0.012 * (5.0 * p.x).cos(), 0.0)
}

fn mean_error(moved: &[Point3<f64>], truth: &[Point3<f64>]) -> (f64, f64) {
    let e: Vec<f64> = moved
        .iter()
        .zip(truth)
        .map(|(a, b)| (a - b).norm())
        .collect();
    (
        e.iter().sum::<f64>() / e.len() as f64,
        e.iter().copied().fold(0.0, f64::max),
    )
}

/// Distance of each point to the deformed curve (densely sampled): what a
/// cable's completion must get right; sliding along the curve is free.
fn off_curve(moved: &[Point3<f64>]) -> (f64, f64) {
    let dense: Vec<Point3<f64>> = curve(3000).iter().map(deform).collect();
    let e: Vec<f64> = moved
        .iter()
        .map(|p| {
            dense
                .iter()
                .map(|q| (p - q).norm())
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    (
        e.iter().sum::<f64>() / e.len() as f64,
        e.iter().copied().fold(0.0, f64::max),
    )
}

/// Registers `y` onto `x`, prints the figures (time: the median of
/// `RUNS`), checks the nodes against the textbook iteration and that the
/// order along the curve is kept. `CABLEBT_CPD_DUMP=DIR` writes `x` to
/// `DIR/<label>.txt` for vision/benches/pycpd/compare.py.
fn run(label: &str, x: &[Point3<f64>], y: &[Point3<f64>]) -> (f64, f64) {
    const RUNS: usize = 7;
    if let Some(dir) = std::env::var_os("CABLEBT_CPD_DUMP") {
        let text: String = x
            .iter()
            .map(|p| format!("{:e} {:e} {:e}\n", p.x, p.y, p.z))
            .collect();
        let path = std::path::Path::new(&dir).join(format!("{label}.txt"));
        std::fs::write(&path, text).unwrap();
    }
    let truth: Vec<Point3<f64>> = y.iter().map(deform).collect();
    let (before, _) = off_curve(y);
    let mut times = Vec::new();
    let mut r = None;
    for _ in 0..RUNS {
        let t0 = std::time::Instant::now();
        r = Some(register_nonrigid(x, y, &CpdParams::default()));
        times.push(t0.elapsed().as_secs_f64() * 1e3);
    }
    let r = r.unwrap();
    times.sort_by(f64::total_cmp);
    let ms = times[RUNS / 2];
    let t0 = std::time::Instant::now();
    let plain = reference(x, y, &CpdParams::default());
    let plain_ms = t0.elapsed().as_secs_f64() * 1e3;
    let apart = r
        .moved
        .iter()
        .zip(&plain.moved)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    let (mean, max) = off_curve(&r.moved);
    let (corr, _) = mean_error(&r.moved, &truth);
    // Order along the curve is kept: no node passes its successor.
    let monotone = r.moved.windows(2).all(|w| w[1].x > w[0].x - 0.001);
    println!(
        "{label}: {} nodes onto {} points: off the curve {:.2} mm mean before, {:.2} mm mean / \
         {:.2} mm max after (correspondence error {:.2} mm), order kept {monotone}, \
         {} iterations, {ms:.2} ms (median of {RUNS}); the textbook iteration: {} iterations, \
         {plain_ms:.2} ms, nodes {apart:.1e} m apart",
        y.len(),
        x.len(),
        before * 1e3,
        mean * 1e3,
        max * 1e3,
        corr * 1e3,
        r.iterations,
        plain.iterations,
    );
    assert!(monotone, "{label}: order lost");
    assert_eq!(r.iterations, plain.iterations, "{label}: iterations");
    assert!(
        apart < 1e-9,
        "{label}: {apart} m from the textbook iteration"
    );
    (mean, max)
}

fn noisy_targets(seed: u64, keep: impl Fn(f64) -> bool) -> Vec<Point3<f64>> {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let noise = Normal::new(0.0, 0.0005).unwrap();
    curve(400)
        .iter()
        .enumerate()
        .filter(|(i, _)| keep(*i as f64 / 399.0))
        .map(|(_, p)| {
            deform(p)
                + Vector3::new(
                    noise.sample(&mut rng),
                    noise.sample(&mut rng),
                    noise.sample(&mut rng),
                )
        })
        .collect()
}

#[test]
fn cpd_recovers_a_smooth_bend() {
    let y = curve(60);
    let x = noisy_targets(1, |_| true);
    let (mean, max) = run("bend", &x, &y);
    assert!(mean < 0.0015 && max < 0.004, "mean {mean} max {max}");
}

#[test]
fn cpd_completes_the_curve_through_a_hidden_stretch() {
    let y = curve(60);
    // 40 mm of the 0.3 m curve hidden, as a fixture would hide it.
    let x = noisy_targets(2, |t| !(0.45..0.58).contains(&t));
    let (mean, max) = run("hidden stretch", &x, &y);
    assert!(mean < 0.002 && max < 0.005, "mean {mean} max {max}");
}

#[test]
fn cpd_ignores_outliers() {
    let y = curve(60);
    let mut x = noisy_targets(3, |_| true);
    let mut rng = rand_pcg::Pcg64::seed_from_u64(4);
    for _ in 0..20usize {
        x.push(Point3::new(
            rng.random_range(0.05..0.45),
            rng.random_range(0.1..0.3),
            rng.random_range(0.0..0.05),
        ));
    }
    let (mean, max) = run("5 % outliers", &x, &y);
    assert!(mean < 0.002 && max < 0.006, "mean {mean} max {max}");
}

/// The textbook iteration (Myronenko and Song, Fig. 4) as plainly as it is
/// written there, the posteriors with the library `exp` and the M-step by an
/// LU of `d(P1) G + lambda sigma2 I`: the fast one must give the same nodes
/// to rounding.
fn reference(x: &[Point3<f64>], y: &[Point3<f64>], params: &CpdParams) -> CpdResult {
    let (n, m) = (x.len(), y.len());
    if n == 0 || m == 0 {
        return CpdResult {
            moved: y.to_vec(),
            sigma2_m2: 0.0,
            iterations: 0,
        };
    }
    let d = 3.0;
    let g = DMatrix::from_fn(m, m, |i, j| {
        (-(y[i] - y[j]).norm_squared() / (2.0 * params.beta_m * params.beta_m)).exp()
    });
    let y_mat = DMatrix::from_fn(m, 3, |i, k| y[i][k]);
    let x_mat = DMatrix::from_fn(n, 3, |i, k| x[i][k]);
    let mut t: Vec<Point3<f64>> = y.to_vec();
    let mut sigma2 = x
        .iter()
        .map(|xi| t.iter().map(|tj| (xi - tj).norm_squared()).sum::<f64>())
        .sum::<f64>()
        / (d * (m * n) as f64);
    let mut iterations = 0;
    let mut p1 = vec![0.0; m];
    let mut pt1 = vec![0.0; n];
    let mut px = DMatrix::<f64>::zeros(m, 3);
    let mut column = vec![0.0; m];
    for it in 0..params.max_iterations {
        iterations = it + 1;
        // E-step: posteriors, column by column over X.
        let c = (2.0 * std::f64::consts::PI * sigma2).powf(d / 2.0) * params.w / (1.0 - params.w)
            * m as f64
            / n as f64;
        p1.iter_mut().for_each(|v| *v = 0.0);
        px.fill(0.0);
        let mut pxs = vec![[0.0f64; 3]; m];
        let inv = 1.0 / (2.0 * sigma2);
        for (j, xj) in x.iter().enumerate() {
            let mut sum = 0.0;
            for (i, ti) in t.iter().enumerate() {
                let a = (xj - ti).norm_squared() * inv;
                // exp(-40) is far below any posterior that matters.
                let e = if a > 40.0 { 0.0 } else { (-a).exp() };
                column[i] = e;
                sum += e;
            }
            let denom = sum + c;
            let mut pt = 0.0;
            for i in 0..m {
                if column[i] == 0.0 {
                    continue;
                }
                let p = column[i] / denom;
                p1[i] += p;
                pt += p;
                let acc = &mut pxs[i];
                acc[0] += p * xj.x;
                acc[1] += p * xj.y;
                acc[2] += p * xj.z;
            }
            pt1[j] = pt;
        }
        for (i, acc) in pxs.iter().enumerate() {
            for k in 0..3 {
                px[(i, k)] = acc[k];
            }
        }
        let np: f64 = p1.iter().sum();
        if np <= 0.0 {
            break;
        }
        // M-step: (d(P1) G + lambda sigma2 I) W = P X - d(P1) Y.
        let mut a = DMatrix::from_fn(m, m, |i, k| p1[i] * g[(i, k)]);
        for i in 0..m {
            a[(i, i)] += params.lambda * sigma2;
        }
        let mut b = px.clone();
        for i in 0..m {
            for k in 0..3 {
                b[(i, k)] -= p1[i] * y_mat[(i, k)];
            }
        }
        let Some(solution) = a.lu().solve(&b) else {
            break;
        };
        let t_mat = &y_mat + &g * &solution;
        t = (0..m)
            .map(|i| Point3::new(t_mat[(i, 0)], t_mat[(i, 1)], t_mat[(i, 2)]))
            .collect();
        // Variance update.
        let xpx: f64 = (0..n).map(|j| pt1[j] * x_mat.row(j).norm_squared()).sum();
        let trpxt: f64 = (0..m)
            .map(|i| (0..3).map(|k| px[(i, k)] * t_mat[(i, k)]).sum::<f64>())
            .sum();
        let ttpt: f64 = (0..m).map(|i| p1[i] * t_mat.row(i).norm_squared()).sum();
        let new_sigma2 = ((xpx - 2.0 * trpxt + ttpt) / (np * d)).max(1e-12);
        let change = (sigma2 - new_sigma2).abs();
        sigma2 = new_sigma2;
        if change < params.tolerance_m2 {
            break;
        }
    }
    CpdResult {
        moved: t,
        sigma2_m2: sigma2,
        iterations,
    }
}
