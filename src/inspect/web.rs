//! The web page `/inspect` and the JSON API it reads, served on the gRPC port
//! (the gRPC services and these routes share one axum router; HTTP/1.1 is
//! accepted beside HTTP/2 for browsers).
//!
//! | route | answer |
//! | --- | --- |
//! | `GET /inspect` | the page (one self-contained HTML file, no external scripts) |
//! | `GET /inspect/api/executions` | `ListExecutionsResponse` (newest first, 50) |
//! | `GET /inspect/api/executions/{id}` | `GetExecutionResponse` |
//! | `GET /inspect/api/executions/{id}/tree` | `GetTreeResponse` (every node) |
//! | `GET /inspect/api/executions/{id}/events?after=N` | `{"events": [ExecutionEvent...], "next": M, "complete": bool}`: at most [`crate::execution::EVENT_BATCH`] events from sequence `N` on |
//!
//! Bodies are the API's messages in the proto3 JSON mapping (camelCase names,
//! enum names as strings, 64-bit integers as strings). When the server has a
//! bearer token, every `/inspect/api` call must carry it (`authorization:
//! Bearer <token>`, as the gRPC calls do; the page takes it from its own
//! `?token=` query or asks for it). The page itself holds no data and is open.

use std::sync::Arc;

use axum::extract::{Path, Query, State};
use axum::http::{HeaderMap, StatusCode, header};
use axum::response::{Html, IntoResponse, Response};
use axum::routing::get;
use cablebt_proto::v1;
use serde::{Deserialize, Serialize};

use crate::convert;
use crate::error::{ApiError, ErrorKind};
use crate::execution::Cell;

/// The page, embedded in the binary.
pub const PAGE_HTML: &str = include_str!("page.html");

/// Executions the page lists.
const LISTED: usize = 50;

/// What the routes share.
#[derive(Clone)]
struct Web {
    cell: Arc<Cell>,
    token: Option<Arc<str>>,
}

/// The routes of `/inspect` for `cell`; `token`, when set, guards the API.
pub fn router(cell: Arc<Cell>, token: Option<String>) -> axum::Router {
    let web = Web {
        cell,
        token: token.map(Arc::from),
    };
    axum::Router::new()
        .route("/inspect", get(page))
        .route("/inspect/", get(page))
        .route("/inspect/api/executions", get(list))
        .route("/inspect/api/executions/{id}", get(execution))
        .route("/inspect/api/executions/{id}/tree", get(tree))
        .route("/inspect/api/executions/{id}/events", get(events))
        .with_state(web)
}

async fn page() -> impl IntoResponse {
    ([(header::CACHE_CONTROL, "no-store")], Html(PAGE_HTML))
}

/// An API failure: its status code and message, as `{"error": ...}`.
#[derive(Debug)]
struct Failure(StatusCode, String);

impl IntoResponse for Failure {
    fn into_response(self) -> Response {
        let body = serde_json::json!({ "error": self.1 });
        (self.0, axum::Json(body)).into_response()
    }
}

impl From<ApiError> for Failure {
    fn from(e: ApiError) -> Failure {
        let code = match e.kind() {
            ErrorKind::InvalidArgument => StatusCode::BAD_REQUEST,
            ErrorKind::NotFound => StatusCode::NOT_FOUND,
            ErrorKind::FailedPrecondition => StatusCode::CONFLICT,
            ErrorKind::Unavailable => StatusCode::SERVICE_UNAVAILABLE,
            ErrorKind::Internal => StatusCode::INTERNAL_SERVER_ERROR,
        };
        Failure(code, e.to_string())
    }
}

type Answer = Result<Response, Failure>;

