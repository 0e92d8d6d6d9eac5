//! The tree library: every `<BehaviorTree>` loaded from files, checked against
//! the node library, and expanded into [`TreeDef`]s.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use crate::def::{DefNode, TreeDef};
use crate::error::{AssemblyError, LoadError, LoadErrorKind as K};
use crate::library::{NodeLibrary, SkillInfo};
use crate::params::{ASSEMBLY_PORTS, ParamSet, ParamsError, TreeParams, value_text};
use crate::ports::{PortDirection, PortRef, PortSpec, PortValue, parse_port_ref};
use crate::xml::{ModelEntry, TreeTemplate, XNode, parse_file};
use crate::{NodeCategory, NodeId, NodeInfo};

/// The four primitives, by subtree ID, as the paper names them.
pub const PRIMITIVES: [&str; 4] = ["follow", "pivot", "slot", "insert"];

/// The shipped tree files, embedded so a binary works from any directory. The
/// test `builtin_list_matches_trees_dir` keeps this list equal to `trees/`.
pub(crate) const BUILTIN_TREES: &[(&str, &str)] = &[
    ("trees/follow.xml", include_str!("../../trees/follow.xml")),
    ("trees/pivot.xml", include_str!("../../trees/pivot.xml")),
    ("trees/slot.xml", include_str!("../../trees/slot.xml")),
    ("trees/insert.xml", include_str!("../../trees/insert.xml")),
    (
        "trees/retension.xml",
        include_str!("../../trees/retension.xml"),
    ),
];

/// The open-loop baseline's trees (`trees/baseline/`), the same subtree IDs and
/// interface ports as the tactile ones. The test
/// `builtin_baseline_list_matches_its_dir` keeps this list equal to the folder.
pub(crate) const BUILTIN_BASELINE_TREES: &[(&str, &str)] = &[
    (
        "trees/baseline/follow.xml",
        include_str!("../../trees/baseline/follow.xml"),
    ),
    (
        "trees/baseline/pivot.xml",
        include_str!("../../trees/baseline/pivot.xml"),
    ),
    (
        "trees/baseline/slot.xml",
        include_str!("../../trees/baseline/slot.xml"),
    ),
    (
        "trees/baseline/insert.xml",
        include_str!("../../trees/baseline/insert.xml"),
    ),
];

/// A subtree's declared interface (from a `<TreeNodesModel>` `<SubTree>` entry).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct SubtreeModel {
    pub ports: Vec<PortSpec>,
    pub description: String,
}

/// Every loaded tree, checked.
#[derive(Debug, Clone)]
pub struct TreeLibrary {
    nodes: NodeLibrary,
    sources: Vec<(String, String)>,
    trees: BTreeMap<String, TreeTemplate>,
    subtree_models: BTreeMap<String, SubtreeModel>,
    /// Checked parameter values by subtree ID: (port, text), from the file.
    params: BTreeMap<String, Vec<(String, String)>>,
    /// The parameter file the values came from (empty: none).
    params_file: String,
}

impl TreeLibrary {
    /// The shipped trees (`trees/*.xml`, embedded at build time).
    pub fn builtin(nodes: &NodeLibrary) -> Result<Self, LoadError> {
        let sources = BUILTIN_TREES
            .iter()
            .map(|(f, t)| (f.to_string(), t.to_string()))
            .collect::<Vec<_>>();
        Self::from_sources(&sources, nodes)
    }

    /// The open-loop baseline's trees (`trees/baseline/*.xml`, embedded at build
    /// time): the same primitive IDs and interface ports, no tactile condition.
    pub fn builtin_baseline(nodes: &NodeLibrary) -> Result<Self, LoadError> {
        let sources = BUILTIN_BASELINE_TREES
            .iter()
            .map(|(f, t)| (f.to_string(), t.to_string()))
            .collect::<Vec<_>>();
        Self::from_sources(&sources, nodes)
    }

