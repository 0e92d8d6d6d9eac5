//! The gripper (WSG-50) as the physics sees it: finger width, speed and grip
//! force.
//!
//! - Fingers move symmetrically at the commanded speed (at most the spec's
//!   0.42 m/s).
//! - `grasp` closes until the fingers meet a part (the world reports the width at
//!   which they touch one), then builds the grip force linearly over
//!   `spec::sim_model::GRIPPER_FORCE_RISE_S`; the force really exerted is the
//!   command times `1 + gripper_force_error` of the scenario, the force read back
//!   is the command (the device's own estimate). The pinched part then sets the
//!   width: the part's width less `force / spec::sim_model::CABLE_PINCH_STIFFNESS_N_PER_M`.
//!   Closing to the smallest width without meeting a part ends `NoPart`.
//! - `move_to` and `release` move without force control; a part met while
//!   closing blocks them (the operation fails with `NotReady`, the fingers rest on
//!   the part without grip force).
//! - `stop` halts where the fingers are and keeps a held force.

use cablebt_core::spec;
use cablebt_hw::{Device, GripperStatus, HwError, OpCompleter, OpState};

/// What the fingers are doing.
#[derive(Debug, Clone)]
pub enum Motion {
    /// Nothing.
    Idle,
    /// Position move (`move_to` or `release`).
    Move {
        /// Target width, m.
        target_m: f64,
        /// Speed, m/s.
        speed: f64,
        /// The caller's operation.
        op: Option<OpCompleter>,
    },
    /// Force-controlled grasp.
    Grasp {
        /// Commanded force, N.
        force_n: f64,
        /// Closing speed, m/s.
        speed: f64,
        /// The caller's operation.
        op: Option<OpCompleter>,
        /// Force reached so far (after touching), N, commanded scale.
        built_n: f64,
        /// Whether the fingers have met the part.
        touching: bool,
    },
}

/// The gripper's state.
#[derive(Debug, Clone)]
pub struct GripperModel {
    /// Opening, m.
    pub width_m: f64,
    /// Finger speed, m/s (positive opening), over the last step.
    pub speed_m_per_s: f64,
    /// Grip force the fingers exert (command scale, before the trial's error), N.
    pub force_cmd_n: f64,
    /// Status.
    pub status: GripperStatus,
    /// Current motion.
    pub motion: Motion,
    /// The trial's force error, a fraction.
    pub force_error: f64,
}

impl GripperModel {
    /// Open at `width_m`.
    pub fn new(width_m: f64, force_error: f64) -> GripperModel {
        GripperModel {
            width_m,
            speed_m_per_s: 0.0,
            force_cmd_n: 0.0,
            status: GripperStatus::Idle,
            motion: Motion::Idle,
            force_error,
        }
    }

    /// The grip force really exerted on a held part, N.
    pub fn actual_force_n(&self) -> f64 {
        self.force_cmd_n * (1.0 + self.force_error)
    }

    /// Whether the fingers are pressing on a part with grip force.
    pub fn pinching(&self) -> bool {
        self.force_cmd_n > 0.0
    }

    fn preempt(&mut self) {
        let old = std::mem::replace(&mut self.motion, Motion::Idle);
        match old {
            Motion::Move { op: Some(op), .. } | Motion::Grasp { op: Some(op), .. } => {
                op.finish(OpState::Cancelled)
            }
            _ => {}
        }
    }

    /// Starts a position move (also `release`).
    pub fn start_move(&mut self, target_m: f64, speed: f64, op: OpCompleter) {
        self.preempt();
        self.force_cmd_n = 0.0;
        self.status = GripperStatus::Moving;
        self.motion = Motion::Move {
            target_m,
            speed,
            op: Some(op),
        };
    }

    /// Starts a grasp.
    pub fn start_grasp(&mut self, force_n: f64, speed: f64, op: OpCompleter) {
        self.preempt();
        self.force_cmd_n = 0.0;
        self.status = GripperStatus::Moving;
        self.motion = Motion::Grasp {
            force_n,
            speed,
            op: Some(op),
            built_n: 0.0,
            touching: false,
        };
    }

    /// Halts the fingers, keeping a held force.
    pub fn stop(&mut self) {
        let held = matches!(self.motion, Motion::Grasp { touching: true, .. }) || self.pinching();
        self.preempt();
        self.status = if held && self.pinching() {
            GripperStatus::Holding
        } else {
            GripperStatus::Idle
        };
        if self.status == GripperStatus::Holding {
            // Keep holding: a grasp with nothing more to do.
            self.motion = Motion::Grasp {
                force_n: self.force_cmd_n,
                speed: 0.0,
                op: None,
                built_n: self.force_cmd_n,
                touching: true,
            };
        }
    }

