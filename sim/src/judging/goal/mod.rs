//! The goal layout: the cable routed through every fixture, as a person would
//! leave it on the board, built geometrically (no physics).
//!
//! # Construction
//! Everything is done on the fixtures' actual poses.
//!
//! 1. **Anchors.** The route is cut into fixed pieces and free gaps. Fixed:
//!    the cable leaves the START clamp at its exit point heading the clamp's
//!    +x; it runs straight through each slot's channel along the slot's local
//!    x, from one end of the walls to the other; it wraps each pivot's shaft on
//!    a circle of shaft radius plus cable radius, turning in the task's wrap
//!    direction (CCW: the peg on the cable's left); and it reaches the
//!    connector heading the connector's +x at the approach point on its -x
//!    side where the climb to the plug begins (step 4).
//! 2. **Gaps (top view).** Between a pose it must leave (clamp exit, slot end)
//!    and the next pose it must reach (slot start, connector approach), through
//!    the pivots in between, the cable follows the shortest tangent-continuous
//!    path made of circle arcs and their common tangents (a Dubins-like
//!    construction): a turn of [`spec::goal_layout::BEND_RADIUS_M`] out of the
//!    leaving pose (to its left or right), a tangent line to each pivot circle
//!    in turn, the wrap on it, and a tangent line into a turn of the same
//!    radius onto the arriving pose. Both sides of both end turns are tried
//!    and the shortest is kept. This is the route pulled taut: its length is
//!    the least the cable needs.
//! 3. **Height.** The cable lies on the board (centreline at the cable's
//!    radius) except in slots, where it rests on the channel floor, and it
//!    climbs to the floor and back over [`spec::goal_layout::SLOT_RAMP_LENGTH_M`]
//!    before and after each slot (a smoothstep in arc length). Pivot wraps are
//!    on the board, well under the cap.
//! 4. **Into the plug.** The plug stands fully inserted in the receptacle
//!    (shell tip on the receptacle's floor, shell x along the connector's x).
//!    The cable leaves the overmould's top straight up, so in the connector's
//!    x-z plane it comes off the board at the approach point heading +x, bends
//!    up by [`spec::goal_layout::PLUG_RISE_ANGLE_RAD`] on an arc of
//!    [`spec::goal_layout::PLUG_BEND_RADIUS_M`], rises straight, and bends over
//!    on a second arc of the same radius to come down into the overmould.
//! 5. **Slack.** Whatever the taut route leaves of the cable's 1.00 m lies on
//!    the board in the straight stretches between fixtures, as a person leaves
//!    it, while the turns and wraps stay as they are taut. Each tangent line
//!    longer than [`spec::goal_layout::MIN_SLACK_STRETCH_M`] leaves its ends
//!    straight for [`spec::goal_layout::SLACK_LEAD_M`] and in between takes a
//!    symmetric bump to one side: an arc of
//!    [`spec::goal_layout::SLACK_BEND_RADIUS_M`] turning off the line by an
//!    angle a, a straight, an arc turning back by 2a, a straight, an arc of a
//!    onto the line again. The bump is tangent-continuous, never bends tighter
//!    than its radius, and grows from nothing (a = 0) to a tall loop (a near
//!    90 degrees). All bumps share one a (capped per stretch where its arcs
//!    alone fill it), solved by bisection so the centreline is exactly the
//!    cable's length. A bump goes to the side with more room; a side that
//!    brings the cable within [`spec::goal_layout::SLACK_CLEARANCE_M`] of a
//!    fixture, of a board edge or of another part of itself is given up for
//!    the other side, or for none.
//!
//! The result is resampled at [`spec::goal_layout::POINT_SPACING_M`].

use std::f64::consts::{PI, TAU};

use nalgebra::{Isometry3, Point2, Point3, Translation3, UnitQuaternion, Vector2, Vector3};

use cablebt_core::FixtureType;
use cablebt_core::footprint::Footprint;
use cablebt_core::frames::board_from_fixture;
use cablebt_core::spec;

use crate::snapshot::{PlacedFixture, Scenario};

/// Why a goal layout could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GoalError {
    /// The route is not START, pivots and slots, CONNECTOR.
    #[error("route[{index}]: {problem}")]
    BadRoute {
        /// Index of the offending fixture in the route.
        index: usize,
        /// What is wrong.
        problem: String,
    },
    /// Two consecutive turns overlap so that no tangent joins them.
    #[error("no tangent path from {from} to {to}: the turns overlap")]
    NoTangent {
        /// Id of the fixture the gap starts at.
        from: String,
        /// Id of the fixture it ends at.
        to: String,
    },
    /// The taut route is longer than the cable.
    #[error("the route needs {needed_m:.3} m of cable, the cable is {available_m:.3} m")]
    TooLong {
        /// Length of the taut route, m.
        needed_m: f64,
        /// The cable's length, m.
        available_m: f64,
    },
    /// There is slack but no stretch on the board can hold it.
    #[error("{slack_m:.3} m of slack fits in no stretch between fixtures")]
    NoRoomForSlack {
        /// The slack, m.
        slack_m: f64,
    },
}

