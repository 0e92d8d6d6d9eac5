//! The trees' parameter file: the shipped one applies to both tree sets, a value
//! overrides the XML default in the assembled tree, an unknown key or a value of
//! the wrong type is refused by name; the baseline trees tick on the mock without
//! reading the tactile source.

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use cablebt_hw::limits::limit_rig;
use cablebt_hw::mock::MockRig;
use cablebt_hw::{HwError, TactileState, TactileStateSource};
use cablebt_skills::{NodeLibrary, NodeStatus, ParamSet, Tree, TreeLibrary, TreeParams, assemble};

use crate::assembly::six_fixture_task;
use crate::harness::run;

fn port(def: &cablebt_skills::TreeDef, node_name: &str, port: &str) -> Option<String> {
    def.nodes()
        .into_iter()
        .find(|n| n.name == node_name)
        .and_then(|n| {
            n.ports
                .iter()
                .find(|(k, _)| k == port)
                .map(|(_, v)| v.clone())
        })
}

#[test]
fn the_shipped_parameter_file_applies_to_both_tree_sets() {
    let nodes = NodeLibrary::standard();
    let params = TreeParams::builtin().unwrap();
    assert_eq!(
        params.section_ids(ParamSet::Tactile),
        ["follow", "insert", "pivot", "retension", "slot"]
    );
    assert_eq!(
        params.section_ids(ParamSet::Baseline),
        ["follow", "insert", "pivot", "slot"]
    );
    let tactile = TreeLibrary::builtin(&nodes).unwrap();
    let tactile = tactile.with_params(&params, ParamSet::Tactile).unwrap();
    let baseline = TreeLibrary::builtin_baseline(&nodes).unwrap();
    let baseline = baseline.with_params(&params, ParamSet::Baseline).unwrap();
    for lib in [&tactile, &baseline] {
        let def = assemble(&six_fixture_task(), lib).unwrap();
        println!(
            "{} nodes, follow's params: {:?}",
            def.len(),
            lib.subtree_params("follow")
        );
        assert!(!lib.subtree_params("follow").is_empty());
    }
}

#[test]
fn a_parameter_overrides_the_default_in_the_assembled_tree() {
    let nodes = NodeLibrary::standard();
    let lib = TreeLibrary::builtin(&nodes).unwrap();
    let plain = assemble(&six_fixture_task(), &lib).unwrap();
    assert_eq!(port(&plain, "route[0] follow start", "grip_force_n"), None);
    let params = TreeParams::parse(
        "test.toml",
        "[follow]\ngrip_force_n = 2.5\nmax_regrasps = 7\n[pivot]\ncheck_pull_m = 1\n",
    )
    .unwrap();
    let lib = lib.with_params(&params, ParamSet::Tactile).unwrap();
    let def = assemble(&six_fixture_task(), &lib).unwrap();
    assert_eq!(
        port(&def, "route[0] follow start", "grip_force_n"),
        Some("2.5".to_string())
    );
    assert_eq!(
        port(&def, "route[0] follow start", "max_regrasps"),
        Some("7".to_string())
    );
    // An integer for a double port is taken as the number.
    assert_eq!(
        port(&def, "route[1] pivot peg-a", "check_pull_m"),
        Some("1".to_string())
    );
    // Instantiating one primitive applies the parameters too.
    let one = lib
        .instantiate(
            "follow",
            &[
                ("fixture", "0;0;0"),
                ("prev_fixture", "0;0;0"),
                ("next_fixture", "0.1;0;0"),
                ("start_pose", "{s}"),
                ("end_pose", "{e}"),
            ],
        )
        .unwrap();
    let root = &one.nodes()[0];
    println!("instantiated: {:?}", root.ports);
    assert!(
        root.ports
            .contains(&("grip_force_n".to_string(), "2.5".to_string()))
    );
}

