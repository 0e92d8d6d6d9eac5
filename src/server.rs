//! The server as a library function: [`run`] serves `cablebt.v1.SkillServer`,
//! `grpc.health.v1.Health` and server reflection (v1 and v1alpha) on a listener
//! until a shutdown future resolves.

use std::future::Future;
use std::sync::Arc;

use cablebt_hw::Rig;
use cablebt_proto::v1::skill_server_server::SkillServerServer;
use tokio::net::TcpListener;
use tokio_stream::wrappers::TcpListenerStream;
use tonic::service::interceptor::InterceptedService;

use crate::config::{ControlConfig, ServerConfig};
use crate::error::ApiError;
use crate::execution::Cell;
use crate::plan::SkillSet;
use crate::security::{Loaded, SecurityConfig, TokenCheck};
use crate::service::SkillService;
use crate::storage::Storage;

/// Why the server stopped with an error.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ServeError {
    /// The configuration or the shipped trees are unusable.
    #[error(transparent)]
    Setup(#[from] ApiError),
    /// Reflection could not be built from the descriptor sets.
    #[error("server reflection: {0}")]
    Reflection(#[from] tonic_reflection::server::Error),
    /// The transport failed.
    #[error("transport: {0}")]
    Transport(#[from] tonic::transport::Error),
}

/// Serves on `listener` with the rig `config.backend` builds, until `shutdown`
/// resolves; then stops taking requests, aborts a running execution (its tree
/// is halted) and returns once every control loop has ended.
pub async fn run(
    listener: TcpListener,
    config: ServerConfig,
    shutdown: impl Future<Output = ()> + Send,
) -> Result<(), ServeError> {
    config.check()?;
    let skills = config.skill_set()?;
    let rig = config.build_rig()?;
    run_on_rig_configured(listener, rig, skills, config, shutdown).await
}

/// As [`run_on_rig_with`], with the rest of `config` (its backend aside): the
/// control loop, the security, the history and the recordings, as configured.
pub async fn run_on_rig_configured(
    listener: TcpListener,
    rig: Rig,
    skills: SkillSet,
    config: ServerConfig,
    shutdown: impl Future<Output = ()> + Send,
) -> Result<(), ServeError> {
    config.check()?;
    let security = load_security(&listener, &config.security)?;
    let (history, recordings) = (config.history.clone(), config.recordings.clone());
    let storage = tokio::task::spawn_blocking(move || Storage::open(&history, &recordings))
        .await
        .map_err(|e| ApiError::Config {
            field: "history",
            problem: format!("opening the history failed: {e}"),
        })??;
    serve_cell(
        listener,
        rig,
        skills,
        config.control,
        security,
        storage,
        shutdown,
    )
    .await
}

/// The security settings for `listener`'s address.
fn load_security(listener: &TcpListener, security: &SecurityConfig) -> Result<Loaded, ApiError> {
    let address = listener.local_addr().map_err(|e| ApiError::Config {
        field: "listen",
        problem: format!("the listener has no address: {e}"),
    })?;
    security.load(address)
}

/// As [`run`], on a rig the caller built (a test's scripted mock, say). The
/// rig's arm and gripper are wrapped in the spec's limits here.
pub async fn run_on_rig(
    listener: TcpListener,
    rig: Rig,
    control: ControlConfig,
    shutdown: impl Future<Output = ()> + Send,
) -> Result<(), ServeError> {
    run_on_rig_with(listener, rig, SkillSet::standard()?, control, shutdown).await
}

/// As [`run_on_rig`], with the trees to run (the open-loop baseline, say).
/// Executions are kept in memory only (no history, no recordings); see
/// [`run_on_rig_configured`].
pub async fn run_on_rig_with(
    listener: TcpListener,
    rig: Rig,
    skills: SkillSet,
    control: ControlConfig,
    shutdown: impl Future<Output = ()> + Send,
) -> Result<(), ServeError> {
    run_on_rig_secured(
        listener,
        rig,
        skills,
        control,
        &SecurityConfig::default(),
        shutdown,
    )
    .await
}

/// As [`run_on_rig_with`], with the security settings to serve with.
pub async fn run_on_rig_secured(
    listener: TcpListener,
    rig: Rig,
    skills: SkillSet,
    control: ControlConfig,
    security: &SecurityConfig,
    shutdown: impl Future<Output = ()> + Send,
) -> Result<(), ServeError> {
    ServerConfig {
        control,
        ..ServerConfig::default()
    }
    .check()?;
    let security = load_security(&listener, security)?;
    serve_cell(
        listener,
        rig,
        skills,
        control,
        security,
        Storage::default(),
        shutdown,
    )
    .await
}

/// As [`run_on_rig`], with the trees to run.
async fn serve_cell(
    listener: TcpListener,
    rig: Rig,
    skills: SkillSet,
    control: ControlConfig,
    security: Loaded,
    storage: Storage,
    shutdown: impl Future<Output = ()> + Send,
) -> Result<(), ServeError> {
    // The spec's safety limits (workspace, speeds, gripper ranges) wrap every
    // backend; nothing reaches a device without them.
    let rig = cablebt_hw::limits::limit_rig(rig);
    let cell = Arc::new(Cell::with_storage(rig, skills, control, storage));

    let (health_reporter, health_service) = tonic_health::server::health_reporter();
    health_reporter
        .set_serving::<SkillServerServer<SkillService>>()
        .await;
    health_reporter
        .set_serving::<crate::vision_service::SceneParserServer<crate::vision_service::SceneParserService>>()
        .await;
    let reflection_v1 = tonic_reflection::server::Builder::configure()
        .register_encoded_file_descriptor_set(cablebt_proto::FILE_DESCRIPTOR_SET)
        .register_encoded_file_descriptor_set(tonic_health::pb::FILE_DESCRIPTOR_SET)
        .build_v1()?;
    let reflection_v1alpha = tonic_reflection::server::Builder::configure()
        .register_encoded_file_descriptor_set(cablebt_proto::FILE_DESCRIPTOR_SET)
        .register_encoded_file_descriptor_set(tonic_health::pb::FILE_DESCRIPTOR_SET)
        .build_v1alpha()?;

    if let Ok(address) = listener.local_addr() {
        tracing::info!(%address, "cablebt serving");
    }
    let stopping_cell = cell.clone();
    let stop = async move {
        shutdown.await;
        tracing::info!("shutting down");
        health_reporter
            .set_not_serving::<SkillServerServer<SkillService>>()
            .await;
        // Ending the executions ends their watch streams, which lets the
        // transport's graceful shutdown finish.
        let cell = stopping_cell.clone();
        if tokio::task::spawn_blocking(move || cell.shutdown())
            .await
            .is_err()
        {
            tracing::error!("cell shutdown task failed");
        }
    };
    let mut builder = tonic::transport::Server::builder();
    if let Some(tls) = security.tls {
        builder = builder.tls_config(tls)?;
    }
    // The token guards the API and reflection; health stays open for probes.
    let check = TokenCheck::new(security.token.clone());
    let mut routes = tonic::service::Routes::builder();
    routes
        .add_service(health_service)
        .add_service(InterceptedService::new(reflection_v1, check.clone()))
        .add_service(InterceptedService::new(reflection_v1alpha, check.clone()))
        .add_service(InterceptedService::new(
            SkillServerServer::new(SkillService::new(cell.clone()))
                .max_decoding_message_size(crate::service::MAX_REQUEST_BYTES)
                .max_encoding_message_size(crate::service::MAX_RESPONSE_BYTES),
            check.clone(),
        ))
        .add_service(InterceptedService::new(
            crate::vision_service::server(),
            check,
        ));
    // The inspection page and its JSON API share the port (HTTP/1.1 for
    // browsers beside gRPC's HTTP/2), behind the same token.
    let app = routes
        .routes()
        .into_axum_router()
        .merge(crate::inspect::web::router(cell.clone(), security.token));
    builder
        .accept_http1(true)
        .add_routes(app.into())
        .serve_with_incoming_shutdown(TcpListenerStream::new(listener), stop)
        .await?;
    let cell_at_end = cell.clone();
    // A no-op if the stop future ran; covers a transport that ended by itself.
    let _ = tokio::task::spawn_blocking(move || cell_at_end.shutdown()).await;
    Ok(())
}
