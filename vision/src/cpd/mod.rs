//! Non-rigid Coherent Point Drift (Myronenko and Song, "Point Set
//! Registration: Coherent Point Drift", TPAMI 2010, Fig. 4).
//!
//! The moving set Y (M points, the cable's nodes) are the centroids of a
//! Gaussian mixture fitted to the fixed set X (N points, the cable's cloud)
//! by EM, with a uniform outlier component of weight `w`. The displacement
//! field is `G W` with `G` a Gaussian kernel of width `beta` over Y, and the
//! regulariser `lambda` keeps it smooth (motion coherence): nodes with no
//! points near them (under an occluder) move with their neighbours.
//!
//! The iteration is the paper's (and pycpd's) to rounding: tests/cpd.rs
//! checks the nodes against the textbook loop to 1e-9 m. What makes it fast
//! (modules `estep` and `numeric`): coordinates in separate arrays so the
//! E-step's distance, `exp` and accumulation loops vectorise; a branch-free
//! `exp`; pairs past `exp(-40)` skipped a run of nodes at a time by bounding
//! spheres, which leaves a few pairs per point once the variance is small
//! (a registration spends most of its iterations there: 35 for the hidden
//! stretch of tests/cpd.rs, whose nodes under the gap drift slowly); and the
//! M-step's `(d(P1) G + lambda sigma2 I) W = P X - d(P1) Y` solved as the
//! equivalent symmetric positive definite system
//! `(S G S + lambda sigma2 I) V = S^-1 (P X - d(P1) Y)`, `W = S V`,
//! `S = d(P1)^(1/2)`, by Cholesky (half an LU's work, no pivoting), every
//! buffer allocated once.

use nalgebra::Point3;

mod estep;
mod numeric;

use estep::EStep;
use numeric::{cholesky_in_place, cholesky_solve, sum};

/// CPD's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CpdParams {
    /// Width of the motion-coherence kernel, m.
    pub beta_m: f64,
    /// Weight of the smoothness regulariser.
    pub lambda: f64,
    /// Weight of the uniform outlier component, in [0, 1).
    pub w: f64,
    /// Most EM iterations.
    pub max_iterations: usize,
    /// Stop when the variance changes by less than this, m^2.
    pub tolerance_m2: f64,
}

impl Default for CpdParams {
    fn default() -> Self {
        Self {
            beta_m: 0.02,
            lambda: 2.0,
            w: 0.2,
            max_iterations: 60,
            tolerance_m2: 1e-10,
        }
    }
}

/// What a registration gave.
#[derive(Debug, Clone, PartialEq)]
pub struct CpdResult {
    /// Y moved onto X, same order as Y.
    pub moved: Vec<Point3<f64>>,
    /// The final variance, m^2.
    pub sigma2_m2: f64,
    /// EM iterations run.
    pub iterations: usize,
}

/// Three coordinate arrays of a point set.
#[derive(Debug, Clone)]
struct Columns([Vec<f64>; 3]);

impl Columns {
    fn of(points: &[Point3<f64>]) -> Self {
        Self(std::array::from_fn(|k| {
            points.iter().map(|p| p[k]).collect()
        }))
    }

    fn zeros(n: usize) -> Self {
        Self(std::array::from_fn(|_| vec![0.0; n]))
    }

    fn fill(&mut self, v: f64) {
        self.0.iter_mut().for_each(|c| c.fill(v));
    }

    fn points(&self) -> Vec<Point3<f64>> {
        let [x, y, z] = &self.0;
        (0..x.len())
            .map(|i| Point3::new(x[i], y[i], z[i]))
            .collect()
    }
}

