//! The node library: every node type a tree may use, registered by name with its
//! declared ports.

use std::collections::BTreeMap;
use std::sync::Arc;

use crate::NodeCategory;
use crate::leaves::Leaf;
use crate::ports::{PortSpec, PortType};

/// Leaves BehaviorTree.CPP ships itself, which trees use without declaring.
pub(crate) const BTCPP_LEAVES: [&str; 2] = ["AlwaysSuccess", "AlwaysFailure"];

/// Makes a fresh leaf instance for one node of a tree.
pub type LeafFactory = Arc<dyn Fn() -> Box<dyn Leaf> + Send + Sync>;

/// The control and decorator nodes the runtime implements itself.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum Builtin {
    Sequence,
    Fallback,
    ReactiveSequence,
    ReactiveFallback,
    Parallel,
    RetryUntilSuccessful,
    Repeat,
    Timeout,
    Inverter,
    ForceSuccess,
    ForceFailure,
}

/// One registered node type.
#[derive(Clone)]
pub struct NodeSpec {
    /// The name XML uses for it (`CloseUntilGripForce`).
    pub name: String,
    /// Control, decorator, action or condition.
    pub category: NodeCategory,
    /// What it does, for ListSkills and the README.
    pub description: String,
    /// The ports it declares.
    pub ports: Vec<PortSpec>,
    pub(crate) builtin: Option<Builtin>,
    pub(crate) factory: Option<LeafFactory>,
}

impl std::fmt::Debug for NodeSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NodeSpec")
            .field("name", &self.name)
            .field("category", &self.category)
            .field("ports", &self.ports)
            .finish_non_exhaustive()
    }
}

impl NodeSpec {
    /// A leaf node type (an action or a condition) made by `factory`.
    pub fn leaf(
        name: &str,
        category: NodeCategory,
        description: &str,
        ports: Vec<PortSpec>,
        factory: impl Fn() -> Box<dyn Leaf> + Send + Sync + 'static,
    ) -> Self {
        Self {
            name: name.to_string(),
            category,
            description: description.to_string(),
            ports,
            builtin: None,
            factory: Some(Arc::new(factory)),
        }
    }

    fn builtin(
        name: &str,
        category: NodeCategory,
        builtin: Builtin,
        description: &str,
        ports: Vec<PortSpec>,
    ) -> Self {
        Self {
            name: name.to_string(),
            category,
            description: description.to_string(),
            ports,
            builtin: Some(builtin),
            factory: None,
        }
    }

    /// Whether the runtime implements it (a control or decorator node that every
    /// BehaviorTree.CPP tree may use without declaring it in `<TreeNodesModel>`).
    pub fn is_builtin(&self) -> bool {
        self.builtin.is_some()
    }

    /// Whether a tree file must declare it in its `<TreeNodesModel>`: every
    /// node except the builtins and BehaviorTree.CPP's own `AlwaysSuccess` and
    /// `AlwaysFailure` (which Groot2 knows).
    pub fn needs_model(&self) -> bool {
        !self.is_builtin() && !BTCPP_LEAVES.contains(&self.name.as_str())
    }

    /// The declared port `name`.
    pub fn port(&self, name: &str) -> Option<&PortSpec> {
        self.ports.iter().find(|p| p.name == name)
    }

    /// The node type as ListSkills reports it.
    pub fn info(&self) -> SkillInfo {
        SkillInfo {
            name: self.name.clone(),
            category: self.category,
            description: self.description.clone(),
            ports: self.ports.iter().map(PortInfo::from).collect(),
        }
    }
}

/// A port as ListSkills reports it.
#[derive(Debug, Clone, PartialEq)]
pub struct PortInfo {
    /// Its name.
    pub name: String,
    /// `input`, `output` or `inout`.
    pub direction: String,
    /// The `<TreeNodesModel>` type name (`double`, `Pose3`, ...).
    pub type_name: String,
    /// The default literal, if the port has one.
    pub default: Option<String>,
    /// What it means, with units.
    pub description: String,
}

impl From<&PortSpec> for PortInfo {
    fn from(p: &PortSpec) -> Self {
        Self {
            name: p.name.clone(),
            direction: p.direction.name().to_string(),
            type_name: p.port_type.name().to_string(),
            default: p.default.clone(),
            description: p.description.clone(),
        }
    }
}

/// A node type or a primitive subtree as ListSkills reports it.
#[derive(Debug, Clone, PartialEq)]
pub struct SkillInfo {
    /// The type name or subtree ID.
    pub name: String,
    /// Its category ([`NodeCategory::SubTree`] for primitives).
    pub category: NodeCategory,
    /// What it does.
    pub description: String,
    /// Its ports.
    pub ports: Vec<PortInfo>,
}

/// A node type that could not be registered.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum RegisterError {
    /// The name is a builtin control or decorator node (or the spec is not a leaf).
    #[error("{0:?} is a builtin node type and cannot be replaced by a leaf")]
    Builtin(String),
}

/// Every node type a tree may use.
#[derive(Clone, Debug)]
pub struct NodeLibrary {
    specs: BTreeMap<String, NodeSpec>,
}

