//! Table I: each primitive on its own trial setup.
//!
//! A trial of a row draws, from its seed, a small board with the fixture poses
//! varied within reachable ranges ([`setup`]), puts the cable in the state the
//! previous primitive would leave it, runs only that primitive's route entry
//! (assembled alone, its neighbours' poses still given), releases, and has the
//! referee judge the operation on the fixture:
//! - **follow**: START, the next fixture (a PIVOT) and a CONNECTOR; the cable
//!   in its random starting layout as the simulator draws it. Entry 0 runs.
//!   Asked: the grasp, from where it first held the cable, moves along it to
//!   the hand-off point [`HANDOFF_STANDOFF_M`] before the next fixture (the arc
//!   asked is the planar distance from the clamp exit to that point, less the
//!   arc where the grasp first held).
//! - **pivot**, **slot**, **insert**: START, that fixture and (but for
//!   insert) a CONNECTOR; the cable leaves the clamp and runs taut to the
//!   fingers, held ([`cablebt_sim::start`]) at the hand-off point
//!   [`HANDOFF_STANDOFF_M`] before the fixture, [`HANDOFF_HEIGHT_M`] up (the
//!   cable on the board low in the pad, as the follow leaves it), T's
//!   x along the way, with [`HANDOFF_GRIP_FORCE_N`]; beyond the fingers the
//!   cable lies in a random smooth curve to the plug. Entry 1 runs. Asked: the
//!   pivot wrapped the task's way by the goal layout's taut wrap, the cable in
//!   the slot, the plug in the connector.
//!
//! Success is the referee's operation verdict after the runner's release, with
//! the primitive's tree itself ended in success (an aborted primitive fails
//! its trial whatever it left). A
//! pivot's or a slot's trial first holds the cable where the fingers pinch it
//! when the primitive ends ([`HELD_AFTER`]): in the whole task the fingers
//! slide on and the plug ends in its socket, so the cable past a middle
//! fixture stays tensioned; with no next primitive the trial stands in for it.

use std::f64::consts::{FRAC_PI_3, PI};
use std::time::Instant;

use nalgebra::{Isometry3, Point2, Point3, UnitQuaternion, Vector2, Vector3};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

use cablebt_core::frames::fixture_point_in_board;
use cablebt_core::{Fixture, FixtureType, Pose2D, Task, WrapDirection, spec, validate_task};
use cablebt_sim::judging::referee::{OperationGoal, Referee, Verdict};
use cablebt_sim::start::HeldStart;
use cablebt_skills::AssemblyOptions;

use super::trial::{BenchRun, Judgement, errored, record};
use super::{BenchError, Report, TrialRecord, TrialSpec};
use crate::events::ExecutionState;
use crate::run::{SimRunOutcome, SimTrial, run_trial_on_sim};

/// The rows of Table I, in the paper's order.
pub const ROWS: [&str; 4] = ["follow", "pivot", "slot", "insert"];
/// How far before a fixture's centre a hand-off leaves the TCP, m (along the
/// way from the previous fixture).
pub const HANDOFF_STANDOFF_M: f64 = 0.05;
/// TCP height of a hand-off, m: where the follow before a fixture leaves it
/// (PlanFollow's `follow_height_m`, which trees/follow.xml leaves at its
/// default; a test holds the two equal), the fingertips just off the board.
pub const HANDOFF_HEIGHT_M: f64 = 0.0003;
/// Height of the held cable's centreline at a hand-off, m: resting on the
/// board low in the pad, as the follow leaves it (its radius, and 0.1 mm the
/// settling takes up).
pub const HANDOFF_CABLE_HEIGHT_M: f64 = 0.5 * spec::cable::DIAMETER_M + 0.0001;
/// Grasp force of the held start, N (the gripper's least).
pub const HANDOFF_GRIP_FORCE_N: f64 = spec::gripper::MIN_FORCE_N;
/// The rows whose trial ends with the cable held where the fingers pinch it
/// before the release, standing in for the rest of the route
/// ([`cablebt_sim::handoff`]): the middle primitives. A follow's judgement is
/// of the grasp itself, and an insertion's plug is held by its socket.
pub const HELD_AFTER: [&str; 2] = ["pivot", "slot"];
/// Boards drawn for a trial before giving up on a valid one.
pub const MAX_BOARD_DRAWS: usize = 200;
/// Salt of the board draw's random stream (apart from the scenario's).
const BOARD_STREAM: u64 = 0xb0a2_d5ee_d000_0001;

