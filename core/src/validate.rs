//! Checks a task must pass before anything moves.
//!
//! Each failure names the field path (`route[3].pose.x`) and says what is wrong,
//! so the gRPC edge can answer INVALID_ARGUMENT with a message a person can act on.
//! Paths use the proto3 JSON field names of `cablebt.v1.Task` (`type`, `pose`,
//! `wrap`, `id`), the names a task file is written in.
//!
//! [`validate_task`] runs every check and returns every failure it finds:
//! - the route is not empty, begins with START, ends with CONNECTOR and has no
//!   other START or CONNECTOR;
//! - every fixture has a known type, a non-empty id no other fixture has, and a
//!   finite pose;
//! - every pivot carries a wrap direction;
//! - every footprint ([`crate::footprint`]) lies wholly on the board and no two
//!   overlap;
//! - the cable can reach: [`cable_path_lower_bound_m`] is shorter than the cable.
//!
//! Inputs are bounded before any of that: a route of more than
//! [`MAX_ROUTE_FIXTURES`] is refused at once, naming `route`; a board id or
//! fixture id longer than [`MAX_ID_BYTES`] is refused; and the list of problems
//! is cut to the first [`MAX_PROBLEMS`] and a last entry counting the rest
//! ([`cap_problems`]).

use std::collections::HashMap;

use nalgebra::Point2;

use crate::footprint::Footprint;
use crate::spec;
use crate::task::{Fixture, FixtureType, Pose2D, Task};

/// The longest route a task may have, fixtures (the paper's boards have 6; a
/// 0.60 × 0.45 m board holds a few dozen).
pub const MAX_ROUTE_FIXTURES: usize = 64;
/// The longest board id or fixture id, bytes of UTF-8.
pub const MAX_ID_BYTES: usize = 128;
/// The most problems a refusal lists; the rest are counted in one last entry.
pub const MAX_PROBLEMS: usize = 100;

/// Cuts `errors` to the first [`MAX_PROBLEMS`], adding one entry that counts the
/// ones left out (field `task`).
pub fn cap_problems(mut errors: Vec<ValidationError>) -> Vec<ValidationError> {
    if errors.len() > MAX_PROBLEMS {
        let rest = errors.len() - MAX_PROBLEMS;
        errors.truncate(MAX_PROBLEMS);
        errors.push(ValidationError::new(
            "task",
            format!("and {rest} more problem(s) not listed (the first {MAX_PROBLEMS} are)"),
        ));
    }
    errors
}

/// How many problems [`cap_problems`] left out, if `error` is the entry it
/// added to say so.
pub fn unlisted_count(error: &ValidationError) -> Option<usize> {
    if error.field != "task" {
        return None;
    }
    error
        .problem
        .strip_prefix("and ")
        .and_then(|rest| rest.split_whitespace().next())
        .and_then(|n| n.parse().ok())
}

/// The refusal of a route longer than [`MAX_ROUTE_FIXTURES`], if it is one.
pub fn route_length_problem(len: usize) -> Option<ValidationError> {
    (len > MAX_ROUTE_FIXTURES).then(|| {
        ValidationError::new(
            "route",
            format!("has {len} fixtures; at most {MAX_ROUTE_FIXTURES} are allowed"),
        )
    })
}

/// The refusal of an id longer than [`MAX_ID_BYTES`], if it is one.
fn id_length_problem(field: String, id: &str) -> Option<ValidationError> {
    (id.len() > MAX_ID_BYTES).then(|| {
        ValidationError::new(
            field,
            format!(
                "is {} bytes long; at most {MAX_ID_BYTES} are allowed",
                id.len()
            ),
        )
    })
}

/// One reason a task was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {problem}")]
pub struct ValidationError {
    /// Path of the offending field in the task, proto3 JSON style: `route[3].pose.x`.
    pub field: String,
    /// What is wrong with it.
    pub problem: String,
}

