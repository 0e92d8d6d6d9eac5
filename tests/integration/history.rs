//! The execution history across restarts, request ids, and the progress an
//! orchestrator reads: a server on a temporary database runs an execution,
//! stops, and a new server on the same database still lists, gets and
//! replays it; a `cablebt serve` process killed (SIGKILL) mid-execution leaves
//! it ABORTED ("interrupted") for the next one.

use std::time::{Duration, Instant};

use cablebt_proto::v1;
use cablebt_proto::v1::skill_server_client::SkillServerClient;
use tonic::Code;
use tonic::transport::Channel;

use crate::harness::{
    TestServer, collect_events, example_task, fast, final_result, get_execution, realtime,
    scripted_mock, stored_config, temp_dir,
};

fn start(task: v1::Task, request_id: &str) -> v1::StartExecutionRequest {
    v1::StartExecutionRequest {
        task: Some(task),
        request_id: request_id.to_owned(),
    }
}

async fn list(
    client: &mut SkillServerClient<Channel>,
    size: u32,
    token: &str,
) -> v1::ListExecutionsResponse {
    client
        .list_executions(v1::ListExecutionsRequest {
            page_size: size,
            page_token: token.to_owned(),
        })
        .await
        .unwrap()
        .into_inner()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn history_answers_list_get_and_watch_after_a_restart() {
    let dir = temp_dir("history-restart");
    let config = stored_config(&dir, fast());
    let baseline = || cablebt::plan::SkillSet::baseline().unwrap();

    let server = TestServer::start_configured(scripted_mock(), baseline(), config.clone()).await;
    let mut client = server.client().await;
    let mut ids = Vec::new();
    for job in ["job-1", "job-2"] {
        let id = client
            .start_execution(start(example_task(), job))
            .await
            .unwrap()
            .into_inner()
            .execution_id;
        let events = collect_events(&mut client, &id, 0).await;
        assert_eq!(final_result(&events).state(), v1::ExecutionState::Succeeded);
        ids.push(id);
    }
    let before = get_execution(&mut client, &ids[1]).await;
    server.stop().await;

    let server = TestServer::start_configured(scripted_mock(), baseline(), config).await;
    let mut client = server.client().await;
    let after = get_execution(&mut client, &ids[1]).await;
    println!(
        "after the restart: {} {:?}, {} ticks, {} events, tick stats {:?}",
        after.id,
        after.state(),
        after.tick_count,
        after.event_count,
        after.tick_stats
    );
    assert_eq!(
        after, before,
        "GetExecution answers from the database as before"
    );
    assert_eq!(after.state(), v1::ExecutionState::Succeeded);
    assert_eq!(after.request_id, "job-2");

    // Newest first, paged.
    let first = list(&mut client, 1, "").await;
    assert_eq!(first.executions.len(), 1);
    assert_eq!(first.executions[0].id, ids[1]);
    assert!(!first.next_page_token.is_empty());
    let second = list(&mut client, 1, &first.next_page_token).await;
    assert_eq!(second.executions[0].id, ids[0]);
    assert!(second.next_page_token.is_empty(), "two in all");
    let bad = client
        .list_executions(v1::ListExecutionsRequest {
            page_size: 1,
            page_token: "not-a-token".into(),
        })
        .await
        .unwrap_err();
    assert_eq!(bad.code(), Code::InvalidArgument, "{bad:?}");

    // The whole log replays, ending with the result; the tree has its statuses.
    let events = collect_events(&mut client, &ids[1], 0).await;
    assert_eq!(events.len() as u64, after.event_count);
    assert_eq!(final_result(&events).state(), v1::ExecutionState::Succeeded);
    let tree = client
        .get_tree(v1::GetTreeRequest {
            execution_id: ids[1].clone(),
        })
        .await
        .unwrap()
        .into_inner()
        .tree
        .unwrap();
    assert_eq!(tree.nodes[0].status(), v1::NodeStatus::Success);

    // A request id from before the restart starts nothing new.
    let repeat = client
        .start_execution(start(example_task(), "job-1"))
        .await
        .unwrap()
        .into_inner();
    assert_eq!(repeat.execution_id, ids[0]);
    assert_eq!(list(&mut client, 10, "").await.executions.len(), 2);
    server.stop().await;
    let _ = std::fs::remove_dir_all(dir);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_repeated_request_id_returns_the_running_execution_with_its_progress() {
    let dir = temp_dir("history-request-id");
    let server = TestServer::start_configured(
        scripted_mock(),
        cablebt::plan::SkillSet::standard().unwrap(),
        stored_config(&dir, realtime()),
    )
    .await;
    let mut client = server.client().await;
    let first = client
        .start_execution(start(example_task(), "order-17"))
        .await
        .unwrap()
        .into_inner()
        .execution_id;
    let again = client
        .start_execution(start(example_task(), "order-17"))
        .await
        .unwrap()
        .into_inner();
    assert_eq!(
        again.execution_id, first,
        "the same execution, not a second one"
    );
    let busy = client
        .start_execution(start(example_task(), "order-18"))
        .await
        .unwrap_err();
    assert_eq!(
        busy.code(),
        Code::FailedPrecondition,
        "another id is a new request"
    );

    // Progress while it runs: the running primitive and the tick timing.
    let deadline = Instant::now() + Duration::from_secs(20);
    let running = loop {
        let e = get_execution(&mut client, &first).await;
        if e.current_primitive.is_some() && e.tick_stats.as_ref().is_some_and(|t| t.count > 10) {
            break e;
        }
        assert!(Instant::now() < deadline, "no primitive running: {e:?}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    let primitive = running.current_primitive.clone().unwrap();
    let ticks = running.tick_stats.unwrap();
    let progress = running.progress.unwrap();
    println!(
        "running {}@{} ({} of {} done), ticks {ticks:?}",
        primitive.primitive,
        primitive.fixture_id,
        progress.primitives_done,
        progress.primitives_total
    );
    assert_eq!(progress.primitives_total, 6);
    assert!(!primitive.fixture_id.is_empty() && !primitive.primitive.is_empty());
    assert!(ticks.duration_p50_s > 0.0 && ticks.duration_p50_s <= ticks.duration_p99_s);
    assert!(ticks.duration_p99_s <= ticks.duration_max_s);
    assert!(
        ticks.duration_p50_s < 0.004,
        "a mock tick takes well under a period: {ticks:?}"
    );
    assert!(ticks.overruns <= ticks.count);

    client
        .cancel_execution(v1::CancelExecutionRequest {
            execution_id: first.clone(),
        })
        .await
        .unwrap();
    let result = final_result(&collect_events(&mut client, &first, 0).await);
    assert_eq!(result.state(), v1::ExecutionState::Canceled);
    let ended = get_execution(&mut client, &first).await;
    assert!(ended.current_primitive.is_none());
    assert!(
        !ended.failure_mode.is_empty(),
        "where it stopped: {ended:?}"
    );
    let too_long = client
        .start_execution(start(example_task(), &"x".repeat(200)))
        .await
        .unwrap_err();
    assert_eq!(too_long.code(), Code::InvalidArgument);
    assert!(
        too_long.message().contains("request_id"),
        "{}",
        too_long.message()
    );
    server.stop().await;
    let _ = std::fs::remove_dir_all(dir);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_bad_history_path_is_refused_naming_the_field() {
    let dir = temp_dir("history-bad-path");
    let blocker = dir.join("file");
    std::fs::write(&blocker, b"not a folder").unwrap();
    let mut config = stored_config(&dir, fast());
    config.history.path = blocker.join("history.sqlite3");
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let err = cablebt::server::run_on_rig_configured(
        listener,
        scripted_mock().rig(),
        cablebt::plan::SkillSet::standard().unwrap(),
        config,
        std::future::pending(),
    )
    .await
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("history.path") && err.contains("file"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// Starts `cablebt serve` on `config`; returns the child and its address.
async fn serve(config: &std::path::Path) -> (std::process::Child, String) {
    use std::io::{BufRead, BufReader};
    use std::process::{Command, Stdio};
    let mut child = Command::new(env!("CARGO_BIN_EXE_cablebt"))
        .args(["serve", "--listen", "127.0.0.1:0", "--config"])
        .arg(config)
        .env("RUST_LOG", "info")
        .env("NO_COLOR", "1")
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = child.stderr.take().unwrap();
    let (tx, rx) = tokio::sync::oneshot::channel();
    std::thread::spawn(move || {
        let mut tx = Some(tx);
        // Keep reading so the child never blocks on a full pipe.
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if let Some(rest) = line.split("address=").nth(1)
                && let Some(tx) = tx.take()
            {
                let _ = tx.send(rest.trim().to_owned());
            }
        }
    });
    let address = tokio::time::timeout(Duration::from_secs(60), rx)
        .await
        .expect("cablebt serve never logged its address")
        .expect("cablebt serve ended without logging its address");
    (child, address)
}

async fn connect(address: &str) -> SkillServerClient<Channel> {
    let channel = tonic::transport::Endpoint::from_shared(format!("http://{address}"))
        .unwrap()
        .connect()
        .await
        .unwrap();
    SkillServerClient::new(channel)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_execution_the_server_died_under_is_aborted_interrupted_after_a_restart() {
    let dir = temp_dir("history-sigkill");
    let config = dir.join("server.json");
    // The unscripted mock: the tactile trees wait on touch it never gives, so
    // the execution runs until it is killed.
    let text = serde_json::json!({
        "backend": {"type": "mock"},
        "control": {"rate_hz": 250.0, "realtime": true, "max_duration_s": 600.0},
        "history": {"path": dir.join("history.sqlite3")},
        "recordings": {"dir": dir.join("recordings")},
    });
    std::fs::write(&config, text.to_string()).unwrap();

    let (mut child, address) = serve(&config).await;
    let mut client = connect(&address).await;
    let id = client
        .start_execution(start(example_task(), "killed"))
        .await
        .unwrap()
        .into_inner()
        .execution_id;
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        let e = get_execution(&mut client, &id).await;
        if e.state() == v1::ExecutionState::Executing && e.tick_count > 250 {
            break;
        }
        assert!(Instant::now() < deadline, "never ran a second: {e:?}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    // Past the recorder's once-a-second flush.
    tokio::time::sleep(Duration::from_millis(1200)).await;
    let running = get_execution(&mut client, &id).await;
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    drop(client);

    let (mut child, address) = serve(&config).await;
    let mut client = connect(&address).await;
    let after = get_execution(&mut client, &id).await;
    println!(
        "killed at tick >= {}; after the restart: {:?} {:?}, {} ticks, {} events",
        running.tick_count,
        after.state(),
        after.failure_reason,
        after.tick_count,
        after.event_count
    );
    assert_eq!(after.state(), v1::ExecutionState::Aborted);
    assert_eq!(after.failure_reason, "interrupted");
    assert_eq!(after.failure_mode, "interrupted");
    assert!(
        after.tick_count + 250 >= running.tick_count,
        "the history is at most a heartbeat (250 ticks) behind: {} vs {}",
        after.tick_count,
        running.tick_count
    );
    let result = final_result(&collect_events(&mut client, &id, 0).await);
    assert_eq!(result.state(), v1::ExecutionState::Aborted);
    assert_eq!(result.failure_reason, "interrupted");
    let listed = list(&mut client, 10, "").await;
    assert_eq!(listed.executions[0].id, id);
    // The cell takes the next task.
    let next = client
        .start_execution(start(example_task(), "next"))
        .await
        .unwrap()
        .into_inner()
        .execution_id;
    assert_ne!(next, id);

    // The killed recording reads back up to its last flush.
    let bytes = std::fs::read(&after.recording_path).unwrap();
    let counts = crate::recording::count_messages(&bytes);
    println!("killed recording, {} bytes: {counts:?}", bytes.len());
    assert!(
        counts.get("/events").copied().unwrap_or(0) > 0,
        "{counts:?}"
    );
    assert!(
        counts.get("/arm/tcp_pose").copied().unwrap_or(0) > 0,
        "{counts:?}"
    );
    child.kill().unwrap();
    child.wait().unwrap();
    let _ = std::fs::remove_dir_all(dir);
}
