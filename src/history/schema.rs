//! The database's tables and settings, and the sweep that ends the executions
//! a dead process left running.
//!
//! - `executions`: one row an execution; `seq` (insertion order) orders the
//!   listing and pages it; the state columns are rewritten as it runs.
//! - `events`: its event log, one row an event (the event as JSON), keyed by
//!   execution and sequence number.
//!
//! Version 2 added `executions.fault` (the fault code of an ABORTED end); a
//! version 1 database gets the column on open, filled from each execution's
//! final result in its log.

use std::path::Path;
use std::time::Duration;

use rusqlite::{Connection, params};

use super::{HistoryError, INTERRUPTED};
use crate::events::{Event, EventKind, ExecutionResult, ExecutionState, Fault, Progress};

/// The schema version this build writes (`PRAGMA user_version`).
pub(super) const VERSION: i64 = 2;

const TABLES: &str = "
CREATE TABLE IF NOT EXISTS executions (
    seq INTEGER PRIMARY KEY AUTOINCREMENT,
    id TEXT NOT NULL UNIQUE,
    request_id TEXT UNIQUE,
    board_id TEXT NOT NULL,
    task_json TEXT NOT NULL,
    tree_xml TEXT NOT NULL,
    nodes_json TEXT NOT NULL,
    recording_path TEXT,
    accepted_unix_s REAL NOT NULL,
    state TEXT NOT NULL,
    failure_reason TEXT,
    failure_mode TEXT,
    primitives_done INTEGER NOT NULL DEFAULT 0,
    primitives_total INTEGER NOT NULL DEFAULT 0,
    tick_count INTEGER NOT NULL DEFAULT 0,
    started_at_s REAL,
    elapsed_s REAL NOT NULL DEFAULT 0,
    event_count INTEGER NOT NULL DEFAULT 0,
    tick_stats_json TEXT,
    fault TEXT
);
CREATE TABLE IF NOT EXISTS events (
    execution_id TEXT NOT NULL,
    sequence INTEGER NOT NULL,
    event_json TEXT NOT NULL,
    PRIMARY KEY (execution_id, sequence)
) WITHOUT ROWID;
";

/// Opens `path` with the settings every connection uses (WAL, normal sync:
/// a committed transaction survives the process dying), creating the tables.
pub(super) fn open(path: &Path) -> Result<Connection, HistoryError> {
    let connection = Connection::open(path)?;
    connection.busy_timeout(Duration::from_secs(5))?;
    let mode: String = connection.query_row("PRAGMA journal_mode = WAL", [], |r| r.get(0))?;
    if !mode.eq_ignore_ascii_case("wal") {
        return Err(HistoryError::Open {
            path: path.to_owned(),
            problem: format!("the database will not use WAL mode (journal mode {mode})"),
        });
    }
    connection.pragma_update(None, "synchronous", "NORMAL")?;
    let version: i64 = connection.query_row("PRAGMA user_version", [], |r| r.get(0))?;
    if version > VERSION {
        return Err(HistoryError::Open {
            path: path.to_owned(),
            problem: format!(
                "schema version {version} is newer than this build's ({VERSION}); use a newer cablebt"
            ),
        });
    }
    connection.execute_batch(TABLES)?;
    add_fault_column(&connection)?;
    connection.pragma_update(None, "user_version", VERSION)?;
    Ok(connection)
}

/// Adds the `fault` column to a version 1 table (which lacks it) and fills it
/// from the final result in each ended execution's log.
fn add_fault_column(connection: &Connection) -> Result<(), HistoryError> {
    let has_fault = connection
        .prepare("SELECT 1 FROM pragma_table_info('executions') WHERE name = 'fault'")?
        .exists([])?;
    if has_fault {
        return Ok(());
    }
    let transaction = connection.unchecked_transaction()?;
    transaction.execute("ALTER TABLE executions ADD COLUMN fault TEXT", [])?;
    let finals: Vec<(String, String)> = {
        let mut statement = transaction.prepare(
            "SELECT e.id, v.event_json FROM executions e JOIN events v \
             ON v.execution_id = e.id AND v.sequence = \
             (SELECT MAX(sequence) FROM events WHERE execution_id = e.id) WHERE e.state = ?1",
        )?;
        let rows = statement.query_map(params![ExecutionState::Aborted.name()], |r| {
            Ok((r.get(0)?, r.get(1)?))
        })?;
        rows.collect::<Result<_, _>>()?
    };
    let mut filled = 0;
    for (id, json) in &finals {
        let fault = serde_json::from_str::<Event>(json)
            .ok()
            .and_then(|e| match e.kind {
                EventKind::Finished(result) => result.fault,
                _ => None,
            });
        if let Some(fault) = fault {
            transaction.execute(
                "UPDATE executions SET fault = ?2 WHERE id = ?1",
                params![id, fault_name(fault)],
            )?;
            filled += 1;
        }
    }
    transaction.commit()?;
    tracing::info!(
        filled,
        "history database upgraded to schema version {VERSION}: fault codes kept in a column"
    );
    Ok(())
}

