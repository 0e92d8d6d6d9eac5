//! Every conversion between the wire types of `cablebt.v1` and the domain types,
//! in one place.
//!
//! Unknown or unspecified enum values on the wire become `None` in the domain, so
//! validation names the field; a fixture without a pose is refused here, naming
//! `route[i].pose`, together with every other problem of the task.

use cablebt_core::{
    Fixture, FixtureType, Pose2D, Task, ValidationError, WrapDirection, validate_task,
};
use cablebt_proto::v1;
use cablebt_skills::{NodeCategory, NodeInfo, NodeStatus, PortInfo, SkillInfo};

use crate::events::{
    Event, EventKind, ExecutionResult, ExecutionState, Fault, PrimitiveRef, Progress, TactileSample,
};
use crate::execution::ExecutionSnapshot;

/// The domain task of a wire task. Refuses fixtures without a pose, listing
/// them with every other validation failure of the task.
pub fn task_from_proto(task: &v1::Task) -> Result<Task, Vec<ValidationError>> {
    if let Some(too_long) = cablebt_core::validate::route_length_problem(task.route.len()) {
        return Err(vec![too_long]);
    }
    let mut missing_pose = Vec::new();
    let route = task
        .route
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let pose = match &f.pose {
                Some(p) => Pose2D {
                    x: p.x,
                    y: p.y,
                    yaw: p.yaw,
                },
                None => {
                    missing_pose.push(i);
                    Pose2D {
                        x: f64::NAN,
                        y: f64::NAN,
                        yaw: f64::NAN,
                    }
                }
            };
            Fixture {
                id: f.id.clone(),
                kind: fixture_type_from_proto(f.r#type),
                pose,
                wrap: wrap_from_proto(f.wrap),
            }
        })
        .collect();
    let domain = Task {
        board_id: task.board_id.clone(),
        route,
    };
    if missing_pose.is_empty() {
        return Ok(domain);
    }
    // The missing poses stand as NaN, which validation reports per coordinate
    // and otherwise leaves out of the geometric checks: report them once, as
    // missing, with everything else validation finds.
    let mut errors: Vec<ValidationError> = missing_pose
        .iter()
        .map(|i| ValidationError::new(format!("route[{i}].pose"), "is required"))
        .collect();
    if let Err(found) = validate_task(&domain) {
        errors.extend(found.into_iter().filter(|e| {
            !missing_pose
                .iter()
                .any(|i| e.field.starts_with(&format!("route[{i}].pose.")))
        }));
    }
    Err(cablebt_core::cap_problems(errors))
}

/// The wire task of a domain task.
pub fn task_to_proto(task: &Task) -> v1::Task {
    v1::Task {
        board_id: task.board_id.clone(),
        route: task
            .route
            .iter()
            .map(|f| v1::Fixture {
                id: f.id.clone(),
                r#type: f
                    .kind
                    .map_or(v1::FixtureType::Unspecified, fixture_type_to_proto)
                    as i32,
                pose: Some(v1::Pose2D {
                    x: f.pose.x,
                    y: f.pose.y,
                    yaw: f.pose.yaw,
                }),
                wrap: f.wrap.map_or(v1::WrapDirection::Unspecified, wrap_to_proto) as i32,
            })
            .collect(),
    }
}

fn fixture_type_from_proto(value: i32) -> Option<FixtureType> {
    match v1::FixtureType::try_from(value).ok()? {
        v1::FixtureType::Unspecified => None,
        v1::FixtureType::Start => Some(FixtureType::Start),
        v1::FixtureType::Pivot => Some(FixtureType::Pivot),
        v1::FixtureType::Slot => Some(FixtureType::Slot),
        v1::FixtureType::Connector => Some(FixtureType::Connector),
    }
}

fn fixture_type_to_proto(kind: FixtureType) -> v1::FixtureType {
    match kind {
        FixtureType::Start => v1::FixtureType::Start,
        FixtureType::Pivot => v1::FixtureType::Pivot,
        FixtureType::Slot => v1::FixtureType::Slot,
        FixtureType::Connector => v1::FixtureType::Connector,
    }
}

