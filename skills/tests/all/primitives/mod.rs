//! Each primitive subtree ticked against the mock rig: scripted tactile worlds
//! drive its transitions and recoveries, and the commands sent to the arm and
//! the gripper are checked. Every run goes through the speed and workspace
//! limits.
//!
//! A test whose behaviour the issue asks for but the tree does not have yet is
//! `#[ignore = "not yet in the tree: ..."]`, with the assertion it should pass.

mod follow;
mod insert;
mod pivot;
mod retension;
mod slot;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use cablebt_hw::mock::MockRig;
use cablebt_hw::{ArmState, GripperState, GripperStatus, TactileState};
use nalgebra::{Isometry3, Vector2, Vector3};
use parking_lot::Mutex;

use crate::harness::{pad_from_gripper, tcp_in_board};

/// The control period of every run, s.
pub const DT: f64 = 0.004;

/// A cable anchored at a fixture, as the pad feels it while the fingers hold it:
/// `slack_m` of slack at the first grasp, then a tension of `k_n_per_m` per metre
/// the fingers pull past taut, capped at `max_n` (the cable slips through the
/// clamp). Loosened fingers let the stretch go and slide along the cable without
/// moving it, so its slack stays. `lost` (set by a test) means the cable is out of the fingers: no
/// contact, no force.
#[derive(Clone)]
pub struct Cable {
    pub anchor: Vector2<f64>,
    pub slack_m: f64,
    pub k_n_per_m: f64,
    pub max_n: f64,
    /// The contact centre while loosened (the cable's bend, felt on the pad).
    pub loose_centre_m: Vector2<f64>,
    pub lost: Arc<AtomicBool>,
}

impl Cable {
    /// A cable from `anchor` with 5 mm of slack, 400 N/m, capped at 1.1 N.
    pub fn from(anchor: Vector2<f64>) -> Cable {
        Cable {
            anchor,
            slack_m: 0.005,
            k_n_per_m: 400.0,
            max_n: 1.1,
            loose_centre_m: Vector2::zeros(),
            lost: Arc::new(AtomicBool::new(false)),
        }
    }

    /// The pad's reading for this arm and gripper state; `held` keeps the cable
    /// length between the anchor and the fingers.
    pub fn feel(&self, held: &mut Held, arm: &ArmState, g: &GripperState) -> TactileState {
        if self.lost.load(Ordering::SeqCst) {
            return TactileState {
                markers_tracked: 63,
                ..TactileState::default()
            };
        }
        let mut s = pad_from_gripper(g);
        let d = (tcp_in_board(arm).translation.vector.xy() - self.anchor).norm();
        if g.status == GripperStatus::Holding {
            let len = match held {
                Held::Gripped(len) => *len,
                Held::Loose(slack) => d + *slack,
            };
            *held = Held::Gripped(len);
            s.shear_n.x = (self.k_n_per_m * (d - len)).clamp(0.0, self.max_n);
        } else {
            // Sliding fingers leave the cable where it lies: its slack stays,
            // its stretch is gone.
            if let Held::Gripped(len) = *held {
                *held = Held::Loose((len - d).max(0.0));
            }
            if s.contact {
                s.contact_center_m = self.loose_centre_m;
            }
        }
        s
    }

    /// Scripts the pad of `mock` with this cable plus `extra` (a fixture's own
    /// touch: the board, a peg, a housing).
    pub fn script(
        &self,
        mock: &MockRig,
        extra: impl Fn(f64, &ArmState, &GripperState, &mut TactileState) + Send + Sync + 'static,
    ) {
        let cable = self.clone();
        let held = Mutex::new(Held::Loose(self.slack_m));
        mock.touch.script_fn(move |t, arm, g| {
            let mut s = cable.feel(&mut held.lock(), arm, g);
            if !cable.lost.load(Ordering::SeqCst) {
                extra(t, arm, g, &mut s);
            }
            s
        });
    }
}

/// The cable between the anchor and the fingers.
#[derive(Debug, Clone, Copy)]
pub enum Held {
    /// Gripped, with this length of cable from the anchor, m.
    Gripped(f64),
    /// Loose in the fingers, with this much slack, m.
    Loose(f64),
}

/// The path length of streamed targets.
pub fn walked(poses: &[Isometry3<f64>]) -> f64 {
    poses
        .windows(2)
        .map(|w| (w[1].translation.vector - w[0].translation.vector).norm())
        .sum()
}

/// From the first to the last of `poses`.
pub fn displacement(poses: &[Isometry3<f64>]) -> Vector3<f64> {
    match (poses.first(), poses.last()) {
        (Some(a), Some(b)) => b.translation.vector - a.translation.vector,
        _ => Vector3::zeros(),
    }
}

/// The heading of T's x in B's plane, rad.
pub fn heading(p: &Isometry3<f64>) -> f64 {
    cablebt_skills::geometry::heading_of(p)
}
