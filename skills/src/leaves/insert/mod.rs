//! Leaves of the insertion primitive (trees/insert.xml): finding the plug on the
//! board with the overhead camera, the spiral search under force control, the
//! depth the plug reached, and turning the plug half a turn about its axis.
//!
//! The plug lies somewhere on the board at the end of its cable (the free end
//! of a 1 m cable is far beyond the fingers of any hand-off), so the primitive
//! looks for it first: [`LocatePlug`] registers the cloud on the socket's
//! housing (its top face is where the task says the socket is, so the
//! camera's calibration error cancels), picks out the silver shell and the
//! black overmould and plans a grasp across the overmould a known distance
//! behind its centre.

use cablebt_core::{Pose2D, spec};
use cablebt_hw::{ForceModeCommand, Twist, Wrench};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector2, Vector3};

use crate::error::LeafError;
use crate::geometry::tool_down_pose;
use crate::leaves::arm::max_linear_speed;
use crate::leaves::{Leaf, LeafCtx};
use crate::library::{NodeLibrary, NodeSpec};
use crate::ports::{PortSpec, PortType};
use crate::{NodeCategory, NodeStatus};

mod escape;
pub use escape::{EscapePlan, EscapeSearch, PlanEscape, cable_departure, plan_escape, plug_points};

/// A point of the cloud in B with its colour.
pub(crate) type Coloured = (Point3<f64>, [u8; 3]);

pub(crate) fn near_colour(c: [u8; 3], want: [u8; 3], tol: i32) -> bool {
    c.iter()
        .zip(want.iter())
        .all(|(&a, &b)| (i32::from(a) - i32::from(b)).abs() <= tol)
}

fn centroid(points: &[Point3<f64>]) -> Option<Point3<f64>> {
    if points.is_empty() {
        return None;
    }
    let sum = points.iter().fold(Vector3::zeros(), |s, p| s + p.coords);
    Some(Point3::from(sum / points.len() as f64))
}

/// The densest cluster of `points` in the plane: the point with the most
/// neighbours within `radius_m`, and the centroid of those neighbours.
fn densest(points: &[Point3<f64>], radius_m: f64) -> Option<(Point3<f64>, usize)> {
    let r2 = radius_m * radius_m;
    let near = |p: &Point3<f64>| {
        points
            .iter()
            .filter(|q| (q.xy() - p.xy()).norm_squared() <= r2)
            .copied()
            .collect::<Vec<_>>()
    };
    let best = points.iter().max_by_key(|p| near(p).len())?;
    let cluster = near(best);
    centroid(&cluster).map(|c| (c, cluster.len()))
}

/// Colour tolerance of the fixture, shell and overmould colours, per channel.
pub(crate) const COLOUR_TOLERANCE: i32 = 12;
/// Radius of the shell's cluster, m (the shell's top is 12 x 12 mm).
const SHELL_CLUSTER_M: f64 = 0.008;
/// Fewest shell points for a plug to count as seen.
const MIN_SHELL_POINTS: usize = 6;
/// Fewest overmould points.
const MIN_OVERMOULD_POINTS: usize = 6;

/// The plug as the camera sees it, in B: the overmould's centre and the unit
/// direction of the plug's axis (toward the shell's tip), in the plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeenPlug {
    /// The overmould's centre in the plane, m.
    pub overmould_centre: Vector2<f64>,
    /// The plug's axis, overmould to shell, unit.
    pub axis: Vector2<f64>,
    /// Points on the shell and the overmould.
    pub points: (usize, usize),
    /// The registration's shift of the cloud, m, and the housing's points.
    pub shift: (Vector2<f64>, usize),
}

/// A cloud from the overhead camera, its points in B by the camera's
/// calibrated mount (not yet registered on a fixture), with their colours.
pub(crate) fn capture_in_board(ctx: &mut LeafCtx<'_>) -> Result<Vec<Coloured>, LeafError> {
    let cloud = ctx.rig.camera.capture()?;
    Ok(cloud
        .points_in_camera_m
        .iter()
        .zip(cloud.colours.iter())
        .map(|(p, c)| (cloud.board_from_camera * p.cast::<f64>(), *c))
        .collect())
}

