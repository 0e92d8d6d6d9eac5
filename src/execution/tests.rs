//! The execution log's unit tests.

use super::*;

fn example_plan() -> Plan {
    let skills = SkillSet::standard().unwrap();
    let task =
        cablebt_core::taskfile::parse_task_json(include_str!("../../examples/task.json")).unwrap();
    skills.plan(&task).unwrap()
}

fn trace(tick: u64, node_id: NodeId, previous: NodeStatus, status: NodeStatus) -> TraceEvent {
    TraceEvent {
        tick,
        time_s: tick as f64 * 0.004,
        node_id,
        previous,
        status,
        detail: None,
    }
}

/// The events other than node transitions, in a compact form.
fn summary(execution: &Execution) -> Vec<String> {
    let (events, _) = execution.events_from(0);
    events
        .iter()
        .filter_map(|e| match &e.kind {
            EventKind::StateChanged { state, .. } => Some(format!("state {state}")),
            EventKind::NodeStatus { .. } | EventKind::TactileSample(_) => None,
            EventKind::PrimitiveStarted { primitive } => {
                Some(format!("start {}", primitive.fixture_id))
            }
            EventKind::PrimitiveFinished {
                primitive, status, ..
            } => Some(format!("end {} {status}", primitive.fixture_id)),
            EventKind::Progress(p) => Some(format!(
                "progress {}/{}",
                p.primitives_done, p.primitives_total
            )),
            EventKind::Finished(r) => Some(format!("result {}", r.state)),
        })
        .collect()
}

#[test]
fn primitive_events_follow_the_status_of_each_primitive_subtree_root() {
    use NodeStatus::{Idle, Running, Success};
    let plan = example_plan();
    let roots: Vec<NodeId> = plan
        .nodes
        .iter()
        .filter(|n| n.primitive.is_some())
        .map(|n| n.id)
        .collect();
    let execution = Execution::new("e-1".into(), "b".into(), &plan, 0.0);
    assert!(execution.begin(0.0));
    execution.record_tick(1, 0.004, vec![trace(1, roots[0], Idle, Running)]);
    // A primitive that finishes within one tick still reports its start.
    execution.record_tick(
        2,
        0.008,
        vec![
            trace(2, roots[0], Running, Success),
            trace(2, roots[1], Idle, Success),
            trace(2, roots[2], Idle, Running),
        ],
    );
    // A halt: the running primitive goes back to Idle.
    execution.record_tick(2, 0.008, vec![trace(2, roots[2], Running, Idle)]);
    execution.finish(ExecutionState::Canceled, Some("test".into()), 0.008);
    assert_eq!(
        summary(&execution),
        [
            "state ACCEPTED",
            "state EXECUTING",
            "start start",
            "end start SUCCESS",
            "progress 1/6",
            "start slot-1",
            "end slot-1 SUCCESS",
            "progress 2/6",
            "start peg-1",
            "end peg-1 IDLE",
            "state CANCELED",
            "result CANCELED",
        ]
    );
    let snapshot = execution.snapshot();
    assert_eq!(snapshot.tick_count, 2);
    assert_eq!(snapshot.progress.primitives_done, 2);
    assert_eq!(execution.tree().statuses[roots[2] as usize], Idle);
    let (events, complete) = execution.events_from(0);
    assert!(complete);
    assert!(
        events
            .iter()
            .enumerate()
            .all(|(i, e)| e.sequence == i as u64)
    );
}

#[test]
fn cancel_is_idempotent_but_refused_once_finished_otherwise() {
    let plan = example_plan();
    let execution = Execution::new("e-2".into(), "b".into(), &plan, 0.0);
    let first = execution.request_cancel(0.0).unwrap();
    assert_eq!(first.state, ExecutionState::Canceling);
    assert!(execution.cancel_requested());
    assert!(
        !execution.begin(0.0),
        "the loop must not start a cancelled execution"
    );
    assert_eq!(
        execution.request_cancel(0.0).unwrap().state,
        ExecutionState::Canceling
    );
    execution.finish(ExecutionState::Canceled, None, 0.0);
    execution.finish(ExecutionState::Aborted, None, 0.0);
    assert_eq!(
        execution.state(),
        ExecutionState::Canceled,
        "the first end wins"
    );

    let done = Execution::new("e-3".into(), "b".into(), &plan, 0.0);
    assert!(done.begin(0.0));
    done.finish(ExecutionState::Succeeded, None, 1.0);
    let refused = done.request_cancel(1.0).unwrap_err();
    assert!(
        matches!(refused, ApiError::AlreadyFinished { .. }),
        "{refused}"
    );
}

#[test]
fn long_logs_are_read_in_bounded_batches() {
    let plan = example_plan();
    let execution = Execution::new("e-5".into(), "b".into(), &plan, 0.0);
    assert!(execution.begin(0.0));
    let node = plan.nodes[1].id;
    for tick in 1..=600u64 {
        let (previous, status) = if tick % 2 == 1 {
            (NodeStatus::Idle, NodeStatus::Running)
        } else {
            (NodeStatus::Running, NodeStatus::Idle)
        };
        let now_s = tick as f64 * 0.004;
        execution.record_tick(tick, now_s, vec![trace(tick, node, previous, status)]);
    }
    execution.finish(ExecutionState::Succeeded, None, 2.4);
    let total = execution.snapshot().event_count as usize;
    let (first, complete) = execution.events_from(0);
    assert_eq!(first.len(), EVENT_BATCH);
    assert!(!complete, "a partial batch is not the end");
    let (rest, complete) = execution.events_from(EVENT_BATCH as u64);
    assert!(complete);
    assert_eq!(EVENT_BATCH + rest.len(), total);
}

#[test]
fn events_from_past_the_end_is_empty() {
    let plan = example_plan();
    let execution = Execution::new("e-4".into(), "b".into(), &plan, 0.0);
    let (events, complete) = execution.events_from(100);
    assert!(events.is_empty() && !complete);
    assert_eq!(*execution.subscribe().borrow(), 1, "one event recorded");
}
