//! Scenes rendered by the simulator, and their ground truth.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

use cablebt_core::{FixtureType, Task};
use cablebt_sim::Scenario;
use cablebt_vision::{Parsed, Scene, VisionParams, parse_scene, read_scene};

/// The workspace's boards folder.
pub fn board_path(n: usize) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("boards")
        .join(format!("board{n}.json"))
}

/// The task of standard board `n`.
pub fn board(n: usize) -> Task {
    cablebt_core::taskfile::read_task_file(&board_path(n)).unwrap()
}

/// Renders board `n` with `seed` into a temporary folder (as `cablebt sim
/// render` does) and reads it back.
pub fn render(n: usize, seed: u64) -> (Scenario, Scene) {
    let scenario = Scenario::draw(&board(n), seed);
    let dir = std::env::temp_dir().join(format!(
        "cablebt-vision-{}-b{n}-s{seed}-{:?}",
        std::process::id(),
        std::thread::current().id()
    ));
    cablebt_sim::sensors::render::render_scenario(&scenario, &dir).unwrap();
    let scene = read_scene(&dir).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    (scenario, scene)
}

/// Worst errors of a parse against the scenario's actual fixtures.
#[derive(Debug, Clone, Default)]
pub struct Errors {
    pub max_position_m: f64,
    pub max_yaw_rad: f64,
    /// Every yawed fixture's yaw error, rad, with its type.
    pub yaws_rad: Vec<(FixtureType, f64)>,
}

fn angle_diff(a: f64, b: f64) -> f64 {
    (a - b + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
}

/// Checks types, order and wraps exactly and returns the pose errors.
pub fn compare(parsed: &Parsed, scenario: &Scenario) -> Result<Errors, String> {
    let route = &parsed.task.route;
    let truth = &scenario.fixtures;
    let kinds: Vec<_> = route.iter().map(|f| f.kind).collect();
    let true_kinds: Vec<_> = truth.iter().map(|f| Some(f.kind)).collect();
    if kinds != true_kinds {
        return Err(format!("types/order {kinds:?}, truth {true_kinds:?}"));
    }
    let mut e = Errors::default();
    for (f, t) in route.iter().zip(truth) {
        println!(
            "  {}: parsed ({:.4}, {:.4}, {:+.2} deg) truth ({:.4}, {:.4}, {:+.2} deg)",
            t.id,
            f.pose.x,
            f.pose.y,
            f.pose.yaw.to_degrees(),
            t.actual_pose.x,
            t.actual_pose.y,
            t.actual_pose.yaw.to_degrees()
        );
        let d =
            ((f.pose.x - t.actual_pose.x).powi(2) + (f.pose.y - t.actual_pose.y).powi(2)).sqrt();
        e.max_position_m = e.max_position_m.max(d);
        if t.kind == FixtureType::Pivot {
            if f.wrap != t.wrap {
                return Err(format!("{}: wrap {:?}, truth {:?}", t.id, f.wrap, t.wrap));
            }
        } else {
            let y = angle_diff(f.pose.yaw, t.actual_pose.yaw).abs();
            e.max_yaw_rad = e.max_yaw_rad.max(y);
            e.yaws_rad.push((t.kind, y));
        }
    }
    Ok(e)
}

/// Parses and compares, printing the figures.
pub fn parse_and_compare(label: &str, scene: &Scene, scenario: &Scenario) -> Errors {
    try_parse_and_compare(label, scene, scenario).unwrap_or_else(|m| panic!("{m}"))
}

/// [`parse_and_compare`], a failed parse or a wrong route returned.
pub fn try_parse_and_compare(
    label: &str,
    scene: &Scene,
    scenario: &Scenario,
) -> Result<Errors, String> {
    let parsed = parse_scene(scene, &scenario.task.board_id, &VisionParams::default())
        .map_err(|e| format!("{label}: {e}"))?;
    let e = compare(&parsed, scenario).map_err(|m| format!("{label}: {m}"))?;
    println!(
        "{label}: max position error {:.2} mm, max yaw error {:.2} deg, {:.0} ms",
        e.max_position_m * 1e3,
        e.max_yaw_rad.to_degrees(),
        parsed.elapsed_s * 1e3
    );
    Ok(e)
}
