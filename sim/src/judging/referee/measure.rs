//! What the referee measures on one snapshot: the wrap round a pivot, the
//! length in a slot's channel, the plug's depth, where the cable rests on a
//! fixture, and whether each fixture holds.

use nalgebra::{Point2, Point3, Vector2};

use cablebt_core::spec;
use cablebt_core::{FixtureType, WrapDirection};

use super::{Hold, R_CABLE, Referee, WrapMeasure};
use crate::snapshot::WorldSnapshot;

impl Referee {
    /// The cable around pivot `index`.
    pub fn wrap(&self, index: usize, snapshot: &WorldSnapshot) -> WrapMeasure {
        let zone = spec::referee::PIVOT_ZONE_RADIUS_M;
        let nodes: Vec<Point3<f64>> = snapshot
            .cable_centreline_in_board_m
            .iter()
            .map(|p| self.in_fixture(index, p))
            .collect();
        let closest_m = nodes
            .windows(2)
            .map(|w| segment_distance_to_origin(w[0].xy(), w[1].xy()))
            .fold(f64::INFINITY, f64::min);
        let arc = arc_lengths(&snapshot.cable_centreline_in_board_m);
        let mut best = WrapMeasure {
            turn_rad: 0.0,
            sweep_rad: 0.0,
            below_cap: true,
            closest_m,
            at_arc_m: 0.0,
        };
        let mut k = 0;
        let n_seg = nodes.len().saturating_sub(1);
        while k < n_seg {
            // A distance that is not a number (a diverged simulation) counts
            // as outside, so the pass below always advances.
            let d = segment_distance_to_origin(nodes[k].xy(), nodes[k + 1].xy());
            if d.is_nan() || d > zone {
                k += 1;
                continue;
            }
            // A pass: consecutive segments that come within the zone.
            let first = k;
            while k < n_seg && segment_distance_to_origin(nodes[k].xy(), nodes[k + 1].xy()) <= zone
            {
                k += 1;
            }
            let last = k - 1;
            let mut turn = 0.0;
            let mut sweep = 0.0;
            let mut below = true;
            for s in first..=last {
                let (a, b) = (nodes[s].xy(), nodes[s + 1].xy());
                sweep += signed_angle(a.coords, b.coords);
                if s > first {
                    let prev = nodes[s].xy() - nodes[s - 1].xy();
                    turn += signed_angle(prev, b - a);
                }
                for p in [nodes[s], nodes[s + 1]] {
                    if p.xy().coords.norm() <= zone && p.z >= spec::pivot::SHAFT_HEIGHT_M {
                        below = false;
                    }
                }
            }
            if turn.abs() > best.turn_rad.abs() {
                best = WrapMeasure {
                    turn_rad: turn,
                    sweep_rad: sweep,
                    below_cap: below,
                    closest_m,
                    at_arc_m: 0.5 * (arc[first] + arc[last + 1]),
                };
            }
        }
        best
    }

    /// Whether `m` winds in `direction` by at least `needed_rad`, below the cap.
    pub(super) fn wrap_holds(
        &self,
        m: &WrapMeasure,
        direction: WrapDirection,
        needed_rad: f64,
    ) -> bool {
        let sign = direction.sign();
        m.below_cap && m.sweep_rad * sign > 0.0 && m.turn_rad * sign >= needed_rad
    }

    /// The least wrap that meets a whole task's pivot `index`: its asked wrap
    /// (the goal layout's taut wrap) less the tolerance, but never less than
    /// the smaller of that wrap and [`spec::referee::PIVOT_TASK_MIN_ANGLE_RAD`],
    /// rad; and the asked wrap.
    pub fn task_needed_wrap_rad(&self, index: usize) -> (f64, f64) {
        let asked = self
            .task_wrap_rad(index)
            .unwrap_or(spec::referee::PIVOT_TASK_MIN_ANGLE_RAD);
        let needed = operation_needed_wrap_rad(asked)
            .max(asked.min(spec::referee::PIVOT_TASK_MIN_ANGLE_RAD));
        (needed, asked)
    }

    /// Length of x the centreline covers inside slot `index`'s channel, m.
    pub fn slot_inside_m(&self, index: usize, snapshot: &WorldSnapshot) -> f64 {
        self.slot_inside(index, snapshot).0
    }

