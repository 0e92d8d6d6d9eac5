//! Shared helpers: scripted leaves that record what happened to them, a
//! bounded tick loop on the mock clock, and tree construction from XML text.

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;

use cablebt_hw::Clock;
use cablebt_hw::mock::MockRig;
use cablebt_skills::{
    Leaf, LeafCtx, LeafError, NodeCategory, NodeLibrary, NodeSpec, NodeStatus, PortSpec, PortType,
    Tree, TreeDef, TreeLibrary,
};
use parking_lot::Mutex;

/// The workspace's `trees/` directory.
pub fn trees_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../trees")
}

/// What happened to a scripted leaf.
#[derive(Debug, Clone, PartialEq)]
pub enum Ev {
    /// Ticked; the activation's tick number (1 = started) and what it returned.
    Tick(String, u32, NodeStatus),
    /// Halted.
    Halt(String),
}

/// The shared record of scripted leaves, and the flags scripted conditions read.
#[derive(Clone, Default)]
pub struct Script {
    pub log: Arc<Mutex<Vec<Ev>>>,
    pub flags: Arc<Mutex<HashMap<String, bool>>>,
}

impl Script {
    pub fn set(&self, flag: &str, value: bool) {
        self.flags.lock().insert(flag.to_string(), value);
    }

    pub fn events(&self) -> Vec<Ev> {
        self.log.lock().clone()
    }

    pub fn take(&self) -> Vec<Ev> {
        std::mem::take(&mut *self.log.lock())
    }

    pub fn halts(&self) -> Vec<String> {
        self.events()
            .into_iter()
            .filter_map(|e| match e {
                Ev::Halt(n) => Some(n),
                _ => None,
            })
            .collect()
    }

    pub fn starts(&self, id: &str) -> usize {
        self.events()
            .iter()
            .filter(|e| matches!(e, Ev::Tick(n, 1, _) if n == id))
            .count()
    }
}

/// `Act id="a" script="R,R,S"`: each activation returns the script's statuses one
/// a tick (the last repeats). `Cond id="c" flag="f"`: Success while flag f is set.
struct Act {
    script: Script,
    n: u32,
}

impl Leaf for Act {
    fn tick(&mut self, ctx: &mut LeafCtx<'_>) -> Result<NodeStatus, LeafError> {
        let id: String = ctx.input("id")?;
        let text: String = ctx.input("script")?;
        let steps: Vec<NodeStatus> = text
            .split(',')
            .map(|s| match s.trim() {
                "S" => NodeStatus::Success,
                "F" => NodeStatus::Failure,
                _ => NodeStatus::Running,
            })
            .collect();
        self.n += 1;
        let s = steps[(self.n as usize - 1).min(steps.len() - 1)];
        self.script.log.lock().push(Ev::Tick(id, self.n, s));
        if s.is_done() {
            self.n = 0;
        }
        Ok(s)
    }

    fn halt(&mut self, ctx: &mut LeafCtx<'_>) {
        let id: String = ctx.input("id").unwrap_or_default();
        self.script.log.lock().push(Ev::Halt(id));
        self.n = 0;
    }
}

struct Cond {
    script: Script,
}

impl Leaf for Cond {
    fn tick(&mut self, ctx: &mut LeafCtx<'_>) -> Result<NodeStatus, LeafError> {
        let flag: String = ctx.input("flag")?;
        let on = self
            .script
            .flags
            .lock()
            .get(&flag)
            .copied()
            .unwrap_or(false);
        Ok(if on {
            NodeStatus::Success
        } else {
            NodeStatus::Failure
        })
    }

    fn halt(&mut self, _ctx: &mut LeafCtx<'_>) {
        panic!("a condition is never running, so it is never halted");
    }
}

/// `Copy from="…" to="{key}"`: copies an integer.
struct Copy;

impl Leaf for Copy {
    fn tick(&mut self, ctx: &mut LeafCtx<'_>) -> Result<NodeStatus, LeafError> {
        let v: i64 = ctx.input("from")?;
        ctx.output("to", v)?;
        Ok(NodeStatus::Success)
    }

