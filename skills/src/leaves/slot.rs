//! The slot primitive's planning leaf, `PlanSlot`: the entry on the slot's
//! axis behind it, the descent there and the wiggle axis across it.
//!
//! The fingers (8 mm a side of the cable) cannot enter the 4.6 mm channel nor
//! pass below its walls' tops, and a loosened grasp does not slide along the
//! cable above the board (the cable slips out under the fingertips), so the
//! fingers hold the cable behind the slot: on its axis before the near end,
//! T's x along the axis, so the cable ahead of them runs over the channel, and
//! go down there; the cable ahead is laid into the channel from its mouth.

use cablebt_core::{Pose2D, spec};
use nalgebra::{Isometry3, Vector2};

use crate::error::LeafError;
use crate::geometry::{left_normal, planar, tool_down_pose};
use crate::NodeCategory;
use crate::leaves::LeafCtx;
use crate::leaves::plan::{Plan, Planner, at, heading, xy};
use crate::library::{NodeLibrary, NodeSpec};
use crate::ports::{PortSpec, PortType};

/// The slot's axis, pointing away from the previous fixture (a slot's yaw is
/// ambiguous by pi; the cable runs from the previous fixture through it).
fn axis(slot: &Pose2D, prev: &Pose2D) -> Vector2<f64> {
    let along = planar(slot.yaw);
    if along.dot(&(xy(slot) - xy(prev))) < 0.0 {
        -along
    } else {
        along
    }
}

fn plan_slot(ctx: &mut LeafCtx<'_>) -> Result<(), LeafError> {
    let slot: Pose2D = ctx.input("fixture")?;
    let prev: Pose2D = ctx.input("prev_fixture")?;
    let start: Isometry3<f64> = ctx.input("start_pose")?;
    let entry_gap: f64 = ctx.input("entry_gap_m")?;
    let press: f64 = ctx.input("press_height_m")?;
    let along = axis(&slot, &prev);
    let yaw = heading(along);
    // Behind the slot on its axis, far enough before the near end that the
    // fingers clear the walls: the fingers hold the cable there along the
    // axis, so the cable ahead of them runs into the channel. At the hand-off's
    // height, so the move there neither climbs into the walls nor stretches
    // the cable from the previous fixture.
    let behind = xy(&slot) - along * (spec::slot::HALF_LENGTH_M + entry_gap);
    let z = start.translation.z;
    ctx.output("entry", tool_down_pose(at(behind, z), yaw))?;
    ctx.output("down", tool_down_pose(at(behind, press), yaw))?;
    ctx.output("wiggle_axis", at(left_normal(along), 0.0))?;
    Ok(())
}

pub(crate) fn register(lib: &mut NodeLibrary) {
    use PortType::{Float, Pose2D as P2, Pose3, Vector3 as V3};
    let f = |name: &str, d: &str, what: &str| PortSpec::input(name, Float, Some(d), what);
    let plan: Plan = plan_slot;
    lib.add(NodeSpec::leaf(
        "PlanSlot",
        NodeCategory::Action,
        "Plans the slot primitive: the entry on the slot's axis behind its near end (at the hand-off's height, along the axis), the descent there and the wiggle axis across the slot.",
        vec![
            PortSpec::input("fixture", P2, None, "The slot, in B."),
            PortSpec::input(
                "prev_fixture",
                P2,
                None,
                "The previous fixture on the route, in B.",
            ),
            PortSpec::input(
                "start_pose",
                Pose3,
                None,
                "TCP pose where the primitive starts (the hand-off, the cable taut from the previous fixture), in B.",
            ),
            f(
                "entry_gap_m",
                "0.025",
                "Distance of the TCP before the slot's near end on its axis where the fingers hold the cable, m.",
            ),
            f(
                "press_height_m",
                "0.006",
                "TCP height at the end of the descent, m.",
            ),
            PortSpec::output(
                "entry",
                Pose3,
                "TCP pose on the slot's axis before its near end, at the hand-off's height, along the axis.",
            ),
            PortSpec::output(
                "down",
                Pose3,
                "TCP pose at the end of the descent, before the near end.",
            ),
            PortSpec::output("wiggle_axis", V3, "Horizontal axis across the slot, in B."),
        ],
        move || Box::new(Planner { plan }),
    ));
}
