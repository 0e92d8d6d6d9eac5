//! The arm (UR5e) as the physics sees it: a TCP that tracks streamed targets
//! with first-order dynamics and speed limits, hybrid force-position control,
//! a protective stop and repeatability noise.
//!
//! - **Tracking**: the desired velocity points at the target with the speed
//!   `d / tau` (tau = `spec::sim_model::ARM_TRACKING_TIME_CONSTANT_S`, the
//!   spec's 8 ms lag) for a distance `d` up to `a tau^2`, and
//!   `sqrt(2 a (d - a tau^2 / 2))` beyond (the braking curve of the acceleration
//!   limit `a`, joined smoothly), clipped to the spec's speed limit; the TCP's
//!   velocity then moves toward it by at most `a dt` a step. Linear and angular
//!   parts alike, each with its own limits (`ARM_MAX_*_ACCELERATION_*`). A ramp
//!   target is followed `tau` behind up to `a tau` (0.08 m/s, 0.4 rad/s), a
//!   little more above; a step target is approached without overshoot.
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
//! - **Wrench read-back** ([`WrenchSensor`]): the physics keeps the true
//!   external wrench (the protective stop and force mode act on it); what the
//!   arm reports is the true wrench plus a bias in the tool frame (drawn per
//!   trial with the spec's sigma, drifting as an Ornstein-Uhlenbeck process
//!   with correlation time `spec::sim_model::WRENCH_BIAS_CORRELATION_S`), plus
//!   white noise, through a first-order low-pass at the spec's 100 Hz. The
//!   noise is drawn before the filter with the sigma that leaves the spec's
//!   sigma after it.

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
    /// External wrench on the tool in B (about the TCP), from the last step: the
    /// true one.
    pub wrench_in_board: Wrench,
    /// The built-in force-torque sensing that reads it back.
    pub wrench_sensor: WrenchSensor,
    last_force_n: f64,
    rng: Pcg64,
}

/// The UR5e's built-in force-torque read-back: bias, drift, noise, low-pass.
#[derive(Debug, Clone)]
pub struct WrenchSensor {
    /// The bias now, in the tool frame T: force N, torque N m.
    pub bias_in_tcp: Wrench,
    /// The low-passed reading in B (what the arm reports).
    pub measured_in_board: Wrench,
    started: bool,
    rng: Pcg64,
}

impl WrenchSensor {
    /// A sensor whose bias is drawn from `rng` (its own stream).
    pub fn new(mut rng: Pcg64) -> WrenchSensor {
        let (sf, st) = (
            spec::noise::WRENCH_BIAS_FORCE_SIGMA_N,
            spec::noise::WRENCH_BIAS_TORQUE_SIGMA_NM,
        );
        let mut draw = |sigma: f64| {
            Vector3::new(
                gaussian(&mut rng, sigma),
                gaussian(&mut rng, sigma),
                gaussian(&mut rng, sigma),
            )
        };
        let bias_in_tcp = Wrench {
            force_n: draw(sf),
            torque_nm: draw(st),
        };
        WrenchSensor {
            bias_in_tcp,
            measured_in_board: Wrench::default(),
            started: false,
            rng,
        }
    }

    /// Reads `true_in_board` after a step of `dt` with the tool at
    /// `tcp_rotation` (T in B).
    pub fn read(&mut self, dt: f64, true_in_board: &Wrench, tcp_rotation: &UnitQuaternion<f64>) {
        use spec::noise::{
            WRENCH_BIAS_FORCE_SIGMA_N, WRENCH_BIAS_TORQUE_SIGMA_NM, WRENCH_LOW_PASS_HZ,
            WRENCH_NOISE_FORCE_SIGMA_N, WRENCH_NOISE_TORQUE_SIGMA_NM,
        };
        let tc = spec::sim_model::WRENCH_BIAS_CORRELATION_S;
        let ou = (2.0 * dt / tc).sqrt();
        let rng = &mut self.rng;
        for k in 0..3 {
            let b = &mut self.bias_in_tcp.force_n[k];
            *b += -*b * dt / tc + gaussian(rng, WRENCH_BIAS_FORCE_SIGMA_N * ou);
            let b = &mut self.bias_in_tcp.torque_nm[k];
            *b += -*b * dt / tc + gaussian(rng, WRENCH_BIAS_TORQUE_SIGMA_NM * ou);
        }
        // First-order low-pass: y += alpha (x - y); white noise of sigma s_in
        // before it leaves s_in sqrt(alpha / (2 - alpha)) after it.
        let tau = 1.0 / (2.0 * std::f64::consts::PI * WRENCH_LOW_PASS_HZ);
        let alpha = dt / (tau + dt);
        let gain = ((2.0 - alpha) / alpha).sqrt();
        let mut noise = |sigma: f64| {
            Vector3::new(
                gaussian(rng, sigma * gain),
                gaussian(rng, sigma * gain),
                gaussian(rng, sigma * gain),
            )
        };
        let raw = Wrench {
            force_n: true_in_board.force_n
                + tcp_rotation * self.bias_in_tcp.force_n
                + noise(WRENCH_NOISE_FORCE_SIGMA_N),
            torque_nm: true_in_board.torque_nm
                + tcp_rotation * self.bias_in_tcp.torque_nm
                + noise(WRENCH_NOISE_TORQUE_SIGMA_NM),
        };
        if !self.started {
            // The filter starts settled on the first reading's mean.
            self.measured_in_board = Wrench {
                force_n: true_in_board.force_n + tcp_rotation * self.bias_in_tcp.force_n,
                torque_nm: true_in_board.torque_nm + tcp_rotation * self.bias_in_tcp.torque_nm,
            };
            self.started = true;
        }
        let m = &mut self.measured_in_board;
        m.force_n += (raw.force_n - m.force_n) * alpha;
        m.torque_nm += (raw.torque_nm - m.torque_nm) * alpha;
    }
}

