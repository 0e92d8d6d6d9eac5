//! Each fixture's end state in a trial's record, and the summary a pipeline
//! report prints from them: by fixture type, how many held at the end and how
//! many held at some time but not at the end (the cable escaped: mode C).
//!
//! The referee files a failed task under its first failing fixture only; these
//! records keep every fixture's verdict, so a sweep shows which primitive's
//! fixtures are lost, and when, without re-running it with traces.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use cablebt_core::FixtureType;
use cablebt_sim::judging::referee::FixtureVerdict;

use super::TrialRecord;

/// One fixture of a trial's route at the end, as the referee judged it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FixtureRecord {
    /// The fixture's id in the task.
    pub id: String,
    /// Its type, the spec's upper-case name (`PIVOT`).
    pub kind: String,
    /// Whether it holds in the final state, after the release.
    pub holds: bool,
    /// When it first held, simulated s (`None`: never).
    pub first_held_s: Option<f64>,
    /// What the referee measured in the final state, one line.
    pub detail: String,
}

impl From<&FixtureVerdict> for FixtureRecord {
    fn from(v: &FixtureVerdict) -> FixtureRecord {
        FixtureRecord {
            id: v.id.clone(),
            kind: v.kind.name().to_owned(),
            holds: v.holds,
            first_held_s: v.first_held_s,
            detail: v.detail.clone(),
        }
    }
}

/// Counts for one fixture type over a sweep.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
struct KindCounts {
    fixtures: usize,
    held_at_end: usize,
    held_then_lost: usize,
}

/// The summary line of every trial's fixtures by type, in the route's type
/// order (START, PIVOT, SLOT, CONNECTOR), e.g. `PIVOT 12 of 40 held at the
/// end, 20 held then lost`; `None` when no trial kept its fixtures.
pub(crate) fn summary(trials: &[TrialRecord]) -> Option<String> {
    let order = [
        FixtureType::Start,
        FixtureType::Pivot,
        FixtureType::Slot,
        FixtureType::Connector,
    ];
    // Keyed by the type's place in `order` (any other name after them) and
    // the name, so two unknown names stay apart.
    let mut counts: BTreeMap<(usize, String), KindCounts> = BTreeMap::new();
    for f in trials.iter().filter_map(|t| t.fixtures.as_ref()).flatten() {
        let rank = order
            .iter()
            .position(|k| k.name() == f.kind)
            .unwrap_or(order.len());
        let c = counts.entry((rank, f.kind.clone())).or_default();
        c.fixtures += 1;
        if f.holds {
            c.held_at_end += 1;
        } else if f.first_held_s.is_some() {
            c.held_then_lost += 1;
        }
    }
    if counts.is_empty() {
        return None;
    }
    let parts: Vec<String> = counts
        .iter()
        .map(|((_, kind), c)| {
            format!(
                "{kind} {} of {} held at the end, {} held then lost",
                c.held_at_end, c.fixtures, c.held_then_lost
            )
        })
        .collect();
    Some(parts.join("; "))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixture(kind: &str, holds: bool, first_held_s: Option<f64>) -> FixtureRecord {
        FixtureRecord {
            id: kind.to_lowercase(),
            kind: kind.to_owned(),
            holds,
            first_held_s,
            detail: String::new(),
        }
    }

    fn trial(fixtures: Option<Vec<FixtureRecord>>) -> TrialRecord {
        TrialRecord {
            row: "board".into(),
            index: 0,
            seed: 1,
            success: false,
            failure_mode: None,
            reason: None,
            sim_time_s: 0.0,
            wall_time_s: 0.0,
            execution: None,
            parse: None,
            fixtures_held: None,
            fixtures,
        }
    }

    #[test]
    fn the_summary_counts_by_type_in_route_order_and_tells_lost_from_never_held() {
        let trials = vec![
            trial(Some(vec![
                fixture("START", true, Some(0.0)),
                fixture("PIVOT", false, Some(40.0)),
                fixture("SLOT", false, None),
                fixture("CONNECTOR", true, Some(90.0)),
            ])),
            trial(Some(vec![
                fixture("START", true, Some(0.0)),
                fixture("PIVOT", true, Some(38.0)),
                fixture("SLOT", false, Some(60.0)),
                fixture("CONNECTOR", false, None),
            ])),
            // A trial that never ran keeps no fixtures and counts nowhere.
            trial(None),
        ];
        assert_eq!(
            summary(&trials).as_deref(),
            Some(
                "START 2 of 2 held at the end, 0 held then lost; \
                 PIVOT 1 of 2 held at the end, 1 held then lost; \
                 SLOT 0 of 2 held at the end, 1 held then lost; \
                 CONNECTOR 1 of 2 held at the end, 0 held then lost"
            )
        );
        assert_eq!(summary(&[trial(None)]), None);
    }

    #[test]
    fn a_record_keeps_the_verdict_of_its_fixture() {
        let v = FixtureVerdict {
            id: "p1".into(),
            kind: FixtureType::Pivot,
            holds: false,
            first_held_s: Some(42.4),
            at_arc_m: None,
            detail: "turns 13.5 deg".into(),
        };
        let mut expected = fixture("PIVOT", false, Some(42.4));
        expected.id = "p1".into();
        expected.detail = "turns 13.5 deg".into();
        assert_eq!(FixtureRecord::from(&v), expected);
    }
}
