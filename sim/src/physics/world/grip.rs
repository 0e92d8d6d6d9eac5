//! The friction grip of the fingers on the cable: who is pinched, the
//! limit surface over the patch, kinetic friction, held nodes meeting static
//! shapes (see the module docs of [`super`]).

use super::*;

/// The push of a static shape a sticking node passes to the fingers, at most,
/// as a multiple of its friction cone (just beyond it, so the grip slides).
const PENALTY_OVER_CONE: f64 = 1.05;

impl World {
    /// Width at which the fingers would touch a part between them, if the cable
    /// lies between the finger pads.
    pub(super) fn part_between_fingers(&self, tcp: &Isometry3<f64>, width_m: f64) -> Option<f64> {
        let h = finger_half_extents();
        let r = self.cable.params.radius_m;
        let inv = tcp.inverse();
        // The gap's box lies in this ball: nodes outside it need no transform.
        let centre = (tcp * Point3::new(0.0, 0.0, -h.z)).coords;
        let half_gap = 0.5 * width_m + 0.5 * r;
        let reach2 = h.x * h.x + h.z * h.z + half_gap * half_gap;
        let between = self.cable.x.iter().any(|x| {
            if (x - centre).norm_squared() > reach2 {
                return false;
            }
            let t = inv * Point3::from(*x);
            t.x.abs() <= h.x
                && t.z <= 0.0
                && t.z >= -2.0 * h.z
                && t.y.abs() <= 0.5 * width_m + 0.5 * r
        });
        between.then_some(2.0 * r)
    }

    /// The normal impulse each finger's inner face may exert on the cable's
    /// segments this substep (see [`crate::physics::contacts::solve`]), while
    /// the fingers press with grip force: force-controlled fingers squeeze
    /// whatever lies between them with the gripper's force `F`, shared. The
    /// pinched nodes hold theirs (`F / n` a node and pad, by friction); the
    /// other cable between the pads (a segment pulled past the pinched
    /// nodes, a cable slipping out past the finger tips, nodes pinched next
    /// to the clamp) takes one more share, `F / (n + 1)` (all of `F` when no
    /// node is pinched), so that neither its normal force nor its friction
    /// grows beyond what the gripper presses with.
    ///
    /// A grasp still closing (no grip force yet) presses at most with the
    /// force it was commanded (the WSG-50 closes until that force is
    /// reached): a cable on the inner faces' edges that the part detection
    /// does not count (it bends out past the tips, or is clamped) is pushed
    /// with at most that.
    pub(super) fn squeeze_budget(&self, h: f64) -> Option<f64> {
        let force_n = if self.gripper.pinching() {
            self.gripper.actual_force_n()
        } else if let crate::physics::gripper::Motion::Grasp { force_n, .. } = self.gripper.motion {
            force_n * (1.0 + self.gripper.force_error)
        } else {
            return None;
        };
        let shares = self.grip.members.len() as f64 + 1.0;
        Some(force_n * h * h / shares)
    }

    /// Updates which nodes the fingers pinch; returns whether that changed.
    pub(super) fn update_grip_membership(&mut self, tcp: &Isometry3<f64>) -> bool {
        let pinching = self.gripper.pinching();
        if !pinching && !self.grip.active {
            return false;
        }
        let h = finger_half_extents();
        let r = self.cable.params.radius_m;
        let inv = tcp.inverse();
        // The pinch box (T: |x| <= h.x, -2 h.z <= z <= 0, |y| <= 2 r) lies in
        // this ball: nodes outside it need no transform.
        let centre = (tcp * Point3::new(0.0, 0.0, -h.z)).coords;
        let reach2 = h.x * h.x + h.z * h.z + 4.0 * r * r;
        let was_active = self.grip.active;
        let mut changed = false;
        self.grip.active = false;
        for k in 0..self.cable.nodes() {
            if !self.grip.member[k] && (self.cable.x[k] - centre).norm_squared() > reach2 {
                continue;
            }
            let inside = pinching && !self.cable.is_plug_node(k) && k != 0 && {
                let t = inv * Point3::from(self.cable.x[k]);
                t.x.abs() <= h.x && t.z <= 0.0 && t.z >= -2.0 * h.z && t.y.abs() <= 2.0 * r
            };
            if inside && !self.grip.member[k] {
                // Entering the pinch where the closing fingers' contacts left it.
                let t = inv * Point3::from(self.cable.x[k]);
                self.grip.offset_m[k] = t.y;
                if self.sleep.asleep[k] {
                    self.wake(k);
                }
            }
            changed |= inside != self.grip.member[k];
            self.grip.member[k] = inside;
            self.grip.active |= inside;
        }
        if changed {
            let member = &self.grip.member;
            self.grip.members.clear();
            self.grip
                .members
                .extend((0..member.len()).filter(|&k| member[k]));
        }
        if !self.grip.active || !was_active {
            changed |= self.grip.sliding;
            self.grip.sliding = false;
        }
        self.mobility_dirty |= changed;
        changed
    }

