//! A tree definition: the expanded node graph of one tree, with every node's
//! identity, and its export to XML, Graphviz DOT and indented text.

use std::collections::{BTreeMap, BTreeSet};

use crate::ports::PortSpec;
use crate::trees::SubtreeModel;
use crate::xml::{escape, write_model_entry};
use crate::{NodeCategory, NodeId};

/// Which route entry a subtree node runs (set on the subtree node of each
/// route entry of an assembled task).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PrimitiveInfo {
    /// Index in the task's route.
    pub route_index: usize,
    /// The fixture's id in the task.
    pub fixture_id: String,
    /// `follow`, `pivot`, `slot` or `insert`.
    pub primitive: String,
}

/// One node of a definition, as the server and the inspection tool see it.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeInfo {
    /// Its id (pre-order index, root 0).
    pub id: NodeId,
    /// Its parent, `None` for the root.
    pub parent: Option<NodeId>,
    /// Its children in order.
    pub children: Vec<NodeId>,
    /// The instance's `name` attribute, or its type.
    pub name: String,
    /// The registered type (`Sequence`, `CloseUntilGripForce`) or the subtree ID.
    pub kind: String,
    /// Its category.
    pub category: NodeCategory,
    /// Ports as written: name and value or `{key}` (defaults not included).
    pub ports: Vec<(String, String)>,
    /// Set on the subtree node of each route entry.
    pub primitive: Option<PrimitiveInfo>,
}

#[derive(Debug, Clone)]
pub(crate) struct DefNode {
    pub info: NodeInfo,
    pub name_attr: Option<String>,
    pub autoremap: bool,
    pub file: String,
    pub line: u32,
}

/// The expanded tree: every node with its id, ready to export or to run.
#[derive(Debug, Clone)]
pub struct TreeDef {
    pub(crate) main_id: String,
    pub(crate) nodes: Vec<DefNode>,
    pub(crate) leaf_models: BTreeMap<String, (NodeCategory, String, Vec<PortSpec>)>,
    pub(crate) subtree_models: BTreeMap<String, SubtreeModel>,
}

impl TreeDef {
    /// Every node, in id order.
    pub fn nodes(&self) -> Vec<NodeInfo> {
        self.nodes.iter().map(|n| n.info.clone()).collect()
    }

    /// The node `id`.
    pub fn node(&self, id: NodeId) -> Option<&NodeInfo> {
        self.nodes.get(id as usize).map(|n| &n.info)
    }

    /// How many nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether it has no nodes (never true for a loaded tree).
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The ID of the main `<BehaviorTree>`.
    pub fn main_id(&self) -> &str {
        &self.main_id
    }

    /// Where node `id` was written: file and line.
    pub fn source_of(&self, id: NodeId) -> Option<(&str, u32)> {
        self.nodes
            .get(id as usize)
            .map(|n| (n.file.as_str(), n.line))
    }

    /// The tree as BehaviorTree.CPP v4 XML: the main tree, one `<BehaviorTree>`
    /// per subtree used, and a `<TreeNodesModel>` for every custom node and
    /// subtree, so Groot2 opens it and [`crate::TreeLibrary`] loads it back.
    pub fn to_xml(&self) -> String {
        let mut out = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
        out.push_str(&format!(
            "<root BTCPP_format=\"4\" main_tree_to_execute=\"{}\">\n",
            escape(&self.main_id)
        ));
        let mut pending: Vec<(String, NodeId)> = Vec::new();
        let mut emitted: BTreeSet<String> = BTreeSet::new();
        if !self.nodes.is_empty() {
            self.write_tree(&mut out, &self.main_id, 0, &mut pending);
        }
        emitted.insert(self.main_id.clone());
        while let Some((id, body)) = pending.pop() {
            if emitted.insert(id.clone()) {
                self.write_tree(&mut out, &id, body, &mut pending);
            }
        }
        out.push_str("  <TreeNodesModel>\n");
        for (id, (category, description, ports)) in &self.leaf_models {
            write_model_entry(&mut out, *category, id, description, ports);
        }
        for (id, model) in &self.subtree_models {
            write_model_entry(
                &mut out,
                NodeCategory::SubTree,
                id,
                &model.description,
                &model.ports,
            );
        }
        out.push_str("  </TreeNodesModel>\n</root>\n");
        out
    }

