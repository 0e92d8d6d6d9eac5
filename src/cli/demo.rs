//! `cablebt demo`: the whole product in one command. A server on the simulated
//! cell in this process (an ephemeral loopback port), the standard example
//! board submitted over gRPC like any orchestrator would, a progress bar per
//! primitive from the event stream, then the result, the referee's verdict
//! on the physical state, and where the run's MCAP recording and the history
//! database are (the configuration's defaults, under `./cablebt-data/`).

use std::time::Duration;

use anyhow::{Context, Result};
use cablebt::config::EXAMPLE_BOARD_JSON;
use cablebt::plan::SkillSet;
use cablebt::simulation::{SimulatedCell, TouchSource};
use cablebt_proto::v1;
use cablebt_proto::v1::execution_event::Event as E;
use cablebt_proto::v1::skill_server_client::SkillServerClient;
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};

/// Runs the demo on seed `seed`.
pub(crate) fn demo(seed: u64) -> Result<()> {
    let board = cablebt_core::taskfile::parse_task_json(EXAMPLE_BOARD_JSON)
        .context("the built-in example board")?;
    let simulated = SimulatedCell::new(&board, seed, TouchSource::Perception)?;
    let control = cablebt::ControlConfig {
        realtime: false,
        // Unpaced on the simulator: a 1 s watchdog catches a hang, not a busy core.
        watchdog_periods: 250.0,
        ..cablebt::ControlConfig::default()
    };
    // The history and the recordings where `cablebt serve` keeps them by default.
    let config = cablebt::ServerConfig {
        control,
        ..cablebt::ServerConfig::default()
    };
    let history_path = config.history.path.clone();
    let runtime = tokio::runtime::Runtime::new().context("starting the async runtime")?;
    let (ended, recording) = runtime.block_on(async {
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0")
            .await
            .context("listening on loopback")?;
        let address = listener.local_addr()?;
        let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
        let server = tokio::spawn(cablebt::server::run_on_rig_configured(
            listener,
            simulated.rig.clone(),
            SkillSet::standard()?,
            config,
            async {
                let _ = stopped.await;
            },
        ));
        println!(
            "cablebt demo: a server on the simulated cell at {address} (seed {seed}); \
             submitting the example board ({} fixtures) over gRPC",
            board.route.len()
        );
        let ended = submit_and_watch(address, &board).await;
        let _ = stop.send(());
        // The server's shutdown finishes the recording and closes the history.
        server.await.context("the server task")??;
        ended
    })?;
    println!(
        "result: {}{}{}",
        ended.state().as_str_name(),
        match ended.fault_code() {
            v1::FaultCode::Unspecified => String::new(),
            code => format!(" ({})", code.as_str_name()),
        },
        if ended.failure_reason.is_empty() {
            String::new()
        } else {
            format!(": {}", ended.failure_reason)
        }
    );
    judge(&simulated);
    let recording = recording.context("the server recorded nothing for the execution")?;
    let size_b = std::fs::metadata(&recording)
        .with_context(|| format!("the recording {} is missing", recording.display()))?
        .len();
    println!(
        "recording: {} ({:.1} MB, MCAP: open it in Foxglove)",
        shown(&recording).display(),
        size_b as f64 / 1e6
    );
    anyhow::ensure!(
        history_path.exists(),
        "the history database {} is missing",
        history_path.display()
    );
    println!("history: {}", shown(&history_path).display());
    Ok(())
}

/// `path` made absolute (as it is when that fails).
fn shown(path: &std::path::Path) -> std::path::PathBuf {
    std::fs::canonicalize(path).unwrap_or_else(|_| path.to_owned())
}