/// The shift that moves the cloud's socket housing onto `socket` (the task's
/// pose; the housing's top face is where the task says the socket is, so the
/// camera's calibration error cancels), and the housing's points.
pub fn housing_shift(cloud: &[Coloured], socket: &Pose2D) -> Result<(Vector3<f64>, usize), String> {
    use spec::connector::HEIGHT_M;
    let top: Vec<Point3<f64>> = cloud
        .iter()
        .filter(|(p, c)| {
            near_colour(*c, spec::connector::COLOUR, COLOUR_TOLERANCE)
                && (p.z - HEIGHT_M).abs() < 0.006
        })
        .map(|(p, _)| *p)
        .collect();
    // The densest point lies off the centre (the opening has no top face), so
    // the centroid is taken over everything within the housing's reach of it.
    let [hx, hy] = spec::connector::HALF_EXTENTS_M;
    let seed = densest(&top, hy)
        .map(|(c, _)| c)
        .ok_or("the socket's housing is not in the cloud")?;
    let reach = 1.5 * (hx * hx + hy * hy).sqrt();
    let ring: Vec<Point3<f64>> = top
        .iter()
        .filter(|p| (p.xy() - seed.xy()).norm() <= reach)
        .copied()
        .collect();
    let housing = centroid(&ring).ok_or("the socket's housing is not in the cloud")?;
    let shift = Vector3::new(socket.x - housing.x, socket.y - housing.y, 0.0);
    Ok((shift, ring.len()))
}

/// Finds the plug in a cloud given in B, registered on the socket's housing:
/// the housing's top face's centroid is moved to `socket` (the task's pose).
pub fn find_plug(cloud: &[Coloured], socket: &Pose2D) -> Result<SeenPlug, String> {
    let (shift, housing_points) = housing_shift(cloud, socket)?;
    tracing::debug!(
        dx_mm = shift.x * 1e3,
        dy_mm = shift.y * 1e3,
        "plug search: registration on the housing"
    );
    let low = |p: &Point3<f64>| p.z > 0.0015 && p.z < 0.014;
    let shell: Vec<Point3<f64>> = cloud
        .iter()
        .filter(|(p, c)| low(p) && near_colour(*c, spec::plug::SHELL_COLOUR, COLOUR_TOLERANCE))
        .map(|(p, _)| p + shift)
        .collect();
    let (shell_at, n_shell) =
        densest(&shell, SHELL_CLUSTER_M).ok_or("no shell-coloured points near the board")?;
    if n_shell < MIN_SHELL_POINTS {
        return Err(format!("only {n_shell} shell points"));
    }
    let [_, oy, ol] = spec::plug::OVERMOULD_SIZE_M;
    let sl = spec::plug::SHELL_SIZE_M[2];
    let plug_reach = sl + ol;
    let overmould: Vec<Point3<f64>> = cloud
        .iter()
        .map(|(p, c)| (p + shift, *c))
        .filter(|(p, c)| {
            p.z > 0.5 * oy
                && p.z < 0.014
                && (p.xy() - shell_at.xy()).norm() < plug_reach
                && near_colour(*c, spec::plug::OVERMOULD_COLOUR, COLOUR_TOLERANCE)
        })
        .map(|(p, _)| p)
        .collect();
    if overmould.len() < MIN_OVERMOULD_POINTS {
        return Err(format!(
            "only {} overmould points by the shell",
            overmould.len()
        ));
    }
    let om = centroid(&overmould).ok_or("no overmould")?;
    let axis = (shell_at.xy() - om.xy())
        .try_normalize(1e-6)
        .ok_or("shell and overmould coincide")?;
    // Shell and overmould centres are 16 mm apart along the axis: average the
    // overmould's own centroid with the one the shell implies.
    let gap = 0.5 * (sl + ol);
    let centre = 0.5 * (om.xy().coords + (shell_at.xy().coords - axis * gap));
    Ok(SeenPlug {
        overmould_centre: centre,
        axis,
        points: (n_shell, overmould.len()),
        shift: (shift.xy(), housing_points),
    })
}

/// The TCP orientation of the plug's grasp: tool down with T's x along the
/// plug (toward its tip, `yaw_rad` in B), pitched by `pitch_rad` about T's y
/// (the approach leaning toward the tip). Held so, the plug's axis lies in T
/// at `pitch_rad` from T's x toward T's z: turned to point down, the tool's
/// z is that much off the horizontal and the wrist rises away from the board.
pub fn plug_grasp_rotation(yaw_rad: f64, pitch_rad: f64) -> UnitQuaternion<f64> {
    tool_down_pose(Vector3::zeros(), yaw_rad).rotation
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), pitch_rad)
}

