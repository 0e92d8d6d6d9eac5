//! Executions and the cell that runs them, one at a time.
//!
//! An [`Execution`] keeps its whole event log in memory: the control loop appends
//! to it and bumps a `tokio::sync::watch` counter, which never waits on anyone;
//! each watcher reads the log from where it is at its own pace, so a slow one
//! falls behind and catches up from the log, and the loop is never held up by
//! it. The log's lock is held only to append one tick's events or to copy one
//! bounded batch ([`EVENT_BATCH`]) for a watcher.

use std::collections::{HashMap, HashSet};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use cablebt_core::Task;
use cablebt_hw::Rig;
use cablebt_skills::{NodeId, NodeInfo, NodeStatus, TraceEvent, Tree};
use parking_lot::Mutex;
use tokio::sync::watch;

use crate::config::ControlConfig;
use crate::control;
use crate::error::ApiError;
use crate::events::{
    Event, EventKind, ExecutionResult, ExecutionState, Fault, PrimitiveRef, Progress,
};
use crate::observe::Observer;
use crate::plan::{Plan, SkillSet};
use crate::ticks::{TickStats, TickTimer};

mod lookup;
mod restore;

pub use restore::{ExecutionExtras, RestoredExecution};

/// Most events handed to a watcher per read of the log, which bounds how long
/// a reader holds the lock the control loop appends under.
pub const EVENT_BATCH: usize = 512;

/// Ticks between the state updates observers get while nothing else happens
/// (1 s at the default 250 Hz): what the history shows of a running execution,
/// and of one the process died under, is at most this old.
const HEARTBEAT_TICKS: u64 = 250;

/// An execution's state at one moment.
#[derive(Debug, Clone, PartialEq)]
pub struct ExecutionSnapshot {
    /// Its id.
    pub id: String,
    /// Where it stands.
    pub state: ExecutionState,
    /// Why it did not succeed, once it ended so.
    pub failure_reason: Option<String>,
    /// The fault code of an ABORTED end.
    pub fault: Option<Fault>,
    /// The task's board id.
    pub board_id: String,
    /// Primitives done out of all.
    pub progress: Progress,
    /// Ticks run.
    pub tick_count: u64,
    /// Rig time when the loop started, s.
    pub started_at_s: Option<f64>,
    /// Rig time since then, s.
    pub elapsed_s: f64,
    /// Events recorded so far.
    pub event_count: u64,
    /// The StartExecution request id it was started with.
    pub request_id: Option<String>,
    /// Its recording's path.
    pub recording_path: Option<String>,
    /// The primitive running now.
    pub current_primitive: Option<PrimitiveRef>,
    /// The loop's tick timing.
    pub tick_stats: TickStats,
    /// Where it failed (`pivot@peg-1`, `interrupted`), once it ended without
    /// success.
    pub failure_mode: Option<String>,
    /// Wall-clock time it was accepted, s since the Unix epoch.
    pub accepted_unix_s: f64,
}

/// An execution's tree with its nodes' statuses at one moment.
#[derive(Debug, Clone, PartialEq)]
pub struct TreeSnapshot {
    /// The nodes, in id order.
    pub nodes: Vec<NodeInfo>,
    /// Each node's status, by id.
    pub statuses: Vec<NodeStatus>,
    /// The tree's XML.
    pub xml: String,
}

/// One run of a task on the cell.
pub struct Execution {
    id: String,
    board_id: String,
    request_id: Option<String>,
    recording_path: Option<String>,
    accepted_unix_s: f64,
    observers: Vec<Arc<dyn Observer>>,
    timer: Option<Arc<TickTimer>>,
    nodes: Vec<NodeInfo>,
    xml: String,
    primitive_of: HashMap<NodeId, PrimitiveRef>,
    log: Mutex<Log>,
    recorded: watch::Sender<u64>,
    cancel: AtomicBool,
}

impl std::fmt::Debug for Execution {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Execution")
            .field("id", &self.id)
            .finish_non_exhaustive()
    }
}