    fn halt(&mut self, _ctx: &mut LeafCtx<'_>) {}
}

/// The builtins plus the scripted `Act`, `Cond` and `Copy` leaves, and their shared script.
pub fn scripted_library() -> (NodeLibrary, Script) {
    let script = Script::default();
    let mut lib = NodeLibrary::builtins();
    let s = script.clone();
    lib.register(NodeSpec::leaf(
        "Act",
        NodeCategory::Action,
        "A scripted action.",
        vec![
            PortSpec::input("id", PortType::Text, None, "Name in the log."),
            PortSpec::input("script", PortType::Text, Some("S"), "Statuses, one a tick."),
        ],
        move || {
            Box::new(Act {
                script: s.clone(),
                n: 0,
            })
        },
    ))
    .unwrap();
    let s = script.clone();
    lib.register(NodeSpec::leaf(
        "Cond",
        NodeCategory::Condition,
        "A scripted condition.",
        vec![PortSpec::input(
            "flag",
            PortType::Text,
            None,
            "Flag to read.",
        )],
        move || Box::new(Cond { script: s.clone() }),
    ))
    .unwrap();
    lib.register(NodeSpec::leaf(
        "Copy",
        NodeCategory::Action,
        "Copies an integer.",
        vec![
            PortSpec::input("from", PortType::Int, None, "Value."),
            PortSpec::output("to", PortType::Int, "Copy."),
        ],
        || Box::new(Copy),
    ))
    .unwrap();
    (lib, script)
}

/// Wraps `body` (the main tree's root element) into a file with the scripted
/// leaves' model, plus any `extra` `<BehaviorTree>`s and model entries.
pub fn doc(lib: &NodeLibrary, body: &str, extra: &str) -> String {
    format!(
        "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"main\">\n{body}\n</BehaviorTree>\n{extra}\n<TreeNodesModel>\n{}</TreeNodesModel>\n</root>\n",
        lib.model_xml(&["Act", "Cond", "Copy"])
    )
}

/// Loads `text` as `test.xml` and expands tree `main`.
pub fn def_of(lib: &NodeLibrary, text: &str) -> TreeDef {
    let trees = TreeLibrary::from_sources(&[("test.xml".to_string(), text.to_string())], lib)
        .unwrap_or_else(|e| panic!("test tree refused: {e}\n{text}"));
    trees.tree_def("main").unwrap()
}

/// A tree of `body` on a quiet mock rig.
pub fn scripted_tree(body: &str) -> (Tree, Script, TreeDef) {
    scripted_tree_with(body, "")
}

/// A tree of `body` plus `extra` trees and model entries on a quiet mock rig.
pub fn scripted_tree_with(body: &str, extra: &str) -> (Tree, Script, TreeDef) {
    let (lib, script) = scripted_library();
    let def = def_of(&lib, &doc(&lib, body, extra));
    let tree = Tree::new(&def, &lib, MockRig::new().rig()).unwrap();
    (tree, script, def)
}

/// The id of the first node named `name`.
pub fn id_of(def: &TreeDef, name: &str) -> u32 {
    def.nodes()
        .iter()
        .find(|n| n.name == name)
        .unwrap_or_else(|| panic!("no node named {name:?}"))
        .id
}

/// Ticks `tree` `n` times, `dt_s` apart, continuing from its last tick's time.
pub fn tick_n(tree: &mut Tree, n: usize, dt_s: f64) -> Vec<NodeStatus> {
    (0..n)
        .map(|_| {
            let t = (tree.tick_count() + 1) as f64 * dt_s;
            tree.tick(t, dt_s)
        })
        .collect()
}

/// Ticks `tree` every `dt_s` on the mock clock until it finishes, at most
/// `max_s` of mock time; returns the final status and the time.
pub fn run(mock: &MockRig, tree: &mut Tree, dt_s: f64, max_s: f64) -> (NodeStatus, f64) {
    let start = mock.clock.now_s();
    let mut t = start;
    loop {
        t += dt_s;
        mock.clock.advance_to(t).unwrap();
        let s = tree.tick(t, dt_s);
        if s.is_done() {
            return (s, t);
        }
        assert!(
            t - start < max_s,
            "the tree never finished within {max_s} s of mock time; statuses: {:?}",
            tree.statuses()
                .into_iter()
                .filter(|(_, s)| *s == NodeStatus::Running)
                .collect::<Vec<_>>()
        );
    }
}

// ---- Running shipped trees against the mock rig ----

use cablebt_hw::limits::limit_rig;
use cablebt_hw::mock::{ArmCommand, GripperCommand};
use cablebt_hw::{ArmCall, GripperCall, GripperState, GripperStatus, TactileState};
use nalgebra::{Isometry3, Vector3};

/// A TCP pose in B with the tool facing down and T's x along `heading_rad`.
pub fn tool_down_at(x: f64, y: f64, z: f64, heading_rad: f64) -> Isometry3<f64> {
    cablebt_skills::geometry::tool_down_pose(Vector3::new(x, y, z), heading_rad)
}

/// The port literal of a pose.
pub fn pose_literal(p: &Isometry3<f64>) -> String {
    cablebt_skills::PortValue::Pose3(*p).to_text()
}

/// Runs one shipped tree `id` with `ports` through the speed and workspace limits
/// of `mock`.
pub fn shipped(mock: &MockRig, id: &str, ports: &[(&str, &str)]) -> (Tree, TreeDef) {
    let nodes = NodeLibrary::standard();
    let trees = TreeLibrary::builtin(&nodes).unwrap();
    let def = trees
        .instantiate(id, ports)
        .unwrap_or_else(|e| panic!("{e}"));
    let tree = Tree::new(&def, &nodes, limit_rig(mock.rig())).unwrap_or_else(|e| panic!("{e}"));
    (tree, def)
}

/// Puts the arm at `tcp_in_board` and the gripper holding a 4 mm cable at 5 N,
/// then forgets those set-up commands.
pub fn holding_at(mock: &MockRig, tcp_in_board: &Isometry3<f64>) {
    mock.arm
        .teleport(cablebt_core::frames::base_from_board() * tcp_in_board);
    mock.gripper
        .set_part(Some(cablebt_core::spec::cable::DIAMETER_M));
    let rig = mock.rig();
    let op = rig.gripper.grasp(5.0, 0.42).unwrap();
    mock.clock.advance_by(0.5).unwrap();
    assert_eq!(op.poll(), cablebt_hw::OpState::Succeeded);
    mock.arm.take_commands();
    mock.gripper.take_commands();
}

/// What the pad feels from the gripper alone: the held cable at the grip force;
/// a loosened cable still touching lightly (0.2 N) while the fingers are within
/// 0.3 mm of its diameter; nothing beyond.
pub fn pad_from_gripper(g: &GripperState) -> TactileState {
    let touching = g.width_m < cablebt_core::spec::cable::DIAMETER_M + 0.0003;
    TactileState {
        contact: g.status == GripperStatus::Holding || touching,
        normal_force_n: if g.status == GripperStatus::Holding {
            g.force_n
        } else if touching {
            0.2
        } else {
            0.0
        },
        contact_area_m2: if touching { 6e-5 } else { 0.0 },
        markers_tracked: 63,
        ..TactileState::default()
    }
}

/// The measured TCP in B.
pub fn tcp_in_board(arm: &cablebt_hw::ArmState) -> Isometry3<f64> {
    cablebt_skills::geometry::board_from_base() * arm.tcp_in_base
}

/// The arm's accepted calls with runs collapsed.
pub fn arm_calls(mock: &MockRig) -> Vec<ArmCall> {
    let mut out: Vec<ArmCall> = Vec::new();
    for c in mock.arm.commands() {
        if out.last() != Some(&c.command.call()) {
            out.push(c.command.call());
        }
    }
    out
}

/// The gripper's accepted calls with runs collapsed.
pub fn gripper_calls(mock: &MockRig) -> Vec<GripperCall> {
    let mut out: Vec<GripperCall> = Vec::new();
    for c in mock.gripper.commands() {
        if out.last() != Some(&c.command.call()) {
            out.push(c.command.call());
        }
    }
    out
}

/// The streamed targets in B with their times.
pub fn streamed_in_board(mock: &MockRig) -> Vec<(f64, Isometry3<f64>)> {
    let board_from_base = cablebt_skills::geometry::board_from_base();
    mock.arm
        .commands()
        .into_iter()
        .filter_map(|c| match c.command {
            ArmCommand::StreamPose(p) => Some((c.t_s, board_from_base * p)),
            _ => None,
        })
        .collect()
}

/// Asserts no two consecutive streamed targets imply a TCP speed above the
/// spec's limits, and returns the largest linear and angular speeds seen.
pub fn assert_within_speed_limits(mock: &MockRig) -> (f64, f64) {
    let poses = streamed_in_board(mock);
    let (mut lin, mut ang) = (0.0f64, 0.0f64);
    for w in poses.windows(2) {
        let dt = w[1].0 - w[0].0;
        assert!(dt > 0.0, "two targets streamed at the same time {}", w[1].0);
        lin = lin.max((w[1].1.translation.vector - w[0].1.translation.vector).norm() / dt);
        ang = ang.max(w[0].1.rotation.angle_to(&w[1].1.rotation) / dt);
    }
    let spec = cablebt_core::spec::arm::MAX_LINEAR_SPEED_M_PER_S;
    let spec_w = cablebt_core::spec::arm::MAX_ANGULAR_SPEED_RAD_PER_S;
    assert!(
        lin <= spec * (1.0 + 1e-9),
        "linear speed {lin} m/s over the limit"
    );
    assert!(
        ang <= spec_w * (1.0 + 1e-9),
        "angular speed {ang} rad/s over the limit"
    );
    (lin, ang)
}

/// The gripper commands, uncollapsed.
pub fn gripper_commands(mock: &MockRig) -> Vec<GripperCommand> {
    mock.gripper
        .commands()
        .into_iter()
        .map(|c| c.command)
        .collect()
}

/// Whether the trace has an event of the node named `name` reaching `status`.
pub fn reached(
    trace: &[cablebt_skills::TraceEvent],
    def: &TreeDef,
    name: &str,
    status: NodeStatus,
) -> bool {
    let ids: Vec<u32> = def
        .nodes()
        .iter()
        .filter(|n| n.name == name)
        .map(|n| n.id)
        .collect();
    assert!(!ids.is_empty(), "no node named {name:?}");
    trace
        .iter()
        .any(|e| ids.contains(&e.node_id) && e.status == status)
}

/// The trace as `(time, node name, status)`, for assertions on the order of
/// transitions and for failure messages.
pub fn named_trace(
    trace: &[cablebt_skills::TraceEvent],
    def: &TreeDef,
) -> Vec<(f64, String, NodeStatus)> {
    trace
        .iter()
        .map(|e| {
            let name = def
                .nodes()
                .iter()
                .find(|n| n.id == e.node_id)
                .map(|n| n.name.clone())
                .unwrap_or_default();
            (e.time_s, name, e.status)
        })
        .collect()
}

/// How often the node(s) named `name` reached `status` in `trace`.
pub fn count_reached(
    trace: &[cablebt_skills::TraceEvent],
    def: &TreeDef,
    name: &str,
    status: NodeStatus,
) -> usize {
    let ids: Vec<u32> = def
        .nodes()
        .iter()
        .filter(|n| n.name == name)
        .map(|n| n.id)
        .collect();
    assert!(!ids.is_empty(), "no node named {name:?}");
    trace
        .iter()
        .filter(|e| ids.contains(&e.node_id) && e.status == status)
        .count()
}

/// [`run`], calling `hook` with the mock and the time before every tick (a
/// test's hand in the world: a part that slips out, a part that comes back).
pub fn run_hooked(
    mock: &MockRig,
    tree: &mut Tree,
    dt_s: f64,
    max_s: f64,
    mut hook: impl FnMut(&MockRig, f64),
) -> (NodeStatus, f64) {
    let start = mock.clock.now_s();
    let mut t = start;
    loop {
        t += dt_s;
        mock.clock.advance_to(t).unwrap();
        hook(mock, t);
        let s = tree.tick(t, dt_s);
        if s.is_done() {
            return (s, t);
        }
        assert!(
            t - start < max_s,
            "the tree never finished within {max_s} s of mock time"
        );
    }
}

/// The streamed targets (in B) of each activation of a node, in order.
pub type Activations = Vec<Vec<Isometry3<f64>>>;

/// The streamed targets (in B) of each activation of the node(s) named `name`:
/// those streamed from the tick it went Running up to, not including, the tick
/// it finished or was halted (a motion never streams in the tick it ends).
pub fn activations(
    mock: &MockRig,
    trace: &[cablebt_skills::TraceEvent],
    def: &TreeDef,
    name: &str,
) -> Activations {
    let ids: Vec<u32> = def
        .nodes()
        .iter()
        .filter(|n| n.name == name)
        .map(|n| n.id)
        .collect();
    assert!(!ids.is_empty(), "no node named {name:?}");
    let streamed = streamed_in_board(mock);
    let mut out = Vec::new();
    let mut from: Option<f64> = None;
    for e in trace.iter().filter(|e| ids.contains(&e.node_id)) {
        match (e.status, from) {
            (NodeStatus::Running, None) => from = Some(e.time_s),
            (NodeStatus::Running, Some(_)) => {}
            (_, Some(t0)) => {
                out.push(
                    streamed
                        .iter()
                        .filter(|(t, _)| *t >= t0 - 1e-9 && *t < e.time_s - 1e-9)
                        .map(|(_, p)| *p)
                        .collect(),
                );
                from = None;
            }
            (_, None) => {}
        }
    }
    out
}

/// The times the node(s) named `name` reached `status`.
pub fn times_reached(
    trace: &[cablebt_skills::TraceEvent],
    def: &TreeDef,
    name: &str,
    status: NodeStatus,
) -> Vec<f64> {
    let ids: Vec<u32> = def
        .nodes()
        .iter()
        .filter(|n| n.name == name)
        .map(|n| n.id)
        .collect();
    assert!(!ids.is_empty(), "no node named {name:?}");
    trace
        .iter()
        .filter(|e| ids.contains(&e.node_id) && e.status == status)
        .map(|e| e.time_s)
        .collect()
}