impl Web {
    /// Refuses a call without the server's bearer token, if it has one.
    fn authorize(&self, headers: &HeaderMap) -> Result<(), Failure> {
        let Some(expected) = &self.token else {
            return Ok(());
        };
        let given = headers
            .get(header::AUTHORIZATION)
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.strip_prefix("Bearer "));
        match given {
            Some(given) if crate::security::same(given.as_bytes(), expected.as_bytes()) => Ok(()),
            Some(_) => Err(Failure(
                StatusCode::UNAUTHORIZED,
                "wrong bearer token".to_owned(),
            )),
            None => Err(Failure(
                StatusCode::UNAUTHORIZED,
                "missing bearer token (authorization: Bearer <token>)".to_owned(),
            )),
        }
    }

    /// Runs `work` on the cell off the async workers (the history blocks).
    async fn with_cell<T: Send + 'static>(
        &self,
        work: impl FnOnce(&Cell) -> Result<T, ApiError> + Send + 'static,
    ) -> Result<T, Failure> {
        let cell = self.cell.clone();
        match tokio::task::spawn_blocking(move || work(&cell)).await {
            Ok(result) => result.map_err(Failure::from),
            Err(e) => Err(Failure(
                StatusCode::INTERNAL_SERVER_ERROR,
                format!("request task failed: {e}"),
            )),
        }
    }
}

/// An id from a path: within the id limit.
fn checked_id(id: &str) -> Result<(), Failure> {
    if id.len() > cablebt_core::MAX_ID_BYTES {
        return Err(Failure::from(ApiError::TooLong {
            field: "execution_id",
            len: id.len(),
            max: cablebt_core::MAX_ID_BYTES,
        }));
    }
    Ok(())
}

fn json<T: Serialize>(value: &T) -> Answer {
    Ok(([(header::CACHE_CONTROL, "no-store")], axum::Json(value)).into_response())
}

async fn list(State(web): State<Web>, headers: HeaderMap) -> Answer {
    web.authorize(&headers)?;
    let page = web.with_cell(|cell| cell.list(LISTED, "")).await?;
    json(&v1::ListExecutionsResponse {
        executions: page
            .executions
            .iter()
            .map(convert::execution_to_proto)
            .collect(),
        next_page_token: page.next_page_token.unwrap_or_default(),
    })
}

async fn execution(State(web): State<Web>, headers: HeaderMap, Path(id): Path<String>) -> Answer {
    web.authorize(&headers)?;
    checked_id(&id)?;
    let snapshot = web.with_cell(move |cell| cell.snapshot(&id)).await?;
    json(&v1::GetExecutionResponse {
        execution: Some(convert::execution_to_proto(&snapshot)),
    })
}

async fn tree(State(web): State<Web>, headers: HeaderMap, Path(id): Path<String>) -> Answer {
    web.authorize(&headers)?;
    checked_id(&id)?;
    let tree = web.with_cell(move |cell| Ok(cell.get(&id)?.tree())).await?;
    json(&v1::GetTreeResponse {
        tree: Some(convert::tree_to_proto(
            &tree.nodes,
            &tree.statuses,
            tree.xml,
        )),
    })
}

/// The query of the events route.
#[derive(Debug, Deserialize)]
struct After {
    /// The first sequence number to send.
    #[serde(default)]
    after: u64,
}

/// One batch of an execution's events.
#[derive(Debug, Serialize)]
struct Events {
    events: Vec<v1::ExecutionEvent>,
    /// The sequence number to ask for next.
    next: u64,
    /// Whether these are the whole rest of a finished log.
    complete: bool,
}

async fn events(
    State(web): State<Web>,
    headers: HeaderMap,
    Path(id): Path<String>,
    Query(query): Query<After>,
) -> Answer {
    web.authorize(&headers)?;
    checked_id(&id)?;
    let (batch, complete) = web
        .with_cell(move |cell| Ok(cell.get(&id)?.events_from(query.after)))
        .await?;
    let next = batch.last().map_or(query.after, |e| e.sequence + 1);
    json(&Events {
        events: batch.iter().map(|e| convert::event_to_proto(e)).collect(),
        next,
        complete,
    })
}
