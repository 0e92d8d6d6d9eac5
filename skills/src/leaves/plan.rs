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
    let least: f64 = ctx.input("least_reach_m")?;
    let along = planar(fixture.yaw);
    let grasp = xy(&fixture) + along * offset;
    let to_next = xy(&next) - grasp;
    let dir = unit_or(to_next, along);
    // Stop short of the next fixture so its own primitive has room to start,
    // but draw the grasp at least `least` out from the clamp: the next
    // primitive swings the held span about the clamp's exit, and a grasp
    // close to it swings the fingers into the clamp.
    let reach = distance.min((to_next.norm() - standoff).max(least.max(0.0)));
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

fn plan_retension(ctx: &mut LeafCtx<'_>) -> Result<(), LeafError> {
    let prev: Pose2D = ctx.input("prev_fixture")?;
    let tcp = ctx.tcp_in_board()?;
    let span = tcp.translation.vector.xy() - xy(&prev);
    ctx.output("away", at(unit_or(span, planar(heading_of(&tcp))), 0.0))?;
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
    let radius: f64 = ctx.input("orbit_radius_m")?;
    let z: f64 = ctx.input("orbit_height_m")?;
    let extra: f64 = ctx.input("wrap_extra_rad")?;
    let d = unit_or(xy(&peg) - xy(&prev), planar(peg.yaw));
    let n = left_normal(d);
    let here = start.translation.vector.xy();
    // Down where the hand-off left the cable, still along the way.
    let low = tool_down_pose(at(here, z), heading_of(&start));
    // Beside the peg on the side the cable passes (the peg on its left for
    // CCW), T's x along the straight cable from the previous fixture.
    let beside = xy(&peg) - n * (s * radius);
    let beside_pose = tool_down_pose(at(beside, z), heading(beside - xy(&prev)));
    let clearance: f64 = ctx.input("incoming_clearance_m")?;
    // The wrap ends past the outgoing direction, the wrap's way, but not so
    // far round that the fingers come over the incoming cable (which leaves
    // the peg toward -d): at least `clearance` from it at the orbit's radius.
    let out = unit_or(xy(&next) - xy(&peg), d);
    let mut turn = s * (d.x * out.y - d.y * out.x).atan2(d.dot(&out));
    if turn < 0.0 {
        turn += 2.0 * std::f64::consts::PI;
    }
    // The incoming cable runs tangent to the shaft, on the side it passes:
    // coming round toward it the fingers are on the far side of the axis from
    // it, past it on the near side.
    let r = crate::leaves::pivot::wrap_radius_m();
    let before = ((clearance - r) / radius).clamp(0.0, 1.0).asin();
    let past = ((clearance + r) / radius).clamp(0.0, 1.0).asin();
    let limit = std::f64::consts::PI - before;
    let end = (turn + extra).min(limit.max(turn));
    let away = planar(heading(d) + s * end);
    // Where the wrap ends once the fingers have crossed over the incoming
    // cable: past it by the same clearance, when the extra angle goes beyond
    // the low wrap's end at all.
    let hitch: bool = ctx.input("always_cross")?;
    let over_end = if hitch || turn + extra > end {
        (turn + extra).max(std::f64::consts::PI + past)
    } else {
        end
    };
    let over = planar(heading(d) + s * over_end);
    ctx.output("low_pose", low)?;
    ctx.output("beside_pose", beside_pose)?;
    ctx.output("peg_center", at(xy(&peg), 0.0))?;
    ctx.output("cable_from", at(xy(&prev), 0.0))?;
    ctx.output("away", at(away, 0.0))?;
    ctx.output("over_away", at(over, 0.0))?;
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
    let f = PortSpec::float;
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
        "PlanRetension",
        "Plans a re-tension: the direction in the plane from the fixture the held span comes from to the TCP.",
        vec![
            PortSpec::input(
                "prev_fixture",
                P2,
                None,
                "The fixture the held span comes from, in B.",
            ),
            PortSpec::output(
                "away",
                V3,
                "Unit direction from that fixture to the TCP in the plane, in B.",
            ),
        ],
        plan_retension,
    );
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
            f(
                "least_reach_m",
                "0",
                "Least follow from the grasp, whatever the standoff, m (room for the next primitive's swing about the clamp's exit).",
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
        "Plans the pivot primitive: down at the hand-off, beside the peg on the cable's side, and the wrap about the peg.",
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
                "orbit_radius_m",
                "0.035",
                "Distance of the TCP from the peg's axis beside it and while wrapping, m.",
            ),
            f(
                "orbit_height_m",
                "0.004",
                "TCP height while wrapping (the held cable under the cap), m.",
            ),
            f(
                "wrap_extra_rad",
                "0.4",
                "Angle wrapped past the outgoing direction, rad.",
            ),
            f(
                "incoming_clearance_m",
                "0.018",
                "Least distance of the TCP from the incoming cable's centreline where the wrap ends, m.",
            ),
            PortSpec::input(
                "always_cross",
                PortType::Bool,
                Some("false"),
                "Whether the wrap always goes on over the incoming cable (a hitch that holds once the far side is slack), else only when the extra angle reaches it.",
            ),
            PortSpec::output(
                "low_pose",
                Pose3,
                "The hand-off, down at the wrapping height.",
            ),
            PortSpec::output(
                "beside_pose",
                Pose3,
                "TCP pose beside the peg, T's x along the cable.",
            ),
            PortSpec::output("peg_center", V3, "The peg's axis, in B."),
            PortSpec::output(
                "cable_from",
                V3,
                "Where the held cable comes from (the previous fixture), in B.",
            ),
            PortSpec::output(
                "away",
                V3,
                "Unit direction from the peg where the low wrap ends (past the outgoing way, short of the incoming cable), in B.",
            ),
            PortSpec::output(
                "over_away",
                V3,
                "Unit direction from the peg where the wrap ends after crossing over the incoming cable, in B.",
            ),
        ],
        plan_pivot,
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