    /// Length of x the centreline covers inside slot `index`'s channel, m, and
    /// the arc length (from the clamp exit) of the middle of that part, m.
    pub fn slot_inside(&self, index: usize, snapshot: &WorldSnapshot) -> (f64, Option<f64>) {
        let arc = arc_lengths(&snapshot.cable_centreline_in_board_m);
        let mut weighted_arc = (0.0, 0.0);
        let half = spec::slot::HALF_LENGTH_M;
        let lo = [-half, -spec::success::SLOT_MAX_ABS_Y_M, f64::NEG_INFINITY];
        let hi = [
            half,
            spec::success::SLOT_MAX_ABS_Y_M,
            spec::success::SLOT_MAX_Z_M,
        ];
        let mut intervals: Vec<(f64, f64)> = snapshot
            .cable_centreline_in_board_m
            .windows(2)
            .enumerate()
            .filter_map(|(k, w)| {
                let (a, b) = (self.in_fixture(index, &w[0]), self.in_fixture(index, &w[1]));
                let (p, q) = clip_segment(a, b, lo, hi)?;
                let mid_arc = arc[k] + (nalgebra::center(&p, &q) - a).norm();
                let weight = (q - p).norm();
                weighted_arc.0 += mid_arc * weight;
                weighted_arc.1 += weight;
                Some((p.x.min(q.x), p.x.max(q.x)))
            })
            .collect();
        intervals.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut covered = 0.0;
        let mut current: Option<(f64, f64)> = None;
        for (a, b) in intervals {
            match current {
                Some((ca, cb)) if a <= cb => current = Some((ca, cb.max(b))),
                Some((ca, cb)) => {
                    covered += cb - ca;
                    current = Some((a, b));
                }
                None => current = Some((a, b)),
            }
        }
        if let Some((ca, cb)) = current {
            covered += cb - ca;
        }
        let at_arc = (weighted_arc.1 > 0.0).then(|| weighted_arc.0 / weighted_arc.1);
        (covered, at_arc)
    }

