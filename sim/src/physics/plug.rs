//! The plug at the cable's free end: a rigid body made of the USB-A shell and
//! the overmould, whose overmould's rear face centre is the cable's last node.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use cablebt_core::spec;

use super::cable::rotate_by;

/// The plug: a rigid body made of the shell and overmould boxes.
#[derive(Debug, Clone, PartialEq)]
pub struct Plug {
    /// Centre of mass in B, m.
    pub com: Vector3<f64>,
    /// Centre of mass at the start of the substep.
    pub com_prev: Vector3<f64>,
    /// Orientation of the shell frame S in B.
    pub rot: UnitQuaternion<f64>,
    /// Orientation at the start of the substep.
    pub rot_prev: UnitQuaternion<f64>,
    /// Linear velocity, m/s.
    pub vel: Vector3<f64>,
    /// Angular velocity in B, rad/s.
    pub omega: Vector3<f64>,
    /// Inverse mass, 1/kg.
    pub inv_mass: f64,
    /// Inverse inertia about the centre of mass in S's axes (diagonal), 1/(kg m^2).
    pub inv_inertia_body: Vector3<f64>,
    /// Inertia about the centre of mass in S's axes (diagonal), kg m^2.
    pub inertia_body: Vector3<f64>,
    /// Centre of mass in S, m.
    pub com_in_shell: Vector3<f64>,
    /// Where the cable joins the plug (the overmould's rear face centre), in S, m.
    pub attach_in_shell: Vector3<f64>,
    /// Rest rotation from the last segment's frame to S.
    pub joint_rest: UnitQuaternion<f64>,
    /// Whether the plug moves (false: held still, e.g. asleep).
    pub awake: bool,
    /// Held by the fingers (kinematic: asleep, but it still meets the static
    /// world, whose push is its force on the fingers).
    pub held: bool,
}

impl Plug {
    /// A plug whose shell frame is `shell_in_board`.
    pub fn new(shell_in_board: nalgebra::Isometry3<f64>) -> Plug {
        let [sx, sy, sl] = spec::plug::SHELL_SIZE_M;
        let [ox, oy, ol] = spec::plug::OVERMOULD_SIZE_M;
        let m = spec::plug::MASS_KG;
        let fs = spec::sim_model::PLUG_SHELL_MASS_FRACTION;
        let (ms, mo) = (fs * m, (1.0 - fs) * m);
        let zs = -0.5 * sl;
        let zo = -sl - 0.5 * ol;
        let zc = (ms * zs + mo * zo) / m;
        let box_inertia = |mass: f64, a: f64, b: f64, c: f64, dz: f64| {
            Vector3::new(
                mass * (b * b + c * c) / 12.0 + mass * dz * dz,
                mass * (a * a + c * c) / 12.0 + mass * dz * dz,
                mass * (a * a + b * b) / 12.0,
            )
        };
        let inertia = box_inertia(ms, sx, sy, sl, zs - zc) + box_inertia(mo, ox, oy, ol, zo - zc);
        let com_in_shell = Vector3::new(0.0, 0.0, zc);
        let com = shell_in_board.translation.vector + shell_in_board.rotation * com_in_shell;
        Plug {
            com,
            com_prev: com,
            rot: shell_in_board.rotation,
            rot_prev: shell_in_board.rotation,
            vel: Vector3::zeros(),
            omega: Vector3::zeros(),
            inv_mass: 1.0 / m,
            inv_inertia_body: inertia.map(|i| 1.0 / i),
            inertia_body: inertia,
            com_in_shell,
            attach_in_shell: Vector3::new(0.0, 0.0, -sl - ol),
            joint_rest: UnitQuaternion::identity(),
            awake: true,
            held: false,
        }
    }

    /// The shell frame S in B.
    pub fn shell_in_board(&self) -> nalgebra::Isometry3<f64> {
        nalgebra::Isometry3::from_parts((self.com - self.rot * self.com_in_shell).into(), self.rot)
    }

    /// A point given in S, in B.
    pub fn point(&self, in_shell: &Vector3<f64>) -> Vector3<f64> {
        self.com + self.rot * (in_shell - self.com_in_shell)
    }

    /// The attachment point in B.
    pub fn attach(&self) -> Vector3<f64> {
        self.point(&self.attach_in_shell)
    }

    /// World inverse inertia applied to a vector.
    pub fn inv_inertia_mul(&self, v: &Vector3<f64>) -> Vector3<f64> {
        let local = self.rot.inverse_transform_vector(v);
        self.rot * local.component_mul(&self.inv_inertia_body)
    }

    /// World inverse inertia matrix.
    pub fn inv_inertia_world(&self) -> Matrix3<f64> {
        let r = self.rot.to_rotation_matrix();
        r.matrix() * Matrix3::from_diagonal(&self.inv_inertia_body) * r.matrix().transpose()
    }

    /// Generalised inverse mass at world point `p` along unit `n`.
    pub fn inv_mass_at(&self, p: &Vector3<f64>, n: &Vector3<f64>) -> f64 {
        if !self.awake {
            return 0.0;
        }
        let rn = (p - self.com).cross(n);
        self.inv_mass + rn.dot(&self.inv_inertia_mul(&rn))
    }

    /// Applies a positional impulse `impulse` (kg m) at world point `p`.
    pub fn apply_at(&mut self, p: &Vector3<f64>, impulse: &Vector3<f64>) {
        if !self.awake {
            return;
        }
        let dtheta = self.inv_inertia_mul(&(p - self.com).cross(impulse));
        self.com += impulse * self.inv_mass;
        self.rotate(&dtheta);
    }

    /// Rotates by the small world rotation vector `dtheta`.
    pub fn rotate(&mut self, dtheta: &Vector3<f64>) {
        self.rot = rotate_by(&self.rot, dtheta);
    }
}
