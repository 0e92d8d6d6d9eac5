//! The runnable tree: a [`TreeDef`] compiled to bonsai behaviours, ticked with
//! time passed in, telling every abandoned running node that it was stopped.
//!
//! # How it sits on bonsai
//! Every node of ours has a [`NodeId`]. The tree compiles to
//! `bonsai_bt::Behavior<NodeCall>`:
//! - Sequence, Fallback, Inverter, ForceSuccess, ForceFailure
//!   (`Invert(AlwaysSucceed)`), SubTree (a one-child `Sequence`) and the two
//!   Parallel configurations bonsai has (`WhenAll`, `WhenAny`) are bonsai
//!   composites. Each is wrapped as
//!   `Sequence[Action(Enter(id)), If(inner, Action(Exit(id, ok)), Action(Exit(id, failed)))]`,
//!   so the runtime sees exactly when it starts and how it ends.
//! - Leaves and the nodes bonsai lacks or gets wrong for us (ReactiveSequence,
//!   ReactiveFallback, RetryUntilSuccessful, Repeat, Timeout, other Parallels)
//!   are `Action(Tick(id))`. Those control nodes own one nested `BT` per child.
//!
//! # Halting (bonsai's issue 40), in one place
//! [`Runtime::halt_subtree`] halts every Running node of a subtree, children
//! before parents, calling each leaf's `halt` and recording Running -> Idle.
//! Our control nodes call it the moment they abandon a child; after every tick
//! a sweep calls it for any node still Running that was not ticked this tick or
//! whose parent is no longer Running (what bonsai's own composites abandon).

use std::collections::HashMap;

use bonsai_bt::{ActionArgs, BT, Behavior, Event, RUNNING, Status, UpdateArgs};
use cablebt_hw::Rig;

use crate::blackboard::{Binding, Blackboard, PortBinding, Slot, read_port};
use crate::def::TreeDef;
use crate::error::BuildError;
use crate::leaves::{Leaf, LeafCtx};
use crate::library::{Builtin, NodeLibrary};
use crate::ports::{PortRef, PortType, PortValue, parse_port_ref};
use crate::{NodeCategory, NodeId, NodeStatus, TraceEvent};

/// What a bonsai action stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum NodeCall {
    /// Tick a leaf or one of our control nodes.
    Tick(NodeId),
    /// A bonsai-mapped composite starts.
    Enter(NodeId),
    /// A bonsai-mapped composite ends, successfully or not.
    Exit(NodeId, bool),
}

type Bt = BT<NodeCall, ()>;

enum Exec {
    Leaf(Option<Box<dyn Leaf>>),
    Control(Option<Box<Control>>),
    Native,
}

struct Control {
    kind: ControlKind,
    children: Vec<Bt>,
}

enum ControlKind {
    Reactive {
        fallback: bool,
    },
    Retry {
        attempts: i64,
        max: i64,
    },
    Repeat {
        done: i64,
        max: i64,
    },
    Timeout {
        deadline_s: f64,
        msec: i64,
    },
    Parallel {
        results: Vec<Option<NodeStatus>>,
        success: usize,
        failure: usize,
    },
}

struct RtNode {
    parent: Option<NodeId>,
    children: Vec<NodeId>,
    /// One past the last node of this node's subtree (ids are pre-order).
    end: NodeId,
    kind: String,
    name: String,
    status: NodeStatus,
    /// The tick this node was last ticked in.
    ticked: u64,
    /// A native node re-entered this tick after it had finished: it shows as
    /// Running only if it is still running when the tick ends, so a decorator
    /// over a condition that a reactive parent re-ticks every tick records no
    /// Success -> Running -> Success each tick.
    entered_again: bool,
    ports: Vec<PortBinding>,
    exec: Exec,
    /// When this node last failed (a counter over the run), and why.
    fail_seq: u64,
    fail_detail: Option<String>,
}

struct Runtime {
    nodes: Vec<RtNode>,
    bb: Blackboard,
    rig: Rig,
    tick: u64,
    now_s: f64,
    dt_s: f64,
    trace: Vec<TraceEvent>,
    fail_count: u64,
    arm_target: Option<nalgebra::Isometry3<f64>>,
}

/// A runnable tree: build it from a definition, tick it from the control loop.
pub struct Tree {
    rt: Runtime,
    root_bt: Bt,
    done: Option<NodeStatus>,
    root_keys: HashMap<String, usize>,
}

impl std::fmt::Debug for Tree {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Tree")
            .field("nodes", &self.rt.nodes.len())
            .field("tick", &self.rt.tick)
            .field("done", &self.done)
            .finish_non_exhaustive()
    }
}

fn bonsai_status(s: NodeStatus, dt: f64) -> (Status, f64) {
    match s {
        NodeStatus::Running => RUNNING,
        NodeStatus::Success => (Status::Success, dt),
        NodeStatus::Failure | NodeStatus::Idle => (Status::Failure, dt),
    }
}

