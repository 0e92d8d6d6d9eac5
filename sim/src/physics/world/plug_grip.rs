//! The fingers grasping the plug (its shell or overmould) by friction.
//!
//! While the gripper presses with grip force and one of the plug's parts lies
//! between the finger pads (its centre inside the pads' reach, its extent along
//! the closing direction inside the opening), the plug sticks to the fingers:
//! it moves rigidly with them and the constraints meet it as infinitely heavy,
//! recording the force the cable exerts on it; with its weight and the push of
//! static shapes (a penalty with the arm's contact stiffness) that is the force
//! it exerts on the fingers. Above `mu_s 2 F` (two pads) in the pad plane it
//! slips for a step: a free body between the fingers, with kinetic friction
//! `mu_k 2 F` against its slip at the patch; it sticks again once the friction
//! could stop the slip. The pad contact is the face of the held part over the
//! pad, sampled on a 0.5 mm grid.

use super::*;

/// Spacing of the pad contact elements over a held plug's face, m.
pub const PLUG_PAD_GRID_M: f64 = 0.0005;

/// The fingers' hold on the plug.
#[derive(Debug, Clone, Default)]
pub struct PlugGrip {
    /// Whether the plug sticks to the fingers.
    pub held: bool,
    /// Whether it slips through them this step.
    pub slipping: bool,
    /// Which part is pinched: 0 the shell, 1 the overmould.
    pub part: usize,
    /// The shell frame S in T while held.
    pub shell_in_tcp: Isometry3<f64>,
    /// Force the plug exerts on the fingers (both), averaged over the last step, N, in B.
    pub force_n: Vector3<f64>,
    accum: Vector3<f64>,
    /// Steps left in which a just-released plug's speed is capped (see
    /// [`RELEASE_SETTLE_STEPS`]).
    pub settle_steps: u32,
}

/// Steps after the fingers let go of the plug (or it starts to slip) in which
/// its speed is capped at [`RELEASE_MAX_SPEED_M_PER_S`]. A held plug is
/// carried rigidly and the static world meets it as a stiff penalty, so it may
/// stand a fraction of a millimetre inside a surface; free again, the contact
/// projection takes it out of that overlap in one substep, and the position
/// change would become a speed of the overlap over the substep (0.14 mm gave
/// 0.5 m/s), an energy the penalty never stored. 5 ms at 1 kHz.
pub const RELEASE_SETTLE_STEPS: u32 = 5;

/// Speed cap of a just-released plug, m/s, and its spin cap, rad/s: above
/// what gravity gives a falling plug in [`RELEASE_SETTLE_STEPS`] (0.05 m/s),
/// so a genuine fall or a pull is hardly touched.
pub const RELEASE_MAX_SPEED_M_PER_S: f64 = 0.05;
pub const RELEASE_MAX_SPIN_RAD_PER_S: f64 = 5.0;

/// The plug's parts the fingers can grasp, in S: (centre, half extents): the
/// whole shell and the overmould.
pub fn plug_grasp_boxes() -> [(Vector3<f64>, Vector3<f64>); 2] {
    let [sx, sy, sl] = spec::plug::SHELL_SIZE_M;
    let [ox, oy, ol] = spec::plug::OVERMOULD_SIZE_M;
    [
        (
            Vector3::new(0.0, 0.0, -0.5 * sl),
            Vector3::new(0.5 * sx, 0.5 * sy, 0.5 * sl),
        ),
        (
            Vector3::new(0.0, 0.0, -sl - 0.5 * ol),
            Vector3::new(0.5 * ox, 0.5 * oy, 0.5 * ol),
        ),
    ]
}

impl World {
    /// The widest plug part between the finger pads: (its extent along T's y,
    /// which part).
    pub(super) fn plug_between_fingers(
        &self,
        tcp: &Isometry3<f64>,
        width_m: f64,
    ) -> Option<(f64, usize)> {
        let p = self.cable.plug.as_ref()?;
        let h = finger_half_extents();
        let shell_in_tcp = tcp.inverse() * p.shell_in_board();
        let r = shell_in_tcp.rotation.to_rotation_matrix();
        let mut best: Option<(f64, usize)> = None;
        for (i, (centre, half)) in plug_grasp_boxes().iter().enumerate() {
            let c = shell_in_tcp * Point3::from(*centre);
            if c.x.abs() > h.x || c.z > 0.0 || c.z < -2.0 * h.z {
                continue;
            }
            let extent_y: f64 = (0..3).map(|j| r[(1, j)].abs() * half[j]).sum();
            let slack = 0.5 * self.cable.params.radius_m;
            if c.y - extent_y < -0.5 * width_m - slack || c.y + extent_y > 0.5 * width_m + slack {
                continue;
            }
            let w = 2.0 * extent_y;
            if best.is_none_or(|(bw, _)| w > bw) {
                best = Some((w, i));
            }
        }
        best
    }