#[test]
fn an_unknown_key_is_refused_by_name() {
    let nodes = NodeLibrary::standard();
    let lib = TreeLibrary::builtin(&nodes).unwrap();
    let params = TreeParams::parse("test.toml", "[follow]\ngrip_forse_n = 2.5\n").unwrap();
    let e = lib.with_params(&params, ParamSet::Tactile).unwrap_err();
    println!("{e}");
    assert_eq!(e.key, "params.follow.grip_forse_n");
    assert!(e.to_string().contains("declares no such port"), "{e}");
    assert!(
        e.to_string().contains("grip_force_n"),
        "lists the known ones: {e}"
    );
    let baseline = TreeLibrary::builtin_baseline(&nodes).unwrap();
    let params = TreeParams::parse("test.toml", "[baseline.pivot]\ntension_n = 1.0\n").unwrap();
    let e = baseline
        .with_params(&params, ParamSet::Baseline)
        .unwrap_err();
    println!("{e}");
    assert_eq!(e.key, "params.baseline.pivot.tension_n");
    let params = TreeParams::parse("test.toml", "[twist]\nangle_rad = 1.0\n").unwrap();
    let e = lib.with_params(&params, ParamSet::Tactile).unwrap_err();
    println!("{e}");
    assert_eq!(e.key, "params.twist");
    // The task's own ports are the assembly's.
    let params = TreeParams::parse("test.toml", "[pivot]\nwrap = \"cw\"\n").unwrap();
    let e = lib.with_params(&params, ParamSet::Tactile).unwrap_err();
    println!("{e}");
    assert_eq!(e.key, "params.pivot.wrap");
}

#[test]
fn a_value_of_the_wrong_type_is_refused_by_name() {
    let nodes = NodeLibrary::standard();
    let lib = TreeLibrary::builtin(&nodes).unwrap();
    for (text, key, problem) in [
        (
            "[follow]\ngrip_force_n = \"strong\"\n",
            "params.follow.grip_force_n",
            "expected a number",
        ),
        (
            "[follow]\nmax_regrasps = 2.5\n",
            "params.follow.max_regrasps",
            "expected an integer",
        ),
        (
            "[slot]\nmax_wiggles = true\n",
            "params.slot.max_wiggles",
            "expected an integer",
        ),
        (
            "[insert]\nretreat_m = [0.01]\n",
            "params.insert.retreat_m",
            "one value",
        ),
    ] {
        let e = TreeParams::parse("test.toml", text)
            .and_then(|p| lib.with_params(&p, ParamSet::Tactile).map(|_| ()))
            .unwrap_err();
        println!("{e}");
        assert_eq!(e.key, key);
        assert!(e.to_string().contains(problem), "{e}");
        assert!(e.to_string().starts_with("test.toml: "), "{e}");
    }
    let e = TreeParams::parse("bad.toml", "[follow\n").unwrap_err();
    println!("{e}");
    assert_eq!(e.key, "params");
}

/// A touch source that counts its reads and has nothing to say.
struct CountingTouch(AtomicUsize);

impl TactileStateSource for CountingTouch {
    fn tactile_state(&self, _now_s: f64) -> Result<TactileState, HwError> {
        self.0.fetch_add(1, Ordering::SeqCst);
        Err(HwError::Communication {
            device: cablebt_hw::Device::Tactile,
            detail: "the baseline has no tactile sensing".into(),
        })
    }
}

#[test]
fn every_baseline_tree_ticks_on_the_mock_without_reading_the_tactile_source() {
    let nodes = NodeLibrary::standard();
    let lib = TreeLibrary::builtin_baseline(&nodes)
        .unwrap()
        .with_params(&TreeParams::builtin().unwrap(), ParamSet::Baseline)
        .unwrap();
    let def = assemble(&six_fixture_task(), &lib).unwrap();
    let mock = MockRig::cell_like();
    let touch = Arc::new(CountingTouch(AtomicUsize::new(0)));
    let mut rig = mock.rig();
    rig.touch = touch.clone();
    let mut tree = Tree::new(&def, &nodes, limit_rig(rig)).unwrap();
    let (status, t) = run(&mock, &mut tree, 0.004, 600.0);
    println!(
        "baseline task on the mock: {status:?} after {t:.1} s, {} tactile reads, reason {:?}",
        touch.0.load(Ordering::SeqCst),
        tree.failure_reason()
    );
    assert_eq!(
        touch.0.load(Ordering::SeqCst),
        0,
        "a baseline tree read the touch source"
    );
    // Every primitive ran to its end on the mock.
    for n in def.nodes().into_iter().filter(|n| n.primitive.is_some()) {
        println!("  {}: {:?}", n.name, tree.status(n.id));
        assert_eq!(tree.status(n.id), Some(NodeStatus::Success), "{}", n.name);
    }
    assert_eq!(status, NodeStatus::Success);
    // The gripper was commanded only by force grasps, moves and stops.
    let gripper = mock.gripper.commands();
    assert!(gripper.len() >= 5, "{gripper:?}");
}
