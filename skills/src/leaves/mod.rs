//! The generic leaves the primitives are built from, and the [`Leaf`] trait a
//! node type implements.
//!
//! | module | leaves |
//! |---|---|
//! | [`arm`] | `MoveToPose`, `MoveLine`, `MoveArc`, `HybridForceMotion`, `SlideAlongCable`, `ReadTcpPose` |
//! | [`gripper`] | `CloseUntilGripForce`, `OpenUntilGripForce`, `GripperMoveTo` |
//! | [`tactile`] | `GripForceAbove`, `GripForceBelow`, `TensionAbove`, `TorqueSpike`, `ForceDrop`, `ContactLost`, `ContactCentred`, `TcpNear` |
//! | [`plan`] | `PlanFollow`, `PlanPivot`, `PlanSlot`, `PlanInsert`, `SampleNearPoint`, `AlwaysSuccess`, `AlwaysFailure` |

use cablebt_hw::{Rig, TactileState};
use nalgebra::Isometry3;

use crate::blackboard::{Blackboard, PortBinding, read_port, write_port};
use crate::error::LeafError;
use crate::ports::PortData;
use crate::{NodeId, NodeStatus};

pub mod arm;
pub mod gripper;
pub mod plan;
pub mod tactile;

/// A leaf node's behaviour. One instance per node of a tree; it keeps whatever
/// state it needs between ticks.
///
/// # Contract
/// - `tick` starts the leaf if it is not running, and advances it otherwise. It
///   returns Running, Success or Failure; an `Err` counts as Failure with the
///   error as the reason. After Success or Failure the next tick starts afresh.
/// - `halt` is called when the leaf is Running and the tree abandons it (a
///   reactive condition failed, a timeout expired, a sibling won, a cancel). It
///   must leave the devices safe (stop the arm, hold the gripper) and forget the
///   running activity; it is never called on a leaf that is not Running.
/// - Neither blocks, and neither reads the wall clock: time is `ctx.now_s`.
pub trait Leaf: Send {
    /// Starts or advances the leaf.
    fn tick(&mut self, ctx: &mut LeafCtx<'_>) -> Result<NodeStatus, LeafError>;
    /// Stops the running activity.
    fn halt(&mut self, ctx: &mut LeafCtx<'_>);
}

/// What a leaf sees while it is ticked or halted.
pub struct LeafCtx<'a> {
    /// The devices.
    pub rig: &'a Rig,
    /// The rig time of this tick, s.
    pub now_s: f64,
    /// Time since the previous tick, s.
    pub dt_s: f64,
    /// The node being ticked.
    pub node_id: NodeId,
    pub(crate) ports: &'a [PortBinding],
    pub(crate) bb: &'a mut Blackboard,
    pub(crate) detail: Option<String>,
}

impl LeafCtx<'_> {
    /// Reads an input port (a literal, a default or a blackboard entry).
    pub fn input<T: PortData>(&self, name: &str) -> Result<T, LeafError> {
        read_port(self.ports, self.bb, name).map_err(|problem| LeafError::Port {
            port: name.to_string(),
            problem,
        })
    }

    /// Writes an output port's blackboard entry.
    pub fn output<T: PortData>(&mut self, name: &str, value: T) -> Result<(), LeafError> {
        write_port(self.ports, self.bb, name, value).map_err(|problem| LeafError::Port {
            port: name.to_string(),
            problem,
        })
    }

    /// Attaches a reason to this tick's status transition (shown in the trace).
    pub fn set_detail(&mut self, detail: impl Into<String>) {
        self.detail = Some(detail.into());
    }

    /// The tactile state for now (stale data is an error).
    pub fn tactile(&self) -> Result<TactileState, LeafError> {
        Ok(self.rig.touch.tactile_state(self.now_s)?)
    }

    /// The measured TCP pose in the board frame B.
    pub fn tcp_in_board(&self) -> Result<Isometry3<f64>, LeafError> {
        let state = self.rig.arm.state()?;
        Ok(crate::geometry::board_from_base() * state.tcp_in_base)
    }

    /// Streams a TCP target given in the board frame B.
    pub fn stream_tcp_in_board(&self, tcp_in_board: &Isometry3<f64>) -> Result<(), LeafError> {
        let tcp_in_base = cablebt_core::frames::base_from_board() * tcp_in_board;
        Ok(self.rig.arm.stream_pose(&tcp_in_base)?)
    }
}
