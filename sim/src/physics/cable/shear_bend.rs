//! Shear and bend-twist projections (Gauss-Seidel in colours), the clamp and
//! the plug joint.

use nalgebra::{UnitQuaternion, Vector3};

use cablebt_core::spec;

use super::Cable;
use super::rotation::{darboux, renormalised, rotate_by, tangent_of};

impl Cable {
    /// Projects every shear constraint once (Gauss-Seidel, zero compliance).
    pub fn solve_shear(&mut self) {
        let l = self.params.segment_length_m;
        let ranges = std::mem::take(&mut self.ranges);
        // Both nodes inner and free, the frame free: the usual case.
        let common_inv = 1.0 / (2.0 * self.node_inv_mass + self.seg_inv_inertia * l * l);
        for r in &ranges {
            // The plug's node (or a held end) may end a run: its segment is
            // projected on its own after the plain ones.
            let skip_first = usize::from(!self.node_plain[r.start]);
            let skip_last = usize::from(!self.node_plain[r.end]);
            let inner = r.start + skip_first..r.end - skip_last.min(r.len());
            let inner_plain = !inner.is_empty()
                && self.node_plain[inner.start..inner.end + 1]
                    .iter()
                    .all(|plain| *plain);
            if !inner_plain {
                // Even segments, then odd ones: segments of one colour share no node.
                for colour in 0..2 {
                    for j in (r.start + colour..r.end).step_by(2) {
                        self.project_shear(j, l, common_inv);
                    }
                }
                continue;
            }
            self.shear_plain(inner.clone(), l, common_inv);
            if skip_first == 1 {
                self.project_shear(r.start, l, common_inv);
            }
            if skip_last == 1 && inner.end < r.end {
                self.project_shear(r.end - 1, l, common_inv);
            }
        }
        self.ranges = ranges;
    }

    /// [`Cable::project_shear`]'s first branch over the segments `r`, every
    /// node of which is plain, on slices (even segments, then odd ones).
    fn shear_plain(&mut self, r: std::ops::Range<usize>, l: f64, common_inv: f64) {
        let inner = self.node_inv_mass;
        let seg_inv_inertia = self.seg_inv_inertia;
        {
            let nodes = r.start..r.end + 1;
            let x = &mut self.x[nodes.clone()];
            let reaction = &mut self.reaction[nodes.clone()];
            let w = &self.node_w[nodes];
            let q = &mut self.q[r.clone()];
            let q_fixed = &self.q_fixed[r.clone()];
            for colour in 0..2 {
                for i in (colour..q.len()).step_by(2) {
                    let wq = if q_fixed[i] { 0.0 } else { seg_inv_inertia };
                    let d3 = tangent_of(&q[i]);
                    let e = x[i + 1] - x[i];
                    let cp = e - d3 * e.dot(&d3);
                    if cp.norm_squared() < 1e-26 {
                        continue;
                    }
                    let (wa, wb) = (w[i], w[i + 1]);
                    let wsum = wa + wb + wq * l * l;
                    if wsum <= 0.0 {
                        continue;
                    }
                    let inv = if wa == inner && wb == inner && wq > 0.0 {
                        common_inv
                    } else {
                        1.0 / wsum
                    };
                    let p = cp * -inv;
                    if wb > 0.0 {
                        x[i + 1] += p * wb;
                    } else {
                        reaction[i + 1] += p;
                    }
                    if wa > 0.0 {
                        x[i] -= p * wa;
                    } else {
                        reaction[i] -= p;
                    }
                    if wq > 0.0 {
                        q[i] = rotate_by(&q[i], &(d3.cross(&cp) * (wq * l * inv)));
                    }
                }
            }
        }
    }

