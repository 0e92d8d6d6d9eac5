//! The pivot primitive's own motion: wrapping a held cable round a peg.
//!
//! `WrapAboutPeg` moves the fingers on a circle about the peg's axis, turning
//! the tool so that T's x stays along the cable where it enters the fingers:
//! along the straight line from where the cable comes from while that line
//! clears the shaft, and along the tangent from the shaft to the fingers once
//! the cable has met it. The circle's radius is a closed loop on the tension
//! the pad feels (the shear along the cable): above the target tension the
//! fingers move in toward the peg, below it out, within a band, so the cable
//! is kept taut against the shaft while it winds on. The wrap's sense is the
//! sign of the angle; the shaft's radius is the spec's (plus the cable's).

use cablebt_core::spec;
use nalgebra::{Translation3, Vector2, Vector3};

use crate::error::LeafError;
use crate::geometry::tool_down_pose;
use crate::leaves::arm::{max_angular_speed, max_linear_speed};
use crate::leaves::tactile::tension_n;
use crate::leaves::{Leaf, LeafCtx};
use crate::library::{NodeLibrary, NodeSpec};
use crate::ports::{PortSpec, PortType};
use crate::{NodeCategory, NodeStatus};

/// How far to turn from the polar angle `phi` to `until` in the sense `s`
/// (+1 counter-clockwise), rad in [0, 2 pi): a direction just passed (within
/// [`PASSED_TOLERANCE_RAD`]) counts as reached.
pub fn remaining_turn_rad(phi: f64, until: f64, s: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    let a = (s * (until - phi)).rem_euclid(tau);
    if a > tau - PASSED_TOLERANCE_RAD {
        0.0
    } else {
        a
    }
}

/// How far past its end direction a wrap may start and count as done, rad.
pub const PASSED_TOLERANCE_RAD: f64 = 0.2;

/// Where the centreline of a cable lying against the shaft runs, m from the axis.
pub fn wrap_radius_m() -> f64 {
    spec::pivot::SHAFT_RADIUS_M + 0.5 * spec::cable::DIAMETER_M
}

/// The heading (yaw of T's x in B, rad) of a cable that comes from `from`,
/// winds round a circle of radius `r` about `peg` in the sense `s` (+1
/// counter-clockwise) and reaches the fingers at `f`: along `from -> f` while
/// that line passes the peg on the side it winds from at `r` or more, else
/// along the tangent from the circle to `f`.
pub fn cable_heading_at_fingers(
    from: Vector2<f64>,
    peg: Vector2<f64>,
    f: Vector2<f64>,
    r: f64,
    s: f64,
) -> f64 {
    cable_heading(from, peg, f, r, s, false).0
}

/// [`cable_heading_at_fingers`], and whether the cable is on the shaft; once
/// `wrapped` it stays on it (the fingers going on round past the incoming
/// cable do not unwind it).
pub fn cable_heading(
    from: Vector2<f64>,
    peg: Vector2<f64>,
    f: Vector2<f64>,
    r: f64,
    s: f64,
    wrapped: bool,
) -> (f64, bool) {
    let line = f - from;
    let len = line.norm().max(1e-9);
    let to_peg = peg - from;
    // The peg's distance to the line's left (counter-clockwise: the peg on
    // the cable's left), signed by the wrap.
    let side = s * (line.x * to_peg.y - line.y * to_peg.x) / len;
    if !wrapped && side >= r {
        return (line.y.atan2(line.x), false);
    }
    let radial = f - peg;
    let d = radial.norm().max(r + 1e-6);
    let phi = radial.y.atan2(radial.x);
    let back = (r / d).acos();
    let t = peg + r * Vector2::new((phi - s * back).cos(), (phi - s * back).sin());
    let dir = f - t;
    (dir.y.atan2(dir.x), true)
}

/// The `WrapAboutPeg` leaf (see the module).
#[derive(Default)]
pub struct WrapAboutPeg {
    run: Option<WrapRun>,
}

struct WrapRun {
    center: Vector2<f64>,
    from: Vector2<f64>,
    z: f64,
    radius: f64,
    phi: f64,
    turned: f64,
    angle: f64,
    omega: f64,
    settle_s: f64,
    wrapped: bool,
    heading: f64,
}

