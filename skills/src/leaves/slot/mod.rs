//! The slot primitive's planning leaf, `PlanSlot`: the lift and swing aside
//! about the previous fixture, the slide on the board beside the slot, the lift
//! and swing over the walls through the slot's mouth, the alignment onto its
//! axis past the far end, the descent, the wiggle axis and the seated check's
//! tug.
//!
//! The fingers (8 mm a side of the cable) cannot enter the 4.6 mm channel nor
//! pass below its walls' tops, and a loosened grasp slides along the cable only
//! on the board (above it the cable slips out under the fingertips), so the
//! span from the previous fixture is laid in: the fingers slide along the cable
//! on the board beside the slot to past its far end, lift it over the walls and
//! swing until the taut span passes the middle of the slot's near end (the
//! entry line from the previous fixture), then move onto the axis and down.
//!
//! The slide runs radially from the previous fixture (the clamp's exit after
//! START), T's x along it: the held span then runs straight through the
//! loosened fingers and lengthens through them as they go. A slide parallel to
//! the slot's axis instead drags the span sideways across the 5 mm gap (it
//! runs diagonally from the fixture through the fingers), and the force climbs
//! to the protective stop. The slide's angle from the mouth's direction is the
//! least at which the fingers' footprint about it clears the walls.

mod geometry;

use cablebt_core::{Pose2D, spec};
use nalgebra::{Isometry3, Point3, Vector2};

use crate::NodeCategory;
use crate::error::LeafError;
use crate::geometry::{left_normal, planar, tool_down_pose, unit_or};
use crate::leaves::LeafCtx;
use crate::leaves::plan::{Plan, Planner, at, heading, xy};
use crate::library::{NodeLibrary, NodeSpec};
use crate::ports::{PortSpec, PortType};

use geometry::{RadialSlide, angle_between, over_walls_height, radial_slide};

/// Largest angle of the slide from the mouth's direction searched, rad.
const MAX_SLIDE_ANGLE_RAD: f64 = 1.2;

/// The slot's axis, pointing away from the previous fixture (a slot's yaw is
/// ambiguous by pi; the cable runs from the previous fixture through it).
fn axis(slot: &Pose2D, anchor: Vector2<f64>) -> Vector2<f64> {
    let along = planar(slot.yaw);
    if along.dot(&(xy(slot) - anchor)) < 0.0 {
        -along
    } else {
        along
    }
}

/// Where the held span comes from: the clamp's exit when the previous fixture
/// is the START (the route's arc to it is zero), else its centre (a peg).
fn anchor_of(prev: &Pose2D, route_arc_m: f64) -> Vector2<f64> {
    if route_arc_m > 0.0 {
        return xy(prev);
    }
    let [ex, ey, ez] = spec::start::CABLE_EXIT_IN_FIXTURE_M;
    let p = cablebt_core::frames::fixture_point_in_board(prev, Point3::new(ex, ey, ez));
    Vector2::new(p.x, p.y)
}

/// Whether both points of a slide keep the fingers (half their length about
/// the TCP) inside the TCP's workspace in x and y.
fn within_workspace(points: [Vector2<f64>; 2]) -> bool {
    let lo = spec::workspace::TCP_MIN_IN_BOARD_M;
    let hi = spec::workspace::TCP_MAX_IN_BOARD_M;
    let margin = 0.5 * spec::gripper_geometry::FINGER_SIZE_M[0];
    points
        .iter()
        .all(|p| (0..2).all(|i| p[i] >= lo[i] + margin && p[i] <= hi[i] - margin))
}