    /// The sliding pinch's plane turns with the fingers.
    pub(super) fn turn_pinch_plane(&mut self, tcp: &Isometry3<f64>) {
        let normal = tcp.rotation * Vector3::y();
        for &k in &self.grip.members {
            if !self.holders.iter().any(|hd| hd.node == k) {
                self.cable.mobility[k] = Mobility::Plane(normal);
            }
        }
    }

    /// Kinetic friction on sliding pinched nodes, per node and pad: a force
    /// `mu_k * 2 F / n` on each (its share `F / n` of the grip force on each of
    /// the two pads), against that node's own slide relative to the pads,
    /// applied to the positions the constraints and contacts left. As position
    /// based friction does, it takes away at most the slide the node has
    /// made this substep: friction stops a slide, it never reverses it (a
    /// light grip's friction on a node weighing a fraction of a gram would
    /// otherwise overshoot every substep, and the board, stopping the
    /// downward overshoots only, would pump the cable up between the pads).
    pub(super) fn grip_kinetic_friction(
        &mut self,
        h: f64,
        tcp: &Isometry3<f64>,
        pad_motion: &Isometry3<f64>,
    ) {
        let count = self.grip.members.len();
        if count == 0 {
            return;
        }
        let normal = tcp.rotation * Vector3::y();
        let mu_k = self.friction.finger * self.friction.kinetic_ratio;
        let per_node = mu_k * 2.0 * self.gripper.actual_force_n() / count as f64;
        for &k in &self.grip.members {
            let carried = (pad_motion * Point3::from(self.cable.x_prev[k])).coords;
            let d = self.cable.x[k] - carried;
            let d = d - normal * d.dot(&normal);
            self.grip.drive_m[k] = d;
            let w = self.cable.base_inv_mass(k);
            let full = per_node * h * h * w;
            let dir = d.try_normalize(1e-12).unwrap_or(self.grip.slide_dir[k]);
            let shift = full.min(d.norm());
            let impulse = if w > 0.0 {
                -dir * (shift / w)
            } else {
                -dir * (per_node * h * h)
            };
            self.cable.apply(k, &impulse);
            // The fingers feel the opposite of the friction on the cable.
            self.grip.accum[k] -= impulse / (h * h);
        }
    }

    /// Static shapes pushing on sticking pinched nodes: the fingers drive them
    /// into the shape, which pushes back with the arm's contact stiffness
    /// ([`spec::sim_model::ARM_CONTACT_STIFFNESS_N_PER_M`]) on the penetration;
    /// the push reaches the fingers through the grip's friction.
    pub(super) fn grip_static_penalty(&mut self, contacts: &[Contact]) {
        let k_env = spec::sim_model::ARM_CONTACT_STIFFNESS_N_PER_M;
        for &k in &self.grip.members {
            self.grip.penalty[k] = Vector3::zeros();
        }
        let member = &self.grip.member;
        for c in contacts {
            let Other::Static(_) = c.other else { continue };
            let shares: [(usize, f64); 2] = match c.body {
                Body::Node(k) if member[k] => [(k, 1.0), (k, 0.0)],
                Body::Segment { j, t } if member[j] && member[j + 1] => [(j, 1.0 - t), (j + 1, t)],
                _ => continue,
            };
            let Some(gap) = crate::physics::contacts::static_gap(&self.cable, c) else {
                continue;
            };
            if gap >= 0.0 {
                continue;
            }
            let push = c.normal_other * (k_env * -gap);
            for (k, share) in shares {
                self.grip.penalty[k] += push * share;
            }
        }
        // A node passes to the fingers at most a little more than its cone
        // holds: beyond that it slips (the grip starts sliding this substep),
        // it does not press the arm with the shape's stiffness.
        let cap = PENALTY_OVER_CONE * self.friction.finger * 2.0 * self.gripper.actual_force_n()
            / self.grip.members.len().max(1) as f64;
        for &k in &self.grip.members {
            let f = self.grip.penalty[k].norm();
            if f > cap {
                self.grip.penalty[k] *= cap / f;
            }
        }
    }

