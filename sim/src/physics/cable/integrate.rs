//! Prediction of a substep, velocities from its motion, and the velocity-level
//! damping of bend and twist.

use nalgebra::{UnitQuaternion, Vector3};

use super::rotation::{
    angular_velocity, angular_velocity_with, renormalised, rotate_by, tangent_of,
};
use super::{Cable, Mobility};

impl Cable {
    /// Predicts positions and orientations for a substep of `h` seconds under
    /// `gravity`; fixed nodes stay (their owner moves them). Only the busy runs
    /// take part: their start-of-substep state is stored and their reactions
    /// cleared.
    pub fn predict(&mut self, h: f64, gravity: &Vector3<f64>, damping_per_s: f64) {
        let keep = 1.0 / (1.0 + damping_per_s * h);
        let n = self.x.len();
        let ranges = std::mem::take(&mut self.ranges);
        for r in &ranges {
            let nodes = r.start..r.end + 1;
            self.x_prev[nodes.clone()].copy_from_slice(&self.x[nodes.clone()]);
            self.reaction[nodes].fill(Vector3::zeros());
            self.q_prev[r.clone()].copy_from_slice(&self.q[r.clone()]);
        }
        if self.plug.is_some() {
            self.reaction[n - 1] = Vector3::zeros();
        }
        let dv = gravity * h;
        for r in &ranges {
            let nodes = r.start..r.end + 1;
            let plain = &self.node_plain[nodes.clone()];
            let node_w = &self.node_w[nodes.clone()];
            for (((x, v), plain), w) in self.x[nodes.clone()]
                .iter_mut()
                .zip(&mut self.v[nodes.clone()])
                .zip(plain)
                .zip(node_w)
            {
                if *plain {
                    if *w > 0.0 {
                        *v = (*v + dv) * keep;
                        *x += *v * h;
                    } else {
                        *v = Vector3::zeros();
                    }
                }
            }
            for k in nodes {
                if self.node_plain[k] || self.is_plug_node(k) {
                    continue;
                }
                match self.mobility[k] {
                    Mobility::Fixed => self.v[k] = Vector3::zeros(),
                    Mobility::Free => {
                        self.v[k] = (self.v[k] + dv) * keep;
                        self.x[k] += self.v[k] * h;
                    }
                    Mobility::Plane(m) => {
                        let v = (self.v[k] + dv) * keep;
                        self.v[k] = v - m * v.dot(&m);
                        self.x[k] += self.v[k] * h;
                    }
                }
            }
            for ((q, omega), fixed) in self.q[r.clone()]
                .iter_mut()
                .zip(&mut self.omega[r.clone()])
                .zip(&self.q_fixed[r.clone()])
            {
                if *fixed {
                    *omega = Vector3::zeros();
                    continue;
                }
                *omega *= keep;
                *q = rotate_by(q, &(*omega * h));
            }
        }
        self.ranges = ranges;
        if let Some(p) = &mut self.plug {
            p.com_prev = p.com;
            p.rot_prev = p.rot;
            if p.awake {
                p.vel = (p.vel + gravity * h) * keep;
                // Gyroscopic term of the rigid body, explicit.
                let local_w = p.rot.inverse_transform_vector(&p.omega);
                let l = local_w.component_mul(&p.inertia_body);
                let torque = -local_w.cross(&l);
                let local_w = local_w + torque.component_mul(&p.inv_inertia_body) * h;
                p.omega = p.rot * local_w * keep;
                p.com += p.vel * h;
                let w = p.omega * h;
                p.rot = rotate_by(&p.rot, &w);
            }
            let k = n - 1;
            self.x[k] = p.attach();
        }
    }

