//! The shared harness: a server on `127.0.0.1:0` over a scripted mock rig, a
//! connected client, the sample task, and bounded event collection.

use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;

use cablebt::ControlConfig;
use cablebt::server::{ServeError, run_on_rig_with};
use cablebt_hw::mock::MockRig;
use cablebt_hw::{ArmMode, GripperState, GripperStatus, TactileState};
use cablebt_proto::v1;
use cablebt_proto::v1::skill_server_client::SkillServerClient;
use nalgebra::Vector3;
use parking_lot::Mutex;
use tokio::sync::oneshot;
use tokio::task::JoinHandle;
use tonic::transport::{Channel, Endpoint};

/// Longest wall time a test waits for an execution's events.
pub const EVENT_TIMEOUT: Duration = Duration::from_secs(240);

/// A running server and the mock rig under it.
pub struct TestServer {
    /// Where it listens.
    pub address: SocketAddr,
    /// The rig's devices, for scripting and for checking what was commanded.
    pub mock: MockRig,
    shutdown: Option<oneshot::Sender<()>>,
    task: Option<JoinHandle<Result<(), ServeError>>>,
}

/// The control loop as tests run it: 250 Hz of rig time, as fast as possible,
/// with a watchdog of 1 s of wall time (a test machine running tests side by
/// side may hold a thread off its core for longer than the default 20 ms, and
/// a panic's backtrace takes longer to print; the watchdog tests set 5 periods).
pub fn fast() -> ControlConfig {
    ControlConfig {
        rate_hz: 250.0,
        realtime: false,
        max_duration_s: 600.0,
        // 10 s: a panicking node's tick includes the panic hook, which with
        // RUST_BACKTRACE=1 symbolises a debug build's backtrace for over a
        // second on a loaded machine (the watchdog then fired first).
        watchdog_periods: 2500.0,
    }
}

/// The control loop paced to the wall clock, for tests that must act while an
/// execution is still running.
pub fn realtime() -> ControlConfig {
    ControlConfig {
        realtime: true,
        ..fast()
    }
}

impl TestServer {
    /// A server on a mock whose touch is scripted so a whole task succeeds
    /// ([`script_whole_task`]), its loop running as fast as possible.
    pub async fn start() -> TestServer {
        TestServer::start_with(scripted_mock(), fast()).await
    }

    /// A server on `mock` with the loop settings `control`.
    pub async fn start_with(mock: MockRig, control: ControlConfig) -> TestServer {
        TestServer::start_with_skills(mock, cablebt::plan::SkillSet::standard().unwrap(), control)
            .await
    }

    /// A server running the open-loop baseline trees on a mock whose touch is
    /// scripted ([`script_whole_task`]), its loop as fast as possible: a whole
    /// task that runs to success on the mock. (The tactile trees wait on
    /// signals of the simulated cell's physics, and the insertion on the
    /// camera's view of the plug, which the mock does not have.)
    pub async fn start_succeeding() -> TestServer {
        TestServer::start_with_skills(
            scripted_mock(),
            cablebt::plan::SkillSet::baseline().unwrap(),
            fast(),
        )
        .await
    }

    /// A server on `mock` running `skills` with the loop settings `control`.
    pub async fn start_with_skills(
        mock: MockRig,
        skills: cablebt::plan::SkillSet,
        control: ControlConfig,
    ) -> TestServer {
        let rig = mock.rig();
        TestServer::start_on_rig(mock, rig, skills, control).await
    }

    /// A server on `rig` (built on `mock`, with decorators around it).
    pub async fn start_on_rig(
        mock: MockRig,
        rig: cablebt_hw::Rig,
        skills: cablebt::plan::SkillSet,
        control: ControlConfig,
    ) -> TestServer {
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
        let address = listener.local_addr().unwrap();
        let (shutdown, stop) = oneshot::channel::<()>();
        let task = tokio::spawn(run_on_rig_with(listener, rig, skills, control, async {
            let _ = stop.await;
        }));
        TestServer {
            address,
            mock,
            shutdown: Some(shutdown),
            task: Some(task),
        }
    }

