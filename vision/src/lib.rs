//! Task parsing from point clouds of a demonstrated board (the paper's
//! Section IV-A.1).
//!
//! From two coloured clouds of the same board, one with its fixtures and no
//! cable (`empty`) and one with the cable routed as the goal (`goal`), and the
//! camera's pose in the board frame, [`parse_scene`] recovers a
//! [`cablebt_core::Task`]: every fixture the cable passes, in the order it
//! passes them, with its type and pose, and each pivot's wrap direction.
//!
//! The steps, a module each:
//! - [`io`]: the scene folder (`scene.json`) and its clouds, PLY or PCD as
//!   `cablebt-cloud` reads them.
//! - [`board`]: the board's plane and edges, which correct the calibrated
//!   camera pose.
//! - [`fixtures`]: colour filtering (HSV), Euclidean clustering ([`grid`]),
//!   PCA of each cluster's top face for type and orientation, the axis
//!   sharpened by the fixture's vertical faces.
//! - [`cable`]: the cable's white points, a Reeb-graph skeleton, the pieces
//!   chained from START and completed by Coherent Point Drift ([`cpd`]),
//!   then order, yaw and wrap read off the traced cable.
//! - [`overlay`]: a PNG of what was found.
//!
//! A scene the parser cannot read fully fails with a [`VisionError`] saying
//! what is missing; it never guesses a task.

pub mod board;
pub mod cable;
pub mod cloud;
pub mod colour;
pub mod cpd;
pub mod error;
pub mod fixtures;
pub mod grid;
pub mod io;
pub mod overlay;
pub mod params;

use std::time::Instant;

use nalgebra::{Isometry3, Point3};

use cablebt_core::Task;

pub use cloud::Cloud;
pub use error::{VisionError, VisionErrorKind};
pub use fixtures::Detection;
pub use io::{Scene, read_scene};
pub use params::VisionParams;

/// What a parse found, beside the task.
#[derive(Debug, Clone, PartialEq)]
pub struct Parsed {
    /// The task.
    pub task: Task,
    /// Every fixture found, routed or not.
    pub detections: Vec<Detection>,
    /// Fixtures the cable does not pass (not in the task).
    pub unrouted: Vec<Detection>,
    /// The completed cable's nodes from the clamp on, in B, m.
    pub cable_nodes_m: Vec<Point3<f64>>,
    /// The skeleton's chain before completion, in B, m.
    pub cable_chain_m: Vec<Point3<f64>>,
    /// The cable's points, in B, m.
    pub cable_points_m: Vec<Point3<f64>>,
    /// The board's fit (the correction of the calibrated camera pose).
    pub board: Option<board::BoardFit>,
    /// The camera frame in B after the board's correction.
    pub board_from_camera: Isometry3<f64>,
    /// Time the parse took, s (reading the files excluded).
    pub elapsed_s: f64,
}

/// Parses `scene` into a task named `board_id`.
pub fn parse_scene(
    scene: &Scene,
    board_id: &str,
    params: &VisionParams,
) -> Result<Parsed, VisionError> {
    let t0 = Instant::now();
    let empty_cal = scene.empty_in_camera.transformed(&scene.board_from_camera);
    let board = if params.register_board {
        Some(board::fit_board(&empty_cal, params)?)
    } else {
        None
    };
    tracing::debug!(ms = t0.elapsed().as_secs_f64() * 1e3, "board fitted");
    let correction = board
        .as_ref()
        .map_or_else(Isometry3::identity, |b| b.board_from_calibrated);
    let board_from_camera = correction * scene.board_from_camera;
    let empty: Vec<Point3<f64>> = empty_cal.iter().map(|p| correction * p).collect();
    let goal = scene.goal_in_camera.transformed(&board_from_camera);
    let classifier = colour::ColourClassifier::new(params);
    let detections =
        fixtures::detect_fixtures(&empty, &scene.empty_in_camera.colours, &classifier, params)?;
    tracing::debug!(ms = t0.elapsed().as_secs_f64() * 1e3, "fixtures found");
    let cable_points = cable::cable_points(
        &goal,
        &scene.goal_in_camera.colours,
        &empty,
        &scene.empty_in_camera.colours,
        &classifier,
        params,
    );
    tracing::debug!(ms = t0.elapsed().as_secs_f64() * 1e3, "cable points found");
    let trace = cable::trace_cable(&cable_points, &detections, params)?;
    let elapsed_s = t0.elapsed().as_secs_f64();
    tracing::info!(
        fixtures = trace.route.len(),
        unrouted = trace.unrouted.len(),
        cable_points = cable_points.len(),
        ms = elapsed_s * 1e3,
        "parsed the scene"
    );
    Ok(Parsed {
        task: Task {
            board_id: board_id.to_owned(),
            route: trace.route,
        },
        detections,
        unrouted: trace.unrouted,
        cable_nodes_m: trace.nodes_m,
        cable_chain_m: trace.chain_m,
        cable_points_m: cable_points,
        board,
        board_from_camera,
        elapsed_s,
    })
}
