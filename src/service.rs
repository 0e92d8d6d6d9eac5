//! The gRPC edge: `cablebt.v1.SkillServer` on top of a [`Cell`]. Each method
//! converts, delegates and maps errors to status codes; nothing else lives here.

use std::sync::Arc;

use cablebt_proto::v1;
use cablebt_proto::v1::skill_server_server::SkillServer;
use tokio::sync::mpsc;
use tokio_stream::wrappers::ReceiverStream;
use tonic::{Code, Request, Response, Status};
use tonic_types::{ErrorDetails, FieldViolation, StatusExt};

use crate::convert;
use crate::error::{ApiError, ErrorKind};
use crate::execution::{Cell, Execution};

/// Events buffered for one watcher before it must read (it then waits; the
/// control loop does not).
pub const WATCH_BUFFER: usize = 256;

/// The largest request this service decodes, bytes: a task of the longest
/// route (`cablebt_core::MAX_ROUTE_FIXTURES`) is a few kilobytes.
pub const MAX_REQUEST_BYTES: usize = 1 << 20;
/// The largest response this service sends, bytes (a tree's XML for the longest
/// route is well under a megabyte).
pub const MAX_RESPONSE_BYTES: usize = 16 << 20;

/// An execution id from a request: present and within the id limit.
fn execution_id(id: &str) -> Result<&str, Status> {
    if id.is_empty() {
        return Err(status_of(&ApiError::MissingField {
            field: "execution_id",
        }));
    }
    if id.len() > cablebt_core::MAX_ID_BYTES {
        return Err(status_of(&ApiError::TooLong {
            field: "execution_id",
            len: id.len(),
            max: cablebt_core::MAX_ID_BYTES,
        }));
    }
    Ok(id)
}

/// An optional id from a request: empty is none; else within the id limit.
fn optional_id(field: &'static str, id: String) -> Result<Option<String>, Status> {
    if id.len() > cablebt_core::MAX_ID_BYTES {
        return Err(status_of(&ApiError::TooLong {
            field,
            len: id.len(),
            max: cablebt_core::MAX_ID_BYTES,
        }));
    }
    Ok((!id.is_empty()).then_some(id))
}

/// Runs blocking work (planning, which grows with the route) off the async
/// workers.
async fn off_workers<T: Send + 'static>(
    work: impl FnOnce() -> Result<T, ApiError> + Send + 'static,
) -> Result<T, Status> {
    match tokio::task::spawn_blocking(work).await {
        Ok(result) => result.map_err(|e| status_of(&e)),
        Err(e) => Err(Status::internal(format!("request task failed: {e}"))),
    }
}

/// The service: shared state and delegation.
#[derive(Debug, Clone)]
pub struct SkillService {
    cell: Arc<Cell>,
}

impl SkillService {
    /// A service for `cell`.
    pub fn new(cell: Arc<Cell>) -> Self {
        SkillService { cell }
    }
}

/// The status for an error: its kind gives the code; a refused task carries a
/// `google.rpc.BadRequest` with a field violation for each failure.
pub fn status_of(error: &ApiError) -> Status {
    let code = match error.kind() {
        ErrorKind::InvalidArgument => Code::InvalidArgument,
        ErrorKind::FailedPrecondition => Code::FailedPrecondition,
        ErrorKind::NotFound => Code::NotFound,
        ErrorKind::Unavailable => Code::Unavailable,
        ErrorKind::Internal => Code::Internal,
    };
    match error {
        ApiError::InvalidTask { errors } => {
            let (message, violations) = invalid_task_status(errors);
            Status::with_error_details(code, message, ErrorDetails::with_bad_request(violations))
        }
        ApiError::CellBusy { running, state } => {
            // The orchestrator can watch or cancel the running one without
            // parsing the message.
            let metadata = std::collections::HashMap::from([
                ("execution_id".to_owned(), running.clone()),
                ("state".to_owned(), state.to_string()),
            ]);
            Status::with_error_details(
                code,
                error.to_string(),
                ErrorDetails::with_error_info(CELL_BUSY_REASON, ERROR_DOMAIN, metadata),
            )
        }
        _ => Status::new(code, error.to_string()),
    }
}

/// The `google.rpc.ErrorInfo` domain of this service's errors.
pub const ERROR_DOMAIN: &str = "cablebt.v1";
/// The `google.rpc.ErrorInfo` reason of a refusal while another execution
/// holds the cell; its metadata carry `execution_id` and `state`.
pub const CELL_BUSY_REASON: &str = "CELL_BUSY";

