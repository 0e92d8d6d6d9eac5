//! Judging one operation: its own rule on the state after release, a fixture
//! it knocked loose (C), and the route's order.

use cablebt_core::spec;
use cablebt_core::{FixtureType, WrapDirection};

use super::measure::{describe_wrap, operation_needed_wrap_rad};
use super::task::lost_grasp;
use super::{
    Failure, FailureMode, Hold, OperationGoal, Referee, RefereeError, Verdict, fingers_clear,
};
use crate::history::History;
use crate::snapshot::WorldSnapshot;

impl Referee {
    /// Judges one operation from the state `before` it and every snapshot
    /// during and after it (`history`, in time order). The last snapshot is
    /// the state it is judged on: it must be after release with the fingers
    /// clear ([`fingers_clear`]), or the verdict is not yet a judgement
    /// (`not_judged`, no success).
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
        let (own, detail) = match (goal, target) {
            (OperationGoal::Follow { arc_length_m }, _) => {
                self.judge_follow(*arc_length_m, before, history)
            }
            (
                OperationGoal::Pivot {
                    direction,
                    angle_rad,
                    ..
                },
                Some(index),
            ) => self.judge_pivot(index, *direction, *angle_rad, history),
            (OperationGoal::Slot { .. }, Some(index)) => self.judge_slot(index, history),
            (OperationGoal::Insert { .. }, Some(index)) => {
                let hold = self.holds(index, after);
                let failure =
                    (!hold.holds).then(|| (FailureMode::InsertionFailed, hold.detail.clone()));
                (failure, hold.detail)
            }
            _ => (None, String::new()),
        };
        let clearance = fingers_clear(after);
        if !clearance.clear {
            return Ok(Verdict {
                success: false,
                failure: None,
                detail,
                not_judged: Some(clearance.detail),
            });
        }
        let failure = self
            .escape(target, before, history)
            .or(own)
            .or_else(|| self.out_of_order(target, after));
        Ok(Verdict {
            success: failure.is_none(),
            failure,
            detail,
            not_judged: None,
        })
    }

    /// Judges one operation from the simulator's recorded `history`: the state
    /// before it is the last snapshot at or before `started_s`, and the
    /// snapshots after that, to the last recorded (which must be after
    /// release with the fingers clear), are its history.
    pub fn judge_operation_in(
        &self,
        goal: &OperationGoal,
        history: &History,
        started_s: f64,
    ) -> Result<Verdict, RefereeError> {
        let before = history
            .at_or_before(started_s)
            .ok_or(RefereeError::NoHistory)?;
        self.judge_operation(goal, before, history.after(started_s))
    }

    /// C: a fixture other than the target (and START) that held before the
    /// operation, or for the confirmation window during it, and does not
    /// hold after it.
    fn escape(
        &self,
        target: Option<usize>,
        before: &WorldSnapshot,
        history: &[WorldSnapshot],
    ) -> Option<Failure> {
        let after = history.last()?;
        let all: Vec<&WorldSnapshot> = history.iter().collect();
        (0..self.fixtures.len())
            .filter(|&i| Some(i) != target && self.fixtures[i].kind != FixtureType::Start)
            .find_map(|i| {
                let end = self.holds(i, after);
                let held = self.holds(i, before).holds || self.first_confirmed(i, &all).is_some();
                (held && !end.holds).then(|| {
                    (
                        FailureMode::CableEscaped,
                        format!(
                            "{} {} held before or during the operation but not after it: {}",
                            self.fixtures[i].kind.name().to_lowercase(),
                            self.fixtures[i].id,
                            end.detail
                        ),
                    )
                })
            })
    }

    /// D: the target holds but the cable passes the fixtures that hold out of
    /// the route's order.
    fn out_of_order(&self, target: Option<usize>, after: &WorldSnapshot) -> Option<Failure> {
        target?;
        let holds: Vec<Hold> = (0..self.fixtures.len())
            .map(|i| self.holds(i, after))
            .collect();
        self.order_violation(&holds)
            .map(|(i, j)| (FailureMode::MotionError, self.describe_order(&holds, i, j)))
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
        let mut all: Vec<&WorldSnapshot> = vec![before];
        all.extend(history.iter());
        if let Some(lost) = lost_grasp(&all) {
            let why = format!("the cable left the fingers at t = {lost:.2} s");
            return (Some((FailureMode::MotionError, why.clone())), why);
        }
        // The grasp's end: the last snapshot that still held it (before release).
        let s1 = history
            .iter()
            .rev()
            .find_map(|s| s.grasped_arc_length_m)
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
        let needed = operation_needed_wrap_rad(angle_rad);
        let Some(after) = history.last() else {
            return (None, String::new());
        };
        let last = self.wrap(index, after);
        let detail = describe_wrap(&last, direction, needed, angle_rad);
        if self.wrap_holds(&last, direction, needed) {
            return (None, detail);
        }
        let earlier = history
            .iter()
            .find(|s| self.wrap_holds(&self.wrap(index, s), direction, needed));
        let failure = match earlier {
            Some(s) => (
                FailureMode::CableEscaped,
                format!(
                    "the cable wrapped pivot {id} at t = {:.2} s but not after release: {detail}",
                    s.time_s
                ),
            ),
            None => {
                let refs: Vec<&WorldSnapshot> = history.iter().collect();
                self.not_held(index, &refs, &detail)
            }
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
                    "the cable was in slot {} at t = {:.2} s but not after release: {}",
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
}
