//! The gripper (WSG-50) as the physics sees it: finger width, speed and grip
//! force.
//!
//! - Fingers move symmetrically at the commanded speed (at most the spec's
//!   0.42 m/s).
//! - The width is the jaws' opening (between the undeformed pads). A part
//!   between the fingers (the world reports the width at which the pads touch
//!   it) is squeezed by the jaws' overlap with it, `p - w`: the part's own
//!   radial stiffness in series with the pads' elastomer
//!   ([`indentation_m`], [`force_for_indentation_n`]), so the grip force rises
//!   and falls continuously over a fraction of a millimetre of jaw travel.
//! - `grasp` closes at its speed; once the pads touch a part the jaws go on
//!   closing at that speed (the force rising with the overlap), but no faster
//!   than builds the commanded force over `spec::sim_model::GRIPPER_FORCE_RISE_S`,
//!   until the force really exerted reaches the command times
//!   `1 + gripper_force_error` of the scenario; the force read back is the
//!   command scale (the device's own estimate). Closing to the smallest width
//!   without meeting a part ends `NoPart`.
//! - `move_to` and `release` move the jaws without force control; the grip
//!   force follows the overlap with the part, so opening from a grasp loosens
//!   it gradually. Jaws closing from clear of a part stop where the pads meet
//!   it (the operation fails with `NotReady`, the fingers rest on the part
//!   without grip force); jaws already pressing go on to their target, up to
//!   the gripper's force limit.
//! - `stop` halts where the jaws are; a part they squeeze stays held with the
//!   force the overlap gives.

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
    /// The width at which the pads touched a part between them, last step, m.
    pub part_width_m: Option<f64>,
    /// How far the pads' surfaces stand apart beyond the jaws' width, m (see
    /// [`GripperModel::pad_gap_m`]).
    dent_m: f64,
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
            part_width_m: None,
            dent_m: 0.0,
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
        self.status = GripperStatus::Moving;
        // A grasp on a part already squeezed starts from the force it has.
        let touching = self.pinching();
        self.motion = Motion::Grasp {
            force_n,
            speed,
            op: Some(op),
            built_n: self.force_cmd_n,
            touching,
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
        self.part_width_m = part_width_m;
        let motion = std::mem::replace(&mut self.motion, Motion::Idle);
        self.motion = match motion {
            Motion::Idle => Motion::Idle,
            Motion::Move {
                target_m,
                speed,
                op,
            } => self.step_move(dt, part_width_m, target_m, speed, op),
            Motion::Grasp {
                force_n,
                speed,
                op,
                built_n,
                touching,
            } => self.step_grasp(dt, part_width_m, force_n, speed, op, built_n, touching),
        };
        if !matches!(self.motion, Motion::Grasp { touching: true, .. }) {
            // Without force control the force is what the overlap gives.
            self.force_cmd_n = self.overlap_force_n(part_width_m) / (1.0 + self.force_error);
        }
        self.speed_m_per_s = (self.width_m - before) / dt;
        self.update_dent(dt);
    }

    /// The gap between the pads' surfaces, m: the jaws' width, or where they
    /// squeeze a part, the part's width (the pads give round it). A dent the
    /// part leaves when it slips out recovers at
    /// `spec::sim_model::GEL_PAD_RECOVERY_M_PER_S`.
    pub fn pad_gap_m(&self) -> f64 {
        self.width_m + self.dent_m
    }

    fn update_dent(&mut self, dt: f64) {
        self.dent_m = match self.part_width_m {
            Some(p) if self.pinching() => p - self.width_m,
            _ => self.dent_m - spec::sim_model::GEL_PAD_RECOVERY_M_PER_S * dt,
        }
        .max(0.0);
    }

    /// The force the jaws' overlap with a part exerts on it, N.
    fn overlap_force_n(&self, part_width_m: Option<f64>) -> f64 {
        part_width_m.map_or(0.0, |p| force_for_indentation_n(p - self.width_m))
    }

    fn step_move(
        &mut self,
        dt: f64,
        part_width_m: Option<f64>,
        target_m: f64,
        speed: f64,
        op: Option<OpCompleter>,
    ) -> Motion {
        if op.as_ref().is_some_and(|o| o.cancel_requested()) {
            finish(&op, OpState::Cancelled);
            self.status = GripperStatus::Idle;
            return Motion::Idle;
        }
        let step = speed * dt;
        let w = if target_m > self.width_m {
            (self.width_m + step).min(target_m)
        } else {
            (self.width_m - step).max(target_m)
        };
        if let Some(p) = part_width_m.filter(|p| w < *p) {
            // Jaws closing from clear of the part stop on it; jaws already
            // pressing go on up to the force limit.
            let limit_m = p - indentation_m(spec::gripper::MAX_FORCE_N / (1.0 + self.force_error));
            let met = self.width_m >= p;
            if met || w < limit_m {
                self.width_m = if met { p } else { self.width_m.max(limit_m) };
                self.status = GripperStatus::Idle;
                finish(
                    &op,
                    OpState::Failed(HwError::NotReady {
                        device: Device::Gripper,
                        detail: format!("fingers blocked by a part at width {p:.4} m"),
                    }),
                );
                return Motion::Idle;
            }
        }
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

    #[allow(clippy::too_many_arguments)]
    fn step_grasp(
        &mut self,
        dt: f64,
        part_width_m: Option<f64>,
        force_n: f64,
        speed: f64,
        op: Option<OpCompleter>,
        built_n: f64,
        touching: bool,
    ) -> Motion {
        if op.as_ref().is_some_and(|o| o.cancel_requested()) {
            finish(&op, OpState::Cancelled);
            // A cancelled grasp keeps what it has built.
            return if touching {
                self.status = GripperStatus::Holding;
                Motion::Grasp {
                    force_n: built_n,
                    speed: 0.0,
                    op: None,
                    built_n,
                    touching,
                }
            } else {
                self.status = GripperStatus::Idle;
                Motion::Idle
            };
        }
        let Some(p) = part_width_m.filter(|p| touching || self.width_m - speed * dt <= *p) else {
            // Closing on nothing (or the part slipped out).
            self.force_cmd_n = 0.0;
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
                return Motion::Idle;
            }
            if self.status == GripperStatus::Holding {
                self.status = GripperStatus::Moving;
            }
            return Motion::Grasp {
                force_n,
                speed,
                op,
                built_n: 0.0,
                touching: false,
            };
        };
        // In contact: the jaws close (or open) at the grasp's speed toward the
        // width that exerts the commanded force, the force changing no faster
        // than the controller's rise.
        let gain = 1.0 + self.force_error;
        let rate = force_n.max(built_n) / spec::sim_model::GRIPPER_FORCE_RISE_S;
        let from = self.width_m.min(p);
        let w_goal = p - indentation_m(force_n * gain);
        let w_reach = if speed > 0.0 {
            if w_goal < from {
                (from - speed * dt).max(w_goal)
            } else {
                (from + speed * dt).min(w_goal)
            }
        } else {
            from
        };
        let f_reach = if w_reach == w_goal {
            force_n
        } else {
            force_for_indentation_n(p - w_reach) / gain
        };
        let built = if f_reach > built_n {
            f_reach.min(built_n + rate * dt)
        } else {
            f_reach.max(built_n - rate * dt)
        };
        let built = if speed > 0.0 { built } else { force_n };
        self.force_cmd_n = built;
        self.width_m = (p - indentation_m(self.actual_force_n())).max(0.0);
        if (built - force_n).abs() <= 1e-9 * force_n.max(1.0) {
            self.status = GripperStatus::Holding;
            finish(&op, OpState::Succeeded);
            Motion::Grasp {
                force_n,
                speed,
                op: None,
                built_n: built,
                touching: true,
            }
        } else {
            Motion::Grasp {
                force_n,
                speed,
                op,
                built_n: built,
                touching: true,
            }
        }
    }
}

