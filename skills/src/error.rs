//! The crate's errors: loading tree files, assembling a task, building a
//! runnable tree, and what a leaf reports when it cannot go on.

use cablebt_hw::HwError;

/// What went wrong loading a tree file, for tests and tools to match on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum LoadErrorKind {
    /// The file could not be read.
    Io,
    /// Not well-formed XML.
    Xml,
    /// Well-formed XML, but not a BehaviorTree.CPP v4 document (root element,
    /// `BTCPP_format`, an unexpected element or attribute).
    Format,
    /// An element names a node type nobody registered.
    UnknownNode,
    /// An attribute names a port the node type does not declare.
    UnknownPort,
    /// A port without a default is not given.
    MissingPort,
    /// A port's value does not parse as its type, or an output port is given a
    /// literal instead of a `{key}`.
    BadPortValue,
    /// A composite without children, a decorator without exactly one child, a leaf
    /// with children.
    ChildCount,
    /// A `<SubTree>` names a tree that is not loaded.
    UnknownSubTree,
    /// Two `<BehaviorTree>`s share an ID.
    DuplicateTree,
    /// A tree includes itself through its subtrees.
    RecursiveSubTree,
    /// The `<TreeNodesModel>` disagrees with the registered node library, or a
    /// custom node used in the file is not in it.
    Model,
}

/// A tree file refused, naming the file, the line and the element.
///
/// Displays as `trees/pivot.xml:12: <Sequnce>: unknown node type "Sequnce"`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}", self.render())]
pub struct LoadError {
    /// The file, as it was named to the loader (`trees/pivot.xml`).
    pub file: String,
    /// 1-based line of the element (0 when the whole file is at fault).
    pub line: u32,
    /// The element's tag as written (empty when none applies).
    pub element: String,
    /// What kind of problem.
    pub kind: LoadErrorKind,
    /// What is wrong, for a person.
    pub message: String,
}

impl LoadError {
    pub(crate) fn new(
        file: &str,
        line: u32,
        element: &str,
        kind: LoadErrorKind,
        message: impl Into<String>,
    ) -> Self {
        Self {
            file: file.to_string(),
            line,
            element: element.to_string(),
            kind,
            message: message.into(),
        }
    }

    /// The error's kind.
    pub fn kind(&self) -> LoadErrorKind {
        self.kind
    }

    fn render(&self) -> String {
        let mut out = self.file.clone();
        if self.line > 0 {
            out.push_str(&format!(":{}", self.line));
        }
        out.push_str(": ");
        if !self.element.is_empty() {
            out.push_str(&format!("<{}>: ", self.element));
        }
        out.push_str(&self.message);
        out
    }
}

/// A task that could not be turned into a tree.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum AssemblyError {
    /// A route entry has no fixture type (validation should have refused it).
    #[error("route[{index}]: fixture {fixture_id:?} has no type")]
    MissingFixtureType {
        /// Index in the route.
        index: usize,
        /// The fixture's id.
        fixture_id: String,
    },
    /// A pivot without a wrap direction.
    #[error("route[{index}]: pivot {fixture_id:?} has no wrap direction")]
    MissingWrap {
        /// Index in the route.
        index: usize,
        /// The fixture's id.
        fixture_id: String,
    },
    /// The route is empty.
    #[error("route is empty")]
    EmptyRoute,
    /// The route entries asked for are not in the route.
    #[error("route entries {first}..{first}+{count} are not in a route of {route_len}")]
    EntryRange {
        /// The first entry asked for.
        first: usize,
        /// How many entries that leaves.
        count: usize,
        /// The route's length.
        route_len: usize,
    },
    /// The tree library lacks a subtree the assembly needs.
    #[error("tree library has no <BehaviorTree ID=\"{0}\">")]
    MissingTree(String),
    /// The assembled tree refers to something the library refuses.
    #[error("assembled tree refused: {0}")]
    Load(#[from] LoadError),
}

impl AssemblyError {
    /// A short machine-readable kind.
    pub fn kind(&self) -> &'static str {
        match self {
            AssemblyError::MissingFixtureType { .. } => "missing_fixture_type",
            AssemblyError::MissingWrap { .. } => "missing_wrap",
            AssemblyError::EmptyRoute => "empty_route",
            AssemblyError::EntryRange { .. } => "entry_range",
            AssemblyError::MissingTree(_) => "missing_tree",
            AssemblyError::Load(_) => "load",
        }
    }
}

/// A tree definition that cannot be made runnable against a node library.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum BuildError {
    /// The definition names a node type the library does not have.
    #[error("node {node_id} <{kind}>: unknown node type")]
    UnknownNode {
        /// The node.
        node_id: u32,
        /// Its type.
        kind: String,
    },
    /// A port is missing, unknown or its value does not parse.
    #[error("node {node_id} <{kind}>: port {port:?}: {problem}")]
    Port {
        /// The node.
        node_id: u32,
        /// Its type.
        kind: String,
        /// The port.
        port: String,
        /// What is wrong.
        problem: String,
    },
    /// Two ports of different types share a blackboard entry.
    #[error(
        "blackboard entry {key:?} is a {first} for one port and a {second} for node {node_id} <{kind}>"
    )]
    PortTypeMismatch {
        /// The entry.
        key: String,
        /// The type first bound.
        first: &'static str,
        /// The type the later port wants.
        second: &'static str,
        /// The later node.
        node_id: u32,
        /// Its type.
        kind: String,
    },
    /// The definition's shape is wrong (child counts, an empty tree).
    #[error("node {node_id} <{kind}>: {problem}")]
    Shape {
        /// The node.
        node_id: u32,
        /// Its type.
        kind: String,
        /// What is wrong.
        problem: String,
    },
}

impl BuildError {
    /// A short machine-readable kind.
    pub fn kind(&self) -> &'static str {
        match self {
            BuildError::UnknownNode { .. } => "unknown_node",
            BuildError::Port { .. } => "port",
            BuildError::PortTypeMismatch { .. } => "port_type_mismatch",
            BuildError::Shape { .. } => "shape",
        }
    }
}

/// Why a leaf could not go on. The runtime turns every one into Failure, with
/// the message as the trace event's detail.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LeafError {
    /// A device refused or failed; [`HwError::kind`] says which way.
    #[error("{kind:?}: {source}", kind = .source.kind())]
    Hw {
        /// The device's error.
        #[from]
        source: HwError,
    },
    /// A port could not be read or written.
    #[error("port {port:?}: {problem}")]
    Port {
        /// The port.
        port: String,
        /// What is wrong.
        problem: String,
    },
    /// The leaf gave up for a reason of its own (a gripper closed on nothing).
    #[error("{0}")]
    Failed(String),
}

impl LeafError {
    /// A short machine-readable kind (`hw:StaleData`, `port`, `failed`).
    pub fn kind(&self) -> String {
        match self {
            LeafError::Hw { source } => format!("hw:{:?}", source.kind()),
            LeafError::Port { .. } => "port".to_string(),
            LeafError::Failed(_) => "failed".to_string(),
        }
    }
}