/// One trial's setup.
#[derive(Debug, Clone)]
pub struct PrimitiveSetup {
    /// The board (a valid task, fixtures at their nominal poses).
    pub board: Task,
    /// The route entry that runs.
    pub entry: usize,
    /// The cable in the fingers at the start (all but follow).
    pub held_start: Option<HeldStart>,
    /// Where the hand-off is, in B (the follow's end, the others' start).
    pub handoff_in_board_m: Point3<f64>,
    /// The clamp exit by the nominal START pose, in B.
    pub exit_in_board_m: Point3<f64>,
}

/// The route of a row, the names of its rows checked.
pub fn rows_from(names: &[String]) -> Result<Vec<String>, BenchError> {
    if names.is_empty() {
        return Ok(ROWS.iter().map(|r| (*r).to_owned()).collect());
    }
    for name in names {
        if !ROWS.contains(&name.as_str()) {
            return Err(BenchError::Input {
                problem: format!("--rows: {name:?} is not one of {}", ROWS.join(", ")),
            });
        }
    }
    Ok(names.to_vec())
}

fn fixture(id: &str, kind: FixtureType, at: Point2<f64>, yaw: f64) -> Fixture {
    Fixture {
        id: id.to_owned(),
        kind: Some(kind),
        pose: Pose2D {
            x: at.x,
            y: at.y,
            yaw,
        },
        wrap: None,
    }
}

fn dir(angle: f64) -> Vector2<f64> {
    Vector2::new(angle.cos(), angle.sin())
}

fn xy(p: &Pose2D) -> Point2<f64> {
    Point2::new(p.x, p.y)
}

/// One candidate board of `row` and the index of its target fixture.
fn draw_board(row: &str, rng: &mut Pcg64) -> Option<(Task, usize)> {
    let start_at = Point2::new(rng.random_range(0.06..0.10), rng.random_range(0.10..0.35));
    let theta: f64 = rng.random_range(-0.35..0.35);
    let start = fixture(
        "start",
        FixtureType::Start,
        start_at,
        theta + rng.random_range(-0.1..0.1),
    );
    let wrap = if rng.random_bool(0.5) {
        WrapDirection::Ccw
    } else {
        WrapDirection::Cw
    };
    let sign = if wrap == WrapDirection::Ccw {
        1.0
    } else {
        -1.0
    };
    let route = match row {
        "follow" | "pivot" => {
            let peg_at = start_at + dir(theta) * rng.random_range(0.16..0.22);
            let mut peg = fixture("peg", FixtureType::Pivot, peg_at, 0.0);
            peg.wrap = Some(wrap);
            let out = theta + sign * rng.random_range(FRAC_PI_3..2.0 * FRAC_PI_3);
            let conn_at = peg_at + dir(out) * rng.random_range(0.12..0.16);
            vec![
                start,
                peg,
                fixture("conn", FixtureType::Connector, conn_at, out),
            ]
        }
        "slot" => {
            let slot_at = start_at + dir(theta) * rng.random_range(0.16..0.22);
            let yaw = theta + rng.random_range(-0.2..0.2);
            let out = yaw + rng.random_range(-0.5..0.5);
            let conn_at = slot_at + dir(out) * rng.random_range(0.12..0.16);
            vec![
                start,
                fixture("slot", FixtureType::Slot, slot_at, yaw),
                fixture("conn", FixtureType::Connector, conn_at, out),
            ]
        }
        "insert" => {
            let conn_at = start_at + dir(theta) * rng.random_range(0.18..0.26);
            let yaw = theta + rng.random_range(-0.2..0.2);
            vec![start, fixture("conn", FixtureType::Connector, conn_at, yaw)]
        }
        _ => return None,
    };
    let task = Task {
        board_id: format!("bench-{row}"),
        route,
    };
    let target = if row == "follow" { 0 } else { 1 };
    validate_task(&task).is_ok().then_some((task, target))
}

