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

fn left(v: Vector2<f64>) -> Vector2<f64> {
    Vector2::new(-v.y, v.x)
}

fn heading(yaw: f64) -> Vector2<f64> {
    Vector2::new(yaw.cos(), yaw.sin())
}

/// A circle the cable turns on, with a direction: +1 counter-clockwise.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Turn {
    centre: Point2<f64>,
    radius: f64,
    dir: f64,
}

impl Turn {
    /// The turn through `p` heading `h`, to the side `side` (+1 left).
    fn at_pose(p: Point2<f64>, h: Vector2<f64>, side: f64) -> Self {
        let radius = spec::goal_layout::BEND_RADIUS_M;
        Self {
            centre: p + left(h) * (radius * side),
            radius,
            dir: side,
        }
    }

    fn angle_of(&self, p: &Point2<f64>) -> f64 {
        let d = p - self.centre;
        d.y.atan2(d.x)
    }

    /// Signed sweep from `a` to `b` going the turn's way, |sweep| in [0, 2 pi).
    fn sweep(&self, a: &Point2<f64>, b: &Point2<f64>) -> f64 {
        let mut m = (self.dir * (self.angle_of(b) - self.angle_of(a))).rem_euclid(TAU);
        if m > TAU - 1e-7 {
            m = 0.0;
        }
        self.dir * m
    }
}

/// The common tangent leaving `a` in its direction and reaching `b` in its
/// direction: the two tangent points.
fn tangent(a: &Turn, b: &Turn) -> Option<(Point2<f64>, Point2<f64>)> {
    let d = b.centre - a.centre;
    let k = b.dir * b.radius - a.dir * a.radius;
    let d2 = d.norm_squared();
    let l2 = d2 - k * k;
    if l2 < 1e-12 {
        return None;
    }
    let l = l2.sqrt();
    let u = (d * l - left(d) * k) / d2;
    Some((
        a.centre - left(u) * (a.dir * a.radius),
        b.centre - left(u) * (b.dir * b.radius),
    ))
}

/// One piece of the top-view path.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Piece {
    Line {
        a: Point2<f64>,
        b: Point2<f64>,
        /// Whether this is a slot's channel.
        slot: bool,
    },
    Arc {
        turn: Turn,
        start_angle: f64,
        sweep: f64,
    },
}

impl Piece {
    fn length(&self) -> f64 {
        match self {
            Piece::Line { a, b, .. } => (b - a).norm(),
            Piece::Arc { turn, sweep, .. } => turn.radius * sweep.abs(),
        }
    }
}

/// A pose the cable must leave or reach, in the top view.
#[derive(Debug, Clone, Copy)]
struct Anchor {
    p: Point2<f64>,
    h: Vector2<f64>,
    fixture: usize,
}

/// One part of the taut route in the top view.
#[derive(Debug, Clone)]
struct Segment {
    pieces: Vec<Piece>,
    /// Route indices of the fixtures this part touches.
    fixtures: Vec<usize>,
}

/// A straight piece that may carry slack: segment and piece index.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Stretch {
    segment: usize,
    piece: usize,
}

/// How slack is laid: the bump angle all stretches share (each capped at its
/// own limit) and each stretch's side (+1 left, -1 right, 0 none).
#[derive(Debug, Clone, PartialEq)]
struct Slack {
    angle: f64,
    sides: Vec<f64>,
}

/// The taut route: top-view segments plus the climb into the plug.
#[derive(Debug, Clone)]
struct RoutePlan {
    /// Height of the cable's start (the clamp exit), m.
    start_z: f64,
    segments: Vec<Segment>,
    stretches: Vec<Stretch>,
    /// The climb from the approach point into the plug, in B.
    plug_climb: Vec<Point3<f64>>,
    plug_shell_in_board: Isometry3<f64>,
    wraps: Vec<PivotWrap>,
}