    /// Takes or lets go of the plug at the step's start.
    pub(super) fn update_plug_grip(&mut self, tcp: &Isometry3<f64>) {
        if self.cable.plug.is_none() {
            return;
        }
        let between = if self.gripper.pinching() {
            self.plug_between_fingers(tcp, self.gripper.pad_gap_m())
        } else {
            None
        };
        let grip = &mut self.plug_grip;
        let Some(p) = &mut self.cable.plug else {
            return;
        };
        match between {
            Some((_, part)) if !grip.slipping => {
                p.held = true;
                if !grip.held {
                    grip.held = true;
                    grip.part = part;
                    grip.shell_in_tcp = tcp.inverse() * p.shell_in_board();
                }
                if p.awake {
                    p.awake = false;
                    p.vel = Vector3::zeros();
                    p.omega = Vector3::zeros();
                    self.mobility_dirty = true;
                }
            }
            Some(_) => {
                // Slipping this step: a free body between the fingers.
                if p.held {
                    grip.settle_steps = RELEASE_SETTLE_STEPS;
                }
                grip.held = false;
                p.held = false;
                if !p.awake {
                    p.awake = true;
                    self.mobility_dirty = true;
                }
            }
            None => {
                grip.slipping = false;
                if p.held {
                    grip.settle_steps = RELEASE_SETTLE_STEPS;
                }
                p.held = false;
                if grip.held {
                    grip.held = false;
                    p.awake = true;
                    self.mobility_dirty = true;
                }
            }
        }
    }

    /// A held plug moves with the fingers (after the prediction).
    pub(super) fn carry_plug(&mut self, tcp_b: &Isometry3<f64>) {
        if !self.plug_grip.held {
            return;
        }
        let n = self.cable.nodes();
        if let Some(p) = &mut self.cable.plug {
            let s = tcp_b * self.plug_grip.shell_in_tcp;
            p.rot = s.rotation;
            p.com = s.translation.vector + s.rotation * p.com_in_shell;
            self.cable.x[n - 1] = p.attach();
        }
    }

    /// After a substep: the held plug's force on the fingers and the friction
    /// limit; a slipping plug's kinetic friction against its slip.
    pub(super) fn plug_grip_after_substep(
        &mut self,
        h: f64,
        gravity: &Vector3<f64>,
        tcp_a: &Isometry3<f64>,
        tcp_b: &Isometry3<f64>,
        contacts: &[Contact],
    ) {
        let n = self.cable.nodes();
        let normal = tcp_b.rotation * Vector3::y();
        let force = self.gripper.actual_force_n();
        let mu_s = self.friction.finger;
        let mu_k = mu_s * self.friction.kinetic_ratio;
        if self.plug_grip.held {
            let k_env = spec::sim_model::ARM_CONTACT_STIFFNESS_N_PER_M;
            let mut push = Vector3::zeros();
            for c in contacts {
                if !matches!(c.body, Body::Plug(_)) {
                    continue;
                }
                if let Some(gap) = crate::physics::contacts::static_gap(&self.cable, c)
                    && gap < 0.0
                {
                    push += c.normal_other * (k_env * -gap);
                }
            }
            push += self.cable_contacts.held_plug_push(&self.cable, h, k_env);
            let f = self.cable.reaction[n - 1] / (h * h) + gravity * spec::plug::MASS_KG + push;
            self.plug_grip.accum += f;
            let tangential = f - normal * f.dot(&normal);
            if tangential.norm() > mu_s * 2.0 * force {
                self.plug_grip.slipping = true;
            }
        } else if self.plug_grip.slipping {
            let part = self.plug_grip.part;
            let Some(p) = &mut self.cable.plug else {
                return;
            };
            let centre = p.point(&plug_grasp_boxes()[part].0);
            let carried = tcp_b * tcp_a.inverse() * Point3::from(p.com_prev);
            let slip = p.com - carried.coords;
            let slip = slip - normal * slip.dot(&normal);
            let s = slip.norm();
            if s < 1e-15 {
                self.plug_grip.slipping = false;
                return;
            }
            let dir = slip / s;
            let w = p.inv_mass_at(&centre, &dir);
            let stick = s / w.max(1e-12);
            let kinetic = mu_k * 2.0 * force * h * h;
            let impulse = -dir * stick.min(kinetic);
            p.apply_at(&centre, &impulse);
            self.cable.x[n - 1] = p.attach();
            self.plug_grip.accum -= impulse / (h * h);
            if stick <= mu_s * 2.0 * force * h * h {
                // Friction could stop it: it sticks from the next step.
                self.plug_grip.slipping = false;
            }
        }
    }

