//! `cablebt demo` as a process: it runs the example board on the simulated
//! cell over gRPC and says where the run's MCAP recording and the history
//! database are; both files exist, the recording is an MCAP file.

use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

use crate::harness::temp_dir;

#[test]
fn the_demo_prints_the_result_the_verdict_and_where_the_recording_is() {
    // The demo keeps its data under ./cablebt-data, as `cablebt serve` does.
    let dir = temp_dir("demo");
    let started = Instant::now();
    let out = Command::new(env!("CARGO_BIN_EXE_cablebt"))
        .args(["demo", "--seed", "1"])
        .current_dir(&dir)
        .env("RUST_LOG", "warn")
        .output()
        .expect("the cablebt binary runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    println!("{stdout}\n({:.1} s wall)", started.elapsed().as_secs_f64());
    assert!(out.status.success(), "stderr: {stderr}");
    assert!(stdout.contains("result: "), "{stdout}");
    assert!(
        stdout.contains("referee (physical state only):"),
        "{stdout}"
    );
    let path_after = |prefix: &str| -> PathBuf {
        let line = stdout
            .lines()
            .find_map(|l| l.strip_prefix(prefix))
            .unwrap_or_else(|| panic!("no {prefix:?} line in: {stdout}"));
        PathBuf::from(line.split(" (").next().unwrap().trim())
    };
    let recording = path_after("recording: ");
    let history = path_after("history: ");
    assert!(recording.is_absolute(), "{}", recording.display());
    assert!(
        recording.starts_with(std::fs::canonicalize(&dir).unwrap()),
        "{} is not under the demo's folder",
        recording.display()
    );
    assert_eq!(recording.extension().and_then(|e| e.to_str()), Some("mcap"));
    let bytes = std::fs::read(&recording).unwrap();
    assert!(bytes.starts_with(b"\x89MCAP0\r\n"), "not an MCAP file");
    // A finished file ends with the magic too (summary and footer written).
    assert!(
        bytes.ends_with(b"\x89MCAP0\r\n"),
        "the recording is not finished"
    );
    assert!(history.is_file(), "{}", history.display());
    println!(
        "recording {} ({} bytes), history {}",
        recording.display(),
        bytes.len(),
        history.display()
    );
    let _ = std::fs::remove_dir_all(dir);
}
