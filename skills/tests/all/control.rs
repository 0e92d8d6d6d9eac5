//! The control and decorator nodes' semantics on scripted leaves, and the
//! runtime's halting, tracing and blackboard scopes.

use cablebt_hw::mock::MockRig;
use cablebt_skills::{BuildError, NodeStatus, PortValue, Tree};

use crate::harness::{
    Ev, def_of, doc, id_of, scripted_library, scripted_tree, scripted_tree_with, tick_n,
};

use NodeStatus::{Failure, Idle, Running, Success};

fn t(id: &str, n: u32, s: NodeStatus) -> Ev {
    Ev::Tick(id.to_string(), n, s)
}

#[test]
fn sequence_runs_finished_children_on_in_one_tick_and_resumes_the_running_one() {
    let (mut tree, script, _) = scripted_tree(
        r#"<Sequence><Act id="a"/><Act id="b" script="R,R,S"/><Act id="c"/></Sequence>"#,
    );
    assert_eq!(tick_n(&mut tree, 3, 0.01), vec![Running, Running, Success]);
    assert_eq!(
        script.events(),
        vec![
            t("a", 1, Success),
            t("b", 1, Running),
            t("b", 2, Running),
            t("b", 3, Success),
            t("c", 1, Success)
        ]
    );
}

