//! The physical state of the simulated cell, as plain data.
//!
//! The physics produces a [`WorldSnapshot`] after every step it is asked for; the
//! sensors (GelSight synthesis, the camera) and the referee read only this. None
//! of it says anything about what a controller intends.

use nalgebra::{Isometry3, Point3, Vector2};
use serde::{Deserialize, Serialize};

use cablebt_core::{FixtureType, Pose2D, WrapDirection};

/// A fixture as it physically stands on the board (the task's pose plus the
/// placement noise drawn for the trial).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlacedFixture {
    /// The task's id for it.
    pub id: String,
    /// Its kind.
    pub kind: FixtureType,
    /// Where the task says it is, in B.
    pub nominal_pose: Pose2D,
    /// Where it really is, in B.
    pub actual_pose: Pose2D,
    /// The task's wrap direction (pivots only). The physics ignores it; the
    /// referee and the goal layout read it.
    pub wrap: Option<WrapDirection>,
}

/// The cable's physical parameters for one trial, drawn from the spec's ranges.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CableParams {
    /// Bending stiffness EI, N m^2.
    pub bending_stiffness_nm2: f64,
    /// Torsional stiffness GJ, N m^2.
    pub torsional_stiffness_nm2: f64,
    /// Coulomb friction coefficient against the board.
    pub friction_board: f64,
    /// Coulomb friction coefficient against the fixtures.
    pub friction_fixture: f64,
    /// Coulomb friction coefficient against the gel pad and finger.
    pub friction_finger: f64,
    /// Curvature beyond which a bend takes a partial permanent set, 1/m.
    #[serde(default = "nominal_yield_curvature_per_m")]
    pub yield_curvature_per_m: f64,
}

fn nominal_yield_curvature_per_m() -> f64 {
    cablebt_core::spec::cable::YIELD_CURVATURE_NOMINAL_PER_M
}

/// One contact element on the gel pad, in the pad frame P (see `cablebt-hw`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PadContactPoint {
    /// Where on the pad, m, in P.
    pub position_in_pad_m: Vector2<f64>,
    /// Normal force this element presses into the gel, N.
    pub normal_force_n: f64,
    /// Tangential force this element exerts on the gel, N, in P.
    pub traction_n: Vector2<f64>,
    /// What part of the pad this element stands for (the GelSight imprint is
    /// the union of the elements' footprints).
    #[serde(default)]
    pub shape: PadElementShape,
}

/// The footprint of one contact element on the gel, in P.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub enum PadElementShape {
    /// A load at a point of unknown extent: its imprint is a disc whose area is
    /// linear in the normal force.
    #[default]
    Point,
    /// A stretch of a line contact (a cylinder such as the cable pressed into
    /// the gel): the stretch `2 half_length_m` long along `axis_in_pad` centred
    /// on the element. Its imprint is that stretch widened to a width that grows
    /// linearly with the force per length (so the area stays linear in force),
    /// at most `2 max_half_width_m` (the cylinder's diameter).
    Line {
        /// Unit direction of the line in P.
        axis_in_pad: Vector2<f64>,
        /// Half the length of line the element stands for, m.
        half_length_m: f64,
        /// Half the widest imprint (the pressing body's radius), m.
        max_half_width_m: f64,
    },
    /// A cell of a flat face pressed on the gel (the plug's shell or
    /// overmould): a rectangle of half-sizes `half_size_m` (along `axis_in_pad`,
    /// across it) centred on the element, imprinted whole whenever it presses.
    Patch {
        /// Unit direction in P of the rectangle's first side.
        axis_in_pad: Vector2<f64>,
        /// Half-sizes along `axis_in_pad` and across it, m.
        half_size_m: Vector2<f64>,
    },
}

/// Everything touching the gel pad at one instant.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PadContact {
    /// The contact elements (empty when nothing touches).
    pub points: Vec<PadContactPoint>,
}

/// The physical state of the cell at one instant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WorldSnapshot {
    /// Simulated time, s.
    pub time_s: f64,
    /// The cable's centreline from the clamp exit to the plug, in B, m (one point a
    /// rod node).
    pub cable_centreline_in_board_m: Vec<Point3<f64>>,
    /// The plug's shell frame in B: origin at the centre of the shell's tip face,
    /// z pointing out of the tip (insertion direction), x along the shell's 12 mm
    /// width, y along its 4.5 mm thickness.
    pub plug_shell_in_board: Isometry3<f64>,
    /// The TCP frame in B.
    pub tcp_in_board: Isometry3<f64>,
    /// Opening between the fingers, m.
    pub gripper_width_m: f64,
    /// Arc length from the clamp exit to the point held between the fingers, m, or
    /// `None` when the fingers do not hold the cable.
    pub grasped_arc_length_m: Option<f64>,
    /// What touches the gel pad.
    pub pad_contact: PadContact,
    /// Whether the arm is in a protective stop.
    pub protective_stop: bool,
}

/// One trial of the cell: a board plus a seed, and everything the seed drew.
///
/// Built by `Scenario::draw(task, seed)` (in `scenario.rs`); the same task and
/// seed always give the same scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scenario {
    /// The task as given (nominal fixture poses).
    pub task: cablebt_core::Task,
    /// The seed every draw of this trial comes from.
    pub seed: u64,
    /// The fixtures as they physically stand, in route order.
    pub fixtures: Vec<PlacedFixture>,
    /// The cable's parameters for this trial.
    pub cable: CableParams,
    /// The camera's true pose in B.
    pub board_from_camera_true: Isometry3<f64>,
    /// The camera pose the cell's calibration believes (true pose plus the drawn
    /// calibration error); this is what captured clouds report.
    pub board_from_camera_calibrated: Isometry3<f64>,
    /// The cable's starting centreline on the board, clamp exit first, in B, m.
    pub initial_centreline_in_board_m: Vec<Point3<f64>>,
    /// Gripper force error for this trial, a fraction of the command, in
    /// [-0.05, 0.05].
    pub gripper_force_error: f64,
    /// Which wide face the plug lies on in the starting layout: false on its
    /// -y face (the contact carrier's side up), true turned 180 degrees about
    /// its axis, on the carrier's face.
    #[serde(default)]
    pub plug_roll_flipped: bool,
    /// When the trial starts with the cable already held in the fingers (a
    /// per-primitive bench trial): where and how (`Scenario::draw_held`).
    #[serde(default)]
    pub held_start: Option<crate::start::HeldStart>,
}