impl Runtime {
    fn set_status(&mut self, id: NodeId, status: NodeStatus, detail: Option<String>) {
        let node = &mut self.nodes[id as usize];
        if status == NodeStatus::Failure {
            self.fail_count += 1;
            node.fail_seq = self.fail_count;
            node.fail_detail = detail.clone();
        }
        if node.status != status {
            tracing::trace!(node = id, kind = %node.kind, from = %node.status, to = %status, ?detail, "status");
            self.trace.push(TraceEvent {
                tick: self.tick,
                time_s: self.now_s,
                node_id: id,
                previous: node.status,
                status,
                detail,
            });
            node.status = status;
        }
    }

    fn call(&mut self, call: NodeCall) -> NodeStatus {
        match call {
            NodeCall::Enter(id) => {
                let node = &mut self.nodes[id as usize];
                node.ticked = self.tick;
                if node.status.is_done() {
                    node.entered_again = true;
                } else {
                    self.set_status(id, NodeStatus::Running, None);
                }
                // The probe itself succeeds so the wrapping Sequence goes on.
                NodeStatus::Success
            }
            NodeCall::Exit(id, ok) => {
                self.nodes[id as usize].ticked = self.tick;
                self.nodes[id as usize].entered_again = false;
                let s = if ok {
                    NodeStatus::Success
                } else {
                    NodeStatus::Failure
                };
                self.set_status(id, s, None);
                s
            }
            NodeCall::Tick(id) => self.tick_node(id),
        }
    }

    /// Ticks a nested bonsai tree once (restarting it if it had finished).
    fn run_bt(&mut self, bt: &mut Bt) -> NodeStatus {
        if bt.is_finished() {
            bt.reset_bt();
        }
        let event: Event = UpdateArgs { dt: self.dt_s }.into();
        let out =
            bt.tick(&event, &mut |args: ActionArgs<Event, NodeCall>,
                                  _: &mut ()| {
                let s = self.call(*args.action);
                bonsai_status(s, args.dt)
            });
        match out {
            Some((Status::Success, _)) => NodeStatus::Success,
            Some((Status::Running, _)) => NodeStatus::Running,
            _ => NodeStatus::Failure,
        }
    }

    fn tick_node(&mut self, id: NodeId) -> NodeStatus {
        let i = id as usize;
        self.nodes[i].ticked = self.tick;
        let (status, detail) = match &mut self.nodes[i].exec {
            Exec::Leaf(slot) => match slot.take() {
                Some(mut leaf) => {
                    let out = self.tick_leaf(id, leaf.as_mut());
                    if let Exec::Leaf(slot) = &mut self.nodes[i].exec {
                        *slot = Some(leaf);
                    }
                    out
                }
                None => (
                    NodeStatus::Failure,
                    Some("leaf re-entered while ticking".into()),
                ),
            },
            Exec::Control(slot) => match slot.take() {
                Some(mut control) => {
                    let out = self.tick_control(id, &mut control);
                    if let Exec::Control(slot) = &mut self.nodes[i].exec {
                        *slot = Some(control);
                    }
                    out
                }
                None => (
                    NodeStatus::Failure,
                    Some("control node re-entered while ticking".into()),
                ),
            },
            Exec::Native => (
                NodeStatus::Failure,
                Some("internal: a bonsai composite was ticked as an action".into()),
            ),
        };
        self.set_status(id, status, detail);
        status
    }

    fn tick_leaf(&mut self, id: NodeId, leaf: &mut dyn Leaf) -> (NodeStatus, Option<String>) {
        let mut ctx = LeafCtx {
            rig: &self.rig,
            now_s: self.now_s,
            dt_s: self.dt_s,
            node_id: id,
            ports: &self.nodes[id as usize].ports,
            bb: &mut self.bb,
            detail: None,
            arm_target: &mut self.arm_target,
        };
        let result = leaf.tick(&mut ctx);
        let detail = ctx.detail.take();
        match result {
            Ok(NodeStatus::Idle) => (
                NodeStatus::Failure,
                Some("leaf returned Idle from tick".into()),
            ),
            Ok(s) => (s, detail),
            Err(e) => (NodeStatus::Failure, Some(e.to_string())),
        }
    }

    fn read_int(&self, id: NodeId, port: &str) -> Result<i64, String> {
        read_port::<i64>(&self.nodes[id as usize].ports, &self.bb, port)
            .map_err(|e| format!("port {port:?}: {e}"))
    }

    /// Halts what a control node's child was doing and forgets its state.
    fn abandon(&mut self, bt: &mut Bt, child: NodeId, why: &str) {
        self.halt_subtree(child, why);
        bt.reset_bt();
    }