/// Submits `board`'s task and follows its events to the end, a bar per
/// primitive; returns the result and the execution's recording path.
async fn submit_and_watch(
    address: std::net::SocketAddr,
    board: &cablebt_core::Task,
) -> Result<(v1::ExecutionResult, Option<std::path::PathBuf>)> {
    let channel = tonic::transport::Endpoint::from_shared(format!("http://{address}"))?
        .connect_timeout(Duration::from_secs(10))
        .connect()
        .await
        .context("connecting to the demo server")?;
    let mut client = SkillServerClient::new(channel);
    let task = cablebt::convert::task_to_proto(board);
    #[allow(clippy::needless_update)]
    let request = v1::StartExecutionRequest {
        task: Some(task),
        ..Default::default()
    };
    let execution = client
        .start_execution(request)
        .await
        .context("StartExecution")?
        .into_inner()
        .execution
        .context("StartExecution returned no execution")?;
    println!("execution {} started", execution.id);
    let recording = (!execution.recording_path.is_empty())
        .then(|| std::path::PathBuf::from(&execution.recording_path));
    let mut stream = client
        .watch_execution(v1::WatchExecutionRequest {
            execution_id: execution.id.clone(),
            from_sequence: 0,
        })
        .await
        .context("WatchExecution")?
        .into_inner();
    let bars = MultiProgress::new();
    let style = ProgressStyle::with_template("{prefix:>20} {spinner} {wide_msg}")
        .unwrap_or_else(|_| ProgressStyle::default_spinner());
    let mut by_node = std::collections::HashMap::new();
    while let Some(event) = stream.message().await.context("the event stream")? {
        match event.event {
            Some(E::PrimitiveStarted(started)) => {
                let Some(p) = started.primitive else { continue };
                let bar = bars.add(ProgressBar::new_spinner());
                bar.set_style(style.clone());
                bar.set_prefix(format!("{} {}", p.primitive, p.fixture_id));
                bar.set_message(format!("running from t = {:.2} s", event.time_s));
                bar.enable_steady_tick(Duration::from_millis(120));
                if bars.is_hidden() {
                    println!(
                        "{:>20}   started at t = {:.2} s",
                        bar.prefix(),
                        event.time_s
                    );
                }
                by_node.insert(p.node_id, (bar, event.time_s));
            }
            Some(E::PrimitiveFinished(finished)) => {
                let Some(p) = &finished.primitive else {
                    continue;
                };
                if let Some((bar, since_s)) = by_node.remove(&p.node_id) {
                    let status = finished.status().as_str_name();
                    let line = format!(
                        "{status} at t = {:.2} s ({:.2} s){}",
                        event.time_s,
                        event.time_s - since_s,
                        if finished.detail.is_empty() {
                            String::new()
                        } else {
                            format!(": {}", finished.detail)
                        }
                    );
                    if bars.is_hidden() {
                        println!("{:>20}   {line}", bar.prefix());
                    }
                    bar.finish_with_message(line);
                }
            }
            Some(E::Result(result)) => {
                for (_, (bar, _)) in by_node.drain() {
                    bar.finish_with_message("halted");
                }
                return Ok((result, recording));
            }
            _ => {}
        }
    }
    anyhow::bail!("the event stream ended without a result")
}

/// Releases the cable, lets the world settle, and prints the referee's
/// verdict on the physical state.
fn judge(simulated: &SimulatedCell) {
    let rig = cablebt_hw::limits::limit_rig(simulated.rig.clone());
    if let Err(e) = cablebt_sim::release::release_and_clear(&rig) {
        println!("release: failed: {e}");
    }
    let scenario = simulated.sim.scenario();
    let history = simulated.sim.history();
    let verdict = cablebt_sim::judging::referee::judge_task(
        &scenario,
        &simulated.sim.snapshot(),
        history.samples(),
    );
    println!("referee (physical state only):");
    for fixture in &verdict.per_fixture {
        println!(
            "  {:<12} {:<9} {}  {}",
            fixture.id,
            fixture.kind.name(),
            if fixture.holds { "holds" } else { "no   " },
            fixture.detail
        );
    }
    match (&verdict.not_judged, &verdict.failure) {
        (Some(why), _) => println!("task: NOT JUDGED: {why}"),
        (None, None) => println!("task: SUCCESS"),
        (None, Some((mode, reason))) => println!("task: FAILED, mode {}: {reason}", mode.letter()),
    }
}