/// Problems a refusal's status message spells out; the rest are counted.
const PROBLEMS_IN_MESSAGE: usize = 5;
/// The most bytes of field violations a status carries. The status travels in
/// HTTP/2 trailers, which clients cap (gRPC C-core, under Python's grpcio,
/// starts refusing at 8 KiB); this keeps message and details well under that.
const MAX_VIOLATION_BYTES: usize = 4096;

/// A refused task's status message and field violations, both bounded: the
/// message lists the first few problems, the violations as many as fit in
/// [`MAX_VIOLATION_BYTES`], each with one last entry counting the rest.
fn invalid_task_status(errors: &[cablebt_core::ValidationError]) -> (String, Vec<FieldViolation>) {
    // Validation's own count of what it left out, if it capped the list.
    let (listed, uncounted) = match errors.split_last() {
        Some((last, rest)) => match cablebt_core::unlisted_count(last) {
            Some(n) => (rest, n),
            None => (errors, 0),
        },
        None => (errors, 0),
    };
    let shown: Vec<String> = listed
        .iter()
        .take(PROBLEMS_IN_MESSAGE)
        .map(ToString::to_string)
        .collect();
    let mut message = format!("task is invalid: {}", shown.join("; "));
    let more = listed.len().saturating_sub(PROBLEMS_IN_MESSAGE) + uncounted;
    if more > 0 {
        message.push_str(&format!(
            "; and {more} more problem(s) ({} in all; the google.rpc.BadRequest details list more)",
            listed.len() + uncounted
        ));
    }
    let mut violations = Vec::new();
    let mut bytes = 0;
    for e in listed {
        let field = format!("task.{}", e.field);
        bytes += field.len() + e.problem.len() + 8;
        if bytes > MAX_VIOLATION_BYTES {
            break;
        }
        violations.push(FieldViolation::new(field, e.problem.clone()));
    }
    if violations.len() < errors.len() {
        violations.push(FieldViolation::new(
            "task",
            format!(
                "and {} more problem(s) not listed here",
                listed.len().saturating_sub(violations.len()) + uncounted
            ),
        ));
    }
    (message, violations)
}

fn wire_task(task: Option<v1::Task>) -> Result<cablebt_core::Task, ApiError> {
    let task = task.ok_or(ApiError::MissingField { field: "task" })?;
    convert::task_from_proto(&task).map_err(|errors| ApiError::InvalidTask { errors })
}

#[tonic::async_trait]
impl SkillServer for SkillService {
    async fn validate_task(
        &self,
        request: Request<v1::ValidateTaskRequest>,
    ) -> Result<Response<v1::ValidateTaskResponse>, Status> {
        let cell = self.cell.clone();
        let task = request.into_inner().task;
        let plan = off_workers(move || cell.skills().plan(&wire_task(task)?)).await?;
        Ok(Response::new(v1::ValidateTaskResponse {
            primitive_count: u32::try_from(plan.primitive_count()).unwrap_or(u32::MAX),
            cable_path_lower_bound_m: plan.cable_path_lower_bound_m,
            tree: Some(convert::tree_to_proto(&plan.nodes, &[], plan.tree.to_xml())),
        }))
    }

    async fn start_execution(
        &self,
        request: Request<v1::StartExecutionRequest>,
    ) -> Result<Response<v1::StartExecutionResponse>, Status> {
        let cell = self.cell.clone();
        let request = request.into_inner();
        let request_id = optional_id("request_id", request.request_id)?;
        let task = request.task;
        let execution = off_workers(move || {
            cell.start_request(
                &wire_task(task)?,
                &cablebt_skills::AssemblyOptions::default(),
                request_id.as_deref(),
            )
        })
        .await?;
        Ok(Response::new(v1::StartExecutionResponse {
            execution_id: execution.id().to_owned(),
            execution: Some(convert::execution_to_proto(&execution.snapshot())),
        }))
    }

    type WatchExecutionStream = ReceiverStream<Result<v1::ExecutionEvent, Status>>;

    async fn watch_execution(
        &self,
        request: Request<v1::WatchExecutionRequest>,
    ) -> Result<Response<Self::WatchExecutionStream>, Status> {
        let request = request.into_inner();
        execution_id(&request.execution_id)?;
        let cell = self.cell.clone();
        let id = request.execution_id.clone();
        let execution = off_workers(move || cell.get(&id)).await?;
        let (sender, receiver) = mpsc::channel(WATCH_BUFFER);
        tokio::spawn(follow(execution, request.from_sequence, sender));
        Ok(Response::new(ReceiverStream::new(receiver)))
    }

