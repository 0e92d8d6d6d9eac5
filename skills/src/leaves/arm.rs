//! Arm motion leaves. Each computes its trajectory when it starts, from the
//! measured TCP pose, and streams one target a tick along it, never faster than
//! the spec's limits ([`cablebt_core::spec::arm`]). Halting stops the arm (and
//! leaves force mode where one was entered).
//!
//! Poses and directions on ports are in the board frame B; the leaves convert to
//! the robot base frame R when they command the arm.

use cablebt_core::spec::arm as arm_spec;
use cablebt_hw::{ForceModeCommand, Twist, Wrench};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use crate::error::LeafError;
use crate::geometry::interpolate;
use crate::leaves::{Leaf, LeafCtx};
use crate::library::{NodeLibrary, NodeSpec};
use crate::ports::{PortSpec, PortType};
use crate::{NodeCategory, NodeStatus};

/// The fraction of the spec's speed limits the leaves plan with, so that
/// rounding in a backend's own check never sees a target at the limit.
pub const SPEED_MARGIN: f64 = 0.99;

/// The largest linear TCP speed a leaf plans with, m/s.
pub fn max_linear_speed() -> f64 {
    arm_spec::MAX_LINEAR_SPEED_M_PER_S * SPEED_MARGIN
}

/// The largest angular TCP speed a leaf plans with, rad/s.
pub fn max_angular_speed() -> f64 {
    arm_spec::MAX_ANGULAR_SPEED_RAD_PER_S * SPEED_MARGIN
}

pub(super) fn speed(ctx: &LeafCtx<'_>, port: &str, limit: f64) -> Result<f64, LeafError> {
    let v: f64 = ctx.input(port)?;
    if v <= 0.0 {
        return Err(LeafError::Port {
            port: port.into(),
            problem: format!("{v} must be positive"),
        });
    }
    Ok(v.min(limit))
}

/// A planned trajectory: a function of the elapsed time, streamed tick by tick,
/// done once its end is streamed and the arm has reached it.
pub(super) struct Streamer {
    duration_s: f64,
    t_s: f64,
    settle_s: f64,
    last_target: Isometry3<f64>,
}

impl Streamer {
    pub(super) fn new(duration_s: f64, start: Isometry3<f64>) -> Self {
        Self {
            duration_s: duration_s.max(0.0),
            t_s: 0.0,
            settle_s: 0.0,
            last_target: start,
        }
    }

    /// Advances by `dt`; returns the path parameter in [0, 1].
    pub(super) fn advance(&mut self, dt_s: f64) -> f64 {
        self.t_s += dt_s.max(0.0);
        if self.duration_s <= 0.0 {
            1.0
        } else {
            (self.t_s / self.duration_s).min(1.0)
        }
    }

    pub(super) fn stream(
        &mut self,
        ctx: &mut LeafCtx<'_>,
        target: Isometry3<f64>,
    ) -> Result<(), LeafError> {
        ctx.stream_tcp_in_board(&target)?;
        self.last_target = target;
        Ok(())
    }

    /// [`Streamer::settle`] with the tolerance and timeout from the leaf's
    /// `tolerance_m` and `settle_timeout_s` ports.
    /// One tick of a timed path: while the path lasts, advances and streams
    /// `path(progress, time)` (time clamped to the duration); then settles on
    /// the last target within the leaf's tolerance ports.
    fn follow(
        &mut self,
        ctx: &mut LeafCtx<'_>,
        path: impl FnOnce(f64, f64) -> Isometry3<f64>,
    ) -> Result<NodeStatus, LeafError> {
        let streaming = self.t_s < self.duration_s || self.t_s == 0.0;
        let p = self.advance(ctx.dt_s);
        if streaming {
            let t = self.t_s.min(self.duration_s);
            self.stream(ctx, path(p, t))?;
        }
        if streaming || p < 1.0 {
            return Ok(NodeStatus::Running);
        }
        self.settle_from_ports(ctx)
    }

