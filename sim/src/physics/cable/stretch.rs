//! The direct stretch solve: one Newton step of every stretch constraint at
//! once, a tridiagonal system along the chain (Thomas algorithm).

use nalgebra::{Matrix3, Vector3};

use super::Cable;
use super::rotation::tangent_of;

#[derive(Debug, Clone, Default)]
pub(super) struct StretchScratch {
    n: Vec<Vector3<f64>>,
    c: Vec<f64>,
    diag: Vec<f64>,
    upper: Vec<f64>,
    rhs: Vec<f64>,
    active: Vec<bool>,
}

impl Cable {
    /// One Newton step of every stretch constraint at once: a tridiagonal solve
    /// along the chain (Thomas algorithm). Chains split at fixed nodes.
    pub fn solve_stretch(&mut self, h: f64) {
        let n_seg = self.q.len();
        let l = self.params.segment_length_m;
        let alpha_t = l / self.params.axial_stiffness_n / (h * h);
        let mut s = std::mem::take(&mut self.stretch_scratch);
        s.n.resize(n_seg, Vector3::zeros());
        s.c.resize(n_seg, 0.0);
        s.diag.resize(n_seg, 0.0);
        s.upper.resize(n_seg, 0.0);
        s.rhs.resize(n_seg, 0.0);
        s.active.resize(n_seg, false);
        let ranges = std::mem::take(&mut self.ranges);
        for r in &ranges {
            if r.is_empty() {
                continue;
            }
            // Plain nodes, perhaps ending at the plug's node (its inverse mass a
            // matrix at the attachment).
            let plug_end = self.is_plug_node(r.end);
            let body = r.start..r.end + usize::from(!plug_end);
            if self.node_plain[body].iter().all(|plain| *plain) {
                let end_w = plug_end.then(|| self.plug_inv_mass_matrix());
                if let Some(p) = self.solve_stretch_plain(r.clone(), alpha_t, &mut s, end_w) {
                    self.apply(r.end, &p);
                }
                continue;
            }
            let unit = |c: &Cable, j: usize| {
                let e = c.x[j + 1] - c.x[j];
                let len = e.norm();
                let n = if len > 1e-13 {
                    e / len
                } else {
                    tangent_of(&c.q[j])
                };
                (n, len - l)
            };
            (s.n[r.start], s.c[r.start]) = unit(self, r.start);
            // Forward elimination, each segment's direction computed one ahead
            // (off the elimination's chain of dependences).
            let mut prev_active = false;
            for j in r.clone() {
                if j + 1 < r.end {
                    (s.n[j + 1], s.c[j + 1]) = unit(self, j + 1);
                }
                let nj = s.n[j];
                let wa_n = self.inv_mass_mul(j, &nj);
                let wb_n = self.inv_mass_mul(j + 1, &nj);
                let mut diag = nj.dot(&wa_n) + nj.dot(&wb_n);
                let active = diag > 0.0;
                s.active[j] = active;
                if !active {
                    s.diag[j] = 1.0;
                    s.upper[j] = 0.0;
                    s.rhs[j] = 0.0;
                    prev_active = false;
                    continue;
                }
                diag += alpha_t;
                let mut rhs = -s.c[j];
                if j > r.start && prev_active {
                    // Coupling with j - 1 through node j (`diag` holds the
                    // reciprocal of the eliminated pivot).
                    let lower = -s.n[j - 1].dot(&wa_n);
                    let m = lower * s.diag[j - 1];
                    diag -= m * s.upper[j - 1];
                    rhs -= m * s.rhs[j - 1];
                }
                let upper = if j + 1 < r.end {
                    -s.n[j + 1].dot(&wb_n)
                } else {
                    0.0
                };
                s.diag[j] = 1.0 / diag;
                s.upper[j] = upper;
                s.rhs[j] = rhs;
                prev_active = true;
            }
            // Back substitution (rhs becomes the multiplier), and as soon as
            // both multipliers beside node j + 1 are known, its impulse
            // n[j] dl[j] - n[j+1] dl[j+1].
            for j in r.clone().rev() {
                if s.active[j] {
                    let next = if j + 1 < r.end && s.active[j + 1] {
                        s.upper[j] * s.rhs[j + 1]
                    } else {
                        0.0
                    };
                    s.rhs[j] = (s.rhs[j] - next) * s.diag[j];
                } else {
                    s.rhs[j] = 0.0;
                }
                let after = j + 1 < r.end && s.active[j + 1];
                if s.active[j] || after {
                    let mut p = Vector3::zeros();
                    if s.active[j] {
                        p += s.n[j] * s.rhs[j];
                    }
                    if after {
                        p -= s.n[j + 1] * s.rhs[j + 1];
                    }
                    self.apply(j + 1, &p);
                }
            }
            if s.active[r.start] {
                let p = -s.n[r.start] * s.rhs[r.start];
                self.apply(r.start, &p);
            }
        }
        self.ranges = ranges;
        self.stretch_scratch = s;
    }
    /// The plug's generalised inverse mass at its attachment, as a matrix
    /// (zero while it sleeps).
    fn plug_inv_mass_matrix(&self) -> Matrix3<f64> {
        match &self.plug {
            Some(p) if p.awake => {
                let k = self.x.len() - 1;
                let r = (self.x[k] - p.com).cross_matrix();
                Matrix3::identity() * p.inv_mass - r * p.inv_inertia_world() * r
            }
            _ => Matrix3::zeros(),
        }
    }

