//! Task assembly: a [`Task`] becomes one tree, a subtree per route entry, each
//! parameterised by its fixture's pose (and wrap), handing the TCP pose where one
//! primitive ends to the next as its start.

use cablebt_core::{FixtureType, Pose2D, Task, WrapDirection};

use crate::def::{PrimitiveInfo, TreeDef};
use crate::error::AssemblyError;
use crate::ports::PortValue;
use crate::trees::TreeLibrary;
use crate::xml::{escape, write_model_entry};

/// Choices for [`assemble_with`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct AssemblyOptions {
    /// Seed for the insertion primitive's re-sampling of its start point.
    pub seed: u64,
    /// The first route entry the tree runs (0: the whole route). The entries
    /// before it are taken as done: the tree starts by reading the measured
    /// TCP pose into `{handoff_<first_entry>}`.
    pub first_entry: usize,
    /// How many route entries the tree runs from `first_entry`; `None`: to the
    /// route's end. Each entry still gets its neighbours' poses from the whole
    /// route.
    pub entries: Option<usize>,
}

/// The primitive that handles a fixture type.
pub fn primitive_for(kind: FixtureType) -> &'static str {
    match kind {
        FixtureType::Start => "follow",
        FixtureType::Pivot => "pivot",
        FixtureType::Slot => "slot",
        FixtureType::Connector => "insert",
    }
}

/// The ID of the subtree run between two primitives (trees/retension.xml).
pub const RETENSION_TREE_ID: &str = "retension";

/// The ID of an assembled task's main tree.
pub const TASK_TREE_ID: &str = "task";

/// Assembles an already validated task with default options (seed 0).
pub fn assemble(task: &Task, trees: &TreeLibrary) -> Result<TreeDef, AssemblyError> {
    assemble_with(task, trees, &AssemblyOptions::default())
}

/// The clamp's cable exit of a START fixture at `pose`, in B (x, y).
fn start_exit(pose: &Pose2D) -> (f64, f64) {
    let [ex, ey, _] = cablebt_core::spec::start::CABLE_EXIT_IN_FIXTURE_M;
    let (s, c) = pose.yaw.sin_cos();
    (pose.x + c * ex - s * ey, pose.y + s * ex + c * ey)
}

fn pose_text(p: &Pose2D) -> String {
    PortValue::Pose2D(*p).to_text()
}