/// How far the jaws' overlap with a pinched part reaches for a grip force
/// `force_n`: the part's radial give in series with the pads' elastomer, m.
pub fn indentation_m(force_n: f64) -> f64 {
    let f = force_n.max(0.0);
    f / spec::sim_model::CABLE_PINCH_STIFFNESS_N_PER_M
        + (f / spec::sim_model::GEL_PAD_STIFFNESS).powf(1.0 / spec::sim_model::GEL_PAD_EXPONENT)
}

/// The grip force an overlap `overlap_m` of the jaws with a part exerts, N
/// (the inverse of [`indentation_m`]).
pub fn force_for_indentation_n(overlap_m: f64) -> f64 {
    if overlap_m <= 0.0 {
        return 0.0;
    }
    // Monotonic in the force: bisect to 0.1 uN.
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    while indentation_m(hi) < overlap_m && hi < 1e6 {
        hi *= 4.0;
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if indentation_m(mid) < overlap_m {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-7 {
            break;
        }
    }
    0.5 * (lo + hi)
}

fn finish(op: &Option<OpCompleter>, state: OpState) {
    if let Some(op) = op {
        op.finish(state);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use cablebt_hw::Operation;

    fn op() -> OpCompleter {
        Operation::new().1
    }

    #[test]
    fn the_pads_law_inverts_and_matches_its_stated_points() {
        for f in [0.05, 0.3, 1.0, 5.0, 20.0, 80.0] {
            let back = force_for_indentation_n(indentation_m(f));
            assert!((back - f).abs() < 1e-5 * f.max(1.0), "{f} N -> {back} N");
        }
        // 20 N sinks a part about 1.0 mm in (plus the cable's own 0.1 mm).
        let d = indentation_m(20.0);
        assert!((d - 1.1e-3).abs() < 0.02e-3, "{d} m");
        assert_eq!(force_for_indentation_n(-1e-3), 0.0);
    }

    /// Opening the jaws from a grasp loosens it gradually: the force falls
    /// through every value from the grasp's down to nothing over the pads'
    /// give, not at once.
    #[test]
    fn opening_from_a_grasp_lets_the_force_fall_gradually() {
        let part = Some(spec::cable::DIAMETER_M);
        let mut g = GripperModel::new(0.006, 0.0);
        g.start_grasp(10.0, 0.01, op());
        for _ in 0..2000 {
            g.step(1e-3, part);
        }
        assert_eq!(g.status, GripperStatus::Holding);
        assert!((g.actual_force_n() - 10.0).abs() < 1e-6);
        g.start_move(0.006, 0.0005, op());
        let mut seen = Vec::new();
        for _ in 0..3000 {
            g.step(1e-3, part);
            seen.push(g.actual_force_n());
        }
        assert!(
            seen.windows(2).all(|w| w[1] <= w[0] + 1e-9),
            "the force rose while opening"
        );
        for band in [(4.0, 6.0), (0.8, 1.2), (0.1, 0.4)] {
            assert!(
                seen.iter().any(|f| *f > band.0 && *f < band.1),
                "no step in {band:?} N"
            );
        }
        assert_eq!(*seen.last().unwrap_or(&1.0), 0.0);
    }

    /// A slow grasp's force rises with the overlap, so a stop on the way
    /// keeps a light grip.
    #[test]
    fn a_grasp_stopped_early_keeps_a_light_grip() {
        let part = Some(spec::cable::DIAMETER_M);
        let mut g = GripperModel::new(0.0045, 0.0);
        g.start_grasp(20.0, 0.001, op());
        let mut steps = 0;
        while g.actual_force_n() < 1.0 && steps < 5000 {
            g.step(1e-3, part);
            steps += 1;
        }
        assert!(g.actual_force_n() < 1.2, "{} N", g.actual_force_n());
        g.stop();
        for _ in 0..500 {
            g.step(1e-3, part);
        }
        assert_eq!(g.status, GripperStatus::Holding);
        assert!(
            (g.actual_force_n() - 1.0).abs() < 0.2,
            "{} N",
            g.actual_force_n()
        );
    }
}
