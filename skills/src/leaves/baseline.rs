//! Leaves of the open-loop baseline (the paper's controller without tactile
//! sensing, Section V): a force-limited grasp that reads no tactile state, and
//! planners that generate each primitive's trajectory analytically from the
//! task's fixture poses. Nothing here reads the touch source; the trees in
//! `trees/baseline/` run on a rig that has none.
//!
//! Heights are of the TCP, which sits at the fingertips (tool facing down). The
//! cable lies on the board with its axis at `cable::DIAMETER_M / 2`, so a grasp
//! of a cable on the board needs the fingertips just above the board.

use cablebt_core::Pose2D;
use cablebt_core::spec;
use cablebt_hw::{OpState, Operation};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector2, Vector3};

use crate::error::LeafError;
use crate::geometry::{left_normal, planar, tool_down, tool_down_pose, unit_or};
use crate::leaves::plan::{Plan, Planner, at, heading, xy};
use crate::leaves::{Leaf, LeafCtx};
use crate::library::{NodeLibrary, NodeSpec};
use crate::ports::{PortSpec, PortType};
use crate::{NodeCategory, NodeStatus};

/// Closes the fingers with a force limit (the gripper's own grasp) and succeeds
/// when the gripper reports it holds a part. No tactile condition: it fails only
/// when the gripper itself says it closed on nothing.
#[derive(Default)]
pub struct GripperGrasp {
    op: Option<Operation>,
}

impl GripperGrasp {
    fn step(&mut self, ctx: &mut LeafCtx<'_>) -> Result<NodeStatus, LeafError> {
        let Some(op) = &self.op else {
            let force: f64 = ctx.input("force_n")?;
            let speed: f64 = ctx.input("speed_m_per_s")?;
            if speed.is_nan() || speed <= 0.0 {
                return Err(LeafError::Port {
                    port: "speed_m_per_s".into(),
                    problem: format!("{speed} must be positive"),
                });
            }
            let force = force.clamp(spec::gripper::MIN_FORCE_N, spec::gripper::MAX_FORCE_N);
            let speed = speed.min(spec::gripper::MAX_SPEED_M_PER_S);
            self.op = Some(ctx.rig.gripper.grasp(force, speed)?);
            return Ok(NodeStatus::Running);
        };
        match op.poll() {
            OpState::Running => Ok(NodeStatus::Running),
            OpState::Succeeded => {
                self.op = None;
                let width = ctx
                    .rig
                    .gripper
                    .state()
                    .map(|s| s.width_m)
                    .unwrap_or(f64::NAN);
                ctx.set_detail(format!("gripper holds at {:.1} mm", width * 1e3));
                Ok(NodeStatus::Success)
            }
            OpState::Failed(e) => {
                self.op = None;
                Err(LeafError::from(e))
            }
            _ => {
                self.op = None;
                Err(LeafError::Failed("the grasp was cancelled".into()))
            }
        }
    }
}

impl Leaf for GripperGrasp {
    fn tick(&mut self, ctx: &mut LeafCtx<'_>) -> Result<NodeStatus, LeafError> {
        let out = self.step(ctx);
        if out.is_err() {
            self.halt(ctx);
        }
        out
    }

    fn halt(&mut self, ctx: &mut LeafCtx<'_>) {
        crate::leaves::gripper::stop_gripper(ctx, self.op.take());
    }
}

fn start_exit(fixture: &Pose2D) -> Vector2<f64> {
    let [ex, ey, _] = spec::start::CABLE_EXIT_IN_FIXTURE_M;
    let (s, c) = fixture.yaw.sin_cos();
    xy(fixture) + Vector2::new(c * ex - s * ey, s * ex + c * ey)
}

/// Follow from a START clamp: the fingers down round the clamp's straight exit,
/// then the slide along the straight line toward the next fixture at the same
/// height (the cable between the fingers), stopping clear of it.
fn plan_follow(ctx: &mut LeafCtx<'_>) -> Result<(), LeafError> {
    let fixture: Pose2D = ctx.input("fixture")?;
    let next: Pose2D = ctx.input("next_fixture")?;
    let past_exit: f64 = ctx.input("grasp_past_exit_m")?;
    let grasp_z: f64 = ctx.input("grasp_height_m")?;
    let above_z: f64 = ctx.input("approach_height_m")?;
    let short: f64 = ctx.input("stop_short_m")?;
    let along = planar(fixture.yaw);
    let grasp = start_exit(&fixture) + along * past_exit;
    let to_next = xy(&next) - grasp;
    let dir = unit_or(to_next, along);
    let target = grasp + dir * (to_next.norm() - short).max(0.0);
    ctx.output(
        "grasp_above",
        tool_down_pose(at(grasp, above_z), fixture.yaw),
    )?;
    ctx.output("grasp", tool_down_pose(at(grasp, grasp_z), fixture.yaw))?;
    ctx.output("target", tool_down_pose(at(target, grasp_z), heading(dir)))?;
    Ok(())
}

