//! Tactile (and pose) conditions. Each reads the tactile state for this tick
//! (`rig.touch.tactile_state(now_s)`) and answers Success or Failure at once,
//! with the measured value as the trace detail. Stale data is a Failure whose
//! reason says how old it was.
//!
//! Quantities are in the pad frame P (see `cablebt-hw`): the cable runs along
//! its contact's major axis; *tension* is the shear component along that axis.

use cablebt_hw::TactileState;
use nalgebra::{Isometry3, Vector2};

use crate::error::LeafError;
use crate::leaves::{Leaf, LeafCtx};
use crate::library::{NodeLibrary, NodeSpec};
use crate::ports::{PortSpec, PortType};
use crate::{NodeCategory, NodeStatus};

type Eval = fn(&mut LeafCtx<'_>) -> Result<(bool, String), LeafError>;

/// A condition leaf: one check a tick.
pub struct Condition {
    eval: Eval,
}

impl Leaf for Condition {
    fn tick(&mut self, ctx: &mut LeafCtx<'_>) -> Result<NodeStatus, LeafError> {
        let (ok, detail) = (self.eval)(ctx)?;
        tracing::trace!(target: "cablebt_skills::conditions", node = ctx.node_id, t_s = ctx.now_s, ok, %detail);
        ctx.set_detail(detail);
        Ok(if ok {
            NodeStatus::Success
        } else {
            NodeStatus::Failure
        })
    }

    fn halt(&mut self, _ctx: &mut LeafCtx<'_>) {}
}

/// The shear component along the cable in the pad, N (0 without contact).
///
/// A cable held across the fingers runs along the pad's x (T's x): the fingers
/// force it there, so the pad's x is a steadier axis than the contact ellipse's,
/// whose angle is poorly defined for a short imprint at the pad's edge.
pub fn tension_n(s: &TactileState) -> f64 {
    if !s.contact {
        return 0.0;
    }
    s.shear_n.dot(&Vector2::x()).abs()
}

fn grip_above(ctx: &mut LeafCtx<'_>) -> Result<(bool, String), LeafError> {
    let t: f64 = ctx.input("threshold_n")?;
    let f = ctx.tactile()?.normal_force_n;
    Ok((f > t, format!("grip force {f:.2} N vs {t} N")))
}

fn grip_below(ctx: &mut LeafCtx<'_>) -> Result<(bool, String), LeafError> {
    let t: f64 = ctx.input("threshold_n")?;
    let f = ctx.tactile()?.normal_force_n;
    Ok((f < t, format!("grip force {f:.2} N vs {t} N")))
}

fn tension_above(ctx: &mut LeafCtx<'_>) -> Result<(bool, String), LeafError> {
    let t: f64 = ctx.input("threshold_n")?;
    let offset: f64 = ctx.input("offset_n")?;
    let f = tension_n(&ctx.tactile()?);
    Ok((
        f - offset > t,
        format!("tension {f:.2} N ({offset:.2} N tare) vs {t} N"),
    ))
}

fn torque_spike(ctx: &mut LeafCtx<'_>) -> Result<(bool, String), LeafError> {
    let t: f64 = ctx.input("threshold_nm")?;
    let rate_t: f64 = ctx.input("rate_threshold_nm_per_s")?;
    let sign: String = ctx.input("sign")?;
    let s = ctx.tactile()?;
    let (torque, rate) = match sign.as_str() {
        "ccw" => (s.torque_nm, s.torque_rate_nm_per_s),
        "cw" => (-s.torque_nm, -s.torque_rate_nm_per_s),
        "any" => (s.torque_nm.abs(), s.torque_rate_nm_per_s.abs()),
        other => {
            return Err(LeafError::Port {
                port: "sign".into(),
                problem: format!("{other:?} is not ccw, cw or any"),
            });
        }
    };
    let spike = torque > t || rate > rate_t;
    Ok((
        spike,
        format!(
            "{sign} torque {:.4} N m (rate {:.3} N m/s) vs {t} N m",
            torque, rate
        ),
    ))
}

fn force_drop(ctx: &mut LeafCtx<'_>) -> Result<(bool, String), LeafError> {
    let r: f64 = ctx.input("rate_n_per_s")?;
    let s = ctx.tactile()?;
    let rate = s.shear_rate_n_per_s;
    Ok((
        rate < -r.abs(),
        format!("tension rate {rate:.2} N/s vs -{} N/s", r.abs()),
    ))
}

fn contact_lost(ctx: &mut LeafCtx<'_>) -> Result<(bool, String), LeafError> {
    let min_area: f64 = ctx.input("min_area_m2")?;
    let s = ctx.tactile()?;
    let lost = !s.contact || s.contact_area_m2 < min_area;
    Ok((
        lost,
        format!(
            "contact {} area {:.2} mm^2",
            s.contact,
            s.contact_area_m2 * 1e6
        ),
    ))
}

fn contact_centred(ctx: &mut LeafCtx<'_>) -> Result<(bool, String), LeafError> {
    let tol: f64 = ctx.input("tolerance_m")?;
    let s = ctx.tactile()?;
    let off = s.contact_center_m.y;
    Ok((
        s.contact && off.abs() <= tol,
        format!("cable {:.2} mm off the pad centre", off * 1e3),
    ))
}

fn contact_force_above(ctx: &mut LeafCtx<'_>) -> Result<(bool, String), LeafError> {
    let t: f64 = ctx.input("threshold_n")?;
    let f = ctx.arm_state()?.tcp_wrench_in_base.force_n.norm();
    Ok((f > t, format!("wrist force {f:.1} N vs {t} N")))
}

fn tcp_near(ctx: &mut LeafCtx<'_>) -> Result<(bool, String), LeafError> {
    let target: Isometry3<f64> = ctx.input("target")?;
    let tol: f64 = ctx.input("tolerance_m")?;
    let d = (ctx.tcp_in_board()?.translation.vector - target.translation.vector).norm();
    Ok((d <= tol, format!("TCP {:.1} mm from target", d * 1e3)))
}

/// Writes the tension the pad feels now to `tension_n` (a tare for
/// `TensionAbove`'s `offset_n`).
#[derive(Default)]
pub struct ReadTension;

impl Leaf for ReadTension {
    fn tick(&mut self, ctx: &mut LeafCtx<'_>) -> Result<NodeStatus, LeafError> {
        let f = tension_n(&ctx.tactile()?);
        ctx.output("tension_n", f)?;
        ctx.set_detail(format!("tension {f:.2} N"));
        Ok(NodeStatus::Success)
    }

    fn halt(&mut self, _ctx: &mut LeafCtx<'_>) {}
}

pub(crate) fn register(lib: &mut NodeLibrary) {
    lib.add(NodeSpec::leaf(
        "ReadTension",
        NodeCategory::Action,
        "Writes the tension the pad feels now to a blackboard entry (a tare).",
        vec![PortSpec::output(
            "tension_n",
            PortType::Float,
            "The shear along the cable now, N.",
        )],
        || Box::new(ReadTension),
    ));
    use PortType::{Float, Pose3, Text};
    let mut add = |name: &str, description: &str, ports: Vec<PortSpec>, eval: Eval| {
        lib.add(NodeSpec::leaf(
            name,
            NodeCategory::Condition,
            description,
            ports,
            move || Box::new(Condition { eval }),
        ));
    };
    let threshold = |d: &str, what: &str| PortSpec::input("threshold_n", Float, Some(d), what);
    add(
        "GripForceAbove",
        "Succeeds while the tactile grip (normal) force exceeds a threshold.",
        vec![threshold("1.5", "Grip force, N.")],
        grip_above,
    );
    add(
        "GripForceBelow",
        "Succeeds while the tactile grip (normal) force is below a threshold.",
        vec![threshold("0.3", "Grip force, N.")],
        grip_below,
    );
    add(
        "TensionAbove",
        "Succeeds while the shear along the cable (its tension, or a push along it) exceeds a threshold.",
        vec![
            threshold("0.8", "Tension above the tare, N."),
            PortSpec::input(
                "offset_n",
                Float,
                Some("0"),
                "Tare subtracted first (from ReadTension), N.",
            ),
        ],
        tension_above,
    );
    add(
        "TorqueSpike",
        "Succeeds while the in-plane torque of the given sign, or its rate, exceeds a threshold.",
        vec![
            PortSpec::input("threshold_nm", Float, Some("0.004"), "Torque, N m."),
            PortSpec::input(
                "rate_threshold_nm_per_s",
                Float,
                Some("inf"),
                "Torque rate, N m/s (inf: ignore the rate).",
            ),
            PortSpec::input(
                "sign",
                Text,
                Some("any"),
                "ccw (positive on screen), cw, or any.",
            ),
        ],
        torque_spike,
    );
    add(
        "ContactForceAbove",
        "Succeeds while the force the arm's wrist sensor measures (its magnitude) exceeds a threshold: the tool pressing on something, well before the protective stop.",
        vec![threshold("10.0", "Wrist force, N.")],
        contact_force_above,
    );
    add(
        "ForceDrop",
        "Succeeds while the force along the cable is falling faster than a rate (a sudden drop).",
        vec![PortSpec::input(
            "rate_n_per_s",
            Float,
            Some("5.0"),
            "Rate of fall, N/s.",
        )],
        force_drop,
    );
    add(
        "ContactLost",
        "Succeeds when nothing touches the pad (or the contact is smaller than an area).",
        vec![PortSpec::input(
            "min_area_m2",
            Float,
            Some("0"),
            "Smallest contact area that still counts, m^2.",
        )],
        contact_lost,
    );
    add(
        "ContactCentred",
        "Succeeds while the cable touches the pad within a distance of its centre line.",
        vec![PortSpec::input(
            "tolerance_m",
            Float,
            Some("0.002"),
            "Largest offset of the contact centre along pad y, m.",
        )],
        contact_centred,
    );
    add(
        "TcpNear",
        "Succeeds when the measured TCP is within a distance of a target position.",
        vec![
            PortSpec::input(
                "target",
                Pose3,
                None,
                "Target pose in B (position compared).",
            ),
            PortSpec::input("tolerance_m", Float, Some("0.003"), "Distance, m."),
        ],
        tcp_near,
    );
}