    /// After a substep. A sticking grip sums the force each pinched node exerts
    /// on the fingers (the constraints' reactions, its weight, static shapes
    /// pushing it) into the resultant in the pad plane and the moment about the
    /// pad normal at the patch's centre, and compares them with the patch's
    /// limit surface: every node's friction cone (`mu_s` times its share
    /// `F / n` of the grip force, on each of the two pads) summed over the
    /// patch gives the largest force `mu_s 2 F` and the largest moment
    /// `mu_s 2 F / n * sum |r_k|`; the ellipse through both (Howe and Cutkosky
    /// 1996) is the limit. Beyond it every node slides, each in the direction
    /// the patch's rigid slip gives it (normal to the ellipse). A sliding grip
    /// sticks again once the nodes no longer move along their slides relative
    /// to the fingers.
    pub(super) fn grip_after_substep(
        &mut self,
        h: f64,
        gravity: &Vector3<f64>,
        tcp: &Isometry3<f64>,
        pad_motion: &Isometry3<f64>,
        contacts: &[Contact],
    ) {
        let count = self.grip.members.len();
        if count == 0 {
            return;
        }
        if !self.grip.sliding {
            self.grip_static_penalty(contacts);
        }
        let normal = tcp.rotation * Vector3::y();
        let in_plane = |v: Vector3<f64>| v - normal * v.dot(&normal);
        let m = 1.0 / self.cable.node_inv_mass;
        let centre = self
            .grip
            .members
            .iter()
            .map(|&k| self.cable.x[k])
            .sum::<Vector3<f64>>()
            / count as f64;
        let mut total = Vector3::zeros();
        let mut moment = 0.0;
        let mut lever_sum = 0.0;
        for &k in &self.grip.members {
            let f = if self.grip.sliding {
                self.cable.reaction[k] / (h * h)
            } else {
                self.cable.reaction[k] / (h * h) + gravity * m + self.grip.penalty[k]
            };
            self.grip.accum[k] += f;
            let r = in_plane(self.cable.x[k] - centre);
            total += f;
            moment += r.cross(&f).dot(&normal);
            lever_sum += r.norm();
        }
        let per_node_limit =
            self.friction.finger * 2.0 * self.gripper.actual_force_n() / count as f64;
        if self.grip.sliding {
            let mut power = 0.0;
            let mut slip = 0.0;
            for &k in &self.grip.members {
                let carried = (pad_motion * Point3::from(self.cable.x_prev[k])).coords;
                let u = in_plane((self.cable.x[k] - carried) / h);
                slip += u.norm() * h / count as f64;
                // The grip goes on sliding while something drives the nodes
                // along their slides, even where the friction stopped them
                // this substep (position based friction holds them then, as
                // a static grip would); it sticks once nothing does.
                let drive = in_plane(self.grip.drive_m[k] / h);
                power += drive.dot(&self.grip.slide_dir[k]);
                let speed = drive.norm();
                if speed > 1e-9 {
                    self.grip.slide_dir[k] = drive / speed;
                }
            }
            self.grip.slip_m += slip;
            if power <= 0.0 {
                self.grip.sliding = false;
            }
        } else {
            let force_limit = per_node_limit * count as f64;
            let moment_limit = per_node_limit * lever_sum;
            let tangential = in_plane(total);
            let f_frac = tangential.norm() / force_limit.max(1e-12);
            let m_frac = if moment_limit > 1e-12 {
                moment.abs() / moment_limit
            } else {
                0.0
            };
            self.grip.load_fraction = (f_frac, m_frac);
            if f_frac * f_frac + m_frac * m_frac > 1.0 {
                self.grip.sliding = true;
                // The patch's rigid slip: velocity along the force, turning
                // along the moment, weighted by the ellipse's normal.
                let v = tangential / (force_limit * force_limit).max(1e-12);
                let w = if moment_limit > 1e-12 {
                    moment / (moment_limit * moment_limit)
                } else {
                    0.0
                };
                for &k in &self.grip.members {
                    let r = in_plane(self.cable.x[k] - centre);
                    let u = v + normal.cross(&r) * w;
                    let norm = u.norm();
                    self.grip.slide_dir[k] = if norm > 1e-15 {
                        u / norm
                    } else {
                        tangential.normalize()
                    };
                }
            }
        }
    }
}
