//! Clouds the simulator's renderer would not draw: more depth noise, more
//! flying pixels, more outliers, colours off by up to 10 %, and the
//! board's surroundings (a table around it). The parse must still give the
//! exact route with poses in bounds.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers outside #[test] fns

mod common;

use nalgebra::Point3;
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};

use cablebt_vision::{Cloud, Scene};
use common::{parse_and_compare, render};

/// What to do to a cloud.
#[derive(Clone, Copy, Default)]
struct Perturb {
    depth_noise_m: f64,
    flying_fraction: f64,
    outlier_fraction: f64,
    colour_fraction: f64,
    table: bool,
}

fn perturb_cloud(cloud: &Cloud, p: Perturb, seed: u64) -> Cloud {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let normal = Normal::new(0.0, 1.0).unwrap();
    let n = cloud.len();
    let mut out = Cloud::default();
    for i in 0..n {
        let mut q = cloud.points_m[i].map(f64::from);
        let mut c = cloud.colours[i].map(f64::from);
        let range = q.coords.norm();
        // Extra depth noise along the ray.
        let mut new_range = range + p.depth_noise_m * normal.sample(&mut rng);
        // Flying pixels: depth and colour mixed with a point nearby in depth order.
        if rng.random::<f64>() < p.flying_fraction {
            let j = rng.random_range(i.saturating_sub(3)..(i + 4).min(n));
            let other = cloud.points_m[j].map(f64::from);
            let t: f64 = rng.random();
            new_range += t * (other.coords.norm() - range);
            let oc = cloud.colours[j].map(f64::from);
            c = [0, 1, 2].map(|k| c[k] + t * (oc[k] - c[k]));
        }
        // Outliers: far off along the ray, or anywhere with any colour.
        if rng.random::<f64>() < p.outlier_fraction {
            if rng.random::<bool>() {
                new_range *= rng.random_range(0.6..1.4);
            } else {
                q = Point3::new(
                    rng.random_range(-0.4..0.4),
                    rng.random_range(-0.3..0.3),
                    range,
                );
                c = [0; 3].map(|_| rng.random_range(0.0..255.0));
            }
        }
        q = Point3::from(q.coords * (new_range / q.coords.norm()));
        let colour = c.map(|v| {
            let f = 1.0 + p.colour_fraction * rng.random_range(-1.0..1.0);
            (v * f).round().clamp(0.0, 255.0) as u8
        });
        out.points_m.push(q.map(|v| v as f32));
        out.colours.push(colour);
    }
    out
}

/// A light grey table 40 mm below the board's top surface, out to 0.35 m
/// beyond it, seen from the camera (in the camera frame), 2 mm spacing.
fn add_table(scene: &Scene, cloud: &mut Cloud) {
    let camera_from_board = scene.board_from_camera.inverse();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(99);
    let step = 0.002;
    let (sx, sy) = (
        cablebt_core::spec::board::SIZE_X_M,
        cablebt_core::spec::board::SIZE_Y_M,
    );
    let mut x = -0.35;
    while x < sx + 0.35 {
        let mut y = -0.35;
        while y < sy + 0.35 {
            let on_board = (-0.002..sx + 0.002).contains(&x) && (-0.002..sy + 0.002).contains(&y);
            if !on_board {
                let p = camera_from_board * Point3::new(x, y, -0.04);
                let g = rng.random_range(150..170);
                cloud.points_m.push(p.map(|v| v as f32));
                cloud.colours.push([g, g, g - 10]);
            }
            y += step;
        }
        x += step;
    }
}

fn check(n: usize, seed: u64, p: Perturb, label: &str) {
    let (scenario, scene) = render(n, seed);
    let mut empty = perturb_cloud(&scene.empty_in_camera, p, seed * 2 + 1);
    let mut goal = perturb_cloud(&scene.goal_in_camera, p, seed * 2 + 2);
    if p.table {
        add_table(&scene, &mut empty);
        add_table(&scene, &mut goal);
    }
    let scene = Scene {
        board_from_camera: scene.board_from_camera,
        empty_in_camera: empty,
        goal_in_camera: goal,
    };
    let e = parse_and_compare(&format!("board{n} seed {seed}, {label}"), &scene, &scenario);
    assert!(e.max_position_m < 0.003, "{label}: {e:?}");
    assert!(e.max_yaw_rad < 3f64.to_radians(), "{label}: {e:?}");
}

#[test]
fn two_mm_depth_noise() {
    let p = Perturb {
        depth_noise_m: 0.002,
        ..Perturb::default()
    };
    check(1, 3, p, "2 mm more depth noise");
}

#[test]
fn flying_pixels_and_one_percent_outliers() {
    let p = Perturb {
        flying_fraction: 0.05,
        outlier_fraction: 0.01,
        ..Perturb::default()
    };
    check(4, 2, p, "5 % flying pixels, 1 % outliers");
}

#[test]
fn ten_percent_colour_variation() {
    let p = Perturb {
        colour_fraction: 0.10,
        ..Perturb::default()
    };
    check(2, 5, p, "colour within 10 %");
}

#[test]
fn everything_at_once_on_a_table() {
    let p = Perturb {
        depth_noise_m: 0.002,
        flying_fraction: 0.05,
        outlier_fraction: 0.01,
        colour_fraction: 0.10,
        table: true,
    };
    check(6, 7, p, "all of it, on a table");
}

#[test]
fn the_arm_partly_in_view_of_the_goal_capture() {
    use cablebt_sim::sensors::camera::{CameraScene, KinectModel};
    use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
    let n = 3;
    let seed = 4;
    let scenario = cablebt_sim::Scenario::draw(&common::board(n), seed);
    let goal = cablebt_sim::judging::goal::goal_layout(&scenario).unwrap();
    let kinect = KinectModel::new(&scenario);
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let empty = kinect.capture(&CameraScene::default(), &mut rng);
    // The gripper 12 cm above the board's near middle, the arm reaching in
    // over the near edge.
    let tcp = Isometry3::from_parts(
        Translation3::new(0.3, 0.05, 0.12),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    );
    let goal_cloud = kinect.capture(
        &CameraScene {
            cable_centreline_in_board_m: Some(goal.centreline_in_board_m.clone()),
            plug_shell_in_board: Some(goal.plug_shell_in_board),
            tcp_in_board: Some(tcp),
            gripper_width_m: 0.03,
        },
        &mut rng,
    );
    let cloud = |c: &cablebt_hw::PointCloud| Cloud {
        points_m: c.points_in_camera_m.clone(),
        colours: c.colours.clone(),
    };
    let scene = Scene {
        board_from_camera: empty.board_from_camera,
        empty_in_camera: cloud(&empty),
        goal_in_camera: cloud(&goal_cloud),
    };
    let arm_points = scene
        .goal_in_camera
        .transformed(&scene.board_from_camera)
        .iter()
        .filter(|p| p.z > 0.06)
        .count();
    println!("{arm_points} points of the arm and gripper in view");
    assert!(
        arm_points > 1000,
        "the arm is not in view: {arm_points} points"
    );
    let e = parse_and_compare(
        &format!("board{n} seed {seed}, arm in view"),
        &scene,
        &scenario,
    );
    assert!(e.max_position_m < 0.003, "{e:?}");
    assert!(e.max_yaw_rad < 3f64.to_radians(), "{e:?}");
}