#[derive(Debug)]
struct Log {
    events: Vec<Arc<Event>>,
    /// Events handed to the observers so far.
    forwarded: usize,
    /// The primitive running now.
    current: Option<PrimitiveRef>,
    /// The last primitive that failed or was halted while running.
    unfinished: Option<PrimitiveRef>,
    failure_mode: Option<String>,
    /// The tick timing of a restored execution (a live one asks its timer).
    stored_ticks: Option<TickStats>,
    state: ExecutionState,
    failure_reason: Option<String>,
    fault: Option<Fault>,
    statuses: Vec<NodeStatus>,
    running_primitives: HashSet<NodeId>,
    succeeded_primitives: HashSet<NodeId>,
    progress: Progress,
    tick_count: u64,
    started_at_s: Option<f64>,
    last_time_s: f64,
}

impl Log {
    fn elapsed_s(&self) -> f64 {
        self.started_at_s
            .map_or(0.0, |t0| (self.last_time_s - t0).max(0.0))
    }
}

impl Execution {
    #[cfg(test)]
    fn new(id: String, board_id: String, plan: &Plan, now_s: f64) -> Arc<Execution> {
        Execution::with_extras(id, board_id, plan, now_s, ExecutionExtras::default())
    }

    /// A new execution of `plan`, ACCEPTED at rig time `now_s`.
    pub(crate) fn with_extras(
        id: String,
        board_id: String,
        plan: &Plan,
        now_s: f64,
        extras: ExecutionExtras,
    ) -> Arc<Execution> {
        let primitive_of: HashMap<NodeId, PrimitiveRef> = plan
            .nodes
            .iter()
            .filter_map(|n| {
                n.primitive
                    .as_ref()
                    .map(|p| (n.id, PrimitiveRef::new(n.id, p)))
            })
            .collect();
        let total = u32::try_from(primitive_of.len()).unwrap_or(u32::MAX);
        let execution = Arc::new(Execution {
            id,
            board_id,
            request_id: extras.request_id,
            recording_path: extras.recording_path,
            accepted_unix_s: unix_now_s(),
            observers: extras.observers,
            timer: extras.timer,
            xml: plan.tree.to_xml(),
            primitive_of,
            log: Mutex::new(Log {
                events: Vec::new(),
                forwarded: 0,
                current: None,
                unfinished: None,
                failure_mode: None,
                stored_ticks: None,
                state: ExecutionState::Accepted,
                failure_reason: None,
                fault: None,
                statuses: vec![NodeStatus::Idle; plan.nodes.len()],
                running_primitives: HashSet::new(),
                succeeded_primitives: HashSet::new(),
                progress: Progress {
                    primitives_done: 0,
                    primitives_total: total,
                },
                tick_count: 0,
                started_at_s: None,
                last_time_s: now_s,
            }),
            nodes: plan.nodes.clone(),
            recorded: watch::Sender::new(0),
            cancel: AtomicBool::new(false),
        });
        {
            let mut log = execution.log.lock();
            execution.record(
                &mut log,
                now_s,
                EventKind::StateChanged {
                    previous: None,
                    state: ExecutionState::Accepted,
                    reason: None,
                },
            );
            execution.forward(&mut log);
        }
        execution
    }

    /// Hands the events recorded since the last call to the observers, with
    /// the state after them.
    fn forward(&self, log: &mut Log) {
        self.forward_or_beat(log, false);
    }

    /// As [`Execution::forward`]; with `beat`, also when there is nothing new,
    /// so observers see the tick count and timings move on.
    fn forward_or_beat(&self, log: &mut Log, beat: bool) {
        if self.observers.is_empty() || (log.forwarded == log.events.len() && !beat) {
            log.forwarded = log.events.len();
            return;
        }
        let now = self.snapshot_of(log);
        for observer in &self.observers {
            observer.on_events(&log.events[log.forwarded..], &now);
        }
        log.forwarded = log.events.len();
    }

    /// Its id.
    pub fn id(&self) -> &str {
        &self.id
    }

    /// Where it stands now.
    pub fn state(&self) -> ExecutionState {
        self.log.lock().state
    }

    /// Appends an event (under the log's lock) and wakes the watchers.
    fn record(&self, log: &mut Log, time_s: f64, kind: EventKind) {
        let sequence = log.events.len() as u64;
        log.events.push(Arc::new(Event {
            sequence,
            tick: log.tick_count,
            time_s,
            kind,
        }));
        log.last_time_s = log.last_time_s.max(time_s);
        self.recorded.send_replace(sequence + 1);
    }