    #[inline]
    fn project_shear(&mut self, j: usize, l: f64, common_inv: f64) {
        let wq = self.seg_w(j);
        let d3 = tangent_of(&self.q[j]);
        let e = self.x[j + 1] - self.x[j];
        let cp = e - d3 * e.dot(&d3);
        let mag2 = cp.norm_squared();
        if mag2 < 1e-26 {
            return;
        }
        if self.node_plain[j] && self.node_plain[j + 1] {
            // Inverse masses independent of the direction: p = -cp / wsum, no
            // normalisation needed.
            let (wa, wb) = (self.node_w[j], self.node_w[j + 1]);
            let wsum = wa + wb + wq * l * l;
            if wsum <= 0.0 {
                return;
            }
            let inv = if wa == self.node_inv_mass && wb == wa && wq > 0.0 {
                common_inv
            } else {
                1.0 / wsum
            };
            let p = cp * -inv;
            self.apply(j + 1, &p);
            self.apply(j, &(-p));
            if wq > 0.0 {
                let dtheta = d3.cross(&cp) * (wq * l * inv);
                self.q[j] = rotate_by(&self.q[j], &dtheta);
            }
            return;
        }
        {
            let mag = mag2.sqrt();
            let u = cp / mag;
            let wsum = self.inv_mass_along(j, &u) + self.inv_mass_along(j + 1, &u) + wq * l * l;
            if wsum <= 0.0 {
                // Both nodes and the frame held: record the reaction only.
                return;
            }
            let dl = -mag / wsum;
            let p = u * dl;
            self.apply(j + 1, &p);
            self.apply(j, &(-p));
            if wq > 0.0 {
                let dtheta = d3.cross(&u) * (-wq * l * dl);
                self.q[j] = rotate_by(&self.q[j], &dtheta);
            }
        }
    }

    /// Projects every bend-twist constraint once (Gauss-Seidel), including the
    /// clamp and the plug joint. `h` is the substep.
    pub fn solve_bend_twist(&mut self, h: f64) {
        let l = self.params.segment_length_m;
        let ei = self.params.bending_stiffness_nm2;
        let gj = self.params.torsional_stiffness_nm2;
        let alpha = Vector3::new(l / ei, l / ei, l / gj);
        let h2 = h * h;
        let n_seg = self.q.len();
        // Two free frames: the usual case, its denominators computed once.
        let common_w = 2.0 * self.seg_inv_inertia;
        let common_inv = (alpha / h2).map(|a| 1.0 / (common_w + a));
        if let Some(clamp) = self.clamp_frame {
            let w1 = self.seg_w(0);
            if w1 > 0.0 {
                // The clamp holds the cable up to node 0: this joint bends over
                // half a segment, so half the compliance.
                let c = darboux(&clamp, &self.q[0]);
                let dl = bend_multiplier(&c, &(alpha * 0.5), h2, w1);
                let dtheta = clamp * dl * w1;
                self.q[0] = rotate_by(&self.q[0], &dtheta);
            }
        }
        let ranges = std::mem::take(&mut self.ranges);
        let last_pair = n_seg.saturating_sub(1);
        for r in &ranges {
            let pairs = r.start.saturating_sub(1)..r.end.min(last_pair);
            // Even pairs, then odd ones: pairs of one colour share no frame, so
            // their projections do not wait on each other.
            if pairs.is_empty() {
                continue;
            }
            // Pair i joins frames i and i + 1 of these slices.
            let q = &mut self.q[pairs.start..pairs.end + 1];
            let q_fixed = &self.q_fixed[pairs.start..pairs.end + 1];
            let rest = &self.rest_darboux[pairs.clone()];
            let seg_inv_inertia = self.seg_inv_inertia;
            let seg_w = |i: usize| if q_fixed[i] { 0.0 } else { seg_inv_inertia };
            for colour in 0..2 {
                for i in (colour..rest.len()).step_by(2) {
                    let (wa, wb) = (seg_w(i), seg_w(i + 1));
                    let wsum = wa + wb;
                    if wsum <= 0.0 {
                        continue;
                    }
                    if wsum == common_w {
                        let (a, b) = free_pair_projection(
                            &q[i],
                            &q[i + 1],
                            &rest[i],
                            &common_inv,
                            seg_inv_inertia,
                        );
                        q[i] = a;
                        q[i + 1] = b;
                        continue;
                    }
                    let (qa, qb) = (q[i], q[i + 1]);
                    // r = qa^-1 qb; the Darboux vector is 2 Im(r), sign-fixed.
                    let rel = qa.quaternion().conjugate() * qb.quaternion();
                    let sign = if rel.w < 0.0 { -2.0 } else { 2.0 };
                    let c = rel.imag() * sign - rest[i];
                    let dl = if wsum == common_w {
                        -c.component_mul(&common_inv)
                    } else {
                        bend_multiplier(&c, &alpha, h2, wsum)
                    };
                    // The turn `qa dl` (dl in frame a) in world terms, applied
                    // as quaternion increments: qa += -wa/2 qa dl and
                    // qb += wb/2 qa dl r, which is (qa dl qa^-1) qb.
                    let u = qa.quaternion() * nalgebra::Quaternion::from_imag(dl);
                    if wa > 0.0 {
                        q[i] = renormalised(qa.into_inner() + u * (-0.5 * wa));
                    }
                    if wb > 0.0 {
                        q[i + 1] = renormalised(qb.into_inner() + (u * rel) * (0.5 * wb));
                    }
                }
            }
        }
        self.ranges = ranges;
        if n_seg > 0 {
            let last = n_seg - 1;
            let wa = self.seg_w(last);
            if let Some(p) = &mut self.plug {
                let joint_k = spec::sim_model::PLUG_JOINT_STIFFNESS_NM_PER_RAD;
                let a = Vector3::repeat(1.0 / joint_k);
                let target = p.rot * p.joint_rest.inverse();
                let c = darboux(&self.q[last], &target);
                // Per axis of the last frame: the plug's inverse inertia about it.
                let mut dl = Vector3::zeros();
                for axis in 0..3 {
                    let a_world = self.q[last] * Vector3::ith(axis, 1.0);
                    let wp = if p.awake {
                        a_world.dot(&p.inv_inertia_mul(&a_world))
                    } else {
                        0.0
                    };
                    let wsum = wa + wp;
                    if wsum <= 0.0 {
                        continue;
                    }
                    dl[axis] = -c[axis] / (wsum + a[axis] / h2);
                }
                let dl_world = self.q[last] * dl;
                if wa > 0.0 {
                    self.q[last] = rotate_by(&self.q[last], &(-dl_world * wa));
                }
                if p.awake {
                    let dtheta = p.inv_inertia_mul(&dl_world);
                    p.rotate(&dtheta);
                    self.x[n_seg] = p.attach();
                }
            }
        }
    }
}