/// The grasp across the overmould whose centre lies at `centre` (on the
/// board, its axis half its height up): the overmould's centre `depth_m`
/// inside the finger tips along T's z.
pub fn plug_grasp(
    centre: Vector2<f64>,
    yaw_rad: f64,
    pitch_rad: f64,
    depth_m: f64,
) -> Isometry3<f64> {
    let rot = plug_grasp_rotation(yaw_rad, pitch_rad);
    let c = Vector3::new(centre.x, centre.y, 0.5 * spec::plug::OVERMOULD_SIZE_M[1]);
    Isometry3::from_parts(Translation3::from(c + rot * Vector3::z() * depth_m), rot)
}

/// The plug's axis (unit, toward the tip) and tip in T once grasped by
/// [`plug_grasp`].
pub fn plug_in_tool(pitch_rad: f64, depth_m: f64) -> (Vector3<f64>, Vector3<f64>) {
    let axis = Vector3::new(pitch_rad.cos(), 0.0, pitch_rad.sin());
    let reach = 0.5 * spec::plug::OVERMOULD_SIZE_M[2] + spec::plug::SHELL_SIZE_M[2];
    (axis, Vector3::new(0.0, 0.0, -depth_m) + axis * reach)
}

/// Captures a cloud, finds the plug and plans the grasp across its overmould.
#[derive(Default)]
pub struct LocatePlug;

impl Leaf for LocatePlug {
    fn tick(&mut self, ctx: &mut LeafCtx<'_>) -> Result<NodeStatus, LeafError> {
        let socket: Pose2D = ctx.input("fixture")?;
        let pitch: f64 = ctx.input("grasp_pitch_rad")?;
        let depth: f64 = ctx.input("grasp_depth_m")?;
        let above_z: f64 = ctx.input("approach_height_m")?;
        let back: f64 = ctx.input("grasp_back_m")?;
        let pts = capture_in_board(ctx)?;
        let seen = match find_plug(&pts, &socket) {
            Ok(s) => s,
            Err(why) => {
                ctx.set_detail(format!("plug not found: {why}"));
                return Ok(NodeStatus::Failure);
            }
        };
        let yaw = seen.axis.y.atan2(seen.axis.x);
        // Behind the overmould's centre by `back`: the plug's tip that much
        // further below the fingers, so they stay off the housing's top with
        // the shell all the way in.
        let grasp = plug_grasp(seen.overmould_centre - seen.axis * back, yaw, pitch, depth);
        let mut above = grasp;
        above.translation.z = above_z;
        ctx.output("grasp", grasp)?;
        ctx.output("above", above)?;
        ctx.set_detail(format!(
            "plug at ({:.1}, {:.1}) mm heading {:.0} deg ({} shell, {} overmould points; cloud shifted ({:.1}, {:.1}) mm by {} housing points)",
            seen.overmould_centre.x * 1e3,
            seen.overmould_centre.y * 1e3,
            yaw.to_degrees(),
            seen.points.0,
            seen.points.1,
            seen.shift.0.x * 1e3,
            seen.shift.0.y * 1e3,
            seen.shift.1
        ));
        Ok(NodeStatus::Success)
    }