    fn write_tree(
        &self,
        out: &mut String,
        id: &str,
        root: NodeId,
        pending: &mut Vec<(String, NodeId)>,
    ) {
        out.push_str(&format!("  <BehaviorTree ID=\"{}\">\n", escape(id)));
        self.write_node(out, root, 2, pending);
        out.push_str("  </BehaviorTree>\n");
    }

    fn write_node(
        &self,
        out: &mut String,
        id: NodeId,
        depth: usize,
        pending: &mut Vec<(String, NodeId)>,
    ) {
        let n = &self.nodes[id as usize];
        let indent = "  ".repeat(depth);
        let mut attrs = String::new();
        let tag = if n.info.category == NodeCategory::SubTree {
            attrs.push_str(&format!(" ID=\"{}\"", escape(&n.info.kind)));
            if let Some(&body) = n.info.children.first() {
                pending.insert(0, (n.info.kind.clone(), body));
            }
            "SubTree".to_string()
        } else {
            n.info.kind.clone()
        };
        if let Some(name) = &n.name_attr {
            attrs.push_str(&format!(" name=\"{}\"", escape(name)));
        }
        for (k, v) in &n.info.ports {
            attrs.push_str(&format!(" {}=\"{}\"", k, escape(v)));
        }
        if n.autoremap {
            attrs.push_str(" _autoremap=\"true\"");
        }
        if n.info.category == NodeCategory::SubTree || n.info.children.is_empty() {
            out.push_str(&format!("{indent}<{tag}{attrs}/>\n"));
        } else {
            out.push_str(&format!("{indent}<{tag}{attrs}>\n"));
            for &c in &n.info.children {
                self.write_node(out, c, depth + 1, pending);
            }
            out.push_str(&format!("{indent}</{tag}>\n"));
        }
    }

    /// The tree as a Graphviz digraph: one node per tree node, labelled with id,
    /// name and type; subtree nodes as folders, conditions as ellipses.
    pub fn to_dot(&self) -> String {
        let mut out = format!(
            "digraph \"{}\" {{\n  rankdir=TB;\n  node [fontname=\"Helvetica\", fontsize=10];\n",
            dot_escape(&self.main_id)
        );
        for n in &self.nodes {
            let i = &n.info;
            let shape = match i.category {
                NodeCategory::Control => "box, style=rounded",
                NodeCategory::Decorator => "hexagon",
                NodeCategory::Action => "box",
                NodeCategory::Condition => "ellipse",
                NodeCategory::SubTree => "folder",
            };
            let label = if i.name == i.kind {
                format!("{}: {}", i.id, i.kind)
            } else {
                format!("{}: {}\\n({})", i.id, dot_escape(&i.name), i.kind)
            };
            out.push_str(&format!(
                "  n{} [label=\"{}\", shape={shape}];\n",
                i.id, label
            ));
        }
        for n in &self.nodes {
            for c in &n.info.children {
                out.push_str(&format!("  n{} -> n{};\n", n.info.id, c));
            }
        }
        out.push_str("}\n");
        out
    }

    /// The tree as indented text, one node a line: id, type, name, ports.
    pub fn to_text(&self) -> String {
        let mut out = String::new();
        if !self.nodes.is_empty() {
            self.text_node(&mut out, 0, 0);
        }
        out
    }

    fn text_node(&self, out: &mut String, id: NodeId, depth: usize) {
        let i = &self.nodes[id as usize].info;
        out.push_str(&format!("{}[{}] {}", "  ".repeat(depth), i.id, i.kind));
        if i.name != i.kind {
            out.push_str(&format!(" \"{}\"", i.name));
        }
        for (k, v) in &i.ports {
            out.push_str(&format!(" {k}={v}"));
        }
        out.push('\n');
        for &c in &i.children {
            self.text_node(out, c, depth + 1);
        }
    }
}

fn dot_escape(s: &str) -> String {
    s.replace('\\', "\\\\").replace('"', "\\\"")
}
