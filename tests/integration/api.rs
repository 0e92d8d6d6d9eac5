//! The SkillServer RPCs end to end: validation, a run to the end, cancel,
//! one execution at a time, inspection.

use cablebt_proto::v1;
use cablebt_proto::v1::execution_event::Event;
use tonic::Code;
use tonic_types::StatusExt;

use crate::harness::{
    TestServer, collect_events, example_task, final_result, realtime, scripted_mock,
};

fn validate_request(task: v1::Task) -> v1::ValidateTaskRequest {
    v1::ValidateTaskRequest { task: Some(task) }
}

fn start_request(task: v1::Task) -> v1::StartExecutionRequest {
    v1::StartExecutionRequest {
        task: Some(task),
        ..Default::default()
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn validate_task_returns_the_assembled_tree_without_moving() {
    let server = TestServer::start().await;
    let mut client = server.client().await;
    let response = client
        .validate_task(validate_request(example_task()))
        .await
        .unwrap()
        .into_inner();
    assert_eq!(response.primitive_count, 6);
    assert!(
        (response.cable_path_lower_bound_m - 0.493).abs() < 0.001,
        "cable bound {}",
        response.cable_path_lower_bound_m
    );
    let tree = response.tree.unwrap();
    assert_eq!(tree.root_id, 0);
    assert!(
        tree.xml.contains("<BehaviorTree ID=\"task\">"),
        "{}",
        tree.xml
    );
    let root = &tree.nodes[0];
    assert_eq!(root.parent_id, None);
    assert_eq!(
        root.children.len(),
        12,
        "a hand-off read, then six primitives with a re-tension between each two"
    );
    let primitives: Vec<(u32, String, String)> = tree
        .nodes
        .iter()
        .filter_map(|n| n.primitive.as_ref())
        .map(|p| (p.route_index, p.fixture_id.clone(), p.primitive.clone()))
        .collect();
    assert_eq!(
        primitives,
        [
            (0, "start".into(), "follow".into()),
            (1, "slot-1".into(), "slot".into()),
            (2, "peg-1".into(), "pivot".into()),
            (3, "slot-2".into(), "slot".into()),
            (4, "peg-2".into(), "pivot".into()),
            (5, "usb".into(), "insert".into()),
        ]
    );
    assert!(
        tree.nodes
            .iter()
            .all(|n| n.status() == v1::NodeStatus::Idle)
    );
    assert!(
        server.mock.arm.commands().is_empty() && server.mock.gripper.commands().is_empty(),
        "ValidateTask moved something"
    );
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn invalid_task_is_refused_with_invalid_argument_naming_the_field_path() {
    let server = TestServer::start().await;
    let mut client = server.client().await;

    let mut task = example_task();
    task.route[3].pose.as_mut().unwrap().x = f64::NAN;
    task.route[2].r#type = 42;
    for status in [
        client
            .validate_task(validate_request(task.clone()))
            .await
            .unwrap_err(),
        client
            .start_execution(start_request(task.clone()))
            .await
            .unwrap_err(),
    ] {
        assert_eq!(status.code(), Code::InvalidArgument, "{status:?}");
        assert!(
            status.message().contains("route[3].pose.x"),
            "{}",
            status.message()
        );
        assert!(
            status.message().contains("route[2].type"),
            "{}",
            status.message()
        );
        let bad_request = status
            .get_details_bad_request()
            .expect("a google.rpc.BadRequest detail");
        let fields: Vec<&str> = bad_request
            .field_violations
            .iter()
            .map(|v| v.field.as_str())
            .collect();
        assert!(fields.contains(&"task.route[3].pose.x"), "{fields:?}");
        assert!(fields.contains(&"task.route[2].type"), "{fields:?}");
    }

    let empty = client
        .validate_task(validate_request(v1::Task::default()))
        .await
        .unwrap_err();
    assert_eq!(empty.code(), Code::InvalidArgument);
    assert!(
        empty.message().contains("route: is empty"),
        "{}",
        empty.message()
    );

    let missing = client
        .validate_task(v1::ValidateTaskRequest { task: None })
        .await
        .unwrap_err();
    assert_eq!(missing.code(), Code::InvalidArgument);
    assert!(
        missing.message().contains("task is required"),
        "{}",
        missing.message()
    );

    assert!(
        server.mock.arm.commands().is_empty(),
        "a refused task moved the arm"
    );
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn execution_runs_to_success_on_the_mock_and_watchers_replay_its_log() {
    let server = TestServer::start_succeeding().await;
    let mut client = server.client().await;
    let started = client
        .start_execution(start_request(example_task()))
        .await
        .unwrap()
        .into_inner();
    let id = started.execution_id.clone();
    assert!(!id.is_empty());

    let events = collect_events(&mut client, &id, 0).await;
    let sequences: Vec<u64> = events.iter().map(|e| e.sequence).collect();
    assert_eq!(
        sequences,
        (0..events.len() as u64).collect::<Vec<_>>(),
        "sequence numbers from 0 without gaps"
    );
    let states: Vec<(v1::ExecutionState, v1::ExecutionState)> = events
        .iter()
        .filter_map(|e| match &e.event {
            Some(Event::StateChanged(s)) => Some((s.previous(), s.state())),
            _ => None,
        })
        .collect();
    use v1::ExecutionState::{Accepted, Executing, Succeeded, Unspecified};
    assert_eq!(
        states,
        [
            (Unspecified, Accepted),
            (Accepted, Executing),
            (Executing, Succeeded)
        ]
    );
    let result = final_result(&events);
    assert_eq!(
        result.state(),
        Succeeded,
        "the run did not succeed: {}",
        result.failure_reason
    );
    assert_eq!(
        result.progress,
        Some(v1::Progress {
            primitives_done: 6,
            primitives_total: 6
        })
    );

    let started_fixtures: Vec<String> = events
        .iter()
        .filter_map(|e| match &e.event {
            Some(Event::PrimitiveStarted(p)) => p.primitive.as_ref().map(|p| p.fixture_id.clone()),
            _ => None,
        })
        .collect();
    assert_eq!(
        started_fixtures,
        ["start", "slot-1", "peg-1", "slot-2", "peg-2", "usb"]
    );
    let finished: Vec<(String, v1::NodeStatus)> = events
        .iter()
        .filter_map(|e| match &e.event {
            Some(Event::PrimitiveFinished(p)) => {
                Some((p.primitive.as_ref()?.fixture_id.clone(), p.status()))
            }
            _ => None,
        })
        .collect();
    assert!(
        finished.iter().all(|(_, s)| *s == v1::NodeStatus::Success),
        "{finished:?}"
    );
    assert_eq!(finished.len(), 6);
    let progress: Vec<u32> = events
        .iter()
        .filter_map(|e| match &e.event {
            Some(Event::Progress(p)) => Some(p.primitives_done),
            _ => None,
        })
        .collect();
    assert_eq!(progress, [1, 2, 3, 4, 5, 6]);
    let transitions = events
        .iter()
        .filter(|e| matches!(e.event, Some(Event::NodeStatusChanged(_))))
        .count();
    assert!(transitions > 100, "only {transitions} node transitions");
    assert!(
        events
            .windows(2)
            .all(|w| w[0].time_s <= w[1].time_s && w[0].tick <= w[1].tick),
        "events go back in time"
    );

    // A late watcher gets the same log from the history; one resuming from a
    // sequence number gets exactly the rest.
    let replay = collect_events(&mut client, &id, 0).await;
    assert_eq!(replay, events);
    let from = events.len() as u64 - 5;
    let tail = collect_events(&mut client, &id, from).await;
    assert_eq!(tail, events[events.len() - 5..]);

    let execution = client
        .get_execution(v1::GetExecutionRequest {
            execution_id: id.clone(),
        })
        .await
        .unwrap()
        .into_inner()
        .execution
        .unwrap();
    assert_eq!(execution.state(), Succeeded);
    assert_eq!(execution.event_count, events.len() as u64);
    assert_eq!(execution.tick_count, result.tick_count);
    assert!(execution.elapsed_s > 1.0, "elapsed {}", execution.elapsed_s);
    // One tick a period of rig time: 250 Hz.
    let period_s = 1.0 / crate::harness::fast().rate_hz;
    assert!(
        (execution.elapsed_s - execution.tick_count as f64 * period_s).abs() < 1e-6,
        "{} s for {} ticks",
        execution.elapsed_s,
        execution.tick_count
    );

    let tree = client
        .get_tree(v1::GetTreeRequest {
            execution_id: id.clone(),
        })
        .await
        .unwrap()
        .into_inner()
        .tree
        .unwrap();
    assert_eq!(tree.nodes[0].status(), v1::NodeStatus::Success);

    let cancel_late = client
        .cancel_execution(v1::CancelExecutionRequest { execution_id: id })
        .await
        .unwrap_err();
    assert_eq!(cancel_late.code(), Code::FailedPrecondition);
    assert!(
        cancel_late.message().contains("SUCCEEDED"),
        "{}",
        cancel_late.message()
    );
    server.stop().await;
}

/// Follows execution `id` until node `name` is RUNNING; returns its id.
async fn wait_until_running(
    client: &mut cablebt_proto::v1::skill_server_client::SkillServerClient<
        tonic::transport::Channel,
    >,
    id: &str,
    name: &str,
) -> u32 {
    let mut stream = client
        .watch_execution(v1::WatchExecutionRequest {
            execution_id: id.to_owned(),
            from_sequence: 0,
        })
        .await
        .unwrap()
        .into_inner();
    let wait = async {
        while let Some(event) = stream.message().await.unwrap() {
            if let Some(Event::NodeStatusChanged(n)) = &event.event
                && n.name == name
                && n.status() == v1::NodeStatus::Running
            {
                return Some(n.node_id);
            }
            if let Some(Event::Result(r)) = &event.event {
                panic!(
                    "ended {:?} before {name} ran: {}",
                    r.state(),
                    r.failure_reason
                );
            }
        }
        None
    };
    tokio::time::timeout(crate::harness::EVENT_TIMEOUT, wait)
        .await
        .unwrap_or_else(|_| panic!("{name} never ran"))
        .unwrap_or_else(|| panic!("the stream ended before {name} ran"))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cancel_midway_halts_the_running_leaf_and_ends_canceled() {
    let server = TestServer::start_with(scripted_mock(), realtime()).await;
    let mut client = server.client().await;
    let id = client
        .start_execution(start_request(example_task()))
        .await
        .unwrap()
        .into_inner()
        .execution_id;

    // "above the grasp" moves the arm at 5 cm/s over several centimetres: at
    // real-time pace it is still running when the cancel arrives.
    let leaf = wait_until_running(&mut client, &id, "above the grasp").await;
    let canceled = client
        .cancel_execution(v1::CancelExecutionRequest {
            execution_id: id.clone(),
        })
        .await
        .unwrap()
        .into_inner()
        .execution
        .unwrap();
    assert!(
        matches!(
            canceled.state(),
            v1::ExecutionState::Canceling | v1::ExecutionState::Canceled
        ),
        "{canceled:?}"
    );

    let events = collect_events(&mut client, &id, 0).await;
    let result = final_result(&events);
    assert_eq!(
        result.state(),
        v1::ExecutionState::Canceled,
        "{}",
        result.failure_reason
    );
    let canceling = events
        .iter()
        .find(|e| {
            matches!(&e.event, Some(Event::StateChanged(s)) if s.state() == v1::ExecutionState::Canceling)
        })
        .expect("no CANCELING event");
    let halted = events.iter().find(|e| {
        e.sequence > canceling.sequence
            && matches!(&e.event, Some(Event::NodeStatusChanged(n))
                if n.node_id == leaf
                    && n.previous() == v1::NodeStatus::Running
                    && n.status() == v1::NodeStatus::Idle)
    });
    assert!(halted.is_some(), "the running leaf {leaf} was never halted");
    let primitive_halted = events.iter().any(|e| {
        matches!(&e.event, Some(Event::PrimitiveFinished(p)) if p.status() == v1::NodeStatus::Idle)
    });
    assert!(primitive_halted, "no primitive reported halted");

    // The leaf's halt stopped the arm after the cancel.
    let stops_after_cancel = server
        .mock
        .arm
        .commands()
        .iter()
        .filter(|c| {
            c.command.call() == cablebt_hw::ArmCall::Stop && c.t_s >= canceling.time_s - 1e-9
        })
        .count();
    assert!(
        stops_after_cancel >= 1,
        "the arm got no Stop after the cancel"
    );

    // Cancelling again is no error.
    let again = client
        .cancel_execution(v1::CancelExecutionRequest { execution_id: id })
        .await
        .unwrap()
        .into_inner()
        .execution
        .unwrap();
    assert_eq!(again.state(), v1::ExecutionState::Canceled);
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_second_execution_is_refused_while_one_runs() {
    let server = TestServer::start_with(scripted_mock(), realtime()).await;
    let mut client = server.client().await;
    let first = client
        .start_execution(start_request(example_task()))
        .await
        .unwrap()
        .into_inner()
        .execution_id;
    let busy = client
        .start_execution(start_request(example_task()))
        .await
        .unwrap_err();
    assert_eq!(busy.code(), Code::FailedPrecondition, "{busy:?}");
    assert!(busy.message().contains(&first), "{}", busy.message());
    // The running execution's id as a structured detail.
    let info = busy
        .get_details_error_info()
        .expect("a google.rpc.ErrorInfo detail");
    assert_eq!(info.reason, cablebt::CELL_BUSY_REASON);
    assert_eq!(info.domain, cablebt::ERROR_DOMAIN);
    assert_eq!(info.metadata.get("execution_id"), Some(&first));

    client
        .cancel_execution(v1::CancelExecutionRequest {
            execution_id: first.clone(),
        })
        .await
        .unwrap();
    let result = final_result(&collect_events(&mut client, &first, 0).await);
    assert_eq!(result.state(), v1::ExecutionState::Canceled);

    let second = client
        .start_execution(start_request(example_task()))
        .await
        .unwrap()
        .into_inner()
        .execution_id;
    assert_ne!(second, first);
    // Shutting down with an execution running aborts it and ends its stream.
    let mut watcher = client.clone();
    let watch = tokio::spawn(async move { collect_events(&mut watcher, &second, 0).await });
    tokio::time::sleep(std::time::Duration::from_millis(100)).await;
    server.stop().await;
    let result = final_result(&watch.await.unwrap());
    assert_eq!(result.state(), v1::ExecutionState::Aborted);
    assert!(
        result.failure_reason.contains("shut down"),
        "{}",
        result.failure_reason
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn unknown_executions_are_not_found_and_skills_are_listed() {
    let server = TestServer::start().await;
    let mut client = server.client().await;
    let missing = client
        .get_execution(v1::GetExecutionRequest {
            execution_id: "no-such".into(),
        })
        .await
        .unwrap_err();
    assert_eq!(missing.code(), Code::NotFound);
    let watch = client
        .watch_execution(v1::WatchExecutionRequest {
            execution_id: "no-such".into(),
            from_sequence: 0,
        })
        .await
        .unwrap_err();
    assert_eq!(watch.code(), Code::NotFound);
    let empty = client
        .get_tree(v1::GetTreeRequest {
            execution_id: String::new(),
        })
        .await
        .unwrap_err();
    assert_eq!(empty.code(), Code::InvalidArgument);

    let skills = client
        .list_skills(v1::ListSkillsRequest {})
        .await
        .unwrap()
        .into_inner();
    let primitives: Vec<&str> = skills.primitives.iter().map(|s| s.name.as_str()).collect();
    for name in ["follow", "pivot", "slot", "insert"] {
        assert!(
            primitives.contains(&name),
            "{name} missing from {primitives:?}"
        );
    }
    let pivot = skills
        .primitives
        .iter()
        .find(|s| s.name == "pivot")
        .unwrap();
    assert!(
        pivot.ports.iter().any(|p| p.name == "wrap"),
        "{:?}",
        pivot.ports
    );
    let move_to = skills
        .nodes
        .iter()
        .find(|s| s.name == "MoveToPose")
        .expect("MoveToPose among the nodes");
    assert_eq!(move_to.category(), v1::NodeCategory::Action);
    assert!(
        move_to
            .ports
            .iter()
            .all(|p| p.direction() != v1::PortDirection::Unspecified)
    );
    assert!(skills.nodes.iter().any(|s| s.name == "Sequence"));
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_watcher_that_does_not_read_never_holds_up_the_loop() {
    // The tactile trees on the scripted mock: several times a watcher's
    // buffer of events before the run ends (at the first pivot, whose peg the
    // mock never lets it feel).
    let server = TestServer::start().await;
    let mut client = server.client().await;
    let id = client
        .start_execution(start_request(example_task()))
        .await
        .unwrap()
        .into_inner()
        .execution_id;
    // Open a stream and read nothing from it while the run goes on: far more
    // events than any buffer holds are recorded meanwhile.
    let mut stalled = client
        .watch_execution(v1::WatchExecutionRequest {
            execution_id: id.clone(),
            from_sequence: 0,
        })
        .await
        .unwrap()
        .into_inner();
    let done = async {
        loop {
            let execution = client
                .get_execution(v1::GetExecutionRequest {
                    execution_id: id.clone(),
                })
                .await
                .unwrap()
                .into_inner()
                .execution
                .unwrap();
            if matches!(
                execution.state(),
                v1::ExecutionState::Succeeded | v1::ExecutionState::Aborted
            ) {
                return execution;
            }
            tokio::time::sleep(std::time::Duration::from_millis(20)).await;
        }
    };
    let execution = tokio::time::timeout(crate::harness::EVENT_TIMEOUT, done)
        .await
        .expect("the run never ended while a watcher stalled");
    assert!(
        execution.event_count > 3 * cablebt::WATCH_BUFFER as u64,
        "only {} events, against a watcher's buffer of {}",
        execution.event_count,
        cablebt::WATCH_BUFFER
    );

    // The stalled watcher then gets every event, in order, from the log.
    let mut sequences = Vec::new();
    while let Some(event) = stalled.message().await.unwrap() {
        sequences.push(event.sequence);
    }
    assert_eq!(sequences, (0..execution.event_count).collect::<Vec<_>>());
    server.stop().await;
}

/// The plain cell-like mock has no board, walls or pegs to feel: the first
/// slot's seated check never feels the walls resist its tug, and the run aborts
/// with the tree's own reason, naming where.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_failing_tree_aborts_with_its_failure_reason() {
    let server = TestServer::start_with(
        cablebt_hw::mock::MockRig::cell_like(),
        crate::harness::fast(),
    )
    .await;
    let mut client = server.client().await;
    let id = client
        .start_execution(start_request(example_task()))
        .await
        .unwrap()
        .into_inner()
        .execution_id;
    let events = collect_events(&mut client, &id, 0).await;
    let result = final_result(&events);
    assert_eq!(result.state(), v1::ExecutionState::Aborted);
    assert!(
        result.failure_reason.contains("route[1] slot slot-1"),
        "the reason does not name where it failed: {}",
        result.failure_reason
    );
    let last_primitive = events.iter().rev().find_map(|e| match &e.event {
        Some(Event::PrimitiveFinished(p)) => Some((p.primitive.clone()?.fixture_id, p.status())),
        _ => None,
    });
    assert_eq!(
        last_primitive,
        Some(("slot-1".to_owned(), v1::NodeStatus::Failure))
    );
    let execution = client
        .get_execution(v1::GetExecutionRequest { execution_id: id })
        .await
        .unwrap()
        .into_inner()
        .execution
        .unwrap();
    assert_eq!(execution.failure_reason, result.failure_reason);
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_rig_clock_failure_aborts_with_the_device_error() {
    let mock = scripted_mock();
    mock.clock.fail_next(cablebt_hw::HwError::Communication {
        device: cablebt_hw::Device::Clock,
        detail: "RTDE link dropped".into(),
    });
    let server = TestServer::start_with(mock, crate::harness::fast()).await;
    let mut client = server.client().await;
    let id = client
        .start_execution(start_request(example_task()))
        .await
        .unwrap()
        .into_inner()
        .execution_id;
    let result = final_result(&collect_events(&mut client, &id, 0).await);
    assert_eq!(result.state(), v1::ExecutionState::Aborted);
    assert!(
        result.failure_reason.contains("rig clock") && result.failure_reason.contains("RTDE"),
        "{}",
        result.failure_reason
    );
    // The cell is free again.
    client
        .start_execution(start_request(example_task()))
        .await
        .unwrap();
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_execution_over_its_time_limit_is_aborted() {
    let control = cablebt::ControlConfig {
        max_duration_s: 1.0,
        ..crate::harness::fast()
    };
    let server = TestServer::start_with(scripted_mock(), control).await;
    let mut client = server.client().await;
    let id = client
        .start_execution(start_request(example_task()))
        .await
        .unwrap()
        .into_inner()
        .execution_id;
    let result = final_result(&collect_events(&mut client, &id, 0).await);
    assert_eq!(result.state(), v1::ExecutionState::Aborted);
    assert!(
        result.failure_reason.contains("1.0 s"),
        "{}",
        result.failure_reason
    );
    assert_eq!(result.tick_count, 250, "1 s at 250 Hz");
    server.stop().await;
}