    /// Every `*.xml` file in `dir` (not recursive), in name order.
    pub fn load_dir(dir: &Path, nodes: &NodeLibrary) -> Result<Self, LoadError> {
        let shown = dir.display().to_string();
        let io = |e: std::io::Error| LoadError::new(&shown, 0, "", K::Io, e.to_string());
        let mut paths = Vec::new();
        for entry in std::fs::read_dir(dir).map_err(io)? {
            let path = entry.map_err(io)?.path();
            if path.extension().is_some_and(|e| e == "xml") && path.is_file() {
                paths.push(path);
            }
        }
        paths.sort();
        let mut sources = Vec::new();
        for path in paths {
            let name = path.display().to_string();
            let text = std::fs::read_to_string(&path)
                .map_err(|e| LoadError::new(&name, 0, "", K::Io, e.to_string()))?;
            sources.push((name, text));
        }
        Self::from_sources(&sources, nodes)
    }

    /// Trees from `(file name, text)` pairs; the names appear in errors.
    pub fn from_sources(
        sources: &[(String, String)],
        nodes: &NodeLibrary,
    ) -> Result<Self, LoadError> {
        let mut lib = TreeLibrary {
            nodes: nodes.clone(),
            sources: Vec::new(),
            trees: BTreeMap::new(),
            subtree_models: BTreeMap::new(),
            params: BTreeMap::new(),
            params_file: String::new(),
        };
        let mut parsed = Vec::new();
        for (file, text) in sources {
            parsed.push(parse_file(file, text)?);
            lib.sources.push((file.clone(), text.clone()));
        }
        for file in &parsed {
            for tree in &file.trees {
                if let Some(first) = lib.trees.get(&tree.id) {
                    return Err(LoadError::new(
                        &tree.file,
                        tree.line,
                        "BehaviorTree",
                        K::DuplicateTree,
                        format!(
                            "ID {:?} is already used at {}:{}",
                            tree.id, first.file, first.line
                        ),
                    ));
                }
                lib.trees.insert(tree.id.clone(), tree.clone());
            }
        }
        let mut declared: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for file in &parsed {
            let set = declared.entry(file.file.clone()).or_default();
            for model in &file.models {
                lib.check_model(&file.file, model)?;
                set.insert(model.id.clone());
            }
        }
        for tree in lib.trees.values() {
            let empty = BTreeSet::new();
            let declared = declared.get(&tree.file).unwrap_or(&empty);
            lib.check_node(&tree.file, &tree.root, declared)?;
        }
        for tree in lib.trees.values() {
            let mut stack = vec![tree.id.clone()];
            lib.check_recursion(&tree.file, &tree.root, &mut stack)?;
        }
        Ok(lib)
    }

    /// This library with one more file (an assembled task, a user's tree).
    pub fn with_source(&self, file: &str, text: &str) -> Result<Self, LoadError> {
        let mut sources = self.sources.clone();
        sources.push((file.to_string(), text.to_string()));
        let mut lib = Self::from_sources(&sources, &self.nodes)?;
        lib.params = self.params.clone();
        lib.params_file = self.params_file.clone();
        Ok(lib)
    }