fn plan_route(fixtures: &[PlacedFixture]) -> Result<RoutePlan, GoalError> {
    let bad = |index: usize, problem: &str| GoalError::BadRoute {
        index,
        problem: problem.to_owned(),
    };
    let n = fixtures.len();
    if n < 2 {
        return Err(bad(0, "a route needs at least START and CONNECTOR"));
    }
    if fixtures[0].kind != FixtureType::Start {
        return Err(bad(0, "the route must begin with START"));
    }
    if fixtures[n - 1].kind != FixtureType::Connector {
        return Err(bad(n - 1, "the route must end with CONNECTOR"));
    }
    let r_cable = 0.5 * spec::cable::DIAMETER_M;
    let start = &fixtures[0];
    let [ex, ey, ez] = spec::start::CABLE_EXIT_IN_FIXTURE_M;
    let exit = board_from_fixture(&start.actual_pose) * Point3::new(ex, ey, ez);
    let mut leave = Anchor {
        p: exit.xy(),
        h: heading(start.actual_pose.yaw),
        fixture: 0,
    };
    let mut pivots: Vec<(usize, Turn)> = Vec::new();
    let mut segments = Vec::new();
    let mut stretches = Vec::new();
    let mut wraps = Vec::new();
    let connector = &fixtures[n - 1];
    let (climb, approach_s) = plug_climb(connector);
    for (index, f) in fixtures.iter().enumerate().skip(1) {
        let pose = f.actual_pose;
        let h = heading(pose.yaw);
        let centre = Point2::new(pose.x, pose.y);
        match f.kind {
            FixtureType::Pivot => {
                let Some(wrap) = f.wrap else {
                    return Err(bad(index, "a pivot needs a wrap direction"));
                };
                pivots.push((
                    index,
                    Turn {
                        centre,
                        radius: spec::pivot::SHAFT_RADIUS_M + r_cable,
                        dir: wrap.sign(),
                    },
                ));
            }
            FixtureType::Slot | FixtureType::Connector => {
                if f.kind == FixtureType::Connector && index != n - 1 {
                    return Err(bad(index, "CONNECTOR may only end the route"));
                }
                let reach_s = if f.kind == FixtureType::Slot {
                    -spec::slot::HALF_LENGTH_M
                } else {
                    approach_s
                };
                let reach = Anchor {
                    p: centre + h * reach_s,
                    h,
                    fixture: index,
                };
                let gap =
                    best_gap(&leave, &pivots, &reach).ok_or_else(|| GoalError::NoTangent {
                        from: fixtures[leave.fixture].id.clone(),
                        to: fixtures[index].id.clone(),
                    })?;
                for ((pi, _), angle) in pivots.iter().zip(&gap.pivot_sweeps) {
                    wraps.push(PivotWrap {
                        fixture_index: *pi,
                        id: fixtures[*pi].id.clone(),
                        angle_rad: angle.abs(),
                    });
                }
                for (piece, p) in gap.pieces.iter().enumerate() {
                    if matches!(p, Piece::Line { .. })
                        && p.length() >= spec::goal_layout::MIN_SLACK_STRETCH_M
                    {
                        stretches.push(Stretch {
                            segment: segments.len(),
                            piece,
                        });
                    }
                }
                segments.push(Segment {
                    pieces: gap.pieces,
                    fixtures: std::iter::once(leave.fixture)
                        .chain(pivots.iter().map(|(i, _)| *i))
                        .chain(std::iter::once(index))
                        .collect(),
                });
                pivots.clear();
                if f.kind == FixtureType::Slot {
                    let out = centre + h * spec::slot::HALF_LENGTH_M;
                    segments.push(Segment {
                        pieces: vec![Piece::Line {
                            a: reach.p,
                            b: out,
                            slot: true,
                        }],
                        fixtures: vec![index],
                    });
                    leave = Anchor {
                        p: out,
                        h,
                        fixture: index,
                    };
                }
            }
            FixtureType::Start => return Err(bad(index, "START may only begin the route")),
        }
    }
    Ok(RoutePlan {
        start_z: exit.z,
        segments,
        stretches,
        plug_climb: climb,
        plug_shell_in_board: inserted_plug_shell(connector),
        wraps,
    })
}

/// The climb into the plug, in B, from the approach point (on the board) to
/// the overmould's top; and the approach point's x in the connector's frame.
fn plug_climb(connector: &PlacedFixture) -> (Vec<Point3<f64>>, f64) {
    use spec::goal_layout::{PLUG_BEND_RADIUS_M as radius, PLUG_RISE_ANGLE_RAD as theta};
    let r_cable = 0.5 * spec::cable::DIAMETER_M;
    let floor_z = spec::connector::HEIGHT_M - spec::connector::RECEPTACLE_DEPTH_M;
    let top_z = floor_z + spec::plug::SHELL_SIZE_M[2] + spec::plug::OVERMOULD_SIZE_M[2];
    // In the connector's x-z plane (s, z). The upper arc has its centre at
    // (-radius, top_z) and runs from heading theta down to heading -90
    // degrees, ending on the overmould's top at (0, top_z). The lower arc
    // leaves the board at (s0, r) heading +x and bends up by theta.
    let upper_start = (-radius - radius * theta.sin(), top_z + radius * theta.cos());
    let lower_end_z = r_cable + radius * (1.0 - theta.cos());
    let run = (upper_start.1 - lower_end_z) / theta.tan();
    let s0 = upper_start.0 - run - radius * theta.sin();
    let lower_end = (s0 + radius * theta.sin(), lower_end_z);
    let frame = board_from_fixture(&connector.actual_pose);
    let to_board = |(s, z): (f64, f64)| frame * Point3::new(s, 0.0, z);
    // Lengths of centimetres at half-millimetre steps: the casts are exact.
    let steps = |len: f64| (len / 0.0005).ceil().max(1.0) as usize;
    let mut points = Vec::new();
    let n = steps(radius * theta);
    for k in 0..=n {
        let phi = -PI / 2.0 + theta * k as f64 / n as f64;
        points.push(to_board((
            s0 + radius * phi.cos(),
            r_cable + radius + radius * phi.sin(),
        )));
    }
    let n = steps((upper_start.0 - lower_end.0).hypot(upper_start.1 - lower_end.1));
    for k in 1..=n {
        let t = k as f64 / n as f64;
        points.push(to_board((
            lower_end.0 + t * (upper_start.0 - lower_end.0),
            lower_end.1 + t * (upper_start.1 - lower_end.1),
        )));
    }
    let phi0 = PI / 2.0 + theta;
    let n = steps(radius * phi0);
    for k in 1..=n {
        let phi = phi0 * (1.0 - k as f64 / n as f64);
        points.push(to_board((
            -radius + radius * phi.cos(),
            top_z + radius * phi.sin(),
        )));
    }
    (points, s0)
}

