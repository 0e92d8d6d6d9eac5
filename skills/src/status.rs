//! Node status, identity, categories and the tick trace.

use serde::{Deserialize, Serialize};

/// Where a node stands, as BehaviorTree.CPP names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum NodeStatus {
    /// Not started, or halted.
    Idle,
    /// Started and not finished.
    Running,
    /// Finished as asked.
    Success,
    /// Finished without success.
    Failure,
}

impl NodeStatus {
    /// Whether the node has finished (Success or Failure).
    pub fn is_done(self) -> bool {
        matches!(self, NodeStatus::Success | NodeStatus::Failure)
    }

    /// The upper-case name BehaviorTree.CPP and Groot2 use (`RUNNING`, ...).
    pub fn name(self) -> &'static str {
        match self {
            NodeStatus::Idle => "IDLE",
            NodeStatus::Running => "RUNNING",
            NodeStatus::Success => "SUCCESS",
            NodeStatus::Failure => "FAILURE",
        }
    }
}

impl std::fmt::Display for NodeStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A node's identity within one [`crate::TreeDef`]: its index in pre-order, root 0.
pub type NodeId = u32;

/// What kind of node, as the `<TreeNodesModel>` groups them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum NodeCategory {
    /// Has one or more children and decides which to tick.
    Control,
    /// Has exactly one child and changes its result or its timing.
    Decorator,
    /// A leaf that acts (moves the arm, the gripper, writes the blackboard).
    Action,
    /// A leaf that only reads and answers Success or Failure.
    Condition,
    /// A reference to another `<BehaviorTree>`, with its own port scope.
    SubTree,
}

impl NodeCategory {
    /// The element name in BehaviorTree.CPP's XML (`Action`, `Control`, ...).
    pub fn name(self) -> &'static str {
        match self {
            NodeCategory::Control => "Control",
            NodeCategory::Decorator => "Decorator",
            NodeCategory::Action => "Action",
            NodeCategory::Condition => "Condition",
            NodeCategory::SubTree => "SubTree",
        }
    }

    /// The category named by a `<TreeNodesModel>` element, if it is one.
    pub fn from_name(name: &str) -> Option<Self> {
        Some(match name {
            "Control" => NodeCategory::Control,
            "Decorator" => NodeCategory::Decorator,
            "Action" => NodeCategory::Action,
            "Condition" => NodeCategory::Condition,
            "SubTree" => NodeCategory::SubTree,
            _ => return None,
        })
    }

    /// Whether nodes of this category are leaves (no children in XML).
    pub fn is_leaf(self) -> bool {
        matches!(self, NodeCategory::Action | NodeCategory::Condition)
    }
}

/// One status transition of one node, for the server's stream, the inspection
/// tool and recordings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TraceEvent {
    /// The tick it happened in (the first tick is 1; a halt outside a tick carries
    /// the number of the last tick).
    pub tick: u64,
    /// The rig time passed to that tick (or to the halt), s.
    pub time_s: f64,
    /// The node.
    pub node_id: NodeId,
    /// Its status before.
    pub previous: NodeStatus,
    /// Its status after.
    pub status: NodeStatus,
    /// Why, where the node said (a failure reason, "halted", a timeout).
    pub detail: Option<String>,
}
