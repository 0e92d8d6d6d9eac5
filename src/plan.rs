//! From a task to a tree: validation, then assembly from the shipped tree library.

use cablebt_core::{Task, cable_path_lower_bound_m, validate_task};
use cablebt_skills::{
    NodeInfo, NodeLibrary, ParamSet, SkillInfo, TreeDef, TreeLibrary, TreeParams, assemble,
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
    /// The standard node library and the tactile primitive trees shipped in
    /// `trees/`, with the shipped parameter file (`trees/params.toml`).
    pub fn standard() -> Result<SkillSet, ApiError> {
        SkillSet::standard_with(&TreeParams::builtin()?)
    }

    /// The tactile primitive trees with the parameters of `params`.
    pub fn standard_with(params: &TreeParams) -> Result<SkillSet, ApiError> {
        let nodes = NodeLibrary::standard();
        let trees = TreeLibrary::builtin(&nodes)?.with_params(params, ParamSet::Tactile)?;
        Ok(SkillSet { nodes, trees })
    }

    /// The baseline without tactile sensing (paper, Section V): the trees of
    /// `trees/baseline/`, the same primitives run open loop on trajectories
    /// generated from the task, with the shipped parameter file's
    /// `[baseline.*]` sections. No tree reads the tactile state.
    pub fn baseline() -> Result<SkillSet, ApiError> {
        SkillSet::baseline_with(&TreeParams::builtin()?)
    }

    /// The baseline trees with the `[baseline.*]` parameters of `params`.
    pub fn baseline_with(params: &TreeParams) -> Result<SkillSet, ApiError> {
        let nodes = NodeLibrary::standard();
        let trees =
            TreeLibrary::builtin_baseline(&nodes)?.with_params(params, ParamSet::Baseline)?;
        Ok(SkillSet { nodes, trees })
    }

    /// The tactile trees, or the baseline when `tactile` is false, with the
    /// parameter file at `params` (the shipped one when `None`).
    pub fn choose(tactile: bool, params: Option<&std::path::Path>) -> Result<SkillSet, ApiError> {
        let params = match params {
            Some(path) => TreeParams::load(path)?,
            None => TreeParams::builtin()?,
        };
        if tactile {
            SkillSet::standard_with(&params)
        } else {
            SkillSet::baseline_with(&params)
        }
    }

    /// The tree library tasks are assembled from.
    pub fn trees(&self) -> &TreeLibrary {
        &self.trees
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
        validate_task(task).map_err(|errors| ApiError::InvalidTask { errors })?;
        let tree = assemble(task, &self.trees)?;
        Ok(Plan {
            nodes: tree.nodes(),
            tree,
            cable_path_lower_bound_m: cable_path_lower_bound_m(&task.route),
        })
    }
}
