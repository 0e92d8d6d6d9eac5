//! The wrench on the tool and the contact on the gel pad, summed up after
//! each step.

use super::*;

impl World {
    pub(super) fn sum_wrench_and_pad(
        &mut self,
        tcp: &Isometry3<f64>,
        fingers: &FingerPoses,
        sum_h2: f64,
    ) {
        let mut force = Vector3::zeros();
        let mut torque = Vector3::zeros();
        let origin = tcp.translation.vector;
        let inv_rot = tcp.rotation.inverse();
        let mut points = Vec::new();
        // The grip.
        if self.grip.active {
            let members: Vec<usize> = (0..self.cable.nodes())
                .filter(|k| self.grip.member[*k])
                .collect();
            for &k in &members {
                let f = self.grip.node_force_n[k];
                force += f;
                torque += (self.cable.x[k] - origin).cross(&f);
            }
            self.grip_pad_elements(tcp, &members, &mut points);
        }
        // The held plug.
        self.plug_pad_elements(tcp, &mut force, &mut torque, &mut points);
        // Finger contacts.
        let r = self.cable.params.radius_m;
        for c in &self.contacts {
            let Other::Finger(i) = c.other else { continue };
            if c.impulse_normal <= 0.0 {
                continue;
            }
            let n_world = fingers.pose[i].rotation * c.normal_other;
            let on_cable = n_world * c.impulse_normal + c.impulse_friction;
            let f_on_finger = -on_cable / sum_h2;
            let at = (fingers.pose[i] * Point3::from(c.point_other)).coords;
            force += f_on_finger;
            torque += (at - origin).cross(&f_on_finger);
            if i == 0 && c.normal_other.y < -0.5 {
                let t = inv_rot * (at - origin);
                let p = pad_coordinates(&t);
                if inside_pad(&p) {
                    let f_t = inv_rot * f_on_finger;
                    let _ = r;
                    points.push(PadContactPoint {
                        position_in_pad_m: p,
                        normal_force_n: c.impulse_normal / sum_h2,
                        traction_n: Vector2::new(f_t.x, f_t.z),
                        shape: PadElementShape::Point,
                    });
                }
            }
        }
        // Fingers, gripper body and wrist against rigid things.
        let k_env = spec::sim_model::ARM_CONTACT_STIFFNESS_N_PER_M;
        let cuboid = Cuboid::new(fingers.half_extents);
        let (body, body_pose, wrist, wrist_pose) = gripper_body(tcp);
        let parts: [(&dyn Shape, Isometry3<f64>); 4] = [
            (&cuboid, fingers.pose[0]),
            (&cuboid, fingers.pose[1]),
            (&body, body_pose),
            (&wrist, wrist_pose),
        ];
        let mut deepest: f64 = 0.0;
        for (shape, pose) in parts {
            let aabb = shape.compute_aabb(&pose);
            for s in &self.statics.shapes {
                if !aabb.intersects(&s.aabb) {
                    continue;
                }
                if let Ok(Some(c)) = contact(&pose, shape, &s.pose, s.shape.as_ref(), 0.0)
                    && c.dist < 0.0
                {
                    let f = c.normal2.into_inner() * (k_env * -c.dist);
                    force += f;
                    torque += (c.point1.coords - origin).cross(&f);
                    deepest = deepest.max(-c.dist);
                }
            }
        }
        self.finger_penetration_m = deepest;
        self.tcp_wrench_in_board = Wrench {
            force_n: force,
            torque_nm: torque,
        };
        self.pad_contact = PadContact { points };
    }

    pub(super) fn grip_pad_elements(
        &self,
        tcp: &Isometry3<f64>,
        members: &[usize],
        out: &mut Vec<PadContactPoint>,
    ) {
        let l = self.cable.params.segment_length_m;
        // The widest imprint a stretch of cable leaves on the gel (half of it).
        let r =
            self.cable.params.radius_m * spec::sim_model::GEL_IMPRINT_MAX_WIDTH_OVER_CABLE_DIAMETER;
        let per_seg = (l / 0.0005).ceil() as usize;
        let segs: Vec<usize> = members
            .iter()
            .copied()
            .filter(|k| k + 1 < self.cable.nodes() && self.grip.member[k + 1])
            .collect();
        let force = self.gripper.actual_force_n();
        let inv = tcp.inverse();
        let inv_rot = tcp.rotation.inverse();
        let degree = |k: usize| {
            let mut d: f64 = 0.0;
            if k > 0 && self.grip.member[k - 1] {
                d += 1.0;
            }
            if k + 1 < self.cable.nodes() && self.grip.member[k + 1] {
                d += 1.0;
            }
            d
        };
        if segs.is_empty() {
            // A single pinched node: one element.
            if let Some(&k) = members.first() {
                let t = inv * Point3::from(self.cable.x[k]);
                let p = pad_coordinates(&t.coords);
                if inside_pad(&p) {
                    let f_t = inv_rot * (self.grip.node_force_n[k] * 0.5);
                    // The node stands for the cable from half a segment before
                    // it to half a segment after it, along its tangent.
                    let (ka, kb) = (k.saturating_sub(1), (k + 1).min(self.cable.nodes() - 1));
                    let d = inv_rot * (self.cable.x[kb] - self.cable.x[ka]);
                    out.push(PadContactPoint {
                        position_in_pad_m: p,
                        normal_force_n: force,
                        traction_n: Vector2::new(f_t.x, f_t.z),
                        shape: line_element(Vector2::new(d.x, d.z), 0.5 * l, r),
                    });
                }
            }
            return;
        }
        let total_elems = (segs.len() * per_seg) as f64;
        for &j in &segs {
            let (a, b) = (self.cable.x[j], self.cable.x[j + 1]);
            // Each element stands for its share of the segment, as seen on the pad.
            let along = inv_rot * (b - a);
            let along = Vector2::new(along.x, along.z);
            let shape = line_element(along, 0.5 * along.norm() / per_seg as f64, r);
            let fa = self.grip.node_force_n[j] * 0.5 / (degree(j).max(1.0) * per_seg as f64 * 0.5);
            let fb = self.grip.node_force_n[j + 1] * 0.5
                / (degree(j + 1).max(1.0) * per_seg as f64 * 0.5);
            for i in 0..per_seg {
                let s = (i as f64 + 0.5) / per_seg as f64;
                let p_world = a * (1.0 - s) + b * s;
                let t = inv * Point3::from(p_world);
                let p = pad_coordinates(&t.coords);
                if !inside_pad(&p) {
                    continue;
                }
                let f = fa * (1.0 - s) + fb * s;
                let f_t = inv_rot * f;
                out.push(PadContactPoint {
                    position_in_pad_m: p,
                    normal_force_n: force / total_elems,
                    traction_n: Vector2::new(f_t.x, f_t.z),
                    shape,
                });
            }
        }
    }
}