    fn change_state(
        &self,
        log: &mut Log,
        time_s: f64,
        state: ExecutionState,
        reason: Option<String>,
    ) {
        let previous = log.state;
        log.state = state;
        self.record(
            log,
            time_s,
            EventKind::StateChanged {
                previous: Some(previous),
                state,
                reason,
            },
        );
    }

    /// The loop starts: ACCEPTED -> EXECUTING. False if a cancel came first.
    pub(crate) fn begin(&self, now_s: f64) -> bool {
        let mut log = self.log.lock();
        log.started_at_s = Some(now_s);
        if log.state != ExecutionState::Accepted {
            return false;
        }
        self.change_state(&mut log, now_s, ExecutionState::Executing, None);
        self.forward(&mut log);
        true
    }

    /// Records the status transitions of one tick (or halt), with the primitive
    /// and progress events they imply, and the tick count after it.
    pub(crate) fn record_tick(&self, tick_count: u64, now_s: f64, trace: Vec<TraceEvent>) {
        let ticked = {
            let mut log = self.log.lock();
            let ticked = tick_count > log.tick_count;
            self.record_trace(&mut log, tick_count, now_s, trace);
            self.forward_or_beat(
                &mut log,
                ticked && tick_count.is_multiple_of(HEARTBEAT_TICKS),
            );
            ticked
        };
        if ticked {
            if let Some(timer) = &self.timer {
                timer.ticked();
            }
            for observer in &self.observers {
                observer.on_tick(tick_count, now_s);
            }
        }
    }

    fn record_trace(&self, log: &mut Log, tick_count: u64, now_s: f64, trace: Vec<TraceEvent>) {
        log.last_time_s = log.last_time_s.max(now_s);
        for t in trace {
            log.tick_count = t.tick;
            if let Some(slot) = log.statuses.get_mut(t.node_id as usize) {
                *slot = t.status;
            }
            let name = self
                .nodes
                .get(t.node_id as usize)
                .map(|n| n.name.clone())
                .unwrap_or_default();
            self.record(
                log,
                t.time_s,
                EventKind::NodeStatus {
                    node_id: t.node_id,
                    name,
                    previous: t.previous,
                    status: t.status,
                    detail: t.detail.clone(),
                },
            );
            if let Some(primitive) = self.primitive_of.get(&t.node_id) {
                self.record_primitive(log, primitive, &t);
            }
        }
        log.tick_count = tick_count;
    }

    fn record_primitive(&self, log: &mut Log, primitive: &PrimitiveRef, t: &TraceEvent) {
        let id = primitive.node_id;
        let started = |log: &mut Log| {
            self.record(
                log,
                t.time_s,
                EventKind::PrimitiveStarted {
                    primitive: primitive.clone(),
                },
            );
        };
        match t.status {
            NodeStatus::Running => {
                if log.running_primitives.insert(id) {
                    started(log);
                }
                log.current = Some(primitive.clone());
            }
            NodeStatus::Success | NodeStatus::Failure => {
                if !log.running_primitives.remove(&id) {
                    started(log);
                }
                if log.current.as_ref().is_some_and(|c| c.node_id == id) {
                    log.current = None;
                }
                if t.status == NodeStatus::Failure {
                    log.unfinished = Some(primitive.clone());
                }
                self.record(
                    log,
                    t.time_s,
                    EventKind::PrimitiveFinished {
                        primitive: primitive.clone(),
                        status: t.status,
                        detail: t.detail.clone(),
                    },
                );
                let changed = if t.status == NodeStatus::Success {
                    log.succeeded_primitives.insert(id)
                } else {
                    log.succeeded_primitives.remove(&id)
                };
                if changed {
                    log.progress.primitives_done =
                        u32::try_from(log.succeeded_primitives.len()).unwrap_or(u32::MAX);
                    let progress = log.progress;
                    self.record(log, t.time_s, EventKind::Progress(progress));
                }
            }
            NodeStatus::Idle => {
                if log.current.as_ref().is_some_and(|c| c.node_id == id) {
                    log.current = None;
                }
                if log.running_primitives.remove(&id) {
                    log.unfinished = Some(primitive.clone());
                    self.record(
                        log,
                        t.time_s,
                        EventKind::PrimitiveFinished {
                            primitive: primitive.clone(),
                            status: NodeStatus::Idle,
                            detail: t.detail.clone(),
                        },
                    );
                }
            }
        }
    }

