//! The history's reads, and the conversions between rows and the domain.

use std::sync::Arc;

use cablebt_skills::{NodeCategory, NodeInfo, NodeStatus, PrimitiveInfo};
use rusqlite::{Connection, OptionalExtension, Row, params};
use serde::{Deserialize, Serialize};

use super::{DEFAULT_PAGE_SIZE, HistoryError, MAX_PAGE_SIZE};
use crate::events::{Event, EventKind, ExecutionState, Progress};
use crate::execution::{ExecutionSnapshot, RestoredExecution};
use crate::ticks::TickStats;

/// One page of a listing.
#[derive(Debug, Clone, PartialEq)]
pub struct Page {
    /// The executions, newest first.
    pub executions: Vec<ExecutionSnapshot>,
    /// The next page's token; `None` on the last page.
    pub next_page_token: Option<String>,
}

/// The columns a snapshot is read from, in this order.
const SNAPSHOT_COLUMNS: &str = "seq, id, request_id, board_id, recording_path, accepted_unix_s, \
     state, failure_reason, failure_mode, primitives_done, primitives_total, tick_count, \
     started_at_s, elapsed_s, event_count, tick_stats_json, fault";

/// Page tokens are the `seq` of the page's last row, with a prefix so a token
/// of another kind is told apart.
const TOKEN_PREFIX: &str = "seq:";

/// A state's API name back to the state.
pub(super) fn parse_state(id: &str, name: &str) -> Result<ExecutionState, HistoryError> {
    use ExecutionState as S;
    [
        S::Accepted,
        S::Executing,
        S::Canceling,
        S::Succeeded,
        S::Canceled,
        S::Aborted,
    ]
    .into_iter()
    .find(|s| s.name() == name)
    .ok_or_else(|| HistoryError::Corrupt {
        id: id.to_owned(),
        problem: format!("unknown state {name:?}"),
    })
}

/// [`TickStats`] as stored (JSON).
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
pub(super) struct StoredTicks {
    count: u64,
    overruns: u64,
    p50_s: f64,
    p99_s: f64,
    max_s: f64,
}

impl From<TickStats> for StoredTicks {
    fn from(t: TickStats) -> Self {
        StoredTicks {
            count: t.count,
            overruns: t.overruns,
            p50_s: t.duration_p50_s,
            p99_s: t.duration_p99_s,
            max_s: t.duration_max_s,
        }
    }
}

impl From<StoredTicks> for TickStats {
    fn from(t: StoredTicks) -> Self {
        TickStats {
            count: t.count,
            overruns: t.overruns,
            duration_p50_s: t.p50_s,
            duration_p99_s: t.p99_s,
            duration_max_s: t.max_s,
        }
    }
}

/// A tree node as stored (JSON).
#[derive(Debug, Clone, Serialize, Deserialize)]
struct StoredNode {
    id: u32,
    parent: Option<u32>,
    children: Vec<u32>,
    name: String,
    kind: String,
    category: NodeCategory,
    ports: Vec<(String, String)>,
    primitive: Option<(usize, String, String)>,
}

/// The nodes as JSON.
pub(super) fn nodes_to_json(id: &str, nodes: &[NodeInfo]) -> Result<String, HistoryError> {
    let stored: Vec<StoredNode> = nodes
        .iter()
        .map(|n| StoredNode {
            id: n.id,
            parent: n.parent,
            children: n.children.clone(),
            name: n.name.clone(),
            kind: n.kind.clone(),
            category: n.category,
            ports: n.ports.clone(),
            primitive: n
                .primitive
                .as_ref()
                .map(|p| (p.route_index, p.fixture_id.clone(), p.primitive.clone())),
        })
        .collect();
    super::schema::to_json(id, &stored)
}

fn nodes_from_json(id: &str, json: &str) -> Result<Vec<NodeInfo>, HistoryError> {
    let stored: Vec<StoredNode> = from_json(id, "nodes_json", json)?;
    Ok(stored
        .into_iter()
        .map(|n| NodeInfo {
            id: n.id,
            parent: n.parent,
            children: n.children,
            name: n.name,
            kind: n.kind,
            category: n.category,
            ports: n.ports,
            primitive: n
                .primitive
                .map(|(route_index, fixture_id, primitive)| PrimitiveInfo {
                    route_index,
                    fixture_id,
                    primitive,
                }),
        })
        .collect())
}

fn from_json<T: serde::de::DeserializeOwned>(
    id: &str,
    column: &str,
    json: &str,
) -> Result<T, HistoryError> {
    serde_json::from_str(json).map_err(|e| HistoryError::Corrupt {
        id: id.to_owned(),
        problem: format!("{column}: {e}"),
    })
}

/// A row's raw columns, before the conversions that can fail.
struct RawRow {
    seq: i64,
    id: String,
    request_id: Option<String>,
    board_id: String,
    recording_path: Option<String>,
    accepted_unix_s: f64,
    state: String,
    failure_reason: Option<String>,
    failure_mode: Option<String>,
    done: u32,
    total: u32,
    tick_count: u64,
    started_at_s: Option<f64>,
    elapsed_s: f64,
    event_count: u64,
    tick_stats_json: Option<String>,
    fault: Option<String>,
}

fn raw_row(r: &Row<'_>) -> rusqlite::Result<RawRow> {
    Ok(RawRow {
        seq: r.get(0)?,
        id: r.get(1)?,
        request_id: r.get(2)?,
        board_id: r.get(3)?,
        recording_path: r.get(4)?,
        accepted_unix_s: r.get(5)?,
        state: r.get(6)?,
        failure_reason: r.get(7)?,
        failure_mode: r.get(8)?,
        done: r.get(9)?,
        total: r.get(10)?,
        tick_count: r.get(11)?,
        started_at_s: r.get(12)?,
        elapsed_s: r.get(13)?,
        event_count: r.get(14)?,
        tick_stats_json: r.get(15)?,
        fault: r.get(16)?,
    })
}

