//! The signals the trees' conditions read, the quiet contexts they read them
//! in, and each signal's value in a quiet phase's reads.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use cablebt_hw::TactileState;

/// Control loop period, s (the skill server's 250 Hz).
pub(super) const CONTROL_PERIOD_S: f64 = 0.004;

/// A quiet context: how the cable is held and moved, as the trees do it,
/// with nothing the conditions should feel (no pull, no wall, no peg).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Context {
    /// The cable gripped as `CloseUntilGripForce` leaves it, held at rest on
    /// the board (before a pull: follow, slot, the pivot's check).
    HoldFirm,
    /// The grip loosened as `OpenUntilGripForce` leaves it, at rest.
    HoldLoose,
    /// The loosened grip slid along the cable on the board at the trees'
    /// slide speed (follow's slide, the pivot's slide beside the peg).
    SlideLoose,
    /// The firmly gripped cable lifted off the board (no pull) and held in
    /// the air (the slot's moves over the walls, the insert's descent).
    LiftHeld,
}

/// Every context, in the script's order.
pub const CONTEXTS: [Context; 4] = [
    Context::HoldFirm,
    Context::HoldLoose,
    Context::SlideLoose,
    Context::LiftHeld,
];

impl Context {
    /// The context's key.
    pub fn name(self) -> &'static str {
        match self {
            Context::HoldFirm => "hold_firm",
            Context::HoldLoose => "hold_loose",
            Context::SlideLoose => "slide_loose",
            Context::LiftHeld => "lift_held",
        }
    }
}

/// A condition signal the primitives read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Signal {
    /// The tension `TensionAbove` reads: |shear along the pad's x|, N (0
    /// without contact), as `cablebt_skills`' `tension_n`.
    Tension,
    /// The tension above its tare at the phase's first read, N (`TensionAbove`
    /// with `offset_n` from `ReadTension`: the insert's contact force).
    TensionOverTare,
    /// Rate of fall of the shear's magnitude, N/s (`ForceDrop`).
    ShearFallRate,
    /// |in-plane torque|, N m (`TorqueSpike` with `sign="any"`).
    Torque,
    /// |torque rate|, N m/s (`TorqueSpike`'s rate threshold).
    TorqueRate,
    /// |normal force - the phase's median|, N (the grip changed).
    NormalForceChange,
    /// |normal-force rate|, N/s.
    NormalForceRate,
    /// |contact area / the phase's median - 1| (the contact's shape changed).
    ContactAreaChange,
    /// Longest run of reads without contact while the cable is held, s
    /// (`ContactLost`).
    ContactDropout,
    /// |force| the arm's wrist sensor reads, N (`ContactForceAbove`).
    WristForce,
}

/// Every signal, in the table's order.
pub const SIGNALS: [Signal; 10] = [
    Signal::Tension,
    Signal::TensionOverTare,
    Signal::ShearFallRate,
    Signal::Torque,
    Signal::TorqueRate,
    Signal::NormalForceChange,
    Signal::NormalForceRate,
    Signal::ContactAreaChange,
    Signal::ContactDropout,
    Signal::WristForce,
];

impl Signal {
    /// The key in the thresholds' JSON.
    pub fn name(self) -> &'static str {
        match self {
            Signal::Tension => "tension_n",
            Signal::TensionOverTare => "tension_over_tare_n",
            Signal::ShearFallRate => "shear_fall_rate_n_per_s",
            Signal::Torque => "torque_nm",
            Signal::TorqueRate => "torque_rate_nm_per_s",
            Signal::NormalForceChange => "normal_force_change_n",
            Signal::NormalForceRate => "normal_force_rate_n_per_s",
            Signal::ContactAreaChange => "contact_area_change_fraction",
            Signal::ContactDropout => "contact_dropout_s",
            Signal::WristForce => "wrist_force_n",
        }
    }

    /// The quiet contexts in which the trees read the signal (its threshold
    /// is calibrated over these).
    pub fn contexts(self) -> &'static [Context] {
        use Context::{HoldFirm, HoldLoose, LiftHeld, SlideLoose};
        match self {
            // Tension: holding or sliding, without a pull.
            Signal::Tension => &[HoldFirm, HoldLoose, SlideLoose, LiftHeld],
            // The insert tares before moving the held plug.
            Signal::TensionOverTare => &[LiftHeld],
            // Torque and the force drop: a firm hold, at rest or moving,
            // without a wall.
            Signal::ShearFallRate | Signal::Torque | Signal::TorqueRate => &[HoldFirm, LiftHeld],
            // The grip's own steadiness: the firm grips.
            Signal::NormalForceChange
            | Signal::NormalForceRate
            | Signal::ContactAreaChange
            | Signal::ContactDropout => &[HoldFirm, LiftHeld],
            // ContactForceAbove: the held cable (or plug) moved in the air.
            Signal::WristForce => &[LiftHeld],
        }
    }
}