impl WrapAboutPeg {
    fn start(ctx: &mut LeafCtx<'_>) -> Result<WrapRun, LeafError> {
        let start = ctx.motion_start()?;
        let c: Vector3<f64> = ctx.input("center")?;
        let from: Vector3<f64> = ctx.input("cable_from")?;
        let until: Vector3<f64> = ctx.input("until")?;
        let wrap: String = ctx.input("wrap")?;
        let sense = match wrap.to_ascii_lowercase().as_str() {
            "ccw" => 1.0,
            "cw" => -1.0,
            other => {
                return Err(LeafError::Port {
                    port: "wrap".into(),
                    problem: format!("{other:?} is not ccw or cw"),
                });
            }
        };
        let v: f64 = ctx.input("speed_m_per_s")?;
        let w: f64 = ctx.input("angular_speed_rad_per_s")?;
        let radial = start.translation.vector.xy() - c.xy();
        let radius = radial.norm();
        if radius < 1e-3 || v <= 0.0 || w <= 0.0 {
            return Err(LeafError::Failed(format!(
                "cannot wrap at radius {:.1} mm, speed {v} m/s, {w} rad/s",
                radius * 1e3
            )));
        }
        let max_r: f64 = ctx.input("max_radius_m")?;
        let phi = radial.y.atan2(radial.x);
        let angle = sense * remaining_turn_rad(phi, until.y.atan2(until.x), sense);
        let omega = w
            .min(max_angular_speed())
            .min(v.min(max_linear_speed()) / radius.max(max_r));
        Ok(WrapRun {
            center: c.xy(),
            from: from.xy(),
            z: start.translation.z,
            radius,
            phi,
            turned: 0.0,
            angle,
            omega,
            settle_s: 0.0,
            wrapped: false,
            heading: crate::geometry::heading_of(&start),
        })
    }
}

impl Leaf for WrapAboutPeg {
    fn tick(&mut self, ctx: &mut LeafCtx<'_>) -> Result<NodeStatus, LeafError> {
        if self.run.is_none() {
            self.run = Some(Self::start(ctx)?);
        }
        let target_n: f64 = ctx.input("tension_n")?;
        let gain: f64 = ctx.input("radius_gain_m_per_s_per_n")?;
        let min_r: f64 = ctx.input("min_radius_m")?;
        let max_r: f64 = ctx.input("max_radius_m")?;
        let tension = if gain != 0.0 {
            tension_n(&ctx.tactile()?)
        } else {
            0.0
        };
        let Some(r) = self.run.as_mut() else {
            return Ok(NodeStatus::Failure);
        };
        let dt = ctx.dt_s.max(0.0);
        let remaining = r.angle.abs() - r.turned;
        if remaining > 0.0 {
            let step = (r.omega * dt).min(remaining);
            r.turned += step;
            r.phi += r.angle.signum() * step;
            if gain != 0.0 {
                // Too taut: in toward the peg; slack: out.
                let rate =
                    (-gain * (tension - target_n)).clamp(-max_linear_speed(), max_linear_speed());
                r.radius = (r.radius + rate * dt).clamp(min_r.min(max_r), max_r);
            }
            let f = r.center + r.radius * Vector2::new(r.phi.cos(), r.phi.sin());
            let (want, wrapped) = cable_heading(
                r.from,
                r.center,
                f,
                wrap_radius_m(),
                r.angle.signum(),
                r.wrapped,
            );
            r.wrapped = wrapped;
            // Turn toward it no faster than the angular limit allows.
            let max_turn = max_angular_speed() * dt;
            let err = cablebt_core::frames::wrap_angle(want - r.heading);
            r.heading += err.clamp(-max_turn, max_turn);
            let pose = tool_down_pose(Vector3::new(f.x, f.y, r.z), r.heading);
            ctx.stream_tcp_in_board(&pose)?;
            ctx.set_detail(format!(
                "turned {:.0} deg at radius {:.1} mm, tension {tension:.2} N",
                r.turned.to_degrees(),
                r.radius * 1e3
            ));
            return Ok(NodeStatus::Running);
        }
        // Settle on the last target.
        let tolerance: f64 = ctx.input("tolerance_m")?;
        let timeout: f64 = ctx.input("settle_timeout_s")?;
        let f = r.center + r.radius * Vector2::new(r.phi.cos(), r.phi.sin());
        let measured = ctx.tcp_in_board()?.translation.vector;
        let err = (measured - Translation3::new(f.x, f.y, r.z).vector).norm();
        if err <= tolerance {
            self.run = None;
            return Ok(NodeStatus::Success);
        }
        r.settle_s += dt;
        if r.settle_s > timeout {
            self.run = None;
            return Err(LeafError::Failed(format!(
                "the TCP stayed {:.1} mm from the end of the wrap for {timeout} s",
                err * 1e3
            )));
        }
        Ok(NodeStatus::Running)
    }

