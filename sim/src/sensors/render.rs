//! Rendering a board's scene to files: what `cablebt sim render` writes.
//!
//! [`render_scene`] draws the trial's [`Scenario`] from the task and seed and
//! writes, into one directory:
//! - `empty.ply`: a Kinect capture of the board and fixtures, no cable, no plug;
//! - `goal.ply`: a capture with the cable routed as the goal
//!   ([`crate::judging::goal::goal_layout`]) and the plug inserted;
//! - `scene.json`: the calibrated camera pose and the two clouds' names
//!   ([`crate::sensors::ply::SceneFile`]);
//! - `top_view.png`: an orthographic top view of the goal scene rendered from
//!   the geometry (0.5 mm a pixel), shaded by height, outlined, with every
//!   fixture's id written beside it.
//!
//! The arm is parked out of view in both captures. Both captures draw their
//! noise from the trial's camera-capture stream, one after the other.

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Point2, Translation3, UnitQuaternion, Vector3};

use cablebt_core::Task;
use cablebt_core::spec;

use crate::judging::goal::{GoalError, goal_layout};
use crate::scenario::{Stream, stream};
use crate::sensors::camera::{
    CameraScene, DepthImage, KinectModel, Projection, dynamic_solids, static_solids,
};
use crate::sensors::ply::{PlyError, SceneFile, coloured_points, write_ply};
use crate::snapshot::Scenario;

/// Why a scene could not be rendered.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RenderError {
    /// The route cannot be laid out as a goal.
    #[error("no goal layout: {0}")]
    Goal(#[from] GoalError),
    /// The output directory could not be made.
    #[error("cannot create {}: {source}", path.display())]
    Io {
        /// The directory.
        path: PathBuf,
        /// What the OS said.
        source: std::io::Error,
    },
    /// A cloud or the scene file could not be written.
    #[error(transparent)]
    Ply(#[from] PlyError),
    /// The PNG could not be encoded or written.
    #[error("cannot write {}: {message}", path.display())]
    Png {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}

/// Coarse classes of [`RenderError`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RenderErrorKind {
    /// The task cannot be laid out (a bad or infeasible route).
    Task,
    /// Writing the output failed.
    Io,
}

impl RenderError {
    /// The class of this error.
    pub fn kind(&self) -> RenderErrorKind {
        match self {
            Self::Goal(_) => RenderErrorKind::Task,
            Self::Io { .. } | Self::Ply(_) | Self::Png { .. } => RenderErrorKind::Io,
        }
    }
}

/// What [`render_scene`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderReport {
    /// The scene file.
    pub scene_json: PathBuf,
    /// The cloud without the cable.
    pub empty_ply: PathBuf,
    /// The cloud with the cable routed as the goal.
    pub goal_ply: PathBuf,
    /// The top view.
    pub top_view_png: PathBuf,
    /// Points in the empty cloud.
    pub empty_points: usize,
    /// Points in the goal cloud.
    pub goal_points: usize,
    /// Length of the goal route pulled taut, m.
    pub taut_length_m: f64,
    /// Slack in the goal layout, m.
    pub slack_m: f64,
}

/// Draws the scenario of `task` with `seed` and writes its scene into `out_dir`
/// (created if missing).
pub fn render_scene(task: &Task, seed: u64, out_dir: &Path) -> Result<RenderReport, RenderError> {
    render_scenario(&Scenario::draw(task, seed), out_dir)
}

