use crate::harness::*;
use cablebt_hw::Clock;
use cablebt_hw::GripperStatus;
use cablebt_hw::mock::MockRig;
use nalgebra::Vector2;
use parking_lot::Mutex;

#[test]
fn scratch_follow() {
    let mock = MockRig::new();
    mock.gripper.set_part(Some(0.004));
    let anchor = Vector2::new(0.10, 0.20);
    let held = Mutex::new(None::<f64>);
    mock.touch.script_fn(move |_, arm, g| {
        let mut s = pad_from_gripper(g);
        let d = (tcp_in_board(arm).translation.vector.xy() - anchor).norm();
        let mut h = held.lock();
        if g.status == GripperStatus::Holding {
            let len = *h.get_or_insert(d + 0.005);
            s.shear_n.x = (400.0 * (d - len)).max(0.0);
        } else if h.is_some() {
            *h = Some(d);
        }
        s
    });
    let home = tool_down_at(0.30, 0.225, 0.15, 0.0);
    let (mut tree, def) = shipped(
        &mock,
        "follow",
        &[
            ("fixture", "0.10;0.20;0"),
            ("prev_fixture", "0.10;0.20;0"),
            ("next_fixture", "0.30;0.20;0"),
            ("start_pose", &pose_literal(&home)),
            ("end_pose", "{end}"),
        ],
    );
    let (status, t) = run(&mock, &mut tree, 0.004, 60.0);
    println!("{status:?} {t} {:?}", tree.failure_reason());
    for e in named_trace(&tree.drain_trace(), &def) {
        println!("{e:?}");
    }
    for c in mock.gripper.commands() {
        println!("{c:?}");
    }
    println!("{:?}", arm_calls(&mock));
}

#[test]
fn scratch_pivot() {
    let mock = MockRig::new();
    let start = tool_down_at(0.15, 0.25, 0.02, 0.0);
    holding_at(&mock, &start);
    mock.touch.script_fn(move |_, _arm, g| pad_from_gripper(g));
    let (mut tree, def) = shipped(
        &mock,
        "pivot",
        &[
            ("fixture", "0.30;0.25;0"),
            ("prev_fixture", "0.10;0.25;0"),
            ("next_fixture", "0.30;0.40;0"),
            ("wrap", "ccw"),
            ("start_pose", &pose_literal(&start)),
            ("end_pose", "{end}"),
            ("descend_m", "0.025"),
        ],
    );
    let mut t = 0.0;
    for _ in 0..2000 {
        t += 0.004;
        mock.clock.advance_to(t).unwrap();
        if tree.tick(t, 0.004).is_done() {
            break;
        }
    }
    for e in named_trace(&tree.drain_trace(), &def).iter().take(80) {
        println!("{e:?}");
    }
    for c in mock.gripper.commands() {
        println!("{c:?}");
    }
    println!("{:?}", arm_calls(&mock));
    println!("{:?}", tree.blackboard("follow_to#2/slides"));
    for n in def.nodes().iter().take(30) {
        println!("{} {} {}", n.id, n.kind, n.name);
    }
}
