//! The Table I and Table II benchmarks by command: a trial per row runs end to
//! end, shards merge into the unsharded report, the same seed gives the same
//! report.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use cablebt::bench::Report;

fn cablebt(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cablebt"))
        .args(args)
        .env("RUST_LOG", "error")
        .output()
        .expect("the cablebt binary runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn out_dir(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn read(path: &Path) -> Report {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The report without its wall-clock times (the only thing a rerun may change).
fn without_wall_times(mut r: Report) -> Report {
    r.wall_time_s = 0.0;
    for row in &mut r.rows {
        row.median_wall_time_s = 0.0;
    }
    for t in &mut r.trials {
        t.wall_time_s = 0.0;
    }
    r
}

fn run_ok(args: &[&str]) -> String {
    let out = cablebt(args);
    assert!(
        out.status.success(),
        "{args:?}\nstdout: {}\nstderr: {}",
        text(&out.stdout),
        text(&out.stderr)
    );
    text(&out.stdout)
}

#[test]
fn bench_primitives_runs_a_trial_of_a_row_and_writes_the_json_table() {
    let dir = out_dir("bench-primitives-one");
    let json = dir.join("slot.json");
    let stdout = run_ok(&[
        "bench",
        "primitives",
        "--trials",
        "1",
        "--rows",
        "slot",
        "--seed",
        "3",
        "--max-sim-s",
        "2",
        "--json",
        json.to_str().unwrap(),
        "--trace-dir",
        dir.join("trace").to_str().unwrap(),
    ]);
    println!("{stdout}");
    assert!(stdout.contains("| primitive | successes |"), "{stdout}");
    // The trial's trace: the board, the nodes' transitions, the referee; and
    // the simulator's snapshots, one JSON object a line.
    let log = std::fs::read_to_string(dir.join("trace/slot-seed3.log")).unwrap();
    assert!(log.starts_with("board: {"), "{log}");
    assert!(log.contains("PlanSlot: Idle -> Success"), "{log}");
    assert!(log.contains("\nreferee: "), "{log}");
    let snapshots = std::fs::read_to_string(dir.join("trace/slot-seed3.jsonl")).unwrap();
    let first: serde_json::Value = serde_json::from_str(snapshots.lines().next().unwrap()).unwrap();
    assert!(first.get("tcp_in_board").is_some(), "{first}");
    assert!(stdout.contains("| slot | "), "{stdout}");
    let report = read(&json);
    assert_eq!(report.benchmark, "primitives");
    assert_eq!((report.seed, report.tactile), (3, true));
    assert_eq!(report.rows.len(), 1);
    let row = &report.rows[0];
    assert_eq!((row.name.as_str(), row.trials), ("slot", 1));
    for mode in ["A", "B", "C", "D"] {
        assert!(row.failure_modes.contains_key(mode), "{mode} missing");
    }
    let trial = &report.trials[0];
    println!(
        "trial: success {}, mode {:?}, {:.2} s simulated, {:.1} s wall; {:?}; {:?}",
        trial.success,
        trial.failure_mode,
        trial.sim_time_s,
        trial.wall_time_s,
        trial.reason,
        trial.execution
    );
    assert!(
        trial.execution.is_some(),
        "the trial never ran: {:?}",
        trial.reason
    );
    assert!(trial.sim_time_s <= 2.0 + 0.05);
    assert_eq!(
        row.successes + row.failure_modes.values().sum::<usize>(),
        1,
        "{row:?}"
    );
}

#[test]
fn bench_merge_of_two_shards_equals_the_unsharded_report_and_seeds_repeat() {
    let dir = out_dir("bench-merge");
    let path = |name: &str| dir.join(name).to_str().unwrap().to_owned();
    let sweep = |shard: &str, json: &str| {
        run_ok(&[
            "bench",
            "primitives",
            "--trials",
            "2",
            "--rows",
            "insert",
            "--seed",
            "11",
            "--max-sim-s",
            "1",
            "--shard",
            shard,
            "--json",
            &path(json),
        ])
    };
    sweep("0/1", "whole.json");
    sweep("0/2", "a.json");
    sweep("1/2", "b.json");
    let merged_out = run_ok(&[
        "bench",
        "merge",
        &path("a.json"),
        &path("b.json"),
        "--json",
        &path("merged.json"),
    ]);
    println!("{merged_out}");
    let whole = read(Path::new(&path("whole.json")));
    let merged = read(Path::new(&path("merged.json")));
    assert_eq!(merged.shards, vec![0, 1]);
    assert_eq!(merged.shard_count, 2);
    let (mut w, mut m) = (without_wall_times(whole), without_wall_times(merged));
    // The shard bookkeeping differs by construction; everything measured must not.
    m.shards = w.shards.clone();
    m.shard_count = w.shard_count;
    w.wall_time_s = 0.0;
    m.wall_time_s = 0.0;
    assert_eq!(m.trials, w.trials, "the shards ran other trials");
    assert_eq!(m.rows, w.rows);
    assert_eq!(w.trials.len(), 2);
}

#[test]
fn bench_merge_refuses_reports_of_other_sweeps() {
    let dir = out_dir("bench-merge-refused");
    let a = dir.join("a.json");
    let b = dir.join("b.json");
    for (seed, path) in [("1", &a), ("2", &b)] {
        run_ok(&[
            "bench",
            "primitives",
            "--trials",
            "1",
            "--rows",
            "insert",
            "--seed",
            seed,
            "--max-sim-s",
            "0.5",
            "--json",
            path.to_str().unwrap(),
        ]);
    }
    let out = cablebt(&["bench", "merge", a.to_str().unwrap(), b.to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(
        text(&out.stderr).contains("not shards of one sweep"),
        "{}",
        text(&out.stderr)
    );
}

#[test]
fn bench_pipeline_names_a_missing_boards_folder() {
    let out = cablebt(&[
        "bench",
        "pipeline",
        "--boards",
        "/nonexistent/boards",
        "--trials",
        "1",
    ]);
    assert!(!out.status.success());
    assert!(
        text(&out.stderr).contains("/nonexistent/boards"),
        "{}",
        text(&out.stderr)
    );
}