#[test]
fn fallback_tries_the_next_child_after_a_failure() {
    let (mut tree, script, _) =
        scripted_tree(r#"<Fallback><Act id="a" script="F"/><Act id="b" script="R,S"/></Fallback>"#);
    assert_eq!(tick_n(&mut tree, 2, 0.01), vec![Running, Success]);
    assert_eq!(
        script.events(),
        vec![t("a", 1, Failure), t("b", 1, Running), t("b", 2, Success)]
    );
}

#[test]
fn reactive_sequence_rechecks_its_condition_without_restarting_running_work() {
    let (mut tree, script, def) = scripted_tree(
        r#"<ReactiveSequence><Cond flag="ok"/><Act id="work" name="work" script="R"/></ReactiveSequence>"#,
    );
    script.set("ok", true);
    assert_eq!(tick_n(&mut tree, 3, 0.01), vec![Running; 3]);
    // The running action was resumed (its activation's 2nd and 3rd tick), not restarted.
    assert_eq!(
        script.take(),
        vec![
            t("work", 1, Running),
            t("work", 2, Running),
            t("work", 3, Running)
        ]
    );
    tree.drain_trace();
    script.set("ok", false);
    assert_eq!(tick_n(&mut tree, 1, 0.01), vec![Failure]);
    assert_eq!(
        script.events(),
        vec![Ev::Halt("work".into())],
        "a failing condition must halt the running sibling"
    );
    let work = id_of(&def, "work");
    let trace = tree.drain_trace();
    let halt = trace
        .iter()
        .find(|e| e.node_id == work)
        .expect("no trace event for the halted action");
    assert_eq!((halt.previous, halt.status, halt.tick), (Running, Idle, 4));
    assert_eq!(
        halt.detail.as_deref(),
        Some("halted: reactive condition changed")
    );
    assert!(
        tree.failure_reason()
            .unwrap()
            .contains("child Cond \"Cond\" (node 1) returned FAILURE"),
        "{:?}",
        tree.failure_reason()
    );
}

#[test]
fn reactive_fallback_halts_the_running_child_when_an_earlier_one_succeeds() {
    let (mut tree, script, _) = scripted_tree(
        r#"<ReactiveFallback><Cond flag="done"/><Act id="search" script="R"/></ReactiveFallback>"#,
    );
    assert_eq!(tick_n(&mut tree, 2, 0.01), vec![Running, Running]);
    script.set("done", true);
    assert_eq!(tick_n(&mut tree, 1, 0.01), vec![Success]);
    assert_eq!(script.halts(), vec!["search".to_string()]);
}

#[test]
fn retry_counts_attempts_and_gives_up_after_num_attempts() {
    let (mut tree, script, def) = scripted_tree(
        r#"<RetryUntilSuccessful name="retry" num_attempts="3"><Act id="try" script="R,F"/></RetryUntilSuccessful>"#,
    );
    let statuses = tick_n(&mut tree, 6, 0.01);
    assert_eq!(
        statuses,
        vec![Running, Running, Running, Running, Running, Failure]
    );
    assert_eq!(script.starts("try"), 3);
    let retry = id_of(&def, "retry");
    let last = tree
        .drain_trace()
        .into_iter()
        .rfind(|e| e.node_id == retry)
        .unwrap();
    assert_eq!(
        (last.status, last.detail.as_deref()),
        (Failure, Some("gave up after 3 attempts"))
    );
}

#[test]
fn retry_succeeds_on_a_later_attempt_one_attempt_per_tick() {
    let (mut tree, script, _) = scripted_tree(
        r#"<RetryUntilSuccessful num_attempts="5"><Sequence><Act id="try"/><Cond flag="ok"/></Sequence></RetryUntilSuccessful>"#,
    );
    assert_eq!(tick_n(&mut tree, 2, 0.01), vec![Running, Running]);
    script.set("ok", true);
    assert_eq!(tick_n(&mut tree, 1, 0.01), vec![Success]);
    assert_eq!(script.starts("try"), 3);
}

#[test]
fn retry_of_an_instant_failure_does_not_spin_inside_one_tick() {
    let (mut tree, script, _) = scripted_tree(
        r#"<RetryUntilSuccessful num_attempts="-1"><Act id="f" script="F"/></RetryUntilSuccessful>"#,
    );
    assert_eq!(tick_n(&mut tree, 10, 0.01), vec![Running; 10]);
    assert_eq!(script.starts("f"), 10, "exactly one attempt a tick");
}

#[test]
fn timeout_halts_its_running_child_when_the_time_is_up() {
    let (mut tree, script, def) =
        scripted_tree(r#"<Timeout name="limit" msec="100"><Act id="slow" script="R"/></Timeout>"#);
    // Ticks at 0.03, 0.06, 0.09, 0.12 run the child; at 0.15 the 100 ms are up.
    assert_eq!(
        tick_n(&mut tree, 5, 0.03),
        vec![Running, Running, Running, Running, Failure]
    );
    let ticks = script
        .events()
        .iter()
        .filter(|e| matches!(e, Ev::Tick(..)))
        .count();
    assert_eq!(ticks, 4);
    assert_eq!(script.halts(), vec!["slow".to_string()]);
    let limit = id_of(&def, "limit");
    let ev = tree
        .drain_trace()
        .into_iter()
        .rfind(|e| e.node_id == limit)
        .unwrap();
    assert_eq!(ev.detail.as_deref(), Some("timed out after 100 ms"));
    assert!((ev.time_s - 0.15).abs() < 1e-9);
    assert!(
        tree.failure_reason()
            .unwrap()
            .contains("timed out after 100 ms")
    );
}

#[test]
fn timeout_passes_on_a_child_that_finishes_in_time() {
    let (mut tree, script, _) =
        scripted_tree(r#"<Timeout msec="100"><Act id="quick" script="R,S"/></Timeout>"#);
    assert_eq!(tick_n(&mut tree, 2, 0.03), vec![Running, Success]);
    assert!(script.halts().is_empty());
}

#[test]
fn inverter_force_success_and_force_failure() {
    let (mut tree, _, def) = scripted_tree(
        r#"<Sequence>
             <Inverter name="inv"><Act id="a" script="F"/></Inverter>
             <ForceSuccess name="fs"><Act id="b" script="F"/></ForceSuccess>
             <ForceFailure name="ff"><Act id="c" script="R,S"/></ForceFailure>
           </Sequence>"#,
    );
    assert_eq!(tick_n(&mut tree, 1, 0.01), vec![Running]);
    let st = |name: &str| tree.status(id_of(&def, name)).unwrap();
    assert_eq!(
        (st("inv"), st("fs"), st("ff")),
        (Success, Success, Running),
        "Running passes through ForceFailure"
    );
    assert_eq!(tick_n(&mut tree, 1, 0.01), vec![Failure]);
    assert_eq!(tree.status(id_of(&def, "ff")), Some(Failure));
    let (mut tree, _, _) = scripted_tree(r#"<Inverter><Act id="a" script="S"/></Inverter>"#);
    assert_eq!(tick_n(&mut tree, 1, 0.01), vec![Failure]);
}

#[test]
fn parallel_all_fails_at_a_failure_and_halts_the_rest_in_the_same_tick() {
    let (mut tree, script, def) = scripted_tree(
        r#"<Parallel><Act id="a" script="R,S"/><Act id="b" script="R,R,F"/><Act id="c" name="c" script="R"/></Parallel>"#,
    );
    assert_eq!(tick_n(&mut tree, 3, 0.01), vec![Running, Running, Failure]);
    assert_eq!(script.halts(), vec!["c".to_string()]);
    let c = id_of(&def, "c");
    let ev = tree
        .drain_trace()
        .into_iter()
        .rfind(|e| e.node_id == c)
        .unwrap();
    assert_eq!(
        (ev.status, ev.tick),
        (Idle, 3),
        "the loser is halted in the tick the parallel ends"
    );
}

#[test]
fn parallel_any_succeeds_at_the_first_success_and_halts_the_rest() {
    let (mut tree, script, _) = scripted_tree(
        r#"<Parallel success_count="1" failure_count="-1"><Act id="a" script="R,R,S"/><Act id="b" script="R"/></Parallel>"#,
    );
    assert_eq!(tick_n(&mut tree, 3, 0.01), vec![Running, Running, Success]);
    assert_eq!(script.halts(), vec!["b".to_string()]);
    // All failing fails.
    let (mut tree, _, _) = scripted_tree(
        r#"<Parallel success_count="1" failure_count="-1"><Act id="a" script="F"/><Act id="b" script="R,F"/></Parallel>"#,
    );
    assert_eq!(tick_n(&mut tree, 2, 0.01), vec![Running, Failure]);
}

#[test]
fn parallel_with_other_counts_uses_its_thresholds() {
    let (mut tree, script, _) = scripted_tree(
        r#"<Parallel success_count="2" failure_count="2"><Act id="a" script="R,S"/><Act id="b" script="F"/><Act id="c" script="R,R,S"/><Act id="d" script="R"/></Parallel>"#,
    );
    assert_eq!(tick_n(&mut tree, 3, 0.01), vec![Running, Running, Success]);
    assert_eq!(script.halts(), vec!["d".to_string()]);
    let (mut tree, script, _) = scripted_tree(
        r#"<Parallel success_count="2" failure_count="2"><Act id="a" script="F"/><Act id="b" script="R,F"/><Act id="c" script="R"/><Act id="d" script="R"/></Parallel>"#,
    );
    assert_eq!(tick_n(&mut tree, 2, 0.01), vec![Running, Failure]);
    assert_eq!(script.halts(), vec!["d".to_string(), "c".to_string()]);
    // Fails as soon as success_count can no longer be reached.
    let (mut tree, script, _) = scripted_tree(
        r#"<Parallel success_count="3" failure_count="3"><Act id="a" script="F"/><Act id="b" script="R"/><Act id="c" script="R"/></Parallel>"#,
    );
    assert_eq!(tick_n(&mut tree, 1, 0.01), vec![Failure]);
    assert_eq!(script.halts(), vec!["c".to_string(), "b".to_string()]);
}

#[test]
fn repeat_runs_its_child_num_cycles_times() {
    let (mut tree, script, _) =
        scripted_tree(r#"<Repeat num_cycles="3"><Act id="a" script="R,S"/></Repeat>"#);
    let statuses = tick_n(&mut tree, 6, 0.01);
    assert_eq!(statuses.last(), Some(&Success));
    assert_eq!(script.starts("a"), 3);
    // Zero cycles: done at once, the child never ticked (a follow that starts
    // at its target: board4's START is 9 cm from its first slot).
    let (mut tree, script, _) =
        scripted_tree(r#"<Repeat num_cycles="0"><Act id="a" script="R,S"/></Repeat>"#);
    assert_eq!(tick_n(&mut tree, 1, 0.01), vec![Success]);
    assert_eq!(script.starts("a"), 0);
    // A negative count other than -1 is refused.
    let (mut tree, _, _) =
        scripted_tree(r#"<Repeat num_cycles="-2"><Act id="a" script="S"/></Repeat>"#);
    assert_eq!(tick_n(&mut tree, 1, 0.01), vec![Failure]);
}

#[test]
fn cancel_halts_every_running_leaf_children_before_parents() {
    let (mut tree, script, _) = scripted_tree(
        r#"<Parallel>
             <Sequence><Act id="a1"/><Act id="a2" script="R"/></Sequence>
             <ReactiveSequence><Cond flag="ok"/><Act id="b" script="R"/></ReactiveSequence>
             <Timeout msec="10000"><Act id="c" script="R"/></Timeout>
           </Parallel>"#,
    );
    script.set("ok", true);
    assert_eq!(tick_n(&mut tree, 2, 0.01), vec![Running, Running]);
    tree.drain_trace();
    tree.halt(0.025);
    assert_eq!(
        script.halts(),
        vec!["c".to_string(), "b".to_string(), "a2".to_string()]
    );
    let trace = tree.drain_trace();
    assert!(
        trace
            .iter()
            .all(|e| e.previous == Running && e.status == Idle && e.time_s == 0.025)
    );
    let ids: Vec<u32> = trace.iter().map(|e| e.node_id).collect();
    assert_eq!(
        ids,
        vec![8, 7, 6, 4, 3, 1, 0],
        "every running node, children before parents"
    );
    assert!(tree.statuses().iter().all(|(_, s)| *s != Running));
    // A halted tree ticks nothing until reset.
    assert_eq!(tick_n(&mut tree, 1, 0.01), vec![Idle]);
    assert_eq!(
        script
            .events()
            .iter()
            .filter(|e| matches!(e, Ev::Tick(..)))
            .count(),
        7
    );
    tree.reset(0.05);
    assert_eq!(tick_n(&mut tree, 1, 0.01), vec![Running]);
    assert_eq!(script.starts("a2"), 2);
}

#[test]
fn a_finished_tree_stays_finished_and_traces_every_transition_once() {
    let (mut tree, script, def) =
        scripted_tree(r#"<Sequence><Act id="a" script="R,S"/></Sequence>"#);
    assert_eq!(
        tick_n(&mut tree, 4, 0.5),
        vec![Running, Success, Success, Success]
    );
    assert_eq!(script.starts("a"), 1);
    assert_eq!(tree.tick_count(), 2);
    let trace = tree.drain_trace();
    let summary: Vec<(u64, f64, u32, NodeStatus, NodeStatus)> = trace
        .iter()
        .map(|e| (e.tick, e.time_s, e.node_id, e.previous, e.status))
        .collect();
    let a = id_of(&def, "Act");
    assert_eq!(
        summary,
        vec![
            (1, 0.5, 0, Idle, Running),
            (1, 0.5, a, Idle, Running),
            (2, 1.0, a, Running, Success),
            (2, 1.0, 0, Running, Success)
        ]
    );
    assert!(tree.drain_trace().is_empty());
    // A cancel after the end changes nothing.
    tree.halt(2.0);
    assert_eq!(tick_n(&mut tree, 1, 0.5), vec![Success]);
    assert!(tree.drain_trace().is_empty());
}

#[test]
fn failure_reason_names_the_failing_leaf() {
    let (mut tree, _, _) = scripted_tree(
        r#"<Sequence><Act id="a"/><Act id="b" name="the bad one" script="F"/></Sequence>"#,
    );
    assert_eq!(tick_n(&mut tree, 1, 0.01), vec![Failure]);
    assert_eq!(
        tree.failure_reason().as_deref(),
        Some("Act \"the bad one\" (node 2): failed [in Sequence]")
    );
}

const WRITER: &str = r#"<BehaviorTree ID="writer"><Copy from="{value}" to="{out}"/></BehaviorTree>
<BehaviorTree ID="auto"><Copy from="{result}" to="{auto_out}"/></BehaviorTree>"#;
const WRITER_MODEL: &str = r#"<TreeNodesModel><SubTree ID="writer"><input_port name="value" type="int" default="5"/><output_port name="out" type="int"/></SubTree></TreeNodesModel>"#;

#[test]
fn subtree_ports_remap_keys_literals_and_defaults_and_isolate_the_rest() {
    let (mut tree, _, _) = scripted_tree_with(
        r#"<Sequence>
             <SubTree ID="writer" out="{result}"/>
             <SubTree ID="writer" value="7" out="{other}"/>
             <Copy from="{result}" to="{copy}"/>
             <SubTree ID="auto" _autoremap="true"/>
           </Sequence>"#,
        &format!("{WRITER}\n{WRITER_MODEL}"),
    );
    assert_eq!(tick_n(&mut tree, 1, 0.01), vec![Success]);
    assert_eq!(
        tree.blackboard("result"),
        Some(PortValue::Int(5)),
        "default of the subtree's port"
    );
    assert_eq!(
        tree.blackboard("other"),
        Some(PortValue::Int(7)),
        "literal remap"
    );
    assert_eq!(tree.blackboard("copy"), Some(PortValue::Int(5)));
    assert_eq!(
        tree.blackboard("auto_out"),
        Some(PortValue::Int(5)),
        "autoremap reaches the parent's keys"
    );
    assert_eq!(
        tree.blackboard("value"),
        None,
        "a subtree's own keys stay in its scope"
    );
    assert_eq!(tree.blackboard("out"), None);
}

#[test]
fn blackboard_entries_keep_one_type() {
    let (lib, _) = scripted_library();
    let def = def_of(
        &lib,
        &doc(
            &lib,
            r#"<Sequence><Copy from="1" to="{k}"/><Cond flag="{k}"/></Sequence>"#,
            "",
        ),
    );
    match Tree::new(&def, &lib, MockRig::new().rig()) {
        Err(e @ BuildError::PortTypeMismatch { .. }) => {
            assert_eq!(
                e.to_string(),
                "blackboard entry \"k\" is a int for one port and a std::string for node 2 <Cond>"
            )
        }
        other => panic!("expected a type mismatch, got {other:?}"),
    }
}

#[test]
fn set_blackboard_feeds_a_root_key() {
    let (mut tree, _, _) = scripted_tree(r#"<Copy from="{seed}" to="{copy}"/>"#);
    assert!(tree.set_blackboard("nope", PortValue::Int(1)).is_err());
    tree.set_blackboard("seed", PortValue::Text("42".into()))
        .unwrap();
    assert_eq!(tick_n(&mut tree, 1, 0.01), vec![Success]);
    assert_eq!(tree.blackboard("copy"), Some(PortValue::Int(42)));
}

#[test]
fn reading_an_unwritten_key_fails_with_the_key_named() {
    let (mut tree, _, _) = scripted_tree(r#"<Copy from="{never}" to="{copy}"/>"#);
    assert_eq!(tick_n(&mut tree, 1, 0.01), vec![Failure]);
    assert_eq!(
        tree.failure_reason().as_deref(),
        Some("Copy \"Copy\" (node 0): port \"from\": blackboard entry {never} was never written")
    );
}

#[test]
fn tree_is_send() {
    fn send<T: Send>() {}
    send::<Tree>();
}

/// An Inverter over a condition that a ReactiveSequence re-ticks every tick
/// records its first Success and nothing more while the condition holds its
/// value (not a Success -> Running -> Success every tick, which flooded the
/// traces of `cablebt run --verbose`); it still records the change when the
/// condition turns.
#[test]
fn a_reticked_inverter_over_a_condition_records_only_its_changes() {
    let (mut tree, script, def) = scripted_tree(
        r#"<ReactiveSequence><Inverter name="not stopped"><Cond flag="stop"/></Inverter><Act id="work" name="work" script="R"/></ReactiveSequence>"#,
    );
    script.set("stop", false);
    assert_eq!(tick_n(&mut tree, 5, 0.01), vec![Running; 5]);
    let inverter = id_of(&def, "not stopped");
    let changes = |trace: &[cablebt_skills::TraceEvent]| -> Vec<(NodeStatus, NodeStatus)> {
        trace
            .iter()
            .filter(|e| e.node_id == inverter)
            .map(|e| (e.previous, e.status))
            .collect()
    };
    let seen = changes(&tree.drain_trace());
    println!("inverter over 5 ticks: {seen:?}");
    assert_eq!(seen, vec![(Idle, Running), (Running, Success)]);
    script.set("stop", true);
    assert_eq!(tick_n(&mut tree, 1, 0.01), vec![Failure]);
    assert_eq!(changes(&tree.drain_trace()), vec![(Success, Failure)]);
}