    fn halt(&mut self, ctx: &mut LeafCtx<'_>) {
        self.run = None;
        ctx.stop_arm();
    }
}

pub(crate) fn register(lib: &mut NodeLibrary) {
    use PortType::Vector3 as V3;
    let f = PortSpec::float;
    lib.add(NodeSpec::leaf(
        "WrapAboutPeg",
        NodeCategory::Action,
        "Moves the fingers round a peg on a circle whose radius keeps the felt tension, T's x along the cable (straight from where it comes from, then tangent from the shaft).",
        vec![
            PortSpec::input("center", V3, None, "The peg's axis, in B (z ignored)."),
            PortSpec::input("cable_from", V3, None, "Where the held cable comes from, in B (z ignored)."),
            PortSpec::input("until", V3, None, "Direction from the peg, in B, at which the turn ends."),
            PortSpec::input("wrap", PortType::Text, None, "The wrap's sense: ccw or cw (seen from above)."),
            f("speed_m_per_s", "0.02", "Linear TCP speed, m/s (capped at the spec's limit)."),
            f("angular_speed_rad_per_s", "0.3", "Angular speed about the peg, rad/s (capped at the spec's limit)."),
            f("tension_n", "0.5", "Tension the radius loop keeps, N."),
            f("radius_gain_m_per_s_per_n", "0", "Radial speed per newton of tension error, m/s/N (0: a fixed radius)."),
            f("min_radius_m", "0.028", "Smallest radius (the fingers clear of the cap), m."),
            f("max_radius_m", "0.045", "Largest radius, m."),
            f("tolerance_m", "0.001", "How close the measured TCP must come to the end of the path, m."),
            f("settle_timeout_s", "1.0", "How long to wait at the end for the TCP to arrive before failing, s."),
        ],
        || Box::new(WrapAboutPeg::default()),
    ));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heading_runs_from_the_source_until_the_shaft_then_tangent_from_it() {
        let from = Vector2::new(0.0, 0.0);
        let peg = Vector2::new(0.2, 0.0);
        let r = wrap_radius_m();
        // Beside the peg, to its right for a counter-clockwise wrap: straight.
        let h = cable_heading_at_fingers(from, peg, Vector2::new(0.2, -0.035), r, 1.0);
        assert!((h - (-0.035f64).atan2(0.2)).abs() < 1e-12);
        // Past the peg, on its far side: tangent from the shaft, pointing out.
        let h = cable_heading_at_fingers(from, peg, Vector2::new(0.2, 0.035), r, 1.0);
        let expect = std::f64::consts::FRAC_PI_2 + (r / 0.035).asin();
        assert!((h - expect).abs() < 1e-9, "{h} vs {expect}");
    }

    #[test]
    fn the_remaining_turn_goes_the_wrap_s_way_and_a_passed_end_is_reached() {
        use std::f64::consts::{FRAC_PI_2, PI};
        assert!((remaining_turn_rad(-FRAC_PI_2, PI, 1.0) - 1.5 * PI).abs() < 1e-12);
        assert!((remaining_turn_rad(FRAC_PI_2, -PI, -1.0) - 1.5 * PI).abs() < 1e-12);
        assert_eq!(remaining_turn_rad(0.1, 0.0, 1.0), 0.0);
    }
}
