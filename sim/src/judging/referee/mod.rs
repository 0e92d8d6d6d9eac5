//! The referee: judges operations and whole tasks from the physical state alone.
//!
//! Everything here reads [`WorldSnapshot`]s (the simulator's recorded history,
//! [`crate::history::History`], and the state judged) and the scenario's placed
//! fixtures (their actual poses), never anything a controller says. The rules
//! are the spec's "When an operation has succeeded"; the tolerances and windows
//! it leaves open are in `cablebt_core::spec::referee`; `sim/README.md`
//! ("Referee") documents the rules and the failure classification.
//!
//! # The state judged
//! An operation or a whole task is judged only on a state after release with
//! the fingers clear ([`fingers_clear`]): the fingers hold neither cable nor
//! plug and stand at least [`spec::referee::FINGER_CLEARANCE_M`] from both.
//! On any other state the verdict is no success, with no failure mode, and
//! `not_judged` says why. Reaching such a state (open, lift, settle) is the
//! runner's job: [`crate::release::release_and_clear`].
//!
//! # What "holds" means for each fixture (on one snapshot)
//! - START: always (the cable's end is clamped).
//! - PIVOT: where the centreline passes within the cap's radius of the shaft
//!   axis (the zone the cap covers), its heading turns in the wrap direction by
//!   at least the asked angle less 10 degrees while sweeping round the axis that
//!   same way, and every node in that zone is below the cap (z < 0.036). For a
//!   whole task the angle asked is the goal layout's taut wrap.
//! - SLOT: in the slot's frame F, the parts of the centreline with |x| <= 0.025,
//!   |y| <= 0.0023 and z <= 0.022 cover at least 0.040 of x.
//! - CONNECTOR: the shell's tip is at least 0.010 below the receptacle's
//!   opening, and the tip's corners and the shell's edges where they cross the
//!   opening's plane lie inside the opening (0.2 mm tolerance).
//!
//! Each fixture that holds engages the cable at an arc length from the clamp
//! exit ([`Hold::at_arc_m`]); the cable passes the fixtures in the route's
//! order when those arc lengths increase along the route.

mod clearance;
mod measure;
mod operation;
mod task;
#[cfg(test)]
mod tests;

pub use clearance::{Clearance, fingers_clear};

use nalgebra::{Isometry3, Point3};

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
        /// The wrap asked, rad (the cable may fall short of it by at most
        /// [`spec::referee::PIVOT_ANGLE_TOLERANCE_RAD`]).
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
    /// ended away from the route (or passed the fixtures out of order).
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
    /// before it was lost), judged after release with the fingers clear.
    pub success: bool,
    /// Why not, when it failed (`None` also when it was not judged).
    pub failure: Option<Failure>,
    /// What was measured, one line.
    pub detail: String,
    /// Set when the state offered is not after release with the fingers
    /// clear: the operation is then not yet judged (and no success), and this
    /// says why.
    pub not_judged: Option<String>,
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
    /// Where along the cable (arc length from the clamp exit) it engages the
    /// cable in the final state, m, when it holds.
    pub at_arc_m: Option<f64>,
    /// What was measured in the final state, one line.
    pub detail: String,
}

/// The verdict on a whole task.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskVerdict {
    /// Whether every fixture of the route holds at once in the final state,
    /// passed in the route's order, judged after release with the fingers
    /// clear.
    pub success: bool,
    /// Every fixture of the route, in order.
    pub per_fixture: Vec<FixtureVerdict>,
    /// The failure, filed under one mode, when it failed (`None` also when it
    /// was not judged).
    pub failure: Option<Failure>,
    /// Set when the final state is not after release with the fingers clear:
    /// the task is then not yet judged (and no success), and this says why.
    pub not_judged: Option<String>,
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
    /// Where along the cable it engages it, m (arc length from the clamp exit:
    /// START at 0, a pivot at the middle of its wrap, a slot at the middle of
    /// the part in the channel, the connector at the plug), when it holds.
    pub at_arc_m: Option<f64>,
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
    /// Arc length from the clamp exit to the middle of that pass, m.
    pub at_arc_m: f64,
}

/// The referee of one scenario.
#[derive(Debug, Clone)]
pub struct Referee {
    fixtures: Vec<PlacedFixture>,
    board_from_fixture: Vec<Isometry3<f64>>,
    /// Whole-task wrap asked of each fixture (pivots only): the goal layout's
    /// taut wrap, rad.
    task_wrap_rad: Vec<Option<f64>>,
}

impl Referee {
    /// A referee for `scenario`'s placed fixtures.
    pub fn new(scenario: &Scenario) -> Self {
        let fixtures = scenario.fixtures.clone();
        let taut = taut_pivot_wraps(scenario).unwrap_or_default();
        let task_wrap_rad = (0..fixtures.len())
            .map(|i| {
                (fixtures[i].kind == FixtureType::Pivot).then(|| {
                    taut.iter()
                        .find(|w| w.fixture_index == i)
                        .map_or(0.0, |w| w.angle_rad)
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

    /// The wrap the whole task asks of pivot `index` (the goal layout's taut
    /// wrap), rad; `None` for other fixtures.
    pub fn task_wrap_rad(&self, index: usize) -> Option<f64> {
        self.task_wrap_rad.get(index).copied().flatten()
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

    /// The first pair of fixtures that hold in `holds` (route order) but
    /// engage the cable out of the route's order: (earlier in the route, later
    /// in the route).
    pub fn order_violation(&self, holds: &[Hold]) -> Option<(usize, usize)> {
        let engaged: Vec<(usize, f64)> = holds
            .iter()
            .enumerate()
            .filter_map(|(i, h)| h.at_arc_m.filter(|_| h.holds).map(|s| (i, s)))
            .collect();
        engaged
            .windows(2)
            .find(|w| w[1].1 <= w[0].1)
            .map(|w| (w[0].0, w[1].0))
    }

    /// Describes an order violation between fixtures `i` and `j` of `holds`.
    fn describe_order(&self, holds: &[Hold], i: usize, j: usize) -> String {
        let name = |k: usize| {
            format!(
                "{} {}",
                self.fixtures[k].kind.name().to_lowercase(),
                self.fixtures[k].id
            )
        };
        format!(
            "the cable passes {} ({:.3} m along it) before {} ({:.3} m), against the route's order",
            name(j),
            holds[j].at_arc_m.unwrap_or(0.0),
            name(i),
            holds[i].at_arc_m.unwrap_or(0.0)
        )
    }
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

const R_CABLE: f64 = 0.5 * spec::cable::DIAMETER_M;
