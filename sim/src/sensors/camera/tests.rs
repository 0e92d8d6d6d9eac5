//! Unit tests of the Kinect model.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::query::{Ray, RayCast};
use parry3d_f64::shape::{Capsule, Cylinder};
use rand::Rng;

use cablebt_core::FixtureType;

use super::solids::*;
use super::*;

#[test]
fn closed_form_cylinder_hits_agree_with_parry() {
    use rand::SeedableRng;
    let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
    let cylinder = Cylinder::new(0.06, 0.035);
    let mut hits = 0;
    for _ in 0..20_000 {
        let origin = Point3::new(
            rng.random_range(-0.3..0.3),
            rng.random_range(-0.3..0.3),
            rng.random_range(-0.3..0.3),
        );
        let target = Point3::new(
            rng.random_range(-0.05..0.05),
            rng.random_range(-0.08..0.08),
            rng.random_range(-0.05..0.05),
        );
        let ray = Ray::new(origin, (target - origin) * rng.random_range(0.5..2.0));
        if origin.x * origin.x + origin.z * origin.z <= 0.035 * 0.035 && origin.y.abs() <= 0.06 {
            assert_eq!(cylinder_ray(&cylinder, &ray), Some(0.0));
            continue;
        }
        let ours = cylinder_ray(&cylinder, &ray);
        let theirs = cylinder.cast_local_ray(&ray, f64::MAX, true);
        let scale = ray.dir.norm();
        let rim_distance = |t: f64| {
            let p = ray.point_at(t);
            let side = ((p.x * p.x + p.z * p.z).sqrt() - 0.035).abs();
            let cap = (p.y.abs() - 0.06).abs();
            (side, cap)
        };
        if let Some(t) = ours {
            // On the surface: on the side within the caps, or on a cap.
            let p = ray.point_at(t);
            let (side, cap) = rim_distance(t);
            assert!(
                (side < 1e-9 && p.y.abs() <= 0.06 + 1e-9)
                    || (cap < 1e-9 && (p.x * p.x + p.z * p.z).sqrt() <= 0.035 + 1e-9),
                "{ray:?}: {t} is off the surface"
            );
        }
        match (ours, theirs) {
            (Some(a), Some(b)) => {
                hits += 1;
                // parry's GJK cast stops within its tolerance.
                assert!((a - b).abs() * scale < 1e-3, "{ray:?}: {a} vs {b}");
            }
            (None, None) => {}
            // Grazing rays may fall either side of the rim.
            (a, b) => {
                let (side, cap) = rim_distance(a.or(b).unwrap_or(0.0));
                assert!(side.min(cap) < 1e-3, "{ray:?}: {a:?} vs {b:?}");
            }
        }
    }
    assert!(hits > 5_000, "only {hits} hits");
}
use crate::judging::goal::tests::nominal_scenario;
use cablebt_core::{Fixture, Pose2D, Task, WrapDirection};
use rand::SeedableRng;

fn fixture(id: &str, kind: FixtureType, x: f64, y: f64, yaw: f64) -> Fixture {
    Fixture {
        id: id.into(),
        kind: Some(kind),
        pose: Pose2D { x, y, yaw },
        wrap: (kind == FixtureType::Pivot).then_some(WrapDirection::Ccw),
    }
}

fn small_scenario() -> Scenario {
    nominal_scenario(Task {
        board_id: "t".into(),
        route: vec![
            fixture("s", FixtureType::Start, 0.05, 0.2, 0.0),
            fixture("p", FixtureType::Pivot, 0.2, 0.3, 0.0),
            fixture("l", FixtureType::Slot, 0.35, 0.2, 0.3),
            fixture("c", FixtureType::Connector, 0.5, 0.2, 0.0),
        ],
    })
}

fn to_board(cloud: &PointCloud, true_pose: &Isometry3<f64>) -> Vec<(Point3<f64>, [u8; 3])> {
    cloud
        .points_in_camera_m
        .iter()
        .zip(&cloud.colours)
        .map(|(p, c)| (true_pose * p.cast::<f64>(), *c))
        .collect()
}

