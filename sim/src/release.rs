//! The end-of-run release a runner does before the referee judges: open the
//! fingers, lift the TCP clear, let the world settle.
//!
//! This is physical motion through the rig's device traits like any other
//! (it works on any [`Rig`], and steps the simulator only through its clock),
//! so what the fingers drag or knock loose on the way out counts. The
//! referee judges only a state after release with the fingers clear
//! ([`crate::judging::referee::fingers_clear`]); this is how a runner (`cablebt
//! run`, the benches) reaches one. The widths, speeds and times are choices in
//! `spec::referee` (`RELEASE_*`).

use nalgebra::{Translation3, Vector3};

use cablebt_core::spec;
use cablebt_hw::{ArmMode, HwError, OpState, Rig};

/// Control period of the release's motion, s (the arm streams at 500 Hz).
const TICK_S: f64 = 0.002;
/// Longest wait for the fingers to open, s.
const OPEN_TIMEOUT_S: f64 = 3.0;
/// Protective stops reset while backing out of a contact before giving up.
const MAX_BACKOUT_RESETS: usize = 3;

/// What the release did.
#[derive(Debug, Clone, PartialEq)]
pub struct ReleaseReport {
    /// The opening the fingers reached, m.
    pub opened_to_m: f64,
    /// How far the TCP backed out of a contact before the lift, m.
    pub backed_out_m: f64,
    /// How far the TCP was lifted, m (less than asked when the arm stopped).
    pub lifted_m: f64,
    /// The clock when the world had settled, s.
    pub settled_at_s: f64,
    /// What did not go as planned (a stop reset, a blocked lift), one line each.
    pub notes: Vec<String>,
}

/// Opens the fingers [`spec::referee::RELEASE_OPENING_M`] wider than they
/// are, backs out of a contact that presses the tool sideways (`back_out`),
/// lifts the TCP by
/// [`spec::referee::RELEASE_LIFT_M`] straight up, opens the fingers to
/// [`spec::referee::RELEASE_WIDE_OPENING_M`] once lifted, and lets the world settle
/// for [`spec::referee::RELEASE_SETTLE_S`]. A protective stop is reset first;
/// a lift the arm refuses ends early (noted). Errors only when the clock or
/// the devices cannot be read.
pub fn release_and_clear(rig: &Rig) -> Result<ReleaseReport, HwError> {
    let mut notes = Vec::new();
    let arm = rig.arm.state()?;
    match arm.mode {
        ArmMode::ProtectiveStop => {
            rig.arm.reset_protective_stop()?;
            notes.push("the arm was in a protective stop: reset".to_owned());
        }
        ArmMode::ForceMode => {
            if let Err(e) = rig.arm.end_force_mode() {
                notes.push(format!("ending force mode: {e}"));
            }
        }
        ArmMode::Idle | ArmMode::PoseStreaming => {}
    }

    // Open the fingers a little; the arm keeps its last target.
    let wider = rig.gripper.state()?.width_m + spec::referee::RELEASE_OPENING_M;
    open_to(rig, wider, "opening the fingers", &mut notes)?;
    let opened_to_m = rig.gripper.state()?.width_m;
    let backed_out_m = back_out(rig, &mut notes)?;

    // Lift straight up (R's z is B's z). A protective stop on the way is reset
    // once (the arm backs out of a contact it is commanded away from).
    let lift = spec::referee::RELEASE_LIFT_M;
    let steps = (lift / (spec::referee::RELEASE_LIFT_SPEED_M_PER_S * TICK_S)).ceil() as usize;
    let hold = rig.arm.state()?.tcp_in_base;
    let mut lifted_m = 0.0;
    let mut reset_done = false;
    let mut k = 1;
    while k <= steps {
        let dz = lift * k as f64 / steps as f64;
        let target = Translation3::from(Vector3::z() * dz) * hold;
        if let Err(e) = rig.arm.stream_pose(&target) {
            if reset_done {
                notes.push(format!(
                    "the lift stopped after {:.1} mm: {e}",
                    lifted_m * 1e3
                ));
                break;
            }
            notes.push(format!(
                "the lift tripped a stop at {:.1} mm ({e}): reset",
                lifted_m * 1e3
            ));
            rig.arm.reset_protective_stop()?;
            reset_done = true;
            continue;
        }
        lifted_m = dz;
        tick(rig)?;
        k += 1;
    }

    // Lifted clear of the fixtures (the tallest stands 40 mm), open wide: a
    // cable the lift drew up between the fingers or on one of them falls free.
    if lifted_m >= spec::referee::RELEASE_LIFT_M - 1e-9 {
        open_to(
            rig,
            spec::referee::RELEASE_WIDE_OPENING_M,
            "opening wide",
            &mut notes,
        )?;
    }

    // Settle.
    let settle_until = rig.clock.now_s() + spec::referee::RELEASE_SETTLE_S;
    rig.clock.advance_to(settle_until)?;
    Ok(ReleaseReport {
        opened_to_m,
        backed_out_m,
        lifted_m,
        settled_at_s: rig.clock.now_s(),
        notes,
    })
}