fn plan_slot(ctx: &mut LeafCtx<'_>) -> Result<(), LeafError> {
    let slot: Pose2D = ctx.input("fixture")?;
    let prev: Pose2D = ctx.input("prev_fixture")?;
    let start: Isometry3<f64> = ctx.input("start_pose")?;
    let route_arc_m: f64 = ctx.input("route_arc_m")?;
    let beyond: f64 = ctx.input("beyond_m")?;
    let board_z: f64 = ctx.input("board_height_m")?;
    let lower_z: f64 = ctx.input("lower_height_m")?;
    let swing_z: f64 = ctx.input("swing_height_m")?;
    let over_z_min: f64 = ctx.input("over_height_m")?;
    let over_z_max: f64 = ctx.input("max_over_height_m")?;
    let touch_z: f64 = ctx.input("touch_height_m")?;
    let press: f64 = ctx.input("press_height_m")?;
    let clearance: f64 = ctx.input("wall_clearance_m")?;
    let gap: f64 = ctx.input("finger_gap_m")?;
    let anchor = anchor_of(&prev, route_arc_m);
    let along = axis(&slot, anchor);
    let left = left_normal(along);
    let yaw = heading(along);
    let half = spec::slot::HALF_LENGTH_M;
    let centre = xy(&slot);
    let in_slot = |p: Vector2<f64>| Vector2::new((p - centre).dot(&along), (p - centre).dot(&left));
    let from_slot = |p: Vector2<f64>| centre + along * p.x + left * p.y;
    let a = in_slot(anchor);
    let h = start.translation.vector.xy();
    let r = (h - anchor).norm().max(1e-3);
    // In S: the mouth's direction from the anchor, the far point on the axis
    // past the far end and the slide out to its distance.
    let near_mid = Vector2::new(-half, 0.0);
    let far = Vector2::new(half + beyond, 0.0);
    let mouth_dir = unit_or(near_mid - a, Vector2::x());
    let reach = (far - a).norm();
    // The swing over the walls is high enough that the span clears the walls'
    // tops where it crosses the near end; the slide goes out far enough that,
    // lifted there with the span's length kept, the fingers come over the far
    // point.
    let near = (near_mid - a).norm();
    let over_z = over_walls_height(board_z, near, reach, clearance)
        .max(over_z_min)
        .min(over_z_max);
    let span = reach.hypot(over_z - board_z);
    let half_width = spec::gripper_geometry::FINGER_SIZE_M[1] + 0.5 * gap;
    let half_length = 0.5 * spec::gripper_geometry::FINGER_SIZE_M[0];
    let slide_on = |side: f64| {
        radial_slide(
            a,
            mouth_dir,
            side,
            r,
            span,
            half_width,
            half_length,
            clearance,
            MAX_SLIDE_ANGLE_RAD,
        )
        .filter(|s| within_workspace([from_slot(s.from), from_slot(s.to)]))
    };
    // The side that needs the shorter swing from where the hand-off left the
    // fingers (on the arc about the anchor).
    let h_dir = unit_or(in_slot(h) - a, mouth_dir);
    let swing_of = |s: &RadialSlide| angle_between(h_dir, s.direction);
    let slide = match (slide_on(1.0), slide_on(-1.0)) {
        (Some(l), Some(rt)) => {
            if swing_of(&l).abs() <= swing_of(&rt).abs() {
                l
            } else {
                rt
            }
        }
        (Some(s), None) | (None, Some(s)) => s,
        (None, None) => {
            return Err(LeafError::Failed(format!(
                "no slide beside the slot clears its walls within the workspace ({:.0} mm from the previous fixture)",
                span * 1e3
            )));
        }
    };
    let radial: bool = ctx.input("radial_slide")?;
    let (slide, slide_yaw) = if radial {
        // T's x turned from the slot's axis toward the slide's line by the
        // given fraction of the angle between them.
        let fraction: f64 = ctx.input("slide_yaw_fraction")?;
        let d = slide.direction.x * along + slide.direction.y * left;
        (slide, yaw + fraction * angle_between(along, d))
    } else {
        // Parallel to the slot's axis, `side_m` beside it on the side the
        // radial line chose, from the arc about the anchor at the span's
        // length, T's x along the axis.
        let side_m: f64 = ctx.input("side_m")?;
        let side = if slide.angle_rad >= 0.0 { 1.0 } else { -1.0 };
        let dy = side * side_m - a.y;
        let from = Vector2::new(a.x + (r * r - dy * dy).max(0.0).sqrt(), side * side_m);
        let to = Vector2::new(far.x, side * side_m);
        let d = unit_or(from - a, mouth_dir);
        (
            RadialSlide {
                direction: d,
                angle_rad: angle_between(mouth_dir, d),
                from,
                to,
            },
            yaw,
        )
    };
    let swing = swing_of(&slide);
    let aside = from_slot(slide.from);
    let beside = from_slot(slide.to);
    // Lift over the walls on the arc about the anchor (the span's length
    // kept), then swing on that arc until the span passes through the middle
    // of the mouth.
    let held = (beside - anchor).norm().max(1e-3);
    let back = (beside - anchor) / held;
    let radius = (held * held - (over_z - board_z).powi(2)).max(0.0).sqrt();
    let lifted = anchor + back * radius;
    let mouth_b = mouth_dir.x * along + mouth_dir.y * left;
    let mouth = anchor + mouth_b * radius;
    let past = from_slot(far);
    // After a peg the incoming cable lies on the board by it and the swing
    // may cross it: swing above it. After the START nothing lies there, and
    // lifting a cable held at the fingertips lets it slip out: swing at the
    // hand-off's height.
    let hz = if route_arc_m > 0.0 {
        start.translation.z.max(swing_z)
    } else {
        start.translation.z.max(lower_z)
    };
    // Held firmly, the cable sits up in the pad: the fingers stop short of
    // pressing it into the board, loosen, then go down round it.
    ctx.output("raise", tool_down_pose(at(h, hz), heading(h - anchor)))?;
    ctx.output("swing_center", at(anchor, 0.0))?;
    ctx.output("swing_rad", swing)?;
    ctx.output("aside", tool_down_pose(at(aside, hz), slide_yaw))?;
    ctx.output("low", tool_down_pose(at(aside, lower_z), slide_yaw))?;
    ctx.output("ground", tool_down_pose(at(aside, board_z), slide_yaw))?;
    ctx.output("beside", tool_down_pose(at(beside, board_z), slide_yaw))?;
    ctx.output("lifted", tool_down_pose(at(lifted, over_z), slide_yaw))?;
    ctx.output("mouth", tool_down_pose(at(mouth, over_z), heading(mouth_b)))?;
    ctx.output(
        "touch",
        tool_down_pose(at(mouth, touch_z), heading(mouth_b)),
    )?;
    ctx.output("align", tool_down_pose(at(past, touch_z), yaw))?;
    ctx.output("down", tool_down_pose(at(past, press), yaw))?;
    ctx.output("wiggle_axis", at(left, 0.0))?;
    ctx.output("away", at(back, 0.0))?;
    ctx.output("along", at(along, 0.0))?;
    Ok(())
}

