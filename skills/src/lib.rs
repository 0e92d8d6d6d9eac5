#![doc = include_str!("../README.md")]

mod assemble;
mod blackboard;
mod def;
mod error;
pub mod geometry;
pub mod leaves;
mod library;
pub mod params;
pub mod ports;
mod runtime;
mod status;
mod trees;
mod xml;

pub use assemble::{AssemblyOptions, TASK_TREE_ID, assemble, assemble_with, primitive_for};
pub use def::{NodeInfo, PrimitiveInfo, TreeDef};
pub use error::{AssemblyError, BuildError, LeafError, LoadError, LoadErrorKind};
pub use leaves::{Leaf, LeafCtx};
pub use library::{LeafFactory, NodeLibrary, NodeSpec, PortInfo, RegisterError, SkillInfo};
pub use params::{ParamSet, ParamsError, TreeParams};
pub use ports::{PortDirection, PortSpec, PortType, PortValue};
pub use runtime::Tree;
pub use status::{NodeCategory, NodeId, NodeStatus, TraceEvent};
pub use trees::{PRIMITIVES, TreeLibrary, refresh_tree_models};
