//! The threshold calibration run on the simulated cell.
#![allow(clippy::expect_used)]

use cablebt_tactile_bench::thresholds::{
    CONTEXTS, PARAM_CHECKS, ParamValues, SIGNALS, ScriptParams, ThresholdOptions,
    calibrate_thresholds, run_episode_with,
};

/// The shipped trees' thresholds the checks name, as in trees/params.toml
/// (read as text: the bench does not depend on the skills crate).
fn shipped_params() -> ParamValues {
    let text = include_str!("../../trees/params.toml");
    let mut values = ParamValues::new();
    let mut section = String::new();
    for line in text.lines() {
        let line = line.trim();
        if let Some(name) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
            section = name.to_string();
        } else if let Some((key, value)) = line.split_once('=')
            && let Ok(v) = value.trim().parse::<f64>()
        {
            values.insert(format!("{section}.{}", key.trim()), v);
        }
    }
    values
}

/// A short calibration (a few episodes) runs without protective stops, every
/// episode records every context, and the report has a row per signal and a
/// row per tree threshold.
#[test]
fn a_short_calibration_runs_through_and_checks_the_params() {
    let task = cablebt_sim::scenario::reference_task();
    let params = shipped_params();
    assert!(PARAM_CHECKS.iter().all(|c| params.contains_key(c.key)));
    let options = ThresholdOptions {
        episodes: 2,
        seed: 1,
        ..ThresholdOptions::default()
    };
    let report = calibrate_thresholds(&task, &options, &params, &|_| {}).expect("run");
    println!("{}", report.table());
    assert!(report.all_ran_through(), "{:?}", report.invalid);
    assert_eq!(report.rows.len(), SIGNALS.len());
    assert_eq!(report.params.len(), PARAM_CHECKS.len());
    assert!(
        report
            .params
            .iter()
            .all(|r| r.value.is_some() && r.held_out == 2)
    );
    for e in &report.episodes {
        for c in CONTEXTS {
            assert!(
                e.phases.iter().any(|p| p.context == c),
                "seed {} lacks {}",
                e.seed,
                c.name()
            );
        }
    }
    let json = serde_json::to_value(&report).expect("json");
    assert!(json["params"].as_array().is_some_and(|a| !a.is_empty()));
}

/// One seeded episode runs through its quiet phases; prints each phase's
/// peaks (`SEED`, and `TRUTH` for the ground-truth touch, from the
/// environment).
#[test]
#[ignore = "a simulated episode with perception, several seconds"]
fn an_episode_runs_through_its_quiet_phases() {
    let task = cablebt_sim::scenario::reference_task();
    let truth = std::env::var("TRUTH").is_ok();
    let seed = std::env::var("SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let result = run_episode_with(&task, seed, &ScriptParams::default(), truth).expect("episode");
    for phase in &result.phases {
        let line: Vec<String> = SIGNALS
            .iter()
            .zip(&phase.peaks)
            .map(|(s, p)| format!("{} {p:.4}", s.name()))
            .collect();
        eprintln!("{}: {}", phase.context.name(), line.join(", "));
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
    let report = calibrate_thresholds(&task, &options, &shipped_params(), &|e| {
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
    assert!(report.all_ran_through(), "{:?}", report.invalid);
    assert!(report.all_pass(), "a false-trigger rate is 2 % or more");
}