    /// Updates velocities from the substep's motion and stores the damping reference.
    pub fn update_velocities(&mut self, h: f64) {
        let inv_h = 1.0 / h;
        let ranges = std::mem::take(&mut self.ranges);
        for r in &ranges {
            let nodes = r.start..r.end + 1;
            let x = &self.x[nodes.clone()];
            let x_prev = &self.x_prev[nodes.clone()];
            let mobility = &self.mobility[nodes.clone()];
            let plain = &self.node_plain[nodes.clone()];
            let node_w = &self.node_w[nodes.clone()];
            for (i, v) in self.v[nodes].iter_mut().enumerate() {
                let held = if plain[i] {
                    node_w[i] <= 0.0
                } else {
                    matches!(mobility[i], Mobility::Fixed)
                };
                *v = if held {
                    Vector3::zeros()
                } else {
                    (x[i] - x_prev[i]) * inv_h
                };
            }
            let q_prev = &self.q_prev[r.clone()];
            let q_fixed = &self.q_fixed[r.clone()];
            for (omega, ((q, q_prev), fixed)) in self.omega[r.clone()]
                .iter_mut()
                .zip(self.q[r.clone()].iter_mut().zip(q_prev).zip(q_fixed))
            {
                *omega = if *fixed {
                    Vector3::zeros()
                } else {
                    *q = renormalised(q.into_inner());
                    angular_velocity_with(q_prev, q, 2.0 * inv_h)
                };
            }
        }
        self.ranges = ranges;
        if let Some(p) = &mut self.plug {
            if p.awake {
                p.rot = UnitQuaternion::new_normalize(p.rot.into_inner());
                p.vel = (p.com - p.com_prev) * inv_h;
                p.omega = angular_velocity(&p.rot_prev, &p.rot, h);
            } else {
                p.vel = Vector3::zeros();
                p.omega = Vector3::zeros();
            }
        }
        self.damp_bending(h);
    }

