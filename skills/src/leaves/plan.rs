//! Planning leaves: the geometry of each primitive, computed from the fixture
//! poses on its ports and written to the blackboard for the motion leaves, plus
//! the deterministic re-sampling of a start point and two constants.
//!
//! Each planning leaf succeeds on its first tick. All outputs are TCP poses
//! (tool facing down, T's x along the cable) or points in the board frame B.

use cablebt_core::Pose2D;
use cablebt_core::spec;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector2, Vector3};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

use crate::error::LeafError;
use crate::geometry::{left_normal, planar, tool_down_pose, unit_or};
use crate::leaves::{Leaf, LeafCtx};
use crate::library::{NodeLibrary, NodeSpec};
use crate::ports::{PortSpec, PortType};
use crate::{NodeCategory, NodeStatus};

pub(crate) type Plan = fn(&mut LeafCtx<'_>) -> Result<(), LeafError>;

/// A leaf that computes once and succeeds.
pub struct Planner {
    pub(crate) plan: Plan,
}

impl Leaf for Planner {
    fn tick(&mut self, ctx: &mut LeafCtx<'_>) -> Result<NodeStatus, LeafError> {
        (self.plan)(ctx)?;
        Ok(NodeStatus::Success)
    }

    fn halt(&mut self, _ctx: &mut LeafCtx<'_>) {}
}

pub(crate) fn xy(p: &Pose2D) -> Vector2<f64> {
    Vector2::new(p.x, p.y)
}

pub(crate) fn at(p: Vector2<f64>, z: f64) -> Vector3<f64> {
    Vector3::new(p.x, p.y, z)
}

pub(crate) fn heading(v: Vector2<f64>) -> f64 {
    v.y.atan2(v.x)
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

fn plan_follow(ctx: &mut LeafCtx<'_>) -> Result<(), LeafError> {
    let fixture: Pose2D = ctx.input("fixture")?;
    let next: Pose2D = ctx.input("next_fixture")?;
    let offset: f64 = ctx.input("grasp_offset_m")?;
    let grasp_z: f64 = ctx.input("grasp_height_m")?;
    let above_z: f64 = ctx.input("approach_height_m")?;
    let follow_z: f64 = ctx.input("follow_height_m")?;
    let distance: f64 = ctx.input("follow_distance_m")?;
    let standoff: f64 = ctx.input("standoff_m")?;
    let along = planar(fixture.yaw);
    let grasp = xy(&fixture) + along * offset;
    let to_next = xy(&next) - grasp;
    let dir = unit_or(to_next, along);
    // Stop short of the next fixture so its own primitive has room to start.
    let reach = distance.min((to_next.norm() - standoff).max(0.0));
    let target = grasp + dir * reach;
    ctx.output(
        "grasp_above",
        tool_down_pose(at(grasp, above_z), fixture.yaw),
    )?;
    ctx.output("grasp", tool_down_pose(at(grasp, grasp_z), fixture.yaw))?;
    ctx.output("target", tool_down_pose(at(target, follow_z), heading(dir)))?;
    Ok(())
}

/// The heading (yaw of T's x in B) of a tool-down TCP pose.
fn heading_of(tcp: &Isometry3<f64>) -> f64 {
    let x = tcp.rotation * Vector3::x();
    x.y.atan2(x.x)
}

fn plan_slides(ctx: &mut LeafCtx<'_>) -> Result<(), LeafError> {
    let target: Isometry3<f64> = ctx.input("target")?;
    let step: f64 = ctx.input::<f64>("step_m")?.abs().max(1e-3);
    let tcp = ctx.tcp_in_board()?;
    let to_target = (target.translation.vector - tcp.translation.vector).xy();
    let d = to_target.norm();
    // A distance of a whole number of steps is that many slides: without the
    // tolerance, 0.08 / 0.02 rounds up to 5 and the last slide overshoots.
    let cycles = (d / step - SLIDE_COUNT_TOLERANCE).ceil().max(0.0) as i64;
    let dir = unit_or(to_target, planar(heading_of(&tcp)));
    ctx.output("cycles", cycles)?;
    ctx.output("toward", at(dir, 0.0))?;
    ctx.output("back", at(-dir, 0.0))?;
    Ok(())
}

/// Slack in the count of slides for floating-point error in distance / step.
const SLIDE_COUNT_TOLERANCE: f64 = 1e-9;

fn plan_pivot(ctx: &mut LeafCtx<'_>) -> Result<(), LeafError> {
    let peg: Pose2D = ctx.input("fixture")?;
    let prev: Pose2D = ctx.input("prev_fixture")?;
    let next: Pose2D = ctx.input("next_fixture")?;
    let start: Isometry3<f64> = ctx.input("start_pose")?;
    let s = wrap_sign(ctx)?;
    let approach: f64 = ctx.input("approach_m")?;
    let side: f64 = ctx.input("side_offset_m")?;
    let z: f64 = ctx.input("height_m")?;
    let tilt: f64 = ctx.input("tilt_rad")?;
    let sweep: f64 = ctx.input("sweep_max_rad")?;
    let extra: f64 = ctx.input("wrap_extra_rad")?;
    let d = unit_or(xy(&peg) - xy(&prev), planar(peg.yaw));
    let n = left_normal(d);
    // Pass the peg on the side that leaves it on the cable's left for CCW.
    let way = xy(&peg) + d * approach - n * (s * side);
    let waypoint = tool_down_pose(at(way, z), heading(d));
    let tilted = Isometry3::from_parts(
        waypoint.translation,
        waypoint.rotation * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), tilt),
    );
    // The turn from the incoming to the outgoing direction, taken the wrap's way.
    let out = unit_or(xy(&next) - xy(&peg), d);
    let mut turn = s * (d.x * out.y - d.y * out.x).atan2(d.dot(&out));
    if turn <= 0.0 {
        turn += 2.0 * std::f64::consts::PI;
    }
    ctx.output("waypoint", waypoint)?;
    ctx.output("tilt_pose", tilted)?;
    ctx.output(
        "sweep_center",
        Vector3::new(start.translation.x, start.translation.y, 0.0),
    )?;
    ctx.output("sweep_rad", s * sweep)?;
    ctx.output("peg_center", Vector3::new(peg.x, peg.y, 0.0))?;
    ctx.output("wrap_rad", s * (turn + extra))?;
    Ok(())
}

fn plan_slot(ctx: &mut LeafCtx<'_>) -> Result<(), LeafError> {
    let slot: Pose2D = ctx.input("fixture")?;
    let hover: f64 = ctx.input("hover_height_m")?;
    let press: f64 = ctx.input("press_height_m")?;
    let beyond: f64 = ctx.input("beyond_m")?;
    let along = planar(slot.yaw);
    // Hold the cable past the slot's far end, so lowering it lays the span
    // coming from the previous fixture into the channel from the top.
    let p = xy(&slot) + along * (spec::slot::HALF_LENGTH_M + beyond);
    ctx.output("above", tool_down_pose(at(p, hover), slot.yaw))?;
    ctx.output("down", tool_down_pose(at(p, press), slot.yaw))?;
    ctx.output("wiggle_axis", at(left_normal(along), 0.0))?;
    ctx.output("descend_m", (hover - press).max(0.0))?;
    Ok(())
}

fn plan_insert(ctx: &mut LeafCtx<'_>) -> Result<(), LeafError> {
    let socket: Pose2D = ctx.input("fixture")?;
    let pitch: f64 = ctx.input("grasp_pitch_rad")?;
    let depth: f64 = ctx.input("grasp_depth_m")?;
    let hover: f64 = ctx.input("hover_m")?;
    let margin: f64 = ctx.input("descend_margin_m")?;
    let straight_in: f64 = ctx.input("straight_in_m")?;
    let deep: f64 = ctx.input("deep_check_m")?;
    let key: f64 = ctx.input("key_check_m")?;
    let park = Vector3::new(
        ctx.input("park_x_m")?,
        ctx.input("park_y_m")?,
        ctx.input("park_z_m")?,
    );
    let (_, tip_in_tool) = crate::leaves::insert::plug_in_tool(pitch, depth);
    // Plug pointing down: with T's x down, T's y (across the fingers, the
    // plug's wide side) along the socket's x, then the grasp's pitch about T's
    // y turns the plug's axis (pitched in T) onto the vertical.
    let along = planar(socket.yaw);
    let x = -Vector3::z();
    let y = Vector3::new(along.x, along.y, 0.0);
    let base = UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_basis_unchecked(&[
        x,
        y,
        x.cross(&y),
    ]));
    let rot = base * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), pitch);
    let tip = at(xy(&socket), spec::connector::HEIGHT_M + hover);
    let above = Isometry3::from_parts(Translation3::from(tip - rot * tip_in_tool), rot);
    ctx.output("above", above)?;
    ctx.output("tip_in_tool", tip_in_tool)?;
    ctx.output("descend_m", hover + margin)?;
    ctx.output("in_depth_m", hover + straight_in)?;
    ctx.output("deep_m", hover + deep)?;
    ctx.output("key_m", hover + key)?;
    ctx.output("park", tool_down_pose(park, std::f64::consts::FRAC_PI_2))?;
    Ok(())
}