#[test]
fn board_points_lie_on_the_board_with_spec_noise() {
    let scenario = small_scenario();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
    let cloud = capture(&scenario, &CameraScene::default(), &mut rng);
    let pts = to_board(&cloud, &scenario.board_from_camera_true);
    // Board pixels: 0.6 x 0.45 m at 2 mm a pixel is about 67 500 points.
    let board: Vec<f64> = pts
        .iter()
        .filter(|(p, c)| {
            c.iter().all(|&v| v < 60) && p.x > 0.02 && p.x < 0.58 && p.y > 0.02 && p.y < 0.43
        })
        .map(|(p, _)| p.z)
        .filter(|z| z.abs() < 0.01)
        .collect();
    assert!(board.len() > 55_000, "only {} board points", board.len());
    let mean = board.iter().sum::<f64>() / board.len() as f64;
    let sd = (board.iter().map(|z| (z - mean).powi(2)).sum::<f64>() / board.len() as f64).sqrt();
    assert!(mean.abs() < 2e-4, "board mean z {mean}");
    assert!((sd - 0.0015).abs() < 0.0003, "board z sigma {sd}");
    assert_eq!(
        cloud.board_from_camera,
        scenario.board_from_camera_calibrated
    );
}

#[test]
fn pivot_cap_is_seen_at_its_height_in_its_colour() {
    let scenario = small_scenario();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(2);
    let cloud = capture(&scenario, &CameraScene::default(), &mut rng);
    let pts = to_board(&cloud, &scenario.board_from_camera_true);
    let yellow: Vec<&Point3<f64>> = pts
        .iter()
        .filter(|(_, c)| c[0] > 200 && c[1] > 170 && c[2] < 70)
        .map(|(p, _)| p)
        .filter(|p| (p.z - 0.040).abs() < 0.006)
        .collect();
    // Cap area pi r^2 = 452 mm^2 at 4 mm^2 a pixel: about 110 points.
    assert!(yellow.len() > 80, "{} cap points", yellow.len());
    let cx = yellow.iter().map(|p| p.x).sum::<f64>() / yellow.len() as f64;
    let cy = yellow.iter().map(|p| p.y).sum::<f64>() / yellow.len() as f64;
    assert!(
        (cx - 0.2).abs() < 0.002 && (cy - 0.3).abs() < 0.002,
        "cap at {cx} {cy}"
    );
}

#[test]
fn cable_shows_white_and_occludes_the_board() {
    let scenario = small_scenario();
    let model = KinectModel::new(&scenario);
    let line: Vec<Point3<f64>> = (0..=100)
        .map(|k| Point3::new(0.1 + 0.003 * f64::from(k), 0.1, 0.002))
        .collect();
    let scene = CameraScene {
        cable_centreline_in_board_m: Some(line),
        ..CameraScene::default()
    };
    let image = model.render_depth(&scene);
    let cable_px = image
        .part
        .iter()
        .filter(|p| **p == Some(Part::Cable))
        .count();
    // 0.3 m x 4 mm at 2 mm a pixel: about 300 pixels.
    assert!((200..500).contains(&cable_px), "{cable_px} cable pixels");
    let empty = model.render_depth(&CameraScene::default());
    assert_eq!(
        empty
            .part
            .iter()
            .filter(|p| **p == Some(Part::Cable))
            .count(),
        0
    );
}

#[test]
fn gripper_above_the_board_hides_what_is_under_it() {
    let scenario = small_scenario();
    let model = KinectModel::new(&scenario);
    let tcp = Isometry3::from_parts(
        Translation3::new(0.2, 0.3, 0.06),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    );
    let scene = CameraScene {
        tcp_in_board: Some(tcp),
        gripper_width_m: 0.02,
        ..CameraScene::default()
    };
    let image = model.render_depth(&scene);
    let seen_pivot = image
        .part
        .iter()
        .filter(|p| **p == Some(Part::Fixture(1)))
        .count();
    let seen_gripper = image
        .part
        .iter()
        .filter(|p| matches!(p, Some(Part::Gripper | Part::Arm)))
        .count();
    assert!(seen_gripper > 1000, "{seen_gripper} gripper and arm pixels");
    assert_eq!(
        seen_pivot, 0,
        "the pivot under the gripper should be hidden"
    );
}

#[test]
fn closed_form_capsule_cast_agrees_with_parry() {
    let capsule = Capsule::new(
        Point3::new(0.0, 0.0, 0.0),
        Point3::new(0.03, 0.01, -0.02),
        0.002,
    );
    let mut hits = 0;
    for i in 0..40 {
        for j in 0..40 {
            let origin = Point3::new(
                -0.01 + 0.001 * f64::from(i),
                -0.01 + 0.0006 * f64::from(j),
                0.5,
            );
            let ray = Ray::new(origin, Vector3::new(0.05, 0.01, -1.0));
            let ours = capsule_ray(&capsule, &ray);
            let theirs = capsule.cast_local_ray(&ray, 10.0, true);
            assert_eq!(
                ours.is_some(),
                theirs.is_some(),
                "ray {i} {j}: {ours:?} vs {theirs:?}"
            );
            if let (Some(a), Some(b)) = (ours, theirs) {
                hits += 1;
                assert!((a - b).abs() < 1e-7, "ray {i} {j}: {a} vs {b}");
            }
        }
    }
    assert!(hits > 20, "only {hits} rays hit");
}

