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

#[test]
fn serve_refuses_a_config_with_an_unknown_field() {
    let config = repo("tests/data/bad_config.json");
    let out = cablebt(&[
        "serve",
        "--listen",
        "127.0.0.1:0",
        "--config",
        config.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    let stderr = text(&out.stderr);
    assert!(stderr.contains("unknown field `rate`"), "{stderr}");
}

/// `cablebt serve` answers health checks on the address it logs.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn serve_listens_and_answers_health_checks() {
    use std::io::{BufRead, BufReader};
    use std::process::Stdio;

    let mut child = Command::new(env!("CARGO_BIN_EXE_cablebt"))
        .args(["serve", "--listen", "127.0.0.1:0"])
        .env("RUST_LOG", "info")
        .env("NO_COLOR", "1")
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = child.stderr.take().unwrap();
    let address = tokio::task::spawn_blocking(move || {
        for line in BufReader::new(stderr).lines().take(50) {
            let line = line.unwrap();
            if let Some(rest) = line.split("address=").nth(1) {
                return Some(rest.trim().to_owned());
            }
        }
        None
    });
    let address = tokio::time::timeout(std::time::Duration::from_secs(60), address)
        .await
        .expect("cablebt serve never logged its address")
        .unwrap()
        .expect("cablebt serve ended without logging its address");

    let channel = tonic::transport::Endpoint::from_shared(format!("http://{address}"))
        .unwrap()
        .connect()
        .await
        .unwrap();
    let status = tonic_health::pb::health_client::HealthClient::new(channel)
        .check(tonic_health::pb::HealthCheckRequest {
            service: "cablebt.v1.SkillServer".into(),
        })
        .await
        .unwrap()
        .into_inner()
        .status();
    child.kill().unwrap();
    child.wait().unwrap();
    assert_eq!(
        status,
        tonic_health::pb::health_check_response::ServingStatus::Serving
    );
}

/// Every shipped task file reads through the one task-file reader and survives
/// the trip to the wire and back unchanged (the file format and the API carry
/// the same task).
#[test]
fn every_shipped_task_reads_and_round_trips_through_the_wire() {
    let mut files = vec![repo("examples/task.json")];
    if let Ok(entries) = std::fs::read_dir(repo("boards")) {
        files.extend(
            entries
                .filter_map(Result::ok)
                .map(|e| e.path())
                .filter(|p| p.extension().is_some_and(|x| x == "json")),
        );
    }
    assert!(files.len() >= 7, "{files:?}");
    for file in files {
        let task = cablebt_core::taskfile::read_task_file(&file)
            .unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        let wire = cablebt::convert::task_to_proto(&task);
        let back = cablebt::convert::task_from_proto(&wire)
            .unwrap_or_else(|e| panic!("{}: {e:?}", file.display()));
        assert_eq!(back, task, "{} changes on the wire", file.display());
    }
}

/// The baseline without tactile sensing runs the example on the simulated cell
/// to the referee's verdict; the open-loop trees never read a tactile state
/// (the cell has none: a read would fail the tree with a tactile error).
#[test]
fn run_no_tactile_runs_the_baseline_to_the_referees_verdict() {
    let example = repo("examples/task.json");
    let dir = std::env::temp_dir().join(format!("cablebt-cli-history-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let history = dir.join("history.jsonl");
    let out = cablebt(&[
        "run",
        example.to_str().unwrap(),
        "--no-tactile",
        "--seed",
        "1",
        "--history-json",
        history.to_str().unwrap(),
    ]);
    let stdout = text(&out.stdout);
    println!("{stdout}");
    assert!(out.status.success(), "stderr: {}", text(&out.stderr));
    assert!(
        stdout.contains("baseline without tactile sensing"),
        "{stdout}"
    );
    assert!(stdout.contains("referee (physical state only"), "{stdout}");
    assert!(stdout.contains("\ntask: "), "{stdout}");
    assert!(
        !stdout.contains("Tactile"),
        "a baseline tree read touch: {stdout}"
    );
    // The physical history, a snapshot a line, in time order, as many as the
    // referee recorded.
    let lines: Vec<serde_json::Value> = std::fs::read_to_string(&history)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert!(
        stdout.contains(&format!("history: {} snapshots written", lines.len())),
        "{stdout}"
    );
    assert!(lines.len() > 10, "{} snapshots", lines.len());
    let times: Vec<f64> = lines
        .iter()
        .map(|v| v["time_s"].as_f64().unwrap())
        .collect();
    assert!(times.windows(2).all(|w| w[0] < w[1]), "{times:?}");
    assert!(
        lines[0]["cable_centreline_in_board_m"]
            .as_array()
            .unwrap()
            .len()
            > 10
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn validate_takes_a_params_file_and_names_a_bad_key() {
    let example = repo("examples/task.json");
    let dir = std::env::temp_dir().join(format!("cablebt-cli-params-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let params = dir.join("params.toml");
    std::fs::write(&params, "[follow]\ngrip_force_n = \"firm\"\n").unwrap();
    let out = cablebt(&[
        "validate",
        example.to_str().unwrap(),
        "--params",
        params.to_str().unwrap(),
    ]);
    let stderr = text(&out.stderr);
    assert!(!out.status.success());
    assert!(stderr.contains("params.follow.grip_force_n"), "{stderr}");
    let out = cablebt(&["validate", example.to_str().unwrap(), "--no-tactile"]);
    assert!(out.status.success(), "stderr: {}", text(&out.stderr));
    let _ = std::fs::remove_dir_all(&dir);
}
