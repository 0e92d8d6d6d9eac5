//! The fixed step and the mobilities the grip, sleep, the clamp and the
//! holders give the nodes.

use super::*;

impl World {
    /// The mobilities and held frames the grip, sleep, the clamp and the
    /// holders give now.
    pub(super) fn fresh_mobility(&self, tcp: &Isometry3<f64>) -> (Vec<Mobility>, Vec<bool>) {
        let mut mobility = vec![Mobility::Free; self.cable.nodes()];
        let mut q_fixed = vec![false; self.cable.segments()];
        self.fill_mobility(tcp, &mut mobility, &mut q_fixed);
        (mobility, q_fixed)
    }

    pub(super) fn fill_mobility(
        &self,
        tcp: &Isometry3<f64>,
        mobility: &mut [Mobility],
        q_fixed: &mut [bool],
    ) {
        let n = mobility.len();
        let normal = tcp.rotation * Vector3::y();
        let (member, asleep) = (&self.grip.member[..n], &self.sleep.asleep[..n]);
        let pinched = if self.grip.sliding {
            Mobility::Plane(normal)
        } else {
            Mobility::Fixed
        };
        for ((m, pinch), sleeps) in mobility.iter_mut().zip(member).zip(asleep) {
            *m = if *pinch {
                pinched
            } else if *sleeps {
                Mobility::Fixed
            } else {
                Mobility::Free
            };
        }
        if self.cable.clamp_frame.is_some() && n > 0 {
            mobility[0] = Mobility::Fixed;
        }
        for h in &self.holders {
            if h.node < n {
                mobility[h.node] = Mobility::Fixed;
            }
        }
        let any_holders = !self.holders.is_empty();
        for (j, fixed) in q_fixed.iter_mut().enumerate() {
            let both_fixed = matches!(mobility[j], Mobility::Fixed)
                && matches!(mobility[j + 1], Mobility::Fixed);
            // The grip holds nodes, not frames: a frame between two pinched
            // nodes follows them through shear, so the bending moment the cable
            // brings into the grasp reaches the nodes (and the friction).
            *fixed = both_fixed && {
                let sleeping = asleep[j] && asleep[j + 1];
                let clamp_sleep = j == 0 && asleep.get(1).copied().unwrap_or(false);
                let held = any_holders
                    && self.holders.iter().any(|h| h.node == j)
                    && self.holders.iter().any(|h| h.node == j + 1);
                sleeping || clamp_sleep || held
            };
        }
    }

    pub(super) fn assign_mobility(&mut self, tcp: &Isometry3<f64>) {
        self.mobility_sliding = self.grip.sliding;
        self.mobility_dirty = false;
        self.mobility_holders.clear();
        self.mobility_holders
            .extend(self.holders.iter().map(|hd| hd.node));
        let mut mobility = std::mem::take(&mut self.cable.mobility);
        let mut q_fixed = std::mem::take(&mut self.cable.q_fixed);
        self.fill_mobility(tcp, &mut mobility, &mut q_fixed);
        self.cable.mobility = mobility;
        self.cable.q_fixed = q_fixed;
        self.cable.refresh_busy();
    }

    /// Debug builds check that mobilities kept from an earlier substep are
    /// the ones [`World::assign_mobility`] would give now.
    pub(super) fn debug_check_mobility(&self, tcp: &Isometry3<f64>) {
        if cfg!(debug_assertions) {
            let (mobility, q_fixed) = self.fresh_mobility(tcp);
            debug_assert!(
                mobility == self.cable.mobility && q_fixed == self.cable.q_fixed,
                "kept mobilities are stale at t = {} s",
                self.time_s
            );
        }
    }