    fn settle_from_ports(&mut self, ctx: &mut LeafCtx<'_>) -> Result<NodeStatus, LeafError> {
        let tolerance_m: f64 = ctx.input("tolerance_m")?;
        let settle_timeout_s: f64 = ctx.input("settle_timeout_s")?;
        self.settle(ctx, tolerance_m, settle_timeout_s)
    }

    /// After the end is streamed: Success once the measured TCP is within
    /// `tolerance_m` of it, Failure after `settle_timeout_s` without.
    pub(super) fn settle(
        &mut self,
        ctx: &mut LeafCtx<'_>,
        tolerance_m: f64,
        settle_timeout_s: f64,
    ) -> Result<NodeStatus, LeafError> {
        let measured = ctx.tcp_in_board()?;
        let err = (measured.translation.vector - self.last_target.translation.vector).norm();
        if err <= tolerance_m {
            return Ok(NodeStatus::Success);
        }
        self.settle_s += ctx.dt_s.max(0.0);
        if self.settle_s > settle_timeout_s {
            return Err(LeafError::Failed(format!(
                "the TCP stayed {:.1} mm from the end of its path for {settle_timeout_s} s",
                err * 1e3
            )));
        }
        Ok(NodeStatus::Running)
    }
}

/// Returns a motion leaf's status, forgetting its run once it is no longer
/// running (done, failed or in error), so the next tick starts afresh.
pub(super) fn ended<T>(
    run: &mut Option<T>,
    out: Result<NodeStatus, LeafError>,
) -> Result<NodeStatus, LeafError> {
    if !matches!(out, Ok(NodeStatus::Running)) {
        *run = None;
    }
    out
}

pub(super) fn stop_arm(ctx: &mut LeafCtx<'_>) {
    ctx.stop_arm();
}

fn tolerance_ports() -> Vec<PortSpec> {
    vec![
        PortSpec::input(
            "tolerance_m",
            PortType::Float,
            Some("0.001"),
            "How close the measured TCP must come to the end of the path, m.",
        ),
        PortSpec::input(
            "settle_timeout_s",
            PortType::Float,
            Some("1.0"),
            "How long to wait at the end for the TCP to arrive before failing, s.",
        ),
    ]
}

/// Streams a straight line (position) and a slerp (orientation) to `target`.
#[derive(Default)]
pub struct MoveToPose {
    run: Option<(Streamer, Isometry3<f64>, Isometry3<f64>)>,
}

impl Leaf for MoveToPose {
    fn tick(&mut self, ctx: &mut LeafCtx<'_>) -> Result<NodeStatus, LeafError> {
        if self.run.is_none() {
            let start = ctx.motion_start()?;
            let goal: Isometry3<f64> = ctx.input("target")?;
            let v = speed(ctx, "speed_m_per_s", max_linear_speed())?;
            let w = speed(ctx, "angular_speed_rad_per_s", max_angular_speed())?;
            let d = (goal.translation.vector - start.translation.vector).norm();
            let a = start.rotation.angle_to(&goal.rotation);
            let duration = (d / v).max(a / w);
            self.run = Some((Streamer::new(duration, start), start, goal));
        }
        let Some((s, start, goal)) = self.run.as_mut() else {
            return Ok(NodeStatus::Failure);
        };
        let streaming = s.t_s < s.duration_s || s.t_s == 0.0;
        let p = s.advance(ctx.dt_s);
        if streaming {
            let target = interpolate(start, goal, p);
            s.stream(ctx, target)?;
            // Settle from the next tick on: one target a tick, so the next
            // motion's first target never lands in the same tick as this end.
            return Ok(NodeStatus::Running);
        }
        if streaming || p < 1.0 {
            return Ok(NodeStatus::Running);
        }
        let tol: f64 = ctx.input("tolerance_m")?;
        let settle: f64 = ctx.input("settle_timeout_s")?;
        let out = s.settle(ctx, tol, settle);
        ended(&mut self.run, out)
    }

