//! What an execution reports, in domain types a recorder can keep (serde) and the
//! gRPC edge converts to `cablebt.v1.ExecutionEvent`.

use cablebt_skills::{NodeId, NodeStatus, PrimitiveInfo};
use nalgebra::{Vector2, Vector3};
use serde::{Deserialize, Serialize};

/// Where an execution stands (ROS 2 action goal states).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ExecutionState {
    /// Accepted; the control loop has not ticked yet.
    Accepted,
    /// The control loop is ticking the tree.
    Executing,
    /// A cancel was asked for; the tree is being halted.
    Canceling,
    /// Final: the tree succeeded.
    Succeeded,
    /// Final: stopped on request.
    Canceled,
    /// Final: failed (tree failure, device error, time-out, shutdown).
    Aborted,
}

impl ExecutionState {
    /// Whether the execution has ended.
    pub fn is_terminal(self) -> bool {
        matches!(
            self,
            ExecutionState::Succeeded | ExecutionState::Canceled | ExecutionState::Aborted
        )
    }

    /// The API's upper-case name (`EXECUTING`, ...).
    pub fn name(self) -> &'static str {
        match self {
            ExecutionState::Accepted => "ACCEPTED",
            ExecutionState::Executing => "EXECUTING",
            ExecutionState::Canceling => "CANCELING",
            ExecutionState::Succeeded => "SUCCEEDED",
            ExecutionState::Canceled => "CANCELED",
            ExecutionState::Aborted => "ABORTED",
        }
    }
}

impl std::fmt::Display for ExecutionState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Why an execution ended ABORTED, as a code an orchestrator can act on (the
/// failure reason says the rest). Successful and cancelled executions have none.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Fault {
    /// The tree failed without a device error in the failing primitive (a
    /// skill gave up: a cable never felt, a plug never seated).
    TreeFailed,
    /// The arm stopped protectively. The execution ends at the first tick that
    /// sees it: never retried.
    ProtectiveStop,
    /// A tick did not complete within the watchdog's limit (a device call that
    /// hangs): the arm was stopped and the tick's thread abandoned.
    Watchdog,
    /// A node panicked.
    NodePanic,
    /// A device stopped answering (a lost link) in the failing
    /// primitive.
    Communication,
    /// A device's data was too old to use (a stale tactile stream) in the
    /// failing primitive.
    StaleData,
    /// A device refused a command in the failing primitive (out of workspace,
    /// over a speed limit, not ready).
    DeviceRefused,
    /// The execution ran past its time limit.
    TimeLimit,
    /// The server shut down.
    Shutdown,
    /// The control loop itself failed (a bug).
    Internal,
}

impl Fault {
    /// The fault a device error of `kind` stands for.
    pub fn of_device_error(kind: cablebt_hw::ErrorKind) -> Fault {
        match kind {
            cablebt_hw::ErrorKind::ProtectiveStop => Fault::ProtectiveStop,
            cablebt_hw::ErrorKind::Communication => Fault::Communication,
            cablebt_hw::ErrorKind::StaleData => Fault::StaleData,
            _ => Fault::DeviceRefused,
        }
    }
}

/// Which primitive of the task a subtree runs.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct PrimitiveRef {
    /// The subtree's root node.
    pub node_id: NodeId,
    /// Index in the route of the fixture it works on.
    pub route_index: usize,
    /// That fixture's id.
    pub fixture_id: String,
    /// The primitive's name (`follow`, `pivot`, `slot`, `insert`).
    pub primitive: String,
}

impl PrimitiveRef {
    /// The reference for node `node_id` carrying `info`.
    pub fn new(node_id: NodeId, info: &PrimitiveInfo) -> Self {
        PrimitiveRef {
            node_id,
            route_index: info.route_index,
            fixture_id: info.fixture_id.clone(),
            primitive: info.primitive.clone(),
        }
    }
}

/// Primitives done out of all.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Progress {
    /// Primitives finished with success.
    pub primitives_done: u32,
    /// All primitives of the tree.
    pub primitives_total: u32,
}

/// How an execution ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExecutionResult {
    /// SUCCEEDED, CANCELED or ABORTED.
    pub state: ExecutionState,
    /// Why it did not succeed.
    pub failure_reason: Option<String>,
    /// The fault code of an ABORTED end.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fault: Option<Fault>,
    /// How far it got.
    pub progress: Progress,
    /// Ticks run.
    pub tick_count: u64,
    /// Rig time from the start of the loop to the end, s.
    pub elapsed_s: f64,
}

/// One event of an execution's log.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// Position in the log: 0, 1, 2, ... without gaps.
    pub sequence: u64,
    /// The tick count when it happened (0 before the first tick).
    pub tick: u64,
    /// Rig time, s.
    pub time_s: f64,
    /// What happened.
    pub kind: EventKind,
}