impl ArmModel {
    /// An arm at rest at `tcp_in_board`; `rng` drives its repeatability error,
    /// `wrench_rng` its wrench read-back (each its own stream).
    pub fn new(tcp_in_board: Isometry3<f64>, rng: Pcg64, wrench_rng: Pcg64) -> ArmModel {
        ArmModel {
            tcp_in_board,
            target_in_board: tcp_in_board,
            twist_in_board: Twist::default(),
            mode: ArmMode::Idle,
            force_mode: None,
            stop_reason: None,
            position_error_m: Vector3::zeros(),
            wrench_in_board: Wrench::default(),
            wrench_sensor: WrenchSensor::new(wrench_rng),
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
        self.wrench_sensor
            .read(dt, &wrench_in_board, &self.tcp_in_board.rotation);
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
        let dp = self.target_in_board.translation.vector - self.tcp_in_board.translation.vector;
        let dr =
            (self.target_in_board.rotation * self.tcp_in_board.rotation.inverse()).scaled_axis();
        let a_lin = spec::sim_model::ARM_MAX_LINEAR_ACCELERATION_M_PER_S2;
        let a_ang = spec::sim_model::ARM_MAX_ANGULAR_ACCELERATION_RAD_PER_S2;
        let mut v = tracking_velocity(&dp, dt, spec::arm::MAX_LINEAR_SPEED_M_PER_S, a_lin);
        let mut w = tracking_velocity(&dr, dt, spec::arm::MAX_ANGULAR_SPEED_RAD_PER_S, a_ang);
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
        // The controller's acceleration limits.
        let v = self.twist_in_board.linear_m_per_s
            + clip(v - self.twist_in_board.linear_m_per_s, a_lin * dt);
        let w = self.twist_in_board.angular_rad_per_s
            + clip(w - self.twist_in_board.angular_rad_per_s, a_ang * dt);
        let translation = self.tcp_in_board.translation.vector + v * dt;
        let rotation = UnitQuaternion::from_scaled_axis(w * dt) * self.tcp_in_board.rotation;
        self.tcp_in_board = Isometry3::from_parts(translation.into(), rotation);
        self.twist_in_board = Twist {
            linear_m_per_s: v,
            angular_rad_per_s: w,
        };
    }
}

/// The velocity toward a target `d` away: `|d| / tau` up to `|d| = a tau^2`,
/// the braking curve of the acceleration `a` beyond (joined with the same value
/// and slope), at most `v_max`. With explicit steps of `dt` the time constant is
/// taken as `tau + dt`, so that a ramp target streamed before each step is
/// followed exactly `tau` behind.
fn tracking_velocity(d: &Vector3<f64>, dt: f64, v_max: f64, a: f64) -> Vector3<f64> {
    let tau = spec::sim_model::ARM_TRACKING_TIME_CONSTANT_S + dt;
    let dist = d.norm();
    if dist <= 0.0 {
        return Vector3::zeros();
    }
    let knee = a * tau * tau;
    let speed = if dist <= knee {
        dist / tau
    } else {
        (2.0 * a * (dist - 0.5 * knee)).sqrt()
    };
    d * (speed.min(v_max) / dist)
}

impl ArmModel {
    /// The wrench the arm's force-torque read-back reports, in B.
    pub fn measured_wrench_in_board(&self) -> Wrench {
        self.wrench_sensor.measured_in_board
    }
}

fn clip(v: Vector3<f64>, limit: f64) -> Vector3<f64> {
    let n = v.norm();
    if n > limit { v * (limit / n) } else { v }
}