    /// Records a tactile sample taken at rig time `now_s` and hands it to the
    /// observers. Does nothing once the execution has ended (the final result
    /// stays the last event).
    pub(crate) fn record_sample(&self, now_s: f64, sample: crate::events::TactileSample) {
        let mut log = self.log.lock();
        if log.state.is_terminal() {
            return;
        }
        self.record(&mut log, now_s, EventKind::TactileSample(sample));
        self.forward(&mut log);
    }

    /// Ends the execution in `state` (a terminal one), recording the state change
    /// and the final result. Does nothing if it has already ended.
    #[cfg_attr(not(test), allow(dead_code))]
    pub(crate) fn finish(&self, state: ExecutionState, reason: Option<String>, now_s: f64) {
        self.finish_with(state, reason, None, now_s);
    }

    /// [`Execution::finish`] with the fault code of an ABORTED end.
    pub(crate) fn finish_with(
        &self,
        state: ExecutionState,
        reason: Option<String>,
        fault: Option<Fault>,
        now_s: f64,
    ) {
        let mut log = self.log.lock();
        if log.state.is_terminal() {
            return;
        }
        log.failure_reason = reason.clone();
        log.fault = fault;
        if state != ExecutionState::Succeeded {
            log.failure_mode = log
                .current
                .as_ref()
                .or(log.unfinished.as_ref())
                .map(|p| format!("{}@{}", p.primitive, p.fixture_id));
        }
        log.current = None;
        self.change_state(&mut log, now_s, state, reason.clone());
        let result = ExecutionResult {
            state,
            failure_reason: reason,
            fault,
            progress: log.progress,
            tick_count: log.tick_count,
            elapsed_s: log.elapsed_s(),
        };
        self.record(&mut log, now_s, EventKind::Finished(result));
        self.forward(&mut log);
        tracing::info!(execution = %self.id, %state, reason = ?log.failure_reason, "execution ended");
    }

    /// Asks the loop to stop: ACCEPTED or EXECUTING -> CANCELING. Already
    /// CANCELING or CANCELED is fine; SUCCEEDED or ABORTED is refused.
    pub fn request_cancel(&self, now_s: f64) -> Result<ExecutionSnapshot, ApiError> {
        {
            let mut log = self.log.lock();
            match log.state {
                ExecutionState::Accepted | ExecutionState::Executing => {
                    self.cancel.store(true, Ordering::SeqCst);
                    self.change_state(
                        &mut log,
                        now_s,
                        ExecutionState::Canceling,
                        Some("cancel requested".to_owned()),
                    );
                    self.forward(&mut log);
                }
                ExecutionState::Canceling | ExecutionState::Canceled => {}
                state @ (ExecutionState::Succeeded | ExecutionState::Aborted) => {
                    return Err(ApiError::AlreadyFinished {
                        id: self.id.clone(),
                        state,
                    });
                }
            }
        }
        Ok(self.snapshot())
    }

    /// Whether a cancel was asked for.
    pub(crate) fn cancel_requested(&self) -> bool {
        self.cancel.load(Ordering::SeqCst)
    }

    /// Its state now.
    pub fn snapshot(&self) -> ExecutionSnapshot {
        let log = self.log.lock();
        self.snapshot_of(&log)
    }

    fn snapshot_of(&self, log: &Log) -> ExecutionSnapshot {
        ExecutionSnapshot {
            id: self.id.clone(),
            state: log.state,
            failure_reason: log.failure_reason.clone(),
            fault: log.fault,
            board_id: self.board_id.clone(),
            progress: log.progress,
            tick_count: log.tick_count,
            started_at_s: log.started_at_s,
            elapsed_s: log.elapsed_s(),
            event_count: log.events.len() as u64,
            request_id: self.request_id.clone(),
            recording_path: self.recording_path.clone(),
            current_primitive: log.current.clone(),
            tick_stats: log
                .stored_ticks
                .or_else(|| self.timer.as_ref().map(|t| t.stats()))
                .unwrap_or_default(),
            failure_mode: log.failure_mode.clone(),
            accepted_unix_s: self.accepted_unix_s,
        }
    }