    fn tick_control(&mut self, id: NodeId, c: &mut Control) -> (NodeStatus, Option<String>) {
        use NodeStatus::{Failure, Running, Success};
        let fresh = self.nodes[id as usize].status != Running;
        let child_ids = self.nodes[id as usize].children.clone();
        let n = c.children.len();
        match &mut c.kind {
            ControlKind::Reactive { fallback } => {
                let (short, all) = if *fallback {
                    (Success, Failure)
                } else {
                    (Failure, Success)
                };
                for i in 0..n {
                    let s = self.run_bt(&mut c.children[i]);
                    if s == Running || s == short {
                        for j in (0..n).rev() {
                            if j != i {
                                let why = if s == Running {
                                    "halted: an earlier child is running"
                                } else {
                                    "halted: reactive condition changed"
                                };
                                self.abandon(&mut c.children[j], child_ids[j], why);
                            }
                        }
                        if s == short {
                            c.children[i].reset_bt();
                            let child = &self.nodes[child_ids[i] as usize];
                            let detail = format!(
                                "child {} \"{}\" (node {}) returned {s}",
                                child.kind, child.name, child_ids[i]
                            );
                            return (s, (s == Failure).then_some(detail));
                        }
                        return (s, None);
                    }
                }
                for bt in &mut c.children {
                    bt.reset_bt();
                }
                (all, None)
            }
            ControlKind::Retry { attempts, max } => {
                if fresh {
                    *attempts = 0;
                    *max = match self.read_int(id, "num_attempts") {
                        Ok(m) if m == -1 || m > 0 => m,
                        Ok(m) => {
                            return (
                                Failure,
                                Some(format!("num_attempts = {m}; must be -1 or positive")),
                            );
                        }
                        Err(e) => return (Failure, Some(e)),
                    };
                }
                match self.run_bt(&mut c.children[0]) {
                    Running => (Running, None),
                    Success => (Success, None),
                    _ => {
                        *attempts += 1;
                        if *max != -1 && *attempts >= *max {
                            (Failure, Some(format!("gave up after {attempts} attempts")))
                        } else {
                            // The next attempt starts on the next tick, so a child
                            // that fails at once cannot spin inside one tick.
                            self.abandon(&mut c.children[0], child_ids[0], "halted: retrying");
                            tracing::debug!(node = id, attempt = *attempts, "retrying");
                            (Running, None)
                        }
                    }
                }
            }
            ControlKind::Repeat { done, max } => {
                if fresh {
                    *done = 0;
                    *max = match self.read_int(id, "num_cycles") {
                        Ok(m) if m == -1 || m > 0 => m,
                        // No cycles to run (a follow already at its target):
                        // done without ticking the child, as BehaviorTree.CPP
                        // v4 (which calls it SKIPPED; a Sequence goes on).
                        Ok(0) => {
                            return (Success, Some("num_cycles = 0: nothing to repeat".into()));
                        }
                        Ok(m) => {
                            return (
                                Failure,
                                Some(format!("num_cycles = {m}; must be -1, 0 or positive")),
                            );
                        }
                        Err(e) => return (Failure, Some(e)),
                    };
                }
                match self.run_bt(&mut c.children[0]) {
                    Running => (Running, None),
                    Success => {
                        *done += 1;
                        if *max != -1 && *done >= *max {
                            (Success, None)
                        } else {
                            c.children[0].reset_bt();
                            (Running, None)
                        }
                    }
                    _ => (Failure, None),
                }
            }
            ControlKind::Timeout { deadline_s, msec } => {
                if fresh {
                    *msec = match self.read_int(id, "msec") {
                        Ok(m) if m >= 0 => m,
                        Ok(m) => {
                            return (Failure, Some(format!("msec = {m}; must not be negative")));
                        }
                        Err(e) => return (Failure, Some(e)),
                    };
                    *deadline_s = self.now_s + *msec as f64 / 1000.0;
                }
                if self.now_s >= *deadline_s {
                    let why = format!("timed out after {} ms", msec);
                    self.abandon(&mut c.children[0], child_ids[0], "halted: timeout");
                    return (Failure, Some(why));
                }
                let s = self.run_bt(&mut c.children[0]);
                (s, None)
            }
            ControlKind::Parallel {
                results,
                success,
                failure,
            } => {
                if fresh {
                    let count = |v: Result<i64, String>| -> Result<usize, String> {
                        match v? {
                            -1 => Ok(n),
                            m if m > 0 && (m as usize) <= n => Ok(m as usize),
                            m => Err(format!("count {m} must be -1 or 1..={n}")),
                        }
                    };
                    match (
                        count(self.read_int(id, "success_count")),
                        count(self.read_int(id, "failure_count")),
                    ) {
                        (Ok(s), Ok(f)) => {
                            *success = s;
                            *failure = f;
                        }
                        (Err(e), _) | (_, Err(e)) => return (Failure, Some(e)),
                    }
                    *results = vec![None; n];
                }
                for (result, bt) in results.iter_mut().zip(c.children.iter_mut()) {
                    if result.is_none() {
                        let s = self.run_bt(bt);
                        if s.is_done() {
                            *result = Some(s);
                        }
                    }
                }
                let succeeded = results.iter().filter(|r| **r == Some(Success)).count();
                let failed = results.iter().filter(|r| **r == Some(Failure)).count();
                let outcome = if succeeded >= *success {
                    Some(Success)
                } else if failed >= *failure || n - failed < *success {
                    Some(Failure)
                } else {
                    None
                };
                match outcome {
                    Some(s) => {
                        for (j, bt) in c.children.iter_mut().enumerate().rev() {
                            self.abandon(bt, child_ids[j], "halted: parallel finished");
                        }
                        let detail =
                            (s == Failure).then(|| format!("{failed} of {n} children failed"));
                        (s, detail)
                    }
                    None => (Running, None),
                }
            }
        }
    }

