//! An execution that ended on an injected fault keeps its fault code in the
//! history: after a restart, GetExecution and ListExecutions still carry it.

use std::net::SocketAddr;
use std::time::Duration;

use cablebt::ServerConfig;
use cablebt::plan::SkillSet;
use cablebt::server::ServeError;
use cablebt_proto::v1;
use cablebt_proto::v1::skill_server_client::SkillServerClient;
use tokio::sync::oneshot;
use tokio::task::JoinHandle;
use tonic::transport::{Channel, Endpoint};

use crate::harness::{
    collect_events, example_task, fast, final_result, get_execution, scripted_mock,
    start_request_for, stored_config, temp_dir,
};

/// A server with a history on a scripted mock with `config`'s faults injected.
struct FaultedServer {
    address: SocketAddr,
    stop: oneshot::Sender<()>,
    task: JoinHandle<Result<(), ServeError>>,
}

impl FaultedServer {
    async fn start(config: &ServerConfig) -> FaultedServer {
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
        let address = listener.local_addr().unwrap();
        let rig = config.inject_faults(scripted_mock().rig()).unwrap();
        let (stop, stopped) = oneshot::channel::<()>();
        let task = tokio::spawn(cablebt::server::run_on_rig_configured(
            listener,
            rig,
            SkillSet::standard().unwrap(),
            config.clone(),
            async {
                let _ = stopped.await;
            },
        ));
        FaultedServer {
            address,
            stop,
            task,
        }
    }

    async fn client(&self) -> SkillServerClient<Channel> {
        let channel = Endpoint::from_shared(format!("http://{}", self.address))
            .unwrap()
            .connect_timeout(Duration::from_secs(10))
            .connect()
            .await
            .unwrap();
        SkillServerClient::new(channel)
    }

    async fn stop(self) {
        let _ = self.stop.send(());
        tokio::time::timeout(Duration::from_secs(30), self.task)
            .await
            .expect("the server stops within 30 s")
            .expect("the server task did not panic")
            .expect("the server stopped cleanly");
    }
}

async fn listed(client: &mut SkillServerClient<Channel>, id: &str) -> v1::Execution {
    client
        .list_executions(v1::ListExecutionsRequest {
            page_size: 10,
            page_token: String::new(),
        })
        .await
        .unwrap()
        .into_inner()
        .executions
        .into_iter()
        .find(|e| e.id == id)
        .unwrap_or_else(|| panic!("{id} is not listed"))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_faulted_execution_keeps_its_fault_code_across_a_restart() {
    let dir = temp_dir("history-fault-restart");
    let mut config = stored_config(&dir, fast());
    config.faults = Some(serde_json::from_str(r#"{"protective_stop_at_s": 3.0}"#).unwrap());
    config.recordings.enabled = false;

    let server = FaultedServer::start(&config).await;
    let mut client = server.client().await;
    let id = client
        .start_execution(start_request_for(example_task()))
        .await
        .unwrap()
        .into_inner()
        .execution_id;
    let events = collect_events(&mut client, &id, 0).await;
    let result = final_result(&events);
    assert_eq!(result.state(), v1::ExecutionState::Aborted);
    assert_eq!(result.fault_code(), v1::FaultCode::FaultProtectiveStop);
    let before = get_execution(&mut client, &id).await;
    assert_eq!(before.fault_code(), v1::FaultCode::FaultProtectiveStop);
    server.stop().await;

    let server = FaultedServer::start(&config).await;
    let mut client = server.client().await;
    let after = get_execution(&mut client, &id).await;
    let in_list = listed(&mut client, &id).await;
    println!(
        "after the restart: GetExecution {:?} {:?}, ListExecutions {:?} {:?}: {}",
        after.state(),
        after.fault_code(),
        in_list.state(),
        in_list.fault_code(),
        after.failure_reason
    );
    assert_eq!(after.state(), v1::ExecutionState::Aborted);
    assert_eq!(after.fault_code(), v1::FaultCode::FaultProtectiveStop);
    assert_eq!(in_list.fault_code(), v1::FaultCode::FaultProtectiveStop);
    assert_eq!(after, before, "GetExecution answers as before the restart");
    // The replayed log ends with the same result.
    let replayed = collect_events(&mut client, &id, 0).await;
    assert_eq!(
        final_result(&replayed).fault_code(),
        v1::FaultCode::FaultProtectiveStop
    );
    server.stop().await;
    let _ = std::fs::remove_dir_all(dir);
}