/// Registers `y` onto `x` non-rigidly.
pub fn register_nonrigid(x: &[Point3<f64>], y: &[Point3<f64>], params: &CpdParams) -> CpdResult {
    let (n, m) = (x.len(), y.len());
    if n == 0 || m == 0 {
        return CpdResult {
            moved: y.to_vec(),
            sigma2_m2: 0.0,
            iterations: 0,
        };
    }
    let d = 3.0;
    // G, symmetric, so row-major and column-major alike.
    let mut g = vec![0.0; m * m];
    for i in 0..m {
        for j in 0..m {
            g[i * m + j] =
                (-(y[i] - y[j]).norm_squared() / (2.0 * params.beta_m * params.beta_m)).exp();
        }
    }
    let xs = Columns::of(x);
    let ys = Columns::of(y);
    let mut ts = ys.clone();
    let mut sigma2 = x
        .iter()
        .map(|xi| y.iter().map(|tj| (xi - tj).norm_squared()).sum::<f64>())
        .sum::<f64>()
        / (d * (m * n) as f64);
    let x_norm2: Vec<f64> = x.iter().map(|p| p.coords.norm_squared()).collect();
    let mut iterations = 0;
    let mut e = EStep::new(m, n);
    let mut s = vec![0.0; m];
    let mut k_mat = vec![0.0; m * m];
    let mut rhs: [Vec<f64>; 3] = std::array::from_fn(|_| vec![0.0; m]);
    for it in 0..params.max_iterations {
        iterations = it + 1;
        // E-step: posteriors, column by column over X.
        let c = (2.0 * std::f64::consts::PI * sigma2).powf(d / 2.0) * params.w / (1.0 - params.w)
            * m as f64
            / n as f64;
        e.run(&xs, &ts, sigma2, c);
        let (p1, pt1, px) = (&e.p1, &e.pt1, &e.px);
        let np = sum(p1);
        if np <= 0.0 {
            break;
        }
        // M-step: (S G S + lambda sigma2 I) V = S^-1 (P X - d(P1) Y), W = S V.
        for (si, p) in s.iter_mut().zip(p1) {
            *si = p.sqrt();
        }
        for j in 0..m {
            let col = &mut k_mat[j * m..(j + 1) * m];
            let gj = &g[j * m..(j + 1) * m];
            for i in j..m {
                col[i] = s[i] * gj[i] * s[j];
            }
            col[j] += params.lambda * sigma2;
        }
        for (b, (pxk, yk)) in rhs.iter_mut().zip(px.0.iter().zip(&ys.0)) {
            for (i, bi) in b.iter_mut().enumerate() {
                // A node with no posterior mass has a zero row on both sides.
                *bi = if s[i] > 0.0 {
                    (pxk[i] - p1[i] * yk[i]) / s[i]
                } else {
                    0.0
                };
            }
        }
        if cholesky_in_place(&mut k_mat, m).is_none() {
            break;
        }
        cholesky_solve(&k_mat, m, &mut rhs);
        for w in rhs.iter_mut() {
            for (v, si) in w.iter_mut().zip(&s) {
                *v *= si;
            }
        }
        // T = Y + G W.
        for (t, (w, y0)) in ts.0.iter_mut().zip(rhs.iter().zip(&ys.0)) {
            t.copy_from_slice(y0);
            for (j, wj) in w.iter().enumerate() {
                if *wj == 0.0 {
                    continue;
                }
                for (ti, gij) in t.iter_mut().zip(&g[j * m..(j + 1) * m]) {
                    *ti += gij * wj;
                }
            }
        }
        // Variance update.
        let xpx: f64 = pt1.iter().zip(&x_norm2).map(|(p, x2)| p * x2).sum();
        let mut trpxt = 0.0;
        let mut ttpt = 0.0;
        for (i, p) in p1.iter().enumerate() {
            let t2 = ts.0[0][i].powi(2) + ts.0[1][i].powi(2) + ts.0[2][i].powi(2);
            ttpt += p * t2;
            trpxt += (0..3).map(|k| px.0[k][i] * ts.0[k][i]).sum::<f64>();
        }
        let new_sigma2 = ((xpx - 2.0 * trpxt + ttpt) / (np * d)).max(1e-12);
        let change = (sigma2 - new_sigma2).abs();
        sigma2 = new_sigma2;
        if change < params.tolerance_m2 {
            break;
        }
    }
    CpdResult {
        moved: ts.points(),
        sigma2_m2: sigma2,
        iterations,
    }
}
