//! Leaving the inserted plug without dragging its cable.
//!
//! The cable leaves the plug's overmould straight up and arcs over toward
//! wherever it lies on the board, which the task does not say (it is where the
//! cable happened to lie when the plug was picked up); the rest of the cable,
//! from the clamp, may also run beside the housing at the fingers' height.
//! Lifted straight up off the released plug, a finger or the gripper's body
//! under that arc catches the cable and carries it up or drags the plug back
//! out (measured on the simulated cell: bench insert row, seed 1, the arc
//! 19 mm over a finger's root carried up 130 mm; seed 2, the fingers opened
//! 100 mm wide pushed the clamp side of the cable aside and the lift dragged it
//! round a finger's tip, the plug 8 mm back out).
//!
//! So once the fingers have opened a little, the overhead camera looks at the
//! cable (registered on the housing as the plug search is) and
//! [`plan_escape`] picks the shortest way out: a move back along the fingers
//! (their tips off the plug), then one across them, then the lift, such that
//! no finger, the body or the wrist passes within a margin of a seen cable
//! point or of the plug (whose place is known: in the socket) on the way.

use cablebt_core::{Pose2D, spec};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector2, Vector3};

use super::{COLOUR_TOLERANCE, Coloured, capture_in_board, housing_shift, near_colour};
use crate::error::LeafError;
use crate::leaves::{Leaf, LeafCtx};
use crate::library::{NodeLibrary, NodeSpec};
use crate::ports::{PortSpec, PortType};
use crate::{NodeCategory, NodeStatus};

/// The mean horizontal direction from `socket` of the cable-coloured points of
/// `cloud` (in B, already registered) higher than `min_height_m` and between
/// `near_m` and `reach_m` from it, with their count.
pub fn cable_departure(
    cloud: &[Coloured],
    socket: Vector2<f64>,
    min_height_m: f64,
    near_m: f64,
    reach_m: f64,
) -> (Option<Vector2<f64>>, usize) {
    let mut sum = Vector2::zeros();
    let mut n = 0;
    for (p, c) in cloud {
        let d = p.xy().coords - socket;
        let r = d.norm();
        if p.z > min_height_m
            && r > near_m
            && r < reach_m
            && near_colour(*c, spec::cable::COLOUR, COLOUR_TOLERANCE)
        {
            sum += d / r;
            n += 1;
        }
    }
    (sum.try_normalize(1e-9), n)
}

/// How [`plan_escape`] searches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EscapeSearch {
    /// Opening between the fingers now, m.
    pub width_m: f64,
    /// The widest opening tried (also half way to it, and none wider), m.
    pub max_width_m: f64,
    /// The longest move back along the fingers (tried at a quarter, a half
    /// and the whole of it, and none), m.
    pub retract_m: f64,
    /// Step of the moves across the fingers, m ...
    pub side_step_m: f64,
    /// ... out to this far either way, m.
    pub side_max_m: f64,
    /// Clearance kept between a finger and a cable point, m.
    pub margin_m: f64,
    /// Clearance kept between a finger and the plug, m.
    pub plug_margin_m: f64,
    /// How high the lift is checked, m.
    pub lift_m: f64,
}

/// The way out [`plan_escape`] chose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EscapePlan {
    /// Opening the fingers first widen to, m.
    pub width_m: f64,
    /// TCP pose after the move back along the fingers, in B.
    pub back: Isometry3<f64>,
    /// TCP pose after the move across them, in B (the lift starts here).
    pub aside: Isometry3<f64>,
    /// Obstacle points the path still passes near (0: clear).
    pub hits: usize,
    /// Candidates tried.
    pub tried: usize,
}

/// The two finger boxes in T at an opening, as (centre, half extents). Only
/// the fingers are checked: on the simulated cell the cable meets the
/// fingers alone (the gripper's body and wrist touch only rigid parts), and
/// the body starts 50 mm behind the tips.
fn finger_boxes(width_m: f64) -> [(Vector3<f64>, Vector3<f64>); 2] {
    let [fx, fy, fz] = spec::gripper_geometry::FINGER_SIZE_M;
    let half = Vector3::new(0.5 * fx, 0.5 * fy, 0.5 * fz);
    let y = 0.5 * width_m + 0.5 * fy;
    [
        (Vector3::new(0.0, y, -0.5 * fz), half),
        (Vector3::new(0.0, -y, -0.5 * fz), half),
    ]
}

