//! The load test (`#[ignore]`, run by hand): 1,000 sequential short
//! executions (a two-fixture task on the scripted mock, baseline trees, each
//! cut at 2 s of rig time by the loop's time limit) on a server with its
//! history and recordings, 64 concurrent watchers on one of them. Prints the resident memory before, after 100 and
//! after 1,000 executions and the tick duration p99 from the executions' tick
//! statistics; asserts the memory held for finished executions is bounded and
//! that every watcher saw the whole event stream, ending with the result.
//!
//! ```text
//! cargo test --release --test integration load -- --ignored --nocapture
//! ```

use std::time::Instant;

use cablebt_proto::v1;

use crate::harness::{
    TestServer, collect_events, example_task, fast, final_result, get_execution, scripted_mock,
    start_request_for, stored_config, temp_dir,
};

/// Executions run one after the other.
const EXECUTIONS: usize = 1000;
/// Concurrent watchers on one of them.
const WATCHERS: usize = 64;
/// The execution (1-based) the watchers follow.
const WATCHED: usize = 500;
/// Each execution's time limit, s of rig time.
const RIG_TIME_LIMIT_S: f64 = 2.0;
/// Most the resident memory may grow from the 100th execution to the last, MB:
/// what finished executions hold must not grow with their number.
const MAX_GROWTH_MB: f64 = 64.0;

/// This process's resident memory (the server runs in it), MB.
fn rss_mb() -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<f64>().ok())
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

