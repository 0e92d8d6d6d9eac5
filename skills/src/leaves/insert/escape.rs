//! Leaving the inserted plug without dragging its cable.
//!
//! The cable leaves the plug's overmould straight up and arcs over toward
//! wherever it lies on the board, which the task does not say (it is where the
//! cable happened to lie when the plug was picked up). Lifted straight up off
//! the released plug, a finger under that arc catches the cable and drags the
//! plug back out of the receptacle (measured on the simulated cell: the bench
//! insert row, seed 8, the plug 10.7 mm in before the lift and 8.2 mm after).
//! So once the fingers have opened wide, the overhead camera looks for the
//! cable above the housing (registered on the housing as the plug search is)
//! and [`PlanEscape`] moves the fingers along their length out from under it
//! ([`escape_along`]) before anything lifts them. Moves across the fingers'
//! length are never made: one finger would sweep through the plug, or under
//! the cable's arc where it is lowest, near the plug.

use cablebt_core::{Pose2D, spec};
use nalgebra::{Isometry3, Translation3, Vector2, Vector3};

use super::{COLOUR_TOLERANCE, Coloured, capture_in_board, housing_shift, near_colour};
use crate::error::LeafError;
use crate::leaves::{Leaf, LeafCtx};
use crate::library::{NodeLibrary, NodeSpec};
use crate::ports::{PortSpec, PortType};
use crate::{NodeCategory, NodeStatus};

/// How the fingers leave a released plug, by the angle of the cable's
/// departure from straight back along them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EscapeRule {
    /// Up to this angle from straight back (T's -z) the cable's arc runs
    /// between the opened fingers: they stay and lift, rad.
    pub between_rad: f64,
    /// Up to this angle it crosses over a finger's rear part: the fingers move
    /// forward along their length, out from under it, rad.
    pub across_rad: f64,
    /// How far forward, m (the gripper's body stays off the housing).
    pub forward_m: f64,
    /// Beyond that angle the cable leaves sideways or ahead of the finger
    /// tips: they move back along their length this far, m.
    pub back_m: f64,
}

/// The signed move along the fingers' length (T's z, horizontal, unit
/// `along`) that takes the opened fingers out from under the cable leaving
/// the plug toward `cable` (unit, horizontal, from the socket); `None`: not
/// seen, hidden under the gripper behind the fingers, so between them.
pub fn escape_along(cable: Option<Vector2<f64>>, along: Vector2<f64>, rule: &EscapeRule) -> f64 {
    let Some(c) = cable.and_then(|c| c.try_normalize(1e-9)) else {
        return 0.0;
    };
    let back = -along.try_normalize(1e-9).unwrap_or_else(Vector2::x);
    let off_back = c.dot(&back).clamp(-1.0, 1.0).acos();
    if off_back <= rule.between_rad {
        0.0
    } else if off_back <= rule.across_rad {
        rule.forward_m
    } else {
        -rule.back_m
    }
}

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

/// Captures a cloud, finds the cable rising off the inserted plug and writes
/// the TCP pose that takes the opened fingers out from under it
/// ([`escape_along`]), horizontally, from where the TCP is.
#[derive(Default)]
pub struct PlanEscape;

impl Leaf for PlanEscape {
    fn tick(&mut self, ctx: &mut LeafCtx<'_>) -> Result<NodeStatus, LeafError> {
        let socket: Pose2D = ctx.input("fixture")?;
        let rule = EscapeRule {
            between_rad: ctx.input("between_rad")?,
            across_rad: ctx.input("across_rad")?,
            forward_m: ctx.input("forward_m")?,
            back_m: ctx.input("back_m")?,
        };
        let min_height: f64 = ctx.input("min_height_m")?;
        let reach: f64 = ctx.input("reach_m")?;
        let min_points: i64 = ctx.input("min_points")?;
        let tcp = ctx.tcp_in_board()?;
        let mut pts = capture_in_board(ctx)?;
        // Registered on the housing when it is in view (the calibration error
        // is a few mm; the cable's direction hardly needs it).
        let shift = housing_shift(&pts, &socket).map_or(Vector3::zeros(), |(s, _)| s);
        for (p, _) in &mut pts {
            *p += shift;
        }
        let near = spec::connector::HALF_EXTENTS_M[1];
        let centre = Vector2::new(socket.x, socket.y);
        let (seen, n) = cable_departure(&pts, centre, min_height, near, reach);
        let seen = seen.filter(|_| n as i64 >= min_points.max(1));
        let z = tcp.rotation * Vector3::z();
        let along = z.xy().try_normalize(1e-9).unwrap_or_else(Vector2::x);
        let s = escape_along(seen, along, &rule);
        let escape = Isometry3::from_parts(
            Translation3::from(tcp.translation.vector + Vector3::new(along.x, along.y, 0.0) * s),
            tcp.rotation,
        );
        ctx.output("escape", escape)?;
        let heading = |v: Vector2<f64>| v.y.atan2(v.x).to_degrees();
        ctx.set_detail(match seen {
            Some(c) => format!(
                "cable seen leaving toward {:.0} deg ({n} points), the fingers along {:.0} deg: move {:.0} mm along them",
                heading(c),
                heading(along),
                s * 1e3
            ),
            None => format!(
                "cable not seen ({n} points): under the gripper, between the fingers; move {:.0} mm",
                s * 1e3
            ),
        });
        Ok(NodeStatus::Success)
    }

    fn halt(&mut self, _ctx: &mut LeafCtx<'_>) {}
}

pub(super) fn register(lib: &mut NodeLibrary) {
    use PortType::{Int, Pose2D as P2, Pose3};
    let f = PortSpec::float;
    lib.add(NodeSpec::leaf(
        "PlanEscape",
        NodeCategory::Action,
        "Finds the cable rising off the inserted plug with the overhead camera and plans the opened fingers' move along their length out from under it.",
        vec![
            PortSpec::input("fixture", P2, None, "The socket, in B (the cloud is registered on its housing)."),
            f("between_rad", "0.6", "Angle of the cable from straight back along the fingers up to which it runs between them (no move), rad."),
            f("across_rad", "1.3", "Angle up to which it crosses a finger's rear part (move forward), rad."),
            f("forward_m", "0.03", "Forward move along the fingers, m."),
            f("back_m", "0.02", "Backward move along the fingers (the cable sideways or ahead), m."),
            f("min_height_m", "0.03", "Cable points higher than this count, m (the cable off the board)."),
            f("reach_m", "0.15", "Cable points nearer the socket than this count, m."),
            PortSpec::input("min_points", Int, Some("5"), "Fewest cable points for the cable to count as seen."),
            PortSpec::output("escape", Pose3, "TCP pose with the fingers out from under the cable, in B."),
        ],
        || Box::new(PlanEscape),
    ));
}
