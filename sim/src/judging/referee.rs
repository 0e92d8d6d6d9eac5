//! The referee: judges operations and whole tasks from the physical state alone.
//!
//! Everything here reads [`WorldSnapshot`]s and the scenario's placed fixtures
//! (their actual poses), never anything a controller says. The rules are the
//! spec's "When an operation has succeeded"; the tolerances and windows it
//! leaves open are in `cablebt_core::spec::referee`; `sim/README.md`
//! ("Referee") documents the rules and the failure classification.
//!
//! # What "holds" means for each fixture (on one snapshot)
//! - START: always (the cable's end is clamped).
//! - PIVOT: where the centreline passes within the cap's radius of the shaft
//!   axis (the zone the cap covers), its heading turns in the wrap direction by
//!   at least the asked angle while sweeping round the axis that same way, and
//!   every node in that zone is below the cap (z < 0.036). For a whole task the
//!   angle asked is the goal layout's taut wrap less 30 degrees (at least 15).
//! - SLOT: in the slot's frame F, the parts of the centreline with |x| <= 0.025,
//!   |y| <= 0.0023 and z <= 0.022 cover at least 0.040 of x.
//! - CONNECTOR: the shell's tip is at least 0.010 below the receptacle's
//!   opening, and the tip's corners and the shell's edges where they cross the
//!   opening's plane lie inside the opening (0.2 mm tolerance).

use nalgebra::{Isometry3, Point2, Point3, Vector2};

use cablebt_core::frames::board_from_fixture;
use cablebt_core::spec;
use cablebt_core::{FixtureType, WrapDirection};

use crate::judging::goal::taut_pivot_wraps;
use crate::snapshot::{PlacedFixture, Scenario, WorldSnapshot};

/// What one operation was asked to do, as the referee judges it.
#[derive(Debug, Clone, PartialEq)]
pub enum OperationGoal {
    /// Slide the grasp along the cable by this arc length, m (positive toward
    /// the plug).
    Follow {
        /// The asked arc length, m.
        arc_length_m: f64,
    },
    /// Wrap the cable around a pivot.
    Pivot {
        /// The pivot's id.
        fixture_id: String,
        /// The wrap direction asked.
        direction: WrapDirection,
        /// The least wrap asked, rad.
        angle_rad: f64,
    },
    /// Press the cable into a slot.
    Slot {
        /// The slot's id.
        fixture_id: String,
    },
    /// Insert the plug into the connector.
    Insert {
        /// The connector's id.
        fixture_id: String,
    },
}

/// The paper's failure modes (Table II).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FailureMode {
    /// A: the connector insertion failed.
    InsertionFailed,
    /// B: the cable got stuck: caught on a fixture, or the grasp could not
    /// make progress.
    CableStuck,
    /// C: the cable escaped from a fixture it had been routed through.
    CableEscaped,
    /// D: accumulated motion error: the cable was lost from the fingers, or
    /// ended away from the route.
    MotionError,
}

impl FailureMode {
    /// The paper's letter for the mode.
    pub fn letter(self) -> char {
        match self {
            Self::InsertionFailed => 'A',
            Self::CableStuck => 'B',
            Self::CableEscaped => 'C',
            Self::MotionError => 'D',
        }
    }
}

impl std::fmt::Display for FailureMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let name = match self {
            Self::InsertionFailed => "connector insertion failed",
            Self::CableStuck => "cable stuck",
            Self::CableEscaped => "cable escaped from a fixture",
            Self::MotionError => "accumulated motion error",
        };
        write!(f, "{} ({name})", self.letter())
    }
}

/// A failure: its mode and a one-line reason.
pub type Failure = (FailureMode, String);

/// The verdict on one operation.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    /// Whether the operation did what was asked (and no fixture that held
    /// before it was lost).
    pub success: bool,
    /// Why not, when it failed.
    pub failure: Option<Failure>,
    /// What was measured, one line.
    pub detail: String,
}

/// One fixture at the end of a task.
#[derive(Debug, Clone, PartialEq)]
pub struct FixtureVerdict {
    /// The fixture's id.
    pub id: String,
    /// Its kind.
    pub kind: FixtureType,
    /// Whether it holds in the final state.
    pub holds: bool,
    /// When it first held for [`spec::referee::HOLD_CONFIRM_S`] (or in the
    /// final state), s; `None` if never.
    pub first_held_s: Option<f64>,
    /// What was measured in the final state, one line.
    pub detail: String,
}

/// The verdict on a whole task.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskVerdict {
    /// Whether every fixture of the route holds at once in the final state.
    pub success: bool,
    /// Every fixture of the route, in order.
    pub per_fixture: Vec<FixtureVerdict>,
    /// The failure, filed under one mode, when it failed.
    pub failure: Option<Failure>,
}

/// Why the referee cannot judge.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RefereeError {
    /// The goal names a fixture the scenario does not have, or one of the
    /// wrong kind.
    #[error("no {kind} fixture with id {id:?} in the scenario")]
    UnknownFixture {
        /// The id asked for.
        id: String,
        /// The kind the operation needs.
        kind: &'static str,
    },
    /// There is no snapshot to judge.
    #[error("no snapshot after the operation to judge")]
    NoHistory,
}

impl RefereeError {
    /// Coarse class: every referee error is a bad request.
    pub fn kind(&self) -> RefereeErrorKind {
        RefereeErrorKind::BadRequest
    }
}

/// Coarse classes of [`RefereeError`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RefereeErrorKind {
    /// The request does not fit the scenario or carries no data.
    BadRequest,
}

/// How a fixture stands in one snapshot.
#[derive(Debug, Clone, PartialEq)]
pub struct Hold {
    /// Whether the fixture's rule is met.
    pub holds: bool,
    /// What was measured, one line.
    pub detail: String,
}