    fn halt(&mut self, ctx: &mut LeafCtx<'_>) {
        self.run = None;
        stop_arm(ctx);
    }
}

/// Streams a straight line from where the TCP is, with an optional sideways
/// sinusoidal wiggle (the slot primitive's recovery).
#[derive(Default)]
pub struct MoveLine {
    run: Option<LineRun>,
}

struct LineRun {
    s: Streamer,
    start: Isometry3<f64>,
    delta: Vector3<f64>,
    wiggle: Vector3<f64>,
    wiggle_hz: f64,
}

impl Leaf for MoveLine {
    fn tick(&mut self, ctx: &mut LeafCtx<'_>) -> Result<NodeStatus, LeafError> {
        if self.run.is_none() {
            let start = ctx.motion_start()?;
            let dir: Vector3<f64> = ctx.input("direction")?;
            let Some(dir) = dir.try_normalize(1e-9) else {
                return Err(LeafError::Port {
                    port: "direction".into(),
                    problem: "is zero".into(),
                });
            };
            let distance: f64 = ctx.input("distance_m")?;
            let vmax = max_linear_speed();
            let mut v = speed(ctx, "speed_m_per_s", vmax)?;
            let amplitude: f64 = ctx.input::<f64>("wiggle_amplitude_m")?.abs();
            let axis: Vector3<f64> = ctx.input("wiggle_axis")?;
            let axis = axis - dir * dir.dot(&axis);
            let (wiggle, mut hz) = match axis.try_normalize(1e-9) {
                Some(a) if amplitude > 0.0 => (
                    a * amplitude,
                    ctx.input::<f64>("wiggle_frequency_hz")?.abs(),
                ),
                _ => (Vector3::zeros(), 0.0),
            };
            // Keep the wiggle's peak sideways speed under half the limit, and the
            // combined speed under the limit.
            let peak = |hz: f64| 2.0 * std::f64::consts::PI * hz * amplitude;
            if peak(hz) > 0.5 * vmax {
                hz = 0.5 * vmax / (2.0 * std::f64::consts::PI * amplitude);
            }
            v = v.min((vmax * vmax - peak(hz).powi(2)).max(0.0).sqrt());
            let duration = distance.abs() / v;
            self.run = Some(LineRun {
                s: Streamer::new(duration, start),
                start,
                delta: dir * distance,
                wiggle,
                wiggle_hz: hz,
            });
        }
        let Some(r) = self.run.as_mut() else {
            return Ok(NodeStatus::Failure);
        };
        let out = r.s.follow(ctx, |p, t| {
            let side = r.wiggle * (2.0 * std::f64::consts::PI * r.wiggle_hz * t).sin();
            let pos = r.start.translation.vector + r.delta * p + side;
            Isometry3::from_parts(Translation3::from(pos), r.start.rotation)
        });
        ended(&mut self.run, out)
    }

    fn halt(&mut self, ctx: &mut LeafCtx<'_>) {
        self.run = None;
        stop_arm(ctx);
    }
}

/// Streams a circular arc about a vertical axis through `center`, turning the
/// tool with it if asked.
#[derive(Default)]
pub struct MoveArc {
    run: Option<ArcRun>,
}

struct ArcRun {
    s: Streamer,
    start: Isometry3<f64>,
    center: Vector3<f64>,
    angle: f64,
    rotate_tool: bool,
}