    /// Velocity-level Rayleigh damping of bend and twist. Bending: the rate at
    /// which neighbouring segments turn against each other, measured from the node
    /// velocities, meets a viscous torque `beta * EI / l`, applied implicitly as
    /// node impulses; twist: the relative spin of neighbouring frames about d3
    /// meets `beta * GJ / l`. Nothing moves at rest, so every static equilibrium
    /// stays where it is.
    fn damp_bending(&mut self, h: f64) {
        let l = self.params.segment_length_m;
        let beta = self.params.bend_damping_s;
        if beta <= 0.0 {
            return;
        }
        let c_bend = beta * self.params.bending_stiffness_nm2 / l;
        let c_twist = beta * self.params.torsional_stiffness_nm2 / l;
        let inv_l = 1.0 / l;
        let inv_l2 = inv_l * inv_l;
        // Impulses move free nodes that are not the plug's (`w_of`).
        let seg_inv_inertia = self.seg_inv_inertia;
        // Three free inner nodes and two free frames: the usual case, its
        // factors computed once.
        let inner = self.node_inv_mass;
        let bend_common = -c_bend * h / (1.0 + c_bend * h * 6.0 * inner * inv_l2);
        let q_common = 2.0 * self.seg_inv_inertia;
        let twist_common = c_twist * h / (1.0 + c_twist * h * q_common);
        let turn_common = c_bend * h / (1.0 + c_bend * h * q_common);
        let ranges = std::mem::take(&mut self.ranges);
        let last_pair = self.q.len().saturating_sub(1);
        for r in &ranges {
            let pairs = r.start.saturating_sub(1)..r.end.min(last_pair);
            if pairs.is_empty() {
                continue;
            }
            // Pair i joins segments p + i and p + i + 1 over nodes p + i ..= p + i + 2.
            let p = pairs.start;
            let count = pairs.len();
            let x = &self.x[p..p + count + 2];
            let v = &mut self.v[p..p + count + 2];
            let plain = &self.node_plain[p..p + count + 2];
            let node_w = &self.node_w[p..p + count + 2];
            let q = &self.q[p..p + count + 1];
            let q_fixed = &self.q_fixed[p..p + count + 1];
            let omega = &mut self.omega[p..p + count + 1];
            let w_of = |i: usize| if plain[i] { node_w[i] } else { 0.0 };
            let seg_w = |i: usize| if q_fixed[i] { 0.0 } else { seg_inv_inertia };
            // Three colours: pairs i and i + 3 share no node and no frame.
            for colour in 0..3 {
                for i in (colour..count).step_by(3) {
                    let (w0, w1, w2) = (w_of(i), w_of(i + 1), w_of(i + 2));
                    let wsum = (w0 + 4.0 * w1 + w2) * inv_l2;
                    if w0 == inner && w1 == inner && w2 == inner {
                        // Three free inner nodes: on scalars.
                        let k = bend_common * inv_l2 * inv_l2 * inner;
                        let (xa, xb, xc) = (&x[i], &x[i + 1], &x[i + 2]);
                        let (ax, ay, az) = (xb.x - xa.x, xb.y - xa.y, xb.z - xa.z);
                        let (bx, by, bz) = (xc.x - xb.x, xc.y - xb.y, xc.z - xb.z);
                        let (va, vb, vc) = (v[i], v[i + 1], v[i + 2]);
                        let (dax, day, daz) = (vb.x - va.x, vb.y - va.y, vb.z - va.z);
                        let (dbx, dby, dbz) = (vc.x - vb.x, vc.y - vb.y, vc.z - vb.z);
                        // Torque impulse / k = b x dvb - a x dva.
                        let tx = (by * dbz - bz * dby) - (ay * daz - az * day);
                        let ty = (bz * dbx - bx * dbz) - (az * dax - ax * daz);
                        let tz = (bx * dby - by * dbx) - (ax * day - ay * dax);
                        // Node impulses (t x a, t x b) times k.
                        let uax = (ty * az - tz * ay) * k;
                        let uay = (tz * ax - tx * az) * k;
                        let uaz = (tx * ay - ty * ax) * k;
                        let ubx = (ty * bz - tz * by) * k;
                        let uby = (tz * bx - tx * bz) * k;
                        let ubz = (tx * by - ty * bx) * k;
                        v[i] = Vector3::new(va.x + uax, va.y + uay, va.z + uaz);
                        v[i + 1] =
                            Vector3::new(vb.x - uax - ubx, vb.y - uay - uby, vb.z - uaz - ubz);
                        v[i + 2] = Vector3::new(vc.x + ubx, vc.y + uby, vc.z + ubz);
                    } else if wsum > 0.0 {
                        let factor = if w0 == inner && w1 == inner && w2 == inner {
                            bend_common
                        } else {
                            -c_bend * h / (1.0 + c_bend * h * wsum)
                        };
                        let ea = (x[i + 1] - x[i]) * inv_l;
                        let eb = (x[i + 2] - x[i + 1]) * inv_l;
                        let wa = ea.cross(&(v[i + 1] - v[i]));
                        let wb = eb.cross(&(v[i + 2] - v[i + 1]));
                        let torque_impulse = (wb - wa) * (factor * inv_l);
                        let ua = torque_impulse.cross(&ea) * inv_l;
                        let ub = torque_impulse.cross(&eb) * inv_l;
                        v[i] += ua * w0;
                        v[i + 1] -= (ua + ub) * w1;
                        v[i + 2] += ub * w2;
                    }
                    let (qa, qb) = (seg_w(i), seg_w(i + 1));
                    let qsum = qa + qb;
                    if qsum == q_common {
                        // Two free frames: on scalars.
                        let d3 = tangent_of(&q[i]);
                        let (oa, ob) = (omega[i], omega[i + 1]);
                        let (dx, dy, dz) = (ob.x - oa.x, ob.y - oa.y, ob.z - oa.z);
                        let along =
                            (dx * d3.x + dy * d3.y + dz * d3.z) * (twist_common - turn_common);
                        let ix = dx * turn_common + d3.x * along;
                        let iy = dy * turn_common + d3.y * along;
                        let iz = dz * turn_common + d3.z * along;
                        let k = seg_inv_inertia;
                        omega[i] = Vector3::new(oa.x + ix * k, oa.y + iy * k, oa.z + iz * k);
                        omega[i + 1] = Vector3::new(ob.x - ix * k, ob.y - iy * k, ob.z - iz * k);
                    } else if qsum > 0.0 {
                        let (twist, turn_f) = if qsum == q_common {
                            (twist_common, turn_common)
                        } else {
                            (
                                c_twist * h / (1.0 + c_twist * h * qsum),
                                c_bend * h / (1.0 + c_bend * h * qsum),
                            )
                        };
                        let d3 = tangent_of(&q[i]);
                        let dw = omega[i + 1] - omega[i];
                        let spin = d3 * dw.dot(&d3);
                        let turn = dw - spin;
                        let impulse = spin * twist + turn * turn_f;
                        omega[i] += impulse * qa;
                        omega[i + 1] -= impulse * qb;
                    }
                }
            }
        }
        self.ranges = ranges;
    }
}