/// Writes the scene of an already drawn scenario into `out_dir`.
pub fn render_scenario(scenario: &Scenario, out_dir: &Path) -> Result<RenderReport, RenderError> {
    let goal = goal_layout(scenario)?;
    std::fs::create_dir_all(out_dir).map_err(|source| RenderError::Io {
        path: out_dir.to_owned(),
        source,
    })?;
    let kinect = KinectModel::new(scenario);
    let mut rng = stream(scenario.seed, Stream::CameraCapture);
    let empty = kinect.capture(&CameraScene::default(), &mut rng);
    let goal_scene = CameraScene {
        cable_centreline_in_board_m: Some(goal.centreline_in_board_m.clone()),
        plug_shell_in_board: Some(goal.plug_shell_in_board),
        tcp_in_board: None,
        gripper_width_m: 0.0,
    };
    let goal_cloud = kinect.capture(&goal_scene, &mut rng);

    let empty_ply = out_dir.join("empty.ply");
    let goal_ply = out_dir.join("goal.ply");
    let scene_json = out_dir.join("scene.json");
    let top_view_png = out_dir.join("top_view.png");
    write_ply(&empty_ply, &coloured_points(&empty))?;
    write_ply(&goal_ply, &coloured_points(&goal_cloud))?;
    SceneFile::new(&empty.board_from_camera, "empty.ply", "goal.ply").write(&scene_json)?;
    let image = top_view(scenario, &goal_scene, TOP_VIEW_M_PER_PX);
    write_png(&top_view_png, &image)?;
    tracing::info!(
        board = %scenario.task.board_id,
        seed = scenario.seed,
        empty_points = empty.points_in_camera_m.len(),
        goal_points = goal_cloud.points_in_camera_m.len(),
        slack_m = goal.slack_m,
        "rendered scene into {}",
        out_dir.display()
    );
    Ok(RenderReport {
        scene_json,
        empty_ply,
        goal_ply,
        top_view_png,
        empty_points: empty.points_in_camera_m.len(),
        goal_points: goal_cloud.points_in_camera_m.len(),
        taut_length_m: goal.taut_length_m,
        slack_m: goal.slack_m,
    })
}

/// Pixel size of the top view, m.
pub const TOP_VIEW_M_PER_PX: f64 = 0.0005;

/// Height above the board the top view looks down from, m.
const TOP_VIEW_HEIGHT_M: f64 = 0.5;

/// An RGB8 image, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct RgbImage {
    /// Width, px.
    pub width: u32,
    /// Height, px.
    pub height: u32,
    /// `width * height * 3` bytes.
    pub rgb: Vec<u8>,
}

impl RgbImage {
    fn put(&mut self, x: i64, y: i64, colour: [u8; 3]) {
        if x < 0 || y < 0 || x >= i64::from(self.width) || y >= i64::from(self.height) {
            return;
        }
        // Inside the image: both are non-negative and below u32::MAX.
        let i = (y as usize * self.width as usize + x as usize) * 3;
        self.rgb[i..i + 3].copy_from_slice(&colour);
    }
}

/// The board frame B seen from the top view's viewer frame: image x along B's
/// x, image rows down B's y (the board's far edge at the top).
fn board_from_top_viewer() -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.0, spec::board::SIZE_Y_M, TOP_VIEW_HEIGHT_M),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    )
}

/// Renders an orthographic top view of the board, its fixtures and `scene`.
pub fn top_view(scenario: &Scenario, scene: &CameraScene, m_per_px: f64) -> RgbImage {
    // Sizes of a few thousand pixels: the casts are exact.
    let width = (spec::board::SIZE_X_M / m_per_px).round() as u32;
    let height = (spec::board::SIZE_Y_M / m_per_px).round() as u32;
    let projection = Projection::Orthographic {
        width,
        height,
        m_per_px,
    };
    let viewer_from_board = board_from_top_viewer().inverse();
    let mut depth = DepthImage::empty(width, height);
    depth.splat(&projection, &viewer_from_board, &static_solids(scenario));
    depth.splat(&projection, &viewer_from_board, &dynamic_solids(scene));
    let mut image = shade(&depth);
    for fixture in &scenario.fixtures {
        let p = Point2::new(fixture.actual_pose.x, fixture.actual_pose.y);
        let px = p.x / m_per_px;
        let py = (spec::board::SIZE_Y_M - p.y) / m_per_px;
        // Label below the fixture's footprint (rows grow down).
        let offset = 0.030 / m_per_px;
        draw_text(&mut image, &fixture.id, px, py + offset, 2);
    }
    image
}

/// Colours each pixel by what it sees, darker the lower it is, with dark
/// outlines where the height steps.
fn shade(depth: &DepthImage) -> RgbImage {
    let (w, h) = (depth.width as usize, depth.height as usize);
    let mut rgb = vec![0u8; w * h * 3];
    for j in 0..h {
        for i in 0..w {
            let k = j * w + i;
            let d = depth.depth_m[k];
            if !d.is_finite() {
                continue;
            }
            let z = TOP_VIEW_HEIGHT_M - d;
            let mut factor = 0.75 + 0.25 * (z / 0.045).clamp(0.0, 1.0);
            let step = [
                (i > 0).then(|| k - 1),
                (i + 1 < w).then(|| k + 1),
                (j > 0).then(|| k - w),
                (j + 1 < h).then(|| k + w),
            ]
            .into_iter()
            .flatten()
            .map(|n| depth.depth_m[n] - d)
            .fold(0.0, f64::max);
            if step > 0.0015 {
                factor *= 0.35;
            }
            for c in 0..3 {
                // factor in [0, 1]: the product stays a colour level.
                rgb[k * 3 + c] = (f64::from(depth.colour[k][c]) * factor).round() as u8;
            }
        }
    }
    RgbImage {
        width: depth.width,
        height: depth.height,
        rgb,
    }
}