/// One gap's taut path: pieces and each pivot's signed sweep.
struct Gap {
    pieces: Vec<Piece>,
    pivot_sweeps: Vec<f64>,
    length: f64,
}

/// The shortest tangent path from `leave` through the pivots to `reach`,
/// over both sides of the leaving and reaching turns.
fn best_gap(leave: &Anchor, pivots: &[(usize, Turn)], reach: &Anchor) -> Option<Gap> {
    let mut best: Option<Gap> = None;
    for out_side in [1.0, -1.0] {
        for in_side in [1.0, -1.0] {
            if let Some(gap) = gap_path(leave, out_side, pivots, reach, in_side)
                && best.as_ref().is_none_or(|b| gap.length < b.length)
            {
                best = Some(gap);
            }
        }
    }
    best
}

fn gap_path(
    leave: &Anchor,
    out_side: f64,
    pivots: &[(usize, Turn)],
    reach: &Anchor,
    in_side: f64,
) -> Option<Gap> {
    let mut turns = vec![Turn::at_pose(leave.p, leave.h, out_side)];
    turns.extend(pivots.iter().map(|(_, t)| *t));
    turns.push(Turn::at_pose(reach.p, reach.h, in_side));
    let tangents: Vec<(Point2<f64>, Point2<f64>)> = turns
        .windows(2)
        .map(|w| tangent(&w[0], &w[1]))
        .collect::<Option<_>>()?;
    let mut pieces = Vec::new();
    let mut pivot_sweeps = Vec::new();
    let mut arrive = leave.p;
    for (k, turn) in turns.iter().enumerate() {
        let depart = if k + 1 < turns.len() {
            tangents[k].0
        } else {
            reach.p
        };
        let sweep = turn.sweep(&arrive, &depart);
        if k > 0 && k + 1 < turns.len() {
            pivot_sweeps.push(sweep);
        }
        if sweep != 0.0 {
            pieces.push(Piece::Arc {
                turn: *turn,
                start_angle: turn.angle_of(&arrive),
                sweep,
            });
        }
        if k + 1 < turns.len() {
            let (a, b) = tangents[k];
            if (b - a).norm() > 1e-12 {
                pieces.push(Piece::Line { a, b, slot: false });
            }
            arrive = b;
        }
    }
    let length = pieces.iter().map(Piece::length).sum();
    Some(Gap {
        pieces,
        pivot_sweeps,
        length,
    })
}

/// Lays a path piece by piece: a position and a heading.
struct Turtle {
    p: Point2<f64>,
    h: Vector2<f64>,
    pieces: Vec<Piece>,
}

impl Turtle {
    fn straight(&mut self, len: f64) {
        if len > 1e-12 {
            let b = self.p + self.h * len;
            self.pieces.push(Piece::Line {
                a: self.p,
                b,
                slot: false,
            });
            self.p = b;
        }
    }

    /// An arc of `radius` turning by `angle` (positive left).
    fn arc(&mut self, radius: f64, angle: f64) {
        if angle.abs() < 1e-12 {
            return;
        }
        let dir = angle.signum();
        let turn = Turn {
            centre: self.p + left(self.h) * (radius * dir),
            radius,
            dir,
        };
        let start_angle = turn.angle_of(&self.p);
        self.pieces.push(Piece::Arc {
            turn,
            start_angle,
            sweep: angle,
        });
        let end = start_angle + angle;
        self.p = turn.centre + Vector2::new(end.cos(), end.sin()) * turn.radius;
        let (s, c) = angle.sin_cos();
        self.h = Vector2::new(c * self.h.x - s * self.h.y, s * self.h.x + c * self.h.y);
    }
}

/// The largest bump angle a stretch of length `len` takes: where its arcs
/// alone fill the room between its leads, or the steepest allowed.
fn bump_angle_limit(len: f64) -> f64 {
    use spec::goal_layout::{SLACK_BEND_RADIUS_M as r, SLACK_LEAD_M, SLACK_MAX_ANGLE_RAD};
    let room = len - 2.0 * SLACK_LEAD_M;
    if room <= 0.0 {
        return 0.0;
    }
    (room / (4.0 * r)).min(1.0).asin().min(SLACK_MAX_ANGLE_RAD)
}

