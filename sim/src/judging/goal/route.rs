//! The taut route: anchors, gaps through the pivots, the climb into the plug,
//! and its 3-D sampling.

use super::*;

/// A pose the cable must leave or reach, in the top view.
#[derive(Debug, Clone, Copy)]
pub(super) struct Anchor {
    pub(super) p: Point2<f64>,
    pub(super) h: Vector2<f64>,
    pub(super) fixture: usize,
}

/// One part of the taut route in the top view.
#[derive(Debug, Clone)]
pub(super) struct Segment {
    pub(super) pieces: Vec<Piece>,
    /// Route indices of the fixtures this part touches.
    pub(super) fixtures: Vec<usize>,
}

/// A straight piece that may carry slack: segment and piece index.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Stretch {
    pub(super) segment: usize,
    pub(super) piece: usize,
}

/// How slack is laid: the bump angle all stretches share (each capped at its
/// own limit) and each stretch's side (+1 left, -1 right, 0 none).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Slack {
    pub(super) angle: f64,
    pub(super) sides: Vec<f64>,
}

/// The taut route: top-view segments plus the climb into the plug.
#[derive(Debug, Clone)]
pub(super) struct RoutePlan {
    /// Height of the cable's start (the clamp exit), m.
    pub(super) start_z: f64,
    pub(super) segments: Vec<Segment>,
    pub(super) stretches: Vec<Stretch>,
    /// The climb from the approach point into the plug, in B.
    pub(super) plug_climb: Vec<Point3<f64>>,
    pub(super) plug_shell_in_board: Isometry3<f64>,
    pub(super) wraps: Vec<PivotWrap>,
}

pub(super) fn plan_route(fixtures: &[PlacedFixture]) -> Result<RoutePlan, GoalError> {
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
pub(super) fn plug_climb(connector: &PlacedFixture) -> (Vec<Point3<f64>>, f64) {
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
pub(super) struct Gap {
    pub(super) pieces: Vec<Piece>,
    pub(super) pivot_sweeps: Vec<f64>,
    pub(super) length: f64,
}

/// The shortest tangent path from `leave` through the pivots to `reach`,
/// over both sides of the leaving and reaching turns.
pub(super) fn best_gap(leave: &Anchor, pivots: &[(usize, Turn)], reach: &Anchor) -> Option<Gap> {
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

pub(super) fn gap_path(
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

impl RoutePlan {
    /// The top-view pieces of one segment with slack laid.
    pub(super) fn segment_pieces(&self, segment: usize, slack: Option<&Slack>) -> Vec<Piece> {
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
    pub(super) fn sample(&self, slack: Option<&Slack>) -> Vec<Point3<f64>> {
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

    pub(super) fn length(&self, slack: Option<&Slack>) -> f64 {
        polyline_length_m(&self.sample(slack))
    }
}
