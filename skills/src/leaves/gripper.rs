//! Gripper leaves. Each starts one gripper [`Operation`] and maps it to Running;
//! the force-triggered ones watch the tactile grip force and stop the fingers
//! when it crosses the threshold. Halting cancels the operation and stops the
//! fingers where they are (a held force is kept: the gripper holds).

use cablebt_core::spec::gripper as gripper_spec;
use cablebt_hw::{OpState, Operation};

use crate::error::LeafError;
use crate::leaves::{Leaf, LeafCtx};
use crate::library::{NodeLibrary, NodeSpec};
use crate::ports::{PortSpec, PortType};
use crate::{NodeCategory, NodeStatus};

/// Cancels the leaf's gripper operation, if any, and stops the fingers (a
/// failed stop is logged: a halt cannot fail).
pub(crate) fn stop_gripper(ctx: &LeafCtx<'_>, op: Option<Operation>) {
    if let Some(op) = op {
        op.cancel();
    }
    if let Err(e) = ctx.rig.gripper.stop() {
        tracing::warn!(node = ctx.node_id, error = %e, "gripper stop failed");
    }
}

fn finished(op: &Operation) -> Result<Option<OpState>, LeafError> {
    match op.poll() {
        OpState::Running => Ok(None),
        OpState::Failed(e) => Err(LeafError::from(e)),
        other => Ok(Some(other)),
    }
}

fn speed(ctx: &LeafCtx<'_>) -> Result<f64, LeafError> {
    let v: f64 = ctx.input("speed_m_per_s")?;
    if v <= 0.0 {
        return Err(LeafError::Port {
            port: "speed_m_per_s".into(),
            problem: format!("{v} must be positive"),
        });
    }
    Ok(v.min(gripper_spec::MAX_SPEED_M_PER_S))
}

/// Closes slowly (a force-limited grasp) until the grip force GelSight measures
/// exceeds `force_n`, then stops the fingers, which keep their force (holding).
/// If the gripper holds before the tactile force is seen, the leaf waits
/// `settle_s` for the tactile data (75 ms latency) before failing.
#[derive(Default)]
pub struct CloseUntilGripForce {
    op: Option<Operation>,
    waited_s: f64,
}

impl CloseUntilGripForce {
    fn step(&mut self, ctx: &mut LeafCtx<'_>) -> Result<NodeStatus, LeafError> {
        let threshold: f64 = ctx.input("force_n")?;
        let touch = ctx.tactile()?;
        if touch.normal_force_n > threshold {
            if let Some(op) = self.op.take()
                && !op.poll().is_done()
            {
                ctx.rig.gripper.stop()?;
            }
            ctx.set_detail(format!(
                "grip force {:.2} N > {threshold} N",
                touch.normal_force_n
            ));
            return Ok(NodeStatus::Success);
        }
        let Some(op) = &self.op else {
            let force: f64 = ctx.input("grasp_force_n")?;
            let force = force.clamp(gripper_spec::MIN_FORCE_N, gripper_spec::MAX_FORCE_N);
            self.op = Some(ctx.rig.gripper.grasp(force, speed(ctx)?)?);
            self.waited_s = 0.0;
            return Ok(NodeStatus::Running);
        };
        match finished(op)? {
            None => Ok(NodeStatus::Running),
            Some(OpState::Succeeded) => {
                let settle: f64 = ctx.input("settle_s")?;
                self.waited_s += ctx.dt_s.max(0.0);
                if self.waited_s <= settle {
                    return Ok(NodeStatus::Running);
                }
                self.op = None;
                Err(LeafError::Failed(format!(
                    "gripper holds, but the tactile grip force stayed at {:.2} N, not above {threshold} N",
                    touch.normal_force_n
                )))
            }
            Some(_) => {
                self.op = None;
                Err(LeafError::Failed("the grasp was cancelled".into()))
            }
        }
    }
}

/// The gripper leaves that drive one operation: a failed step or a halt stops
/// the fingers and drops the operation.
macro_rules! gripper_operation_leaf {
    ($leaf:ty) => {
        impl Leaf for $leaf {
            fn tick(&mut self, ctx: &mut LeafCtx<'_>) -> Result<NodeStatus, LeafError> {
                let out = self.step(ctx);
                if out.is_err() {
                    stop_gripper(ctx, self.op.take());
                }
                out
            }

            fn halt(&mut self, ctx: &mut LeafCtx<'_>) {
                stop_gripper(ctx, self.op.take());
            }
        }
    };
}

gripper_operation_leaf!(CloseUntilGripForce);

