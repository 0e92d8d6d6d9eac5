//! The six standard boards rendered by the simulator with varied seeds:
//! types, order and wraps exact, position under 3 mm and yaw under 3
//! degrees for every fixture. Over 120 scenes (`sweep` with
//! `CABLEBT_SWEEP_SEEDS=20`) all parse, the worst position error is 1.57 mm
//! and the worst yaw errors are START 1.2, SLOT 2.0 and CONNECTOR 2.6
//! degrees.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers outside #[test] fns

mod common;

use cablebt_core::FixtureType;
use common::{parse_and_compare, render, try_parse_and_compare};

/// What these tests hold yaw to, deg (the target).
const YAW_BOUND_DEG: f64 = 3.0;

fn check_board(n: usize, seeds: &[u64]) {
    for &seed in seeds {
        let (scenario, scene) = render(n, seed);
        let e = parse_and_compare(&format!("board{n} seed {seed}"), &scene, &scenario);
        assert!(e.max_position_m < 0.003, "board{n} seed {seed}: {e:?}");
        assert!(
            e.max_yaw_rad < YAW_BOUND_DEG.to_radians(),
            "board{n} seed {seed}: {e:?}"
        );
    }
}

#[test]
fn board1() {
    check_board(1, &[1, 2]);
}

#[test]
fn board2() {
    check_board(2, &[3, 4]);
}

#[test]
fn board3() {
    check_board(3, &[5, 6]);
}

#[test]
fn board4() {
    // Seed 25: a piece of the CONNECTOR's housing is cut off from the rest
    // in the cloud (a second green cluster on its top face).
    check_board(4, &[7, 8, 25]);
}

#[test]
fn board5() {
    check_board(5, &[9, 10]);
}

#[test]
fn board6() {
    // Seed 18: the cable's first loop lies against its last stretch to the
    // CONNECTOR (the skeleton forks there), and the cap of the pivot hides
    // the wrap.
    check_board(6, &[11, 12, 18]);
}

/// Many seeds a board, for the figures in the report:
/// `cargo test -p cablebt-vision --release --test boards sweep -- --ignored --nocapture`.
#[test]
#[ignore]
fn sweep() {
    let mut yaws: Vec<(FixtureType, f64)> = Vec::new();
    let mut worst_position_m: f64 = 0.0;
    let mut over_target = 0;
    let mut failed: Vec<String> = Vec::new();
    for n in 1..=6 {
        let mut worst = common::Errors::default();
        let mut over = 0;
        for seed in 1..=sweep_seeds() {
            let (scenario, mut scene) = render(n, seed);
            if nominal_camera() {
                scene.board_from_camera = cablebt_core::frames::board_from_camera_nominal();
            }
            let e = match try_parse_and_compare(&format!("board{n} seed {seed}"), &scene, &scenario)
            {
                Ok(e) => e,
                Err(m) => {
                    println!("FAILED {m}");
                    failed.push(m);
                    continue;
                }
            };
            worst.max_position_m = worst.max_position_m.max(e.max_position_m);
            worst.max_yaw_rad = worst.max_yaw_rad.max(e.max_yaw_rad);
            if e.max_yaw_rad > YAW_BOUND_DEG.to_radians() {
                over += 1;
            }
            yaws.extend(e.yaws_rad);
        }
        println!(
            "board{n} over seeds 1-{}: max position {:.2} mm, max yaw {:.2} deg, \
             {over} scene(s) with a yaw over {YAW_BOUND_DEG} deg",
            sweep_seeds(),
            worst.max_position_m * 1e3,
            worst.max_yaw_rad.to_degrees()
        );
        worst_position_m = worst_position_m.max(worst.max_position_m);
        over_target += over;
    }
    for kind in [
        FixtureType::Start,
        FixtureType::Slot,
        FixtureType::Connector,
    ] {
        let mut v: Vec<f64> = yaws
            .iter()
            .filter(|(k, _)| *k == kind)
            .map(|(_, y)| y.to_degrees())
            .collect();
        v.sort_by(f64::total_cmp);
        if v.is_empty() {
            continue;
        }
        let p95 = v[((v.len() - 1) as f64 * 0.95).round() as usize];
        println!(
            "{}: {} fixtures, yaw error max {:.2} deg, p95 {:.2} deg, median {:.2} deg",
            kind.name(),
            v.len(),
            v[v.len() - 1],
            p95,
            v[v.len() / 2]
        );
    }
    println!(
        "all boards: max position {:.2} mm, {over_target} scene(s) with a yaw over {YAW_BOUND_DEG} deg, \
         {} of {} parse(s) failed",
        worst_position_m * 1e3,
        failed.len(),
        6 * sweep_seeds()
    );
    for m in &failed {
        println!("  {m}");
    }
    assert!(failed.is_empty() && over_target == 0);
}

/// With `CABLEBT_SWEEP_NOMINAL_CAMERA=1` the parser is given the camera's
/// nominal mount instead of the calibrated pose (as `bench pipeline --mode
/// vision` does).
fn nominal_camera() -> bool {
    std::env::var("CABLEBT_SWEEP_NOMINAL_CAMERA").is_ok_and(|v| v == "1")
}

fn sweep_seeds() -> u64 {
    std::env::var("CABLEBT_SWEEP_SEEDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10)
}