/// Draws the setup of a trial of `row` from `seed` (its own stream; the
/// scenario's noise is drawn from the same seed by the simulator).
pub fn setup(row: &str, seed: u64) -> Result<PrimitiveSetup, BenchError> {
    let mut rng = Pcg64::seed_from_u64(seed ^ BOARD_STREAM);
    let (board, entry) = (0..MAX_BOARD_DRAWS)
        .find_map(|_| draw_board(row, &mut rng))
        .ok_or_else(|| BenchError::Input {
            problem: format!(
                "{row}: no valid board in {MAX_BOARD_DRAWS} draws for seed {seed} (or not a row)"
            ),
        })?;
    let [ex, ey, ez] = spec::start::CABLE_EXIT_IN_FIXTURE_M;
    let exit = fixture_point_in_board(&board.route[0].pose, Point3::new(ex, ey, ez));
    // The hand-off before the fixture after START (the follow's target, the
    // others' own fixture).
    let toward = xy(&board.route[1].pose);
    let d = (toward - Point2::new(exit.x, exit.y))
        .try_normalize(1e-9)
        .unwrap_or_else(Vector2::x);
    let at = toward - d * HANDOFF_STANDOFF_M;
    let handoff = Point3::new(at.x, at.y, HANDOFF_HEIGHT_M);
    let held_start = (row != "follow").then(|| HeldStart {
        tcp_in_board: Isometry3::from_parts(
            handoff.coords.into(),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), d.y.atan2(d.x))
                * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI),
        ),
        grip_force_n: HANDOFF_GRIP_FORCE_N,
        waypoints_in_board_m: Vec::new(),
        cable_z_in_tcp_m: HANDOFF_HEIGHT_M - HANDOFF_CABLE_HEIGHT_M,
    });
    Ok(PrimitiveSetup {
        board,
        entry,
        held_start,
        handoff_in_board_m: handoff,
        exit_in_board_m: exit,
    })
}

/// The operation a row asks on `setup`'s board, and when it is taken to begin.
fn goal(
    row: &str,
    setup: &PrimitiveSetup,
    referee: &Referee,
    outcome: &SimRunOutcome,
) -> (OperationGoal, f64) {
    let fixture = &setup.board.route[setup.entry.max(1)];
    let id = fixture.id.clone();
    match row {
        "follow" => {
            // From the first snapshot that held the cable (the follow's own
            // grasp) to the hand-off point.
            let first = outcome
                .history
                .samples()
                .iter()
                .find(|s| s.grasped_arc_length_m.is_some());
            let started_s = first.map_or(0.0, |s| s.time_s);
            let s0 = first.and_then(|s| s.grasped_arc_length_m).unwrap_or(0.0);
            let h = setup.handoff_in_board_m - setup.exit_in_board_m;
            let wanted = Vector2::new(h.x, h.y).norm();
            (
                OperationGoal::Follow {
                    arc_length_m: (wanted - s0).max(0.0),
                },
                started_s,
            )
        }
        "pivot" => (
            OperationGoal::Pivot {
                fixture_id: id,
                direction: fixture.wrap.unwrap_or(WrapDirection::Ccw),
                angle_rad: referee.task_wrap_rad(setup.entry).unwrap_or(0.0),
            },
            0.0,
        ),
        "slot" => (OperationGoal::Slot { fixture_id: id }, 0.0),
        _ => (OperationGoal::Insert { fixture_id: id }, 0.0),
    }
}

fn judgement(verdict: Verdict) -> Judgement {
    let reason = match (&verdict.not_judged, &verdict.failure) {
        (Some(why), _) => Some(format!("not judged: {why}")),
        (None, Some((_, why))) => Some(why.clone()),
        (None, None) if !verdict.success => Some(verdict.detail.clone()),
        _ => None,
    };
    Judgement {
        success: verdict.success,
        failure_mode: verdict.failure.map(|f| f.0),
        reason,
    }
}

/// A trial succeeds only when the world holds the fixture *and* the primitive
/// itself ended in success: a tree that aborted (a protective stop, a grip
/// that found nothing) did not perform the primitive properly, whatever state
/// it left (it would have ended the whole task there). Such a trial keeps the
/// referee's mode-less judgement with the execution's reason.
fn primitive_ended(judged: Judgement, outcome: &SimRunOutcome) -> Judgement {
    let e = &outcome.execution;
    if !judged.success || e.state == ExecutionState::Succeeded {
        return judged;
    }
    Judgement {
        success: false,
        failure_mode: None,
        reason: Some(format!(
            "the fixture holds, but the primitive ended {}: {}",
            e.state,
            e.failure_reason.as_deref().unwrap_or("no reason given")
        )),
    }
}