/// The pieces of a straight stretch from `a` to `b` carrying a bump of angle
/// `angle` to `side` (+1 left): lead, arc out, straight, arc back, straight,
/// arc in, lead.
fn bump(a: Point2<f64>, b: Point2<f64>, angle: f64, side: f64) -> Vec<Piece> {
    use spec::goal_layout::{SLACK_BEND_RADIUS_M as r, SLACK_LEAD_M};
    let d = b - a;
    let len = d.norm();
    let room = len - 2.0 * SLACK_LEAD_M;
    let alpha = angle.min(bump_angle_limit(len));
    if alpha <= 1e-9 || side == 0.0 {
        return vec![Piece::Line { a, b, slot: false }];
    }
    // Advance along the line: 4 r sin(alpha) by the arcs, 2 l cos(alpha) by the
    // two straights.
    let flank = ((room - 4.0 * r * alpha.sin()) / (2.0 * alpha.cos())).max(0.0);
    let mut t = Turtle {
        p: a,
        h: d / len,
        pieces: Vec::new(),
    };
    t.straight(SLACK_LEAD_M);
    t.arc(r, side * alpha);
    t.straight(flank);
    t.arc(r, -2.0 * side * alpha);
    t.straight(flank);
    t.arc(r, side * alpha);
    // The lead-out ends exactly on b.
    t.pieces.push(Piece::Line {
        a: t.p,
        b,
        slot: false,
    });
    t.pieces
}

/// A top-view sample: position, and whether it lies in a slot's channel.
struct Sample2 {
    p: Point2<f64>,
    slot: bool,
}

fn sample_pieces(pieces: &[Piece], out: &mut Vec<Sample2>) {
    let step = 0.0005;
    for piece in pieces {
        // At most a few thousand steps: the cast is exact.
        let n = (piece.length() / step).ceil().max(1.0) as usize;
        let first = usize::from(!out.is_empty());
        let begin = out.len() - first;
        for j in first..=n {
            let t = j as f64 / n as f64;
            out.push(match *piece {
                Piece::Line { a, b, slot } => Sample2 {
                    p: a + (b - a) * t,
                    slot,
                },
                Piece::Arc {
                    turn,
                    start_angle,
                    sweep,
                } => {
                    let phi = start_angle + sweep * t;
                    Sample2 {
                        p: turn.centre + Vector2::new(phi.cos(), phi.sin()) * turn.radius,
                        slot: false,
                    }
                }
            });
        }
        // A slot's first point (the previous piece's last) is in the channel too.
        if let Piece::Line { slot: true, .. } = piece {
            out[begin].slot = true;
        }
    }
}

impl RoutePlan {
    /// The top-view pieces of one segment with slack laid.
    fn segment_pieces(&self, segment: usize, slack: Option<&Slack>) -> Vec<Piece> {
        let seg = &self.segments[segment];
        let mut out = Vec::with_capacity(seg.pieces.len());
        for (k, piece) in seg.pieces.iter().enumerate() {
            let stretch = self
                .stretches
                .iter()
                .position(|st| st.segment == segment && st.piece == k);
            match (slack, stretch, piece) {
                (Some(slack), Some(i), Piece::Line { a, b, .. }) => {
                    out.extend(bump(*a, *b, slack.angle, slack.sides[i]));
                }
                _ => out.push(*piece),
            }
        }
        out
    }

    /// The full 3-D centreline, finely sampled.
    fn sample(&self, slack: Option<&Slack>) -> Vec<Point3<f64>> {
        let mut top = Vec::new();
        for segment in 0..self.segments.len() {
            sample_pieces(&self.segment_pieces(segment, slack), &mut top);
        }
        let r_cable = 0.5 * spec::cable::DIAMETER_M;
        let floor = spec::slot::FLOOR_Z_M + r_cable;
        let ramp = spec::goal_layout::SLOT_RAMP_LENGTH_M;
        // Arc length of every sample, and its distance along the cable to the
        // nearest channel sample.
        let mut s = Vec::with_capacity(top.len());
        let mut acc = 0.0;
        for (i, p) in top.iter().enumerate() {
            if i > 0 {
                acc += (p.p - top[i - 1].p).norm();
            }
            s.push(acc);
        }
        let mut to_slot = vec![f64::INFINITY; top.len()];
        let mut last = f64::NEG_INFINITY;
        for i in 0..top.len() {
            if top[i].slot {
                last = s[i];
            }
            to_slot[i] = s[i] - last;
        }
        let mut next = f64::INFINITY;
        for i in (0..top.len()).rev() {
            if top[i].slot {
                next = s[i];
            }
            to_slot[i] = to_slot[i].min(next - s[i]);
        }
        let mut points: Vec<Point3<f64>> = top
            .iter()
            .zip(&to_slot)
            .enumerate()
            .map(|(i, (p, d))| {
                let base = if i == 0 { self.start_z } else { r_cable };
                let lift = if *d <= 0.0 {
                    1.0
                } else if *d >= ramp {
                    0.0
                } else {
                    let t = 1.0 - d / ramp;
                    t * t * (3.0 - 2.0 * t)
                };
                Point3::new(p.p.x, p.p.y, base + lift * (floor - base))
            })
            .collect();
        points.extend(self.plug_climb.iter().skip(1).copied());
        points
    }

