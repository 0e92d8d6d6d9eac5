//! The threshold calibration run's episode on the simulated cell.
#![allow(clippy::expect_used)]

use cablebt_tactile_bench::thresholds::{SIGNALS, run_episode_with};

/// One seeded episode runs through its quiet phases; prints each phase's peaks.
#[test]
#[ignore = "a simulated episode with perception, about 10 s"]
fn an_episode_runs_through_its_quiet_phases() {
    let task = cablebt_sim::scenario::reference_task();
    let truth = std::env::var("TRUTH").is_ok();
    let result = run_episode_with(&task, 1, truth).expect("episode");
    for (name, peaks) in &result.phases {
        let line: Vec<String> = SIGNALS
            .iter()
            .zip(peaks)
            .map(|(s, p)| format!("{} {p:.4}", s.name()))
            .collect();
        eprintln!("{name}: {}", line.join(", "));
    }
    eprintln!(
        "valid {} {:?}, {} reads, {:.1} s simulated",
        result.valid, result.note, result.reads, result.sim_time_s
    );
    assert!(result.valid, "{:?}", result.note);
}

/// The whole calibration run, as `cablebt tactile thresholds` runs it
/// (`EPISODES`, `SEED`, `JSON` from the environment; 50, 1, none by default).
#[test]
#[ignore = "the full calibration run, minutes on every core"]
fn the_calibration_run() {
    use cablebt_tactile_bench::thresholds::{ThresholdOptions, calibrate_thresholds};
    let var = |name: &str, default: u64| {
        std::env::var(name)
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(default)
    };
    let options = ThresholdOptions {
        episodes: var("EPISODES", 50) as usize,
        seed: var("SEED", 1),
        ..ThresholdOptions::default()
    };
    let task = cablebt_sim::scenario::reference_task();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let report = calibrate_thresholds(&task, &options, &|e| {
        let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        eprintln!(
            "episode {n}: seed {} valid {} {:?}",
            e.seed, e.valid, e.note
        );
    })
    .expect("run");
    println!("{}", report.table());
    if let Ok(path) = std::env::var("JSON") {
        std::fs::write(&path, serde_json::to_string_pretty(&report).expect("json")).expect("write");
    }
    assert!(report.all_pass(), "a false-trigger rate is 2 % or more");
}
