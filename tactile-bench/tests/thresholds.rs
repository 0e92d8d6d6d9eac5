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
