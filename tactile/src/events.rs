//! Events for the primitives' condition nodes, from the tactile state.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use cablebt_hw::TactileState;

/// Which way a collision turned the cable in the fingers, as seen on the pad
/// (the paper's Fig. 6: the plug hitting the connector from the top turns it
/// counter-clockwise, the cable's rear hitting a slot from the top clockwise).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum TurnSense {
    /// Clockwise on screen (negative torque).
    Cw,
    /// Counter-clockwise on screen (positive torque).
    Ccw,
}

/// Thresholds of the events.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EventThresholds {
    /// The grip is firm at or above this normal force, N.
    pub firm_grip_n: f64,
    /// The grip is loose below this normal force (with contact), N.
    pub loose_grip_n: f64,
    /// Tension rises when the shear along the cable grows faster than this,
    /// N/s ...
    pub tension_rate_n_per_s: f64,
    /// ... and is at least this large, N ...
    pub tension_min_n: f64,
    /// ... and lies within this angle of the cable's axis, rad.
    pub tension_max_angle_rad: f64,
    /// A collision: the torque changes faster than this, N m/s ...
    pub collision_torque_rate_nm_per_s: f64,
    /// ... or the normal force changes faster than this, N/s.
    pub collision_force_rate_n_per_s: f64,
}

impl Default for EventThresholds {
    fn default() -> Self {
        Self {
            firm_grip_n: 8.0,
            loose_grip_n: 4.0,
            tension_rate_n_per_s: 5.0,
            tension_min_n: 0.5,
            tension_max_angle_rad: 30f64.to_radians(),
            collision_torque_rate_nm_per_s: 0.25,
            collision_force_rate_n_per_s: 150.0,
        }
    }
}

/// A fast change of force or torque: the cable hit something.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Collision {
    /// Which way the torque turned.
    pub sense: TurnSense,
    /// The torque rate, N m/s.
    pub torque_rate_nm_per_s: f64,
    /// The normal force rate, N/s.
    pub normal_force_rate_n_per_s: f64,
}

/// What the condition nodes ask of the tactile state.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct TactileEvents {
    /// Contact, at least the firm-grip force.
    pub grip_firm: bool,
    /// Contact, below the loose-grip force (between the two: neither).
    pub grip_loose: bool,
    /// The shear along the cable is rising: the cable is pulled taut.
    pub tension_rising: bool,
    /// A collision, with its sense.
    pub collision: Option<Collision>,
    /// Nothing touches the pad: the cable was dropped.
    pub contact_lost: bool,
}

impl TactileEvents {
    /// The events `state` shows under `thresholds`.
    pub fn detect(state: &TactileState, thresholds: &EventThresholds) -> TactileEvents {
        if !state.contact {
            return TactileEvents {
                contact_lost: true,
                ..TactileEvents::default()
            };
        }
        let axis = Vector2::new(state.contact_angle_rad.cos(), state.contact_angle_rad.sin());
        let shear = state.shear_n.norm();
        let along = state.shear_n.dot(&axis).abs();
        let aligned = shear > 0.0 && along >= shear * thresholds.tension_max_angle_rad.cos();
        let tension_rising = aligned
            && shear >= thresholds.tension_min_n
            && state.shear_rate_n_per_s >= thresholds.tension_rate_n_per_s;
        let torque_fast =
            state.torque_rate_nm_per_s.abs() >= thresholds.collision_torque_rate_nm_per_s;
        let force_fast =
            state.normal_force_rate_n_per_s.abs() >= thresholds.collision_force_rate_n_per_s;
        let collision = (torque_fast || force_fast).then(|| {
            // The sense of the torque change when the torque moved fast, else
            // of the torque itself.
            let turning = if torque_fast {
                state.torque_rate_nm_per_s
            } else {
                state.torque_nm
            };
            Collision {
                sense: if turning >= 0.0 {
                    TurnSense::Ccw
                } else {
                    TurnSense::Cw
                },
                torque_rate_nm_per_s: state.torque_rate_nm_per_s,
                normal_force_rate_n_per_s: state.normal_force_rate_n_per_s,
            }
        });
        TactileEvents {
            grip_firm: state.normal_force_n >= thresholds.firm_grip_n,
            grip_loose: state.normal_force_n < thresholds.loose_grip_n,
            tension_rising,
            collision,
            contact_lost: false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn held(normal_n: f64) -> TactileState {
        TactileState {
            contact: true,
            normal_force_n: normal_n,
            ..TactileState::default()
        }
    }

    #[test]
    fn grip_is_firm_loose_or_in_between() {
        let t = EventThresholds::default();
        assert!(TactileEvents::detect(&held(10.0), &t).grip_firm);
        assert!(TactileEvents::detect(&held(2.0), &t).grip_loose);
        let between = TactileEvents::detect(&held(6.0), &t);
        assert!(!between.grip_firm && !between.grip_loose);
        let dropped = TactileEvents::detect(&TactileState::default(), &t);
        assert!(dropped.contact_lost && !dropped.grip_loose && dropped.collision.is_none());
    }

    #[test]
    fn collision_sense_follows_the_torque_change() {
        let t = EventThresholds::default();
        let mut state = held(15.0);
        state.torque_rate_nm_per_s = 0.8;
        let ccw = TactileEvents::detect(&state, &t).collision.map(|c| c.sense);
        assert_eq!(ccw, Some(TurnSense::Ccw));
        state.torque_rate_nm_per_s = -0.8;
        let cw = TactileEvents::detect(&state, &t).collision.map(|c| c.sense);
        assert_eq!(cw, Some(TurnSense::Cw));
        state.torque_rate_nm_per_s = 0.0;
        state.torque_nm = -0.01;
        state.normal_force_rate_n_per_s = 200.0;
        let by_force = TactileEvents::detect(&state, &t).collision.map(|c| c.sense);
        assert_eq!(by_force, Some(TurnSense::Cw));
        state.normal_force_rate_n_per_s = 20.0;
        assert!(TactileEvents::detect(&state, &t).collision.is_none());
    }

    #[test]
    fn tension_needs_shear_along_the_cable() {
        let t = EventThresholds::default();
        let mut state = held(15.0);
        state.contact_angle_rad = 0.5;
        state.shear_rate_n_per_s = 8.0;
        state.shear_n = Vector2::new(0.5f64.cos(), 0.5f64.sin()) * 2.0;
        assert!(TactileEvents::detect(&state, &t).tension_rising);
        // Across the cable: no tension.
        state.shear_n = Vector2::new(-(0.5f64.sin()), 0.5f64.cos()) * 2.0;
        assert!(!TactileEvents::detect(&state, &t).tension_rising);
    }
}