/// A fault's stored name (its serde name: `protective_stop`, ...).
pub(super) fn fault_name(fault: Fault) -> String {
    serde_json::to_value(fault)
        .ok()
        .and_then(|v| v.as_str().map(str::to_owned))
        .unwrap_or_else(|| format!("{fault:?}"))
}

/// A stored fault name back to the fault.
pub(super) fn parse_fault(id: &str, name: &str) -> Result<Fault, HistoryError> {
    serde_json::from_value(serde_json::Value::String(name.to_owned())).map_err(|_| {
        HistoryError::Corrupt {
            id: id.to_owned(),
            problem: format!("unknown fault {name:?}"),
        }
    })
}

/// An unended execution's id, state, primitives done and total, ticks, start
/// and elapsed rig time.
type OpenRow = (String, String, u32, u32, u64, Option<f64>, f64);

/// Ends every execution the database shows not ended: ABORTED, reason and mode
/// [`INTERRUPTED`], with the state change and the final result appended to its
/// log. Returns how many there were.
pub(super) fn end_interrupted(connection: &Connection) -> Result<usize, HistoryError> {
    let open: Vec<OpenRow> = {
        let mut statement = connection.prepare(
            "SELECT id, state, primitives_done, primitives_total, tick_count, started_at_s, \
             elapsed_s FROM executions WHERE state NOT IN (?1, ?2, ?3)",
        )?;
        let rows = statement.query_map(
            params![
                ExecutionState::Succeeded.name(),
                ExecutionState::Canceled.name(),
                ExecutionState::Aborted.name()
            ],
            |r| {
                Ok((
                    r.get(0)?,
                    r.get(1)?,
                    r.get(2)?,
                    r.get(3)?,
                    r.get(4)?,
                    r.get(5)?,
                    r.get(6)?,
                ))
            },
        )?;
        rows.collect::<Result<_, _>>()?
    };
    for (id, state, done, total, tick_count, started_at_s, elapsed_s) in &open {
        let previous = super::queries::parse_state(id, state)?;
        let next: u64 = connection.query_row(
            "SELECT COALESCE(MAX(sequence) + 1, 0) FROM events WHERE execution_id = ?1",
            params![id],
            |r| r.get(0),
        )?;
        let last: Option<String> = connection
            .query_row(
                "SELECT event_json FROM events WHERE execution_id = ?1 AND sequence = ?2",
                params![id, next.saturating_sub(1)],
                |r| r.get(0),
            )
            .ok();
        let (tick, time_s) = last
            .and_then(|json| serde_json::from_str::<Event>(&json).ok())
            .map_or(
                (*tick_count, started_at_s.unwrap_or(0.0) + elapsed_s),
                |e| (e.tick, e.time_s),
            );
        let progress = Progress {
            primitives_done: *done,
            primitives_total: *total,
        };
        let ending = [
            EventKind::StateChanged {
                previous: Some(previous),
                state: ExecutionState::Aborted,
                reason: Some(INTERRUPTED.to_owned()),
            },
            EventKind::Finished(ExecutionResult {
                state: ExecutionState::Aborted,
                failure_reason: Some(INTERRUPTED.to_owned()),
                // The process died: no device fault is known.
                fault: Some(Fault::Shutdown),
                progress,
                tick_count: *tick_count,
                elapsed_s: *elapsed_s,
            }),
        ];
        let transaction = connection.unchecked_transaction()?;
        for (i, kind) in ending.into_iter().enumerate() {
            let event = Event {
                sequence: next + i as u64,
                tick,
                time_s,
                kind,
            };
            transaction.execute(
                "INSERT INTO events (execution_id, sequence, event_json) VALUES (?1, ?2, ?3)",
                params![id, event.sequence, to_json(id, &event)?],
            )?;
        }
        transaction.execute(
            "UPDATE executions SET state = ?2, failure_reason = ?3, failure_mode = ?3, \
             event_count = ?4, fault = ?5 WHERE id = ?1",
            params![
                id,
                ExecutionState::Aborted.name(),
                INTERRUPTED,
                next + 2,
                fault_name(Fault::Shutdown)
            ],
        )?;
        transaction.commit()?;
        tracing::warn!(execution = %id, was = %previous, "execution interrupted by the last process's end");
    }
    Ok(open.len())
}

/// `value` as JSON, for a column.
pub(super) fn to_json<T: serde::Serialize>(id: &str, value: &T) -> Result<String, HistoryError> {
    serde_json::to_string(value).map_err(|e| HistoryError::Corrupt {
        id: id.to_owned(),
        problem: format!("cannot write as JSON: {e}"),
    })
}