    /// Halts every Running node of the subtree rooted at `root`, children before
    /// parents. The one place abandoned nodes are told.
    fn halt_subtree(&mut self, root: NodeId, why: &str) {
        let end = self.nodes[root as usize].end;
        for id in (root..end).rev() {
            if self.nodes[id as usize].status == NodeStatus::Running {
                self.halt_node(id, why);
            }
        }
    }

    fn halt_node(&mut self, id: NodeId, why: &str) {
        let i = id as usize;
        match &mut self.nodes[i].exec {
            Exec::Leaf(slot) => {
                if let Some(mut leaf) = slot.take() {
                    let mut ctx = LeafCtx {
                        rig: &self.rig,
                        now_s: self.now_s,
                        dt_s: self.dt_s,
                        node_id: id,
                        ports: &self.nodes[i].ports,
                        bb: &mut self.bb,
                        detail: None,
                        arm_target: &mut self.arm_target,
                    };
                    leaf.halt(&mut ctx);
                    if let Exec::Leaf(slot) = &mut self.nodes[i].exec {
                        *slot = Some(leaf);
                    }
                }
            }
            Exec::Control(Some(control)) => {
                for bt in &mut control.children {
                    bt.reset_bt();
                }
            }
            Exec::Control(None) | Exec::Native => {}
        }
        tracing::debug!(node = id, kind = %self.nodes[i].kind, why, "halt");
        self.set_status(id, NodeStatus::Idle, Some(why.to_string()));
    }

    /// After a tick: halts whatever is still Running but no longer live.
    fn sweep(&mut self) {
        let n = self.nodes.len();
        for i in (1..n).rev() {
            if self.nodes[i].ticked == self.tick
                && let Some(p) = self.nodes[i].parent
                && matches!(self.nodes[p as usize].exec, Exec::Native)
            {
                self.nodes[p as usize].ticked = self.tick;
            }
        }
        let mut live = vec![false; n];
        let mut stale = Vec::new();
        for i in 0..n {
            // Re-entered this tick and not finished in it: running after all.
            if std::mem::take(&mut self.nodes[i].entered_again) {
                self.set_status(i as NodeId, NodeStatus::Running, None);
            }
            let node = &self.nodes[i];
            let parent_live = node.parent.is_none_or(|p| live[p as usize]);
            live[i] = node.status == NodeStatus::Running && node.ticked == self.tick && parent_live;
            if node.status == NodeStatus::Running && !live[i] {
                stale.push(i as NodeId);
            }
        }
        for id in stale.into_iter().rev() {
            if self.nodes[id as usize].status == NodeStatus::Running {
                self.halt_node(id, "halted: abandoned by its parent");
            }
        }
    }
}

/// Builds scopes and binds ports while the runtime nodes are made.
struct Binder {
    scopes: Vec<Scope>,
    bb: Blackboard,
}

struct Scope {
    parent: Option<usize>,
    path: String,
    local: HashMap<String, usize>,
    remap: HashMap<String, PortRef>,
    autoremap: bool,
    /// With `_autoremap`, the declared defaults, used only when the parent has
    /// no entry of the same name (BehaviorTree.CPP's rule: a parent's value wins).
    defaults: HashMap<String, String>,
}

impl Binder {
    /// Whether `key` means something in `scope` (a local entry, a remapping, a
    /// default, or, through `_autoremap`, an entry of its parent).
    fn has(&self, scope: usize, key: &str) -> bool {
        let s = &self.scopes[scope];
        s.local.contains_key(key)
            || s.remap.contains_key(key)
            || s.defaults.contains_key(key)
            || (s.autoremap && s.parent.is_some_and(|p| self.has(p, key)))
    }