fn wrap_from_proto(value: i32) -> Option<WrapDirection> {
    match v1::WrapDirection::try_from(value).ok()? {
        v1::WrapDirection::Unspecified => None,
        v1::WrapDirection::Ccw => Some(WrapDirection::Ccw),
        v1::WrapDirection::Cw => Some(WrapDirection::Cw),
    }
}

fn wrap_to_proto(wrap: WrapDirection) -> v1::WrapDirection {
    match wrap {
        WrapDirection::Ccw => v1::WrapDirection::Ccw,
        WrapDirection::Cw => v1::WrapDirection::Cw,
    }
}

/// The wire value of an execution state.
pub fn state_to_proto(state: ExecutionState) -> v1::ExecutionState {
    match state {
        ExecutionState::Accepted => v1::ExecutionState::Accepted,
        ExecutionState::Executing => v1::ExecutionState::Executing,
        ExecutionState::Canceling => v1::ExecutionState::Canceling,
        ExecutionState::Succeeded => v1::ExecutionState::Succeeded,
        ExecutionState::Canceled => v1::ExecutionState::Canceled,
        ExecutionState::Aborted => v1::ExecutionState::Aborted,
    }
}

/// The wire value of a node status.
pub fn node_status_to_proto(status: NodeStatus) -> v1::NodeStatus {
    match status {
        NodeStatus::Idle => v1::NodeStatus::Idle,
        NodeStatus::Running => v1::NodeStatus::Running,
        NodeStatus::Success => v1::NodeStatus::Success,
        NodeStatus::Failure => v1::NodeStatus::Failure,
    }
}

fn category_to_proto(category: NodeCategory) -> v1::NodeCategory {
    match category {
        NodeCategory::Control => v1::NodeCategory::Control,
        NodeCategory::Decorator => v1::NodeCategory::Decorator,
        NodeCategory::Action => v1::NodeCategory::Action,
        NodeCategory::Condition => v1::NodeCategory::Condition,
        NodeCategory::SubTree => v1::NodeCategory::Subtree,
    }
}

fn progress_to_proto(progress: Progress) -> v1::Progress {
    v1::Progress {
        primitives_done: progress.primitives_done,
        primitives_total: progress.primitives_total,
    }
}

fn primitive_to_proto(p: &PrimitiveRef) -> v1::PrimitiveRef {
    v1::PrimitiveRef {
        node_id: p.node_id,
        route_index: u32::try_from(p.route_index).unwrap_or(u32::MAX),
        fixture_id: p.fixture_id.clone(),
        primitive: p.primitive.clone(),
    }
}

/// The wire form of a fault code (`None`: UNSPECIFIED).
pub fn fault_to_proto(fault: Option<Fault>) -> v1::FaultCode {
    use v1::FaultCode as F;
    match fault {
        None => F::Unspecified,
        Some(Fault::TreeFailed) => F::FaultTreeFailed,
        Some(Fault::ProtectiveStop) => F::FaultProtectiveStop,
        Some(Fault::Watchdog) => F::FaultWatchdog,
        Some(Fault::NodePanic) => F::FaultNodePanic,
        Some(Fault::Communication) => F::FaultCommunication,
        Some(Fault::StaleData) => F::FaultStaleData,
        Some(Fault::DeviceRefused) => F::FaultDeviceRefused,
        Some(Fault::TimeLimit) => F::FaultTimeLimit,
        Some(Fault::Shutdown) => F::FaultShutdown,
        Some(Fault::Internal) => F::FaultInternal,
    }
}

fn result_to_proto(r: &ExecutionResult) -> v1::ExecutionResult {
    v1::ExecutionResult {
        state: state_to_proto(r.state) as i32,
        failure_reason: r.failure_reason.clone().unwrap_or_default(),
        fault_code: fault_to_proto(r.fault) as i32,
        progress: Some(progress_to_proto(r.progress)),
        tick_count: r.tick_count,
        elapsed_s: r.elapsed_s,
    }
}