    /// How deep the shell's tip is below connector `index`'s opening, m, and
    /// how far the worst shell point at or below the opening stands outside
    /// the opening's walls, m (negative: inside with that margin).
    pub fn insertion(&self, index: usize, snapshot: &WorldSnapshot) -> (f64, f64) {
        let top = spec::connector::HEIGHT_M;
        let (hx, hy) = (
            0.5 * spec::connector::RECEPTACLE_X_M,
            0.5 * spec::connector::RECEPTACLE_Y_M,
        );
        let [sx, sy, sl] = spec::plug::SHELL_SIZE_M;
        let fixture_from_shell =
            self.board_from_fixture[index].inverse() * snapshot.plug_shell_in_board;
        let corner = |x: f64, y: f64, z: f64| fixture_from_shell * Point3::new(x, y, z);
        let signs = [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)];
        let tips: Vec<Point3<f64>> = signs
            .iter()
            .map(|(a, b)| corner(a * 0.5 * sx, b * 0.5 * sy, 0.0))
            .collect();
        let backs: Vec<Point3<f64>> = signs
            .iter()
            .map(|(a, b)| corner(a * 0.5 * sx, b * 0.5 * sy, -sl))
            .collect();
        let depth = top - tips.iter().map(|p| p.z).fold(f64::NEG_INFINITY, f64::max);
        let mut outside = f64::NEG_INFINITY;
        let mut check = |p: &Point3<f64>| {
            outside = outside.max((p.x.abs() - hx).max(p.y.abs() - hy));
        };
        for (tip, back) in tips.iter().zip(&backs) {
            if tip.z <= top {
                check(tip);
            }
            // Where the shell's long edge crosses the opening's plane.
            if (tip.z - top) * (back.z - top) < 0.0 {
                let t = (top - tip.z) / (back.z - tip.z);
                check(&(tip + (back - tip) * t));
            }
        }
        (depth, outside)
    }

    /// Whether fixture `index` holds in `snapshot`, as the whole task asks.
    pub fn holds(&self, index: usize, snapshot: &WorldSnapshot) -> Hold {
        let f = &self.fixtures[index];
        match f.kind {
            FixtureType::Start => Hold {
                holds: true,
                at_arc_m: Some(0.0),
                detail: "the cable's end is clamped".into(),
            },
            FixtureType::Pivot => {
                let direction = f.wrap.unwrap_or(WrapDirection::Ccw);
                let (needed, asked) = self.task_needed_wrap_rad(index);
                let m = self.wrap(index, snapshot);
                let holds = self.wrap_holds(&m, direction, needed);
                Hold {
                    holds,
                    at_arc_m: holds.then_some(m.at_arc_m),
                    detail: describe_wrap(&m, direction, needed, asked),
                }
            }
            FixtureType::Slot => {
                let (inside, at_arc) = self.slot_inside(index, snapshot);
                let holds = inside >= spec::success::SLOT_MIN_INSIDE_LENGTH_M;
                Hold {
                    holds,
                    at_arc_m: at_arc.filter(|_| holds),
                    detail: format!(
                        "the cable lies in the channel over {:.1} mm of the {:.0} mm needed",
                        inside * 1e3,
                        spec::success::SLOT_MIN_INSIDE_LENGTH_M * 1e3
                    ),
                }
            }
            FixtureType::Connector => {
                let (depth, outside) = self.insertion(index, snapshot);
                let deep = depth >= spec::success::INSERT_MIN_DEPTH_M;
                let inside = outside <= spec::referee::INSERT_WALL_TOLERANCE_M;
                let length = arc_lengths(&snapshot.cable_centreline_in_board_m)
                    .last()
                    .copied()
                    .unwrap_or(0.0);
                Hold {
                    holds: deep && inside,
                    at_arc_m: (deep && inside).then_some(length),
                    detail: if outside > spec::connector::RECEPTACLE_X_M {
                        format!(
                            "the shell is not at the receptacle ({:.0} mm outside its opening)",
                            outside * 1e3
                        )
                    } else if inside || depth < 0.0 {
                        format!(
                            "the shell's tip is {:.1} mm deep in the receptacle, {:.0} mm needed",
                            depth * 1e3,
                            spec::success::INSERT_MIN_DEPTH_M * 1e3
                        )
                    } else {
                        format!(
                            "the shell is {:.1} mm deep but {:.1} mm outside the receptacle's walls",
                            depth * 1e3,
                            outside * 1e3
                        )
                    },
                }
            }
        }
    }

    /// Where the cable rests on top of a fixture in `snapshot` (caught on a
    /// cap, a wall, a box): the fixture's index and a description. The last
    /// few centimetres at the plug are not counted on the connector.
    pub fn snag(&self, snapshot: &WorldSnapshot) -> Option<(usize, String)> {
        let tol = spec::referee::SNAG_HEIGHT_TOLERANCE_M;
        let c = &snapshot.cable_centreline_in_board_m;
        let total: f64 = c.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
        let mut s = 0.0;
        for (k, p) in c.iter().enumerate() {
            if k > 0 {
                s += (c[k] - c[k - 1]).norm();
            }
            for (index, f) in self.fixtures.iter().enumerate() {
                let q = self.in_fixture(index, p);
                let on = |top: f64| q.z >= top + R_CABLE - tol && q.z <= top + R_CABLE + 0.004;
                let hit = match f.kind {
                    FixtureType::Pivot => (q.xy().coords.norm() <= spec::pivot::CAP_RADIUS_M
                        && on(spec::pivot::CAP_TOP_M))
                    .then_some("the cable rests on the cap"),
                    FixtureType::Slot => {
                        let wall = q.x.abs() <= spec::slot::HALF_LENGTH_M
                            && q.y.abs() >= spec::slot::WALL_INNER_Y_M
                            && q.y.abs() <= spec::slot::WALL_OUTER_Y_M;
                        (wall && on(spec::slot::WALL_HEIGHT_M))
                            .then_some("the cable lies on a wall's top")
                    }
                    FixtureType::Start => {
                        let [hx, hy, _] = spec::start::HALF_EXTENTS_M;
                        (s > 0.01
                            && q.x.abs() <= hx
                            && q.y.abs() <= hy
                            && on(spec::start::HEIGHT_M))
                        .then_some("the cable lies on the clamp's top")
                    }
                    FixtureType::Connector => {
                        let [hx, hy] = spec::connector::HALF_EXTENTS_M;
                        (total - s > 0.03
                            && q.x.abs() <= hx
                            && q.y.abs() <= hy
                            && on(spec::connector::HEIGHT_M))
                        .then_some("the cable lies on the housing's top")
                    }
                };
                if let Some(what) = hit {
                    return Some((index, format!("{what} of {} at {:.3} m along it", f.id, s)));
                }
            }
        }
        None
    }

    /// Closest horizontal distance of the centreline to fixture `index`'s
    /// centre line (a pivot's axis, a slot's channel axis), m.
    pub(super) fn closest_approach(&self, index: usize, snapshot: &WorldSnapshot) -> f64 {
        let f = &self.fixtures[index];
        snapshot
            .cable_centreline_in_board_m
            .iter()
            .map(|p| {
                let q = self.in_fixture(index, p);
                match f.kind {
                    FixtureType::Slot => {
                        let dx = (q.x.abs() - spec::slot::HALF_LENGTH_M).max(0.0);
                        dx.hypot(q.y)
                    }
                    _ => q.xy().coords.norm(),
                }
            })
            .fold(f64::INFINITY, f64::min)
    }
}