impl Leaf for MoveArc {
    fn tick(&mut self, ctx: &mut LeafCtx<'_>) -> Result<NodeStatus, LeafError> {
        if self.run.is_none() {
            let start = ctx.motion_start()?;
            let c: Vector3<f64> = ctx.input("center")?;
            let center = Vector3::new(c.x, c.y, start.translation.z);
            let angle: f64 = ctx.input("angle_rad")?;
            let rotate_tool: bool = ctx.input("rotate_tool")?;
            let radius = (start.translation.vector - center).norm();
            if radius < 1e-3 {
                return Err(LeafError::Failed(format!(
                    "arc radius {:.2} mm is too small to move along",
                    radius * 1e3
                )));
            }
            let v = speed(ctx, "speed_m_per_s", max_linear_speed())?;
            let w = speed(ctx, "angular_speed_rad_per_s", max_angular_speed())?;
            let mut duration = radius * angle.abs() / v;
            if rotate_tool {
                duration = duration.max(angle.abs() / w);
            }
            self.run = Some(ArcRun {
                s: Streamer::new(duration, start),
                start,
                center,
                angle,
                rotate_tool,
            });
        }
        let Some(r) = self.run.as_mut() else {
            return Ok(NodeStatus::Failure);
        };
        let out = r.s.follow(ctx, |p, _| {
            let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), r.angle * p);
            let pos = r.center + turn * (r.start.translation.vector - r.center);
            let rot = if r.rotate_tool {
                turn * r.start.rotation
            } else {
                r.start.rotation
            };
            Isometry3::from_parts(Translation3::from(pos), rot)
        });
        ended(&mut self.run, out)
    }

    fn halt(&mut self, ctx: &mut LeafCtx<'_>) {
        self.run = None;
        stop_arm(ctx);
    }
}

/// Hybrid force-position motion: compliant along B's z, pressing down with
/// `force_n`, while the position axes follow a small spiral about the start
/// and the tool yaws back and forth about the vertical (the insertion
/// primitive's rotary exploration). Succeeds after `duration_s`.
#[derive(Default)]
pub struct HybridForceMotion {
    run: Option<ForceRun>,
}

struct ForceRun {
    t_s: f64,
    start: Isometry3<f64>,
    radius: f64,
    yaw_amplitude: f64,
    period_s: f64,
    duration_s: f64,
}

impl HybridForceMotion {
    fn step(&mut self, ctx: &mut LeafCtx<'_>) -> Result<NodeStatus, LeafError> {
        if self.run.is_none() {
            let start = ctx.motion_start()?;
            let force: f64 = ctx.input("force_n")?;
            let radius: f64 = ctx.input::<f64>("circle_radius_m")?.abs();
            let yaw_amplitude: f64 = ctx.input::<f64>("yaw_amplitude_rad")?.abs();
            let mut period_s: f64 = ctx.input("period_s")?;
            let duration_s: f64 = ctx.input("duration_s")?;
            let compliant: f64 = speed(ctx, "compliant_speed_m_per_s", max_linear_speed())?;
            if period_s <= 0.0 {
                return Err(LeafError::Port {
                    port: "period_s".into(),
                    problem: "must be positive".into(),
                });
            }
            // Peak speeds of the spiral (with its ramp) and of the yaw swing.
            let two_pi = 2.0 * std::f64::consts::PI;
            let linear_peak = |p: f64| radius * (two_pi + 1.0) / p;
            let angular_peak = |p: f64| yaw_amplitude * (two_pi + 1.0) / p;
            period_s = period_s
                .max(linear_peak(1.0) / (0.9 * max_linear_speed()))
                .max(angular_peak(1.0) / (0.9 * max_angular_speed()));
            let task_frame_in_base = cablebt_core::frames::base_from_board()
                * Isometry3::from_parts(start.translation, UnitQuaternion::identity());
            ctx.set_force_mode(&ForceModeCommand {
                task_frame_in_base,
                selection: [false, false, true, false, false, false],
                wrench_in_task: Wrench {
                    force_n: Vector3::new(0.0, 0.0, -force),
                    torque_nm: Vector3::zeros(),
                },
                compliant_speed_limit: Twist {
                    linear_m_per_s: Vector3::new(0.0, 0.0, compliant),
                    angular_rad_per_s: Vector3::zeros(),
                },
            })?;
            self.run = Some(ForceRun {
                t_s: 0.0,
                start,
                radius,
                yaw_amplitude,
                period_s,
                duration_s,
            });
        }
        let Some(r) = self.run.as_mut() else {
            return Ok(NodeStatus::Failure);
        };
        r.t_s += ctx.dt_s.max(0.0);
        if r.t_s > r.duration_s {
            // Ends in a tick of its own, without streaming, so the next motion's
            // first target is this tick's only one.
            self.run = None;
            ctx.end_force_mode()?;
            return Ok(NodeStatus::Success);
        }
        let t = r.t_s;
        let phase = 2.0 * std::f64::consts::PI * t / r.period_s;
        let ramp = (t / r.period_s).min(1.0);
        let offset = Vector3::new(phase.cos() - 1.0, phase.sin(), 0.0) * (r.radius * ramp);
        let yaw = r.yaw_amplitude * ramp * phase.sin();
        let rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw) * r.start.rotation;
        let target =
            Isometry3::from_parts(Translation3::from(r.start.translation.vector + offset), rot);
        ctx.stream_tcp_in_board(&target)?;
        Ok(NodeStatus::Running)
    }
}