    /// Its tree with every node's status now.
    pub fn tree(&self) -> TreeSnapshot {
        let statuses = self.log.lock().statuses.clone();
        TreeSnapshot {
            nodes: self.nodes.clone(),
            statuses,
            xml: self.xml.clone(),
        }
    }

    /// The recorded events from sequence `from` on, at most [`EVENT_BATCH`] of
    /// them, and whether they are the whole rest of a finished log (so no more
    /// will come).
    pub fn events_from(&self, from: u64) -> (Vec<Arc<Event>>, bool) {
        let log = self.log.lock();
        let start = usize::try_from(from)
            .unwrap_or(usize::MAX)
            .min(log.events.len());
        let end = start.saturating_add(EVENT_BATCH).min(log.events.len());
        let complete = log.state.is_terminal() && end == log.events.len();
        (log.events[start..end].to_vec(), complete)
    }

    /// A receiver that changes whenever an event is recorded (its value is the
    /// number of events recorded).
    pub fn subscribe(&self) -> watch::Receiver<u64> {
        self.recorded.subscribe()
    }
}

/// Wall-clock time now, s since the Unix epoch.
fn unix_now_s() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default()
        .as_secs_f64()
}

/// One robot cell: its rig, the skills it runs, and its executions, at most one
/// of them not yet ended.
pub struct Cell {
    rig: Rig,
    skills: SkillSet,
    control: ControlConfig,
    session: String,
    state: Mutex<CellState>,
    shutdown: Arc<AtomicBool>,
    storage: crate::storage::Storage,
}

impl std::fmt::Debug for Cell {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Cell")
            .field("session", &self.session)
            .finish_non_exhaustive()
    }
}

#[derive(Default)]
struct CellState {
    executions: HashMap<String, Arc<Execution>>,
    /// The executions in memory, oldest first, for eviction.
    order: std::collections::VecDeque<String>,
    /// The request id of each execution in memory that has one.
    requests: HashMap<String, String>,
    active: Option<Arc<Execution>>,
    started: u64,
    threads: Vec<crate::watchdog::LoopThreads>,
    /// The recordings' writer threads (each ends when its execution does).
    recorders: Vec<std::thread::JoinHandle<()>>,
    closed: bool,
}

impl Cell {
    /// A cell running `skills` on `rig` with the loop settings `control`.
    pub fn new(rig: Rig, skills: SkillSet, control: ControlConfig) -> Cell {
        Cell::with_storage(rig, skills, control, crate::storage::Storage::default())
    }

    /// A cell that keeps its executions in `storage` (history, recordings).
    pub fn with_storage(
        rig: Rig,
        skills: SkillSet,
        control: ControlConfig,
        storage: crate::storage::Storage,
    ) -> Cell {
        // Ids must not repeat across server runs (later, a history outlives the
        // process): prefix them with the start time, the one wall-clock read here.
        let since_epoch = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap_or_default();
        Cell {
            rig,
            skills,
            control,
            session: format!("{:x}", since_epoch.as_millis()),
            state: Mutex::new(CellState::default()),
            shutdown: Arc::new(AtomicBool::new(false)),
            storage,
        }
    }

    /// Where it keeps its executions.
    pub fn storage(&self) -> &crate::storage::Storage {
        &self.storage
    }

    /// The skills it runs.
    pub fn skills(&self) -> &SkillSet {
        &self.skills
    }

    /// The rig's time now, s.
    pub fn now_s(&self) -> f64 {
        self.rig.clock.now_s()
    }

    /// Validates and assembles `task`, builds its tree and starts the control
    /// loop on its own thread. Returns once the loop is started, before it ticks.
    pub fn start(&self, task: &Task) -> Result<Arc<Execution>, ApiError> {
        self.start_with(task, &cablebt_skills::AssemblyOptions::default())
    }

    /// [`Cell::start`] with the tree assembled with `options` (a sub-range of
    /// the route: the benches' per-primitive trials).
    pub fn start_with(
        &self,
        task: &Task,
        options: &cablebt_skills::AssemblyOptions,
    ) -> Result<Arc<Execution>, ApiError> {
        self.start_request(task, options, None)
    }