/// Runs one trial of a row.
pub fn run_trial(run: &BenchRun, spec: &TrialSpec) -> TrialRecord {
    let started = Instant::now();
    let setup = match setup(&spec.row, spec.seed) {
        Ok(s) => s,
        Err(e) => return errored(spec, e.to_string(), started),
    };
    let trial = SimTrial {
        options: run.options(setup.board.clone(), spec.seed),
        trees: run.trees(),
        assembly: AssemblyOptions {
            first_entry: setup.entry,
            entries: Some(1),
            ..AssemblyOptions::default()
        },
        held_start: setup.held_start.clone(),
        params: run.params.clone(),
        hold_at_handoff: HELD_AFTER.contains(&spec.row.as_str()),
    };
    let mut trace = run.trace();
    trace.note(|| {
        format!(
            "board: {}",
            serde_json::to_string(&setup.board).unwrap_or_default()
        )
    });
    let outcome = match run_trial_on_sim(&setup.board, &trial, |e| trace.record(e)) {
        Ok(o) => o,
        Err(e) => return errored(spec, e.to_string(), started),
    };
    let referee = Referee::new(&outcome.scenario);
    let (goal, started_s) = goal(&spec.row, &setup, &referee, &outcome);
    let judged = match referee.judge_operation_in(&goal, &outcome.history, started_s) {
        Ok(verdict) => primitive_ended(judgement(verdict), &outcome),
        Err(e) => Judgement {
            success: false,
            failure_mode: None,
            reason: Some(format!("not judged: {e}")),
        },
    };
    run.write_trace(spec, trace, &outcome, judged.reason.as_deref());
    record(spec, &outcome, judged, started)
}

/// Table I over `rows` (every row when empty).
pub fn run(run: &BenchRun, rows: &[String]) -> Result<Report, BenchError> {
    let rows = rows_from(rows)?;
    let specs = run.specs(&rows);
    Ok(run.sweep("primitives", specs, |spec| run_trial(run, spec)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_row_draws_valid_boards_with_the_hand_off_before_its_fixture() {
        for row in ROWS {
            for seed in 0..20 {
                let s = setup(row, seed).unwrap();
                assert_eq!(validate_task(&s.board), Ok(()));
                let target = xy(&s.board.route[1].pose);
                let gap =
                    (Point2::new(s.handoff_in_board_m.x, s.handoff_in_board_m.y) - target).norm();
                assert!((gap - HANDOFF_STANDOFF_M).abs() < 1e-9);
                assert_eq!(s.held_start.is_some(), row != "follow");
                assert_eq!(s.entry, usize::from(row != "follow"));
            }
            assert_ne!(
                setup(row, 1).unwrap().board.route[1].pose,
                setup(row, 2).unwrap().board.route[1].pose,
                "{row}: the poses vary per trial"
            );
        }
    }

    /// The held start stands where the shipped follow ends: its TCP height is
    /// the follow's `follow_height_m`, PlanFollow's default (the follow tree
    /// leaves the port out, so no parameter sets it).
    #[test]
    fn the_hand_off_height_is_the_shipped_follows() {
        let follow = include_str!("../../trees/follow.xml");
        let plan = follow
            .lines()
            .find(|l| l.trim_start().starts_with("<PlanFollow "))
            .expect("follow.xml plans with PlanFollow");
        assert!(!plan.contains("follow_height_m="), "{plan}");
        let nodes = cablebt_skills::NodeLibrary::standard();
        let default = nodes
            .get("PlanFollow")
            .and_then(|n| n.port("follow_height_m"))
            .and_then(|p| p.default.clone())
            .expect("PlanFollow declares follow_height_m with a default");
        let height: f64 = default.parse().unwrap();
        assert!(
            (height - HANDOFF_HEIGHT_M).abs() < 1e-12,
            "{height} vs {HANDOFF_HEIGHT_M}"
        );
    }

    #[test]
    fn unknown_rows_are_refused_by_name() {
        let err = rows_from(&["twist".into()]).unwrap_err();
        assert!(err.to_string().contains("twist"), "{err}");
        assert_eq!(rows_from(&[]).unwrap().len(), 4);
    }
}
