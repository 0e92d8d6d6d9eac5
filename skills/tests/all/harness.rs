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