pub(crate) fn register(lib: &mut NodeLibrary) {
    use PortType::{Float, Pose2D as P2, Pose3, Vector3 as V3};
    let f = PortSpec::float;
    let plan: Plan = plan_slot;
    lib.add(NodeSpec::leaf(
        "PlanSlot",
        NodeCategory::Action,
        "Plans the slot primitive: the lift and swing aside about the previous fixture, the slide along the cable on the board beside the slot (radial from the previous fixture), the lift and swing over the walls until the span from the previous fixture passes the slot's mouth, the touch, the alignment onto the axis past the far end, the descent and the wiggle axis (across the slot, also the seated check's tug).",
        vec![
            PortSpec::input("fixture", P2, None, "The slot, in B."),
            PortSpec::input("prev_fixture", P2, None, "The previous fixture on the route, in B."),
            PortSpec::input(
                "start_pose",
                Pose3,
                None,
                "TCP pose where the primitive starts (the hand-off, the cable taut from the previous fixture), in B.",
            ),
            f("route_arc_m", "0", "Planned route length from the clamp's exit to the previous fixture, m (zero: the previous fixture is the START, the span comes from the clamp's exit)."),
            f("beyond_m", "0.02", "Distance of the TCP past the slot's far end, m."),
            f("board_height_m", "0.001", "TCP height of the slide on the board, m."),
            f("lower_height_m", "0.006", "TCP height the firmly held cable is lowered to before loosening, m."),
            f("swing_height_m", "0.02", "Least TCP height of the swing aside after a peg (over its incoming cable), m."),
            f("over_height_m", "0.045", "Least TCP height of the swing over the walls, m."),
            f("max_over_height_m", "0.08", "Greatest TCP height of the swing over the walls, m."),
            f("touch_height_m", "0.02", "TCP height where the cable meets the walls' tops past the far end, m."),
            f("press_height_m", "0.006", "TCP height at the end of the descent, m."),
            f("wall_clearance_m", "0.015", "Clearance of the fingers from the walls on the slide, and of the span over the walls' tops, m."),
            f("finger_gap_m", "0.005", "Finger opening while sliding, m."),
            PortSpec::input("radial_slide", PortType::Bool, Some("true"), "Whether the slide on the board runs radially from the previous fixture, T's x along it (else parallel to the slot's axis, side_m beside it, T's x along the axis)."),
            f("slide_yaw_fraction", "1", "How far T's x turns from the slot's axis toward a radial slide's line, as a fraction of the angle between them (1: along the line)."),
            f("side_m", "0.04", "Distance beside the slot's axis of a slide parallel to it, m."),
            PortSpec::output("raise", Pose3, "The hand-off raised to the swing height, T's x along the span."),
            PortSpec::output("swing_center", V3, "Where the held span comes from (the swing's centre), in B."),
            PortSpec::output("swing_rad", Float, "Angle of the swing aside about it, rad, counter-clockwise."),
            PortSpec::output("aside", Pose3, "Where the swing aside ends: on the slide's line at the span's length, at the swing height, T's x along the line."),
            PortSpec::output("low", Pose3, "The pose aside lowered to the lower height."),
            PortSpec::output("ground", Pose3, "The pose aside lowered to the board."),
            PortSpec::output("beside", Pose3, "Beside the slot, on the board, at the far point's distance from the previous fixture."),
            PortSpec::output("lifted", Pose3, "Over the walls beside the slot, on the arc about the previous fixture."),
            PortSpec::output("mouth", Pose3, "Over the walls where the span from the previous fixture passes the middle of the slot's near end."),
            PortSpec::output("touch", Pose3, "The mouth pose lowered to the touch height."),
            PortSpec::output("align", Pose3, "Past the far end on the slot's axis at the touch height, along the axis."),
            PortSpec::output("down", Pose3, "Past the far end on the axis at the end of the descent."),
            PortSpec::output("wiggle_axis", V3, "Horizontal axis across the slot, in B."),
            PortSpec::output("along", V3, "Unit direction of the slot's axis away from the previous fixture, in B."),
            PortSpec::output("away", V3, "Unit direction from the previous fixture to the pose beside the far end, in B (the pull that makes the span taut)."),
        ],
        move || Box::new(Planner { plan }),
    ));
}