    /// This library with the parameters of `set` from `params`: each section
    /// must name a loaded subtree, each key an input port its
    /// `<TreeNodesModel><SubTree>` entry declares (not one the assembly sets
    /// from the task), each value of the port's type. The assembly then passes
    /// the values as the SubTree instances' attributes. Replaces any earlier set.
    pub fn with_params(&self, params: &TreeParams, set: ParamSet) -> Result<Self, ParamsError> {
        let mut resolved = BTreeMap::new();
        for id in params.section_ids(set) {
            let section_key = format!("params.{}{id}", set.prefix());
            let Some(model) = self.subtree_models.get(id) else {
                let known: Vec<&str> = self.subtree_models.keys().map(String::as_str).collect();
                return Err(params.error(
                    section_key,
                    format!(
                        "no loaded subtree has this ID (subtrees: {})",
                        known.join(", ")
                    ),
                ));
            };
            let mut values = Vec::new();
            for (key, value) in params.section(set, id).into_iter().flatten() {
                let full = format!("{section_key}.{key}");
                let Some(port) = model.ports.iter().find(|p| &p.name == key) else {
                    let known: Vec<&str> = model
                        .ports
                        .iter()
                        .filter(|p| {
                            p.direction != PortDirection::Output
                                && !ASSEMBLY_PORTS.contains(&p.name.as_str())
                        })
                        .map(|p| p.name.as_str())
                        .collect();
                    return Err(params.error(
                        full,
                        format!(
                            "subtree {id:?} declares no such port (its parameters: {})",
                            known.join(", ")
                        ),
                    ));
                };
                if ASSEMBLY_PORTS.contains(&key.as_str()) {
                    return Err(params.error(
                        full,
                        "is set by the assembly from the task, not by the parameter file".into(),
                    ));
                }
                if port.direction == PortDirection::Output {
                    return Err(params.error(
                        full,
                        "is an output port of the subtree; only inputs take parameters".into(),
                    ));
                }
                let text = value_text(port.port_type, value).map_err(|m| params.error(full, m))?;
                values.push((key.clone(), text));
            }
            resolved.insert(id.to_string(), values);
        }
        let mut lib = self.clone();
        lib.params = resolved;
        lib.params_file = params.file().to_string();
        Ok(lib)
    }

    /// The parameter values subtree `id` is given, as (port, text).
    pub fn subtree_params(&self, id: &str) -> &[(String, String)] {
        self.params.get(id).map(Vec::as_slice).unwrap_or(&[])
    }

    /// The parameter file the values came from (empty: none).
    pub fn params_file(&self) -> &str {
        &self.params_file
    }

    fn check_model(&mut self, file: &str, model: &ModelEntry) -> Result<(), LoadError> {
        let err = |msg: String| LoadError::new(file, model.line, &model.tag, K::Model, msg);
        if model.category == NodeCategory::SubTree {
            if !self.trees.contains_key(&model.id) {
                return Err(err(format!(
                    "declares SubTree {:?} but no <BehaviorTree ID=\"{}\"> is loaded",
                    model.id, model.id
                )));
            }
            let entry = SubtreeModel {
                ports: model.ports.clone(),
                description: model.description.clone(),
            };
            if let Some(existing) = self.subtree_models.get(&model.id) {
                if existing.ports != entry.ports {
                    return Err(err(format!(
                        "declares SubTree {:?} with ports that differ from another file's model",
                        model.id
                    )));
                }
            } else {
                self.subtree_models.insert(model.id.clone(), entry);
            }
            return Ok(());
        }
        let Some(spec) = self.nodes.get(&model.id) else {
            return Err(err(format!(
                "declares node type {:?}, which the node library does not have",
                model.id
            )));
        };
        if !spec.needs_model() {
            return Err(err(format!(
                "{:?} is a builtin node; builtins are not declared in <TreeNodesModel>",
                model.id
            )));
        }
        if spec.category != model.category {
            return Err(err(format!(
                "declares {:?} as {}, but it is registered as {}",
                model.id,
                model.category.name(),
                spec.category.name()
            )));
        }
        for p in &model.ports {
            let Some(registered) = spec.port(&p.name) else {
                return Err(err(format!(
                    "declares port {:?} of {:?}, which the node does not have",
                    p.name, model.id
                )));
            };
            if registered.direction != p.direction
                || registered.port_type != p.port_type
                || registered.default != p.default
            {
                return Err(err(format!(
                    "port {:?} of {:?} is declared as {} {} default {:?}, but registered as {} {} default {:?}",
                    p.name,
                    model.id,
                    p.direction.name(),
                    p.port_type.name(),
                    p.default,
                    registered.direction.name(),
                    registered.port_type.name(),
                    registered.default
                )));
            }
        }
        for registered in &spec.ports {
            if !model.ports.iter().any(|p| p.name == registered.name) {
                return Err(err(format!(
                    "the model of {:?} leaves out its port {:?}",
                    model.id, registered.name
                )));
            }
        }
        Ok(())
    }