impl ValidationError {
    /// A new error for `field`.
    pub fn new(field: impl Into<String>, problem: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            problem: problem.into(),
        }
    }
}

/// How far from a fixture's centre the cable's centreline may pass it, m: a
/// pivot's shaft radius plus the cable's radius (the cable wraps the shaft), a
/// slot's half channel (the cable lies in the channel). Zero for the ends.
fn pass_radius_m(kind: FixtureType) -> f64 {
    match kind {
        FixtureType::Pivot => spec::pivot::SHAFT_RADIUS_M + spec::cable::DIAMETER_M / 2.0,
        FixtureType::Slot => spec::success::SLOT_MAX_ABS_Y_M,
        FixtureType::Start | FixtureType::Connector => 0.0,
    }
}

/// A lower bound on the cable length a route needs, m, from the START clamp's
/// exit point to the CONNECTOR's centre.
///
/// The cable leaves the clamp at `spec::start::CABLE_EXIT_IN_FIXTURE_M` and must
/// pass, in route order, within [`pass_radius_m`] of every pivot's and slot's
/// centre before its plug reaches the connector's centre. Between two such visits
/// it is at least straight, so its length is at least the polyline through the
/// centres less twice the pass radius of every intermediate fixture (the triangle
/// inequality). The real path is longer: it wraps around pegs (an arc of the
/// shaft's radius for every turn), lies along each slot's channel, rises to the
/// plug above the housing and is never taut. A task whose bound reaches the
/// cable's length can never be done; one under it may still be too tight.
///
/// Fixtures without a type are skipped; the first fixture's pose is taken as the
/// START's.
pub fn cable_path_lower_bound_m(route: &[Fixture]) -> f64 {
    let Some((start, rest)) = route.split_first() else {
        return 0.0;
    };
    let [exit_x, exit_y, _] = spec::start::CABLE_EXIT_IN_FIXTURE_M;
    let mut previous = fixture_point_in_board(&start.pose, exit_x, exit_y);
    let mut length_m = 0.0;
    for fixture in rest {
        let Some(kind) = fixture.kind else { continue };
        let centre = Point2::new(fixture.pose.x, fixture.pose.y);
        length_m += (centre - previous).norm() - 2.0 * pass_radius_m(kind);
        previous = centre;
    }
    length_m.max(0.0)
}

/// A point given in a fixture's frame (x, y), in B.
fn fixture_point_in_board(pose: &Pose2D, x_m: f64, y_m: f64) -> Point2<f64> {
    let (s, c) = pose.yaw.sin_cos();
    Point2::new(pose.x + c * x_m - s * y_m, pose.y + s * x_m + c * y_m)
}

