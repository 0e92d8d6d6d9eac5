//! A task becomes one tree: a subtree per route entry, handing poses on.

use cablebt_core::{Fixture, FixtureType, Pose2D, Task, WrapDirection};
use cablebt_hw::limits::limit_rig;
use cablebt_hw::mock::MockRig;
use cablebt_skills::{
    AssemblyError, AssemblyOptions, NodeCategory, NodeLibrary, NodeStatus, PortValue, Tree,
    TreeLibrary, assemble, assemble_with,
};

use crate::harness::run;

fn fixture(
    id: &str,
    kind: FixtureType,
    x: f64,
    y: f64,
    yaw: f64,
    wrap: Option<WrapDirection>,
) -> Fixture {
    Fixture {
        id: id.into(),
        kind: Some(kind),
        pose: Pose2D { x, y, yaw },
        wrap,
    }
}

/// START, two pivots, two slots, CONNECTOR.
pub fn six_fixture_task() -> Task {
    use FixtureType::*;
    Task {
        board_id: "board-6".into(),
        route: vec![
            fixture("start", Start, 0.06, 0.20, 0.0, None),
            fixture("peg-a", Pivot, 0.18, 0.30, 0.0, Some(WrapDirection::Cw)),
            fixture("slot-a", Slot, 0.30, 0.32, 0.0, None),
            fixture("peg-b", Pivot, 0.42, 0.28, 0.0, Some(WrapDirection::Cw)),
            fixture(
                "slot-b",
                Slot,
                0.45,
                0.16,
                -std::f64::consts::FRAC_PI_2,
                None,
            ),
            fixture("socket", Connector, 0.54, 0.08, 0.0, None),
        ],
    }
}