    /// [`Cell::start_with`] for a request that carries an id: a repeat of an
    /// earlier request id (also from before a restart) starts nothing and
    /// returns the earlier execution.
    pub fn start_request(
        &self,
        task: &Task,
        options: &cablebt_skills::AssemblyOptions,
        request_id: Option<&str>,
    ) -> Result<Arc<Execution>, ApiError> {
        if let Some(earlier) = self.find_request(request_id)? {
            return Ok(earlier);
        }
        let plan = self.skills.plan_with(task, options)?;
        // The tree reaches the devices through a gate the watchdog can close.
        let gate = cablebt_hw::gate::Gate::new();
        let gated = cablebt_hw::gate::gate_rig(self.rig.clone(), gate.clone());
        let tree = Tree::new(&plan.tree, self.skills.nodes(), gated)?;
        let mut state = self.state.lock();
        if state.closed {
            return Err(ApiError::ShuttingDown);
        }
        // Again under the lock: a concurrent repeat may have started it since.
        if let Some(rid) = request_id
            && let Some(id) = state.requests.get(rid)
            && let Some(earlier) = state.executions.get(id)
        {
            return Ok(earlier.clone());
        }
        if let Some(active) = &state.active {
            let running = active.state();
            if !running.is_terminal() {
                return Err(ApiError::CellBusy {
                    running: active.id().to_owned(),
                    state: running,
                });
            }
        }
        state.started += 1;
        let id = format!("{}-{}", self.session, state.started);
        let timer = TickTimer::new(self.control.period_s());
        let (mut extras, recorder_thread) =
            self.storage
                .follow(&id, &self.rig, !self.control.realtime)?;
        extras.request_id = request_id.map(str::to_owned);
        extras.timer = Some(timer.clone());
        if let Some(history) = self.storage.history() {
            history.begin(crate::history::NewExecution {
                id: id.clone(),
                request_id: extras.request_id.clone(),
                board_id: task.board_id.clone(),
                task_json: serde_json::to_string(task).unwrap_or_default(),
                tree_xml: plan.tree.to_xml(),
                nodes: plan.nodes.clone(),
                recording_path: extras.recording_path.clone(),
            });
        }
        let execution =
            Execution::with_extras(id, task.board_id.clone(), &plan, self.now_s(), extras);
        let thread = control::spawn(
            execution.clone(),
            tree,
            timer.wrap_rig(&self.rig),
            gate,
            self.control,
            self.shutdown.clone(),
        )
        .map_err(ApiError::Spawn)?;
        state.threads.retain(|t| !t.is_finished());
        state.threads.push(thread);
        state.recorders.retain(|t| !t.is_finished());
        state.recorders.extend(recorder_thread);
        state
            .executions
            .insert(execution.id().to_owned(), execution.clone());
        state.order.push_back(execution.id().to_owned());
        if let Some(rid) = request_id {
            state
                .requests
                .insert(rid.to_owned(), execution.id().to_owned());
        }
        state.active = Some(execution.clone());
        Self::evict(&mut state, self.storage.keep_in_memory());
        tracing::info!(execution = %execution.id(), board = %task.board_id, "execution started");
        Ok(execution)
    }

    /// Asks execution `id` to stop.
    pub fn cancel(&self, id: &str) -> Result<ExecutionSnapshot, ApiError> {
        self.get(id)?.request_cancel(self.now_s())
    }

    /// Takes no new executions, aborts the running one (its tree is halted) and
    /// waits for every control loop to end. Blocks; call it off the async runtime.
    pub fn shutdown(&self) {
        let (threads, recorders) = {
            let mut state = self.state.lock();
            state.closed = true;
            (
                std::mem::take(&mut state.threads),
                std::mem::take(&mut state.recorders),
            )
        };
        self.shutdown.store(true, Ordering::SeqCst);
        for thread in threads {
            thread.join();
        }
        for recorder in recorders {
            if recorder.join().is_err() {
                tracing::error!("a recording's writer thread panicked");
            }
        }
        if let Some(history) = self.storage.history() {
            history.close();
        }
    }
}

#[cfg(test)]
mod tests;
