use ratatui::Terminal;
use ratatui::backend::TestBackend;

use super::*;

/// A tree of `primitives` subtrees under a root sequence, three leaves each.
fn tree(primitives: u32) -> v1::Tree {
    let mut nodes = vec![v1::TreeNode {
        id: 0,
        name: "Route".to_owned(),
        kind: "Sequence".to_owned(),
        status: v1::NodeStatus::Idle as i32,
        ..Default::default()
    }];
    for p in 0..primitives {
        let id = u32::try_from(nodes.len()).unwrap();
        nodes[0].children.push(id);
        nodes.push(v1::TreeNode {
            id,
            parent_id: Some(0),
            name: format!("Follow{p}"),
            kind: "SubTree".to_owned(),
            children: (1..=3).map(|k| id + k).collect(),
            status: v1::NodeStatus::Idle as i32,
            ..Default::default()
        });
        for k in 1..=3 {
            nodes.push(v1::TreeNode {
                id: id + k,
                parent_id: Some(id),
                name: format!("Leaf{p}_{k}"),
                kind: "MoveAlongCable".to_owned(),
                status: v1::NodeStatus::Idle as i32,
                ..Default::default()
            });
        }
    }
    v1::Tree {
        root_id: 0,
        nodes,
        xml: String::new(),
    }
}

fn event(sequence: u64, time_s: f64, body: E) -> v1::ExecutionEvent {
    v1::ExecutionEvent {
        sequence,
        tick: sequence,
        time_s,
        event: Some(body),
    }
}

fn status(sequence: u64, node_id: u32, name: &str, status: v1::NodeStatus) -> v1::ExecutionEvent {
    event(
        sequence,
        0.1,
        E::NodeStatusChanged(v1::NodeStatusChanged {
            node_id,
            name: name.to_owned(),
            previous: v1::NodeStatus::Idle as i32,
            status: status as i32,
            detail: String::new(),
        }),
    )
}

/// The buffer's text, a line a row.
fn screen(model: &WatchModel, width: u16, height: u16) -> (Vec<String>, ratatui::buffer::Buffer) {
    let mut terminal = Terminal::new(TestBackend::new(width, height)).unwrap();
    terminal.draw(|f| draw(f, model)).unwrap();
    let buffer = terminal.backend().buffer().clone();
    let lines = (0..height)
        .map(|y| {
            (0..width)
                .map(|x| buffer[(x, y)].symbol().to_owned())
                .collect::<String>()
        })
        .collect();
    (lines, buffer)
}

#[test]
fn the_watch_view_draws_node_names_statuses_the_primitive_and_the_tactile_readout() {
    let mut model = WatchModel::new("exec-1", &tree(2));
    let primitive = v1::PrimitiveRef {
        node_id: 1,
        route_index: 0,
        fixture_id: "clip-1".to_owned(),
        primitive: "follow".to_owned(),
    };
    let events = [
        event(
            0,
            0.0,
            E::StateChanged(v1::StateChanged {
                previous: 0,
                state: v1::ExecutionState::Executing as i32,
                reason: String::new(),
            }),
        ),
        status(1, 0, "Route", v1::NodeStatus::Running),
        status(2, 1, "Follow0", v1::NodeStatus::Running),
        event(
            3,
            0.1,
            E::PrimitiveStarted(v1::PrimitiveStarted {
                primitive: Some(primitive),
            }),
        ),
        status(4, 2, "Leaf0_1", v1::NodeStatus::Success),
        status(5, 3, "Leaf0_2", v1::NodeStatus::Failure),
        status(6, 4, "Leaf0_3", v1::NodeStatus::Running),
        event(
            7,
            0.2,
            E::TactileSample(v1::TactileSample {
                contact: true,
                normal_force_n: 1.25,
                shear_x_n: 0.1,
                gripper_width_m: Some(0.004),
                gripper_force_n: Some(1.2),
                ..Default::default()
            }),
        ),
    ];
    for e in &events {
        model.apply(e);
    }
    let (lines, buffer) = screen(&model, 110, 30);
    let text = lines.join("\n");
    println!("{text}");
    for expected in [
        "execution exec-1",
        "EXECUTING",
        "follow at clip-1",
        "Route (Sequence) RUNNING",
        "Follow0 (SubTree) RUNNING",
        "Leaf0_1 (MoveAlongCable) SUCCESS",
        "Leaf0_2 (MoveAlongCable) FAILURE",
        "Leaf0_3 (MoveAlongCable) RUNNING",
        "Leaf1_1 (MoveAlongCable) IDLE",
        "contact yes",
        "normal  1.250 N",
        "tactile (1 samples)",
        "q quits",
    ] {
        assert!(text.contains(expected), "{expected:?} missing from\n{text}");
    }
    // The running path is highlighted; a failure is red.
    let (y, row) = lines
        .iter()
        .enumerate()
        .find(|(_, l)| l.contains("Leaf0_3"))
        .unwrap();
    let x = row.find("RUNNING").unwrap();
    let cell = &buffer[(u16::try_from(x).unwrap(), u16::try_from(y).unwrap())];
    assert_eq!(cell.bg, Color::Yellow, "running status cell {cell:?}");
    let (y, row) = lines
        .iter()
        .enumerate()
        .find(|(_, l)| l.contains("Leaf0_2"))
        .unwrap();
    let x = row.find("FAILURE").unwrap();
    assert_eq!(
        buffer[(u16::try_from(x).unwrap(), u16::try_from(y).unwrap())].fg,
        Color::Red
    );

    // The end: the result shows.
    model.apply(&event(
        8,
        0.3,
        E::Result(v1::ExecutionResult {
            state: v1::ExecutionState::Aborted as i32,
            failure_reason: "the tree failed".to_owned(),
            fault_code: v1::FaultCode::FaultTreeFailed as i32,
            ..Default::default()
        }),
    ));
    let (lines, _) = screen(&model, 110, 30);
    let text = lines.join("\n");
    assert!(
        text.contains("result: ABORTED (FAULT_TREE_FAILED): the tree failed"),
        "{text}"
    );
}

#[test]
fn a_large_tree_scrolls_to_the_running_node_and_samples_are_bounded() {
    // 1 + 40 * 4 = 161 nodes: far more rows than the terminal has.
    let mut model = WatchModel::new("big", &tree(40));
    assert_eq!(model.rows().len(), 161);
    let last = 160;
    model.apply(&status(0, 0, "Route", v1::NodeStatus::Running));
    model.apply(&status(1, last - 3, "Follow39", v1::NodeStatus::Running));
    model.apply(&status(2, last, "Leaf39_3", v1::NodeStatus::Running));
    let (lines, _) = screen(&model, 100, 24);
    let text = lines.join("\n");
    println!("{text}");
    assert!(text.contains("Leaf39_3 (MoveAlongCable) RUNNING"), "{text}");
    assert!(text.contains("tree (161 nodes)"), "{text}");
    for k in 0..(KEPT_SAMPLES as u64 + 50) {
        model.apply(&event(
            10 + k,
            k as f64 * 0.1,
            E::TactileSample(v1::TactileSample::default()),
        ));
    }
    assert_eq!(model.samples.len(), KEPT_SAMPLES);
}
