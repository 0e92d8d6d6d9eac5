//! One seeded Table I trial of each primitive on the simulated cell with the
//! tactile perception on its GelSight frames (never the ground-truth oracle),
//! run by command as `cablebt bench primitives` runs it, and judged by the
//! referee; and the open-loop baseline failing the insertion on the insertion's
//! seed. Each seed is one the tactile trees pass at the time of writing
//! (`cablebt bench primitives --trials 10 --seed 1 --json F` lists them per trial); a
//! change to the trees or the world that breaks one shows here.

use std::path::PathBuf;
use std::process::Command;

use cablebt::bench::Report;

/// The row's trial of `seed`, with tactile sensing or the baseline's trees.
fn trial(row: &str, seed: u64, tactile: bool) -> cablebt::bench::TrialRecord {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("primitives-sim");
    std::fs::create_dir_all(&dir).unwrap();
    let json = dir.join(format!("{row}-{seed}-{tactile}.json"));
    let seed = seed.to_string();
    let mut args = vec![
        "bench",
        "primitives",
        "--rows",
        row,
        "--trials",
        "1",
        "--threads",
        "1",
        "--seed",
        seed.as_str(),
        "--json",
        json.to_str().unwrap(),
    ];
    if !tactile {
        args.push("--no-tactile");
    }
    let out = Command::new(env!("CARGO_BIN_EXE_cablebt"))
        .args(&args)
        .env("RUST_LOG", "error")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: Report = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let trial = report.trials.into_iter().next().unwrap();
    println!(
        "{row} seed {seed} tactile {tactile}: success {}, mode {:?}, {:.1} s simulated, {:.1} s wall; {:?}; {:?}",
        trial.success,
        trial.failure_mode,
        trial.sim_time_s,
        trial.wall_time_s,
        trial.reason,
        trial.execution
    );
    trial
}

fn succeeds(row: &str, seed: u64) {
    let t = trial(row, seed, true);
    assert!(
        t.success,
        "{row} seed {seed}: {:?}; {:?}",
        t.reason, t.execution
    );
}

#[test]
fn a_follow_trial_succeeds_with_perception() {
    succeeds("follow", FOLLOW_SEED);
}

#[test]
fn a_pivot_trial_succeeds_with_perception() {
    succeeds("pivot", PIVOT_SEED);
}

#[test]
fn a_slot_trial_succeeds_with_perception() {
    succeeds("slot", SLOT_SEED);
}

#[test]
fn an_insert_trial_succeeds_with_perception_and_the_baseline_fails_it() {
    succeeds("insert", INSERT_SEED);
    let baseline = trial("insert", INSERT_SEED, false);
    assert!(
        !baseline.success,
        "the open-loop baseline inserted the keyed plug: {:?}",
        baseline.execution
    );
}

const FOLLOW_SEED: u64 = 2;
const PIVOT_SEED: u64 = 4;
const SLOT_SEED: u64 = 4;
const INSERT_SEED: u64 = 10;