impl GoalError {
    /// Coarse class of the error: every goal error means the task cannot be laid out.
    pub fn kind(&self) -> GoalErrorKind {
        match self {
            Self::BadRoute { .. } => GoalErrorKind::BadRoute,
            Self::NoTangent { .. } | Self::TooLong { .. } | Self::NoRoomForSlack { .. } => {
                GoalErrorKind::Infeasible
            }
        }
    }
}

/// Coarse classes of [`GoalError`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GoalErrorKind {
    /// The route's fixture order is wrong.
    BadRoute,
    /// The route cannot be laid out with this cable.
    Infeasible,
}

/// How far the cable wraps one pivot in the goal layout.
#[derive(Debug, Clone, PartialEq)]
pub struct PivotWrap {
    /// Index of the pivot in the route.
    pub fixture_index: usize,
    /// Its id.
    pub id: String,
    /// The wrap angle on the shaft, rad, always positive (the direction is the
    /// task's).
    pub angle_rad: f64,
}

/// The cable routed as the goal.
#[derive(Debug, Clone, PartialEq)]
pub struct GoalLayout {
    /// The centreline from the clamp exit to the plug, in B, m, evenly spaced.
    pub centreline_in_board_m: Vec<Point3<f64>>,
    /// The plug's shell frame in B, fully inserted.
    pub plug_shell_in_board: Isometry3<f64>,
    /// Length of the route pulled taut (before slack), m.
    pub taut_length_m: f64,
    /// Slack laid on the board, m (cable length less the taut length).
    pub slack_m: f64,
    /// The wrap of every pivot, in route order (slack leaves wraps as they
    /// are taut).
    pub pivot_wraps: Vec<PivotWrap>,
}

/// The goal centreline of `scenario` (see [`goal_layout`]).
pub fn goal_centreline(scenario: &Scenario) -> Result<Vec<Point3<f64>>, GoalError> {
    goal_layout(scenario).map(|g| g.centreline_in_board_m)
}

/// Builds the goal layout of `scenario`'s route on its actual fixture poses.
pub fn goal_layout(scenario: &Scenario) -> Result<GoalLayout, GoalError> {
    let plan = plan_route(&scenario.fixtures)?;
    let cable_m = spec::cable::LENGTH_M;
    let taut = plan.length(None);
    if taut > cable_m + 1e-9 {
        return Err(GoalError::TooLong {
            needed_m: taut,
            available_m: cable_m,
        });
    }
    let slack = plan.place_slack(&scenario.fixtures, cable_m)?;
    let fine = plan.sample(slack.as_ref());
    Ok(GoalLayout {
        centreline_in_board_m: resample_by_arc_length(&fine, spec::goal_layout::POINT_SPACING_M),
        plug_shell_in_board: plan.plug_shell_in_board,
        taut_length_m: taut,
        slack_m: cable_m - taut,
        pivot_wraps: plan.wraps.clone(),
    })
}

/// The wrap of every pivot when the route is pulled taut: the least a cable
/// routed through every fixture wraps each peg (and the goal layout's wrap).
pub fn taut_pivot_wraps(scenario: &Scenario) -> Result<Vec<PivotWrap>, GoalError> {
    plan_route(&scenario.fixtures).map(|p| p.wraps)
}

/// The plug's shell frame fully inserted in a connector at `connector`'s
/// actual pose: tip on the receptacle floor, pointing down, x along the
/// connector's x.
pub fn inserted_plug_shell(connector: &PlacedFixture) -> Isometry3<f64> {
    let floor_z = spec::connector::HEIGHT_M - spec::connector::RECEPTACLE_DEPTH_M;
    // Shell z = -B z, shell y = F y (the contact carrier, in the shell's +y
    // half, away from the tongue on the opening's -y side): a half turn about
    // F's y.
    board_from_fixture(&connector.actual_pose)
        * Isometry3::from_parts(
            Translation3::new(0.0, 0.0, floor_z),
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), PI),
        )
}

/// Length of a polyline, m.
pub fn polyline_length_m(points: &[Point3<f64>]) -> f64 {
    points.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
}

/// Resamples a polyline at even arc-length steps: `segments` segments from the
/// first point to the last.
pub fn resample(points: &[Point3<f64>], segments: usize) -> Vec<Point3<f64>> {
    if points.len() < 2 || segments == 0 {
        return points.to_vec();
    }
    let total = polyline_length_m(points);
    let mut out = Vec::with_capacity(segments + 1);
    out.push(points[0]);
    let mut seg = 0;
    let mut seg_start = 0.0;
    for k in 1..segments {
        let target = total * k as f64 / segments as f64;
        loop {
            let len = (points[seg + 1] - points[seg]).norm();
            if seg_start + len >= target || seg + 2 >= points.len() {
                let t = if len > 0.0 {
                    ((target - seg_start) / len).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                out.push(points[seg] + (points[seg + 1] - points[seg]) * t);
                break;
            }
            seg_start += len;
            seg += 1;
        }
    }
    out.push(points[points.len() - 1]);
    out
}

fn resample_by_arc_length(points: &[Point3<f64>], spacing_m: f64) -> Vec<Point3<f64>> {
    let total = polyline_length_m(points);
    // A count of at most a few thousand: the cast is exact.
    let segments = (total / spacing_m).round().max(1.0) as usize;
    resample(points, segments)
}

mod path;
mod route;
mod slack;
#[cfg(test)]
pub(crate) mod tests;

use path::*;
use route::*;