    /// A server on `mock` running `skills` with the rest of `config` (its
    /// control loop, history and recordings; its backend aside).
    pub async fn start_configured(
        mock: MockRig,
        skills: cablebt::plan::SkillSet,
        config: cablebt::ServerConfig,
    ) -> TestServer {
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
        let address = listener.local_addr().unwrap();
        let (shutdown, stop) = oneshot::channel::<()>();
        let rig = mock.rig();
        let task = tokio::spawn(cablebt::server::run_on_rig_configured(
            listener,
            rig,
            skills,
            config,
            async {
                let _ = stop.await;
            },
        ));
        TestServer {
            address,
            mock,
            shutdown: Some(shutdown),
            task: Some(task),
        }
    }

    /// A channel to the server.
    pub async fn channel(&self) -> Channel {
        Endpoint::from_shared(format!("http://{}", self.address))
            .unwrap()
            .connect_timeout(Duration::from_secs(10))
            .connect()
            .await
            .unwrap()
    }

    /// A SkillServer client connected to the server.
    pub async fn client(&self) -> SkillServerClient<Channel> {
        SkillServerClient::new(self.channel().await)
    }

    /// Shuts the server down and checks it stopped cleanly.
    pub async fn stop(mut self) {
        if let Some(shutdown) = self.shutdown.take() {
            let _ = shutdown.send(());
        }
        if let Some(task) = self.task.take() {
            let result = tokio::time::timeout(Duration::from_secs(30), task)
                .await
                .expect("the server did not stop within 30 s of its shutdown signal")
                .expect("the server task panicked");
            result.expect("the server returned an error");
        }
    }
}

impl Drop for TestServer {
    fn drop(&mut self) {
        if let Some(shutdown) = self.shutdown.take() {
            let _ = shutdown.send(());
        }
    }
}

/// The tactile state of the held cable: in contact while the gripper holds it
/// (normal force = grip force) or closes on it, no contact otherwise.
fn pad_from_gripper(g: &GripperState) -> TactileState {
    let on_cable = g.width_m < cablebt_core::spec::cable::DIAMETER_M + 0.0003;
    let holding = g.status == GripperStatus::Holding;
    TactileState {
        contact: holding || on_cable,
        normal_force_n: if holding {
            g.force_n
        } else if on_cable {
            0.2
        } else {
            0.0
        },
        contact_area_m2: if holding || on_cable { 6e-5 } else { 0.0 },
        markers_tracked: 63,
        ..TactileState::default()
    }
}

/// Scripts `mock`'s touch so that every primitive of a task finds the signals
/// it waits for, without any physics:
/// - the held cable is always taut (2 N of shear along it), so pulls end and
///   pegs and housings are "felt" at once;
/// - a tilted tool below 12 mm feels the board (a clockwise torque), which the
///   pivot's tuck waits for; an upright tool never does, so slots go straight in;
/// - 0.3 s into hybrid force mode the plug falls in (the force drops, a torque
///   holds it).
pub fn script_whole_task(mock: &MockRig) {
    let board_from_base = cablebt_core::frames::base_from_board().inverse();
    let force_mode_since: Arc<Mutex<Option<f64>>> = Arc::new(Mutex::new(None));
    mock.touch.script_fn(move |t_s, arm, gripper| {
        let mut state = pad_from_gripper(gripper);
        if gripper.status == GripperStatus::Holding {
            state.shear_n.x = 2.0;
        }
        let tcp_in_board = board_from_base * arm.tcp_in_base;
        let tool_z_in_board = tcp_in_board.rotation * Vector3::z();
        let tilted = tool_z_in_board.z > -0.99;
        if tilted && tcp_in_board.translation.vector.z < 0.012 {
            state.torque_nm = -0.005;
        }
        let mut since = force_mode_since.lock();
        if arm.mode == ArmMode::ForceMode {
            let start = *since.get_or_insert(t_s);
            if t_s - start > 0.3 {
                state.shear_rate_n_per_s = -10.0;
                state.torque_nm = 0.006;
            }
        } else {
            *since = None;
        }
        state
    });
}