    fn check_node(
        &self,
        file: &str,
        x: &XNode,
        declared: &BTreeSet<String>,
    ) -> Result<(), LoadError> {
        let err = |kind: K, msg: String| LoadError::new(file, x.line, &x.tag, kind, msg);
        if x.is_subtree {
            if !x.children.is_empty() {
                return Err(err(
                    K::ChildCount,
                    "a <SubTree> reference has no children".into(),
                ));
            }
            if !self.trees.contains_key(&x.kind) {
                return Err(err(
                    K::UnknownSubTree,
                    format!("no <BehaviorTree ID=\"{}\"> is loaded", x.kind),
                ));
            }
            let ports = self
                .subtree_models
                .get(&x.kind)
                .map(|m| m.ports.as_slice())
                .unwrap_or(&[]);
            return check_ports(x, ports, x.autoremap).map_err(|(k, m)| err(k, m));
        }
        let Some(spec) = self.nodes.get(&x.kind) else {
            return Err(err(
                K::UnknownNode,
                format!("unknown node type {:?}", x.kind),
            ));
        };
        if x.tag != x.kind && x.tag != spec.category.name() {
            return Err(err(
                K::Format,
                format!(
                    "{:?} is a {} node, written as <{}>",
                    x.kind,
                    spec.category.name(),
                    x.tag
                ),
            ));
        }
        if spec.needs_model() && !declared.contains(&x.kind) {
            return Err(err(
                K::Model,
                format!(
                    "custom node {:?} is used but not declared in this file's <TreeNodesModel>",
                    x.kind
                ),
            ));
        }
        let n = x.children.len();
        match spec.category {
            NodeCategory::Control if n == 0 => {
                return Err(err(
                    K::ChildCount,
                    format!("{} needs at least one child", x.kind),
                ));
            }
            NodeCategory::Decorator if n != 1 => {
                return Err(err(
                    K::ChildCount,
                    format!(
                        "{} is a decorator and needs exactly one child, has {n}",
                        x.kind
                    ),
                ));
            }
            NodeCategory::Action | NodeCategory::Condition if n != 0 => {
                return Err(err(
                    K::ChildCount,
                    format!("{} is a leaf and has no children", x.kind),
                ));
            }
            _ => {}
        }
        check_ports(x, &spec.ports, false).map_err(|(k, m)| err(k, m))?;
        for child in &x.children {
            self.check_node(file, child, declared)?;
        }
        Ok(())
    }

    fn check_recursion(
        &self,
        file: &str,
        x: &XNode,
        stack: &mut Vec<String>,
    ) -> Result<(), LoadError> {
        if x.is_subtree {
            if stack.contains(&x.kind) {
                return Err(LoadError::new(
                    file,
                    x.line,
                    &x.tag,
                    K::RecursiveSubTree,
                    format!(
                        "includes {:?} inside itself ({} -> {})",
                        x.kind,
                        stack.join(" -> "),
                        x.kind
                    ),
                ));
            }
            if let Some(tree) = self.trees.get(&x.kind) {
                stack.push(x.kind.clone());
                self.check_recursion(&tree.file, &tree.root, stack)?;
                stack.pop();
            }
            return Ok(());
        }
        for child in &x.children {
            self.check_recursion(file, child, stack)?;
        }
        Ok(())
    }

    /// The node library the trees were checked against.
    pub fn nodes(&self) -> &NodeLibrary {
        &self.nodes
    }

    /// Every loaded tree ID.
    pub fn tree_ids(&self) -> Vec<String> {
        self.trees.keys().cloned().collect()
    }

    /// The files loaded, in load order, with their text.
    pub fn sources(&self) -> &[(String, String)] {
        &self.sources
    }

    /// The primitives (subtrees named in [`PRIMITIVES`]) as ListSkills reports them.
    pub fn primitives(&self) -> Vec<SkillInfo> {
        PRIMITIVES
            .iter()
            .filter(|id| self.trees.contains_key(**id))
            .map(|id| self.subtree_info(id))
            .collect()
    }