/// Writes an RGB8 PNG.
pub fn write_png(path: &Path, image: &RgbImage) -> Result<(), RenderError> {
    let fail = |message: String| RenderError::Png {
        path: path.to_owned(),
        message,
    };
    let file = std::fs::File::create(path).map_err(|e| fail(e.to_string()))?;
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), image.width, image.height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(|e| fail(e.to_string()))?;
    writer
        .write_image_data(&image.rgb)
        .map_err(|e| fail(e.to_string()))?;
    writer.finish().map_err(|e| fail(e.to_string()))
}

/// Writes `text` centred at (cx, cy), in a 5 x 7 pixel font scaled by `scale`,
/// white on a dark shadow.
fn draw_text(image: &mut RgbImage, text: &str, cx: f64, cy: f64, scale: i64) {
    let glyphs: Vec<[u8; 7]> = text.chars().map(glyph).collect();
    let advance = 6 * scale;
    // A label of a few dozen characters: the casts are exact.
    let width = advance * glyphs.len() as i64 - scale;
    let x0 = cx.round() as i64 - width / 2;
    let y0 = cy.round() as i64 - 7 * scale / 2;
    for (shadow, colour) in [(true, [0, 0, 0]), (false, [255, 255, 255])] {
        for (n, g) in glyphs.iter().enumerate() {
            let gx = x0 + advance * n as i64;
            for (row, bits) in g.iter().enumerate() {
                for col in 0..5 {
                    if bits & (0x10 >> col) == 0 {
                        continue;
                    }
                    for dy in 0..scale {
                        for dx in 0..scale {
                            let x = gx + col * scale + dx;
                            let y = y0 + row as i64 * scale + dy;
                            if shadow {
                                for (sx, sy) in [(1, 0), (0, 1), (1, 1), (-1, 0), (0, -1)] {
                                    image.put(x + sx, y + sy, colour);
                                }
                            } else {
                                image.put(x, y, colour);
                            }
                        }
                    }
                }
            }
        }
    }
}

