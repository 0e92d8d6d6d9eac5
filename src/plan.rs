//! From a task to a tree: validation, then assembly from the shipped tree library.

use cablebt_core::{Task, cable_path_lower_bound_m, validate_task};
use cablebt_skills::{
    AssemblyOptions, NodeInfo, NodeLibrary, ParamSet, SkillInfo, TreeDef, TreeLibrary, TreeParams,
    assemble_with,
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

#[cfg(test)]
mod tests {
    use super::*;

    fn example_task() -> Task {
        cablebt_core::taskfile::read_task_file(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/examples/task.json"
        )))
        .expect("the example task reads")
    }

    #[test]
    fn the_baseline_plans_the_example_with_its_own_trees_and_no_tactile_leaf() {
        let task = example_task();
        let tactile = SkillSet::standard().expect("tactile set");
        let baseline = SkillSet::baseline().expect("baseline set");
        let t = tactile.plan(&task).expect("tactile plan");
        let b = baseline.plan(&task).expect("baseline plan");
        println!(
            "tactile tree {} nodes, baseline tree {} nodes",
            t.nodes.len(),
            b.nodes.len()
        );
        assert_eq!(t.primitive_count(), b.primitive_count());
        let tactile_leaves = [
            "CloseUntilGripForce",
            "OpenUntilGripForce",
            "TensionAbove",
            "TorqueSpike",
            "ForceDrop",
            "ContactLost",
            "ContactCentred",
            "GripForceAbove",
            "GripForceBelow",
            "SlideAlongCable",
            "HybridForceMotion",
        ];
        for n in &b.nodes {
            assert!(
                !tactile_leaves.contains(&n.kind.as_str()),
                "baseline uses {}",
                n.kind
            );
        }
        assert!(t.nodes.iter().any(|n| n.kind == "CloseUntilGripForce"));
    }

    #[test]
    fn a_parameter_file_with_an_unknown_key_is_refused_by_name() {
        let dir = std::env::temp_dir().join(format!("cablebt-params-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let path = dir.join("params.toml");
        std::fs::write(&path, "[baseline.slot]\nhover_m = 0.04\n").expect("write");
        let e = SkillSet::choose(false, Some(&path)).expect_err("refused");
        println!("{e}");
        assert!(
            e.to_string().contains("params.baseline.slot.hover_m"),
            "{e}"
        );
        std::fs::write(&path, "[slot]\nmax_wiggles = 3\n").expect("write");
        let skills = SkillSet::choose(true, Some(&path)).expect("taken");
        assert!(
            skills
                .trees()
                .subtree_params("slot")
                .contains(&("max_wiggles".to_string(), "3".to_string()))
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
