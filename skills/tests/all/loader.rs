//! The loader refuses malformed trees, naming the file, the line and the element.

use cablebt_skills::{LoadErrorKind as K, NodeLibrary, TreeLibrary};

use crate::harness::{def_of, doc, scripted_library};

fn refuse(files: &[(&str, &str)], nodes: &NodeLibrary) -> cablebt_skills::LoadError {
    let sources: Vec<(String, String)> = files
        .iter()
        .map(|(f, t)| (f.to_string(), t.to_string()))
        .collect();
    match TreeLibrary::from_sources(&sources, nodes) {
        Ok(_) => panic!("loader accepted a malformed tree:\n{}", files[0].1),
        Err(e) => e,
    }
}

/// Each case: a file, the error kind and the exact message.
#[test]
fn malformed_trees_are_refused_with_file_line_and_element() {
    let (lib, _) = scripted_library();
    let model = lib.model_xml(&["Act", "Cond", "Copy"]);
    let wrap = |trees: &str| {
        format!(
            "<root BTCPP_format=\"4\">\n{trees}\n<TreeNodesModel>\n{model}</TreeNodesModel>\n</root>\n"
        )
    };
    let cases: Vec<(&str, String, K, &str)> = vec![
        ("not well-formed", "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"a\">\n<Sequence>\n</BehaviorTree>\n</root>".into(), K::Xml,
            "t.xml:4: not well-formed XML: expected 'Sequence' tag, not 'BehaviorTree' at 4:1"),
        ("wrong root element", "<tree BTCPP_format=\"4\"/>".into(), K::Format,
            "t.xml:1: <tree>: the document element must be <root BTCPP_format=\"4\">"),
        ("format 3", "<root BTCPP_format=\"3\">\n</root>".into(), K::Format,
            "t.xml:1: <root>: BTCPP_format is \"3\"; only \"4\" is supported"),
        ("no format", "<root>\n</root>".into(), K::Format, "t.xml:1: <root>: missing BTCPP_format=\"4\""),
        ("unknown node", wrap("<BehaviorTree ID=\"a\">\n  <Sequnce>\n    <Act id=\"x\"/>\n  </Sequnce>\n</BehaviorTree>"), K::UnknownNode,
            "t.xml:3: <Sequnce>: unknown node type \"Sequnce\""),
        ("unknown port", wrap("<BehaviorTree ID=\"a\">\n  <Act id=\"x\" speed=\"3\"/>\n</BehaviorTree>"), K::UnknownPort,
            "t.xml:3: <Act>: unknown port \"speed\" (declared: id, script)"),
        ("missing port", wrap("<BehaviorTree ID=\"a\">\n  <Sequence>\n    <Cond/>\n  </Sequence>\n</BehaviorTree>"), K::MissingPort,
            "t.xml:4: <Cond>: missing port \"flag\" (input std::string, no default)"),
        ("empty composite", wrap("<BehaviorTree ID=\"a\">\n  <Fallback name=\"nothing\"/>\n</BehaviorTree>"), K::ChildCount,
            "t.xml:3: <Fallback>: Fallback needs at least one child"),
        ("decorator with two children", wrap("<BehaviorTree ID=\"a\">\n  <Inverter>\n    <Act id=\"x\"/>\n    <Act id=\"y\"/>\n  </Inverter>\n</BehaviorTree>"), K::ChildCount,
            "t.xml:3: <Inverter>: Inverter is a decorator and needs exactly one child, has 2"),
        ("leaf with a child", wrap("<BehaviorTree ID=\"a\">\n  <Act id=\"x\">\n    <Act id=\"y\"/>\n  </Act>\n</BehaviorTree>"), K::ChildCount,
            "t.xml:3: <Act>: Act is a leaf and has no children"),
        ("unknown subtree", wrap("<BehaviorTree ID=\"a\">\n  <SubTree ID=\"nowhere\"/>\n</BehaviorTree>"), K::UnknownSubTree,
            "t.xml:3: <SubTree>: no <BehaviorTree ID=\"nowhere\"> is loaded"),
        ("bad literal", wrap("<BehaviorTree ID=\"a\">\n  <RetryUntilSuccessful num_attempts=\"three\">\n    <Act id=\"x\"/>\n  </RetryUntilSuccessful>\n</BehaviorTree>"), K::BadPortValue,
            "t.xml:3: <RetryUntilSuccessful>: port \"num_attempts\" (int): \"three\" is not an integer"),
        ("unclosed key", wrap("<BehaviorTree ID=\"a\">\n  <Cond flag=\"{open\"/>\n</BehaviorTree>"), K::BadPortValue,
            "t.xml:3: <Cond>: port \"flag\": \"{open\" opens a blackboard key with '{' but never closes it"),
        ("duplicate tree", wrap("<BehaviorTree ID=\"a\">\n  <Act id=\"x\"/>\n</BehaviorTree>\n<BehaviorTree ID=\"a\">\n  <Act id=\"y\"/>\n</BehaviorTree>"), K::DuplicateTree,
            "t.xml:5: <BehaviorTree>: ID \"a\" is already used at t.xml:2"),
        ("recursive subtree", wrap("<BehaviorTree ID=\"a\">\n  <SubTree ID=\"b\"/>\n</BehaviorTree>\n<BehaviorTree ID=\"b\">\n  <Sequence>\n    <SubTree ID=\"a\"/>\n  </Sequence>\n</BehaviorTree>"), K::RecursiveSubTree,
            "t.xml:7: <SubTree>: includes \"a\" inside itself (a -> b -> a)"),
        ("two roots", wrap("<BehaviorTree ID=\"a\">\n  <Act id=\"x\"/>\n  <Act id=\"y\"/>\n</BehaviorTree>"), K::ChildCount,
            "t.xml:2: <BehaviorTree>: <BehaviorTree ID=\"a\"> must have exactly one root node, has 2"),
        ("undeclared custom node", "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"a\">\n  <Act id=\"x\"/>\n</BehaviorTree>\n</root>".into(), K::Model,
            "t.xml:3: <Act>: custom node \"Act\" is used but not declared in this file's <TreeNodesModel>"),
        ("model disagrees with the library", "<root BTCPP_format=\"4\">\n<TreeNodesModel>\n  <Action ID=\"Act\">\n    <input_port name=\"id\" type=\"double\"/>\n  </Action>\n</TreeNodesModel>\n</root>".into(), K::Model,
            "t.xml:3: <Action>: port \"id\" of \"Act\" is declared as input double default None, but registered as input std::string default None"),
        ("output given a literal", wrap("<BehaviorTree ID=\"a\">\n  <SubTree ID=\"b\" out=\"3\"/>\n</BehaviorTree>\n<BehaviorTree ID=\"b\">\n  <Act id=\"x\"/>\n</BehaviorTree>").replace("</TreeNodesModel>", "<SubTree ID=\"b\"><output_port name=\"out\" type=\"int\"/></SubTree>\n</TreeNodesModel>"), K::BadPortValue,
            "t.xml:3: <SubTree>: port \"out\" is an output and must name a blackboard entry, like \"{out}\""),
        ("scripting attribute", wrap("<BehaviorTree ID=\"a\">\n  <Act id=\"x\" _skipIf=\"done\"/>\n</BehaviorTree>"), K::Format,
            "t.xml:3: <Act>: attribute \"_skipIf\" (a BehaviorTree.CPP scripting or pre/post condition) is not supported"),
    ];
    assert!(cases.len() >= 10);
    for (what, text, kind, message) in cases {
        let e = refuse(&[("t.xml", &text)], &lib);
        assert_eq!(e.to_string(), message, "case {what:?}");
        assert_eq!(e.kind(), kind, "case {what:?}");
        assert_eq!(e.file, "t.xml", "case {what:?}");
    }
}