/// Backs the TCP out of a rigid contact: while the horizontal force the
/// environment exerts on the tool exceeds
/// [`spec::referee::RELEASE_BACKOUT_FORCE_N`], moves along it (away from what
/// it presses on), at most [`spec::referee::RELEASE_BACKOUT_MAX_M`]. A finger
/// left pressed into a fixture's side by a protective stop otherwise trips the
/// stop again as soon as the lift starts, and the fingers stay on the cable
/// (board4, every trial). Returns how far it moved, m.
fn back_out(rig: &Rig, notes: &mut Vec<String>) -> Result<f64, HwError> {
    let horizontal = |rig: &Rig| -> Result<Vector3<f64>, HwError> {
        let f = rig.arm.state()?.tcp_wrench_in_base.force_n;
        Ok(Vector3::new(f.x, f.y, 0.0))
    };
    let threshold = spec::referee::RELEASE_BACKOUT_FORCE_N;
    let pushed = horizontal(rig)?;
    if pushed.norm() <= threshold {
        return Ok(0.0);
    }
    let away = pushed.normalize();
    let start = rig.arm.state()?.tcp_in_base;
    let step = spec::referee::RELEASE_BACKOUT_SPEED_M_PER_S * TICK_S;
    let mut moved = 0.0;
    let mut resets = 0;
    while moved < spec::referee::RELEASE_BACKOUT_MAX_M && horizontal(rig)?.norm() > threshold {
        // Holding still in the contact (while the fingers opened) trips the
        // stop again; moving away from it does not.
        if rig.arm.state()?.mode == ArmMode::ProtectiveStop {
            if resets == MAX_BACKOUT_RESETS {
                notes.push(format!(
                    "backing out stopped after {:.1} mm: the stop tripped {resets} times",
                    moved * 1e3
                ));
                return Ok(moved);
            }
            rig.arm.reset_protective_stop()?;
            resets += 1;
        }
        moved += step;
        let target = Translation3::from(away * moved) * start;
        if let Err(e) = rig.arm.stream_pose(&target) {
            notes.push(format!(
                "backing out stopped after {:.1} mm: {e}",
                moved * 1e3
            ));
            return Ok(moved - step);
        }
        tick(rig)?;
    }
    notes.push(format!(
        "backed {:.1} mm out of a contact pressing the tool with {:.0} N",
        moved * 1e3,
        pushed.norm()
    ));
    Ok(moved)
}

/// Opens the fingers to `width_m` (never narrower than they are), waiting at
/// most [`OPEN_TIMEOUT_S`]; what did not go as planned is noted under `what`.
fn open_to(rig: &Rig, width_m: f64, what: &str, notes: &mut Vec<String>) -> Result<(), HwError> {
    let width = rig.gripper.state()?.width_m;
    let target = width_m.max(width).min(spec::gripper::MAX_WIDTH_M);
    let started = rig.clock.now_s();
    match rig
        .gripper
        .release(target, spec::referee::RELEASE_OPENING_SPEED_M_PER_S)
    {
        Ok(op) => {
            while !op.poll().is_done() && rig.clock.now_s() - started < OPEN_TIMEOUT_S {
                tick(rig)?;
            }
            match op.poll() {
                OpState::Succeeded => {}
                OpState::Running => {
                    notes.push(format!("{what}: not open within {OPEN_TIMEOUT_S} s"));
                }
                other => notes.push(format!("{what}: {other:?}")),
            }
        }
        Err(e) => notes.push(format!("{what}: {e}")),
    }
    Ok(())
}

fn tick(rig: &Rig) -> Result<(), HwError> {
    let now = rig.clock.now_s();
    rig.clock.advance_to(now + TICK_S)
}