fn wrap_sign(ctx: &LeafCtx<'_>) -> Result<f64, LeafError> {
    let wrap: String = ctx.input("wrap")?;
    match wrap.to_ascii_lowercase().as_str() {
        "ccw" => Ok(1.0),
        "cw" => Ok(-1.0),
        other => Err(LeafError::Port {
            port: "wrap".into(),
            problem: format!("{other:?} is not ccw or cw"),
        }),
    }
}

/// Pivot: down where the primitive starts, a waypoint beside the peg before it
/// and one past it, on the side that leaves the peg on the cable's left for
/// CCW, all at the fingertips' height over the board; then the circle
/// about the peg's axis from the incoming to the outgoing direction, the wrap's
/// way, plus a margin.
fn plan_pivot(ctx: &mut LeafCtx<'_>) -> Result<(), LeafError> {
    let peg: Pose2D = ctx.input("fixture")?;
    let prev: Pose2D = ctx.input("prev_fixture")?;
    let next: Pose2D = ctx.input("next_fixture")?;
    let start: Isometry3<f64> = ctx.input("start_pose")?;
    let s = wrap_sign(ctx)?;
    let before: f64 = ctx.input("before_m")?;
    let past: f64 = ctx.input("past_m")?;
    let side: f64 = ctx.input("side_offset_m")?;
    let z: f64 = ctx.input("height_m")?;
    let extra: f64 = ctx.input("wrap_extra_rad")?;
    let d = unit_or(xy(&peg) - xy(&prev), planar(peg.yaw));
    let n = left_normal(d);
    let beside = xy(&peg) - d * before - n * (s * side);
    let beyond = xy(&peg) + d * past - n * (s * side);
    let out = unit_or(xy(&next) - xy(&peg), d);
    let mut turn = s * (d.x * out.y - d.y * out.x).atan2(d.dot(&out));
    if turn <= 0.0 {
        turn += 2.0 * std::f64::consts::PI;
    }
    let mut down = start;
    down.translation.z = z;
    ctx.output("down", down)?;
    ctx.output("beside", tool_down_pose(at(beside, z), heading(d)))?;
    ctx.output("past", tool_down_pose(at(beyond, z), heading(d)))?;
    ctx.output("peg_center", Vector3::new(peg.x, peg.y, 0.0))?;
    ctx.output("wrap_rad", s * (turn + extra))?;
    Ok(())
}

/// Slot: the grasp down where the previous primitive ended, up to the hover
/// height, above
/// the point past the slot's far end on its axis (so the span from the previous
/// fixture lies over the channel), then straight down to the channel's height.
fn plan_slot(ctx: &mut LeafCtx<'_>) -> Result<(), LeafError> {
    let slot: Pose2D = ctx.input("fixture")?;
    let start: Isometry3<f64> = ctx.input("start_pose")?;
    let hover: f64 = ctx.input("hover_height_m")?;
    let press: f64 = ctx.input("press_height_m")?;
    let beyond: f64 = ctx.input("beyond_m")?;
    let grasp_z: f64 = ctx.input("grasp_height_m")?;
    let along = planar(slot.yaw);
    let mut reach = start;
    reach.translation.z = grasp_z;
    ctx.output("reach", reach)?;
    let p = xy(&slot) + along * (spec::slot::HALF_LENGTH_M + beyond);
    let mut lift = start;
    lift.translation.z = lift.translation.z.max(hover);
    ctx.output("lift", lift)?;
    ctx.output("above", tool_down_pose(at(p, hover), slot.yaw))?;
    ctx.output("down", tool_down_pose(at(p, press), slot.yaw))?;
    Ok(())
}