/// Runs every check on `task`, returning all failures found (empty means valid).
pub fn validate_task(task: &Task) -> Result<(), Vec<ValidationError>> {
    let route = &task.route;
    let n = route.len();
    // Before anything that grows with the route (the overlap check is
    // quadratic in it).
    if let Some(too_long) = route_length_problem(n) {
        return Err(vec![too_long]);
    }
    let mut errors: Vec<ValidationError> = id_length_problem("boardId".into(), &task.board_id)
        .into_iter()
        .collect();
    match n {
        0 => errors.push(ValidationError::new(
            "route",
            "is empty; a route needs at least START and CONNECTOR",
        )),
        1 => errors.push(ValidationError::new(
            "route",
            "has one fixture; a route needs at least START and CONNECTOR",
        )),
        _ => {}
    }

    let mut first_with_id: HashMap<&str, usize> = HashMap::new();
    for (i, fixture) in route.iter().enumerate() {
        let at = |field: &str| format!("route[{i}].{field}");
        if fixture.id.is_empty() {
            errors.push(ValidationError::new(at("id"), "is empty"));
        } else if let Some(too_long) = id_length_problem(at("id"), &fixture.id) {
            errors.push(too_long);
        } else if let Some(first) = first_with_id.get(fixture.id.as_str()) {
            errors.push(ValidationError::new(
                at("id"),
                format!("\"{}\" is already the id of route[{first}]", fixture.id),
            ));
        } else {
            first_with_id.insert(&fixture.id, i);
        }

        if let Some(problem) = type_problem(i, n, fixture.kind) {
            errors.push(ValidationError::new(at("type"), problem));
        }

        let pose = &fixture.pose;
        for (name, value) in [("x", pose.x), ("y", pose.y), ("yaw", pose.yaw)] {
            if !value.is_finite() {
                errors.push(ValidationError::new(
                    at(&format!("pose.{name}")),
                    format!("is {value}; must be a finite number"),
                ));
            }
        }

        if fixture.kind == Some(FixtureType::Pivot) && fixture.wrap.is_none() {
            errors.push(ValidationError::new(
                at("wrap"),
                "is unspecified; a PIVOT needs CCW or CW",
            ));
        }

        if let Some(footprint) = placed_footprint(fixture) {
            check_on_board(i, &footprint, &mut errors);
        }
    }

    for (j, b) in route.iter().enumerate() {
        let Some(footprint_b) = placed_footprint(b) else {
            continue;
        };
        for (i, a) in route.iter().enumerate().take(j) {
            let Some(footprint_a) = placed_footprint(a) else {
                continue;
            };
            if footprint_a.overlaps(&footprint_b) {
                errors.push(ValidationError::new(
                    format!("route[{j}].pose"),
                    format!(
                        "the footprint of \"{}\" overlaps that of route[{i}] \"{}\"",
                        b.id, a.id
                    ),
                ));
            }
        }
    }

    let reach_checkable = route
        .first()
        .is_some_and(|f| f.kind == Some(FixtureType::Start))
        && route.iter().all(|f| placed_footprint(f).is_some());
    if n >= 2 && reach_checkable {
        let needed_m = cable_path_lower_bound_m(route);
        if needed_m >= spec::cable::LENGTH_M {
            errors.push(ValidationError::new(
                "route",
                format!(
                    "needs at least {needed_m:.3} m of cable from the clamp exit to the \
                     connector; the cable is {:.2} m long",
                    spec::cable::LENGTH_M
                ),
            ));
        }
    }

    if errors.is_empty() {
        Ok(())
    } else {
        Err(cap_problems(errors))
    }
}

/// What is wrong with the type of the fixture at `index` of `len`, if anything.
fn type_problem(index: usize, len: usize, kind: Option<FixtureType>) -> Option<String> {
    let first = index == 0;
    let last = index + 1 == len && len > 1;
    match kind {
        None => Some(format!(
            "is unspecified or unknown; must be one of START, PIVOT, SLOT, CONNECTOR{}",
            if first {
                " (START here, the first fixture)"
            } else if last {
                " (CONNECTOR here, the last fixture)"
            } else {
                ""
            }
        )),
        Some(kind) if first && kind != FixtureType::Start => Some(format!(
            "is {}; the first fixture must be START (the cable clamp)",
            kind.name()
        )),
        Some(kind) if last && kind != FixtureType::Connector => Some(format!(
            "is {}; the last fixture must be CONNECTOR",
            kind.name()
        )),
        Some(FixtureType::Start) if !first => {
            Some("is START; only the first fixture may be START".to_owned())
        }
        Some(FixtureType::Connector) if !last => {
            Some("is CONNECTOR; only the last fixture may be CONNECTOR".to_owned())
        }
        Some(_) => None,
    }
}

/// The fixture's footprint, if its type is known and its pose finite.
fn placed_footprint(fixture: &Fixture) -> Option<Footprint> {
    let pose = &fixture.pose;
    let finite = pose.x.is_finite() && pose.y.is_finite() && pose.yaw.is_finite();
    fixture
        .kind
        .filter(|_| finite)
        .map(|kind| Footprint::of(kind, pose))
}

