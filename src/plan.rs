//! From a task to a tree: validation, then assembly from the shipped tree library.

use cablebt_core::{Task, cable_path_lower_bound_m, validate_task};
use cablebt_skills::{
    AssemblyOptions, NodeInfo, NodeLibrary, SkillInfo, TreeDef, TreeLibrary, assemble_with,
};

use crate::error::ApiError;

/// The node library and the tree library a cell assembles and runs tasks with.
#[derive(Debug, Clone)]
pub struct SkillSet {
    nodes: NodeLibrary,
    trees: TreeLibrary,
}

/// A task that passed every check, with its assembled tree.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The assembled tree.
    pub tree: TreeDef,
    /// Its nodes, in id order.
    pub nodes: Vec<NodeInfo>,
    /// The validation's lower bound on the cable the route needs, m.
    pub cable_path_lower_bound_m: f64,
}

impl Plan {
    /// How many motion primitives the tree runs.
    pub fn primitive_count(&self) -> usize {
        self.nodes.iter().filter(|n| n.primitive.is_some()).count()
    }
}

impl SkillSet {
    /// The standard node library and the primitive trees shipped in `trees/`.
    pub fn standard() -> Result<SkillSet, ApiError> {
        let nodes = NodeLibrary::standard();
        let trees = TreeLibrary::builtin(&nodes)?;
        Ok(SkillSet { nodes, trees })
    }

    /// The baseline without tactile sensing (`--no-tactile`): the same
    /// trajectories generated analytically and run open loop.
    ///
    /// For now this is the standard set: the baseline trees
    /// (`trees/baseline/*.xml`) are written on another branch and replace this
    /// body when the branches are merged.
    pub fn baseline() -> Result<SkillSet, ApiError> {
        SkillSet::standard()
    }

    /// The node library trees are built with.
    pub fn nodes(&self) -> &NodeLibrary {
        &self.nodes
    }

    /// The motion primitives (subtrees) tasks are assembled from.
    pub fn primitives(&self) -> Vec<SkillInfo> {
        self.trees.primitives()
    }

    /// Every registered node type.
    pub fn node_types(&self) -> Vec<SkillInfo> {
        self.nodes.skills()
    }

    /// Runs every validation check, then assembles the tree. Nothing moves.
    pub fn plan(&self, task: &Task) -> Result<Plan, ApiError> {
        self.plan_with(task, &AssemblyOptions::default())
    }

    /// Runs every validation check, then assembles the tree with `options`
    /// (a sub-range of the route, the insertion's seed). Nothing moves.
    pub fn plan_with(&self, task: &Task, options: &AssemblyOptions) -> Result<Plan, ApiError> {
        validate_task(task).map_err(|errors| ApiError::InvalidTask { errors })?;
        let tree = assemble_with(task, &self.trees, options)?;
        Ok(Plan {
            nodes: tree.nodes(),
            tree,
            cable_path_lower_bound_m: cable_path_lower_bound_m(&task.route),
        })
    }
}