/// Points filling the inserted plug's overmould and the shell's stub above
/// the housing's top, in B, on a grid of about `step_m`: the socket at
/// `socket`, the plug `depth_m` down the receptacle.
pub fn plug_points(socket: &Pose2D, depth_m: f64, step_m: f64) -> Vec<Point3<f64>> {
    let [sx, sy, sl] = spec::plug::SHELL_SIZE_M;
    let [ox, oy, ol] = spec::plug::OVERMOULD_SIZE_M;
    let bottom = spec::connector::HEIGHT_M + (sl - depth_m).max(0.0);
    let rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), socket.yaw);
    let mut out = Vec::new();
    let mut fill = |half: Vector2<f64>, z0: f64, z1: f64| {
        let n = |h: f64| ((2.0 * h / step_m).ceil() as i32).max(1);
        let (nx, ny, nz) = (n(half.x), n(half.y), n(0.5 * (z1 - z0)));
        for i in 0..=nx {
            for j in 0..=ny {
                for k in 0..=nz {
                    let local = Vector3::new(
                        -half.x + 2.0 * half.x * f64::from(i) / f64::from(nx),
                        -half.y + 2.0 * half.y * f64::from(j) / f64::from(ny),
                        z0 + (z1 - z0) * f64::from(k) / f64::from(nz),
                    );
                    let w = rot * Vector3::new(local.x, local.y, 0.0);
                    out.push(Point3::new(socket.x + w.x, socket.y + w.y, local.z));
                }
            }
        }
    };
    fill(
        Vector2::new(0.5 * sx, 0.5 * sy),
        spec::connector::HEIGHT_M,
        bottom,
    );
    fill(Vector2::new(0.5 * ox, 0.5 * oy), bottom, bottom + ol);
    out
}

/// Where the cable may run unseen: the camera sees nothing of it near the
/// plug when the arm hides it, and the arm hides what lies behind the
/// gripper. Points on a fan of arcs from the top of the plug at `top` (in B)
/// back along the fingers (`back`, horizontal unit) within `half_angle_rad`
/// either way, rising `rise` per metre out to `reach_m`.
pub fn hidden_arc_points(
    top: Point3<f64>,
    back: Vector2<f64>,
    half_angle_rad: f64,
    reach_m: f64,
) -> Vec<Point3<f64>> {
    let mut out = Vec::new();
    let n_angle = 6;
    for i in -n_angle..=n_angle {
        let a = half_angle_rad * f64::from(i) / f64::from(n_angle);
        let (c, s) = (a.cos(), a.sin());
        let dir = Vector2::new(c * back.x - s * back.y, s * back.x + c * back.y);
        let mut d = 0.004;
        while d <= reach_m {
            // Up off the plug, then level (seen on the simulated cell: about
            // 30 mm up over the first 50 mm back).
            let rise = 0.6 * d.min(0.05);
            let p = top.xy().coords + dir * d;
            out.push(Point3::new(p.x, p.y, top.z + rise));
            d += 0.004;
        }
    }
    out
}

/// Obstacle points of `points` (in B, each with its clearance) a finger
/// comes within that clearance of at any (pose, opening) of `path`.
fn path_hits(points: &[(Point3<f64>, f64)], path: &[(Isometry3<f64>, f64)]) -> usize {
    let boxes: Vec<_> = path.iter().map(|(_, w)| finger_boxes(*w)).collect();
    points
        .iter()
        .filter(|(p, m)| {
            path.iter().zip(&boxes).any(|((pose, _), fingers)| {
                let q = pose.inverse_transform_point(p).coords;
                fingers.iter().any(|(c, h)| {
                    let d = (q - c).abs() - h;
                    d.x < *m && d.y < *m && d.z < *m
                })
            })
        })
        .count()
}

/// Poses along a straight move from `from` by `by` (in B), every `step_m` at
/// most, not `from` itself, at the opening `width_m`.
fn along_line(
    from: &Isometry3<f64>,
    by: Vector3<f64>,
    step_m: f64,
    width_m: f64,
) -> Vec<(Isometry3<f64>, f64)> {
    let n = ((by.norm() / step_m).ceil() as usize).max(1);
    (1..=n)
        .map(|k| {
            let t = by * (k as f64 / n as f64);
            (
                Isometry3::from_parts(
                    Translation3::from(from.translation.vector + t),
                    from.rotation,
                ),
                width_m,
            )
        })
        .collect()
}