/// Opens slowly until the grip force GelSight measures falls below `force_n`,
/// then stops the fingers (the cable stays lightly between them).
///
/// With `step_m` > 0 (the default) the fingers open in steps of `step_m`,
/// each followed by `settle_s` for the tactile reading to catch up (its 75 ms
/// latency would otherwise carry a continuous opening well past the light
/// contact: the pads' grip falls from a few newtons to nothing over a few
/// tenths of a millimetre); with `step_m` = 0 they open continuously at the
/// speed and stop once the reading falls below the threshold.
#[derive(Default)]
pub struct OpenUntilGripForce {
    op: Option<Operation>,
    start_width_m: Option<f64>,
    /// Time waited since the last step ended, s (stepping only).
    settled_s: Option<f64>,
    /// Widening by `beyond_m` once let go (the operation is `op`): what to
    /// report when it ends.
    widening: Option<String>,
}

impl OpenUntilGripForce {
    fn done(&mut self, ctx: &mut LeafCtx<'_>, detail: String) -> Result<NodeStatus, LeafError> {
        self.op = None;
        self.start_width_m = None;
        self.settled_s = None;
        let beyond: f64 = ctx.input("beyond_m")?;
        if beyond > 0.0 {
            let max_width = ctx
                .input::<f64>("max_width_m")?
                .min(gripper_spec::MAX_WIDTH_M);
            let opened = ctx.rig.gripper.state()?.width_m;
            let target = (opened + beyond).min(max_width.max(opened));
            self.op = Some(ctx.rig.gripper.move_to(target, speed(ctx)?)?);
            self.widening = Some(format!("{detail}, then {:.2} mm", target * 1e3));
            return Ok(NodeStatus::Running);
        }
        ctx.set_detail(detail);
        Ok(NodeStatus::Success)
    }

    fn step(&mut self, ctx: &mut LeafCtx<'_>) -> Result<NodeStatus, LeafError> {
        if self.widening.is_some() {
            if let Some(op) = &self.op
                && finished(op)?.is_none()
            {
                return Ok(NodeStatus::Running);
            }
            self.op = None;
            if let Some(detail) = self.widening.take() {
                ctx.set_detail(detail);
            }
            return Ok(NodeStatus::Success);
        }
        let threshold: f64 = ctx.input("force_n")?;
        let step_m: f64 = ctx.input("step_m")?;
        let max_width = ctx
            .input::<f64>("max_width_m")?
            .min(gripper_spec::MAX_WIDTH_M);
        let touch = ctx.tactile()?;
        let opened = ctx.rig.gripper.state()?.width_m;
        if step_m > 0.0 {
            return self.step_wise(
                ctx,
                threshold,
                step_m,
                max_width,
                opened,
                touch.normal_force_n,
            );
        }
        // Always let go of the grasp first: a force reading already below the
        // threshold must not leave the gripper squeezing.
        let Some(op) = &self.op else {
            self.start_width_m = Some(opened);
            self.op = Some(ctx.rig.gripper.release(max_width, speed(ctx)?)?);
            return Ok(NodeStatus::Running);
        };
        let started = self.start_width_m.unwrap_or(opened);
        if touch.normal_force_n < threshold && opened > started + MIN_OPENING_M {
            ctx.rig.gripper.stop()?;
            return self.done(
                ctx,
                format!(
                    "grip force {:.2} N < {threshold} N at {:.2} mm",
                    touch.normal_force_n,
                    opened * 1e3
                ),
            );
        }
        match finished(op)? {
            None => Ok(NodeStatus::Running),
            // Open to the widest allowed: loose enough whatever the reading.
            Some(_) => self.done(
                ctx,
                format!(
                    "opened to {:.2} mm (grip force {:.2} N)",
                    opened * 1e3,
                    touch.normal_force_n
                ),
            ),
        }
    }

    fn step_wise(
        &mut self,
        ctx: &mut LeafCtx<'_>,
        threshold: f64,
        step_m: f64,
        max_width: f64,
        opened: f64,
        force_n: f64,
    ) -> Result<NodeStatus, LeafError> {
        if let Some(op) = &self.op {
            if finished(op)?.is_none() {
                return Ok(NodeStatus::Running);
            }
            self.op = None;
            self.settled_s = Some(0.0);
            return Ok(NodeStatus::Running);
        }
        match self.settled_s {
            Some(waited) => {
                let settle: f64 = ctx.input("settle_s")?;
                if waited < settle {
                    self.settled_s = Some(waited + ctx.dt_s.max(0.0));
                    return Ok(NodeStatus::Running);
                }
                if force_n < threshold {
                    return self.done(
                        ctx,
                        format!(
                            "grip force {force_n:.2} N < {threshold} N at {:.2} mm",
                            opened * 1e3
                        ),
                    );
                }
                if opened >= max_width - 1e-9 {
                    return self.done(
                        ctx,
                        format!(
                            "opened to {:.2} mm (grip force {force_n:.2} N)",
                            opened * 1e3
                        ),
                    );
                }
            }
            None => self.start_width_m = Some(opened),
        }
        // One more step: a position move, so the grasp's force control lets go.
        self.settled_s = None;
        let target = (opened + step_m).min(max_width);
        self.op = Some(ctx.rig.gripper.move_to(target, speed(ctx)?)?);
        Ok(NodeStatus::Running)
    }
}