#[test]
fn capture_is_deterministic_for_a_seed() {
    let scenario = small_scenario();
    let a = capture(
        &scenario,
        &CameraScene::default(),
        &mut rand_pcg::Pcg64::seed_from_u64(7),
    );
    let b = capture(
        &scenario,
        &CameraScene::default(),
        &mut rand_pcg::Pcg64::seed_from_u64(7),
    );
    assert_eq!(a, b);
}

#[test]
fn flying_pixels_mix_depth_and_colour_at_fixture_edges() {
    let scenario = small_scenario();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
    let cloud = capture(&scenario, &CameraScene::default(), &mut rng);
    let pts = to_board(&cloud, &scenario.board_from_camera_true);
    let palette = [
        spec::board::COLOUR,
        spec::start::COLOUR,
        spec::pivot::COLOUR,
        spec::slot::COLOUR,
        spec::connector::COLOUR,
    ];
    // A true surface shows a palette colour (noise sigma 2); a flying pixel
    // mixes a fixture's colour with the board's and floats between them.
    let mixed: Vec<&Point3<f64>> = pts
        .iter()
        .filter(|(_, c)| {
            palette.iter().all(|q| {
                (0..3)
                    .map(|k| (f64::from(c[k]) - f64::from(q[k])).abs())
                    .fold(0.0, f64::max)
                    > 15.0
            })
        })
        .map(|(p, _)| p)
        .collect();
    assert!(mixed.len() > 40, "only {} flying pixels", mixed.len());
    let between = mixed.iter().filter(|p| p.z > 0.003 && p.z < 0.037).count();
    assert!(
        between * 10 > mixed.len() * 8,
        "{between} of {} mixed points float between fixture tops and board",
        mixed.len()
    );
}

/// Wall-clock timing of captures, for the README's figures:
/// `cargo test --release -p cablebt-sim --lib capture_timing -- --ignored --nocapture`.
#[cfg(test)]
mod timing {
    use super::*;
    use rand::SeedableRng;

    #[test]
    #[ignore]
    fn capture_timing() {
        let task = cablebt_core::taskfile::read_task_file(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../boards/board4.json"
        )))
        .unwrap();
        let scenario = Scenario::draw(&task, 1);
        let goal = crate::judging::goal::goal_layout(&scenario).unwrap();
        let scene = CameraScene {
            cable_centreline_in_board_m: Some(goal.centreline_in_board_m.clone()),
            plug_shell_in_board: Some(goal.plug_shell_in_board),
            tcp_in_board: Some(Isometry3::from_parts(
                Translation3::new(0.3, 0.2, 0.08),
                UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
            )),
            gripper_width_m: 0.02,
        };
        let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
        let t0 = std::time::Instant::now();
        let model = KinectModel::new(&scenario);
        let t1 = std::time::Instant::now();
        let n = 10;
        let mut points = 0;
        for _ in 0..n {
            points = model.capture(&scene, &mut rng).points_in_camera_m.len();
        }
        let t2 = std::time::Instant::now();
        for (what, sc) in [
            ("nothing", CameraScene::default()),
            (
                "cable",
                CameraScene {
                    plug_shell_in_board: None,
                    tcp_in_board: None,
                    ..scene.clone()
                },
            ),
            (
                "gripper",
                CameraScene {
                    cable_centreline_in_board_m: None,
                    plug_shell_in_board: None,
                    ..scene.clone()
                },
            ),
        ] {
            let t = std::time::Instant::now();
            let _ = model.render_depth(&sc);
            let t_depth = t.elapsed();
            let t = std::time::Instant::now();
            let _ = model.capture(&sc, &mut rng);
            println!(
                "{what}: depth {:.1} ms, capture {:.1} ms",
                t_depth.as_secs_f64() * 1e3,
                t.elapsed().as_secs_f64() * 1e3
            );
        }
        let one_shot = {
            let t = std::time::Instant::now();
            let _ = capture(&scenario, &scene, &mut rng);
            t.elapsed()
        };
        println!(
            "static scene {:.1} ms; capture with cable ({} nodes), plug and gripper {:.1} ms ({} points); one-shot capture() {:.1} ms",
            (t1 - t0).as_secs_f64() * 1e3,
            goal.centreline_in_board_m.len(),
            (t2 - t1).as_secs_f64() * 1e3 / f64::from(n),
            points,
            one_shot.as_secs_f64() * 1e3
        );
    }
}