    fn subtree_info(&self, id: &str) -> SkillInfo {
        let model = self.subtree_models.get(id);
        SkillInfo {
            name: id.to_string(),
            category: NodeCategory::SubTree,
            description: model.map(|m| m.description.clone()).unwrap_or_default(),
            ports: model
                .map(|m| m.ports.iter().map(Into::into).collect())
                .unwrap_or_default(),
        }
    }

    /// The declared ports of subtree `id`.
    pub fn subtree_ports(&self, id: &str) -> Option<&[PortSpec]> {
        self.subtree_models.get(id).map(|m| m.ports.as_slice())
    }

    /// Expands the loaded tree `id` into a definition (its root node is the tree's
    /// root; every `<SubTree>` carries its expanded body as its one child).
    pub fn tree_def(&self, id: &str) -> Result<TreeDef, AssemblyError> {
        let tree = self
            .trees
            .get(id)
            .ok_or_else(|| AssemblyError::MissingTree(id.to_string()))?;
        let mut def = TreeDef {
            main_id: id.to_string(),
            nodes: Vec::new(),
            leaf_models: BTreeMap::new(),
            subtree_models: BTreeMap::new(),
        };
        self.expand(&tree.file, &tree.root, None, &mut def);
        Ok(def)
    }

    /// A definition whose root is subtree `id` with the given port values (tests
    /// and tools that run one primitive), and the library's parameters for the
    /// ports not given.
    pub fn instantiate(&self, id: &str, ports: &[(&str, &str)]) -> Result<TreeDef, AssemblyError> {
        if !self.trees.contains_key(id) {
            return Err(AssemblyError::MissingTree(id.to_string()));
        }
        let mut attrs = String::new();
        for (k, v) in ports {
            attrs.push_str(&format!(" {}=\"{}\"", k, crate::xml::escape(v)));
        }
        for (k, v) in self.subtree_params(id) {
            if !ports.iter().any(|(name, _)| name == k) {
                attrs.push_str(&format!(" {}=\"{}\"", k, crate::xml::escape(v)));
            }
        }
        let main = format!(
            "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"__instantiate\">\n  <SubTree ID=\"{}\"{attrs}/>\n</BehaviorTree>\n</root>\n",
            crate::xml::escape(id)
        );
        self.with_source("<instantiate>", &main)?
            .tree_def("__instantiate")
    }

    fn expand(&self, file: &str, x: &XNode, parent: Option<NodeId>, def: &mut TreeDef) -> NodeId {
        let id = def.nodes.len() as NodeId;
        let (category, spec_ports) = if x.is_subtree {
            let model = self.subtree_models.get(&x.kind);
            def.subtree_models.entry(x.kind.clone()).or_insert_with(|| {
                model.cloned().unwrap_or(SubtreeModel {
                    ports: Vec::new(),
                    description: String::new(),
                })
            });
            (NodeCategory::SubTree, Vec::new())
        } else {
            let spec = self.nodes.get(&x.kind);
            let category = spec.map(|s| s.category).unwrap_or(NodeCategory::Action);
            if let Some(spec) = spec.filter(|s| s.needs_model()) {
                def.leaf_models.entry(x.kind.clone()).or_insert_with(|| {
                    (spec.category, spec.description.clone(), spec.ports.clone())
                });
            }
            (category, spec.map(|s| s.ports.clone()).unwrap_or_default())
        };
        let _ = spec_ports;
        def.nodes.push(DefNode {
            info: NodeInfo {
                id,
                parent,
                children: Vec::new(),
                name: x.name.clone().unwrap_or_else(|| x.kind.clone()),
                kind: x.kind.clone(),
                category,
                ports: x.ports.clone(),
                primitive: None,
            },
            name_attr: x.name.clone(),
            autoremap: x.autoremap,
            file: file.to_string(),
            line: x.line,
        });
        if x.is_subtree {
            if let Some(tree) = self.trees.get(&x.kind) {
                let child = self.expand(&tree.file, &tree.root, Some(id), def);
                def.nodes[id as usize].info.children.push(child);
            }
        } else {
            for c in &x.children {
                let child = self.expand(file, c, Some(id), def);
                def.nodes[id as usize].info.children.push(child);
            }
        }
        id
    }
}