/// A cell-like mock rig with [`script_whole_task`]'s touch.
pub fn scripted_mock() -> MockRig {
    let mock = MockRig::cell_like();
    script_whole_task(&mock);
    mock
}

/// The six-fixture sample task, `examples/task.json`, on the wire.
pub fn example_task() -> v1::Task {
    let text = include_str!("../../examples/task.json");
    serde_json::from_str(text).unwrap()
}

/// Every event of execution `id` from `from` on, until its final result.
pub async fn collect_events(
    client: &mut SkillServerClient<Channel>,
    id: &str,
    from: u64,
) -> Vec<v1::ExecutionEvent> {
    let mut stream = client
        .watch_execution(v1::WatchExecutionRequest {
            execution_id: id.to_owned(),
            from_sequence: from,
        })
        .await
        .unwrap()
        .into_inner();
    let mut events = Vec::new();
    let collect = async {
        while let Some(event) = stream.message().await.unwrap() {
            events.push(event);
        }
    };
    tokio::time::timeout(EVENT_TIMEOUT, collect)
        .await
        .unwrap_or_else(|_| panic!("execution {id} never ended within {EVENT_TIMEOUT:?}"));
    events
}

/// The final result, which must be the last event.
pub fn final_result(events: &[v1::ExecutionEvent]) -> v1::ExecutionResult {
    match events.last().and_then(|e| e.event.clone()) {
        Some(v1::execution_event::Event::Result(result)) => result,
        other => panic!("the last event is not the result: {other:?}"),
    }
}

/// A StartExecution request for `task`, the other fields at their defaults
/// (so the request keeps compiling as optional fields are added).
#[allow(clippy::needless_update)]
/// A route of `n` fixtures, each a valid-looking peg at its own place (so a
/// validator without the length limit would check every pair).
pub fn long_task(n: usize) -> v1::Task {
    let mut task = example_task();
    let peg = task.route[2].clone();
    task.route = (0..n)
        .map(|i| {
            let mut f = peg.clone();
            f.id = format!("peg-{i}");
            if let Some(p) = f.pose.as_mut() {
                p.x = 0.01 * (i % 60) as f64;
                p.y = 0.01 * (i / 60) as f64;
            }
            f
        })
        .collect();
    task
}

pub fn start_request_for(task: v1::Task) -> v1::StartExecutionRequest {
    v1::StartExecutionRequest {
        task: Some(task),
        ..Default::default()
    }
}

/// A fresh, empty temporary folder for one test (left behind for a look when
/// the test fails; the system cleans its temporary folder).
pub fn temp_dir(name: &str) -> std::path::PathBuf {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos();
    let dir = std::env::temp_dir().join(format!("cablebt-{name}-{}-{nanos}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A configuration whose history and recordings live in `dir`, its loop as
/// `control` runs it.
pub fn stored_config(dir: &std::path::Path, control: ControlConfig) -> cablebt::ServerConfig {
    let mut config = cablebt::ServerConfig {
        control,
        ..cablebt::ServerConfig::default()
    };
    config.history.path = dir.join("history.sqlite3");
    config.recordings.dir = dir.join("recordings");
    config
}

/// The execution `id` as GetExecution answers it.
pub async fn get_execution(client: &mut SkillServerClient<Channel>, id: &str) -> v1::Execution {
    client
        .get_execution(v1::GetExecutionRequest {
            execution_id: id.to_owned(),
        })
        .await
        .unwrap()
        .into_inner()
        .execution
        .unwrap()
}