impl NodeLibrary {
    /// Only the control and decorator nodes (for tests that register their own
    /// leaves).
    pub fn builtins() -> Self {
        use Builtin as B;
        use NodeCategory::{Control, Decorator};
        let int = |name: &str, default: Option<&str>, d: &str| {
            PortSpec::input(name, PortType::Int, default, d)
        };
        let specs = [
            NodeSpec::builtin(
                "Sequence",
                Control,
                B::Sequence,
                "Ticks its children in order; fails at the first failure, succeeds when all have. Resumes the running child.",
                vec![],
            ),
            NodeSpec::builtin(
                "Fallback",
                Control,
                B::Fallback,
                "Ticks its children in order; succeeds at the first success, fails when all have failed. Resumes the running child.",
                vec![],
            ),
            NodeSpec::builtin(
                "ReactiveSequence",
                Control,
                B::ReactiveSequence,
                "Re-ticks every child from the first each tick; a child that fails halts the running one. Running work is resumed, not restarted.",
                vec![],
            ),
            NodeSpec::builtin(
                "ReactiveFallback",
                Control,
                B::ReactiveFallback,
                "Re-ticks every child from the first each tick; a child that succeeds halts the running one.",
                vec![],
            ),
            NodeSpec::builtin(
                "Parallel",
                Control,
                B::Parallel,
                "Ticks every unfinished child each tick; succeeds when success_count have succeeded, fails when failure_count have failed, halting the rest.",
                vec![
                    int(
                        "success_count",
                        Some("-1"),
                        "Successes needed; -1 means all children.",
                    ),
                    int(
                        "failure_count",
                        Some("1"),
                        "Failures that fail the node; -1 means all children.",
                    ),
                ],
            ),
            NodeSpec::builtin(
                "RetryUntilSuccessful",
                Decorator,
                B::RetryUntilSuccessful,
                "Runs its child again after a failure, up to num_attempts attempts; the next attempt starts on the next tick.",
                vec![int(
                    "num_attempts",
                    None,
                    "Attempts in all; -1 means without limit.",
                )],
            ),
            NodeSpec::builtin(
                "Repeat",
                Decorator,
                B::Repeat,
                "Runs its child num_cycles times while it succeeds; the next cycle starts on the next tick.",
                vec![int(
                    "num_cycles",
                    None,
                    "Cycles in all; -1 means without limit.",
                )],
            ),
            NodeSpec::builtin(
                "Timeout",
                Decorator,
                B::Timeout,
                "Fails and halts its child if it is still running msec milliseconds of rig time after it started.",
                vec![int(
                    "msec",
                    None,
                    "Time limit, ms (BehaviorTree.CPP's unit for this port).",
                )],
            ),
            NodeSpec::builtin(
                "Inverter",
                Decorator,
                B::Inverter,
                "Turns Success into Failure and back; Running passes through.",
                vec![],
            ),
            NodeSpec::builtin(
                "ForceSuccess",
                Decorator,
                B::ForceSuccess,
                "Succeeds whenever its child finishes.",
                vec![],
            ),
            NodeSpec::builtin(
                "ForceFailure",
                Decorator,
                B::ForceFailure,
                "Fails whenever its child finishes.",
                vec![],
            ),
        ];
        Self {
            specs: specs.into_iter().map(|s| (s.name.clone(), s)).collect(),
        }
    }

    /// The builtins and every cablebt leaf (arm, gripper, tactile, planning).
    pub fn standard() -> Self {
        let mut lib = Self::builtins();
        crate::leaves::arm::register(&mut lib);
        crate::leaves::slide::register(&mut lib);
        crate::leaves::gripper::register(&mut lib);
        crate::leaves::tactile::register(&mut lib);
        crate::leaves::plan::register(&mut lib);
        crate::leaves::pivot::register(&mut lib);
        crate::leaves::slot::register(&mut lib);
        crate::leaves::insert::register(&mut lib);
        crate::leaves::baseline::register(&mut lib);
        lib
    }

    /// Adds a leaf type, replacing one of the same name. Builtins cannot be
    /// replaced; the call is refused with the name.
    pub fn register(&mut self, spec: NodeSpec) -> Result<(), String> {
        if self.specs.get(&spec.name).is_some_and(NodeSpec::is_builtin) || spec.factory.is_none() {
            return Err(spec.name);
        }
        self.specs.insert(spec.name.clone(), spec);
        Ok(())
    }

    pub(crate) fn add(&mut self, spec: NodeSpec) {
        self.specs.insert(spec.name.clone(), spec);
    }

    /// The node type `name`.
    pub fn get(&self, name: &str) -> Option<&NodeSpec> {
        self.specs.get(name)
    }

    /// `<TreeNodesModel>` entries for the named node types (unknown names are
    /// skipped), ready to paste into a tree file.
    pub fn model_xml(&self, names: &[&str]) -> String {
        let mut out = String::new();
        for name in names {
            if let Some(spec) = self.get(name) {
                crate::xml::write_model_entry(
                    &mut out,
                    spec.category,
                    &spec.name,
                    &spec.description,
                    &spec.ports,
                );
            }
        }
        out
    }

    /// Every node type, by name.
    pub fn specs(&self) -> impl Iterator<Item = &NodeSpec> {
        self.specs.values()
    }

    /// Every node type as ListSkills reports it (controls and decorators first,
    /// then the leaves, each group by name).
    pub fn skills(&self) -> Vec<SkillInfo> {
        let mut out: Vec<SkillInfo> = self.specs.values().map(NodeSpec::info).collect();
        out.sort_by_key(|s| (s.category.is_leaf(), s.name.clone()));
        out
    }
}