    /// Advances `dt`. `part_width_m` is the width at which the fingers touch a
    /// part between them, if there is one.
    pub fn step(&mut self, dt: f64, part_width_m: Option<f64>) {
        let before = self.width_m;
        let pinch_k = spec::sim_model::CABLE_PINCH_STIFFNESS_N_PER_M;
        let motion = std::mem::replace(&mut self.motion, Motion::Idle);
        self.motion = match motion {
            Motion::Idle => {
                self.force_cmd_n = 0.0;
                Motion::Idle
            }
            Motion::Move {
                target_m,
                speed,
                op,
            } => {
                if op.as_ref().is_some_and(|o| o.cancel_requested()) {
                    finish(&op, OpState::Cancelled);
                    self.status = GripperStatus::Idle;
                    Motion::Idle
                } else {
                    let step = speed * dt;
                    let mut w = if target_m > self.width_m {
                        (self.width_m + step).min(target_m)
                    } else {
                        (self.width_m - step).max(target_m)
                    };
                    let blocked = part_width_m.filter(|p| target_m < *p && w <= *p);
                    if let Some(p) = blocked {
                        w = p.min(self.width_m);
                        self.width_m = w;
                        self.status = GripperStatus::Idle;
                        finish(
                            &op,
                            OpState::Failed(HwError::NotReady {
                                device: Device::Gripper,
                                detail: format!("fingers blocked by a part at width {p:.4} m"),
                            }),
                        );
                        Motion::Idle
                    } else {
                        self.width_m = w;
                        if (w - target_m).abs() < 1e-9 {
                            self.status = GripperStatus::Idle;
                            finish(&op, OpState::Succeeded);
                            Motion::Idle
                        } else {
                            Motion::Move {
                                target_m,
                                speed,
                                op,
                            }
                        }
                    }
                }
            }
            Motion::Grasp {
                force_n,
                speed,
                op,
                mut built_n,
                mut touching,
            } => {
                if op.as_ref().is_some_and(|o| o.cancel_requested()) {
                    finish(&op, OpState::Cancelled);
                    self.status = if touching {
                        GripperStatus::Holding
                    } else {
                        GripperStatus::Idle
                    };
                    // A cancelled grasp keeps what it has built.
                    if touching {
                        Motion::Grasp {
                            force_n: built_n,
                            speed: 0.0,
                            op: None,
                            built_n,
                            touching,
                        }
                    } else {
                        Motion::Idle
                    }
                } else if let (true, Some(p)) = (
                    touching || part_width_m.is_some_and(|p| self.width_m - speed * dt <= p),
                    part_width_m,
                ) {
                    touching = true;
                    let rate = force_n / spec::sim_model::GRIPPER_FORCE_RISE_S;
                    built_n = (built_n + rate * dt).min(force_n);
                    self.force_cmd_n = built_n;
                    self.width_m = (p - self.actual_force_n() / pinch_k).max(0.0);
                    if built_n >= force_n {
                        self.status = GripperStatus::Holding;
                        finish(&op, OpState::Succeeded);
                        Motion::Grasp {
                            force_n,
                            speed,
                            op: None,
                            built_n,
                            touching,
                        }
                    } else {
                        Motion::Grasp {
                            force_n,
                            speed,
                            op,
                            built_n,
                            touching,
                        }
                    }
                } else {
                    // Closing on nothing (or the part slipped out).
                    self.force_cmd_n = 0.0;
                    touching = false;
                    built_n = 0.0;
                    let w = (self.width_m - speed * dt).max(spec::gripper::MIN_WIDTH_M);
                    self.width_m = w;
                    if w <= spec::gripper::MIN_WIDTH_M + 1e-12 {
                        self.status = GripperStatus::NoPart;
                        finish(
                            &op,
                            OpState::Failed(HwError::NotReady {
                                device: Device::Gripper,
                                detail: "grasp closed without meeting a part".into(),
                            }),
                        );
                        Motion::Idle
                    } else {
                        if self.status == GripperStatus::Holding {
                            self.status = GripperStatus::Moving;
                        }
                        Motion::Grasp {
                            force_n,
                            speed,
                            op,
                            built_n,
                            touching,
                        }
                    }
                }
            }
        };
        self.speed_m_per_s = (self.width_m - before) / dt;
    }
}

fn finish(op: &Option<OpCompleter>, state: OpState) {
    if let Some(op) = op {
        op.finish(state);
    }
}