#[test]
fn errors_name_the_file_across_several() {
    let (lib, _) = scripted_library();
    let good = doc(&lib, "<Act id=\"x\"/>", "");
    let bad = "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"other\">\n  <SubTree ID=\"missing\"/>\n</BehaviorTree>\n</root>";
    let e = refuse(&[("trees/good.xml", &good), ("trees/bad.xml", bad)], &lib);
    assert_eq!(
        e.to_string(),
        "trees/bad.xml:3: <SubTree>: no <BehaviorTree ID=\"missing\"> is loaded"
    );
}

#[test]
fn load_dir_reports_a_missing_directory() {
    let e = TreeLibrary::load_dir(
        std::path::Path::new("/nonexistent/trees"),
        &NodeLibrary::standard(),
    )
    .unwrap_err();
    assert_eq!(e.kind(), K::Io);
    assert!(e.to_string().starts_with("/nonexistent/trees: "), "{e}");
}

#[test]
fn explicit_form_and_compact_form_load_alike() {
    let (lib, _) = scripted_library();
    let compact = def_of(
        &lib,
        &doc(
            &lib,
            "<Sequence><Act id=\"x\"/><Cond flag=\"f\"/></Sequence>",
            "",
        ),
    );
    let explicit = def_of(
        &lib,
        &doc(
            &lib,
            "<Control ID=\"Sequence\"><Action ID=\"Act\" id=\"x\"/><Condition ID=\"Cond\" flag=\"f\"/></Control>",
            "",
        ),
    );
    let kinds = |d: &cablebt_skills::TreeDef| {
        d.nodes()
            .iter()
            .map(|n| (n.kind.clone(), n.category))
            .collect::<Vec<_>>()
    };
    assert_eq!(kinds(&compact), kinds(&explicit));
    // A node written with the wrong category element is refused.
    let wrong = doc(&lib, "<Condition ID=\"Act\" id=\"x\"/>", "");
    let e = refuse(&[("t.xml", &wrong)], &lib);
    assert_eq!(e.kind(), K::Format, "{e}");
}
