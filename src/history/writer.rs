//! The writer thread: takes every write waiting, commits them in one
//! transaction (the latest state of each execution once), then answers the
//! flushes that were waiting behind them.

use std::collections::HashMap;
use std::sync::Arc;
use std::sync::mpsc;

use rusqlite::{Connection, params};

use super::schema::to_json;
use super::{HistoryError, NewExecution};
use crate::events::Event;
use crate::execution::ExecutionSnapshot;

/// Most writes one transaction takes, so a flood still commits regularly.
const MAX_BATCH: usize = 4096;

/// What the writer is asked to do.
pub(super) enum Write {
    /// An execution was accepted.
    Begin(Box<NewExecution>),
    /// Its new events, and its state after them.
    Events {
        /// The execution.
        id: String,
        /// The events, in order.
        events: Vec<Arc<Event>>,
        /// Its state after them.
        now: Box<ExecutionSnapshot>,
    },
    /// Answer once everything before is committed.
    Flush(mpsc::SyncSender<()>),
    /// Commit and end.
    Stop,
}

/// Runs until [`Write::Stop`] or until every sender is gone.
pub(super) fn run(mut connection: Connection, writes: mpsc::Receiver<Write>) {
    let mut stopping = false;
    while !stopping {
        let Ok(first) = writes.recv() else {
            return;
        };
        let mut batch = vec![first];
        while batch.len() < MAX_BATCH {
            match writes.try_recv() {
                Ok(write) => batch.push(write),
                Err(_) => break,
            }
        }
        let mut flushes = Vec::new();
        let mut rows = Vec::new();
        let mut events = Vec::new();
        let mut latest: HashMap<String, Box<ExecutionSnapshot>> = HashMap::new();
        for write in batch {
            match write {
                Write::Begin(row) => rows.push(row),
                Write::Events {
                    id,
                    events: new,
                    now,
                } => {
                    events.extend(new.into_iter().map(|e| (id.clone(), e)));
                    latest.insert(id, now);
                }
                Write::Flush(done) => flushes.push(done),
                Write::Stop => stopping = true,
            }
        }
        if let Err(e) = commit(&mut connection, &rows, &events, &latest) {
            tracing::error!("history: a batch of {} events is lost: {e}", events.len());
        }
        for done in flushes {
            let _ = done.send(());
        }
    }
}

fn commit(
    connection: &mut Connection,
    rows: &[Box<NewExecution>],
    events: &[(String, Arc<Event>)],
    latest: &HashMap<String, Box<ExecutionSnapshot>>,
) -> Result<(), HistoryError> {
    if rows.is_empty() && events.is_empty() && latest.is_empty() {
        return Ok(());
    }
    let transaction = connection.transaction()?;
    {
        let mut insert_row = transaction.prepare_cached(
            "INSERT OR IGNORE INTO executions (id, request_id, board_id, task_json, tree_xml, \
             nodes_json, recording_path, accepted_unix_s, state) \
             VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, 0, 'ACCEPTED')",
        )?;
        for row in rows {
            let nodes = super::queries::nodes_to_json(&row.id, &row.nodes)?;
            insert_row.execute(params![
                row.id,
                row.request_id,
                row.board_id,
                row.task_json,
                row.tree_xml,
                nodes,
                row.recording_path
            ])?;
        }
        let mut insert_event = transaction.prepare_cached(
            "INSERT OR REPLACE INTO events (execution_id, sequence, event_json) VALUES (?1, ?2, ?3)",
        )?;
        for (id, event) in events {
            insert_event.execute(params![id, event.sequence, to_json(id, event.as_ref())?])?;
        }
        let mut update = transaction.prepare_cached(
            "UPDATE executions SET board_id = ?2, accepted_unix_s = ?3, state = ?4, \
             failure_reason = ?5, failure_mode = ?6, primitives_done = ?7, primitives_total = ?8, \
             tick_count = ?9, started_at_s = ?10, elapsed_s = ?11, event_count = ?12, \
             tick_stats_json = ?13, fault = ?14 WHERE id = ?1",
        )?;
        for (id, now) in latest {
            let ticks = super::queries::StoredTicks::from(now.tick_stats);
            update.execute(params![
                id,
                now.board_id,
                now.accepted_unix_s,
                now.state.name(),
                now.failure_reason,
                now.failure_mode,
                now.progress.primitives_done,
                now.progress.primitives_total,
                now.tick_count,
                now.started_at_s,
                now.elapsed_s,
                now.event_count,
                to_json(id, &ticks)?,
                now.fault.map(super::schema::fault_name),
            ])?;
        }
    }
    transaction.commit()?;
    Ok(())
}
