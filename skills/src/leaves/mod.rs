//! The generic leaves the primitives are built from, and the [`Leaf`] trait a
//! node type implements.
//!
//! | module | leaves |
//! |---|---|
//! | [`arm`] | `MoveToPose`, `MoveLine`, `MoveArc`, `HybridForceMotion`, `ReadTcpPose` |
//! | [`slide`] | `SlideAlongCable` |
//! | [`gripper`] | `CloseUntilGripForce`, `OpenUntilGripForce`, `GripperMoveTo` |
//! | [`tactile`] | `GripForceAbove`, `GripForceBelow`, `TensionAbove`, `TorqueSpike`, `ForceDrop`, `ContactLost`, `ContactCentred`, `TcpNear` |
//! | [`pivot`] | `WrapAboutPeg` |
//! | [`plan`] | `PlanFollow`, `PlanPivot`, `PlanInsert`, `SampleNearPoint`, `AlwaysSuccess`, `AlwaysFailure` |
//! | [`slot`] | `PlanSlot` |
//! | [`insert`] | `LocatePlug`, `SpiralForceSearch`, `DepthReached`, `TurnHalfAbout` (the insertion's own) |
//! | [`baseline`] | `GripperGrasp`, `PlanBaselineFollow`, `PlanBaselinePivot`, `PlanBaselineSlot`, `PlanBaselineInsert` (the open-loop baseline) |

use cablebt_hw::{Rig, TactileState};
use nalgebra::Isometry3;

use crate::blackboard::{Blackboard, PortBinding, read_port, write_port};
use crate::error::LeafError;
use crate::ports::PortData;
use crate::{NodeId, NodeStatus};

pub mod arm;
pub mod baseline;
pub mod gripper;
pub mod insert;
pub mod pivot;
pub mod plan;
pub mod slide;
pub mod slot;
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
    /// The last TCP target streamed by any leaf of this tree, in B, until the
    /// arm was stopped or left force mode.
    pub(crate) arm_target: &'a mut Option<Isometry3<f64>>,
}

/// How far the measured TCP may be from the last streamed target for a new
/// motion to start from that target rather than from the measured pose, m.
pub const CONTINUE_FROM_TARGET_M: f64 = 0.005;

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

    /// The arm's state now (pose, twist, wrist wrench, mode).
    pub fn arm_state(&self) -> Result<cablebt_hw::ArmState, LeafError> {
        Ok(self.rig.arm.state()?)
    }

    /// The measured TCP pose in the board frame B.
    pub fn tcp_in_board(&self) -> Result<Isometry3<f64>, LeafError> {
        let state = self.rig.arm.state()?;
        Ok(crate::geometry::board_from_base() * state.tcp_in_base)
    }

    /// Streams a TCP target given in the board frame B.
    pub fn stream_tcp_in_board(&mut self, tcp_in_board: &Isometry3<f64>) -> Result<(), LeafError> {
        let tcp_in_base = cablebt_core::frames::base_from_board() * tcp_in_board;
        self.rig.arm.stream_pose(&tcp_in_base)?;
        *self.arm_target = Some(*tcp_in_board);
        Ok(())
    }

    /// Where a new motion starts, in B: the last streamed target while the arm
    /// is tracking it (within [`CONTINUE_FROM_TARGET_M`]), so consecutive motions
    /// join without a jump; otherwise the measured pose.
    pub fn motion_start(&self) -> Result<Isometry3<f64>, LeafError> {
        let measured = self.tcp_in_board()?;
        Ok(match *self.arm_target {
            Some(t)
                if (t.translation.vector - measured.translation.vector).norm()
                    <= CONTINUE_FROM_TARGET_M =>
            {
                t
            }
            _ => measured,
        })
    }

    /// Stops the arm (it holds the pose reached); errors are logged, not returned,
    /// as this runs in halts.
    pub fn stop_arm(&mut self) {
        *self.arm_target = None;
        if let Err(e) = self.rig.arm.stop() {
            tracing::warn!(node = self.node_id, error = %e, "arm stop failed");
        }
    }

    /// Enters or updates force mode.
    pub fn set_force_mode(
        &mut self,
        command: &cablebt_hw::ForceModeCommand,
    ) -> Result<(), LeafError> {
        Ok(self.rig.arm.set_force_mode(command)?)
    }

    /// Leaves force mode (the arm holds the pose reached).
    pub fn end_force_mode(&mut self) -> Result<(), LeafError> {
        *self.arm_target = None;
        Ok(self.rig.arm.end_force_mode()?)
    }
}
