//! Judging a whole task: every fixture at once in the final state, in the
//! route's order, and the failure filed under one of the paper's modes.

use cablebt_core::FixtureType;
use cablebt_core::spec;

use super::{Failure, FailureMode, FixtureVerdict, Hold, Referee, TaskVerdict, fingers_clear};
use crate::history::History;
use crate::snapshot::WorldSnapshot;

impl Referee {
    /// Files a routing fixture that never held: B where the cable is caught
    /// on a fixture, partly in, or the arm stopped protectively; D where it is
    /// far away or was lost.
    pub(super) fn not_held(
        &self,
        index: usize,
        history: &[&WorldSnapshot],
        detail: &str,
    ) -> Failure {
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

    /// Judges a whole task from its final state and the snapshots before it
    /// (time order; `final_state` may also be the last of them). The final
    /// state must be after release with the fingers clear ([`fingers_clear`]),
    /// or the verdict is not yet a judgement (`not_judged`, no success; the
    /// per-fixture measurements are still filled in).
    pub fn judge_task(
        &self,
        final_state: &WorldSnapshot,
        history: &[WorldSnapshot],
    ) -> TaskVerdict {
        let mut all: Vec<&WorldSnapshot> = history.iter().collect();
        if all.last().is_none_or(|s| *s != final_state) {
            all.push(final_state);
        }
        let holds: Vec<Hold> = (0..self.fixtures.len())
            .map(|i| self.holds(i, final_state))
            .collect();
        let per_fixture: Vec<FixtureVerdict> = holds
            .iter()
            .enumerate()
            .map(|(i, end)| FixtureVerdict {
                id: self.fixtures[i].id.clone(),
                kind: self.fixtures[i].kind,
                holds: end.holds,
                first_held_s: self.first_confirmed(i, &all),
                at_arc_m: end.at_arc_m,
                detail: end.detail.clone(),
            })
            .collect();
        let clearance = fingers_clear(final_state);
        if !clearance.clear {
            return TaskVerdict {
                success: false,
                per_fixture,
                failure: None,
                not_judged: Some(clearance.detail),
            };
        }
        let order = self
            .order_violation(&holds)
            .map(|(i, j)| self.describe_order(&holds, i, j));
        let success = per_fixture.iter().all(|f| f.holds) && order.is_none();
        let failure = if success {
            None
        } else {
            Some(self.classify(&per_fixture, &all, order))
        };
        TaskVerdict {
            success,
            per_fixture,
            failure,
            not_judged: None,
        }
    }

    /// Judges a whole task on the simulator's recorded `history`, its last
    /// snapshot the final state (see [`Referee::judge_task`]).
    pub fn judge_task_on(&self, history: &History) -> Option<TaskVerdict> {
        let samples = history.samples();
        samples.last().map(|end| self.judge_task(end, samples))
    }

    /// When fixture `index` first held for the confirmation window (or in the
    /// final snapshot), s.
    pub(super) fn first_confirmed(&self, index: usize, all: &[&WorldSnapshot]) -> Option<f64> {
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

    fn classify(
        &self,
        per_fixture: &[FixtureVerdict],
        all: &[&WorldSnapshot],
        order: Option<String>,
    ) -> Failure {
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
        // D: every fixture holds, but not passed in the route's order.
        if let (true, Some(order)) = (per_fixture.iter().all(|f| f.holds), order) {
            return (FailureMode::MotionError, order);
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

/// When the cable last left the fingers without the fingers opening (a slip
/// or drop rather than a release), s.
///
/// The fingers count as opened when their width grows by 0.1 mm within
/// [`OPENING_WINDOW_S`] of the last held snapshot: the grasp ends the moment
/// they start to move apart, and the 20 Hz history may catch that instant
/// before the width has grown.
pub(super) fn lost_grasp(history: &[&WorldSnapshot]) -> Option<f64> {
    (1..history.len()).rev().find_map(|i| {
        let (held, after) = (history[i - 1], history[i]);
        if held.grasped_arc_length_m.is_none() || after.grasped_arc_length_m.is_some() {
            return None;
        }
        // The first snapshot without the grasp, and any others within the window.
        let opened = history[i..]
            .iter()
            .enumerate()
            .take_while(|(k, s)| *k == 0 || s.time_s <= held.time_s + OPENING_WINDOW_S)
            .any(|(_, s)| s.gripper_width_m > held.gripper_width_m + 1e-4);
        (!opened).then_some(after.time_s)
    })
}

/// How soon after a grasp ends the fingers must have opened for it to count as
/// a release rather than a slip, s.
pub(super) const OPENING_WINDOW_S: f64 = 0.25;