/// Adds an error for each board axis along which the footprint leaves the board.
fn check_on_board(index: usize, footprint: &Footprint, errors: &mut Vec<ValidationError>) {
    let extent = footprint.extent();
    let axes = [
        (
            "x",
            extent.min_in_board.x,
            extent.max_in_board.x,
            spec::board::SIZE_X_M,
        ),
        (
            "y",
            extent.min_in_board.y,
            extent.max_in_board.y,
            spec::board::SIZE_Y_M,
        ),
    ];
    for (axis, min, max, size) in axes {
        if min < 0.0 || max > size {
            errors.push(ValidationError::new(
                format!("route[{index}].pose.{axis}"),
                format!(
                    "puts the footprint at {axis} in [{min:.4}, {max:.4}] m, not wholly on \
                     the board's [0, {size:.2}] m"
                ),
            ));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::WrapDirection;
    use std::f64::consts::FRAC_PI_2;

    fn fixture(id: &str, kind: FixtureType, x: f64, y: f64, yaw: f64) -> Fixture {
        Fixture {
            id: id.to_owned(),
            kind: Some(kind),
            pose: Pose2D { x, y, yaw },
            wrap: (kind == FixtureType::Pivot).then_some(WrapDirection::Ccw),
        }
    }

    #[test]
    fn a_route_over_the_limit_is_refused_alone_naming_route() {
        let mut task = valid_task();
        let peg = task.route[2].clone();
        task.route = (0..=MAX_ROUTE_FIXTURES).map(|_| peg.clone()).collect();
        let errors = validate_task(&task).unwrap_err();
        assert_eq!(errors.len(), 1, "{errors:?}");
        assert_eq!(errors[0].field, "route");
        assert!(
            errors[0].problem.contains("has 65 fixtures; at most 64"),
            "{errors:?}"
        );
        // At the limit the route is checked as usual (every problem listed).
        task.route.pop();
        let errors = validate_task(&task).unwrap_err();
        assert!(
            errors
                .iter()
                .all(|e| e.field != "route" || !e.problem.contains("at most"))
        );
    }

    #[test]
    fn ids_over_the_limit_are_refused_by_field() {
        let mut task = valid_task();
        task.board_id = "b".repeat(MAX_ID_BYTES + 1);
        task.route[3].id = "é".repeat(MAX_ID_BYTES);
        let errors = validate_task(&task).unwrap_err();
        let fields: Vec<&str> = errors.iter().map(|e| e.field.as_str()).collect();
        assert_eq!(fields, ["boardId", "route[3].id"], "{errors:?}");
        task.board_id = "b".repeat(MAX_ID_BYTES);
        task.route[3].id = "slot-2".into();
        assert_eq!(validate_task(&task), Ok(()));
    }

    #[test]
    fn problem_lists_keep_the_first_hundred_and_count_the_rest() {
        let errors: Vec<ValidationError> = (0..250)
            .map(|i| ValidationError::new(format!("route[{i}]"), "bad"))
            .collect();
        let capped = cap_problems(errors.clone());
        assert_eq!(capped.len(), MAX_PROBLEMS + 1);
        assert_eq!(capped[..MAX_PROBLEMS], errors[..MAX_PROBLEMS]);
        assert!(
            capped[MAX_PROBLEMS].problem.starts_with("and 150 more"),
            "{capped:?}"
        );
        assert_eq!(unlisted_count(&capped[MAX_PROBLEMS]), Some(150));
        assert_eq!(unlisted_count(&capped[0]), None);
        assert_eq!(
            cap_problems(errors[..MAX_PROBLEMS].to_vec()).len(),
            MAX_PROBLEMS
        );
    }

    /// The six-fixture route of `examples/task.json`.
    fn valid_task() -> Task {
        Task {
            board_id: "b1".to_owned(),
            route: vec![
                fixture("start", FixtureType::Start, 0.05, 0.20, 0.0),
                fixture("slot-1", FixtureType::Slot, 0.16, 0.20, 0.0),
                fixture("peg-1", FixtureType::Pivot, 0.27, 0.22, 0.0),
                fixture("slot-2", FixtureType::Slot, 0.29, 0.32, FRAC_PI_2),
                Fixture {
                    wrap: Some(WrapDirection::Cw),
                    ..fixture("peg-2", FixtureType::Pivot, 0.30, 0.40, 0.0)
                },
                fixture("usb", FixtureType::Connector, 0.45, 0.40, 0.0),
            ],
        }
    }

    /// The errors of `task`, which must be invalid.
    fn errors_of(task: &Task) -> Vec<ValidationError> {
        match validate_task(task) {
            Ok(()) => panic!("task was accepted: {task:?}"),
            Err(errors) => errors,
        }
    }

    /// Asserts exactly one error, at `field`, whose message contains `needle`.
    fn assert_only_error(task: &Task, field: &str, needle: &str) {
        let errors = errors_of(task);
        assert_eq!(
            errors.len(),
            1,
            "expected one error at {field}, got {errors:?}"
        );
        assert_eq!(errors[0].field, field, "{errors:?}");
        assert!(
            errors[0].problem.contains(needle),
            "message {:?} lacks {needle:?}",
            errors[0].problem
        );
    }

    #[test]
    fn example_task_is_valid() {
        assert_eq!(validate_task(&valid_task()), Ok(()));
    }

    #[test]
    fn empty_route_is_refused() {
        let task = Task {
            board_id: "b1".to_owned(),
            route: Vec::new(),
        };
        assert_only_error(&task, "route", "empty");
    }

    #[test]
    fn single_fixture_route_is_refused() {
        let mut task = valid_task();
        task.route.truncate(1);
        let errors = errors_of(&task);
        assert_eq!(errors.len(), 1, "{errors:?}");
        assert_eq!(errors[0].field, "route");
    }

    #[test]
    fn first_not_start_is_refused() {
        let mut task = valid_task();
        task.route[0].kind = Some(FixtureType::Slot);
        let errors = errors_of(&task);
        assert!(errors.iter().any(
            |e| e.field == "route[0].type" && e.problem.contains("first fixture must be START")
        ));
    }

    #[test]
    fn last_not_connector_is_refused() {
        let mut task = valid_task();
        task.route[5].kind = Some(FixtureType::Slot);
        assert_only_error(&task, "route[5].type", "last fixture must be CONNECTOR");
    }

    #[test]
    fn start_in_the_middle_is_refused() {
        let mut task = valid_task();
        task.route[1].kind = Some(FixtureType::Start);
        assert_only_error(
            &task,
            "route[1].type",
            "only the first fixture may be START",
        );
    }

    #[test]
    fn connector_in_the_middle_is_refused() {
        let mut task = valid_task();
        task.route[3].kind = Some(FixtureType::Connector);
        assert_only_error(
            &task,
            "route[3].type",
            "only the last fixture may be CONNECTOR",
        );
    }

    #[test]
    fn unspecified_or_unknown_type_is_refused() {
        let mut task = valid_task();
        task.route[2].kind = None;
        task.route[2].wrap = None;
        assert_only_error(&task, "route[2].type", "unspecified or unknown");
    }

    #[test]
    fn nan_pose_is_refused() {
        let mut task = valid_task();
        task.route[3].pose.x = f64::NAN;
        assert_only_error(&task, "route[3].pose.x", "finite");
    }

    #[test]
    fn infinite_pose_values_are_refused() {
        let mut task = valid_task();
        task.route[1].pose.y = f64::INFINITY;
        task.route[4].pose.yaw = f64::NEG_INFINITY;
        let errors = errors_of(&task);
        let fields: Vec<&str> = errors.iter().map(|e| e.field.as_str()).collect();
        assert_eq!(
            fields,
            ["route[1].pose.y", "route[4].pose.yaw"],
            "{errors:?}"
        );
    }

    #[test]
    fn fixture_off_the_board_in_x_is_refused() {
        let mut task = valid_task();
        // The connector's housing reaches 0.015 past its centre along x.
        task.route[5].pose.x = 0.59;
        assert_only_error(&task, "route[5].pose.x", "not wholly on the board");
    }

    #[test]
    fn fixture_off_the_board_in_y_is_refused() {
        let mut task = valid_task();
        // A peg's cap is 0.012 in radius.
        task.route[4].pose.y = 0.445;
        assert_only_error(&task, "route[4].pose.y", "not wholly on the board");
    }

    #[test]
    fn turned_fixture_corner_off_the_board_is_refused() {
        let mut task = valid_task();
        // Centre 0.022 from the left edge: fine at yaw 0 (half length 0.020), but
        // turned by 45 degrees the corners reach (0.020 + 0.015) / sqrt(2) = 0.0247.
        task.route[0].pose = Pose2D {
            x: 0.022,
            y: 0.20,
            yaw: std::f64::consts::FRAC_PI_4,
        };
        assert_only_error(&task, "route[0].pose.x", "not wholly on the board");
    }

    #[test]
    fn overlapping_footprints_are_refused() {
        let mut task = valid_task();
        // slot-1 spans x in [0.135, 0.185]; a peg cap 0.012 from its end overlaps.
        task.route[2].pose.x = 0.19;
        task.route[2].pose.y = 0.20;
        assert_only_error(
            &task,
            "route[2].pose",
            "overlaps that of route[1] \"slot-1\"",
        );
    }

    #[test]
    fn pivot_without_wrap_is_refused() {
        let mut task = valid_task();
        task.route[4].wrap = None;
        assert_only_error(&task, "route[4].wrap", "PIVOT needs CCW or CW");
    }

    #[test]
    fn duplicate_ids_are_refused() {
        let mut task = valid_task();
        task.route[3].id = "slot-1".to_owned();
        assert_only_error(&task, "route[3].id", "already the id of route[1]");
    }

    #[test]
    fn empty_id_is_refused() {
        let mut task = valid_task();
        task.route[2].id = String::new();
        assert_only_error(&task, "route[2].id", "empty");
    }

    #[test]
    fn route_longer_than_the_cable_is_refused() {
        let mut task = valid_task();
        // Zig-zag across the whole board: three 0.5 m legs.
        task.route = vec![
            fixture("start", FixtureType::Start, 0.05, 0.05, 0.0),
            fixture("peg-a", FixtureType::Pivot, 0.55, 0.05, 0.0),
            fixture("peg-b", FixtureType::Pivot, 0.05, 0.40, 0.0),
            fixture("usb", FixtureType::Connector, 0.55, 0.40, 0.0),
        ];
        assert_only_error(&task, "route", "needs at least");
    }

    #[test]
    fn reach_bound_is_the_polyline_less_the_pass_radii() {
        let route = vec![
            fixture("start", FixtureType::Start, 0.10, 0.10, 0.0),
            fixture("peg", FixtureType::Pivot, 0.32, 0.10, 0.0),
            fixture("usb", FixtureType::Connector, 0.32, 0.30, 0.0),
        ];
        // Exit at x = 0.12: 0.20 to the peg, 0.20 up; less 2 * (0.006 + 0.002).
        let bound = cable_path_lower_bound_m(&route);
        assert!((bound - (0.40 - 0.016)).abs() < 1e-12, "bound {bound}");
    }

    #[test]
    fn every_error_is_reported_at_once() {
        let mut task = valid_task();
        task.route[1].kind = Some(FixtureType::Connector);
        task.route[2].pose.x = f64::NAN;
        task.route[4].wrap = None;
        task.route[5].id = "start".to_owned();
        let errors = errors_of(&task);
        let fields: Vec<&str> = errors.iter().map(|e| e.field.as_str()).collect();
        assert_eq!(
            fields,
            [
                "route[1].type",
                "route[2].pose.x",
                "route[4].wrap",
                "route[5].id"
            ],
            "{errors:?}"
        );
    }
}