/// The shortest way out from `tcp` (in B) for the fingers: widen the opening
/// (or not), a move back along their length, then one across it (both
/// horizontal), then the lift, that keeps the fingers `margin_m` off every
/// point of `cable` and `plug_margin_m` off every point of `plug` (both in B).
/// Of the candidates with the fewest such points, the shortest (the widening
/// counted at half its length).
pub fn plan_escape(
    tcp: &Isometry3<f64>,
    cable: &[Point3<f64>],
    plug: &[Point3<f64>],
    search: &EscapeSearch,
) -> EscapePlan {
    let z = tcp.rotation * Vector3::z();
    let along = z.xy().try_normalize(1e-9).unwrap_or_else(Vector2::x);
    let back = -Vector3::new(along.x, along.y, 0.0);
    let side = Vector3::new(-along.y, along.x, 0.0);
    let points: Vec<(Point3<f64>, f64)> = cable
        .iter()
        .map(|p| (*p, search.margin_m))
        .chain(plug.iter().map(|p| (*p, search.plug_margin_m)))
        .collect();
    let step = 0.002;
    let n_side = if search.side_step_m > 0.0 {
        (search.side_max_m / search.side_step_m).floor() as i32
    } else {
        0
    };
    let mut sides = vec![0.0];
    for k in 1..=n_side {
        let s = f64::from(k) * search.side_step_m;
        sides.extend([s, -s]);
    }
    let w0 = search.width_m;
    let w1 = search.max_width_m.max(w0);
    let mut widths = vec![w0];
    if w1 > w0 + 1e-6 {
        widths.extend([0.5 * (w0 + w1), w1]);
    }
    let mut best: Option<(usize, f64, EscapePlan)> = None;
    let mut tried = 0;
    for &w in &widths {
        let n_open = ((w - w0) / step).ceil().max(0.0) as usize;
        let opening: Vec<(Isometry3<f64>, f64)> = (1..=n_open)
            .map(|k| (*tcp, w0 + (w - w0) * k as f64 / n_open as f64))
            .collect();
        let h0 = path_hits(&points, &opening);
        for frac in [0.0, 0.25, 0.5, 1.0] {
            let r = frac * search.retract_m;
            let back_pose = Isometry3::from_parts(
                Translation3::from(tcp.translation.vector + back * r),
                tcp.rotation,
            );
            let mut leg1 = opening.clone();
            if r > 0.0 {
                leg1.extend(along_line(tcp, back * r, step, w));
            }
            let h1 = if r > 0.0 {
                path_hits(&points, &leg1)
            } else {
                h0
            };
            for &s in &sides {
                tried += 1;
                let aside = Isometry3::from_parts(
                    Translation3::from(back_pose.translation.vector + side * s),
                    tcp.rotation,
                );
                let mut path = leg1.clone();
                if s != 0.0 {
                    path.extend(along_line(&back_pose, side * s, step, w));
                }
                path.extend(along_line(
                    &aside,
                    Vector3::z() * search.lift_m,
                    2.0 * step,
                    w,
                ));
                let hits = path_hits(&points, &path).max(h1);
                let length = r + s.abs() + 0.5 * (w - w0);
                if best
                    .as_ref()
                    .is_none_or(|(h, l, _)| hits < *h || (hits == *h && length < *l - 1e-9))
                {
                    best = Some((
                        hits,
                        length,
                        EscapePlan {
                            width_m: w,
                            back: back_pose,
                            aside,
                            hits,
                            tried: 0,
                        },
                    ));
                }
            }
        }
    }
    let mut plan = best.map_or(
        EscapePlan {
            width_m: w0,
            back: *tcp,
            aside: *tcp,
            hits: 0,
            tried: 0,
        },
        |(_, _, p)| p,
    );
    plan.tried = tried;
    plan
}

/// Captures a cloud, finds the cable about the inserted plug and writes the
/// poses of [`plan_escape`]'s way out for the opened fingers.
#[derive(Default)]
pub struct PlanEscape;

