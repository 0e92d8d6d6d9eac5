//! The arm (UR5e) as the physics sees it: a TCP that tracks streamed targets
//! with first-order dynamics and speed limits, hybrid force-position control,
//! a protective stop and repeatability noise.
//!
//! - **Tracking**: the commanded velocity is `(target - pose) / tau` (tau =
//!   `spec::sim_model::ARM_TRACKING_TIME_CONSTANT_S`), linear and angular parts
//!   each clipped to the spec's speed limits.
//! - **Force mode**: along and about the task frame's selected axes the velocity
//!   is `admittance * (wrench_target - wrench_exerted)`, clipped to the
//!   command's compliant speed limits; the other axes track the target as above.
//! - **Protective stop**: an external force above
//!   `spec::arm::PROTECTIVE_STOP_FORCE_N` stops the arm where it is until reset;
//!   after a reset the arm may back out of the contact (force not growing,
//!   moving along it) without tripping again.
//! - **Repeatability**: the physical TCP is the controller's pose plus an
//!   Ornstein-Uhlenbeck position error with the spec's sigma; the measured pose
//!   is the controller's (the arm cannot see its own error).

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand_pcg::Pcg64;

use cablebt_core::spec;
use cablebt_hw::{ArmMode, ForceModeCommand, Twist, Wrench};

use crate::scenario::gaussian;

/// Force mode in B.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceModeInBoard {
    /// Task frame in B.
    pub task_in_board: Isometry3<f64>,
    /// The command.
    pub command: ForceModeCommand,
}

/// The arm's state.
#[derive(Debug, Clone)]
pub struct ArmModel {
    /// The controller's TCP pose in B (what the arm measures).
    pub tcp_in_board: Isometry3<f64>,
    /// The streamed target in B.
    pub target_in_board: Isometry3<f64>,
    /// TCP velocity in B.
    pub twist_in_board: Twist,
    /// What it is doing.
    pub mode: ArmMode,
    /// Force mode, when on.
    pub force_mode: Option<ForceModeInBoard>,
    /// Why the protective stop tripped.
    pub stop_reason: Option<String>,
    /// Repeatability error of the physical TCP, m, in B.
    pub position_error_m: Vector3<f64>,
    /// External wrench on the tool in B (about the TCP), from the last step.
    pub wrench_in_board: Wrench,
    last_force_n: f64,
    rng: Pcg64,
}

impl ArmModel {
    /// An arm at rest at `tcp_in_board`.
    pub fn new(tcp_in_board: Isometry3<f64>, rng: Pcg64) -> ArmModel {
        ArmModel {
            tcp_in_board,
            target_in_board: tcp_in_board,
            twist_in_board: Twist::default(),
            mode: ArmMode::Idle,
            force_mode: None,
            stop_reason: None,
            position_error_m: Vector3::zeros(),
            wrench_in_board: Wrench::default(),
            last_force_n: 0.0,
            rng,
        }
    }

    /// The physical TCP pose in B (controller pose plus repeatability error).
    pub fn physical_tcp_in_board(&self) -> Isometry3<f64> {
        Translation3::from(self.position_error_m) * self.tcp_in_board
    }

    /// Sets the target (pose streaming); refused in a protective stop.
    pub fn stream(&mut self, target_in_board: Isometry3<f64>) -> bool {
        if self.mode == ArmMode::ProtectiveStop {
            return false;
        }
        self.target_in_board = target_in_board;
        if self.force_mode.is_none() {
            self.mode = ArmMode::PoseStreaming;
        }
        true
    }

    /// Enters or updates force mode (`task_in_board`: the command's task frame in B).
    pub fn set_force_mode(
        &mut self,
        task_in_board: Isometry3<f64>,
        command: ForceModeCommand,
    ) -> bool {
        if self.mode == ArmMode::ProtectiveStop {
            return false;
        }
        self.force_mode = Some(ForceModeInBoard {
            task_in_board,
            command,
        });
        self.mode = ArmMode::ForceMode;
        true
    }

    /// Leaves force mode, holding the current pose.
    pub fn end_force_mode(&mut self) {
        self.force_mode = None;
        self.target_in_board = self.tcp_in_board;
        if self.mode == ArmMode::ForceMode {
            self.mode = ArmMode::PoseStreaming;
        }
    }

    /// Clears a protective stop; the arm holds where it stopped.
    pub fn reset_protective_stop(&mut self) {
        if self.mode == ArmMode::ProtectiveStop {
            self.mode = ArmMode::Idle;
            self.stop_reason = None;
            self.target_in_board = self.tcp_in_board;
        }
    }