    fn resolve(&mut self, scope: usize, key: &str) -> usize {
        if let Some(&slot) = self.scopes[scope].local.get(key) {
            return slot;
        }
        let parent = self.scopes[scope].parent;
        let slot = match (self.scopes[scope].remap.get(key).cloned(), parent) {
            (Some(PortRef::Key(parent_key)), Some(p)) => self.resolve(p, &parent_key),
            (Some(PortRef::Literal(text)), _) => {
                self.new_slot(scope, key, Some(PortValue::Text(text)))
            }
            (None, Some(p)) if self.scopes[scope].autoremap => {
                match self.scopes[scope].defaults.get(key).cloned() {
                    Some(default) if !self.has(p, key) => match parse_port_ref(&default) {
                        Ok(PortRef::Key(parent_key)) => self.resolve(p, &parent_key),
                        Ok(PortRef::Literal(text)) => {
                            self.new_slot(scope, key, Some(PortValue::Text(text)))
                        }
                        // Checked when the tree was built.
                        Err(_) => self.new_slot(scope, key, Some(PortValue::Text(default))),
                    },
                    _ => self.resolve(p, key),
                }
            }
            _ => self.new_slot(scope, key, None),
        };
        self.scopes[scope].local.insert(key.to_string(), slot);
        slot
    }

    fn new_slot(&mut self, scope: usize, key: &str, value: Option<PortValue>) -> usize {
        let path = &self.scopes[scope].path;
        self.bb.slots.push(Slot {
            key: if path.is_empty() {
                key.to_string()
            } else {
                format!("{path}/{key}")
            },
            ty: None,
            value,
        });
        self.bb.slots.len() - 1
    }
}