    /// After a substep's velocity update: a just-released plug's speed and
    /// spin capped (see [`RELEASE_SETTLE_STEPS`]).
    pub(super) fn settle_released_plug(&mut self) {
        if self.plug_grip.settle_steps == 0 {
            return;
        }
        if let Some(p) = &mut self.cable.plug
            && p.awake
            && !p.held
        {
            let v = p.vel.norm();
            if v > RELEASE_MAX_SPEED_M_PER_S {
                p.vel *= RELEASE_MAX_SPEED_M_PER_S / v;
            }
            let w = p.omega.norm();
            if w > RELEASE_MAX_SPIN_RAD_PER_S {
                p.omega *= RELEASE_MAX_SPIN_RAD_PER_S / w;
            }
        }
    }

    /// Closes the step's averages of the plug grip.
    pub(super) fn finish_plug_grip(&mut self, substeps: usize) {
        self.plug_grip.settle_steps = self.plug_grip.settle_steps.saturating_sub(1);
        self.plug_grip.force_n = self.plug_grip.accum / substeps as f64;
        self.plug_grip.accum = Vector3::zeros();
    }

    /// The held plug's wrench on the tool and its pad contact: the held part's
    /// face toward the gel pad, over the pad, on a [`PLUG_PAD_GRID_M`] grid
    /// (normal force shared evenly, traction half the plug's force).
    pub(super) fn plug_pad_elements(
        &self,
        tcp: &Isometry3<f64>,
        force: &mut Vector3<f64>,
        torque: &mut Vector3<f64>,
        out: &mut Vec<PadContactPoint>,
    ) {
        if !self.plug_grip.held && !self.plug_grip.slipping {
            return;
        }
        let Some(p) = &self.cable.plug else { return };
        let (centre, half) = plug_grasp_boxes()[self.plug_grip.part];
        let at = p.point(&centre);
        let f = self.plug_grip.force_n;
        *force += f;
        *torque += (at - tcp.translation.vector).cross(&f);
        // The part's extent in T's x and z: the face's rectangle in P.
        let shell_in_tcp = tcp.inverse() * p.shell_in_board();
        let r = shell_in_tcp.rotation.to_rotation_matrix();
        let c = shell_in_tcp * Point3::from(centre);
        let ext = |row: usize| -> f64 { (0..3).map(|j| r[(row, j)].abs() * half[j]).sum() };
        let lo = pad_coordinates(&(c.coords - Vector3::new(ext(0), 0.0, ext(2))));
        let hi = pad_coordinates(&(c.coords + Vector3::new(ext(0), 0.0, ext(2))));
        let [sx, sy] = spec::sim_model::PAD_SIZE_M;
        let (x0, x1) = (lo.x.max(-0.5 * sx), hi.x.min(0.5 * sx));
        let (y0, y1) = (lo.y.max(-0.5 * sy), hi.y.min(0.5 * sy));
        if x1 <= x0 || y1 <= y0 {
            return;
        }
        let nx = ((x1 - x0) / PLUG_PAD_GRID_M).ceil().max(1.0) as usize;
        let ny = ((y1 - y0) / PLUG_PAD_GRID_M).ceil().max(1.0) as usize;
        let count = (nx * ny) as f64;
        let f_t = tcp.rotation.inverse() * (f * 0.5);
        let grip = self.gripper.actual_force_n();
        for i in 0..nx {
            for j in 0..ny {
                let x = x0 + (x1 - x0) * (i as f64 + 0.5) / nx as f64;
                let y = y0 + (y1 - y0) * (j as f64 + 0.5) / ny as f64;
                out.push(PadContactPoint {
                    position_in_pad_m: Vector2::new(x, y),
                    normal_force_n: grip / count,
                    traction_n: Vector2::new(f_t.x, f_t.z) / count,
                    // A cell of the face, in P's axes (the grid is laid along
                    // them).
                    shape: PadElementShape::Patch {
                        axis_in_pad: Vector2::x(),
                        half_size_m: Vector2::new(
                            0.5 * (x1 - x0) / nx as f64,
                            0.5 * (y1 - y0) / ny as f64,
                        ),
                    },
                });
            }
        }
    }
}