/// One bend-twist projection of two free frames `a`, `b` (each of inverse
/// inertia `w`) with the rest Darboux vector `rest` and the per-axis factors
/// `inv = 1 / (2 w + alpha / h^2)`: the general projection of
/// [`Cable::solve_bend_twist`] written out on scalars for its most common case.
#[inline(always)]
fn free_pair_projection(
    a: &UnitQuaternion<f64>,
    b: &UnitQuaternion<f64>,
    rest: &Vector3<f64>,
    inv: &Vector3<f64>,
    w: f64,
) -> (UnitQuaternion<f64>, UnitQuaternion<f64>) {
    let (ax, ay, az, aw) = (a.i, a.j, a.k, a.w);
    let (bx, by, bz, bw) = (b.i, b.j, b.k, b.w);
    // r = conj(a) b.
    let rw = aw * bw + ax * bx + ay * by + az * bz;
    let rx = aw * bx - bw * ax - (ay * bz - az * by);
    let ry = aw * by - bw * ay - (az * bx - ax * bz);
    let rz = aw * bz - bw * az - (ax * by - ay * bx);
    let sign = if rw < 0.0 { -2.0 } else { 2.0 };
    // The multiplier, in frame a.
    let dx = -(rx * sign - rest.x) * inv.x;
    let dy = -(ry * sign - rest.y) * inv.y;
    let dz = -(rz * sign - rest.z) * inv.z;
    // u = a (0, d).
    let uw = -(ax * dx + ay * dy + az * dz);
    let ux = aw * dx + (ay * dz - az * dy);
    let uy = aw * dy + (az * dx - ax * dz);
    let uz = aw * dz + (ax * dy - ay * dx);
    // v = u r.
    let vw = uw * rw - (ux * rx + uy * ry + uz * rz);
    let vx = uw * rx + rw * ux + (uy * rz - uz * ry);
    let vy = uw * ry + rw * uy + (uz * rx - ux * rz);
    let vz = uw * rz + rw * uz + (ux * ry - uy * rx);
    let ka = -0.5 * w;
    let kb = 0.5 * w;
    let new_a = nalgebra::Quaternion::new(aw + ka * uw, ax + ka * ux, ay + ka * uy, az + ka * uz);
    let new_b = nalgebra::Quaternion::new(bw + kb * vw, bx + kb * vx, by + kb * vy, bz + kb * vz);
    (renormalised(new_a), renormalised(new_b))
}

#[inline]
fn bend_multiplier(c: &Vector3<f64>, alpha: &Vector3<f64>, h2: f64, wsum: f64) -> Vector3<f64> {
    Vector3::new(
        -c.x / (wsum + alpha.x / h2),
        -c.y / (wsum + alpha.y / h2),
        -c.z / (wsum + alpha.z / h2),
    )
}