impl Event {
    /// A node's change of status as one line of a trace (`t = 12.34 s    name:
    /// Running -> Success (detail)`), or `None` for other events.
    pub fn node_line(&self) -> Option<String> {
        match &self.kind {
            EventKind::NodeStatus {
                name,
                previous,
                status,
                detail,
                ..
            } => Some(format!(
                "t = {:7.2} s    {name}: {previous:?} -> {status:?}{}",
                self.time_s,
                detail
                    .as_deref()
                    .map(|d| format!(" ({d})"))
                    .unwrap_or_default()
            )),
            _ => None,
        }
    }
}

/// What happened.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum EventKind {
    /// The execution changed state (`previous` is `None` for the first event).
    StateChanged {
        /// The state before.
        previous: Option<ExecutionState>,
        /// The state now.
        state: ExecutionState,
        /// Why, where there is more to say.
        reason: Option<String>,
    },
    /// A tree node changed status.
    NodeStatus {
        /// The node.
        node_id: NodeId,
        /// Its name.
        name: String,
        /// Its status before.
        previous: NodeStatus,
        /// Its status now.
        status: NodeStatus,
        /// What the node said.
        detail: Option<String>,
    },
    /// A primitive's subtree began to run.
    PrimitiveStarted {
        /// Which.
        primitive: PrimitiveRef,
    },
    /// A primitive's subtree finished (Success, Failure) or was halted (Idle).
    PrimitiveFinished {
        /// Which.
        primitive: PrimitiveRef,
        /// How it ended.
        status: NodeStatus,
        /// What its root node said.
        detail: Option<String>,
    },
    /// The primitive count changed.
    Progress(Progress),
    /// The execution ended; always the last event.
    Finished(ExecutionResult),
    /// The tactile perception's readout, with the gripper and the TCP (about
    /// ten a second of rig time while the tree runs).
    TactileSample(TactileSample),
}

/// The tactile perception's readout at one tick, with the gripper's and the
/// arm's state where they could be read. Pad frame P.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TactileSample {
    /// Whether something (the cable) touches the pad.
    pub contact: bool,
    /// Normal (grip) force, N.
    pub normal_force_n: f64,
    /// Shear force on the gel, N, in P.
    pub shear_n: Vector2<f64>,
    /// In-plane torque, N m, positive counter-clockwise.
    pub torque_nm: f64,
    /// The contact ellipse's centre in P, m.
    pub contact_center_m: Vector2<f64>,
    /// The contact ellipse's major-axis angle from P's x toward y, rad.
    pub contact_angle_rad: f64,
    /// Contact area, m^2.
    pub contact_area_m2: f64,
    /// Markers matched to the reference grid in the newest frame.
    pub markers_tracked: u32,
    /// How old the tactile data was when read, s.
    pub age_s: f64,
    /// Opening between the fingers, m.
    pub gripper_width_m: Option<f64>,
    /// The gripper's grip force, N.
    pub gripper_force_n: Option<f64>,
    /// Measured TCP position in the robot base frame R, m.
    pub tcp_position_in_base_m: Option<Vector3<f64>>,
}

impl TactileSample {
    /// The sample of `tactile`, with the gripper's and the arm's state where
    /// given.
    pub fn of(
        tactile: &cablebt_hw::TactileState,
        gripper: Option<&cablebt_hw::GripperState>,
        arm: Option<&cablebt_hw::ArmState>,
    ) -> TactileSample {
        TactileSample {
            contact: tactile.contact,
            normal_force_n: tactile.normal_force_n,
            shear_n: tactile.shear_n,
            torque_nm: tactile.torque_nm,
            contact_center_m: tactile.contact_center_m,
            contact_angle_rad: tactile.contact_angle_rad,
            contact_area_m2: tactile.contact_area_m2,
            markers_tracked: tactile.markers_tracked,
            age_s: tactile.age_s,
            gripper_width_m: gripper.map(|g| g.width_m),
            gripper_force_n: gripper.map(|g| g.force_n),
            tcp_position_in_base_m: arm.map(|a| a.tcp_in_base.translation.vector),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn events_round_trip_through_json_for_recorders() {
        let events = [
            Event {
                sequence: 0,
                tick: 0,
                time_s: 0.0,
                kind: EventKind::StateChanged {
                    previous: None,
                    state: ExecutionState::Accepted,
                    reason: None,
                },
            },
            Event {
                sequence: 1,
                tick: 3,
                time_s: 0.012,
                kind: EventKind::NodeStatus {
                    node_id: 7,
                    name: "down to the grasp".into(),
                    previous: NodeStatus::Running,
                    status: NodeStatus::Idle,
                    detail: Some("halted: cancelled".into()),
                },
            },
            Event {
                sequence: 2,
                tick: 3,
                time_s: 0.012,
                kind: EventKind::Finished(ExecutionResult {
                    state: ExecutionState::Canceled,
                    failure_reason: Some("cancel requested".into()),
                    fault: None,
                    progress: Progress {
                        primitives_done: 1,
                        primitives_total: 6,
                    },
                    tick_count: 3,
                    elapsed_s: 0.012,
                }),
            },
        ];
        let json = serde_json::to_string(&events).unwrap();
        assert!(json.contains(r#""event":"node_status""#), "{json}");
        let back: Vec<Event> = serde_json::from_str(&json).unwrap();
        assert_eq!(back, events);
    }
}