    fn halt(&mut self, _ctx: &mut LeafCtx<'_>) {}
}

/// Force-controlled search: compliant along B's z pressing down with
/// `force_n`, the position axes on an Archimedean spiral about the start
/// (`pitch_m` between turns, out to `max_radius_m`, then round that circle) at
/// a steady speed; the orientation held. Succeeds after `duration_s`. With
/// `compliant_xy` the position axes are compliant too, with no force (the tool
/// gives way sideways, as a held plug settling between the receptacle's walls).
#[derive(Default)]
pub struct SpiralForceSearch {
    run: Option<SpiralRun>,
}

struct SpiralRun {
    t_s: f64,
    start: Isometry3<f64>,
    /// Spiral angle, rad.
    theta: f64,
    pitch_m: f64,
    max_radius_m: f64,
    speed_m_per_s: f64,
    duration_s: f64,
}

impl SpiralForceSearch {
    fn step(&mut self, ctx: &mut LeafCtx<'_>) -> Result<NodeStatus, LeafError> {
        if self.run.is_none() {
            let start = ctx.motion_start()?;
            let force: f64 = ctx.input("force_n")?;
            let pitch_m: f64 = ctx.input::<f64>("pitch_m")?.abs();
            let max_radius_m: f64 = ctx.input::<f64>("max_radius_m")?.abs();
            let v: f64 = ctx.input::<f64>("speed_m_per_s")?.abs();
            let compliant: f64 = ctx.input::<f64>("compliant_speed_m_per_s")?.abs();
            let duration_s: f64 = ctx.input("duration_s")?;
            let lateral: bool = ctx.input("compliant_xy")?;
            let compliant = compliant.min(max_linear_speed());
            let task_frame_in_base = cablebt_core::frames::base_from_board()
                * Isometry3::from_parts(start.translation, UnitQuaternion::identity());
            ctx.set_force_mode(&ForceModeCommand {
                task_frame_in_base,
                selection: [lateral, lateral, true, false, false, false],
                wrench_in_task: Wrench {
                    force_n: Vector3::new(0.0, 0.0, -force),
                    torque_nm: Vector3::zeros(),
                },
                compliant_speed_limit: Twist {
                    linear_m_per_s: if lateral {
                        Vector3::repeat(compliant)
                    } else {
                        Vector3::new(0.0, 0.0, compliant)
                    },
                    angular_rad_per_s: Vector3::zeros(),
                },
            })?;
            self.run = Some(SpiralRun {
                t_s: 0.0,
                start,
                theta: 0.0,
                pitch_m,
                max_radius_m,
                speed_m_per_s: v.min(0.5 * max_linear_speed()),
                duration_s,
            });
        }
        let Some(r) = self.run.as_mut() else {
            return Ok(NodeStatus::Failure);
        };
        let dt = ctx.dt_s.max(0.0);
        r.t_s += dt;
        if r.t_s > r.duration_s {
            self.run = None;
            ctx.end_force_mode()?;
            return Ok(NodeStatus::Success);
        }
        let b = r.pitch_m / (2.0 * std::f64::consts::PI);
        let radius = (b * r.theta).min(r.max_radius_m);
        // Arc length per radian of the spiral (at least a small floor near its
        // centre, so the first step is finite), and at most the angular limit.
        let ds_dtheta = (radius * radius + b * b).sqrt().max(1e-4);
        let dtheta = r.speed_m_per_s * dt / ds_dtheta;
        if r.max_radius_m > 0.0 {
            r.theta += dtheta;
        }
        let offset = Vector3::new(radius * r.theta.cos(), radius * r.theta.sin(), 0.0);
        let target = Isometry3::from_parts(
            Translation3::from(r.start.translation.vector + offset),
            r.start.rotation,
        );
        ctx.stream_tcp_in_board(&target)?;
        ctx.set_detail(format!("spiral radius {:.2} mm", radius * 1e3));
        Ok(NodeStatus::Running)
    }
}

impl Leaf for SpiralForceSearch {
    fn tick(&mut self, ctx: &mut LeafCtx<'_>) -> Result<NodeStatus, LeafError> {
        let out = self.step(ctx);
        if out.is_err() && self.run.take().is_some() {
            let _ = ctx.end_force_mode();
            ctx.stop_arm();
        }
        out
    }

    fn halt(&mut self, ctx: &mut LeafCtx<'_>) {
        if self.run.take().is_some()
            && let Err(e) = ctx.end_force_mode()
        {
            tracing::warn!(node = ctx.node_id, error = %e, "end_force_mode failed during halt");
        }
        ctx.stop_arm();
    }
}

/// Succeeds while the TCP is at least `depth_m` below a reference pose.
#[derive(Default)]
pub struct DepthReached;

impl Leaf for DepthReached {
    fn tick(&mut self, ctx: &mut LeafCtx<'_>) -> Result<NodeStatus, LeafError> {
        let reference: Isometry3<f64> = ctx.input("reference")?;
        let depth: f64 = ctx.input("depth_m")?;
        let below = reference.translation.z - ctx.tcp_in_board()?.translation.z;
        ctx.set_detail(format!(
            "{:.2} mm below the reference vs {:.2} mm",
            below * 1e3,
            depth * 1e3
        ));
        Ok(if below >= depth {
            NodeStatus::Success
        } else {
            NodeStatus::Failure
        })
    }

    fn halt(&mut self, _ctx: &mut LeafCtx<'_>) {}
}

/// Writes `pose` turned half a turn about the vertical through a point given
/// in its own frame (the plug's tip): the keyed plug the other way round.
#[derive(Default)]
pub struct TurnHalfAbout;

impl Leaf for TurnHalfAbout {
    fn tick(&mut self, ctx: &mut LeafCtx<'_>) -> Result<NodeStatus, LeafError> {
        let pose: Isometry3<f64> = ctx.input("pose")?;
        let pivot: Vector3<f64> = ctx.input("pivot_in_tool")?;
        let p = pose * Point3::from(pivot);
        let turn =
            Isometry3::from_parts(
                Translation3::from(p.coords),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI),
            ) * Isometry3::from_parts(Translation3::from(-p.coords), UnitQuaternion::identity());
        ctx.output("turned", turn * pose)?;
        Ok(NodeStatus::Success)
    }