    fn length(&self, slack: Option<&Slack>) -> f64 {
        polyline_length_m(&self.sample(slack))
    }

    /// Lays the slack so the centreline is `cable_m` long: chooses the bump
    /// sides and solves the shared bump angle. `None` when the taut route
    /// already is that long.
    fn place_slack(
        &self,
        fixtures: &[PlacedFixture],
        cable_m: f64,
    ) -> Result<Option<Slack>, GoalError> {
        let taut = self.length(None);
        let slack_m = cable_m - taut;
        if slack_m < 1e-6 {
            return Ok(None);
        }
        let no_room = GoalError::NoRoomForSlack { slack_m };
        let obstacles = obstacles(fixtures);
        // Where the taut route itself runs close, slack may not make it worse.
        let taut_room = self.room(None, &obstacles).min(0.0) - 1e-9;
        let mut slack = Slack {
            angle: 0.0,
            sides: vec![1.0; self.stretches.len()],
        };
        // Start each bump on the side with more room at a middling angle.
        for i in 0..self.stretches.len() {
            slack.sides[i] = self
                .better_side(
                    i,
                    &Slack {
                        angle: 0.5,
                        ..slack.clone()
                    },
                    &obstacles,
                )
                .1;
        }
        for _ in 0..2 * self.stretches.len() + 2 {
            if slack.sides.iter().all(|s| *s == 0.0) {
                return Err(no_room);
            }
            slack.angle = solve_angle(
                |a| {
                    self.length(Some(&Slack {
                        angle: a,
                        ..slack.clone()
                    }))
                },
                cable_m,
            )
            .ok_or_else(|| no_room.clone())?;
            if self.room(Some(&slack), &obstacles) >= taut_room {
                return Ok(Some(slack));
            }
            // Move the worst bump to its better side, or drop it.
            let worst = (0..self.stretches.len())
                .filter(|&i| slack.sides[i] != 0.0)
                .map(|i| (i, self.stretch_room(i, &slack, &obstacles)))
                .min_by(|a, b| a.1.total_cmp(&b.1));
            let Some((i, _)) = worst else {
                return Err(no_room);
            };
            let (room, side) = self.better_side(i, &slack, &obstacles);
            slack.sides[i] = if room >= taut_room && side != slack.sides[i] {
                side
            } else {
                0.0
            };
        }
        Err(no_room)
    }

    /// Stretch `i`'s better side under `slack` and the room it leaves.
    fn better_side(&self, i: usize, slack: &Slack, obstacles: &[Obstacle]) -> (f64, f64) {
        let mut best = (f64::NEG_INFINITY, 0.0);
        for side in [1.0, -1.0] {
            let mut trial = slack.clone();
            trial.sides[i] = side;
            let room = self.stretch_room(i, &trial, obstacles);
            if room > best.0 {
                best = (room, side);
            }
        }
        best
    }

    /// The room stretch `i`'s bump leaves under `slack`, m (see [`Self::room`]).
    fn stretch_room(&self, i: usize, slack: &Slack, obstacles: &[Obstacle]) -> f64 {
        let st = self.stretches[i];
        let Piece::Line { a, b, .. } = self.segments[st.segment].pieces[st.piece] else {
            return f64::INFINITY;
        };
        let mut samples = Vec::new();
        sample_pieces(&bump(a, b, slack.angle, slack.sides[i]), &mut samples);
        let own = &self.segments[st.segment].fixtures;
        let mut room = points_room(samples.iter().map(|s| s.p), own, obstacles);
        // And against the rest of the cable.
        let need = spec::cable::DIAMETER_M + spec::goal_layout::SLACK_CLEARANCE_M;
        let mut others = Vec::new();
        for (segment, seg) in self.segments.iter().enumerate() {
            for (k, piece) in seg.pieces.iter().enumerate() {
                if segment == st.segment && k == st.piece {
                    continue;
                }
                let pieces = match (self.stretch_index(segment, k), piece) {
                    (Some(j), Piece::Line { a, b, .. }) => {
                        bump(*a, *b, slack.angle, slack.sides[j])
                    }
                    _ => vec![*piece],
                };
                sample_pieces(&pieces, &mut others);
            }
        }
        // Only the bump's middle can touch the cable elsewhere; its leads join it.
        let lead = spec::goal_layout::SLACK_LEAD_M + 0.01;
        for s in samples.iter().step_by(4) {
            if (s.p - a).norm() < lead || (s.p - b).norm() < lead {
                continue;
            }
            for o in others.iter().step_by(4) {
                room = room.min((o.p - s.p).norm() - need);
            }
        }
        room
    }