/// Checks an element's attributes against declared ports.
fn check_ports(x: &XNode, ports: &[PortSpec], allow_missing: bool) -> Result<(), (K, String)> {
    for (name, value) in &x.ports {
        let Some(spec) = ports.iter().find(|p| &p.name == name) else {
            let known: Vec<&str> = ports.iter().map(|p| p.name.as_str()).collect();
            return Err((
                K::UnknownPort,
                format!(
                    "unknown port {name:?} (declared: {})",
                    if known.is_empty() {
                        "none".to_string()
                    } else {
                        known.join(", ")
                    }
                ),
            ));
        };
        match parse_port_ref(value).map_err(|m| (K::BadPortValue, format!("port {name:?}: {m}")))? {
            PortRef::Key(_) => {}
            PortRef::Literal(text) => {
                if spec.direction == PortDirection::Output {
                    return Err((
                        K::BadPortValue,
                        format!(
                            "port {name:?} is an output and must name a blackboard entry, like \"{{{name}}}\""
                        ),
                    ));
                }
                PortValue::parse(spec.port_type, &text).map_err(|m| {
                    (
                        K::BadPortValue,
                        format!("port {name:?} ({}): {m}", spec.port_type.name()),
                    )
                })?;
            }
        }
    }
    if !allow_missing {
        for spec in ports {
            if spec.default.is_none() && !x.ports.iter().any(|(n, _)| n == &spec.name) {
                return Err((
                    K::MissingPort,
                    format!(
                        "missing port {:?} ({} {}, no default)",
                        spec.name,
                        spec.direction.name(),
                        spec.port_type.name()
                    ),
                ));
            }
        }
    }
    Ok(())
}

fn collect_kinds(x: &XNode, out: &mut BTreeSet<String>) {
    if !x.is_subtree {
        out.insert(x.kind.clone());
    }
    for c in &x.children {
        collect_kinds(c, out);
    }
}

/// Rewrites a tree file's `<TreeNodesModel>` so it declares exactly the custom
/// leaves its trees use, as `nodes` registers them, keeping its `<SubTree>`
/// entries as written. Run it after writing a tree or changing a leaf's ports
/// (the test `regenerate_tree_models` does it for `trees/`).
pub fn refresh_tree_models(
    file: &str,
    text: &str,
    nodes: &NodeLibrary,
) -> Result<String, LoadError> {
    let parsed = parse_file(file, text)?;
    let mut used = BTreeSet::new();
    for t in &parsed.trees {
        collect_kinds(&t.root, &mut used);
    }
    let names: Vec<&str> = used
        .iter()
        .filter(|n| nodes.get(n).is_some_and(|s| s.needs_model()))
        .map(String::as_str)
        .collect();
    let doc = roxmltree::Document::parse(text)
        .map_err(|e| LoadError::new(file, e.pos().row, "", K::Xml, e.to_string()))?;
    let root = doc.root_element();
    let model = root.children().find(|c| c.has_tag_name("TreeNodesModel"));
    let mut block = String::from("<TreeNodesModel>\n");
    block.push_str(&nodes.model_xml(&names));
    if let Some(model) = model {
        for entry in model.children().filter(|c| c.has_tag_name("SubTree")) {
            block.push_str("    ");
            block.push_str(&text[entry.range()]);
            block.push('\n');
        }
    }
    block.push_str("  </TreeNodesModel>");
    Ok(match model {
        Some(m) => format!(
            "{}{}{}",
            &text[..m.range().start],
            block,
            &text[m.range().end..]
        ),
        None => {
            let end = root.range().end;
            let close = text[..end].rfind("</root>").unwrap_or(end);
            format!("{}  {}\n{}", &text[..close], block, &text[close..])
        }
    })
}