impl RawRow {
    fn snapshot(self) -> Result<ExecutionSnapshot, HistoryError> {
        let state = parse_state(&self.id, &self.state)?;
        let tick_stats = match &self.tick_stats_json {
            Some(json) => from_json::<StoredTicks>(&self.id, "tick_stats_json", json)?.into(),
            None => TickStats::default(),
        };
        let fault = self
            .fault
            .as_deref()
            .map(|name| super::schema::parse_fault(&self.id, name))
            .transpose()?;
        Ok(ExecutionSnapshot {
            id: self.id,
            state,
            failure_reason: self.failure_reason,
            fault,
            board_id: self.board_id,
            progress: Progress {
                primitives_done: self.done,
                primitives_total: self.total,
            },
            tick_count: self.tick_count,
            started_at_s: self.started_at_s,
            elapsed_s: self.elapsed_s,
            event_count: self.event_count,
            request_id: self.request_id,
            recording_path: self.recording_path,
            current_primitive: None,
            tick_stats,
            failure_mode: self.failure_mode,
            accepted_unix_s: self.accepted_unix_s,
        })
    }
}

/// One page, newest first, of at most `page_size` (0: the default) rows.
pub(super) fn list(
    connection: &Connection,
    page_size: usize,
    page_token: &str,
) -> Result<Page, HistoryError> {
    let size = match page_size {
        0 => DEFAULT_PAGE_SIZE,
        n => n.min(MAX_PAGE_SIZE),
    };
    let before = if page_token.is_empty() {
        i64::MAX
    } else {
        page_token
            .strip_prefix(TOKEN_PREFIX)
            .and_then(|s| s.parse::<i64>().ok())
            .ok_or_else(|| HistoryError::BadPageToken(page_token.to_owned()))?
    };
    let mut statement = connection.prepare_cached(&format!(
        "SELECT {SNAPSHOT_COLUMNS} FROM executions WHERE seq < ?1 ORDER BY seq DESC LIMIT ?2"
    ))?;
    // One more than a page tells whether there is a next one.
    let rows: Vec<RawRow> = statement
        .query_map(params![before, size as i64 + 1], raw_row)?
        .collect::<Result<_, _>>()?;
    let more = rows.len() > size;
    let rows: Vec<RawRow> = rows.into_iter().take(size).collect();
    let next_page_token = more
        .then(|| rows.last().map(|r| format!("{TOKEN_PREFIX}{}", r.seq)))
        .flatten();
    let executions = rows
        .into_iter()
        .map(RawRow::snapshot)
        .collect::<Result<_, _>>()?;
    Ok(Page {
        executions,
        next_page_token,
    })
}

/// Execution `id`'s row.
pub(super) fn snapshot(
    connection: &Connection,
    id: &str,
) -> Result<Option<ExecutionSnapshot>, HistoryError> {
    let mut statement = connection.prepare_cached(&format!(
        "SELECT {SNAPSHOT_COLUMNS} FROM executions WHERE id = ?1"
    ))?;
    statement
        .query_row(params![id], raw_row)
        .optional()?
        .map(RawRow::snapshot)
        .transpose()
}

/// Execution `id` with its nodes, its log, and each node's last status as the
/// log tells it.
pub(super) fn restore(
    connection: &Connection,
    id: &str,
) -> Result<Option<RestoredExecution>, HistoryError> {
    let Some(snapshot) = snapshot(connection, id)? else {
        return Ok(None);
    };
    let (xml, nodes_json): (String, String) = connection.query_row(
        "SELECT tree_xml, nodes_json FROM executions WHERE id = ?1",
        params![id],
        |r| Ok((r.get(0)?, r.get(1)?)),
    )?;
    let nodes = nodes_from_json(id, &nodes_json)?;
    let mut statement = connection.prepare_cached(
        "SELECT event_json FROM events WHERE execution_id = ?1 ORDER BY sequence",
    )?;
    let jsons: Vec<String> = statement
        .query_map(params![id], |r| r.get(0))?
        .collect::<Result<_, _>>()?;
    let mut statuses = vec![NodeStatus::Idle; nodes.len()];
    let mut events = Vec::with_capacity(jsons.len());
    for (i, json) in jsons.iter().enumerate() {
        let event: Event = from_json(id, "event_json", json)?;
        if event.sequence != i as u64 {
            return Err(HistoryError::Corrupt {
                id: id.to_owned(),
                problem: format!("its log has a gap before event {}", event.sequence),
            });
        }
        if let EventKind::NodeStatus {
            node_id, status, ..
        } = &event.kind
            && let Some(slot) = statuses.get_mut(*node_id as usize)
        {
            *slot = *status;
        }
        events.push(Arc::new(event));
    }
    let mut snapshot = snapshot;
    snapshot.event_count = events.len() as u64;
    Ok(Some(RestoredExecution {
        snapshot,
        nodes,
        statuses,
        xml,
        events,
    }))
}

/// The id of the execution started with `request_id`.
pub(super) fn find_request(
    connection: &Connection,
    request_id: &str,
) -> Result<Option<String>, HistoryError> {
    Ok(connection
        .prepare_cached("SELECT id FROM executions WHERE request_id = ?1")?
        .query_row(params![request_id], |r| r.get(0))
        .optional()?)
}
