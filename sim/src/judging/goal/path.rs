//! Top-view geometry of the goal layout: turns, tangents, pieces and the
//! slack bumps, sampled into points.

use super::*;

pub(super) fn left(v: Vector2<f64>) -> Vector2<f64> {
    Vector2::new(-v.y, v.x)
}

pub(super) fn heading(yaw: f64) -> Vector2<f64> {
    Vector2::new(yaw.cos(), yaw.sin())
}

/// A circle the cable turns on, with a direction: +1 counter-clockwise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Turn {
    pub(super) centre: Point2<f64>,
    pub(super) radius: f64,
    pub(super) dir: f64,
}

impl Turn {
    /// The turn through `p` heading `h`, to the side `side` (+1 left).
    pub(super) fn at_pose(p: Point2<f64>, h: Vector2<f64>, side: f64) -> Self {
        let radius = spec::goal_layout::BEND_RADIUS_M;
        Self {
            centre: p + left(h) * (radius * side),
            radius,
            dir: side,
        }
    }

    pub(super) fn angle_of(&self, p: &Point2<f64>) -> f64 {
        let d = p - self.centre;
        d.y.atan2(d.x)
    }

    /// Signed sweep from `a` to `b` going the turn's way, |sweep| in [0, 2 pi).
    pub(super) fn sweep(&self, a: &Point2<f64>, b: &Point2<f64>) -> f64 {
        let mut m = (self.dir * (self.angle_of(b) - self.angle_of(a))).rem_euclid(TAU);
        if m > TAU - 1e-7 {
            m = 0.0;
        }
        self.dir * m
    }
}

/// The common tangent leaving `a` in its direction and reaching `b` in its
/// direction: the two tangent points.
pub(super) fn tangent(a: &Turn, b: &Turn) -> Option<(Point2<f64>, Point2<f64>)> {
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
pub(super) enum Piece {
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
    pub(super) fn length(&self) -> f64 {
        match self {
            Piece::Line { a, b, .. } => (b - a).norm(),
            Piece::Arc { turn, sweep, .. } => turn.radius * sweep.abs(),
        }
    }
}

/// Lays a path piece by piece: a position and a heading.
pub(super) struct Turtle {
    pub(super) p: Point2<f64>,
    pub(super) h: Vector2<f64>,
    pub(super) pieces: Vec<Piece>,
}

impl Turtle {
    pub(super) fn straight(&mut self, len: f64) {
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
    pub(super) fn arc(&mut self, radius: f64, angle: f64) {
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
pub(super) fn bump_angle_limit(len: f64) -> f64 {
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
pub(super) fn bump(a: Point2<f64>, b: Point2<f64>, angle: f64, side: f64) -> Vec<Piece> {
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
pub(super) struct Sample2 {
    pub(super) p: Point2<f64>,
    pub(super) slot: bool,
}

pub(super) fn sample_pieces(pieces: &[Piece], out: &mut Vec<Sample2>) {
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