/// One control cycle's reading: the touch and the wrist.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Read {
    /// The tactile state (no contact for a stale read).
    pub touch: TactileState,
    /// |force| of the wrist's wrench read-back, N.
    pub wrist_force_n: f64,
}

/// The tension `TensionAbove` reads (as `cablebt_skills::leaves::tactile::tension_n`).
fn tension_n(s: &TactileState) -> f64 {
    if !s.contact {
        return 0.0;
    }
    s.shear_n.dot(&Vector2::x()).abs()
}

/// The value of `signal` in each read of a quiet phase.
pub(super) fn signal_values(signal: Signal, reads: &[Read]) -> Vec<f64> {
    let median = |values: Vec<f64>| -> f64 {
        let mut v = values;
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(0.0)
    };
    let held: Vec<&TactileState> = reads
        .iter()
        .map(|r| &r.touch)
        .filter(|s| s.contact)
        .collect();
    match signal {
        Signal::Tension => reads.iter().map(|r| tension_n(&r.touch)).collect(),
        Signal::TensionOverTare => {
            let Some(tare) = reads.first().map(|r| tension_n(&r.touch)) else {
                return Vec::new();
            };
            reads
                .iter()
                .map(|r| (tension_n(&r.touch) - tare).max(0.0))
                .collect()
        }
        Signal::ShearFallRate => held
            .iter()
            .map(|s| (-s.shear_rate_n_per_s).max(0.0))
            .collect(),
        Signal::Torque => held.iter().map(|s| s.torque_nm.abs()).collect(),
        Signal::TorqueRate => held.iter().map(|s| s.torque_rate_nm_per_s.abs()).collect(),
        Signal::NormalForceChange => {
            let m = median(held.iter().map(|s| s.normal_force_n).collect());
            held.iter().map(|s| (s.normal_force_n - m).abs()).collect()
        }
        Signal::NormalForceRate => held
            .iter()
            .map(|s| s.normal_force_rate_n_per_s.abs())
            .collect(),
        Signal::ContactAreaChange => {
            let m = median(held.iter().map(|s| s.contact_area_m2).collect());
            held.iter()
                .map(|s| {
                    if m > 0.0 {
                        (s.contact_area_m2 / m - 1.0).abs()
                    } else {
                        0.0
                    }
                })
                .collect()
        }
        Signal::ContactDropout => {
            // The longest run of reads without contact, s.
            let (mut run, mut longest) = (0usize, 0usize);
            for r in reads {
                run = if r.touch.contact { 0 } else { run + 1 };
                longest = longest.max(run);
            }
            vec![longest as f64 * CONTROL_PERIOD_S]
        }
        Signal::WristForce => reads.iter().map(|r| r.wrist_force_n).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_signal_has_a_context_and_a_distinct_name() {
        let mut names: Vec<&str> = SIGNALS.iter().map(|s| s.name()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), SIGNALS.len());
        assert!(SIGNALS.iter().all(|s| !s.contexts().is_empty()));
    }

    #[test]
    fn the_tare_is_the_phases_first_tension() {
        let read = |shear_x: f64| Read {
            touch: TactileState {
                contact: true,
                shear_n: Vector2::new(shear_x, 0.3),
                ..TactileState::default()
            },
            wrist_force_n: 0.0,
        };
        let reads = [read(1.0), read(1.4), read(0.5)];
        let v = signal_values(Signal::TensionOverTare, &reads);
        assert_eq!(v.len(), 3);
        assert!((v[1] - 0.4).abs() < 1e-12, "{v:?}");
        assert_eq!(v[2], 0.0);
        let t = signal_values(Signal::Tension, &reads);
        assert!((t[0] - 1.0).abs() < 1e-12, "{t:?}");
    }
}