impl Tree {
    /// Makes a runnable tree of `def`, with leaves from `nodes`, driving `rig`.
    pub fn new(def: &TreeDef, nodes: &NodeLibrary, rig: Rig) -> Result<Tree, BuildError> {
        if def.nodes.is_empty() {
            return Err(BuildError::Shape {
                node_id: 0,
                kind: String::new(),
                problem: "the tree has no nodes".into(),
            });
        }
        let mut binder = Binder {
            scopes: vec![Scope {
                parent: None,
                path: String::new(),
                local: HashMap::new(),
                remap: HashMap::new(),
                autoremap: false,
                defaults: HashMap::new(),
            }],
            bb: Blackboard::default(),
        };
        let count = def.nodes.len();
        let mut scope_of = vec![0usize; count];
        let mut rt_nodes: Vec<RtNode> = Vec::with_capacity(count);
        for (i, dn) in def.nodes.iter().enumerate() {
            let info = &dn.info;
            let id = info.id;
            let scope = scope_of[i];
            let shape = |problem: String| BuildError::Shape {
                node_id: id,
                kind: info.kind.clone(),
                problem,
            };
            let (exec, ports) = if info.category == NodeCategory::SubTree {
                if info.children.len() != 1 {
                    return Err(shape(
                        "a subtree node needs its body as its one child".into(),
                    ));
                }
                let model = def.subtree_models.get(&info.kind);
                let mut remap = HashMap::new();
                let mut defaults = HashMap::new();
                let given: Vec<(String, String)> = info.ports.clone();
                for (k, v) in &given {
                    let r = parse_port_ref(v).map_err(|problem| BuildError::Port {
                        node_id: id,
                        kind: info.kind.clone(),
                        port: k.clone(),
                        problem,
                    })?;
                    remap.insert(k.clone(), r);
                }
                if let Some(model) = model {
                    for p in &model.ports {
                        if remap.contains_key(&p.name) {
                            continue;
                        }
                        if dn.autoremap {
                            // Decided when the port is first bound: the parent's
                            // entry if it has one, else this default.
                            if let Some(d) = &p.default {
                                parse_port_ref(d).map_err(|problem| BuildError::Port {
                                    node_id: id,
                                    kind: info.kind.clone(),
                                    port: p.name.clone(),
                                    problem,
                                })?;
                                defaults.insert(p.name.clone(), d.clone());
                            }
                            continue;
                        }
                        match &p.default {
                            Some(d) => {
                                let r = parse_port_ref(d).map_err(|problem| BuildError::Port {
                                    node_id: id,
                                    kind: info.kind.clone(),
                                    port: p.name.clone(),
                                    problem,
                                })?;
                                remap.insert(p.name.clone(), r);
                            }
                            None if dn.autoremap => {}
                            None => {
                                return Err(BuildError::Port {
                                    node_id: id,
                                    kind: info.kind.clone(),
                                    port: p.name.clone(),
                                    problem: "missing, and the subtree declares no default".into(),
                                });
                            }
                        }
                    }
                }
                let path = {
                    let parent_path = &binder.scopes[scope].path;
                    let seg = format!("{}#{}", info.kind, id);
                    if parent_path.is_empty() {
                        seg
                    } else {
                        format!("{parent_path}/{seg}")
                    }
                };
                binder.scopes.push(Scope {
                    parent: Some(scope),
                    path,
                    local: HashMap::new(),
                    remap,
                    autoremap: dn.autoremap,
                    defaults,
                });
                scope_of[info.children[0] as usize] = binder.scopes.len() - 1;
                (Exec::Native, Vec::new())
            } else {
                let spec = nodes
                    .get(&info.kind)
                    .ok_or_else(|| BuildError::UnknownNode {
                        node_id: id,
                        kind: info.kind.clone(),
                    })?;
                for c in &info.children {
                    scope_of[*c as usize] = scope;
                }
                for (k, _) in &info.ports {
                    if spec.port(k).is_none() {
                        return Err(BuildError::Port {
                            node_id: id,
                            kind: info.kind.clone(),
                            port: k.clone(),
                            problem: "not declared by the node type".into(),
                        });
                    }
                }
                let mut ports = Vec::new();
                for p in &spec.ports {
                    let port_err = |problem: String| BuildError::Port {
                        node_id: id,
                        kind: info.kind.clone(),
                        port: p.name.clone(),
                        problem,
                    };
                    let text = info
                        .ports
                        .iter()
                        .find(|(k, _)| k == &p.name)
                        .map(|(_, v)| v.clone())
                        .or_else(|| p.default.clone())
                        .ok_or_else(|| port_err("missing, and it has no default".into()))?;
                    let binding = match parse_port_ref(&text).map_err(port_err)? {
                        PortRef::Literal(t) => {
                            if !p.direction.reads() {
                                return Err(port_err("an output must name a {key}".into()));
                            }
                            Binding::Literal(PortValue::parse(p.port_type, &t).map_err(port_err)?)
                        }
                        PortRef::Key(k) => {
                            let slot = binder.resolve(scope, &k);
                            let s = &mut binder.bb.slots[slot];
                            match s.ty {
                                Some(t) if t != p.port_type => {
                                    return Err(BuildError::PortTypeMismatch {
                                        key: s.key.clone(),
                                        first: t.name(),
                                        second: p.port_type.name(),
                                        node_id: id,
                                        kind: info.kind.clone(),
                                    });
                                }
                                _ => s.ty = Some(p.port_type),
                            }
                            if let Some(v) = &s.value {
                                let typed = v
                                    .coerce(p.port_type)
                                    .map_err(|e| port_err(format!("{{{}}} {e}", s.key)))?;
                                s.value = Some(typed);
                            }
                            Binding::Slot(slot)
                        }
                    };
                    ports.push(PortBinding {
                        name: p.name.clone(),
                        ty: p.port_type,
                        direction: p.direction,
                        binding,
                    });
                }
                let exec = match (spec.builtin, &spec.factory) {
                    (Some(b), _) => control_exec(b, info.children.len(), &ports),
                    (None, Some(factory)) => Exec::Leaf(Some(factory())),
                    (None, None) => {
                        return Err(BuildError::UnknownNode {
                            node_id: id,
                            kind: info.kind.clone(),
                        });
                    }
                };
                (exec, ports)
            };
            rt_nodes.push(RtNode {
                parent: info.parent,
                children: info.children.clone(),
                end: id + 1,
                kind: info.kind.clone(),
                name: info.name.clone(),
                status: NodeStatus::Idle,
                ticked: 0,
                entered_again: false,
                ports,
                exec,
                fail_seq: 0,
                fail_detail: None,
            });
        }
        for i in (0..count).rev() {
            if let Some(&last) = rt_nodes[i].children.last() {
                rt_nodes[i].end = rt_nodes[last as usize].end;
            }
        }
        // Compile: control nodes get one bonsai tree per child.
        for node in &mut rt_nodes {
            let children = node.children.clone();
            if let Exec::Control(Some(control)) = &mut node.exec {
                control.children = children
                    .iter()
                    .map(|&c| BT::new(compile(def, c, nodes), ()))
                    .collect();
            }
        }
        let root_bt = BT::new(compile(def, 0, nodes), ());
        let root_keys = binder.scopes[0].local.clone();
        Ok(Tree {
            rt: Runtime {
                nodes: rt_nodes,
                bb: binder.bb,
                rig,
                tick: 0,
                now_s: 0.0,
                dt_s: 0.0,
                trace: Vec::new(),
                fail_count: 0,
                arm_target: None,
            },
            root_bt,
            done: None,
            root_keys,
        })
    }