impl Leaf for HybridForceMotion {
    fn tick(&mut self, ctx: &mut LeafCtx<'_>) -> Result<NodeStatus, LeafError> {
        let out = self.step(ctx);
        if out.is_err() && self.run.take().is_some() {
            let _ = ctx.end_force_mode();
            stop_arm(ctx);
        }
        out
    }

    fn halt(&mut self, ctx: &mut LeafCtx<'_>) {
        if self.run.take().is_some()
            && let Err(e) = ctx.end_force_mode()
        {
            tracing::warn!(node = ctx.node_id, error = %e, "end_force_mode failed during halt");
        }
        stop_arm(ctx);
    }
}

/// Writes the measured tool x axis (where a held cable runs), levelled into the
/// board plane, to `direction`.
#[derive(Default)]
pub struct ReadToolHeading;

impl Leaf for ReadToolHeading {
    fn tick(&mut self, ctx: &mut LeafCtx<'_>) -> Result<NodeStatus, LeafError> {
        let x = ctx.tcp_in_board()?.rotation * Vector3::x();
        let level = Vector3::new(x.x, x.y, 0.0);
        let direction = level.try_normalize(1e-9).unwrap_or_else(Vector3::x);
        ctx.output("direction", direction)?;
        Ok(NodeStatus::Success)
    }

    fn halt(&mut self, _ctx: &mut LeafCtx<'_>) {}
}

/// Writes the measured TCP pose (in B) to `pose` (the hand-off between
/// primitives).
#[derive(Default)]
pub struct ReadTcpPose;

impl Leaf for ReadTcpPose {
    fn tick(&mut self, ctx: &mut LeafCtx<'_>) -> Result<NodeStatus, LeafError> {
        let pose = ctx.tcp_in_board()?;
        ctx.output("pose", pose)?;
        Ok(NodeStatus::Success)
    }

