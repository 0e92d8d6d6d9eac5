//! Whether a state is one the referee judges: after release, with the fingers
//! clear of the cable and the plug.

use nalgebra::{Isometry3, Translation3};
use parry3d_f64::query::distance;
use parry3d_f64::shape::{Capsule, Cuboid};

use cablebt_core::spec;

use super::R_CABLE;
use crate::physics::world::finger_poses;
use crate::snapshot::WorldSnapshot;

/// Where the fingers stand relative to the cable and the plug in one snapshot.
#[derive(Debug, Clone, PartialEq)]
pub struct Clearance {
    /// Whether the fingers hold nothing and are at least
    /// [`spec::referee::FINGER_CLEARANCE_M`] from the cable's surface and the
    /// plug.
    pub clear: bool,
    /// Smallest distance from a finger to the cable's surface or the plug, m
    /// (0 where they touch).
    pub gap_m: f64,
    /// Why not, or what was measured, one line.
    pub detail: String,
}

/// Whether `snapshot` is after release with the fingers clear: the fingers
/// hold no cable and each finger box is at least
/// [`spec::referee::FINGER_CLEARANCE_M`] from the cable's surface and from the
/// plug's shell and overmould (a finger holding the plug touches it).
pub fn fingers_clear(snapshot: &WorldSnapshot) -> Clearance {
    let nodes = &snapshot.cable_centreline_in_board_m;
    let diverged = nodes
        .iter()
        .filter(|p| !p.coords.iter().all(|v| v.is_finite()))
        .count();
    if diverged > 0 {
        return Clearance {
            clear: false,
            gap_m: f64::NAN,
            detail: format!(
                "the simulated cable diverged: {diverged} of {} nodes are not numbers at t = {:.2} s",
                nodes.len(),
                snapshot.time_s
            ),
        };
    }
    let gap_m = finger_gap_m(snapshot);
    let need = spec::referee::FINGER_CLEARANCE_M;
    if let Some(s) = snapshot.grasped_arc_length_m {
        return Clearance {
            clear: false,
            gap_m,
            detail: format!(
                "not yet judged: the fingers still hold the cable ({s:.3} m along it) at t = {:.2} s",
                snapshot.time_s
            ),
        };
    }
    let clear = gap_m >= need;
    let detail = if clear {
        format!(
            "released, the fingers {:.1} mm clear of cable and plug",
            gap_m * 1e3
        )
    } else {
        format!(
            "not yet judged: a finger is {:.1} mm from the cable or plug at t = {:.2} s, {:.0} mm clearance needed",
            gap_m * 1e3,
            snapshot.time_s,
            need * 1e3
        )
    };
    Clearance {
        clear,
        gap_m,
        detail,
    }
}

/// Smallest distance from either finger box to the cable's surface or to the
/// plug's two boxes, m.
fn finger_gap_m(snapshot: &WorldSnapshot) -> f64 {
    let fingers = finger_poses(&snapshot.tcp_in_board, snapshot.gripper_width_m);
    let finger = Cuboid::new(fingers.half_extents);
    let [sx, sy, sl] = spec::plug::SHELL_SIZE_M;
    let [ox, oy, ol] = spec::plug::OVERMOULD_SIZE_M;
    let plug = snapshot.plug_shell_in_board;
    // In the shell frame the shell spans z in [-sl, 0], the overmould behind it.
    let plug_boxes = [
        (
            plug * Translation3::new(0.0, 0.0, -0.5 * sl),
            Cuboid::new([0.5 * sx, 0.5 * sy, 0.5 * sl].into()),
        ),
        (
            plug * Translation3::new(0.0, 0.0, -sl - 0.5 * ol),
            Cuboid::new([0.5 * ox, 0.5 * oy, 0.5 * ol].into()),
        ),
    ];
    let mut gap = f64::INFINITY;
    for pose in &fingers.pose {
        for (plug_pose, plug_box) in &plug_boxes {
            if let Ok(d) = distance(pose, &finger, plug_pose, plug_box) {
                gap = gap.min(d);
            }
        }
        for w in snapshot.cable_centreline_in_board_m.windows(2) {
            let capsule = Capsule::new(w[0], w[1], R_CABLE);
            if let Ok(d) = distance(pose, &finger, &Isometry3::identity(), &capsule) {
                gap = gap.min(d);
            }
        }
    }
    gap
}
