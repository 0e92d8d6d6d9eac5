//! The trees' thresholds (`trees/params.toml`) and the quiet contexts their
//! conditions are read in, for checking against the calibration.

use std::collections::BTreeMap;

use super::signals::{Context, Signal};

/// The trees' numeric parameters by `section.key` (the tactile sections of
/// the parameter file, e.g. `slot.torque_spike_nm`).
pub type ParamValues = BTreeMap<String, f64>;

/// One threshold of the trees: the parameter, the condition reading it, and
/// the quiet contexts in which that condition must not fire.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamCheck {
    /// `section.key` in the parameter file.
    pub key: &'static str,
    /// The condition node and what it is for, as the tree names it.
    pub condition: &'static str,
    /// The signal the condition compares with the parameter.
    pub signal: Signal,
    /// Where the condition is read while nothing should be felt.
    pub contexts: &'static [Context],
}

use Context::{HoldFirm, HoldLoose, LiftHeld, SlideLoose};

/// Every threshold of the tactile trees that a quiet context can trip
/// (`grep -n 'TensionAbove\|TorqueSpike\|ForceDrop\|ContactForceAbove' trees/*.xml`).
/// The grip forces of `CloseUntilGripForce`/`OpenUntilGripForce` are set
/// points, not triggers, and are the script's own grips. The insert's are
/// read on the grasped plug; the script holds the cable, the nearest quiet
/// context the simulator offers without the plug.
pub const PARAM_CHECKS: [ParamCheck; 12] = [
    ParamCheck {
        key: "follow.tension_n",
        condition: "follow.xml TensionAbove \"taut\" (firm grip, before the pull)",
        signal: Signal::Tension,
        contexts: &[HoldFirm],
    },
    ParamCheck {
        key: "pivot.peg_tension_n",
        condition: "pivot.xml TensionAbove \"peg contact\" (loosened grip sliding)",
        signal: Signal::Tension,
        contexts: &[HoldLoose, SlideLoose],
    },
    ParamCheck {
        key: "pivot.check_tension_n",
        condition: "pivot.xml TensionAbove \"resists\" (firm grip, before the pull)",
        signal: Signal::Tension,
        contexts: &[HoldFirm],
    },
    ParamCheck {
        key: "pivot.press_force_n",
        condition: "pivot.xml ContactForceAbove \"presses on something\" (held, going down in the air)",
        signal: Signal::WristForce,
        contexts: &[LiftHeld],
    },
    ParamCheck {
        key: "slot.tension_n",
        condition: "slot.xml TensionAbove \"taut\" (firm grip, before the pull)",
        signal: Signal::Tension,
        contexts: &[HoldFirm],
    },
    ParamCheck {
        key: "slot.straighten_tension_n",
        condition: "slot.xml TensionAbove \"taut along the axis\" (held over the slot)",
        signal: Signal::Tension,
        contexts: &[HoldFirm, LiftHeld],
    },
    ParamCheck {
        key: "slot.torque_spike_nm",
        condition: "slot.xml TorqueSpike \"cable meets/hits the walls\" (held, moving)",
        signal: Signal::Torque,
        contexts: &[HoldFirm, LiftHeld],
    },
    ParamCheck {
        key: "slot.torque_clear_nm",
        condition: "slot.xml TorqueSpike \"torque still there\" (a false one: the wiggle never clears)",
        signal: Signal::Torque,
        contexts: &[HoldFirm, LiftHeld],
    },
    ParamCheck {
        key: "insert.contact_force_n",
        condition: "insert.xml TensionAbove \"force along the cable\" over its tare (held, descending)",
        signal: Signal::TensionOverTare,
        contexts: &[LiftHeld],
    },
    ParamCheck {
        key: "insert.drop_rate_n_per_s",
        condition: "insert.xml ForceDrop \"sudden force drop\" (held)",
        signal: Signal::ShearFallRate,
        contexts: &[HoldFirm, LiftHeld],
    },
    ParamCheck {
        key: "insert.fell_in_torque_nm",
        condition: "insert.xml TorqueSpike \"strong torque\" (held)",
        signal: Signal::Torque,
        contexts: &[HoldFirm, LiftHeld],
    },
    ParamCheck {
        key: "insert.jam_force_n",
        condition: "insert.xml ContactForceAbove \"jammed sideways\" (held, moving)",
        signal: Signal::WristForce,
        contexts: &[LiftHeld],
    },
];