/// A 5 x 7 glyph, one byte a row, bit 4 the leftmost column. Lower case is
/// drawn as upper case; unknown characters as a box.
fn glyph(c: char) -> [u8; 7] {
    match c.to_ascii_uppercase() {
        '0' => [0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E],
        '1' => [0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E],
        '2' => [0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F],
        '3' => [0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E],
        '4' => [0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02],
        '5' => [0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E],
        '6' => [0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E],
        '7' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08],
        '8' => [0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E],
        '9' => [0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C],
        'A' => [0x0E, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11],
        'B' => [0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E],
        'C' => [0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E],
        'D' => [0x1C, 0x12, 0x11, 0x11, 0x11, 0x12, 0x1C],
        'E' => [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F],
        'F' => [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10],
        'G' => [0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F],
        'H' => [0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11],
        'I' => [0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E],
        'J' => [0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C],
        'K' => [0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11],
        'L' => [0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F],
        'M' => [0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11],
        'N' => [0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11],
        'O' => [0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E],
        'P' => [0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10],
        'Q' => [0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D],
        'R' => [0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11],
        'S' => [0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E],
        'T' => [0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04],
        'U' => [0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E],
        'V' => [0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04],
        'W' => [0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A],
        'X' => [0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11],
        'Y' => [0x11, 0x11, 0x11, 0x0A, 0x04, 0x04, 0x04],
        'Z' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F],
        '-' => [0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00],
        '_' => [0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x1F],
        '.' => [0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C],
        ':' => [0x00, 0x0C, 0x0C, 0x00, 0x0C, 0x0C, 0x00],
        ' ' => [0x00; 7],
        _ => [0x1F, 0x11, 0x11, 0x11, 0x11, 0x11, 0x1F],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::judging::goal::tests::{nominal_scenario, sample_task};
    use crate::sensors::ply::read_ply;

    #[test]
    fn render_writes_both_clouds_the_scene_file_and_a_png() {
        let dir = std::env::temp_dir().join(format!("cablebt-render-{}", std::process::id()));
        let scenario = nominal_scenario(sample_task());
        let report = render_scenario(&scenario, &dir).unwrap();
        let empty = read_ply(&report.empty_ply).unwrap();
        let goal = read_ply(&report.goal_ply).unwrap();
        assert_eq!(empty.points_m.len(), report.empty_points);
        let white = |pts: &crate::sensors::ply::ColouredPoints| {
            pts.colours
                .iter()
                .filter(|c| c.iter().all(|&v| v > 215))
                .count()
        };
        // 1 m of 4 mm cable at 2 mm a pixel: some 800 pixels, less what fixtures hide.
        assert!(
            white(&goal) > 500,
            "{} cable points in goal.ply",
            white(&goal)
        );
        assert!(
            white(&empty) < 20,
            "{} white points without a cable",
            white(&empty)
        );
        let scene = SceneFile::read(&report.scene_json).unwrap();
        let error = scene.board_from_camera().to_homogeneous()
            - scenario.board_from_camera_calibrated.to_homogeneous();
        assert!(
            error.norm() < 1e-12,
            "scene.json camera pose off by {error}"
        );
        let png_bytes = std::fs::read(&report.top_view_png).unwrap();
        assert_eq!(&png_bytes[1..4], b"PNG");
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn top_view_shows_the_cable_and_the_fixtures_in_their_colours() {
        let scenario = nominal_scenario(sample_task());
        let goal = goal_layout(&scenario).unwrap();
        let scene = CameraScene {
            cable_centreline_in_board_m: Some(goal.centreline_in_board_m),
            plug_shell_in_board: Some(goal.plug_shell_in_board),
            ..CameraScene::default()
        };
        let image = top_view(&scenario, &scene, 0.001);
        assert_eq!((image.width, image.height), (600, 450));
        // The pivot p1 at (0.20, 0.12): its cap's centre pixel is yellow.
        let at = |x: f64, y: f64| {
            let (i, j) = ((x / 0.001) as usize, ((0.45 - y) / 0.001) as usize);
            let k = (j * 600 + i) * 3;
            [image.rgb[k], image.rgb[k + 1], image.rgb[k + 2]]
        };
        let cap = at(0.2, 0.12);
        assert!(cap[0] > 200 && cap[2] < 60, "cap pixel {cap:?}");
        let board = at(0.3, 0.01);
        assert!(board.iter().all(|&v| v < 50), "board pixel {board:?}");
    }

    /// Writes the sample scene for a person to look at:
    /// `CABLEBT_RENDER_DIR=/tmp/x cargo test -p cablebt-sim write_sample_scene -- --ignored`.
    #[test]
    #[ignore]
    fn write_sample_scene() {
        let dir =
            std::env::var("CABLEBT_RENDER_DIR").unwrap_or_else(|_| "/tmp/cablebt-sample".into());
        let report = render_scenario(&nominal_scenario(sample_task()), Path::new(&dir)).unwrap();
        println!("{report:?}");
    }

    /// Renders every board file named in `CABLEBT_BOARDS` (colon-separated)
    /// on its nominal poses into `CABLEBT_RENDER_DIR/<file stem>/`, for a
    /// person designing boards.
    #[test]
    #[ignore]
    fn render_named_boards() {
        let dir =
            std::env::var("CABLEBT_RENDER_DIR").unwrap_or_else(|_| "/tmp/cablebt-boards".into());
        let boards = std::env::var("CABLEBT_BOARDS").unwrap_or_default();
        for path in boards.split(':').filter(|p| !p.is_empty()) {
            let path = Path::new(path);
            let task = cablebt_core::taskfile::read_task_file(path).unwrap();
            let stem = path.file_stem().unwrap().to_string_lossy().to_string();
            match render_scenario(&nominal_scenario(task), &Path::new(&dir).join(&stem)) {
                Ok(r) => println!(
                    "{stem}: taut {:.3} m, slack {:.3} m",
                    r.taut_length_m, r.slack_m
                ),
                Err(e) => println!("{stem}: {e}"),
            }
        }
    }
}