    /// Holds the current pose.
    pub fn stop(&mut self) {
        self.target_in_board = self.tcp_in_board;
        self.force_mode = None;
        if self.mode != ArmMode::ProtectiveStop {
            self.mode = ArmMode::Idle;
        }
    }

    /// Advances `dt` seconds, given the external wrench measured over the last step.
    pub fn step(&mut self, dt: f64, wrench_in_board: Wrench) {
        self.wrench_in_board = wrench_in_board;
        let sigma = spec::arm::REPEATABILITY_M;
        let tc = spec::sim_model::ARM_REPEATABILITY_CORRELATION_S;
        for axis in 0..3 {
            let e = self.position_error_m[axis];
            self.position_error_m[axis] =
                e - e * dt / tc + gaussian(&mut self.rng, sigma * (2.0 * dt / tc).sqrt());
        }
        if self.mode == ArmMode::ProtectiveStop {
            self.twist_in_board = Twist::default();
            return;
        }
        let force = wrench_in_board.force_n.norm();
        // The stop trips on a contact force over the limit unless the arm is
        // backing out of it (after a reset, moving away is allowed): the force
        // not growing and the arm moving, or commanded to move, along it.
        let commanded =
            self.target_in_board.translation.vector - self.tcp_in_board.translation.vector;
        let backing_out = force <= self.last_force_n
            && (self
                .twist_in_board
                .linear_m_per_s
                .dot(&wrench_in_board.force_n)
                > 0.0
                || commanded.dot(&wrench_in_board.force_n) > 0.0);
        self.last_force_n = force;
        if force > spec::arm::PROTECTIVE_STOP_FORCE_N && !backing_out {
            self.mode = ArmMode::ProtectiveStop;
            self.stop_reason = Some(format!(
                "contact force {force:.1} N above {:.0} N",
                spec::arm::PROTECTIVE_STOP_FORCE_N
            ));
            self.force_mode = None;
            self.target_in_board = self.tcp_in_board;
            self.twist_in_board = Twist::default();
            tracing::debug!(force, "sim arm: protective stop");
            return;
        }
        let tau = spec::sim_model::ARM_TRACKING_TIME_CONSTANT_S;
        let dp = self.target_in_board.translation.vector - self.tcp_in_board.translation.vector;
        let dr =
            (self.target_in_board.rotation * self.tcp_in_board.rotation.inverse()).scaled_axis();
        let mut v = clip(dp / tau, spec::arm::MAX_LINEAR_SPEED_M_PER_S);
        let mut w = clip(dr / tau, spec::arm::MAX_ANGULAR_SPEED_RAD_PER_S);
        if let Some(fm) = &self.force_mode {
            let [a_lin, a_ang] = spec::sim_model::ARM_FORCE_MODE_ADMITTANCE;
            let r = fm.task_in_board.rotation;
            // In the task frame: the position-tracking velocity and the wrench the
            // tool exerts on the environment (the opposite of what it feels).
            let v_t = r.inverse_transform_vector(&v);
            let w_t = r.inverse_transform_vector(&w);
            let f_t = -r.inverse_transform_vector(&wrench_in_board.force_n);
            let tq_t = -r.inverse_transform_vector(&wrench_in_board.torque_nm);
            let target = fm.command.wrench_in_task;
            let limit = fm.command.compliant_speed_limit;
            let mut v_new = v_t;
            let mut w_new = w_t;
            for k in 0..3 {
                if fm.command.selection[k] {
                    let lim = limit.linear_m_per_s[k].abs();
                    v_new[k] = (a_lin * (target.force_n[k] - f_t[k])).clamp(-lim, lim);
                }
                if fm.command.selection[k + 3] {
                    let lim = limit.angular_rad_per_s[k].abs();
                    w_new[k] = (a_ang * (target.torque_nm[k] - tq_t[k])).clamp(-lim, lim);
                }
            }
            v = r * v_new;
            w = r * w_new;
        }
        let translation = self.tcp_in_board.translation.vector + v * dt;
        let rotation = UnitQuaternion::from_scaled_axis(w * dt) * self.tcp_in_board.rotation;
        self.tcp_in_board = Isometry3::from_parts(translation.into(), rotation);
        self.twist_in_board = Twist {
            linear_m_per_s: v,
            angular_rad_per_s: w,
        };
    }
}

fn clip(v: Vector3<f64>, limit: f64) -> Vector3<f64> {
    let n = v.norm();
    if n > limit { v * (limit / n) } else { v }
}