    /// Ticks the tree once at rig time `now_s`, `dt_s` after the previous tick.
    /// Once the root has finished, returns its final status without ticking
    /// anything (see [`Tree::reset`]); after [`Tree::halt`] returns Idle.
    pub fn tick(&mut self, now_s: f64, dt_s: f64) -> NodeStatus {
        if let Some(done) = self.done {
            return done;
        }
        self.rt.tick += 1;
        self.rt.now_s = now_s;
        self.rt.dt_s = dt_s;
        let status = self.rt.run_bt(&mut self.root_bt);
        self.rt.sweep();
        if status.is_done() {
            self.done = Some(status);
        }
        status
    }

    /// Halts every running node (a cancel): each running leaf's halt runs, children
    /// before parents. The tree then stays Idle until [`Tree::reset`]. A tree that
    /// has already finished keeps its outcome.
    pub fn halt(&mut self, now_s: f64) {
        if self.done.is_some() {
            // Finished or already halted: nothing runs, and the outcome stands.
            return;
        }
        self.rt.now_s = now_s;
        self.rt.halt_subtree(0, "halted: cancelled");
        self.root_bt.reset_bt();
        self.done = Some(NodeStatus::Idle);
    }

    /// Halts what runs and makes the tree start from the beginning on the next
    /// tick; every node goes back to Idle. The blackboard keeps its values.
    pub fn reset(&mut self, now_s: f64) {
        self.rt.now_s = now_s;
        self.rt.halt_subtree(0, "halted: reset");
        for id in 0..self.rt.nodes.len() as NodeId {
            self.rt
                .set_status(id, NodeStatus::Idle, Some("reset".into()));
        }
        self.root_bt.reset_bt();
        self.done = None;
    }

    /// Every status transition since the last drain, in the order they happened.
    pub fn drain_trace(&mut self) -> Vec<TraceEvent> {
        std::mem::take(&mut self.rt.trace)
    }

    /// Every node's current status, by id.
    pub fn statuses(&self) -> Vec<(NodeId, NodeStatus)> {
        self.rt
            .nodes
            .iter()
            .enumerate()
            .map(|(i, n)| (i as NodeId, n.status))
            .collect()
    }

    /// Node `id`'s current status.
    pub fn status(&self, id: NodeId) -> Option<NodeStatus> {
        self.rt.nodes.get(id as usize).map(|n| n.status)
    }

    /// How many ticks have run.
    pub fn tick_count(&self) -> u64 {
        self.rt.tick
    }

    /// Why the tree failed, once the root has finished with Failure: the failed
    /// branch is followed down from the root (at each node, the child whose
    /// failure made it fail), and the deepest node on it that gave a reason is
    /// reported with its type, name and id, then the branch above it:
    /// `RetryUntilSuccessful "find the board" (node 50): gave up after 2 attempts [in task > ... > tuck and wrap]`.
    pub fn failure_reason(&self) -> Option<String> {
        if self.done != Some(NodeStatus::Failure) {
            return None;
        }
        let nodes = &self.rt.nodes;
        let mut chain = vec![0usize];
        loop {
            let cur = &nodes[chain[chain.len() - 1]];
            let next = cur
                .children
                .iter()
                .map(|&c| c as usize)
                .filter(|&c| {
                    nodes[c].status == NodeStatus::Failure && nodes[c].fail_seq <= cur.fail_seq
                })
                .max_by_key(|&c| nodes[c].fail_seq);
            match next {
                Some(c) => chain.push(c),
                None => break,
            }
        }
        let at = chain
            .iter()
            .rposition(|&i| nodes[i].fail_detail.is_some())
            .unwrap_or(chain.len() - 1);
        let n = &nodes[chain[at]];
        let mut out = format!(
            "{} \"{}\" (node {}): {}",
            n.kind,
            n.name,
            chain[at],
            n.fail_detail.as_deref().unwrap_or("failed")
        );
        if at > 0 {
            let path: Vec<&str> = chain[..at]
                .iter()
                .map(|&i| nodes[i].name.as_str())
                .collect();
            out.push_str(&format!(" [in {}]", path.join(" > ")));
        }
        Some(out)
    }

    /// The value of root-scope blackboard entry `key`, if it has one.
    pub fn blackboard(&self, key: &str) -> Option<PortValue> {
        self.root_keys
            .get(key)
            .and_then(|&slot| self.rt.bb.slots[slot].value.clone())
    }

    /// Sets root-scope blackboard entry `key` (one that some port names). Refuses
    /// unknown keys and values of another type than the ports declare.
    pub fn set_blackboard(&mut self, key: &str, value: PortValue) -> Result<(), String> {
        let slot = *self
            .root_keys
            .get(key)
            .ok_or_else(|| format!("no port names the blackboard entry {{{key}}}"))?;
        let s = &mut self.rt.bb.slots[slot];
        let value = match s.ty {
            Some(t) => value.coerce(t).map_err(|e| format!("{{{key}}}: {e}"))?,
            None => value,
        };
        s.value = Some(value);
        Ok(())
    }
}

