//! The history on a database in a temporary folder: what is written reads
//! back, pages are newest first, and a reopened database ends what was left
//! running as interrupted.

use std::path::PathBuf;
use std::sync::Arc;

use super::*;
use crate::events::{EventKind, ExecutionState, Progress};
use crate::ticks::TickStats;

/// A fresh temporary folder for one test.
fn temp_dir(name: &str) -> PathBuf {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos();
    let dir = std::env::temp_dir().join(format!("cablebt-{name}-{}-{nanos}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn snapshot(id: &str, state: ExecutionState, events: u64) -> ExecutionSnapshot {
    ExecutionSnapshot {
        id: id.to_owned(),
        state,
        fault: None,
        failure_reason: None,
        board_id: "board".to_owned(),
        progress: Progress {
            primitives_done: 1,
            primitives_total: 3,
        },
        tick_count: 7,
        started_at_s: Some(0.0),
        elapsed_s: 0.028,
        event_count: events,
        request_id: None,
        recording_path: Some("r.mcap".to_owned()),
        current_primitive: None,
        tick_stats: TickStats {
            count: 7,
            ..TickStats::default()
        },
        failure_mode: None,
        accepted_unix_s: 1.0e9,
    }
}

fn begin(history: &History, id: &str, request_id: Option<&str>) {
    history.begin(NewExecution {
        id: id.to_owned(),
        request_id: request_id.map(str::to_owned),
        board_id: "board".to_owned(),
        task_json: "{}".to_owned(),
        tree_xml: "<root/>".to_owned(),
        nodes: Vec::new(),
        recording_path: Some("r.mcap".to_owned()),
    });
}

fn state_event(
    sequence: u64,
    previous: Option<ExecutionState>,
    state: ExecutionState,
) -> Arc<Event> {
    Arc::new(Event {
        sequence,
        tick: 0,
        time_s: 0.0,
        kind: EventKind::StateChanged {
            previous,
            state,
            reason: None,
        },
    })
}

#[test]
fn written_executions_read_back_and_list_newest_first_in_pages() {
    let dir = temp_dir("history-list");
    let history = History::open(&dir.join("h.sqlite3")).unwrap();
    for i in 0..5 {
        let id = format!("e-{i}");
        begin(&history, &id, Some(&format!("req-{i}")));
        let observer = history.observer(&id);
        let events = [
            state_event(0, None, ExecutionState::Accepted),
            state_event(1, Some(ExecutionState::Accepted), ExecutionState::Executing),
        ];
        observer.on_events(&events, &snapshot(&id, ExecutionState::Executing, 2));
    }
    let first = history.list(2, "").unwrap();
    let ids: Vec<&str> = first.executions.iter().map(|e| e.id.as_str()).collect();
    assert_eq!(ids, ["e-4", "e-3"]);
    let token = first.next_page_token.unwrap();
    let rest = history.list(10, &token).unwrap();
    assert_eq!(rest.executions.len(), 3);
    assert_eq!(rest.next_page_token, None);
    assert!(matches!(
        history.list(1, "bogus"),
        Err(HistoryError::BadPageToken(_))
    ));
    assert_eq!(
        history.find_request("req-2").unwrap().as_deref(),
        Some("e-2")
    );
    let restored = history.restore("e-1").unwrap().unwrap();
    assert_eq!(restored.events.len(), 2);
    assert_eq!(restored.snapshot.tick_stats.count, 7);
    assert_eq!(restored.snapshot.recording_path.as_deref(), Some("r.mcap"));
    assert!(history.restore("nope").unwrap().is_none());
    history.close();
    drop(history);

    // Reopened: all five were left EXECUTING, so all five end interrupted.
    let again = History::open(&dir.join("h.sqlite3")).unwrap();
    let e = again.restore("e-3").unwrap().unwrap();
    println!("reopened: {:?}", e.snapshot);
    assert_eq!(e.snapshot.state, ExecutionState::Aborted);
    assert_eq!(e.snapshot.failure_reason.as_deref(), Some(INTERRUPTED));
    assert_eq!(e.snapshot.fault, Some(crate::events::Fault::Shutdown));
    assert_eq!(e.events.len(), 4, "state change and result appended");
    assert!(matches!(
        e.events.last().map(|e| &e.kind),
        Some(EventKind::Finished(_))
    ));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn an_unusable_path_is_refused_with_the_path() {
    let dir = temp_dir("history-bad");
    let file = dir.join("not-a-dir");
    std::fs::write(&file, b"x").unwrap();
    let err = History::open(&file.join("h.sqlite3"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("not-a-dir"), "{err}");
    let _ = std::fs::remove_dir_all(dir);
}

fn finished_event(sequence: u64, fault: Option<crate::events::Fault>) -> Arc<Event> {
    Arc::new(Event {
        sequence,
        tick: 7,
        time_s: 0.028,
        kind: EventKind::Finished(crate::events::ExecutionResult {
            state: ExecutionState::Aborted,
            failure_reason: Some("stopped".to_owned()),
            fault,
            progress: Progress::default(),
            tick_count: 7,
            elapsed_s: 0.028,
        }),
    })
}

#[test]
fn the_fault_code_reads_back_after_a_reopen() {
    use crate::events::Fault;
    let dir = temp_dir("history-fault");
    let path = dir.join("h.sqlite3");
    let history = History::open(&path).unwrap();
    begin(&history, "e-1", None);
    let mut ended = snapshot("e-1", ExecutionState::Aborted, 2);
    ended.fault = Some(Fault::ProtectiveStop);
    history.observer("e-1").on_events(
        &[
            state_event(0, None, ExecutionState::Accepted),
            finished_event(1, Some(Fault::ProtectiveStop)),
        ],
        &ended,
    );
    history.close();
    drop(history);
    let again = History::open(&path).unwrap();
    let listed = again.list(10, "").unwrap();
    println!("reopened: {:?}", listed.executions[0].fault);
    assert_eq!(listed.executions[0].fault, Some(Fault::ProtectiveStop));
    let restored = again.restore("e-1").unwrap().unwrap();
    assert_eq!(restored.snapshot.fault, Some(Fault::ProtectiveStop));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_version_1_database_gets_its_fault_codes_from_the_logs() {
    use crate::events::Fault;
    let dir = temp_dir("history-v1");
    let path = dir.join("h.sqlite3");
    {
        // The version 1 schema: no fault column.
        let old = rusqlite::Connection::open(&path).unwrap();
        old.execute_batch(
            "PRAGMA journal_mode = WAL;
             CREATE TABLE executions (
                seq INTEGER PRIMARY KEY AUTOINCREMENT, id TEXT NOT NULL UNIQUE,
                request_id TEXT UNIQUE, board_id TEXT NOT NULL, task_json TEXT NOT NULL,
                tree_xml TEXT NOT NULL, nodes_json TEXT NOT NULL, recording_path TEXT,
                accepted_unix_s REAL NOT NULL, state TEXT NOT NULL, failure_reason TEXT,
                failure_mode TEXT, primitives_done INTEGER NOT NULL DEFAULT 0,
                primitives_total INTEGER NOT NULL DEFAULT 0,
                tick_count INTEGER NOT NULL DEFAULT 0, started_at_s REAL,
                elapsed_s REAL NOT NULL DEFAULT 0, event_count INTEGER NOT NULL DEFAULT 0,
                tick_stats_json TEXT);
             CREATE TABLE events (execution_id TEXT NOT NULL, sequence INTEGER NOT NULL,
                event_json TEXT NOT NULL, PRIMARY KEY (execution_id, sequence)) WITHOUT ROWID;
             PRAGMA user_version = 1;",
        )
        .unwrap();
        for (id, state, fault) in [
            ("old-1", "ABORTED", Some(Fault::StaleData)),
            ("old-2", "SUCCEEDED", None),
        ] {
            old.execute(
                "INSERT INTO executions (id, board_id, task_json, tree_xml, nodes_json, \
                 accepted_unix_s, state, event_count) VALUES (?1, 'b', '{}', '<root/>', '[]', \
                 0, ?2, 2)",
                rusqlite::params![id, state],
            )
            .unwrap();
            for event in [
                state_event(0, None, ExecutionState::Accepted),
                finished_event(1, fault),
            ] {
                old.execute(
                    "INSERT INTO events VALUES (?1, ?2, ?3)",
                    rusqlite::params![
                        id,
                        event.sequence,
                        serde_json::to_string(event.as_ref()).unwrap()
                    ],
                )
                .unwrap();
            }
        }
    }
    let history = History::open(&path).unwrap();
    let old_1 = history.snapshot("old-1").unwrap().unwrap();
    let old_2 = history.snapshot("old-2").unwrap().unwrap();
    println!("upgraded: old-1 {:?}, old-2 {:?}", old_1.fault, old_2.fault);
    assert_eq!(old_1.fault, Some(Fault::StaleData));
    assert_eq!(old_2.fault, None);
    let version: i64 = rusqlite::Connection::open(&path)
        .unwrap()
        .query_row("PRAGMA user_version", [], |r| r.get(0))
        .unwrap();
    assert_eq!(version, schema::VERSION);
    let _ = std::fs::remove_dir_all(dir);
}
