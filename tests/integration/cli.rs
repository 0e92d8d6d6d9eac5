//! The `cablebt` command line, run as a process.

use std::path::PathBuf;
use std::process::{Command, Output};

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(path)
}

fn cablebt(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cablebt"))
        .args(args)
        .env("RUST_LOG", "warn")
        .output()
        .expect("the cablebt binary runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

#[test]
fn validate_accepts_the_example_task() {
    let example = repo("examples/task.json");
    let out = cablebt(&["validate", example.to_str().unwrap()]);
    assert!(out.status.success(), "stderr: {}", text(&out.stderr));
    let stdout = text(&out.stdout);
    assert!(
        stdout.contains("valid: 6 fixtures, 6 primitives"),
        "{stdout}"
    );
}

#[test]
fn validate_lists_every_problem_by_field_path_and_fails() {
    let bad = repo("tests/data/invalid_task.json");
    let out = cablebt(&["validate", bad.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1), "stdout: {}", text(&out.stdout));
    let stderr = text(&out.stderr);
    for field in ["route[1].wrap", "route[2].pose.x", "route[3].pose.x"] {
        assert!(stderr.contains(field), "{field} not named in: {stderr}");
    }
}

#[test]
fn validate_names_the_path_of_an_unknown_fixture_type() {
    let bad = repo("tests/data/unknown_type.json");
    let out = cablebt(&["validate", bad.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let stderr = text(&out.stderr);
    assert!(stderr.contains("route[1].type"), "{stderr}");
    assert!(stderr.contains("PEG"), "{stderr}");
}

#[test]
fn validate_reports_a_missing_file() {
    let out = cablebt(&["validate", "/nonexistent/task.json"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(text(&out.stderr).contains("/nonexistent/task.json"));
}

#[test]
fn tree_show_prints_text_xml_and_dot() {
    let example = repo("examples/task.json");
    let path = example.to_str().unwrap();
    let plain = cablebt(&["tree", "show", path]);
    assert!(plain.status.success(), "{}", text(&plain.stderr));
    let plain = text(&plain.stdout);
    assert!(plain.starts_with("[0] Sequence"), "{plain}");
    assert!(plain.contains("pivot \"route[2] pivot peg-1\""), "{plain}");

    let xml = text(&cablebt(&["tree", "show", path, "--format", "xml"]).stdout);
    assert!(xml.starts_with("<?xml"), "{xml}");
    assert!(xml.contains("<BehaviorTree ID=\"task\">"), "{xml}");

    let dot = text(&cablebt(&["tree", "show", path, "--format", "dot"]).stdout);
    assert!(dot.starts_with("digraph"), "{dot}");
    assert!(dot.contains("n0 -> n1;"), "{dot}");
}

#[test]
fn tree_show_refuses_an_invalid_task() {
    let bad = repo("tests/data/invalid_task.json");
    let out = cablebt(&["tree", "show", bad.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(text(&out.stderr).contains("route[2].pose.x"));
}