    /// Advances one fixed step.
    pub fn step(&mut self) {
        let dt = self.config.dt_s;
        let substeps = self.config.substeps.max(1);
        let h = dt / substeps as f64;
        let gravity = self.config.gravity;

        // 1. Devices.
        let tcp0 = self.arm.physical_tcp_in_board();
        let width0 = self.gripper.pad_gap_m();
        let part = match (
            self.part_between_fingers(&tcp0, width0),
            self.plug_between_fingers(&tcp0, width0),
        ) {
            (Some(a), Some((b, _))) => Some(a.max(b)),
            (a, b) => a.or(b.map(|(w, _)| w)),
        };
        self.arm.step(dt, self.tcp_wrench_in_board);
        self.gripper.step(dt, part);
        let tcp1 = self.arm.physical_tcp_in_board();
        let width1 = self.gripper.pad_gap_m();
        let fingers1 = finger_poses(&tcp1, width1);

        // 2. Wake near the fingers and the plug, and what a holder took.
        if self.config.sleeping {
            self.wake_near_movers(&tcp0, &tcp1, width0.max(width1));
        }
        for i in 0..self.holders.len() {
            let k = self.holders[i].node;
            if k < self.cable.nodes() && self.sleep.asleep[k] {
                self.sleep.wakes[1] += 1;
                self.wake(k);
            }
        }
        self.update_grip_membership(&tcp0);
        self.update_plug_grip(&tcp0);

        // 3. Contacts for the step.
        let mut scratch = std::mem::take(&mut self.scratch);
        let asleep = &self.sleep.asleep;
        scratch.seg_awake.clear();
        scratch
            .seg_awake
            .extend(asleep.windows(2).map(|w| !(w[0] && w[1])));
        let member = &self.grip.member;
        scratch.skip_finger.clear();
        scratch
            .skip_finger
            .extend(member.windows(2).map(|w| w[0] || w[1]));
        let (seg_awake, skip_finger) = (&scratch.seg_awake, &scratch.skip_finger);
        let finger_travel = (tcp1.translation.vector - tcp0.translation.vector).norm()
            + (width1 - width0).abs()
            + tcp1.rotation.angle_to(&tcp0.rotation) * 0.06;
        let mut contacts = std::mem::take(&mut self.contacts);
        self.detector.detect(
            &self.cable,
            seg_awake,
            &self.statics,
            Some(&fingers1),
            skip_finger,
            &self.friction,
            self.config.contact_margin_m + finger_travel,
            dt,
            &mut contacts,
        );
        self.cable_contacts
            .detect(&self.cable, seg_awake, self.config.contact_margin_m, dt);

        for a in self.grip.accum.iter_mut() {
            *a = Vector3::zeros();
        }
        let mut holder_accum = vec![Vector3::zeros(); self.holders.len()];
        let holder_start: Vec<Vector3<f64>> = self
            .holders
            .iter()
            .map(|hd| self.cable.x[hd.node])
            .collect();

        let n_nodes = self.cable.nodes();
        scratch.boundary.clear();
        for k in 0..n_nodes {
            let asleep = &self.sleep.asleep;
            if (asleep[k] && ((k > 0 && !asleep[k - 1]) || (k + 1 < n_nodes && !asleep[k + 1])))
                || self.cable.is_plug_node(k)
            {
                scratch.boundary.push(k);
            }
        }
        let boundary = &scratch.boundary;

        // 4. Substeps.
        for s in 0..substeps {
            let a = s as f64 / substeps as f64;
            let b = (s + 1) as f64 / substeps as f64;
            let tcp_a = interpolate(&tcp0, &tcp1, a);
            let tcp_b = interpolate(&tcp0, &tcp1, b);
            let width_a = width0 + (width1 - width0) * a;
            let width_b = width0 + (width1 - width0) * b;
            let fingers_a = finger_poses(&tcp_a, width_a);
            let fingers_b = finger_poses(&tcp_b, width_b);
            // Mobility changes within a step only where the fingers pinch.
            if s == 0 {
                let changed = self.update_grip_membership(&tcp_a);
                let holders_moved = self.holders.len() != self.mobility_holders.len()
                    || self
                        .holders
                        .iter()
                        .zip(&self.mobility_holders)
                        .any(|(hd, k)| hd.node != *k);
                if changed
                    || holders_moved
                    || self.mobility_dirty
                    || self.grip.sliding != self.mobility_sliding
                {
                    self.assign_mobility(&tcp_a);
                } else {
                    if self.grip.sliding {
                        self.turn_pinch_plane(&tcp_a);
                    }
                    self.debug_check_mobility(&tcp_a);
                }
            } else if self.grip.active || self.gripper.pinching() {
                let changed = self.update_grip_membership(&tcp_a);
                if changed || self.grip.sliding != self.mobility_sliding {
                    self.assign_mobility(&tcp_a);
                } else {
                    if self.grip.sliding {
                        self.turn_pinch_plane(&tcp_a);
                    }
                    self.debug_check_mobility(&tcp_a);
                }
            }

            for (k, f) in &self.external_forces {
                if *k < self.cable.nodes() {
                    let w = self.cable.base_inv_mass(*k);
                    self.cable.v[*k] += f * (h * w);
                }
            }
            for &k in &self.grip.members {
                self.cable.owner_moves(k);
            }
            for hd in &self.holders {
                if hd.node < self.cable.nodes() {
                    self.cable.owner_moves(hd.node);
                }
            }
            self.cable
                .predict(h, &gravity, spec::sim_model::AIR_DAMPING_PER_S);
            self.carry_plug(&tcp_b);

            // Owners move their fixed nodes.
            let pad_motion = tcp_b * tcp_a.inverse();
            if self.grip.active {
                let normal = tcp_b.rotation * Vector3::y();
                let mid = tcp_b.translation.vector;
                for &k in &self.grip.members {
                    if self.grip.sliding {
                        // A sliding node stays in its plane between the pads.
                        let d = normal.dot(&(self.cable.x[k] - mid)) - self.grip.offset_m[k];
                        self.cable.x[k] -= normal * d;
                    } else {
                        self.cable.x[k] = (pad_motion * Point3::from(self.cable.x[k])).coords;
                    }
                }
            }
            for (i, hd) in self.holders.iter().enumerate() {
                if hd.node < self.cable.nodes() {
                    self.cable.x[hd.node] =
                        holder_start[i] + (hd.target_in_board_m - holder_start[i]) * b;
                }
            }

            self.cable.solve_bend_twist(h);
            self.cable.solve_shear();
            self.cable.solve_stretch(h);
            let squeeze_budget = self.squeeze_budget(h);
            crate::physics::contacts::solve(
                &mut self.cable,
                &mut contacts,
                Some(&fingers_b),
                Some(&fingers_a),
                squeeze_budget,
            );
            self.cable_contacts.solve(&mut self.cable);
            crate::physics::receptacle::hold(&mut self.cable, &self.fixtures, h);
            if self.grip.active && self.grip.sliding {
                self.grip_kinetic_friction(h, &tcp_b, &pad_motion);
            }
            self.cable.update_velocities(h);
            self.settle_released_plug();
            if self.grip.active {
                self.grip_after_substep(h, &gravity, &tcp_b, &pad_motion, &contacts);
            }
            if self.plug_grip.held || self.plug_grip.slipping {
                self.plug_grip_after_substep(h, &gravity, &tcp_a, &tcp_b, &contacts);
            }
            for (i, hd) in self.holders.iter().enumerate() {
                holder_accum[i] += self.cable.reaction[hd.node] / (h * h);
            }
            if self.config.sleeping {
                // Only the ends of sleeping runs (and the plug) feel the awake cable.
                let scale = 1.0 / (h * h * substeps as f64);
                for &k in boundary {
                    self.sleep.force[k] += self.cable.reaction[k] * scale;
                }
            }
        }
        if self.config.sleeping {
            self.wake_by_force(&gravity);
        }
        for a in self.grip.accum.iter_mut() {
            *a /= substeps as f64;
        }
        self.grip.node_force_n.clone_from(&self.grip.accum);
        self.finish_plug_grip(substeps);
        for (i, hd) in self.holders.iter_mut().enumerate() {
            hd.force_n = holder_accum[i] / substeps as f64;
        }

        self.cable.plastic_flow();

        // 5. Sleep, wrench, pad contact.
        self.mark_support(&contacts);
        if self.config.sleeping {
            self.fall_asleep();
        }
        self.scratch = scratch;
        self.contacts = contacts;
        self.sum_wrench_and_pad(&tcp1, &fingers1, substeps as f64 * h * h);
        self.time_s += dt;
        self.steps += 1;
    }
}