fn control_exec(b: Builtin, n_children: usize, ports: &[PortBinding]) -> Exec {
    let control = |kind| {
        Exec::Control(Some(Box::new(Control {
            kind,
            children: Vec::new(),
        })))
    };
    match b {
        Builtin::ReactiveSequence => control(ControlKind::Reactive { fallback: false }),
        Builtin::ReactiveFallback => control(ControlKind::Reactive { fallback: true }),
        Builtin::RetryUntilSuccessful => control(ControlKind::Retry {
            attempts: 0,
            max: 0,
        }),
        Builtin::Repeat => control(ControlKind::Repeat { done: 0, max: 0 }),
        Builtin::Timeout => control(ControlKind::Timeout {
            deadline_s: 0.0,
            msec: 0,
        }),
        Builtin::Parallel if native_parallel(n_children, ports).is_none() => {
            control(ControlKind::Parallel {
                results: Vec::new(),
                success: 0,
                failure: 0,
            })
        }
        _ => Exec::Native,
    }
}

/// Which bonsai parallel matches a Parallel's literal counts: `Some(false)` for
/// WhenAll (all must succeed, one failure fails), `Some(true)` for WhenAny (one
/// success suffices, all must fail), `None` for anything else.
fn native_parallel(n: usize, ports: &[PortBinding]) -> Option<bool> {
    let literal = |name: &str| {
        ports
            .iter()
            .find(|p| p.name == name)
            .and_then(|p| match &p.binding {
                Binding::Literal(PortValue::Int(v)) => Some(if *v == -1 { n as i64 } else { *v }),
                _ => None,
            })
    };
    let (s, f) = (literal("success_count")?, literal("failure_count")?);
    let n = n as i64;
    if s == n && f == 1 {
        Some(false)
    } else if s == 1 && f == n {
        Some(true)
    } else {
        None
    }
}

fn native(id: NodeId, inner: Behavior<NodeCall>) -> Behavior<NodeCall> {
    Behavior::Sequence(vec![
        Behavior::Action(NodeCall::Enter(id)),
        Behavior::If(
            Box::new(inner),
            Box::new(Behavior::Action(NodeCall::Exit(id, true))),
            Box::new(Behavior::Action(NodeCall::Exit(id, false))),
        ),
    ])
}

/// Compiles node `id` of `def` into a bonsai behaviour, down to the next leaf or
/// control node of ours.
fn compile(def: &TreeDef, id: NodeId, nodes: &NodeLibrary) -> Behavior<NodeCall> {
    let info = &def.nodes[id as usize].info;
    let kids = || -> Vec<Behavior<NodeCall>> {
        info.children
            .iter()
            .map(|&c| compile(def, c, nodes))
            .collect()
    };
    let first = || -> Box<Behavior<NodeCall>> {
        Box::new(match info.children.first() {
            Some(&c) => compile(def, c, nodes),
            None => Behavior::Action(NodeCall::Exit(id, false)),
        })
    };
    if info.category == NodeCategory::SubTree {
        return native(id, Behavior::Sequence(kids()));
    }
    let Some(builtin) = nodes.get(&info.kind).and_then(|s| s.builtin) else {
        return Behavior::Action(NodeCall::Tick(id));
    };
    match builtin {
        Builtin::Sequence => native(id, Behavior::Sequence(kids())),
        Builtin::Fallback => native(id, Behavior::Select(kids())),
        Builtin::Inverter => native(id, Behavior::Invert(first())),
        Builtin::ForceSuccess => native(id, Behavior::AlwaysSucceed(first())),
        Builtin::ForceFailure => native(
            id,
            Behavior::Invert(Box::new(Behavior::AlwaysSucceed(first()))),
        ),
        Builtin::Parallel => {
            // Ports of a Parallel are bound the same way in Tree::new; reading
            // the literals here again keeps compile free of runtime state.
            let ports: Vec<PortBinding> = nodes
                .get(&info.kind)
                .map(|spec| {
                    spec.ports
                        .iter()
                        .filter_map(|p| {
                            let text = info
                                .ports
                                .iter()
                                .find(|(k, _)| k == &p.name)
                                .map(|(_, v)| v.clone())
                                .or_else(|| p.default.clone())?;
                            let v = PortValue::parse(PortType::Int, &text).ok()?;
                            Some(PortBinding {
                                name: p.name.clone(),
                                ty: p.port_type,
                                direction: p.direction,
                                binding: Binding::Literal(v),
                            })
                        })
                        .collect()
                })
                .unwrap_or_default();
            match native_parallel(info.children.len(), &ports) {
                Some(false) => native(id, Behavior::WhenAll(kids())),
                Some(true) => native(id, Behavior::WhenAny(kids())),
                None => Behavior::Action(NodeCall::Tick(id)),
            }
        }
        _ => Behavior::Action(NodeCall::Tick(id)),
    }
}