    /// [`Cable::solve_stretch`] on the run `r` whose nodes are all plain but
    /// perhaps the last, whose inverse mass is then `end_w` and whose impulse is
    /// returned instead of applied: the same elimination, on slices, with each
    /// other inverse mass a scalar.
    fn solve_stretch_plain(
        &mut self,
        r: std::ops::Range<usize>,
        alpha_t: f64,
        s: &mut StretchScratch,
        end_w: Option<Matrix3<f64>>,
    ) -> Option<Vector3<f64>> {
        let l = self.params.segment_length_m;
        let m = r.len();
        let nodes = r.start..r.end + 1;
        let x = &mut self.x[nodes.clone()];
        let reaction = &mut self.reaction[nodes.clone()];
        let w = &self.node_w[nodes];
        let q = &self.q[r.clone()];
        let n = &mut s.n[r.clone()];
        let c = &mut s.c[r.clone()];
        let diag = &mut s.diag[r.clone()];
        let upper = &mut s.upper[r.clone()];
        let rhs = &mut s.rhs[r.clone()];
        let active = &mut s.active[r];
        let unit = |x: &[Vector3<f64>], i: usize| {
            let e = x[i + 1] - x[i];
            let len = e.norm();
            let n = if len > 1e-13 {
                e / len
            } else {
                tangent_of(&q[i])
            };
            (n, len - l)
        };
        (n[0], c[0]) = unit(x, 0);
        let mut prev_active = false;
        for i in 0..m {
            if i + 1 < m {
                (n[i + 1], c[i + 1]) = unit(x, i + 1);
            }
            let ni = n[i];
            let wa_n = ni * w[i];
            let wb_n = match &end_w {
                Some(matrix) if i + 1 == m => matrix * ni,
                _ => ni * w[i + 1],
            };
            let mut d = ni.dot(&wa_n) + ni.dot(&wb_n);
            active[i] = d > 0.0;
            if !active[i] {
                diag[i] = 1.0;
                upper[i] = 0.0;
                rhs[i] = 0.0;
                prev_active = false;
                continue;
            }
            d += alpha_t;
            let mut b = -c[i];
            if i > 0 && prev_active {
                let lower = -n[i - 1].dot(&wa_n);
                let f = lower * diag[i - 1];
                d -= f * upper[i - 1];
                b -= f * rhs[i - 1];
            }
            upper[i] = if i + 1 < m { -n[i + 1].dot(&wb_n) } else { 0.0 };
            diag[i] = 1.0 / d;
            rhs[i] = b;
            prev_active = true;
        }
        let mut end_impulse = None;
        let mut apply = |k: usize, p: Vector3<f64>| {
            if k == m && end_w.is_some() {
                end_impulse = Some(p);
            } else if w[k] > 0.0 {
                x[k] += p * w[k];
            } else {
                reaction[k] += p;
            }
        };
        for i in (0..m).rev() {
            if active[i] {
                let next = if i + 1 < m && active[i + 1] {
                    upper[i] * rhs[i + 1]
                } else {
                    0.0
                };
                rhs[i] = (rhs[i] - next) * diag[i];
            } else {
                rhs[i] = 0.0;
            }
            let after = i + 1 < m && active[i + 1];
            if active[i] || after {
                let mut p = Vector3::zeros();
                if active[i] {
                    p += n[i] * rhs[i];
                }
                if after {
                    p -= n[i + 1] * rhs[i + 1];
                }
                apply(i + 1, p);
            }
        }
        if active[0] {
            apply(0, -n[0] * rhs[0]);
        }
        end_impulse
    }
}
