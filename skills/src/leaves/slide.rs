//! `SlideAlongCable`: the loosened fingers sliding along the cable, steered by
//! the felt cable.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use super::arm::{Streamer, ended, max_angular_speed, max_linear_speed, speed, stop_arm};
use crate::error::LeafError;
use crate::leaves::{Leaf, LeafCtx};
use crate::library::{NodeLibrary, NodeSpec};
use crate::ports::{PortSpec, PortType};
use crate::{NodeCategory, NodeStatus};

/// Slides the loosened fingers along the cable toward `target`, at most
/// `step_m`, moving the tool along its own z to keep the cable centred on the
/// pad (the contact centre's pad-y offset, see the pad frame in `cablebt-hw`).
#[derive(Default)]
pub struct SlideAlongCable {
    run: Option<SlideRun>,
}

struct SlideRun {
    s: Streamer,
    /// Where the TCP is commanded now (integrated, so steering bends the path).
    pose: Isometry3<f64>,
    /// Direction of travel in B when not steering by the cable.
    toward: Vector3<f64>,
    speed_m_per_s: f64,
    travelled_m: f64,
    length_m: f64,
    correction_m: f64,
}

impl Leaf for SlideAlongCable {
    fn tick(&mut self, ctx: &mut LeafCtx<'_>) -> Result<NodeStatus, LeafError> {
        let steer: f64 = ctx.input("steer_gain_rad_per_s_per_m")?;
        if self.run.is_none() {
            let start = ctx.motion_start()?;
            let target: Isometry3<f64> = ctx.input("target")?;
            let step: f64 = ctx.input::<f64>("step_m")?.abs();
            let v = speed(ctx, "speed_m_per_s", 0.8 * max_linear_speed())?;
            let to_target = target.translation.vector - start.translation.vector;
            let d = to_target.norm();
            // Steering by the cable, the slide runs its whole step along the
            // tool's x, which turns with the cable; otherwise straight to the
            // target, at most a step.
            let length = if steer != 0.0 { step } else { step.min(d) };
            let toward = if d < 1e-9 {
                Vector3::zeros()
            } else {
                to_target / d
            };
            self.run = Some(SlideRun {
                s: Streamer::new(length / v, start),
                pose: start,
                toward,
                speed_m_per_s: v,
                travelled_m: 0.0,
                length_m: length,
                correction_m: 0.0,
            });
        }
        let gain: f64 = ctx.input("centring_gain_per_s")?;
        let max_corr: f64 = ctx.input::<f64>("max_correction_m")?.abs();
        let touch = ctx.tactile()?;
        let Some(r) = self.run.as_mut() else {
            return Ok(NodeStatus::Failure);
        };
        if r.travelled_m < r.length_m {
            let dt = ctx.dt_s.max(0.0);
            let ds = (r.speed_m_per_s * dt).min(r.length_m - r.travelled_m);
            r.travelled_m += ds;
            r.s.advance(dt);
            let z_tool = r.pose.rotation * Vector3::z();
            let mut dz = 0.0;
            let mut yaw = 0.0;
            if touch.contact {
                // Moving the tool by +d along T's z shifts the cable by -d in pad y.
                let rate = (gain * touch.contact_center_m.y)
                    .clamp(-0.2 * max_linear_speed(), 0.2 * max_linear_speed());
                let next = (r.correction_m + rate * dt).clamp(-max_corr, max_corr);
                dz = next - r.correction_m;
                r.correction_m = next;
                // The cable ahead bending toward the gel finger (T's +y) presses
                // the pad ahead of its centre (pad x > 0): turn T's x toward +y,
                // a positive turn about T's z.
                yaw = (steer * touch.contact_center_m.x)
                    .clamp(-max_angular_speed(), max_angular_speed())
                    * dt;
            }
            let along = if steer != 0.0 {
                r.pose.rotation * Vector3::x()
            } else {
                r.toward
            };
            let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw);
            let pos = r.pose.translation.vector + along * ds + z_tool * dz;
            r.pose = Isometry3::from_parts(Translation3::from(pos), r.pose.rotation * turn);
            let pose = r.pose;
            r.s.stream(ctx, pose)?;
            return Ok(NodeStatus::Running);
        }
        let out = r.s.settle(ctx, 0.002, 1.0);
        ended(&mut self.run, out)
    }

    fn halt(&mut self, ctx: &mut LeafCtx<'_>) {
        self.run = None;
        stop_arm(ctx);
    }
}

pub(crate) fn register(lib: &mut NodeLibrary) {
    use PortType::{Float, Pose3};
    lib.add(NodeSpec::leaf("SlideAlongCable", NodeCategory::Action,
        "Slides the fingers along the cable by one step: toward a target, or (with a steering gain) along the tool's x turned by the felt cable, keeping it centred on the pad.",
        vec![
            PortSpec::input("target", Pose3, None, "Where the grasp point should end up, in B."),
            PortSpec::input("step_m", Float, Some("0.03"), "Longest slide this activation, m."),
            PortSpec::input("speed_m_per_s", Float, Some("0.02"), "Linear TCP speed, m/s (capped at the spec's limit)."),
            PortSpec::input("centring_gain_per_s", Float, Some("2.0"), "Tool-z velocity per metre of contact offset, 1/s."),
            PortSpec::input("max_correction_m", Float, Some("0.004"), "Largest centring correction along the tool's z, m."),
            PortSpec::input("steer_gain_rad_per_s_per_m", Float, Some("0"), "Yaw rate per metre of contact-centre offset along the pad's x, rad/s/m (0: slide straight to the target)."),
        ],
        || Box::new(SlideAlongCable::default())));
}