/// Assembles an already validated task.
///
/// The main tree is a Sequence: `ReadTcpPose` writes `{handoff_<first>}` (the
/// first entry run, [`AssemblyOptions::first_entry`], 0 by default), then route
/// entry `i` runs its primitive with `start_pose="{handoff_i}"` and
/// `end_pose="{handoff_<i+1>}"`, its fixture's pose, its neighbours' poses and,
/// for a pivot, its wrap, and the library's parameters for the primitive (see
/// [`TreeLibrary::with_params`]). Only ports the primitive declares are passed.
pub fn assemble_with(
    task: &Task,
    trees: &TreeLibrary,
    options: &AssemblyOptions,
) -> Result<TreeDef, AssemblyError> {
    if task.route.is_empty() {
        return Err(AssemblyError::EmptyRoute);
    }
    let n = task.route.len();
    let first = options.first_entry;
    let end = options
        .entries
        .map_or(n, |count| first.saturating_add(count).min(n));
    if first >= n || end <= first {
        return Err(AssemblyError::EntryRange {
            first,
            count: end.saturating_sub(first),
            route_len: n,
        });
    }
    let mut body = String::new();
    let mut entries = Vec::new();
    // Whether each child after the first `ReadTcpPose` is a primitive (or a
    // re-tension between two).
    let mut children: Vec<bool> = Vec::new();
    // The planned route's length from the clamp's exit to each entry's previous
    // fixture (through the fixtures' centres), for trees that plan from it.
    let mut arc_to_prev = 0.0;
    let mut arc_here = 0.0;
    for (i, fixture) in task.route.iter().enumerate() {
        if i > 0 {
            let from = if i == 1 {
                start_exit(&task.route[0].pose)
            } else {
                (task.route[i - 1].pose.x, task.route[i - 1].pose.y)
            };
            arc_to_prev = arc_here;
            arc_here += (fixture.pose.x - from.0).hypot(fixture.pose.y - from.1);
        }
        if i < first || i >= end {
            continue;
        }
        let kind = fixture
            .kind
            .ok_or_else(|| AssemblyError::MissingFixtureType {
                index: i,
                fixture_id: fixture.id.clone(),
            })?;
        let primitive = primitive_for(kind);
        let declared = trees
            .subtree_ports(primitive)
            .ok_or_else(|| AssemblyError::MissingTree(primitive.to_string()))?;
        let prev = &task.route[i.saturating_sub(1)].pose;
        let next = &task.route[(i + 1).min(n - 1)].pose;
        let mut ports: Vec<(&str, String)> = vec![
            ("fixture", pose_text(&fixture.pose)),
            ("prev_fixture", pose_text(prev)),
            ("next_fixture", pose_text(next)),
            ("start_pose", format!("{{handoff_{i}}}")),
            ("end_pose", format!("{{handoff_{}}}", i + 1)),
            ("seed", options.seed.to_string()),
            ("route_arc_m", format!("{arc_to_prev:?}")),
        ];
        if kind == FixtureType::Pivot {
            let wrap = fixture.wrap.ok_or_else(|| AssemblyError::MissingWrap {
                index: i,
                fixture_id: fixture.id.clone(),
            })?;
            ports.push((
                "wrap",
                match wrap {
                    WrapDirection::Ccw => "ccw".to_string(),
                    WrapDirection::Cw => "cw".to_string(),
                },
            ));
        }
        let mut attrs = String::new();
        for (k, v) in ports
            .iter()
            .filter(|(k, _)| declared.iter().any(|p| p.name == *k))
        {
            attrs.push_str(&format!(" {k}=\"{}\"", escape(v)));
        }
        // The parameter file's values (checked when the library took them).
        for (k, v) in trees.subtree_params(primitive) {
            attrs.push_str(&format!(" {k}=\"{}\"", escape(v)));
        }
        // Between two primitives of this tree, the re-tension (when the
        // library has one: the baseline has no tactile condition to run it).
        if i > first
            && let Some(declared) = trees.subtree_ports(RETENSION_TREE_ID)
        {
            let mut attrs = String::new();
            if declared.iter().any(|p| p.name == "prev_fixture") {
                attrs.push_str(&format!(" prev_fixture=\"{}\"", escape(&pose_text(prev))));
            }
            for (k, v) in trees.subtree_params(RETENSION_TREE_ID) {
                attrs.push_str(&format!(" {k}=\"{}\"", escape(v)));
            }
            body.push_str(&format!(
                "      <SubTree ID=\"{RETENSION_TREE_ID}\" name=\"{}\"{attrs}/>\n",
                escape(&format!("route[{i}] re-tension before {}", fixture.id))
            ));
            children.push(false);
        }
        let name = format!("route[{i}] {primitive} {}", fixture.id);
        children.push(true);
        body.push_str(&format!(
            "      <SubTree ID=\"{primitive}\" name=\"{}\"{attrs}/>\n",
            escape(&name)
        ));
        entries.push(PrimitiveInfo {
            route_index: i,
            fixture_id: fixture.id.clone(),
            primitive: primitive.to_string(),
        });
    }
    let mut model = String::new();
    if let Some(spec) = trees.nodes().get("ReadTcpPose") {
        write_model_entry(
            &mut model,
            spec.category,
            &spec.name,
            &spec.description,
            &spec.ports,
        );
    }
    let xml = format!(
        "<root BTCPP_format=\"4\" main_tree_to_execute=\"{TASK_TREE_ID}\">\n  <BehaviorTree ID=\"{TASK_TREE_ID}\">\n    <Sequence name=\"{}\">\n      <ReadTcpPose name=\"hand-off {first}\" pose=\"{{handoff_{first}}}\"/>\n{body}    </Sequence>\n  </BehaviorTree>\n  <TreeNodesModel>\n{model}  </TreeNodesModel>\n</root>\n",
        escape(&format!("task {}", task.board_id))
    );
    let lib = trees.with_source("<assembled task>", &xml)?;
    let mut def = lib.tree_def(TASK_TREE_ID)?;
    let route_nodes: Vec<u32> = def.nodes[0]
        .info
        .children
        .iter()
        .skip(1)
        .zip(&children)
        .filter(|(_, primitive)| **primitive)
        .map(|(node, _)| *node)
        .collect();
    for (node, info) in route_nodes.into_iter().zip(entries) {
        def.nodes[node as usize].info.primitive = Some(info);
    }
    Ok(def)
}