    fn halt(&mut self, _ctx: &mut LeafCtx<'_>) {}
}

/// Writes the measured TCP pose moved by an offset given in the tool frame T
/// (the fingers backed off a released plug along their own length, say).
#[derive(Default)]
pub struct ToolOffsetPose;

impl Leaf for ToolOffsetPose {
    fn tick(&mut self, ctx: &mut LeafCtx<'_>) -> Result<NodeStatus, LeafError> {
        let offset: Vector3<f64> = ctx.input("offset_in_tool")?;
        let tcp = ctx.tcp_in_board()?;
        let moved = Isometry3::from_parts(
            Translation3::from(tcp.translation.vector + tcp.rotation * offset),
            tcp.rotation,
        );
        ctx.output("pose", moved)?;
        Ok(NodeStatus::Success)
    }

    fn halt(&mut self, _ctx: &mut LeafCtx<'_>) {}
}

pub(crate) fn register(lib: &mut NodeLibrary) {
    escape::register(lib);
    use PortType::{Pose2D as P2, Pose3, Vector3 as V3};
    let f = PortSpec::float;
    lib.add(NodeSpec::leaf(
        "LocatePlug",
        NodeCategory::Action,
        "Finds the plug with the overhead camera (registered on the socket's housing) and plans a grasp across its overmould.",
        vec![
            PortSpec::input("fixture", P2, None, "The socket, in B (the cloud is registered on its housing)."),
            f("grasp_pitch_rad", "0.17", "Pitch of the grasp about T's y (the approach leaning toward the plug's tip), rad."),
            f("grasp_depth_m", "0.0015", "Depth of the overmould's centre inside the finger tips, m."),
            f("approach_height_m", "0.05", "TCP height above the grasp before descending, m."),
            f("grasp_back_m", "0", "How far behind the overmould's centre, along the plug, the fingers grasp it, m."),
            PortSpec::output("grasp", Pose3, "TCP pose of the grasp across the overmould."),
            PortSpec::output("above", Pose3, "TCP pose above the grasp."),
        ],
        || Box::new(LocatePlug),
    ));
    lib.add(NodeSpec::leaf(
        "SpiralForceSearch",
        NodeCategory::Action,
        "Presses down along B's z with a force while the position axes follow an Archimedean spiral about the start.",
        vec![
            f("force_n", "2.0", "Force the tool exerts downward, N."),
            f("pitch_m", "0.0005", "Distance between the spiral's turns, m."),
            f("max_radius_m", "0.003", "Radius the spiral stops growing at, m (0: press in place)."),
            f("speed_m_per_s", "0.004", "Speed along the spiral, m/s."),
            f("compliant_speed_m_per_s", "0.01", "Speed limit along the compliant axis, m/s."),
            f("duration_s", "10.0", "How long to search before succeeding, s."),
            PortSpec::input("compliant_xy", PortType::Bool, Some("false"), "Whether B's x and y are compliant with no force as well (the spiral then only moves the targets)."),
        ],
        || Box::new(SpiralForceSearch::default()),
    ));
    lib.add(NodeSpec::leaf(
        "DepthReached",
        NodeCategory::Condition,
        "Succeeds while the measured TCP is at least a depth below a reference pose.",
        vec![
            PortSpec::input("reference", Pose3, None, "The reference pose, in B."),
            f("depth_m", "0.001", "Depth below the reference, m."),
        ],
        || Box::new(DepthReached),
    ));
    lib.add(NodeSpec::leaf(
        "ToolOffsetPose",
        NodeCategory::Action,
        "Writes the measured TCP pose moved by an offset given in the tool frame.",
        vec![
            PortSpec::input("offset_in_tool", V3, None, "The offset, in T, m."),
            PortSpec::output("pose", Pose3, "The moved pose, in B."),
        ],
        || Box::new(ToolOffsetPose),
    ));
    lib.add(NodeSpec::leaf(
        "TurnHalfAbout",
        NodeCategory::Action,
        "Turns a pose half a turn about the vertical through a point given in the pose's own frame.",
        vec![
            PortSpec::input("pose", Pose3, None, "The pose, in B."),
            PortSpec::input("pivot_in_tool", V3, None, "The point turned about, in the pose's frame, m."),
            PortSpec::output("turned", Pose3, "The turned pose, in B."),
        ],
        || Box::new(TurnHalfAbout),
    ));
}