    fn halt(&mut self, _ctx: &mut LeafCtx<'_>) {}
}

pub(crate) fn register(lib: &mut NodeLibrary) {
    use PortType::{Bool, Float, Pose3, Vector3 as V3};
    let speed = |d: &str| {
        PortSpec::input(
            "speed_m_per_s",
            Float,
            Some(d),
            "Linear TCP speed, m/s (capped at the spec's limit).",
        )
    };
    let angular = || {
        PortSpec::input(
            "angular_speed_rad_per_s",
            Float,
            Some("0.3"),
            "Angular TCP speed, rad/s (capped at the spec's limit).",
        )
    };
    let mut ports = vec![
        PortSpec::input("target", Pose3, None, "TCP pose to reach, in B."),
        speed("0.03"),
        angular(),
    ];
    ports.extend(tolerance_ports());
    lib.add(NodeSpec::leaf(
        "MoveToPose",
        NodeCategory::Action,
        "Moves the TCP in a straight line to a pose, turning it on the way.",
        ports,
        || Box::new(MoveToPose::default()),
    ));

    let mut ports = vec![
        PortSpec::input(
            "direction",
            V3,
            None,
            "Direction of travel in B (normalised).",
        ),
        PortSpec::input("distance_m", Float, None, "Length of the line, m."),
        speed("0.02"),
        PortSpec::input(
            "wiggle_axis",
            V3,
            Some("0;0;0"),
            "Sideways wiggle direction in B (zero: no wiggle).",
        ),
        PortSpec::input(
            "wiggle_amplitude_m",
            Float,
            Some("0"),
            "Wiggle amplitude, m.",
        ),
        PortSpec::input(
            "wiggle_frequency_hz",
            Float,
            Some("2"),
            "Wiggle frequency, Hz (lowered to keep under the speed limit).",
        ),
    ];
    ports.extend(tolerance_ports());
    lib.add(NodeSpec::leaf(
        "MoveLine",
        NodeCategory::Action,
        "Moves the TCP along a straight line from where it is, optionally wiggling sideways.",
        ports,
        || Box::new(MoveLine::default()),
    ));

    let mut ports = vec![
        PortSpec::input(
            "center",
            V3,
            None,
            "A point on the arc's vertical axis, in B (z ignored).",
        ),
        PortSpec::input(
            "angle_rad",
            Float,
            None,
            "Angle to turn, rad, counter-clockwise seen from above.",
        ),
        speed("0.02"),
        angular(),
        PortSpec::input(
            "rotate_tool",
            Bool,
            Some("true"),
            "Whether the tool turns with the arc.",
        ),
    ];
    ports.extend(tolerance_ports());
    lib.add(NodeSpec::leaf(
        "MoveArc",
        NodeCategory::Action,
        "Moves the TCP along a circular arc about a vertical axis.",
        ports,
        || Box::new(MoveArc::default()),
    ));

    lib.add(NodeSpec::leaf("HybridForceMotion", NodeCategory::Action,
        "Presses down along B's z with a force while the other axes spiral about the start and the tool yaws back and forth.",
        vec![
            PortSpec::input("force_n", Float, Some("2.0"), "Force the tool exerts downward, N."),
            PortSpec::input("circle_radius_m", Float, Some("0.002"), "Radius the spiral grows to in its first period, m."),
            PortSpec::input("yaw_amplitude_rad", Float, Some("0.3"), "Amplitude of the yaw swing about the vertical, rad."),
            PortSpec::input("period_s", Float, Some("2.0"), "Period of spiral and swing, s (lengthened to keep under the speed limits)."),
            PortSpec::input("duration_s", Float, Some("6.0"), "How long to explore before succeeding, s."),
            PortSpec::input("compliant_speed_m_per_s", Float, Some("0.01"), "Speed limit along the compliant axis, m/s."),
        ],
        || Box::new(HybridForceMotion::default())));

    lib.add(NodeSpec::leaf(
        "ReadToolHeading",
        NodeCategory::Action,
        "Writes the measured tool x axis (where a held cable runs), in the board plane, to a blackboard entry.",
        vec![PortSpec::output(
            "direction",
            V3,
            "Unit direction of T's x levelled into B's plane.",
        )],
        || Box::new(ReadToolHeading),
    ));
    lib.add(NodeSpec::leaf(
        "ReadTcpPose",
        NodeCategory::Action,
        "Writes the measured TCP pose, in B, to a blackboard entry.",
        vec![PortSpec::output(
            "pose",
            Pose3,
            "The measured TCP pose in B.",
        )],
        || Box::new(ReadTcpPose),
    ));
}