/// The cable around one pivot in one snapshot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WrapMeasure {
    /// Heading change of the centreline across the pivot's zone, rad, signed
    /// (+ counter-clockwise), of the zone pass that turns most.
    pub turn_rad: f64,
    /// Angle the centreline sweeps about the shaft axis across that pass, rad,
    /// signed.
    pub sweep_rad: f64,
    /// Whether every node of that pass is below the cap.
    pub below_cap: bool,
    /// Closest horizontal distance of the centreline to the shaft axis, m.
    pub closest_m: f64,
}

/// The referee of one scenario.
#[derive(Debug, Clone)]
pub struct Referee {
    fixtures: Vec<PlacedFixture>,
    board_from_fixture: Vec<Isometry3<f64>>,
    /// Whole-task wrap asked of each fixture (pivots only), rad.
    task_wrap_rad: Vec<Option<f64>>,
}

const R_CABLE: f64 = 0.5 * spec::cable::DIAMETER_M;

impl Referee {
    /// A referee for `scenario`'s placed fixtures.
    pub fn new(scenario: &Scenario) -> Self {
        let fixtures = scenario.fixtures.clone();
        let taut = taut_pivot_wraps(scenario).unwrap_or_default();
        let task_wrap_rad = (0..fixtures.len())
            .map(|i| {
                (fixtures[i].kind == FixtureType::Pivot).then(|| {
                    let goal = taut
                        .iter()
                        .find(|w| w.fixture_index == i)
                        .map_or(0.0, |w| w.angle_rad);
                    (goal - spec::referee::PIVOT_TASK_ANGLE_SLACK_RAD)
                        .max(spec::referee::PIVOT_TASK_MIN_ANGLE_RAD)
                })
            })
            .collect();
        Self {
            board_from_fixture: fixtures
                .iter()
                .map(|f| board_from_fixture(&f.actual_pose))
                .collect(),
            fixtures,
            task_wrap_rad,
        }
    }

    /// The placed fixtures, in route order.
    pub fn fixtures(&self) -> &[PlacedFixture] {
        &self.fixtures
    }

    fn find(&self, id: &str, kind: FixtureType) -> Result<usize, RefereeError> {
        self.fixtures
            .iter()
            .position(|f| f.id == id && f.kind == kind)
            .ok_or_else(|| RefereeError::UnknownFixture {
                id: id.to_owned(),
                kind: kind.name(),
            })
    }

