//! Laying the slack: bump sides, room to fixtures and board edges, and the
//! shared bump angle.

use super::*;

impl RoutePlan {
    /// Lays the slack so the centreline is `cable_m` long: chooses the bump
    /// sides and solves the shared bump angle. `None` when the taut route
    /// already is that long.
    pub(super) fn place_slack(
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
    pub(super) fn better_side(
        &self,
        i: usize,
        slack: &Slack,
        obstacles: &[Obstacle],
    ) -> (f64, f64) {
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
    pub(super) fn stretch_room(&self, i: usize, slack: &Slack, obstacles: &[Obstacle]) -> f64 {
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

    pub(super) fn stretch_index(&self, segment: usize, piece: usize) -> Option<usize> {
        self.stretches
            .iter()
            .position(|st| st.segment == segment && st.piece == piece)
    }

    /// The least room the whole top-view path leaves, m: to the board's edges
    /// and to fixtures a segment does not touch, beyond the cable's radius and
    /// the slack clearance; to the fixtures it touches, beyond the cable's
    /// radius (the clamp's face excepted). Negative where it does not fit.
    pub(super) fn room(&self, slack: Option<&Slack>, obstacles: &[Obstacle]) -> f64 {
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
pub(super) fn points_room(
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
pub(super) fn signed_distance(footprint: &Footprint, p: &Point2<f64>) -> f64 {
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
pub(super) struct Obstacle {
    pub(super) fixture: usize,
    pub(super) footprint: Footprint,
    /// A pivot's cap: the cable may pass under it at its own pivot.
    pub(super) cap: bool,
}

/// The START box, the slot walls, the pivot shafts and caps (a cable passes
/// under a cap only at its own pivot), the connector housing.
pub(super) fn obstacles(fixtures: &[PlacedFixture]) -> Vec<Obstacle> {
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
pub(super) fn solve_angle(length: impl Fn(f64) -> f64, target: f64) -> Option<f64> {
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