/// Draws start points near a centre: the centre first (if asked), then points
/// uniform in a disc about it, from a generator seeded by the `seed` port the
/// first time the leaf runs, so a run is the same every time.
#[derive(Default)]
pub struct SampleNearPoint {
    rng: Option<Pcg64>,
    drawn: u64,
}

impl Leaf for SampleNearPoint {
    fn tick(&mut self, ctx: &mut LeafCtx<'_>) -> Result<NodeStatus, LeafError> {
        let center: Isometry3<f64> = ctx.input("center")?;
        let radius: f64 = ctx.input::<f64>("radius_m")?.abs();
        let first_exact: bool = ctx.input("first_exact")?;
        if self.rng.is_none() {
            let seed: i64 = ctx.input("seed")?;
            self.rng = Some(Pcg64::seed_from_u64(seed as u64));
        }
        let Some(rng) = self.rng.as_mut() else {
            return Ok(NodeStatus::Failure);
        };
        let offset = if self.drawn == 0 && first_exact {
            Vector2::zeros()
        } else {
            let r = radius * rng.random::<f64>().sqrt();
            let a = 2.0 * std::f64::consts::PI * rng.random::<f64>();
            Vector2::new(r * a.cos(), r * a.sin())
        };
        self.drawn += 1;
        let sample = Isometry3::from_parts(
            Translation3::from(center.translation.vector + Vector3::new(offset.x, offset.y, 0.0)),
            center.rotation,
        );
        ctx.output("sample", sample)?;
        ctx.set_detail(format!(
            "sample {}: offset ({:.2}, {:.2}) mm",
            self.drawn,
            offset.x * 1e3,
            offset.y * 1e3
        ));
        Ok(NodeStatus::Success)
    }