fn sample_to_proto(s: &TactileSample) -> v1::TactileSample {
    let tcp = s.tcp_position_in_base_m;
    v1::TactileSample {
        contact: s.contact,
        normal_force_n: s.normal_force_n,
        shear_x_n: s.shear_n.x,
        shear_y_n: s.shear_n.y,
        torque_nm: s.torque_nm,
        contact_center_x_m: s.contact_center_m.x,
        contact_center_y_m: s.contact_center_m.y,
        contact_angle_rad: s.contact_angle_rad,
        contact_area_m2: s.contact_area_m2,
        markers_tracked: s.markers_tracked,
        age_s: s.age_s,
        gripper_width_m: s.gripper_width_m,
        gripper_force_n: s.gripper_force_n,
        tcp_x_m: tcp.map(|p| p.x),
        tcp_y_m: tcp.map(|p| p.y),
        tcp_z_m: tcp.map(|p| p.z),
    }
}

/// The wire form of a recorded event.
pub fn event_to_proto(event: &Event) -> v1::ExecutionEvent {
    use v1::execution_event::Event as E;
    let body = match &event.kind {
        EventKind::StateChanged {
            previous,
            state,
            reason,
        } => E::StateChanged(v1::StateChanged {
            previous: previous.map_or(v1::ExecutionState::Unspecified, state_to_proto) as i32,
            state: state_to_proto(*state) as i32,
            reason: reason.clone().unwrap_or_default(),
        }),
        EventKind::NodeStatus {
            node_id,
            name,
            previous,
            status,
            detail,
        } => E::NodeStatusChanged(v1::NodeStatusChanged {
            node_id: *node_id,
            name: name.clone(),
            previous: node_status_to_proto(*previous) as i32,
            status: node_status_to_proto(*status) as i32,
            detail: detail.clone().unwrap_or_default(),
        }),
        EventKind::PrimitiveStarted { primitive } => E::PrimitiveStarted(v1::PrimitiveStarted {
            primitive: Some(primitive_to_proto(primitive)),
        }),
        EventKind::PrimitiveFinished {
            primitive,
            status,
            detail,
        } => E::PrimitiveFinished(v1::PrimitiveFinished {
            primitive: Some(primitive_to_proto(primitive)),
            status: node_status_to_proto(*status) as i32,
            detail: detail.clone().unwrap_or_default(),
        }),
        EventKind::Progress(progress) => E::Progress(progress_to_proto(*progress)),
        EventKind::Finished(result) => E::Result(result_to_proto(result)),
        EventKind::TactileSample(sample) => E::TactileSample(sample_to_proto(sample)),
    };
    v1::ExecutionEvent {
        sequence: event.sequence,
        tick: event.tick,
        time_s: event.time_s,
        event: Some(body),
    }
}

/// The wire form of an execution's state.
pub fn execution_to_proto(e: &ExecutionSnapshot) -> v1::Execution {
    v1::Execution {
        id: e.id.clone(),
        state: state_to_proto(e.state) as i32,
        failure_reason: e.failure_reason.clone().unwrap_or_default(),
        fault_code: fault_to_proto(e.fault) as i32,
        board_id: e.board_id.clone(),
        progress: Some(progress_to_proto(e.progress)),
        tick_count: e.tick_count,
        started_at_s: e.started_at_s.unwrap_or_default(),
        elapsed_s: e.elapsed_s,
        event_count: e.event_count,
        recording_path: e.recording_path.clone().unwrap_or_default(),
        current_primitive: e.current_primitive.as_ref().map(primitive_to_proto),
        tick_stats: Some(v1::TickStats {
            count: e.tick_stats.count,
            overruns: e.tick_stats.overruns,
            duration_p50_s: e.tick_stats.duration_p50_s,
            duration_p99_s: e.tick_stats.duration_p99_s,
            duration_max_s: e.tick_stats.duration_max_s,
        }),
        request_id: e.request_id.clone().unwrap_or_default(),
        failure_mode: e.failure_mode.clone().unwrap_or_default(),
        accepted_unix_s: e.accepted_unix_s,
    }
}