/// Insert: the plug where the cable's length puts it if the cable lies along the
/// planned route (the clamp's exit, the fixtures, the hand-off) and runs on
/// straight beyond the hand-off (kept inside the board); the grasp across the
/// overmould, the plug assumed lying face up (its carrier side up); the pose
/// above the socket with the tool turned a quarter about its closing axis so
/// the plug points down, its carrier side toward the connector's +y.
fn plan_insert(ctx: &mut LeafCtx<'_>) -> Result<(), LeafError> {
    let socket: Pose2D = ctx.input("fixture")?;
    let prev: Pose2D = ctx.input("prev_fixture")?;
    let start: Isometry3<f64> = ctx.input("start_pose")?;
    let route_arc: f64 = ctx.input("route_arc_m")?;
    let from_rear: f64 = ctx.input("grasp_from_rear_m")?;
    let grasp_z: f64 = ctx.input("grasp_height_m")?;
    let above_z: f64 = ctx.input("approach_height_m")?;
    let hover: f64 = ctx.input("hover_m")?;
    let margin: f64 = ctx.input("board_margin_m")?;
    let handoff = Vector2::new(start.translation.x, start.translation.y);
    let dir = unit_or(
        handoff - xy(&prev),
        unit_or(xy(&socket) - xy(&prev), Vector2::x()),
    );
    let laid = route_arc + (handoff - xy(&prev)).norm();
    let tail = (spec::cable::LENGTH_M - laid).max(0.0);
    // Along the ray from the hand-off, no farther than the board's margin.
    let mut reach = tail;
    for (p, d, size) in [
        (handoff.x, dir.x, spec::board::SIZE_X_M),
        (handoff.y, dir.y, spec::board::SIZE_Y_M),
    ] {
        if d > 1e-9 {
            reach = reach.min(((size - margin) - p) / d);
        } else if d < -1e-9 {
            reach = reach.min((margin - p) / d);
        }
    }
    let rear = handoff + dir * reach.max(0.0);
    let mut clear = start;
    clear.translation.z = clear.translation.z.max(above_z);
    ctx.output("clear", clear)?;
    let grasp = rear + dir * from_rear;
    let h = heading(dir);
    ctx.output("grasp_above", tool_down_pose(at(grasp, above_z), h))?;
    ctx.output("grasp", tool_down_pose(at(grasp, grasp_z), h))?;
    // Where the plug's parts are relative to the TCP, from the spec's plug.
    let plug_length = spec::plug::SHELL_SIZE_M[2] + spec::plug::OVERMOULD_SIZE_M[2];
    let tip_ahead = plug_length - from_rear;
    let axis_above_tcp = 0.5 * spec::plug::OVERMOULD_SIZE_M[1] - grasp_z;
    ctx.output("lift", tool_down_pose(at(grasp, above_z), h))?;
    // Turned: T's x (the plug's axis) down, T's z along -F's y, T's y along F's x.
    let f_y = planar(socket.yaw + std::f64::consts::FRAC_PI_2);
    let turned = tool_down(socket.yaw + std::f64::consts::FRAC_PI_2)
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -std::f64::consts::FRAC_PI_2);
    let top = spec::connector::HEIGHT_M;
    let tcp_xy = xy(&socket) - f_y * axis_above_tcp;
    let above = Isometry3::from_parts(
        Translation3::from(at(tcp_xy, top + hover + tip_ahead)),
        turned,
    );
    ctx.output("above", above)?;
    ctx.output("descend_m", hover + spec::connector::RECEPTACLE_DEPTH_M)?;
    Ok(())
}

