//! The simulated Azure Kinect (NFOV): coloured point clouds of the board.
//!
//! One ray a pixel of a 640 x 576 pinhole is cast from the camera's TRUE pose
//! against the board, every fixture's spec shape at its actual pose, the cable
//! (a swept tube: one capsule a centreline segment), the plug's two boxes and the
//! gripper and arm where they are in view. The nearest hit of each ray wins
//! (occlusion); rays that hit nothing give no point. Then the sensor's artefacts:
//! flying pixels at depth edges (depth and colour mixed between the two sides),
//! 0.5 % outliers, depth noise sigma 1.5 mm along the ray and a little colour
//! noise. The cloud is in the true camera frame C, and it reports the CALIBRATED
//! camera pose (`Scenario::board_from_camera_calibrated`), as a real cell's
//! calibration would.
//!
//! Rays are not tested against every solid: each solid's bounding box is
//! projected into the image and only the pixels it covers are cast against it,
//! into a depth buffer. The static part (board and fixtures) is rendered once per
//! scenario by [`KinectModel::new`]; a capture copies it and adds the cable, plug
//! and gripper.
//!
//! Parts: [`solids`] (the scene's coloured convex solids and their closed-form
//! ray casts), [`projection`] (pinhole and orthographic projections, the depth
//! buffer), and this module (the Kinect model and its artefacts).

pub mod projection;
pub mod solids;
#[cfg(test)]
mod tests;

use nalgebra::{Isometry3, Point3};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

use cablebt_core::spec;
use cablebt_hw::PointCloud;

use crate::snapshot::Scenario;

pub use projection::{DepthImage, Projection};
pub use solids::{
    Part, Primitive, Solid, board_solid, cable_solids, dynamic_solids, fixture_solids,
    gripper_solids, plug_solids, static_solids,
};

/// What moves in front of the camera, beside the static board and fixtures.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CameraScene {
    /// The cable's centreline from the clamp exit to the plug, in B, m; `None`
    /// leaves the cable out (the board without the cable).
    pub cable_centreline_in_board_m: Option<Vec<Point3<f64>>>,
    /// The plug's shell frame in B (see `WorldSnapshot::plug_shell_in_board`);
    /// `None` leaves the plug out.
    pub plug_shell_in_board: Option<Isometry3<f64>>,
    /// The TCP frame in B; `None` when the arm is parked out of view.
    pub tcp_in_board: Option<Isometry3<f64>>,
    /// Opening between the fingers, m.
    pub gripper_width_m: f64,
}

impl CameraScene {
    /// The scene of a [`crate::WorldSnapshot`]: its cable, plug and gripper.
    pub fn from_snapshot(snapshot: &crate::WorldSnapshot) -> Self {
        Self {
            cable_centreline_in_board_m: Some(snapshot.cable_centreline_in_board_m.clone()),
            plug_shell_in_board: Some(snapshot.plug_shell_in_board),
            tcp_in_board: Some(snapshot.tcp_in_board),
            gripper_width_m: snapshot.gripper_width_m,
        }
    }
}

/// The simulated Kinect of one scenario, with the static scene rendered once.
#[derive(Debug, Clone)]
pub struct KinectModel {
    projection: Projection,
    camera_from_board_true: Isometry3<f64>,
    board_from_camera_calibrated: Isometry3<f64>,
    static_image: DepthImage,
}

impl KinectModel {
    /// Renders the board and fixtures of `scenario` from the camera's true pose.
    pub fn new(scenario: &Scenario) -> Self {
        let projection = Projection::kinect_nfov();
        let (w, h) = projection.size();
        let camera_from_board_true = scenario.board_from_camera_true.inverse();
        let mut static_image = DepthImage::empty(w, h);
        static_image.splat(
            &projection,
            &camera_from_board_true,
            &static_solids(scenario),
        );
        Self {
            projection,
            camera_from_board_true,
            board_from_camera_calibrated: scenario.board_from_camera_calibrated,
            static_image,
        }
    }

