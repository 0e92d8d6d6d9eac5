//! The standard boards in `boards/`: each parses, passes validation and the
//! board rules, can be laid out as a goal that keeps clear of every fixture
//! and that the referee accepts, and together they vary as the paper's Fig. 8.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use cablebt_core::footprint::Footprint;
use cablebt_core::taskfile::read_task_file;
use cablebt_core::{
    FixtureType, Task, WrapDirection, cable_path_lower_bound_m, spec, validate_task,
};
use cablebt_sim::Scenario;
use cablebt_sim::WorldSnapshot;
use cablebt_sim::judging::goal::{GoalLayout, goal_layout};
use cablebt_sim::judging::referee::Referee;
use cablebt_sim::sensors::camera::fixture_solids;
use nalgebra::{Isometry3, Point2};

fn board_files() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../boards");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", dir.display()))
        .map(|e| {
            e.unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()))
                .path()
        })
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    files
}

fn boards() -> Vec<(String, Task)> {
    board_files()
        .into_iter()
        .map(|p| {
            let task = read_task_file(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            (p.display().to_string(), task)
        })
        .collect()
}

#[test]
fn there_are_six_boards_and_each_is_valid() {
    let boards = boards();
    assert_eq!(boards.len(), 6, "expected six standard boards");
    for (name, task) in &boards {
        if let Err(errors) = validate_task(task) {
            panic!("{name}: {errors:?}");
        }
        let route = &task.route;
        assert_eq!(
            route[0].kind,
            Some(FixtureType::Start),
            "{name}: first is not START"
        );
        assert_eq!(
            route.last().unwrap().kind,
            Some(FixtureType::Connector),
            "{name}: last is not CONNECTOR"
        );
        let between = route.len() - 2;
        assert!(
            (3..=6).contains(&between),
            "{name}: {between} fixtures between START and CONNECTOR"
        );
        for (i, f) in route.iter().enumerate() {
            let kind = f.kind.unwrap();
            if i > 0 && i + 1 < route.len() {
                assert!(
                    matches!(kind, FixtureType::Pivot | FixtureType::Slot),
                    "{name}: {} in the middle",
                    f.id
                );
            }
            assert_eq!(
                kind == FixtureType::Pivot,
                f.wrap.is_some(),
                "{name}: {} wrap",
                f.id
            );
            let ext = Footprint::of(kind, &f.pose).extent();
            assert!(
                ext.min_in_board.x >= 0.0
                    && ext.min_in_board.y >= 0.0
                    && ext.max_in_board.x <= spec::board::SIZE_X_M
                    && ext.max_in_board.y <= spec::board::SIZE_Y_M,
                "{name}: {} is not wholly on the board",
                f.id
            );
            for g in &route[i + 1..] {
                let other = Footprint::of(g.kind.unwrap(), &g.pose);
                assert!(
                    !Footprint::of(kind, &f.pose).overlaps(&other),
                    "{name}: {} overlaps {}",
                    f.id,
                    g.id
                );
            }
        }
        let bound = cable_path_lower_bound_m(route);
        assert!(
            bound < 0.8 * spec::cable::LENGTH_M,
            "{name}: the route's lower bound is {bound:.3} m"
        );
    }
}

#[test]
fn the_boards_vary_as_the_papers_figure_8() {
    let boards = boards();
    let wraps: BTreeSet<&str> = boards
        .iter()
        .flat_map(|(_, t)| t.route.iter().filter_map(|f| f.wrap))
        .map(|w| match w {
            WrapDirection::Ccw => "ccw",
            WrapDirection::Cw => "cw",
        })
        .collect();
    assert_eq!(wraps.len(), 2, "both wrap directions are used");
    // Slot orientations, modulo a half turn, in 10-degree bins.
    let slot_yaws: BTreeSet<i64> = boards
        .iter()
        .flat_map(|(_, t)| t.route.iter().filter(|f| f.kind == Some(FixtureType::Slot)))
        .map(|f| {
            (f.pose.yaw.rem_euclid(std::f64::consts::PI).to_degrees() / 10.0).round() as i64 % 18
        })
        .collect();
    assert!(
        slot_yaws.len() >= 4,
        "slots at only {} distinct yaws",
        slot_yaws.len()
    );
    let lengths: BTreeSet<usize> = boards.iter().map(|(_, t)| t.route.len() - 2).collect();
    assert!(lengths.len() >= 3, "route lengths {lengths:?}: too alike");
    let with_both = boards
        .iter()
        .filter(|(_, t)| {
            let w: BTreeSet<_> = t
                .route
                .iter()
                .filter_map(|f| f.wrap.map(|w| w.sign() as i64))
                .collect();
            w.len() == 2
        })
        .count();
    assert!(
        with_both >= 4,
        "only {with_both} boards use both wrap directions"
    );
}

fn goal_snapshot(goal: &GoalLayout) -> WorldSnapshot {
    WorldSnapshot {
        time_s: 0.0,
        cable_centreline_in_board_m: goal.centreline_in_board_m.clone(),
        plug_shell_in_board: goal.plug_shell_in_board,
        tcp_in_board: Isometry3::translation(0.3, 0.2, 0.25),
        gripper_width_m: 0.05,
        grasped_arc_length_m: None,
        pad_contact: Default::default(),
        protective_stop: false,
    }
}

#[test]
fn every_board_has_a_goal_layout_clear_of_the_fixtures_that_the_referee_accepts() {
    let r_cable = 0.5 * spec::cable::DIAMETER_M;
    for (name, task) in boards() {
        for seed in [1_u64, 2] {
            let scenario = Scenario::draw(&task, seed);
            let goal = goal_layout(&scenario).unwrap_or_else(|e| panic!("{name} seed {seed}: {e}"));
            assert!(
                goal.taut_length_m <= 0.90,
                "{name}: the taut route is {:.3} m",
                goal.taut_length_m
            );
            let c = &goal.centreline_in_board_m;
            let length: f64 = c.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
            assert!(
                (length - spec::cable::LENGTH_M).abs() < 5e-4,
                "{name}: goal is {length:.4} m"
            );
            // Clear of every fixture solid (the first 3 mm leave the clamp's face).
            let solids: Vec<_> = scenario
                .fixtures
                .iter()
                .enumerate()
                .flat_map(|(i, f)| fixture_solids(f, i))
                .collect();
            let mut s = 0.0;
            for (k, p) in c.iter().enumerate() {
                if k > 0 {
                    s += (c[k] - c[k - 1]).norm();
                }
                if s < 0.003 {
                    continue;
                }
                for solid in &solids {
                    let d = solid.distance_to_point_in_board(p);
                    assert!(
                        d > r_cable - 1e-4,
                        "{name}: goal node {k} is {d:.4} m from {:?}",
                        solid.part
                    );
                }
                assert!(
                    (0.0..=spec::board::SIZE_X_M).contains(&p.x)
                        && (0.0..=spec::board::SIZE_Y_M).contains(&p.y),
                    "{name}: goal node {k} off the board"
                );
            }
            // It never lies across itself.
            let coarse: Vec<(f64, Point2<f64>)> = {
                let mut out = Vec::new();
                let mut s = 0.0;
                for (k, p) in c.iter().enumerate() {
                    if k > 0 {
                        s += (c[k] - c[k - 1]).norm();
                    }
                    if k % 4 == 0 {
                        out.push((s, p.xy()));
                    }
                }
                out
            };
            for (i, (si, pi)) in coarse.iter().enumerate() {
                for (sj, pj) in &coarse[i + 1..] {
                    if sj - si > 0.06 {
                        assert!(
                            (pj - pi).norm() > 2.0 * r_cable,
                            "{name}: the goal cable crosses itself"
                        );
                    }
                }
            }
            let verdict = Referee::new(&scenario).judge_task(&goal_snapshot(&goal), &[]);
            assert!(
                verdict.success,
                "{name} seed {seed}: the referee refuses the goal: {verdict:?}"
            );
        }
    }
}

#[test]
fn render_scene_writes_a_board_scene() {
    let (name, task) = boards().remove(0);
    let dir = std::env::temp_dir().join(format!("cablebt-boards-render-{}", std::process::id()));
    let report = cablebt_sim::sensors::render::render_scene(&task, 7, &dir)
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    for path in [
        &report.empty_ply,
        &report.goal_ply,
        &report.scene_json,
        &report.top_view_png,
    ] {
        assert!(path.exists(), "{} missing", path.display());
    }
    assert!(
        report.goal_points > 50_000,
        "{} points in the goal cloud",
        report.goal_points
    );
    std::fs::remove_dir_all(dir).unwrap();
}