    async fn cancel_execution(
        &self,
        request: Request<v1::CancelExecutionRequest>,
    ) -> Result<Response<v1::CancelExecutionResponse>, Status> {
        let id = request.into_inner().execution_id;
        execution_id(&id)?;
        let cell = self.cell.clone();
        let snapshot = off_workers(move || cell.cancel(&id)).await?;
        Ok(Response::new(v1::CancelExecutionResponse {
            execution: Some(convert::execution_to_proto(&snapshot)),
        }))
    }

    async fn get_execution(
        &self,
        request: Request<v1::GetExecutionRequest>,
    ) -> Result<Response<v1::GetExecutionResponse>, Status> {
        let id = request.into_inner().execution_id;
        execution_id(&id)?;
        let cell = self.cell.clone();
        let snapshot = off_workers(move || cell.snapshot(&id)).await?;
        Ok(Response::new(v1::GetExecutionResponse {
            execution: Some(convert::execution_to_proto(&snapshot)),
        }))
    }

    async fn get_tree(
        &self,
        request: Request<v1::GetTreeRequest>,
    ) -> Result<Response<v1::GetTreeResponse>, Status> {
        let id = request.into_inner().execution_id;
        execution_id(&id)?;
        let cell = self.cell.clone();
        let execution = off_workers(move || cell.get(&id)).await?;
        let tree = execution.tree();
        Ok(Response::new(v1::GetTreeResponse {
            tree: Some(convert::tree_to_proto(
                &tree.nodes,
                &tree.statuses,
                tree.xml,
            )),
        }))
    }

    async fn list_executions(
        &self,
        request: Request<v1::ListExecutionsRequest>,
    ) -> Result<Response<v1::ListExecutionsResponse>, Status> {
        let request = request.into_inner();
        if request.page_token.len() > cablebt_core::MAX_ID_BYTES {
            return Err(status_of(&ApiError::TooLong {
                field: "page_token",
                len: request.page_token.len(),
                max: cablebt_core::MAX_ID_BYTES,
            }));
        }
        let cell = self.cell.clone();
        let page = off_workers(move || {
            cell.list(
                usize::try_from(request.page_size).unwrap_or(usize::MAX),
                &request.page_token,
            )
        })
        .await?;
        Ok(Response::new(v1::ListExecutionsResponse {
            executions: page
                .executions
                .iter()
                .map(convert::execution_to_proto)
                .collect(),
            next_page_token: page.next_page_token.unwrap_or_default(),
        }))
    }

    async fn list_skills(
        &self,
        _request: Request<v1::ListSkillsRequest>,
    ) -> Result<Response<v1::ListSkillsResponse>, Status> {
        let skills = self.cell.skills();
        Ok(Response::new(v1::ListSkillsResponse {
            primitives: skills
                .primitives()
                .iter()
                .map(convert::skill_to_proto)
                .collect(),
            nodes: skills
                .node_types()
                .iter()
                .map(convert::skill_to_proto)
                .collect(),
        }))
    }
}

/// Sends `execution`'s events from `from` on to one watcher: the recorded ones,
/// then each new one as it is recorded, until the final result or until the
/// watcher goes away.
async fn follow(
    execution: Arc<Execution>,
    from: u64,
    sender: mpsc::Sender<Result<v1::ExecutionEvent, Status>>,
) {
    let mut recorded = execution.subscribe();
    let mut next = from;
    loop {
        // Mark the counter seen before reading, so an event recorded after the
        // read always wakes the wait below.
        recorded.borrow_and_update();
        let (events, complete) = execution.events_from(next);
        for event in &events {
            if sender
                .send(Ok(convert::event_to_proto(event)))
                .await
                .is_err()
            {
                return;
            }
            next = event.sequence + 1;
        }
        if complete {
            return;
        }
        if !events.is_empty() {
            // There may be more already (a full batch): read on before waiting.
            continue;
        }
        tokio::select! {
            // The counter's sender lives in the execution this task holds, so
            // it cannot close while this runs; end if it ever does.
            changed = recorded.changed() => {
                if changed.is_err() {
                    return;
                }
            }
            () = sender.closed() => return,
        }
    }
}