impl Leaf for PlanEscape {
    fn tick(&mut self, ctx: &mut LeafCtx<'_>) -> Result<NodeStatus, LeafError> {
        let socket: Pose2D = ctx.input("fixture")?;
        let search = EscapeSearch {
            width_m: ctx.rig.gripper.state()?.width_m,
            max_width_m: ctx.input("max_width_m")?,
            retract_m: ctx.input("retract_m")?,
            side_step_m: ctx.input("side_step_m")?,
            side_max_m: ctx.input("side_max_m")?,
            margin_m: ctx.input("margin_m")?,
            plug_margin_m: ctx.input("plug_margin_m")?,
            lift_m: ctx.input("lift_check_m")?,
        };
        let min_height: f64 = ctx.input("min_height_m")?;
        let reach: f64 = ctx.input("reach_m")?;
        let depth: f64 = ctx.input("plug_depth_m")?;
        let near: f64 = ctx.input("near_m")?;
        let min_near: i64 = ctx.input("min_points")?;
        let fan: f64 = ctx.input("hidden_fan_rad")?;
        let tcp = ctx.tcp_in_board()?;
        let mut pts = capture_in_board(ctx)?;
        // Registered on the housing when it is in view (the calibration error
        // is a few mm).
        let shift = housing_shift(&pts, &socket).map_or(Vector3::zeros(), |(s, _)| s);
        for (p, _) in &mut pts {
            *p += shift;
        }
        let centre = Vector2::new(socket.x, socket.y);
        let mut cable: Vec<Point3<f64>> = pts
            .iter()
            .filter(|(p, c)| {
                p.z > min_height
                    && (p.xy().coords - centre).norm() < reach
                    && near_colour(*c, spec::cable::COLOUR, COLOUR_TOLERANCE)
            })
            .map(|(p, _)| *p)
            .collect();
        let seen = cable.len();
        // The cable off the plug's top: seen near it, or hidden by the arm
        // behind the gripper.
        let plug_top = spec::connector::HEIGHT_M
            + (spec::plug::SHELL_SIZE_M[2] - depth).max(0.0)
            + spec::plug::OVERMOULD_SIZE_M[2];
        let near_plug = cable
            .iter()
            .filter(|p| (p.xy().coords - centre).norm() < near && p.z > plug_top - 0.005)
            .count();
        let z = tcp.rotation * Vector3::z();
        let along = z.xy().try_normalize(1e-9).unwrap_or_else(Vector2::x);
        let hidden = (near_plug as i64) < min_near.max(1);
        if hidden {
            cable.extend(hidden_arc_points(
                Point3::new(socket.x, socket.y, plug_top),
                -along,
                fan,
                reach.min(0.1),
            ));
        }
        let plug = plug_points(&socket, depth, 0.002);
        let plan = plan_escape(&tcp, &cable, &plug, &search);
        ctx.output("width", plan.width_m)?;
        ctx.output("escape", plan.back)?;
        ctx.output("aside", plan.aside)?;
        let d_back = (tcp.translation.vector - plan.back.translation.vector).norm();
        let d_side = plan.aside.translation.vector - plan.back.translation.vector;
        let across = Vector2::new(-along.y, along.x).dot(&d_side.xy());
        ctx.set_detail(format!(
            "{seen} cable points seen ({near_plug} near the plug's top{}), fingers along {:.0} deg: open {:.0} to {:.0} mm, back {:.0} mm, across {:.0} mm, then up; {} point(s) within the margin ({} ways tried)",
            if hidden {
                ": hidden, assumed behind the gripper"
            } else {
                ""
            },
            along.y.atan2(along.x).to_degrees(),
            search.width_m * 1e3,
            plan.width_m * 1e3,
            d_back * 1e3,
            across * 1e3,
            plan.hits,
            plan.tried,
        ));
        Ok(NodeStatus::Success)
    }

    fn halt(&mut self, _ctx: &mut LeafCtx<'_>) {}
}

pub(super) fn register(lib: &mut NodeLibrary) {
    use PortType::{Pose2D as P2, Pose3};
    let f = PortSpec::float;
    lib.add(NodeSpec::leaf(
        "PlanEscape",
        NodeCategory::Action,
        "Looks at the cable about the inserted plug with the overhead camera and plans the opened fingers' shortest way out (back along them, across, then up) that keeps the gripper off the seen cable and the plug.",
        vec![
            PortSpec::input("fixture", P2, None, "The socket, in B (the cloud is registered on its housing)."),
            f("max_width_m", "0.1", "Widest opening tried (also half way to it, and none wider), m."),
            f("retract_m", "0.02", "Longest move back along the fingers, m (tried at none, a quarter, a half and all of it)."),
            f("side_step_m", "0.02", "Step of the moves across the fingers, m."),
            f("side_max_m", "0.1", "Longest move across the fingers either way, m."),
            f("margin_m", "0.008", "Clearance kept between the gripper and a seen cable point, m."),
            f("plug_margin_m", "0.003", "Clearance kept between the gripper and the plug, m."),
            f("lift_check_m", "0.15", "How high the lift is checked, m."),
            f("plug_depth_m", "0.011", "Depth of the plug's tip down the receptacle, m."),
            f("min_height_m", "0.008", "Cable points higher than this count, m (the cable on the board is below the fingers)."),
            f("reach_m", "0.25", "Cable points nearer the socket than this count, m."),
            f("near_m", "0.05", "Horizontal distance from the socket within which the cable off the plug's top is looked for, m."),
            PortSpec::input("min_points", PortType::Int, Some("5"), "Fewest cable points there for it to count as seen; fewer, it is assumed hidden behind the gripper."),
            f("hidden_fan_rad", "0.6", "Half angle of the fan of arcs back along the fingers where a hidden cable is assumed, rad."),
            PortSpec::output("width", PortType::Float, "Opening the fingers widen to first, m."),
            PortSpec::output("escape", Pose3, "TCP pose after the move back along the fingers, in B."),
            PortSpec::output("aside", Pose3, "TCP pose after the move across them, where the lift starts, in B."),
        ],
        || Box::new(PlanEscape),
    ));
}