/// The least wrap that meets an operation asking `asked_rad`, rad.
pub(super) fn operation_needed_wrap_rad(asked_rad: f64) -> f64 {
    asked_rad - spec::referee::PIVOT_ANGLE_TOLERANCE_RAD
}

/// Arc length from the first point to each point of a polyline, m.
pub(super) fn arc_lengths(points: &[Point3<f64>]) -> Vec<f64> {
    let mut acc = 0.0;
    let mut out = Vec::with_capacity(points.len());
    for (k, p) in points.iter().enumerate() {
        if k > 0 {
            acc += (p - points[k - 1]).norm();
        }
        out.push(acc);
    }
    out
}

pub(super) fn describe_wrap(
    m: &WrapMeasure,
    direction: WrapDirection,
    needed: f64,
    asked: f64,
) -> String {
    let dir = match direction {
        WrapDirection::Ccw => "counter-clockwise",
        WrapDirection::Cw => "clockwise",
    };
    let wrapped = (m.turn_rad * direction.sign()).to_degrees();
    let side = if m.sweep_rad * direction.sign() > 0.0 || m.turn_rad == 0.0 {
        ""
    } else {
        ", on the wrong side of the peg"
    };
    let cap = if m.below_cap { "" } else { ", over the cap" };
    format!(
        "the cable turns {wrapped:.1} deg {dir} at the peg, {:.1} deg needed ({:.1} asked){side}{cap} (closest {:.1} mm)",
        needed.to_degrees(),
        asked.to_degrees(),
        m.closest_m * 1e3
    )
}

/// Signed angle from `a` to `b`, rad, in (-pi, pi].
fn signed_angle(a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    (a.x * b.y - a.y * b.x).atan2(a.dot(&b))
}

/// Distance from the origin to the segment a-b, m.
fn segment_distance_to_origin(a: Point2<f64>, b: Point2<f64>) -> f64 {
    let d = b - a;
    let len2 = d.norm_squared();
    let t = if len2 > 0.0 {
        (-(a.coords.dot(&d)) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + d * t).coords.norm()
}

/// The part of segment a-b inside the box [lo, hi] (Liang-Barsky).
fn clip_segment(
    a: Point3<f64>,
    b: Point3<f64>,
    lo: [f64; 3],
    hi: [f64; 3],
) -> Option<(Point3<f64>, Point3<f64>)> {
    let d = b - a;
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    for axis in 0..3 {
        let (p, q0, q1) = (d[axis], a[axis] - lo[axis], hi[axis] - a[axis]);
        for (p, q) in [(-p, q0), (p, q1)] {
            if p == 0.0 {
                if q < 0.0 {
                    return None;
                }
            } else {
                let r = q / p;
                if p < 0.0 {
                    t0 = t0.max(r);
                } else {
                    t1 = t1.min(r);
                }
            }
        }
    }
    (t0 <= t1).then(|| (a + d * t0, a + d * t1))
}