    /// The noise-free depth image of the scene (static part plus `scene`).
    pub fn render_depth(&self, scene: &CameraScene) -> DepthImage {
        let mut image = self.static_image.clone();
        image.splat(
            &self.projection,
            &self.camera_from_board_true,
            &dynamic_solids(scene),
        );
        image
    }

    /// One coloured point cloud of the scene with the sensor's artefacts. The
    /// cloud's `stamp_s` is 0; the caller that knows the time sets it.
    pub fn capture(&self, scene: &CameraScene, rng: &mut rand_pcg::Pcg64) -> PointCloud {
        let image = self.render_depth(scene);
        let points = sensor_points(&self.projection, &image, rng);
        let (points_in_camera_m, colours) = points.into_iter().unzip();
        PointCloud {
            stamp_s: 0.0,
            points_in_camera_m,
            colours,
            board_from_camera: self.board_from_camera_calibrated,
        }
    }
}

/// Turns a noise-free depth image into the points a Kinect would report.
fn sensor_points(
    projection: &Projection,
    image: &DepthImage,
    rng: &mut rand_pcg::Pcg64,
) -> Vec<(Point3<f32>, [u8; 3])> {
    use spec::kinect::{DEPTH_NOISE_SIGMA_M, OUTLIER_FRACTION};
    use spec::kinect_model::*;
    let (w, h) = (image.width as usize, image.height as usize);
    let mut out = Vec::with_capacity(w * h);
    for j in 0..h {
        for i in 0..w {
            let index = j * w + i;
            let mut depth = image.depth_m[index];
            if !depth.is_finite() {
                continue;
            }
            let mut colour = image.colour[index].map(f64::from);
            // The neighbour across the largest depth step, if it is an edge.
            let neighbours = [
                (i > 0).then(|| index - 1),
                (i + 1 < w).then(|| index + 1),
                (j > 0).then(|| index - w),
                (j + 1 < h).then(|| index + w),
            ];
            let edge = neighbours
                .into_iter()
                .flatten()
                .filter(|&n| image.depth_m[n].is_finite())
                .map(|n| (n, (image.depth_m[n] - depth).abs()))
                .filter(|&(_, step)| step > FLYING_PIXEL_EDGE_M)
                .max_by(|a, b| a.1.total_cmp(&b.1));
            if let Some((n, _)) = edge
                && rng.random::<f64>() < FLYING_PIXEL_PROBABILITY
            {
                let t: f64 = rng.random();
                depth += t * (image.depth_m[n] - depth);
                let other = image.colour[n].map(f64::from);
                colour = [0, 1, 2].map(|c| colour[c] + t * (other[c] - colour[c]));
            }
            // Pixel coordinates are below 2^16, exact in u32.
            let (_, dir) = projection.ray(i as u32, j as u32);
            let mut range = depth * dir.norm();
            if rng.random::<f64>() < OUTLIER_FRACTION {
                let (lo, hi) = OUTLIER_RANGE_FACTOR;
                range *= rng.random_range(lo..hi);
            }
            let noise: f64 = StandardNormal.sample(rng);
            range += DEPTH_NOISE_SIGMA_M * noise;
            if !(MIN_RANGE_M..=MAX_RANGE_M).contains(&range) {
                continue;
            }
            let p = dir.normalize() * range;
            let rgb = colour.map(|c| {
                let n: f64 = StandardNormal.sample(rng);
                // Clamped into [0, 255] before the cast.
                (c + COLOUR_NOISE_SIGMA * n).round().clamp(0.0, 255.0) as u8
            });
            // Metres in f32: sub-micrometre resolution at these ranges.
            out.push((Point3::new(p.x as f32, p.y as f32, p.z as f32), rgb));
        }
    }
    out
}

/// Captures one coloured point cloud of `scene` in `scenario`: the simulated
/// Kinect's one-shot entry point (renders the static scene each call; keep a
/// [`KinectModel`] to capture repeatedly).
pub fn capture(scenario: &Scenario, scene: &CameraScene, rng: &mut rand_pcg::Pcg64) -> PointCloud {
    KinectModel::new(scenario).capture(scene, rng)
}