pub(crate) fn register(lib: &mut NodeLibrary) {
    use PortType::{Float, Pose2D as P2, Pose3, Text, Vector3 as V3};
    let f = PortSpec::float;
    lib.add(NodeSpec::leaf(
        "GripperGrasp",
        NodeCategory::Action,
        "Closes the fingers with a force limit and succeeds when the gripper reports it holds a part (no tactile condition).",
        vec![
            f("force_n", "5.0", "Grasp force, N (clamped to the gripper's 5 to 80 N)."),
            f(
                "speed_m_per_s",
                "0.05",
                "Finger speed, m/s (capped at the gripper's limit).",
            ),
        ],
        || Box::new(GripperGrasp::default()),
    ));
    let planner =
        |lib: &mut NodeLibrary, name: &str, description: &str, ports: Vec<PortSpec>, plan: Plan| {
            lib.add(NodeSpec::leaf(
                name,
                NodeCategory::Action,
                description,
                ports,
                move || Box::new(Planner { plan }),
            ));
        };
    planner(
        lib,
        "PlanBaselineFollow",
        "Open-loop follow: the fingers round the cable at the clamp's exit and the straight slide toward the next fixture.",
        vec![
            PortSpec::input("fixture", P2, None, "The START clamp, in B."),
            PortSpec::input(
                "next_fixture",
                P2,
                None,
                "The next fixture on the route, in B.",
            ),
            f(
                "grasp_past_exit_m",
                "0.015",
                "Where the fingers go down round the cable, past the clamp's cable exit along its +x, m.",
            ),
            f(
                "grasp_height_m",
                "0.00075",
                "TCP (fingertip) height at the cable and during the slide, m.",
            ),
            f(
                "approach_height_m",
                "0.05",
                "TCP height above the grasp before descending, m.",
            ),
            f(
                "stop_short_m",
                "0.06",
                "How far before the next fixture's centre the slide ends, m.",
            ),
            PortSpec::output("grasp_above", Pose3, "TCP pose above the grasp point."),
            PortSpec::output("grasp", Pose3, "TCP pose at the grasp point."),
            PortSpec::output("target", Pose3, "TCP pose where the slide ends."),
        ],
        plan_follow,
    );
    planner(
        lib,
        "PlanBaselinePivot",
        "Open-loop pivot: down at the start, waypoints beside and past the peg, and the circle about it.",
        vec![
            PortSpec::input("fixture", P2, None, "The peg, in B."),
            PortSpec::input(
                "prev_fixture",
                P2,
                None,
                "The previous fixture on the route, in B.",
            ),
            PortSpec::input(
                "next_fixture",
                P2,
                None,
                "The next fixture on the route, in B.",
            ),
            PortSpec::input("wrap", Text, None, "ccw or cw."),
            PortSpec::input(
                "start_pose",
                Pose3,
                None,
                "TCP pose where the primitive starts, in B.",
            ),
            f(
                "before_m",
                "0.03",
                "First waypoint's distance before the peg along the incoming direction, m.",
            ),
            f(
                "past_m",
                "0.03",
                "Second waypoint's distance past the peg along the incoming direction, m.",
            ),
            f(
                "side_offset_m",
                "0.03",
                "Waypoints' distance beside the peg, on the side the cable passes, m.",
            ),
            f(
                "height_m",
                "0.00075",
                "TCP (fingertip) height at the waypoints and on the circle, m.",
            ),
            f(
                "wrap_extra_rad",
                "0.3",
                "Angle circled past the outgoing direction, rad.",
            ),
            PortSpec::output("down", Pose3, "The start pose at the waypoints' height."),
            PortSpec::output("beside", Pose3, "TCP pose beside the peg, before it."),
            PortSpec::output("past", Pose3, "TCP pose beside the peg, past it."),
            PortSpec::output("peg_center", V3, "The peg's axis, in B."),
            PortSpec::output("wrap_rad", Float, "Signed angle to circle the peg, rad."),
        ],
        plan_pivot,
    );
    planner(
        lib,
        "PlanBaselineSlot",
        "Open-loop slot: up to the hover height, above the point past the slot on its axis, down to the channel.",
        vec![
            PortSpec::input("fixture", P2, None, "The slot, in B."),
            PortSpec::input(
                "start_pose",
                Pose3,
                None,
                "TCP pose where the primitive starts, in B.",
            ),
            f(
                "hover_height_m",
                "0.035",
                "TCP height above the slot's walls, m.",
            ),
            f(
                "press_height_m",
                "0.006",
                "TCP height at the end of the descent, m.",
            ),
            f(
                "beyond_m",
                "0.03",
                "TCP's distance past the slot's far end along its axis, m.",
            ),
            f(
                "grasp_height_m",
                "0.00075",
                "TCP (fingertip) height of the grasp where the primitive starts, m.",
            ),
            PortSpec::output("reach", Pose3, "The start pose at the grasp height."),
            PortSpec::output("lift", Pose3, "The start pose raised to the hover height."),
            PortSpec::output("above", Pose3, "TCP pose above, past the slot on its axis."),
            PortSpec::output("down", Pose3, "TCP pose at the end of the descent."),
        ],
        plan_slot,
    );
    planner(
        lib,
        "PlanBaselineInsert",
        "Open-loop insertion: the plug where the cable's length along the planned route puts it, the grasp, the pose above the socket with the plug turned down.",
        vec![
            PortSpec::input("fixture", P2, None, "The socket, in B."),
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
                "TCP pose where the primitive starts (the hand-off), in B.",
            ),
            PortSpec::input(
                "route_arc_m",
                Float,
                None,
                "Planned route length from the clamp's exit to the previous fixture, m.",
            ),
            f(
                "grasp_from_rear_m",
                "0.010",
                "Grasp centre's distance from the overmould's rear face along the plug, m.",
            ),
            f(
                "grasp_height_m",
                "0.00075",
                "TCP (fingertip) height at the grasp, m.",
            ),
            f(
                "approach_height_m",
                "0.08",
                "TCP height above the grasp, and of the lift, m.",
            ),
            f(
                "hover_m",
                "0.015",
                "Height of the plug's tip above the connector's top before descending, m.",
            ),
            f(
                "board_margin_m",
                "0.03",
                "The expected plug stays this far inside the board's edges, m.",
            ),
            PortSpec::output(
                "clear",
                Pose3,
                "The start pose raised to the approach height.",
            ),
            PortSpec::output("grasp_above", Pose3, "TCP pose above the expected plug."),
            PortSpec::output(
                "grasp",
                Pose3,
                "TCP pose at the grasp across the overmould.",
            ),
            PortSpec::output("lift", Pose3, "TCP pose after lifting the plug."),
            PortSpec::output(
                "above",
                Pose3,
                "TCP pose above the socket, plug turned down.",
            ),
            PortSpec::output("descend_m", Float, "Straight descent into the socket, m."),
        ],
        plan_insert,
    );
}