/// The wire form of a tree: its nodes with `statuses` (by node id; a node
/// without one is IDLE) and its XML.
pub fn tree_to_proto(nodes: &[NodeInfo], statuses: &[NodeStatus], xml: String) -> v1::Tree {
    let root_id = nodes
        .iter()
        .find(|n| n.parent.is_none())
        .map_or(0, |n| n.id);
    v1::Tree {
        root_id,
        nodes: nodes
            .iter()
            .map(|n| v1::TreeNode {
                id: n.id,
                parent_id: n.parent,
                children: n.children.clone(),
                name: n.name.clone(),
                kind: n.kind.clone(),
                category: category_to_proto(n.category) as i32,
                ports: n
                    .ports
                    .iter()
                    .map(|(name, value)| v1::PortValue {
                        name: name.clone(),
                        value: value.clone(),
                    })
                    .collect(),
                primitive: n
                    .primitive
                    .as_ref()
                    .map(|p| primitive_to_proto(&PrimitiveRef::new(n.id, p))),
                status: node_status_to_proto(
                    statuses
                        .get(n.id as usize)
                        .copied()
                        .unwrap_or(NodeStatus::Idle),
                ) as i32,
            })
            .collect(),
        xml,
    }
}

/// The wire form of a node type or primitive.
pub fn skill_to_proto(skill: &SkillInfo) -> v1::Skill {
    v1::Skill {
        name: skill.name.clone(),
        category: category_to_proto(skill.category) as i32,
        description: skill.description.clone(),
        ports: skill.ports.iter().map(port_to_proto).collect(),
    }
}

fn port_to_proto(port: &PortInfo) -> v1::PortSpec {
    let direction = match port.direction.as_str() {
        "input" => v1::PortDirection::Input,
        "output" => v1::PortDirection::Output,
        "inout" => v1::PortDirection::Inout,
        _ => v1::PortDirection::Unspecified,
    };
    v1::PortSpec {
        name: port.name.clone(),
        direction: direction as i32,
        type_name: port.type_name.clone(),
        default_value: port.default.clone(),
        description: port.description.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wire_fixture(id: &str, kind: i32, pose: Option<(f64, f64)>) -> v1::Fixture {
        v1::Fixture {
            id: id.to_owned(),
            r#type: kind,
            pose: pose.map(|(x, y)| v1::Pose2D { x, y, yaw: 0.0 }),
            wrap: 0,
        }
    }

    #[test]
    fn unknown_enum_value_becomes_none_and_validation_names_it() {
        let wire = v1::Task {
            board_id: "b".into(),
            route: vec![
                wire_fixture("s", v1::FixtureType::Start as i32, Some((0.1, 0.1))),
                wire_fixture("x", 42, Some((0.3, 0.3))),
                wire_fixture("c", v1::FixtureType::Connector as i32, Some((0.4, 0.1))),
            ],
        };
        let task = task_from_proto(&wire).unwrap();
        assert_eq!(task.route[1].kind, None);
        let errors = validate_task(&task).unwrap_err();
        assert_eq!(errors[0].field, "route[1].type", "{errors:?}");
    }

    #[test]
    fn missing_pose_is_named_once_with_the_other_errors() {
        let wire = v1::Task {
            board_id: "b".into(),
            route: vec![
                wire_fixture("s", v1::FixtureType::Start as i32, None),
                wire_fixture("c", v1::FixtureType::Slot as i32, Some((0.4, 0.1))),
            ],
        };
        let errors = task_from_proto(&wire).unwrap_err();
        let fields: Vec<&str> = errors.iter().map(|e| e.field.as_str()).collect();
        assert_eq!(fields, ["route[0].pose", "route[1].type"], "{errors:?}");
    }

    #[test]
    fn task_round_trips_through_the_wire() {
        let wire = v1::Task {
            board_id: "b".into(),
            route: vec![v1::Fixture {
                wrap: v1::WrapDirection::Cw as i32,
                ..wire_fixture("p", v1::FixtureType::Pivot as i32, Some((0.2, 0.3)))
            }],
        };
        let task = task_from_proto(&wire).unwrap();
        assert_eq!(task.route[0].wrap, Some(WrapDirection::Cw));
        assert_eq!(task_to_proto(&task), wire);
    }
}