#[test]
fn a_six_fixture_task_assembles_into_one_subtree_per_entry_with_hand_offs() {
    let nodes = NodeLibrary::standard();
    let trees = TreeLibrary::builtin(&nodes).unwrap();
    let task = six_fixture_task();
    let def = assemble_with(
        &task,
        &trees,
        &AssemblyOptions {
            seed: 7,
            ..AssemblyOptions::default()
        },
    )
    .unwrap();
    let all = def.nodes();
    for (i, n) in all.iter().enumerate() {
        assert_eq!(n.id as usize, i, "ids are pre-order indices");
        for &c in &n.children {
            assert_eq!(all[c as usize].parent, Some(n.id));
        }
    }
    let root = &all[0];
    assert_eq!(
        (root.kind.as_str(), root.name.as_str()),
        ("Sequence", "task board-6")
    );
    // A subtree per entry, and between two of them the re-tension.
    assert_eq!(root.children.len(), 1 + 2 * task.route.len() - 1);
    assert_eq!(all[root.children[0] as usize].kind, "ReadTcpPose");
    for (k, &node) in root.children[1..].iter().enumerate().skip(1).step_by(2) {
        let n = &all[node as usize];
        let i = k / 2 + 1;
        assert_eq!(
            (n.category, n.kind.as_str()),
            (NodeCategory::SubTree, "retension")
        );
        assert_eq!(
            n.name,
            format!("route[{i}] re-tension before {}", task.route[i].id)
        );
        assert!(n.primitive.is_none());
        let port = |k: &str| n.ports.iter().find(|(p, _)| p == k).map(|(_, v)| v.clone());
        assert_eq!(
            port("prev_fixture"),
            Some(PortValue::Pose2D(task.route[i - 1].pose).to_text()),
            "the held span comes from the fixture just handled"
        );
    }
    let expected = ["follow", "pivot", "slot", "pivot", "slot", "insert"];
    for (i, &node) in root.children[1..].iter().step_by(2).enumerate() {
        let n = &all[node as usize];
        let info = n
            .primitive
            .as_ref()
            .expect("route subtree without primitive info");
        assert_eq!(
            (
                info.route_index,
                info.fixture_id.as_str(),
                info.primitive.as_str()
            ),
            (i, task.route[i].id.as_str(), expected[i])
        );
        assert_eq!(
            (n.category, n.kind.as_str()),
            (NodeCategory::SubTree, expected[i])
        );
        assert_eq!(
            n.name,
            format!("route[{i}] {} {}", expected[i], task.route[i].id)
        );
        let port = |k: &str| n.ports.iter().find(|(p, _)| p == k).map(|(_, v)| v.clone());
        assert_eq!(
            port("fixture"),
            Some(PortValue::Pose2D(task.route[i].pose).to_text())
        );
        assert_eq!(port("start_pose"), Some(format!("{{handoff_{i}}}")));
        assert_eq!(
            port("end_pose"),
            Some(format!("{{handoff_{}}}", i + 1)),
            "where one primitive ends, the next begins"
        );
        let prev = task.route[i.saturating_sub(1)].pose;
        assert_eq!(
            port("prev_fixture"),
            Some(PortValue::Pose2D(prev).to_text())
        );
        assert_eq!(port("wrap").is_some(), expected[i] == "pivot");
        assert_eq!(
            port("seed"),
            (expected[i] == "insert").then(|| "7".to_string())
        );
        // Its one child is the primitive's expanded body.
        assert_eq!(n.children.len(), 1);
        assert!(all[n.children[0] as usize].parent == Some(node));
    }
    // Runnable, and exportable.
    Tree::new(&def, &nodes, MockRig::new().rig()).unwrap();
    let xml = def.to_xml();
    let reloaded = TreeLibrary::from_sources(&[("exported.xml".into(), xml.clone())], &nodes)
        .unwrap_or_else(|e| panic!("exported XML does not load back: {e}\n{xml}"));
    let again = reloaded.tree_def("task").unwrap();
    let shape = |d: &cablebt_skills::TreeDef| {
        d.nodes()
            .iter()
            .map(|n| {
                (
                    n.kind.clone(),
                    n.name.clone(),
                    n.ports.clone(),
                    n.children.clone(),
                )
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(
        shape(&again),
        shape(&def),
        "XML round trip changes the tree"
    );
    let dot = def.to_dot();
    assert!(dot.starts_with("digraph \"task\" {"));
    assert_eq!(dot.matches(" -> ").count(), def.len() - 1);
    assert_eq!(def.to_text().lines().count(), def.len());
}

#[test]
fn assembly_refuses_what_validation_should_have() {
    let nodes = NodeLibrary::standard();
    let trees = TreeLibrary::builtin(&nodes).unwrap();
    let mut task = six_fixture_task();
    task.route[3].wrap = None;
    assert_eq!(
        assemble(&task, &trees).unwrap_err(),
        AssemblyError::MissingWrap {
            index: 3,
            fixture_id: "peg-b".into()
        }
    );
    task.route[2].kind = None;
    assert_eq!(
        assemble(&task, &trees).unwrap_err().kind(),
        "missing_fixture_type"
    );
    assert_eq!(
        assemble(&Task::default(), &trees).unwrap_err(),
        AssemblyError::EmptyRoute
    );
}

#[test]
fn list_skills_reports_primitives_and_leaves_with_ports() {
    let nodes = NodeLibrary::standard();
    let trees = TreeLibrary::builtin(&nodes).unwrap();
    let prims = trees.primitives();
    assert_eq!(
        prims.iter().map(|p| p.name.as_str()).collect::<Vec<_>>(),
        ["follow", "pivot", "slot", "insert"]
    );
    for p in &prims {
        assert_eq!(p.category, NodeCategory::SubTree);
        assert!(!p.description.is_empty(), "{} has no description", p.name);
        for port in [
            "fixture",
            "prev_fixture",
            "next_fixture",
            "start_pose",
            "end_pose",
        ] {
            assert!(
                p.ports.iter().any(|q| q.name == port),
                "{} lacks port {port}",
                p.name
            );
        }
    }
    let pivot = &prims[1];
    let wrap = pivot.ports.iter().find(|p| p.name == "wrap").unwrap();
    assert_eq!(
        (
            wrap.direction.as_str(),
            wrap.type_name.as_str(),
            wrap.default.as_ref()
        ),
        ("input", "std::string", None)
    );
    let skills = nodes.skills();
    for leaf in [
        "MoveToPose",
        "MoveLine",
        "MoveArc",
        "HybridForceMotion",
        "CloseUntilGripForce",
        "OpenUntilGripForce",
        "GripperMoveTo",
        "GripForceAbove",
        "GripForceBelow",
        "TensionAbove",
        "TorqueSpike",
        "ContactLost",
        "ContactCentred",
    ] {
        let s = skills
            .iter()
            .find(|s| s.name == leaf)
            .unwrap_or_else(|| panic!("{leaf} not listed"));
        assert!(!s.description.is_empty());
    }
    assert!(
        skills
            .iter()
            .any(|s| s.name == "RetryUntilSuccessful" && s.category == NodeCategory::Decorator)
    );
}

/// The whole assembled task on the cell-like mock (through the speed and
/// workspace limits): it must move within the limits until the first tactile
/// event the mock cannot produce (the cable felt against the first pivot's
/// peg), then fail there with a reason, not hang.
#[test]
fn the_assembled_task_runs_on_the_cell_like_mock_within_the_limits() {
    let nodes = NodeLibrary::standard();
    let trees = TreeLibrary::builtin(&nodes).unwrap();
    let def = assemble(&six_fixture_task(), &trees).unwrap();
    let mock = MockRig::cell_like();
    let mut tree = Tree::new(&def, &nodes, limit_rig(mock.rig())).unwrap();
    let (status, _) = run(&mock, &mut tree, 0.004, 120.0);
    assert_eq!(status, NodeStatus::Failure);
    let reason = tree.failure_reason().unwrap();
    assert!(
        reason.contains("round until the peg is felt") || reason.contains("gave up"),
        "{reason}"
    );
    assert!(
        !reason.contains("SpeedLimit") && !reason.contains("OutOfWorkspace"),
        "{reason}"
    );
    // It got as far as the first pivot's search for the peg.
    let pivot = def
        .nodes()
        .into_iter()
        .find(|n| n.name == "route[1] pivot peg-a")
        .unwrap();
    assert_eq!(tree.status(pivot.id), Some(NodeStatus::Failure));
    assert_eq!(
        tree.status(def.nodes()[0].children[1]),
        Some(NodeStatus::Success),
        "the follow from START succeeds"
    );
}

#[test]
fn a_sub_range_of_a_route_assembles_alone_with_its_neighbours_and_the_measured_hand_off() {
    let nodes = NodeLibrary::standard();
    let trees = TreeLibrary::builtin(&nodes).unwrap();
    let task = six_fixture_task();
    let options = AssemblyOptions {
        first_entry: 2,
        entries: Some(1),
        ..AssemblyOptions::default()
    };
    let def = assemble_with(&task, &trees, &options).unwrap();
    let all = def.nodes();
    let root = &all[0];
    assert_eq!(root.children.len(), 2, "the hand-off read and one entry");
    let read = &all[root.children[0] as usize];
    assert_eq!(read.kind, "ReadTcpPose");
    assert_eq!(
        read.ports
            .iter()
            .find(|(p, _)| p == "pose")
            .map(|(_, v)| v.as_str()),
        Some("{handoff_2}")
    );
    let entry = &all[root.children[1] as usize];
    let info = entry.primitive.as_ref().unwrap();
    assert_eq!((info.route_index, info.primitive.as_str()), (2, "slot"));
    let port = |k: &str| {
        entry
            .ports
            .iter()
            .find(|(p, _)| p == k)
            .map(|(_, v)| v.clone())
    };
    assert_eq!(port("start_pose"), Some("{handoff_2}".to_string()));
    assert_eq!(
        port("prev_fixture"),
        Some(PortValue::Pose2D(task.route[1].pose).to_text())
    );
    assert_eq!(
        port("next_fixture"),
        Some(PortValue::Pose2D(task.route[3].pose).to_text())
    );
    Tree::new(&def, &nodes, MockRig::new().rig()).unwrap();

    // To the end of the route by default; nothing outside it.
    let rest = AssemblyOptions {
        first_entry: 4,
        ..AssemblyOptions::default()
    };
    let def = assemble_with(&task, &trees, &rest).unwrap();
    // The hand-off read, entry 4, the re-tension, entry 5.
    assert_eq!(def.nodes()[0].children.len(), 4);
    for bad in [(6, None), (2, Some(0))] {
        let options = AssemblyOptions {
            first_entry: bad.0,
            entries: bad.1,
            ..AssemblyOptions::default()
        };
        let err = assemble_with(&task, &trees, &options).unwrap_err();
        assert!(matches!(err, AssemblyError::EntryRange { .. }), "{err}");
    }
}