/// The short task: the example board's start clamp and its connector moved
/// 10 cm along from it (a follow and the insertion).
fn short_task() -> v1::Task {
    let mut task = example_task();
    let last = task.route.len() - 1;
    let start = task.route[0].clone();
    let mut connector = task.route[last].clone();
    if let (Some(s), Some(c)) = (&start.pose, &mut connector.pose) {
        c.x = s.x + 0.10;
        c.y = s.y;
    }
    task.route = vec![start, connector];
    task.board_id = "load".to_owned();
    task
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((sorted.len() - 1) as f64 * p).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "load test, run by hand (minutes)"]
async fn load_1000_sequential_executions_with_64_watchers_on_one() {
    let dir = temp_dir("load");
    // Short: each execution is cut at 2 s of rig time (500 ticks) by the
    // loop's time limit; the whole task takes 55 s of rig time (2.6 s of wall
    // time) on the mock.
    let control = cablebt::ControlConfig {
        max_duration_s: RIG_TIME_LIMIT_S,
        ..fast()
    };
    let config = stored_config(&dir, control);
    let server = TestServer::start_configured(
        scripted_mock(),
        cablebt::plan::SkillSet::baseline().unwrap(),
        config,
    )
    .await;
    let mut client = server.client().await;
    // The watchers' own connections (16 streams on each).
    let mut watcher_clients = Vec::new();
    for _ in 0..WATCHERS / 16 {
        watcher_clients.push(server.client().await);
    }
    let task = short_task();
    let rss_before = rss_mb();
    println!("resident memory before: {rss_before:.1} MB");
    let started = Instant::now();
    let mut rss_100 = f64::NAN;
    let mut p99s_s = Vec::with_capacity(EXECUTIONS);
    let mut max_tick_s: f64 = 0.0;
    let mut overruns = 0;
    let mut ticks = 0;
    let mut watched = None;
    let mut first_id = None;
    for n in 1..=EXECUTIONS {
        let id = client
            .start_execution(start_request_for(task.clone()))
            .await
            .unwrap()
            .into_inner()
            .execution_id;
        if n == 1 {
            first_id = Some(id.clone());
        }
        let watchers = if n == WATCHED {
            (0..WATCHERS)
                .map(|w| {
                    let mut c = watcher_clients[w % watcher_clients.len()].clone();
                    let id = id.clone();
                    tokio::spawn(async move { collect_events(&mut c, &id, 0).await })
                })
                .collect()
        } else {
            Vec::new()
        };
        let events = collect_events(&mut client, &id, 0).await;
        let result = final_result(&events);
        assert_eq!(
            (result.state(), result.fault_code()),
            (v1::ExecutionState::Aborted, v1::FaultCode::FaultTimeLimit),
            "execution {n}: {}",
            result.failure_reason
        );
        // The mock's own record of every command (a test device's log, not the
        // server's memory) is emptied after each execution.
        server.mock.arm.take_commands();
        server.mock.gripper.take_commands();
        let execution = get_execution(&mut client, &id).await;
        assert_eq!(execution.event_count, events.len() as u64);
        let stats = execution.tick_stats.unwrap_or_default();
        p99s_s.push(stats.duration_p99_s);
        max_tick_s = max_tick_s.max(stats.duration_max_s);
        overruns += stats.overruns;
        ticks += stats.count;
        if !watchers.is_empty() {
            let mut seen = Vec::new();
            for w in watchers {
                seen.push(w.await.unwrap());
            }
            for (w, got) in seen.iter().enumerate() {
                assert_eq!(got.len(), events.len(), "watcher {w} missed events");
                assert_eq!(got, &events, "watcher {w} saw another stream");
                assert!(
                    got.iter().enumerate().all(|(i, e)| e.sequence == i as u64),
                    "watcher {w}: a gap"
                );
                final_result(got);
            }
            watched = Some((id.clone(), events.len(), stats));
        }
        if n == 100 {
            rss_100 = rss_mb();
            println!(
                "after 100: {rss_100:.1} MB resident, {:.1} s wall",
                started.elapsed().as_secs_f64()
            );
        }
        if n % 100 == 0 && n != 100 {
            println!(
                "after {n}: {:.1} MB resident, {:.1} s wall",
                rss_mb(),
                started.elapsed().as_secs_f64()
            );
        }
    }
    let wall_s = started.elapsed().as_secs_f64();
    let rss_after = rss_mb();
    p99s_s.sort_by(f64::total_cmp);
    let (watched_id, watched_events, watched_stats) = watched.unwrap();
    println!(
        "{EXECUTIONS} executions in {wall_s:.1} s wall ({:.1} ms each), {ticks} ticks, {overruns} overruns",
        wall_s * 1e3 / EXECUTIONS as f64
    );
    println!(
        "resident memory: before {rss_before:.1} MB, after 100 {rss_100:.1} MB, after {EXECUTIONS} \
         {rss_after:.1} MB (growth after the first 100: {:.1} MB; bound {MAX_GROWTH_MB} MB)",
        rss_after - rss_100
    );
    println!(
        "tick duration p99 per execution: median {:.1} us, 99th percentile {:.1} us, worst {:.1} us; \
         longest tick {:.1} us",
        percentile(&p99s_s, 0.5) * 1e6,
        percentile(&p99s_s, 0.99) * 1e6,
        p99s_s.last().copied().unwrap_or(f64::NAN) * 1e6,
        max_tick_s * 1e6
    );
    println!(
        "{WATCHERS} watchers on execution {WATCHED} ({watched_id}): each saw all {watched_events} \
         events ending with the result; its tick p99 {:.1} us",
        watched_stats.duration_p99_s * 1e6
    );
    let listed = client
        .list_executions(v1::ListExecutionsRequest {
            page_size: 10,
            page_token: String::new(),
        })
        .await
        .unwrap()
        .into_inner();
    assert_eq!(listed.executions.len(), 10);
    // The first execution is long out of memory; the history still answers.
    let first = get_execution(&mut client, first_id.as_deref().unwrap()).await;
    assert_eq!(first.fault_code(), v1::FaultCode::FaultTimeLimit);
    assert!(
        rss_after - rss_100 < MAX_GROWTH_MB,
        "resident memory grew {:.1} MB from the 100th execution to the {EXECUTIONS}th",
        rss_after - rss_100
    );
    server.stop().await;
    let _ = std::fs::remove_dir_all(dir);
}