    fn halt(&mut self, _ctx: &mut LeafCtx<'_>) {}
}

/// Answers a fixed status.
pub struct Constant(pub NodeStatus);

impl Leaf for Constant {
    fn tick(&mut self, _ctx: &mut LeafCtx<'_>) -> Result<NodeStatus, LeafError> {
        Ok(self.0)
    }

    fn halt(&mut self, _ctx: &mut LeafCtx<'_>) {}
}

pub(crate) fn register(lib: &mut NodeLibrary) {
    use PortType::{Bool, Float, Int, Pose2D as P2, Pose3, Text, Vector3 as V3};
    let f = |name: &str, d: &str, what: &str| PortSpec::input(name, Float, Some(d), what);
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
        "PlanSlides",
        "Plans a follow's slides: how many steps of cable lie between the TCP and a target, in the plane.",
        vec![
            PortSpec::input(
                "target",
                Pose3,
                None,
                "Where the grasp point should end up, in B.",
            ),
            f("step_m", "0.03", "Length of one slide, m."),
            PortSpec::output("cycles", Int, "Slides to make."),
            PortSpec::output(
                "toward",
                V3,
                "Unit direction from the TCP to the target in the plane, in B.",
            ),
            PortSpec::output(
                "back",
                V3,
                "The opposite direction (back along the path), in B.",
            ),
        ],
        plan_slides,
    );
    planner(
        lib,
        "PlanFollow",
        "Plans the follow primitive: the grasp at the fixture's exit and the target toward the next fixture.",
        vec![
            PortSpec::input("fixture", P2, None, "The fixture the cable leaves, in B."),
            PortSpec::input(
                "next_fixture",
                P2,
                None,
                "The next fixture on the route, in B.",
            ),
            f(
                "grasp_offset_m",
                "0.04",
                "Grasp point's distance from the fixture centre along its +x, m.",
            ),
            f("grasp_height_m", "0.0003", "TCP height at the grasp, m."),
            f(
                "approach_height_m",
                "0.05",
                "TCP height above the grasp point before descending, m.",
            ),
            f(
                "follow_height_m",
                "0.0003",
                "TCP height at the end of the follow, m.",
            ),
            f(
                "follow_distance_m",
                "0.5",
                "Longest follow toward the next fixture, m.",
            ),
            f(
                "standoff_m",
                "0.05",
                "How far short of the next fixture's centre the follow ends (its hand-off), m.",
            ),
            PortSpec::output("grasp_above", Pose3, "TCP pose above the grasp point."),
            PortSpec::output("grasp", Pose3, "TCP pose at the grasp point."),
            PortSpec::output("target", Pose3, "TCP pose where the follow ends."),
        ],
        plan_follow,
    );
    planner(
        lib,
        "PlanPivot",
        "Plans the pivot primitive: the waypoint by the peg, the tilt, the sweep about the start and the wrap about the peg.",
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
                "TCP pose where the primitive starts (the hand-off), in B.",
            ),
            f(
                "approach_m",
                "0.03",
                "Waypoint's distance past the peg along the incoming direction, m.",
            ),
            f(
                "side_offset_m",
                "0.02",
                "Waypoint's distance beside the peg, on the side the cable passes, m.",
            ),
            f("height_m", "0.03", "TCP height at the waypoint, m."),
            f(
                "tilt_rad",
                "0.3",
                "Backward tilt about the tool's y before descending, rad.",
            ),
            f(
                "sweep_max_rad",
                "0.8",
                "Largest sweep about the start before the cable must meet the peg, rad.",
            ),
            f(
                "wrap_extra_rad",
                "0.3",
                "Angle wrapped past the outgoing direction, rad.",
            ),
            PortSpec::output("waypoint", Pose3, "TCP pose by the peg."),
            PortSpec::output("tilt_pose", Pose3, "The waypoint, tilted back."),
            PortSpec::output(
                "sweep_center",
                V3,
                "Centre of the sweep (the start position), in B.",
            ),
            PortSpec::output("sweep_rad", Float, "Signed sweep angle, rad."),
            PortSpec::output("peg_center", V3, "The peg's axis, in B."),
            PortSpec::output("wrap_rad", Float, "Signed wrap angle about the peg, rad."),
        ],
        plan_pivot,
    );
    planner(
        lib,
        "PlanSlot",
        "Plans the slot primitive: the reference poses above and down past the slot along its axis, and the wiggle axis.",
        vec![
            PortSpec::input("fixture", P2, None, "The slot, in B."),
            f(
                "hover_height_m",
                "0.045",
                "TCP height above the slot before descending, m.",
            ),
            f(
                "press_height_m",
                "0.012",
                "TCP height at the end of the descent, m.",
            ),
            f(
                "beyond_m",
                "0.03",
                "Distance of the TCP past the slot's far end along its axis, m.",
            ),
            PortSpec::output("above", Pose3, "TCP pose above, aligned with the slot."),
            PortSpec::output("down", Pose3, "TCP pose at the end of the descent."),
            PortSpec::output("wiggle_axis", V3, "Horizontal axis across the slot, in B."),
            PortSpec::output("descend_m", Float, "Length of the descent, m."),
        ],
        plan_slot,
    );
    planner(
        lib,
        "PlanInsert",
        "Plans the insertion primitive: where the camera sees the board clear of the arm, and the plug pointing down above the socket.",
        vec![
            PortSpec::input("fixture", P2, None, "The socket, in B."),
            f(
                "grasp_pitch_rad",
                "0.17",
                "Pitch of the plug's grasp about T's y, rad (as LocatePlug's).",
            ),
            f(
                "grasp_depth_m",
                "0.0015",
                "Depth of the overmould's centre inside the finger tips, m (as LocatePlug's).",
            ),
            f(
                "hover_m",
                "0.02",
                "Plug tip's height above the housing's top before descending, m.",
            ),
            f(
                "descend_margin_m",
                "0.006",
                "How far below the housing's top the descent may go, m.",
            ),
            f(
                "straight_in_m",
                "0.006",
                "Depth into the receptacle that shows the plug went straight in, m.",
            ),
            f(
                "deep_check_m",
                "0.009",
                "Depth into the receptacle that counts as in, from the start point's height, m.",
            ),
            f(
                "key_check_m",
                "0.0008",
                "Depth into the receptacle, from the start point's height, of a plug stopped on the key, m.",
            ),
            f(
                "park_x_m",
                "0.30",
                "Where the TCP waits while the camera looks: x in B, m.",
            ),
            f("park_y_m", "0.01", "... y in B, m."),
            f("park_z_m", "0.25", "... z in B, m."),
            PortSpec::output(
                "above",
                Pose3,
                "TCP pose with the plug pointing down above the socket.",
            ),
            PortSpec::output("tip_in_tool", V3, "The plug's tip in T once grasped, m."),
            PortSpec::output(
                "descend_m",
                Float,
                "Longest descent looking for contact, m.",
            ),
            PortSpec::output("park", Pose3, "TCP pose while the camera looks."),
            PortSpec::output(
                "deep_m",
                Float,
                "How far below the start a TCP with the plug in deep enough is, m.",
            ),
            PortSpec::output(
                "key_m",
                Float,
                "How far below the start a TCP with the plug on the key is, m.",
            ),
            PortSpec::output(
                "in_depth_m",
                Float,
                "How far below the start a TCP with the plug straight in is, m.",
            ),
        ],
        plan_insert,
    );
    lib.add(NodeSpec::leaf("SampleNearPoint", NodeCategory::Action,
        "Draws a start point near a centre (the centre first), seeded from the blackboard so a run repeats exactly.",
        vec![
            PortSpec::input("center", Pose3, None, "The nominal start pose, in B."),
            f("radius_m", "0.003", "Radius of the disc samples are drawn from, m."),
            PortSpec::input("seed", Int, Some("0"), "Seed for the generator (read on the first draw)."),
            PortSpec::input("first_exact", Bool, Some("true"), "Whether the first draw is the centre itself."),
            PortSpec::output("sample", Pose3, "The drawn pose, in B."),
        ],
        || Box::new(SampleNearPoint::default())));
    lib.add(NodeSpec::leaf(
        "AlwaysSuccess",
        NodeCategory::Action,
        "Succeeds.",
        vec![],
        || Box::new(Constant(NodeStatus::Success)),
    ));
    lib.add(NodeSpec::leaf(
        "AlwaysFailure",
        NodeCategory::Action,
        "Fails.",
        vec![],
        || Box::new(Constant(NodeStatus::Failure)),
    ));
}