    fn stretch_index(&self, segment: usize, piece: usize) -> Option<usize> {
        self.stretches
            .iter()
            .position(|st| st.segment == segment && st.piece == piece)
    }

    /// The least room the whole top-view path leaves, m: to the board's edges
    /// and to fixtures a segment does not touch, beyond the cable's radius and
    /// the slack clearance; to the fixtures it touches, beyond the cable's
    /// radius (the clamp's face excepted). Negative where it does not fit.
    fn room(&self, slack: Option<&Slack>, obstacles: &[Obstacle]) -> f64 {
        let mut room = f64::INFINITY;
        for (segment, seg) in self.segments.iter().enumerate() {
            let mut samples = Vec::new();
            sample_pieces(&self.segment_pieces(segment, slack), &mut samples);
            room = room.min(points_room(
                samples.iter().map(|s| s.p),
                &seg.fixtures,
                obstacles,
            ));
        }
        if let Some(slack) = slack {
            for i in 0..self.stretches.len() {
                if slack.sides[i] != 0.0 {
                    room = room.min(self.stretch_room(i, slack, obstacles));
                }
            }
        }
        room
    }
}

/// The least room points of the cable leave to the board's edges and the
/// obstacles, m, for a part of the cable touching the fixtures `own`.
fn points_room(
    points: impl Iterator<Item = Point2<f64>>,
    own: &[usize],
    obstacles: &[Obstacle],
) -> f64 {
    let r_cable = 0.5 * spec::cable::DIAMETER_M;
    let need = r_cable + spec::goal_layout::SLACK_CLEARANCE_M;
    let mut room = f64::INFINITY;
    for p in points.step_by(4) {
        let edge =
            p.x.min(spec::board::SIZE_X_M - p.x)
                .min(p.y)
                .min(spec::board::SIZE_Y_M - p.y);
        room = room.min(edge - need);
        for o in obstacles {
            let touches = own.contains(&o.fixture);
            if touches && o.cap {
                continue;
            }
            // The cable leaves the clamp from its face: touching START means
            // lying against it; touching others, resting on them.
            let required = match (touches, o.fixture) {
                (true, 0) => -1e-9,
                (true, _) => r_cable - 1e-6,
                (false, _) => need,
            };
            room = room.min(signed_distance(&o.footprint, &p) - required);
        }
    }
    room
}

/// Distance from `p` to a footprint, m, negative inside it.
fn signed_distance(footprint: &Footprint, p: &Point2<f64>) -> f64 {
    match *footprint {
        Footprint::Disk {
            center_in_board,
            radius_m,
        } => (p - center_in_board).norm() - radius_m,
        Footprint::Rect {
            center_in_board,
            half_extents_m,
            yaw_rad,
        } => {
            let (s, c) = yaw_rad.sin_cos();
            let d = p - center_in_board;
            let local = Vector2::new(c * d.x + s * d.y, -s * d.x + c * d.y);
            let q = local.abs() - half_extents_m;
            Vector2::new(q.x.max(0.0), q.y.max(0.0)).norm() + q.x.max(q.y).min(0.0)
        }
    }
}

/// One thing a cable lying on the board must keep clear of, seen from above.
#[derive(Debug, Clone, Copy)]
struct Obstacle {
    fixture: usize,
    footprint: Footprint,
    /// A pivot's cap: the cable may pass under it at its own pivot.
    cap: bool,
}

/// The START box, the slot walls, the pivot shafts and caps (a cable passes
/// under a cap only at its own pivot), the connector housing.
fn obstacles(fixtures: &[PlacedFixture]) -> Vec<Obstacle> {
    let mut out = Vec::new();
    for (fixture, f) in fixtures.iter().enumerate() {
        let pose = f.actual_pose;
        let centre = Point2::new(pose.x, pose.y);
        let mut push = |footprint, cap| {
            out.push(Obstacle {
                fixture,
                footprint,
                cap,
            })
        };
        match f.kind {
            FixtureType::Pivot => {
                for (radius_m, cap) in [
                    (spec::pivot::SHAFT_RADIUS_M, false),
                    (spec::pivot::CAP_RADIUS_M, true),
                ] {
                    push(
                        Footprint::Disk {
                            center_in_board: centre,
                            radius_m,
                        },
                        cap,
                    );
                }
            }
            FixtureType::Slot => {
                use spec::slot::{HALF_LENGTH_M, WALL_INNER_Y_M, WALL_OUTER_Y_M};
                let mid = 0.5 * (WALL_INNER_Y_M + WALL_OUTER_Y_M);
                for side in [1.0, -1.0] {
                    push(
                        Footprint::Rect {
                            center_in_board: centre + left(heading(pose.yaw)) * (side * mid),
                            half_extents_m: Vector2::new(
                                HALF_LENGTH_M,
                                0.5 * (WALL_OUTER_Y_M - WALL_INNER_Y_M),
                            ),
                            yaw_rad: pose.yaw,
                        },
                        false,
                    );
                }
            }
            FixtureType::Start | FixtureType::Connector => {
                push(Footprint::of(f.kind, &pose), false)
            }
        }
    }
    out
}