/// The least opening before a low force reading counts as let go, m.
const MIN_OPENING_M: f64 = 0.0002;

impl Leaf for OpenUntilGripForce {
    fn tick(&mut self, ctx: &mut LeafCtx<'_>) -> Result<NodeStatus, LeafError> {
        let out = self.step(ctx);
        if out.is_err() {
            self.halt(ctx);
        }
        out
    }

    fn halt(&mut self, ctx: &mut LeafCtx<'_>) {
        let op = self.op.take();
        *self = OpenUntilGripForce::default();
        stop_gripper(ctx, op);
    }
}

/// Moves the fingers to a width (no force control).
#[derive(Default)]
pub struct GripperMoveTo {
    op: Option<Operation>,
}

impl Leaf for GripperMoveTo {
    fn tick(&mut self, ctx: &mut LeafCtx<'_>) -> Result<NodeStatus, LeafError> {
        let Some(op) = &self.op else {
            let width: f64 = ctx.input("width_m")?;
            let op = ctx.rig.gripper.move_to(width, speed(ctx)?)?;
            // A call with nothing to do may hand back a finished operation.
            if let Some(state) = finished(&op)? {
                return Ok(if state == OpState::Succeeded {
                    NodeStatus::Success
                } else {
                    NodeStatus::Failure
                });
            }
            self.op = Some(op);
            return Ok(NodeStatus::Running);
        };
        match finished(op) {
            Ok(None) => Ok(NodeStatus::Running),
            Ok(Some(OpState::Succeeded)) => {
                self.op = None;
                Ok(NodeStatus::Success)
            }
            Ok(Some(_)) => {
                self.op = None;
                Err(LeafError::Failed("gripper motion was cancelled".into()))
            }
            Err(e) => {
                self.op = None;
                Err(e)
            }
        }
    }

    fn halt(&mut self, ctx: &mut LeafCtx<'_>) {
        stop_gripper(ctx, self.op.take());
    }
}

pub(crate) fn register(lib: &mut NodeLibrary) {
    use PortType::Float;
    let speed = |d: &str| {
        PortSpec::input(
            "speed_m_per_s",
            Float,
            Some(d),
            "Finger speed, m/s (capped at the gripper's limit).",
        )
    };
    lib.add(NodeSpec::leaf(
        "CloseUntilGripForce",
        NodeCategory::Action,
        "Closes the gripper slowly until the tactile grip force exceeds a threshold, then holds.",
        vec![
            PortSpec::input(
                "force_n",
                Float,
                Some("1.5"),
                "Tactile grip force to exceed, N.",
            ),
            speed("0.01"),
            PortSpec::input(
                "grasp_force_n",
                Float,
                Some("5.0"),
                "Force limit of the gripper's grasp, N (5 to 80).",
            ),
            PortSpec::input(
                "settle_s",
                Float,
                Some("0.2"),
                "How long to wait for the tactile force once the gripper holds, s.",
            ),
        ],
        || Box::new(CloseUntilGripForce::default()),
    ));
    lib.add(NodeSpec::leaf("OpenUntilGripForce", NodeCategory::Action,
        "Opens the gripper slowly until the tactile grip force falls below a threshold, then stops.",
        vec![
            PortSpec::input("force_n", Float, Some("0.3"), "Tactile grip force to fall below, N."),
            speed("0.005"),
            PortSpec::input("max_width_m", Float, Some("0.03"), "Width at which to give up opening, m."),
            PortSpec::input("step_m", Float, Some("0"), "Opening a step, m (0: open continuously)."),
            PortSpec::input("settle_s", Float, Some("0.1"), "Wait after each step for the tactile reading, s."),
            PortSpec::input("beyond_m", Float, Some("0"), "Further opening once the grip is let go, m (a loose cage round the cable)."),
        ],
        || Box::new(OpenUntilGripForce::default())));
    lib.add(NodeSpec::leaf(
        "GripperMoveTo",
        NodeCategory::Action,
        "Moves the fingers to a width.",
        vec![
            PortSpec::input("width_m", Float, None, "Opening between the fingers, m."),
            speed("0.05"),
        ],
        || Box::new(GripperMoveTo::default()),
    ));
}