    fn in_fixture(&self, index: usize, p: &Point3<f64>) -> Point3<f64> {
        self.board_from_fixture[index].inverse_transform_point(p)
    }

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
        let mut best = WrapMeasure {
            turn_rad: 0.0,
            sweep_rad: 0.0,
            below_cap: true,
            closest_m,
        };
        let mut k = 0;
        let n_seg = nodes.len().saturating_sub(1);
        while k < n_seg {
            if segment_distance_to_origin(nodes[k].xy(), nodes[k + 1].xy()) > zone {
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
                };
            }
        }
        best
    }

    fn wrap_holds(&self, m: &WrapMeasure, direction: WrapDirection, angle_rad: f64) -> bool {
        let sign = direction.sign();
        m.below_cap
            && m.sweep_rad * sign > 0.0
            && m.turn_rad * sign >= angle_rad - spec::referee::PIVOT_ANGLE_TOLERANCE_RAD
    }

    /// Length of x the centreline covers inside slot `index`'s channel, m.
    pub fn slot_inside_m(&self, index: usize, snapshot: &WorldSnapshot) -> f64 {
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
            .filter_map(|w| {
                let (a, b) = (self.in_fixture(index, &w[0]), self.in_fixture(index, &w[1]));
                clip_segment(a, b, lo, hi).map(|(p, q)| (p.x.min(q.x), p.x.max(q.x)))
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
        covered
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
                detail: "the cable's end is clamped".into(),
            },
            FixtureType::Pivot => {
                let direction = f.wrap.unwrap_or(WrapDirection::Ccw);
                let asked =
                    self.task_wrap_rad[index].unwrap_or(spec::referee::PIVOT_TASK_MIN_ANGLE_RAD);
                let m = self.wrap(index, snapshot);
                Hold {
                    holds: self.wrap_holds(&m, direction, asked),
                    detail: describe_wrap(&m, direction, asked),
                }
            }
            FixtureType::Slot => {
                let inside = self.slot_inside_m(index, snapshot);
                Hold {
                    holds: inside >= spec::success::SLOT_MIN_INSIDE_LENGTH_M,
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
                Hold {
                    holds: deep && inside,
                    detail: if inside || depth < 0.0 {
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

    /// Judges one operation from the state `before` it and every snapshot
    /// during and after it (`history`, in time order; the last is the state it
    /// is judged on).
    pub fn judge_operation(
        &self,
        goal: &OperationGoal,
        before: &WorldSnapshot,
        history: &[WorldSnapshot],
    ) -> Result<Verdict, RefereeError> {
        let after = history.last().ok_or(RefereeError::NoHistory)?;
        let target = match goal {
            OperationGoal::Follow { .. } => None,
            OperationGoal::Pivot { fixture_id, .. } => {
                Some(self.find(fixture_id, FixtureType::Pivot)?)
            }
            OperationGoal::Slot { fixture_id } => Some(self.find(fixture_id, FixtureType::Slot)?),
            OperationGoal::Insert { fixture_id } => {
                Some(self.find(fixture_id, FixtureType::Connector)?)
            }
        };
        let (own, detail) = match goal {
            OperationGoal::Follow { arc_length_m } => {
                self.judge_follow(*arc_length_m, before, history)
            }
            OperationGoal::Pivot {
                direction,
                angle_rad,
                ..
            } => self.judge_pivot(target.unwrap_or(0), *direction, *angle_rad, history),
            OperationGoal::Slot { .. } => self.judge_slot(target.unwrap_or(0), history),
            OperationGoal::Insert { .. } => {
                let index = target.unwrap_or(0);
                let hold = self.holds(index, after);
                let failure =
                    (!hold.holds).then(|| (FailureMode::InsertionFailed, hold.detail.clone()));
                (failure, hold.detail)
            }
        };
        // A fixture that held before the operation and no longer does: C.
        let escaped = (0..self.fixtures.len())
            .filter(|&i| Some(i) != target && self.fixtures[i].kind != FixtureType::Start)
            .find(|&i| self.holds(i, before).holds && !self.holds(i, after).holds);
        let failure = match escaped {
            Some(i) => Some((
                FailureMode::CableEscaped,
                format!(
                    "{} {} held before the operation but not after: {}",
                    self.fixtures[i].kind.name().to_lowercase(),
                    self.fixtures[i].id,
                    self.holds(i, after).detail
                ),
            )),
            None => own,
        };
        Ok(Verdict {
            success: failure.is_none(),
            failure,
            detail,
        })
    }

    fn judge_follow(
        &self,
        asked_m: f64,
        before: &WorldSnapshot,
        history: &[WorldSnapshot],
    ) -> (Option<Failure>, String) {
        let Some(s0) = before.grasped_arc_length_m else {
            let why = "the fingers did not hold the cable when the follow began".to_owned();
            return (Some((FailureMode::MotionError, why.clone())), why);
        };
        if let Some(lost) = history.iter().find(|s| s.grasped_arc_length_m.is_none()) {
            let why = format!("the cable left the fingers at t = {:.2} s", lost.time_s);
            return (Some((FailureMode::MotionError, why.clone())), why);
        }
        let s1 = history
            .last()
            .and_then(|s| s.grasped_arc_length_m)
            .unwrap_or(s0);
        let moved = (s1 - s0) * asked_m.signum();
        let detail = format!(
            "the grasp moved {:.1} mm along the cable of {:.1} mm asked",
            moved * 1e3,
            asked_m.abs() * 1e3
        );
        if moved >= asked_m.abs() - spec::referee::FOLLOW_ARC_TOLERANCE_M {
            return (None, detail);
        }
        let stop = history.iter().any(|s| s.protective_stop);
        let why = if stop {
            format!("{detail}; the arm stopped protectively")
        } else {
            format!("{detail}: the grasp could not make progress")
        };
        (Some((FailureMode::CableStuck, why)), detail)
    }

    fn judge_pivot(
        &self,
        index: usize,
        direction: WrapDirection,
        angle_rad: f64,
        history: &[WorldSnapshot],
    ) -> (Option<Failure>, String) {
        let id = &self.fixtures[index].id;
        let measures: Vec<WrapMeasure> = history.iter().map(|s| self.wrap(index, s)).collect();
        let ok: Vec<bool> = measures
            .iter()
            .map(|m| self.wrap_holds(m, direction, angle_rad))
            .collect();
        let Some(last) = measures.last() else {
            return (None, String::new());
        };
        let detail = describe_wrap(last, direction, angle_rad);
        // Stays so after release: every released snapshot after the wrap first
        // held must hold too.
        let first = ok.iter().position(|h| *h);
        let slipped = first.and_then(|f| {
            (f..history.len()).find(|&k| history[k].grasped_arc_length_m.is_none() && !ok[k])
        });
        let held_at_end = ok.last().copied().unwrap_or(false);
        if held_at_end && slipped.is_none() {
            return (None, detail);
        }
        let refs: Vec<&WorldSnapshot> = history.iter().collect();
        let failure = match (first, slipped) {
            (_, Some(k)) => (
                FailureMode::CableEscaped,
                format!(
                    "the cable wrapped pivot {id} but came off after release (t = {:.2} s): {detail}",
                    history[k].time_s
                ),
            ),
            (Some(k), None) => (
                FailureMode::CableEscaped,
                format!(
                    "the cable wrapped pivot {id} at t = {:.2} s but not at the end: {detail}",
                    history[k].time_s
                ),
            ),
            (None, None) => self.not_held(index, &refs, &detail),
        };
        (Some(failure), detail)
    }

    fn judge_slot(&self, index: usize, history: &[WorldSnapshot]) -> (Option<Failure>, String) {
        let Some(after) = history.last() else {
            return (None, String::new());
        };
        let hold = self.holds(index, after);
        if hold.holds {
            return (None, hold.detail);
        }
        let earlier = history.iter().position(|s| self.holds(index, s).holds);
        let failure = match earlier {
            Some(k) => (
                FailureMode::CableEscaped,
                format!(
                    "the cable was in slot {} at t = {:.2} s but not at the end: {}",
                    self.fixtures[index].id, history[k].time_s, hold.detail
                ),
            ),
            None => {
                let refs: Vec<&WorldSnapshot> = history.iter().collect();
                self.not_held(index, &refs, &hold.detail)
            }
        };
        (Some(failure), hold.detail)
    }

    /// Files a routing fixture that never held: B where the cable is caught
    /// on a fixture, partly in, or the arm stopped protectively; D where it is
    /// far away or was lost.
    fn not_held(&self, index: usize, history: &[&WorldSnapshot], detail: &str) -> Failure {
        let f = &self.fixtures[index];
        let name = format!("{} {}", f.kind.name().to_lowercase(), f.id);
        let Some(last) = history.last().copied() else {
            return (
                FailureMode::MotionError,
                format!("{name}: nothing to judge"),
            );
        };
        if let Some((_, snag)) = self.snag(last) {
            return (
                FailureMode::CableStuck,
                format!("{name} does not hold: {snag}"),
            );
        }
        if history.iter().any(|s| s.protective_stop) {
            return (
                FailureMode::CableStuck,
                format!("{name} does not hold ({detail}); the arm stopped protectively"),
            );
        }
        let closest = history
            .iter()
            .map(|s| self.closest_approach(index, s))
            .fold(f64::INFINITY, f64::min);
        if f.kind == FixtureType::Slot {
            let inside = self.slot_inside_m(index, last);
            if inside > 0.005 {
                return (
                    FailureMode::CableStuck,
                    format!(
                        "{name}: the cable went in over {:.1} mm only, caught at the channel",
                        inside * 1e3
                    ),
                );
            }
        }
        if let Some(lost) = lost_grasp(history) {
            return (
                FailureMode::MotionError,
                format!(
                    "{name} does not hold ({detail}); the cable left the fingers at t = {lost:.2} s"
                ),
            );
        }
        if closest > spec::referee::FAR_FROM_FIXTURE_M {
            (
                FailureMode::MotionError,
                format!(
                    "the cable never came within {:.0} mm of {name} (closest {:.0} mm)",
                    spec::referee::FAR_FROM_FIXTURE_M * 1e3,
                    closest * 1e3
                ),
            )
        } else {
            (
                FailureMode::MotionError,
                format!("{name} does not hold: {detail}"),
            )
        }
    }

    /// Closest horizontal distance of the centreline to fixture `index`'s
    /// centre line (a pivot's axis, a slot's channel axis), m.
    fn closest_approach(&self, index: usize, snapshot: &WorldSnapshot) -> f64 {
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

    /// Judges a whole task from its final state and the snapshots before it
    /// (time order; `final_state` may also be the last of them).
    pub fn judge_task(
        &self,
        final_state: &WorldSnapshot,
        history: &[WorldSnapshot],
    ) -> TaskVerdict {
        let mut all: Vec<&WorldSnapshot> = history.iter().collect();
        if all.last().is_none_or(|s| *s != final_state) {
            all.push(final_state);
        }
        let per_fixture: Vec<FixtureVerdict> = (0..self.fixtures.len())
            .map(|i| {
                let end = self.holds(i, final_state);
                FixtureVerdict {
                    id: self.fixtures[i].id.clone(),
                    kind: self.fixtures[i].kind,
                    holds: end.holds,
                    first_held_s: self.first_confirmed(i, &all),
                    detail: end.detail,
                }
            })
            .collect();
        let success = per_fixture.iter().all(|f| f.holds);
        let failure = if success {
            None
        } else {
            Some(self.classify(&per_fixture, &all))
        };
        TaskVerdict {
            success,
            per_fixture,
            failure,
        }
    }

    /// When fixture `index` first held for the confirmation window (or in the
    /// final snapshot), s.
    fn first_confirmed(&self, index: usize, all: &[&WorldSnapshot]) -> Option<f64> {
        let mut since: Option<f64> = None;
        for (k, s) in all.iter().enumerate() {
            if self.holds(index, s).holds {
                let t0 = *since.get_or_insert(s.time_s);
                if s.time_s - t0 >= spec::referee::HOLD_CONFIRM_S || k + 1 == all.len() {
                    return Some(t0);
                }
            } else {
                since = None;
            }
        }
        None
    }

    fn classify(&self, per_fixture: &[FixtureVerdict], all: &[&WorldSnapshot]) -> Failure {
        let routing = |f: &FixtureVerdict| matches!(f.kind, FixtureType::Pivot | FixtureType::Slot);
        let name = |f: &FixtureVerdict| format!("{} {}", f.kind.name().to_lowercase(), f.id);
        // C: a routing fixture that held (confirmed) no longer does.
        if let Some(f) = per_fixture
            .iter()
            .find(|f| routing(f) && !f.holds && f.first_held_s.is_some())
        {
            return (
                FailureMode::CableEscaped,
                format!(
                    "{} held from t = {:.2} s but not at the end: {}",
                    name(f),
                    f.first_held_s.unwrap_or(0.0),
                    f.detail
                ),
            );
        }
        // A: everything routed, the plug is not in.
        let first_unheld = per_fixture.iter().position(|f| routing(f) && !f.holds);
        let Some(index) = first_unheld else {
            let conn = per_fixture
                .iter()
                .find(|f| f.kind == FixtureType::Connector && !f.holds);
            let (id, detail) = conn.map_or(("?", ""), |f| (f.id.as_str(), f.detail.as_str()));
            let was_in = conn.is_some_and(|f| f.first_held_s.is_some());
            let how = if was_in {
                "was inserted but came out"
            } else {
                "insertion failed"
            };
            return (
                FailureMode::InsertionFailed,
                format!("connector {id} {how}: {detail}"),
            );
        };
        // B or D for the first routing fixture that never held.
        self.not_held(index, all, &per_fixture[index].detail)
    }
}

fn describe_wrap(m: &WrapMeasure, direction: WrapDirection, asked: f64) -> String {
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
        "the cable turns {wrapped:.0} deg {dir} at the peg of {:.0} deg asked{side}{cap} (closest {:.1} mm)",
        asked.to_degrees(),
        m.closest_m * 1e3
    )
}

/// When the cable last left the fingers without the fingers opening (a slip
/// or drop rather than a release), s.
fn lost_grasp(history: &[&WorldSnapshot]) -> Option<f64> {
    history.windows(2).rev().find_map(|w| {
        let slipped = w[0].grasped_arc_length_m.is_some()
            && w[1].grasped_arc_length_m.is_none()
            && w[1].gripper_width_m <= w[0].gripper_width_m + 1e-4;
        slipped.then_some(w[1].time_s)
    })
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

/// Judges one operation of `scenario` (see [`Referee::judge_operation`]).
pub fn judge_operation(
    scenario: &Scenario,
    goal: &OperationGoal,
    before: &WorldSnapshot,
    history: &[WorldSnapshot],
) -> Result<Verdict, RefereeError> {
    Referee::new(scenario).judge_operation(goal, before, history)
}

/// Judges the whole task of `scenario` (see [`Referee::judge_task`]).
pub fn judge_task(
    scenario: &Scenario,
    final_state: &WorldSnapshot,
    history: &[WorldSnapshot],
) -> TaskVerdict {
    Referee::new(scenario).judge_task(final_state, history)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::judging::goal::goal_layout;
    use crate::judging::goal::tests::{nominal_scenario, sample_task};
    use nalgebra::{Translation3, UnitQuaternion, Vector3};
    use std::f64::consts::PI;

    // The sample task: start, p1 (CCW) at (0.20, 0.12), s1 slot at (0.25, 0.27)
    // yaw 1.2, p2 (CW) at (0.40, 0.37), conn at (0.53, 0.16) yaw -0.9.
    const P1: usize = 1;
    const S1: usize = 2;
    const P2: usize = 3;
    const CONN: usize = 4;

    fn snapshot(centreline: Vec<Point3<f64>>, plug: Isometry3<f64>, t: f64) -> WorldSnapshot {
        WorldSnapshot {
            time_s: t,
            cable_centreline_in_board_m: centreline,
            plug_shell_in_board: plug,
            tcp_in_board: Isometry3::translation(0.3, 0.2, 0.2),
            gripper_width_m: 0.03,
            grasped_arc_length_m: None,
            pad_contact: Default::default(),
            protective_stop: false,
        }
    }

    struct Fixture {
        scenario: Scenario,
        referee: Referee,
        goal: WorldSnapshot,
    }

    fn setup() -> Fixture {
        let scenario = nominal_scenario(sample_task());
        let layout = goal_layout(&scenario).unwrap();
        let goal = snapshot(
            layout.centreline_in_board_m,
            layout.plug_shell_in_board,
            10.0,
        );
        Fixture {
            referee: Referee::new(&scenario),
            scenario,
            goal,
        }
    }

    /// A cable wrapping a circle: in along a tangent, round by `sweep` (signed,
    /// + counter-clockwise), out along a tangent, 2 mm point spacing, at height z.
    fn wrap_path(
        centre: Point2<f64>,
        start_angle: f64,
        sweep: f64,
        radius: f64,
        z: f64,
    ) -> Vec<Point3<f64>> {
        let dir = sweep.signum();
        let on = |a: f64| centre + Vector2::new(a.cos(), a.sin()) * radius;
        let tangent = |a: f64| Vector2::new(-a.sin(), a.cos()) * dir;
        let mut pts = Vec::new();
        let (a0, a1) = (start_angle, start_angle + sweep);
        for k in (1..=25).rev() {
            let p = on(a0) - tangent(a0) * (0.002 * f64::from(k));
            pts.push(Point3::new(p.x, p.y, z));
        }
        let n = ((radius * sweep.abs()) / 0.002).ceil() as usize;
        for k in 0..=n {
            let p = on(a0 + sweep * k as f64 / n as f64);
            pts.push(Point3::new(p.x, p.y, z));
        }
        for k in 1..=25 {
            let p = on(a1) + tangent(a1) * (0.002 * f64::from(k));
            pts.push(Point3::new(p.x, p.y, z));
        }
        pts
    }

    fn pivot_centre(f: &Fixture, i: usize) -> Point2<f64> {
        let p = f.scenario.fixtures[i].actual_pose;
        Point2::new(p.x, p.y)
    }

    fn plug_of(f: &Fixture) -> Isometry3<f64> {
        f.goal.plug_shell_in_board
    }

    fn pivot_goal(direction: WrapDirection, deg: f64) -> OperationGoal {
        OperationGoal::Pivot {
            fixture_id: "p1".into(),
            direction,
            angle_rad: deg.to_radians(),
        }
    }

    fn mode(v: &Verdict) -> Option<FailureMode> {
        v.failure.as_ref().map(|f| f.0)
    }

    // ---- the goal layout satisfies every rule ----

    #[test]
    fn goal_layout_holds_every_fixture_at_once() {
        let f = setup();
        let v = f.referee.judge_task(&f.goal, &[]);
        assert!(v.success, "{:?}", v);
        assert_eq!(v.per_fixture.len(), 5);
    }

    // ---- pivot ----

    #[test]
    fn pivot_holds_a_wrap_in_the_asked_direction_by_the_asked_angle() {
        let f = setup();
        let c = pivot_centre(&f, P1);
        let before = snapshot(Vec::new(), plug_of(&f), 0.0);
        let wrapped = snapshot(
            wrap_path(c, -PI / 2.0, PI / 2.0, 0.008, 0.002),
            plug_of(&f),
            1.0,
        );
        let ccw_90 = f
            .referee
            .judge_operation(
                &pivot_goal(WrapDirection::Ccw, 90.0),
                &before,
                std::slice::from_ref(&wrapped),
            )
            .unwrap();
        assert!(ccw_90.success, "{ccw_90:?}");
        let ccw_120 = f
            .referee
            .judge_operation(
                &pivot_goal(WrapDirection::Ccw, 120.0),
                &before,
                std::slice::from_ref(&wrapped),
            )
            .unwrap();
        assert!(!ccw_120.success, "a 90 degree wrap passed a 120 degree ask");
        assert_eq!(
            mode(&ccw_120),
            Some(FailureMode::MotionError),
            "{ccw_120:?}"
        );
        let cw = f
            .referee
            .judge_operation(&pivot_goal(WrapDirection::Cw, 90.0), &before, &[wrapped])
            .unwrap();
        assert!(!cw.success, "a CCW wrap passed a CW ask");
    }

    #[test]
    fn pivot_fails_a_cable_passing_by_without_wrapping() {
        let f = setup();
        let c = pivot_centre(&f, P1);
        // Straight past the peg at 9 mm, peg on the left: it sweeps but does not turn.
        let line: Vec<Point3<f64>> = (0..60)
            .map(|k| Point3::new(c.x - 0.06 + 0.002 * f64::from(k), c.y - 0.009, 0.002))
            .collect();
        let v = f
            .referee
            .judge_operation(
                &pivot_goal(WrapDirection::Ccw, 30.0),
                &snapshot(Vec::new(), plug_of(&f), 0.0),
                &[snapshot(line, plug_of(&f), 1.0)],
            )
            .unwrap();
        assert!(!v.success);
        assert_eq!(mode(&v), Some(FailureMode::MotionError), "{v:?}");
    }

    #[test]
    fn pivot_over_the_cap_is_not_a_wrap_and_is_a_snag() {
        let f = setup();
        let c = pivot_centre(&f, P1);
        // The same 90 degree turn, lying on the cap's top.
        let on_cap = wrap_path(
            c,
            -PI / 2.0,
            PI / 2.0,
            0.008,
            spec::pivot::CAP_TOP_M + 0.002,
        );
        let v = f
            .referee
            .judge_operation(
                &pivot_goal(WrapDirection::Ccw, 60.0),
                &snapshot(Vec::new(), plug_of(&f), 0.0),
                &[snapshot(on_cap, plug_of(&f), 1.0)],
            )
            .unwrap();
        assert!(!v.success, "a cable over the cap passed");
        assert_eq!(mode(&v), Some(FailureMode::CableStuck), "{v:?}");
        assert!(v.failure.unwrap().1.contains("cap"));
    }

    #[test]
    fn pivot_must_stay_wrapped_after_release() {
        let f = setup();
        let c = pivot_centre(&f, P1);
        let mut held = snapshot(
            wrap_path(c, -PI / 2.0, PI / 2.0, 0.008, 0.002),
            plug_of(&f),
            1.0,
        );
        held.grasped_arc_length_m = Some(0.3);
        // Released, the cable springs off the peg to a straight line 20 mm away.
        let off: Vec<Point3<f64>> = (0..60)
            .map(|k| Point3::new(c.x - 0.06 + 0.002 * f64::from(k), c.y - 0.02, 0.002))
            .collect();
        let released = snapshot(off, plug_of(&f), 2.0);
        let v = f
            .referee
            .judge_operation(
                &pivot_goal(WrapDirection::Ccw, 60.0),
                &snapshot(Vec::new(), plug_of(&f), 0.0),
                &[held, released],
            )
            .unwrap();
        assert!(!v.success);
        assert_eq!(mode(&v), Some(FailureMode::CableEscaped), "{v:?}");
    }

    // ---- slot ----

    fn slot_frame(f: &Fixture) -> Isometry3<f64> {
        board_from_fixture(&f.scenario.fixtures[S1].actual_pose)
    }

    /// A straight cable along the slot's local x from x0 to x1 at (y, z) in F.
    fn along_slot(f: &Fixture, x0: f64, x1: f64, y: f64, z: f64) -> Vec<Point3<f64>> {
        let frame = slot_frame(f);
        let n = ((x1 - x0) / 0.002).round() as usize;
        (0..=n)
            .map(|k| frame * Point3::new(x0 + (x1 - x0) * k as f64 / n as f64, y, z))
            .collect()
    }

    fn judge_slot(f: &Fixture, history: &[WorldSnapshot]) -> Verdict {
        f.referee
            .judge_operation(
                &OperationGoal::Slot {
                    fixture_id: "s1".into(),
                },
                &snapshot(Vec::new(), plug_of(f), 0.0),
                history,
            )
            .unwrap()
    }

    #[test]
    fn slot_holds_a_cable_on_the_channel_floor() {
        let f = setup();
        let v = judge_slot(
            &f,
            &[snapshot(
                along_slot(&f, -0.06, 0.06, 0.0, 0.007),
                plug_of(&f),
                1.0,
            )],
        );
        assert!(v.success, "{v:?}");
    }

    #[test]
    fn slot_fails_a_cable_above_the_limit_height() {
        let f = setup();
        // z = 0.023 > 0.022: resting in the chamfer, not in the channel.
        let v = judge_slot(
            &f,
            &[snapshot(
                along_slot(&f, -0.06, 0.06, 0.0, 0.023),
                plug_of(&f),
                1.0,
            )],
        );
        assert!(!v.success, "{v:?}");
    }

    #[test]
    fn slot_needs_forty_of_the_fifty_millimetres() {
        let f = setup();
        // In the channel from x = -0.025 to 0.010 only (35 mm), then out sideways.
        let mut c = along_slot(&f, -0.06, 0.010, 0.0, 0.007);
        let frame = slot_frame(&f);
        for k in 1..30 {
            c.push(frame * Point3::new(0.010 + 0.002 * f64::from(k), 0.002 * f64::from(k), 0.03));
        }
        let v = judge_slot(&f, &[snapshot(c, plug_of(&f), 1.0)]);
        assert!(!v.success, "35 mm in the channel passed");
        // Partly in: caught at the channel.
        assert_eq!(mode(&v), Some(FailureMode::CableStuck), "{v:?}");
        let c40 = along_slot(&f, -0.06, 0.017, 0.0, 0.007);
        assert!(
            judge_slot(&f, &[snapshot(c40, plug_of(&f), 1.0)]).success,
            "42 mm in the channel failed"
        );
    }

    #[test]
    fn slot_cable_on_a_wall_top_is_stuck() {
        let f = setup();
        let on_wall = along_slot(&f, -0.06, 0.06, 0.007, spec::slot::WALL_HEIGHT_M + 0.002);
        let v = judge_slot(&f, &[snapshot(on_wall, plug_of(&f), 1.0)]);
        assert_eq!(mode(&v), Some(FailureMode::CableStuck), "{v:?}");
        assert!(v.failure.unwrap().1.contains("wall"));
    }

    #[test]
    fn slot_in_then_out_is_an_escape_and_far_away_is_motion_error() {
        let f = setup();
        let inside = snapshot(along_slot(&f, -0.06, 0.06, 0.0, 0.007), plug_of(&f), 1.0);
        let lifted = snapshot(along_slot(&f, -0.06, 0.06, 0.0, 0.05), plug_of(&f), 2.0);
        let v = judge_slot(&f, &[inside, lifted]);
        assert_eq!(mode(&v), Some(FailureMode::CableEscaped), "{v:?}");
        let far = snapshot(along_slot(&f, -0.06, 0.06, 0.08, 0.002), plug_of(&f), 1.0);
        let v = judge_slot(&f, &[far]);
        assert_eq!(mode(&v), Some(FailureMode::MotionError), "{v:?}");
    }

    // ---- insert ----

    fn judge_insert(f: &Fixture, plug: Isometry3<f64>) -> Verdict {
        f.referee
            .judge_operation(
                &OperationGoal::Insert {
                    fixture_id: "conn".into(),
                },
                &snapshot(Vec::new(), plug, 0.0),
                &[snapshot(
                    f.goal.cable_centreline_in_board_m.clone(),
                    plug,
                    1.0,
                )],
            )
            .unwrap()
    }

    /// The inserted shell moved by (dx, dy) and raised by dz in the connector's frame.
    fn shifted_plug(f: &Fixture, dx: f64, dy: f64, dz: f64, turn_rad: f64) -> Isometry3<f64> {
        let frame = board_from_fixture(&f.scenario.fixtures[CONN].actual_pose);
        let in_f = frame.inverse() * plug_of(f);
        let moved = Isometry3::from_parts(
            Translation3::new(dx, dy, dz),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), turn_rad),
        ) * in_f;
        frame * moved
    }

    #[test]
    fn insert_holds_fully_in_and_at_ten_millimetres() {
        let f = setup();
        assert!(judge_insert(&f, plug_of(&f)).success);
        // Raised 1.5 mm: 10.5 mm deep.
        assert!(judge_insert(&f, shifted_plug(&f, 0.0, 0.0, 0.0015, 0.0)).success);
        // Within the clearance sideways.
        assert!(judge_insert(&f, shifted_plug(&f, 0.0002, -0.0002, 0.0, 0.0)).success);
    }

    #[test]
    fn insert_fails_shallow_off_centre_or_turned_as_mode_a() {
        let f = setup();
        for (what, plug) in [
            ("8 mm deep", shifted_plug(&f, 0.0, 0.0, 0.004, 0.0)),
            ("1 mm off along x", shifted_plug(&f, 0.001, 0.0, 0.0, 0.0)),
            (
                "turned a quarter",
                shifted_plug(&f, 0.0, 0.0, 0.0, PI / 2.0),
            ),
            ("lying on top", shifted_plug(&f, 0.0, 0.0, 0.013, 0.0)),
        ] {
            let v = judge_insert(&f, plug);
            assert!(!v.success, "{what} passed");
            assert_eq!(
                mode(&v),
                Some(FailureMode::InsertionFailed),
                "{what}: {v:?}"
            );
        }
    }

    // ---- follow ----

    fn grasped(f: &Fixture, s: Option<f64>, t: f64) -> WorldSnapshot {
        let mut snap = f.goal.clone();
        snap.grasped_arc_length_m = s;
        snap.time_s = t;
        snap
    }

    #[test]
    fn follow_succeeds_when_the_grasp_slides_the_asked_arc_length() {
        let f = setup();
        let goal = OperationGoal::Follow { arc_length_m: 0.10 };
        let before = grasped(&f, Some(0.20), 0.0);
        let history: Vec<WorldSnapshot> = (1..=10)
            .map(|k| grasped(&f, Some(0.20 + 0.01 * f64::from(k)), f64::from(k)))
            .collect();
        let v = f.referee.judge_operation(&goal, &before, &history).unwrap();
        assert!(v.success, "{v:?}");
    }

    #[test]
    fn follow_that_stalls_is_stuck_and_one_that_drops_the_cable_is_motion_error() {
        let f = setup();
        let goal = OperationGoal::Follow { arc_length_m: 0.10 };
        let before = grasped(&f, Some(0.20), 0.0);
        let stalled = vec![grasped(&f, Some(0.23), 1.0), grasped(&f, Some(0.25), 2.0)];
        let v = f.referee.judge_operation(&goal, &before, &stalled).unwrap();
        assert_eq!(mode(&v), Some(FailureMode::CableStuck), "{v:?}");
        let dropped = vec![
            grasped(&f, Some(0.23), 1.0),
            grasped(&f, None, 2.0),
            grasped(&f, Some(0.31), 3.0),
        ];
        let v = f.referee.judge_operation(&goal, &before, &dropped).unwrap();
        assert_eq!(mode(&v), Some(FailureMode::MotionError), "{v:?}");
    }

    #[test]
    fn an_operation_that_pulls_the_cable_out_of_an_earlier_fixture_is_an_escape() {
        let f = setup();
        // The cable sits in s1 before a follow and is lifted out of it during.
        let before = grasped(&f, Some(0.5), 0.0);
        let mut after = grasped(&f, Some(0.6), 1.0);
        let frame = slot_frame(&f);
        for p in &mut after.cable_centreline_in_board_m {
            let q = frame.inverse_transform_point(p);
            if q.x.abs() < 0.04 && q.y.abs() < 0.01 {
                *p = frame * Point3::new(q.x, q.y, 0.05);
            }
        }
        let v = f
            .referee
            .judge_operation(
                &OperationGoal::Follow { arc_length_m: 0.1 },
                &before,
                &[after],
            )
            .unwrap();
        assert_eq!(mode(&v), Some(FailureMode::CableEscaped), "{v:?}");
    }

    #[test]
    fn unknown_fixture_is_an_error() {
        let f = setup();
        let err = f
            .referee
            .judge_operation(
                &OperationGoal::Slot {
                    fixture_id: "p1".into(),
                },
                &f.goal,
                std::slice::from_ref(&f.goal),
            )
            .unwrap_err();
        assert!(matches!(err, RefereeError::UnknownFixture { .. }));
    }

    // ---- whole task: each failure mode ----

    /// The goal state with the cable lifted to z wherever it passes within
    /// `radius` of fixture `index`'s centre.
    fn lifted_near(f: &Fixture, index: usize, radius: f64, z: f64, t: f64) -> WorldSnapshot {
        let p = f.scenario.fixtures[index].actual_pose;
        let mut snap = f.goal.clone();
        snap.time_s = t;
        for q in &mut snap.cable_centreline_in_board_m {
            if (q.xy() - Point2::new(p.x, p.y)).norm() < radius {
                q.z = z;
            }
        }
        snap
    }

    fn task_mode(v: &TaskVerdict) -> Option<FailureMode> {
        v.failure.as_ref().map(|f| f.0)
    }

    #[test]
    fn task_mode_a_everything_routed_but_the_plug_not_in() {
        let f = setup();
        let mut end = f.goal.clone();
        end.plug_shell_in_board = shifted_plug(&f, 0.0, 0.0, 0.006, 0.0);
        let v = f.referee.judge_task(&end, &[]);
        assert!(!v.success);
        assert_eq!(task_mode(&v), Some(FailureMode::InsertionFailed), "{v:?}");
        assert!(v.per_fixture[..CONN].iter().all(|x| x.holds));
    }

    #[test]
    fn task_mode_b_the_cable_caught_on_a_cap() {
        let f = setup();
        let end = lifted_near(
            &f,
            P2,
            spec::pivot::CAP_RADIUS_M,
            spec::pivot::CAP_TOP_M + 0.002,
            10.0,
        );
        let v = f.referee.judge_task(&end, &[]);
        assert_eq!(task_mode(&v), Some(FailureMode::CableStuck), "{v:?}");
        assert!(!v.per_fixture[P2].holds);
    }

    #[test]
    fn task_mode_b_a_protective_stop_while_a_fixture_never_held() {
        let f = setup();
        let p = f.scenario.fixtures[P2].actual_pose;
        // Near p2 the cable is pushed 25 mm aside (not wrapped), and the arm stopped.
        let mut end = f.goal.clone();
        for q in &mut end.cable_centreline_in_board_m {
            if (q.xy() - Point2::new(p.x, p.y)).norm() < 0.02 {
                q.y -= 0.025;
            }
        }
        let mut stop = end.clone();
        stop.time_s = 5.0;
        stop.protective_stop = true;
        let v = f.referee.judge_task(&end, &[stop]);
        assert_eq!(task_mode(&v), Some(FailureMode::CableStuck), "{v:?}");
    }

    #[test]
    fn task_mode_c_the_cable_left_a_slot_it_had_held() {
        let f = setup();
        let history: Vec<WorldSnapshot> = (0..=10)
            .map(|k| {
                let mut s = f.goal.clone();
                s.time_s = 0.1 * f64::from(k);
                s
            })
            .collect();
        let end = lifted_near(&f, S1, 0.035, 0.05, 5.0);
        let v = f.referee.judge_task(&end, &history);
        assert_eq!(task_mode(&v), Some(FailureMode::CableEscaped), "{v:?}");
        assert!(v.failure.unwrap().1.contains("s1"));
        // Held only for an instant (under the confirmation window) it is not an escape.
        let v = f.referee.judge_task(&end, &history[..2]);
        assert_ne!(task_mode(&v), Some(FailureMode::CableEscaped), "{v:?}");
    }

    #[test]
    fn task_mode_d_the_cable_never_reached_the_route() {
        let f = setup();
        // The cable lies straight out of the clamp, the plug on the board.
        let line: Vec<Point3<f64>> = (0..=500)
            .map(|k| Point3::new(0.08 + 0.001 * f64::from(k), 0.04, 0.002))
            .collect();
        let plug = Isometry3::translation(0.6, 0.04, 0.004);
        let v = f.referee.judge_task(&snapshot(line, plug, 10.0), &[]);
        assert_eq!(task_mode(&v), Some(FailureMode::MotionError), "{v:?}");
        assert!(v.failure.unwrap().1.contains("p1"));
    }

    #[test]
    fn task_mode_d_when_the_cable_slipped_from_the_fingers() {
        let f = setup();
        let p = f.scenario.fixtures[P2].actual_pose;
        let mut end = f.goal.clone();
        for q in &mut end.cable_centreline_in_board_m {
            if (q.xy() - Point2::new(p.x, p.y)).norm() < 0.02 {
                q.y -= 0.025;
            }
        }
        let mut held = end.clone();
        held.time_s = 3.0;
        held.grasped_arc_length_m = Some(0.7);
        let mut dropped = end.clone();
        dropped.time_s = 3.1;
        let v = f.referee.judge_task(&end, &[held, dropped]);
        assert_eq!(task_mode(&v), Some(FailureMode::MotionError), "{v:?}");
        let reason = v.failure.map(|f| f.1).unwrap_or_default();
        assert!(reason.contains("left the fingers"), "{reason}");
    }
}