/// Bisection for the bump angle at which `length` reaches `target` (length
/// grows with the angle). `None` when even the steepest bumps fall short.
fn solve_angle(length: impl Fn(f64) -> f64, target: f64) -> Option<f64> {
    let cap = spec::goal_layout::SLACK_MAX_ANGLE_RAD;
    if length(cap) < target {
        return None;
    }
    let (mut lo, mut hi) = (0.0, cap);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if length(mid) < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(hi)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::sensors::camera::{Solid, fixture_solids};
    use cablebt_core::{Fixture, Pose2D, Task, WrapDirection};

    pub(crate) fn nominal_scenario(task: Task) -> Scenario {
        let fixtures = task
            .route
            .iter()
            .map(|f| PlacedFixture {
                id: f.id.clone(),
                kind: f.kind.unwrap_or(FixtureType::Pivot),
                nominal_pose: f.pose,
                actual_pose: f.pose,
                wrap: f.wrap,
            })
            .collect();
        Scenario {
            task,
            seed: 0,
            fixtures,
            cable: crate::snapshot::CableParams {
                bending_stiffness_nm2: 5e-4,
                torsional_stiffness_nm2: 3.75e-4,
                friction_board: 0.4,
                friction_fixture: 0.3,
                friction_finger: 1.0,
            },
            board_from_camera_true: cablebt_core::frames::board_from_camera_nominal(),
            board_from_camera_calibrated: cablebt_core::frames::board_from_camera_nominal(),
            initial_centreline_in_board_m: Vec::new(),
            gripper_force_error: 0.0,
            plug_roll_flipped: false,
        }
    }

    pub(crate) fn fx(id: &str, kind: FixtureType, x: f64, y: f64, yaw: f64) -> Fixture {
        Fixture {
            id: id.into(),
            kind: Some(kind),
            pose: Pose2D { x, y, yaw },
            wrap: None,
        }
    }

    pub(crate) fn pivot(id: &str, x: f64, y: f64, wrap: WrapDirection) -> Fixture {
        Fixture {
            wrap: Some(wrap),
            ..fx(id, FixtureType::Pivot, x, y, 0.0)
        }
    }

    pub(crate) fn sample_task() -> Task {
        Task {
            board_id: "goal-test".into(),
            route: vec![
                fx("start", FixtureType::Start, 0.06, 0.10, 0.0),
                pivot("p1", 0.20, 0.12, WrapDirection::Ccw),
                fx("s1", FixtureType::Slot, 0.25, 0.27, 1.2),
                pivot("p2", 0.40, 0.37, WrapDirection::Cw),
                fx("conn", FixtureType::Connector, 0.53, 0.16, -0.9),
            ],
        }
    }

    fn max_turn_between_segments(points: &[Point3<f64>]) -> f64 {
        points
            .windows(3)
            .map(|w| (w[1] - w[0]).angle(&(w[2] - w[1])))
            .fold(0.0, f64::max)
    }

    #[test]
    fn goal_is_the_cable_length_smooth_and_starts_at_the_clamp() {
        let scenario = nominal_scenario(sample_task());
        let goal = goal_layout(&scenario).unwrap();
        let c = &goal.centreline_in_board_m;
        let len = polyline_length_m(c);
        assert!((len - 1.0).abs() < 2e-4, "length {len}");
        assert!(goal.slack_m > 0.05, "slack {}", goal.slack_m);
        let exit = Point3::new(0.08, 0.10, 0.002);
        assert!((c[0] - exit).norm() < 1e-9, "starts at {:?}", c[0]);
        // Leaves the clamp heading +x.
        let d = (c[1] - c[0]).normalize();
        // The first chord of a 25 mm turn is 0.02 rad off the tangent.
        assert!(d.x > 0.999, "leaves heading {d:?}");
        // Tangent-continuous: at 1 mm spacing the tightest bend (the 8 mm wrap)
        // turns 1/8 rad a step.
        let turn = max_turn_between_segments(c);
        assert!(turn < 0.2, "a kink of {turn} rad");
    }

    #[test]
    fn goal_ends_in_the_inserted_plug() {
        let scenario = nominal_scenario(sample_task());
        let goal = goal_layout(&scenario).unwrap();
        let c = &goal.centreline_in_board_m;
        let end = *c.last().unwrap();
        let back = goal.plug_shell_in_board * Point3::new(0.0, 0.0, -0.032);
        assert!(
            (end - back).norm() < 1e-9,
            "ends at {end:?}, overmould back {back:?}"
        );
        let into = (c[c.len() - 1] - c[c.len() - 2]).normalize();
        assert!(into.z < -0.999, "enters the plug heading {into:?}");
        let tip = goal.plug_shell_in_board.translation.vector;
        assert!((tip.z - 0.013).abs() < 1e-12);
        let conn = &scenario.fixtures[4].actual_pose;
        assert!((tip.x - conn.x).abs() < 1e-12 && (tip.y - conn.y).abs() < 1e-12);
    }

    #[test]
    fn goal_lies_on_the_board_between_fixtures_and_in_the_slot_channel() {
        let scenario = nominal_scenario(sample_task());
        let c = goal_centreline(&scenario).unwrap();
        let slot = board_from_fixture(&scenario.fixtures[2].actual_pose);
        let in_slot: Vec<Point3<f64>> = c
            .iter()
            .map(|p| slot.inverse_transform_point(p))
            .filter(|q| q.x.abs() < 0.025 && q.y.abs() < 0.01)
            .collect();
        assert!(in_slot.len() > 45, "{} points in the slot", in_slot.len());
        for q in &in_slot {
            assert!(
                q.y.abs() < 1e-6 && (q.z - 0.007).abs() < 1e-9,
                "in slot at {q:?}"
            );
        }
        // Away from slots and the connector, the cable is on the board.
        let conn = Point2::new(0.53, 0.16);
        let slot_c = Point2::new(0.25, 0.27);
        for p in &c {
            let far = (p.xy() - conn).norm() > 0.09 && (p.xy() - slot_c).norm() > 0.05;
            if far {
                assert!((p.z - 0.002).abs() < 1e-9, "off the board at {p:?}");
            }
        }
    }

    #[test]
    fn goal_wraps_each_pivot_in_its_direction_at_the_shaft() {
        let scenario = nominal_scenario(sample_task());
        let goal = goal_layout(&scenario).unwrap();
        let c = &goal.centreline_in_board_m;
        for (index, sign) in [(1, 1.0), (3, -1.0)] {
            let pose = scenario.fixtures[index].actual_pose;
            let centre = Point2::new(pose.x, pose.y);
            let near: Vec<usize> = (0..c.len())
                .filter(|&i| (c[i].xy() - centre).norm() < 0.0081)
                .collect();
            assert!(
                near.len() > 5,
                "pivot {index}: {} points on the wrap",
                near.len()
            );
            // Winding about the shaft across the wrap has the task's sign.
            let (a, b) = (
                c[near[0]].xy() - centre,
                c[*near.last().unwrap()].xy() - centre,
            );
            let swept = a.x * b.y - a.y * b.x;
            assert!(
                swept * sign > 0.0 || a.angle(&b) > 3.0,
                "pivot {index} winds the wrong way"
            );
            for &i in &near {
                // Points lie on chords of the finely sampled arc: within 10 um of it.
                assert!((c[i].xy() - centre).norm() > 0.008 - 1e-5);
            }
        }
        assert_eq!(goal.pivot_wraps.len(), 2);
        assert!(goal.pivot_wraps.iter().all(|w| w.angle_rad > 0.2));
    }

    #[test]
    fn goal_keeps_clear_of_every_fixture() {
        let scenario = nominal_scenario(sample_task());
        let c = goal_centreline(&scenario).unwrap();
        let violations = clearance_violations(&scenario, &c);
        assert!(violations.is_empty(), "{violations:?}");
    }

    #[test]
    fn an_overlong_route_is_refused() {
        let mut task = sample_task();
        task.route[1].pose = Pose2D {
            x: 0.55,
            y: 0.42,
            yaw: 0.0,
        };
        task.route[3].pose = Pose2D {
            x: 0.05,
            y: 0.42,
            yaw: 0.0,
        };
        let err = goal_layout(&nominal_scenario(task)).unwrap_err();
        assert!(matches!(err, GoalError::TooLong { .. }), "{err}");
    }

    /// Nodes of the centreline that come closer than the cable's radius to a
    /// fixture solid (the first 3 mm, which leave the clamp, excepted).
    pub(crate) fn clearance_violations(scenario: &Scenario, c: &[Point3<f64>]) -> Vec<String> {
        let solids: Vec<Solid> = scenario
            .fixtures
            .iter()
            .enumerate()
            .flat_map(|(i, f)| fixture_solids(f, i))
            .collect();
        let mut out = Vec::new();
        let mut s = 0.0;
        for (i, p) in c.iter().enumerate() {
            if i > 0 {
                s += (c[i] - c[i - 1]).norm();
            }
            if s < 0.003 {
                continue;
            }
            for solid in &solids {
                let d = solid.distance_to_point_in_board(p);
                if d < 0.002 - 1e-4 {
                    out.push(format!(
                        "node {i} at {p:?} is {d:.4} m from {:?}",
                        solid.part
                    ));
                }
            }
        }
        out.truncate(10);
        out
    }
}
