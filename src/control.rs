//! The control loop: one std thread per execution, ticking the tree at a fixed
//! rate of rig time.
//!
//! Each cycle advances the rig's clock by one period (`Clock::advance_to`, which
//! a real rig sleeps through, the simulator steps physics through and the mock
//! just moves on), ticks the tree at the new time, and records the tick's status
//! transitions in the execution's log without waiting on any watcher. With
//! `realtime` set the loop also paces itself to the wall clock, the one place in
//! cablebt that reads it.
//!
//! Whatever ends an execution (success, failure, cancel, time limit, a device
//! error, a panicking node, shutdown), the loop halts every running node and
//! then leaves the hardware safe ([`make_safe`]): force mode ended and the arm
//! stopped where it is; the gripper is not commanded, so it keeps holding what
//! it holds.
//!
//! Each tick runs under a watchdog ([`crate::watchdog`]): a tick that has not
//! completed within `control.watchdog_periods` periods of wall time has the arm
//! stopped from the watchdog's thread and is abandoned. The tree reaches the
//! devices through the execution's [`Gate`], which the control loop also asks
//! after each tick for the device errors it saw: a protective stop ends the
//! execution at once ([`Fault::ProtectiveStop`], never retried), and a failed
//! tree is given the fault of the last device error since the last primitive
//! that succeeded (the failing primitive's, retries included), or
//! [`Fault::TreeFailed`] without one.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use cablebt_hw::gate::Gate;
use cablebt_hw::{ArmMode, Rig};
use cablebt_skills::{NodeStatus, Tree};

use crate::config::ControlConfig;
use crate::events::{ExecutionState, Fault};
use crate::execution::Execution;
use crate::watchdog::{Heartbeat, LoopThreads};

/// Starts the loop for `execution` on a new thread, with its watchdog. `tree`
/// reaches the devices through `gate`; `rig` is the ungated rig the loop (and
/// the watchdog) make safe with.
pub(crate) fn spawn(
    execution: Arc<Execution>,
    tree: Tree,
    rig: Rig,
    gate: Arc<Gate>,
    config: ControlConfig,
    shutdown: Arc<AtomicBool>,
) -> std::io::Result<LoopThreads> {
    let heartbeat = Arc::new(Heartbeat::default());
    let limit = Duration::from_secs_f64(config.watchdog_periods * config.period_s());
    let watchdog = crate::watchdog::spawn(
        execution.clone(),
        heartbeat.clone(),
        gate.clone(),
        rig.clone(),
        limit,
    )?;
    let beat = heartbeat.clone();
    let control = std::thread::Builder::new()
        .name(format!("control-{}", execution.id()))
        .spawn(move || {
            let outcome = catch_unwind(AssertUnwindSafe(|| {
                run(&execution, tree, &rig, &gate, &beat, &config, &shutdown)
            }));
            if let Err(panic) = outcome
                && !beat.tripped()
            {
                let message = panic_message(panic.as_ref());
                tracing::error!(execution = %execution.id(), %message, "control loop panicked");
                make_safe(&rig, &execution);
                execution.finish_with(
                    ExecutionState::Aborted,
                    Some(format!("control loop panicked: {message}")),
                    Some(Fault::Internal),
                    rig.clock.now_s(),
                );
            }
            beat.done();
        });
    match control {
        Ok(control) => Ok(LoopThreads {
            control,
            watchdog,
            heartbeat,
        }),
        Err(e) => {
            heartbeat.done();
            Err(e)
        }
    }
}

/// The text of a caught panic.
fn panic_message(panic: &(dyn std::any::Any + Send)) -> String {
    panic
        .downcast_ref::<&str>()
        .map(|s| (*s).to_owned())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".to_owned())
}

/// Leaves the hardware safe at the end of an execution: ends force mode if the
/// arm is in it, then stops the arm where it is. The gripper is left alone (it
/// keeps holding). A call that fails is logged and the rest still run; an arm
/// in a protective stop stays stopped.
pub(crate) fn make_safe(rig: &Rig, execution: &Execution) {
    // Each call is guarded: a driver that panics must not keep the others
    // from running. An arm whose state cannot be read gets every call.
    let guarded =
        |what: &str, call: &dyn Fn() -> Result<(), cablebt_hw::HwError>| match catch_unwind(
            AssertUnwindSafe(call),
        ) {
            Ok(Ok(())) => {}
            Ok(Err(e)) => tracing::warn!(execution = %execution.id(), "{what}: {e}"),
            Err(panic) => tracing::error!(
                execution = %execution.id(),
                message = %panic_message(panic.as_ref()),
                "{what} panicked"
            ),
        };
    let mode = catch_unwind(AssertUnwindSafe(|| rig.arm.state()))
        .ok()
        .and_then(Result::ok)
        .map(|s| s.mode);
    let (end_force, stop) = match mode {
        Some(ArmMode::ProtectiveStop | ArmMode::Idle) => (false, false),
        Some(ArmMode::PoseStreaming) => (false, true),
        Some(ArmMode::ForceMode) | None => (true, true),
    };
    if end_force {
        guarded("ending force mode", &|| rig.arm.end_force_mode());
    }
    if stop {
        guarded("stopping the arm", &|| rig.arm.stop());
    }
}

/// How a run ended, before it is recorded.
struct Ending {
    state: ExecutionState,
    reason: Option<String>,
    fault: Option<Fault>,
    halt: bool,
}

impl Ending {
    fn aborted(reason: String, fault: Fault) -> Ending {
        Ending {
            state: ExecutionState::Aborted,
            reason: Some(reason),
            fault: Some(fault),
            halt: true,
        }
    }
}

fn run(
    execution: &Execution,
    mut tree: Tree,
    rig: &Rig,
    gate: &Gate,
    heartbeat: &Heartbeat,
    config: &ControlConfig,
    shutdown: &AtomicBool,
) {
    let clock = rig.clock.as_ref();
    let period_s = config.period_s();
    let t0 = clock.now_s();
    let wall_start = Instant::now();
    let mut now_s = t0;
    let started = execution.begin(t0);
    let mut primitives_done = 0;
    let mut primitive_error: Option<cablebt_hw::HwError> = None;
    let mut sampler = crate::inspect::sample::Sampler::new();
    let ending = loop {
        if !started || execution.cancel_requested() {
            break Ending {
                state: ExecutionState::Canceled,
                reason: Some("cancel requested".to_owned()),
                fault: None,
                halt: true,
            };
        }
        if shutdown.load(Ordering::SeqCst) {
            break Ending::aborted("the server shut down".to_owned(), Fault::Shutdown);
        }
        if now_s - t0 >= config.max_duration_s {
            break Ending::aborted(
                format!(
                    "still running after {:.1} s of rig time",
                    config.max_duration_s
                ),
                Fault::TimeLimit,
            );
        }
        // Targets are multiples of the period from the start, so rounding never
        // accumulates.
        let target_s = t0 + (tree.tick_count() + 1) as f64 * period_s;
        if let Err(e) = clock.advance_to(target_s) {
            break Ending::aborted(format!("rig clock: {e}"), Fault::of_device_error(e.kind()));
        }
        if config.realtime {
            let due = wall_start + Duration::from_secs_f64((target_s - t0).max(0.0));
            if let Some(wait) = due.checked_duration_since(Instant::now()) {
                std::thread::sleep(wait);
            }
        }
        let tick_s = clock.now_s();
        let dt_s = tick_s - now_s;
        now_s = tick_s;
        heartbeat.begin(tree.tick_count() + 1);
        let ticked = catch_unwind(AssertUnwindSafe(|| tree.tick(now_s, dt_s)));
        heartbeat.end();
        if heartbeat.tripped() {
            // The watchdog gave up on this tick, made the hardware safe and
            // ended the execution; the rig may be another execution's by now.
            return;
        }
        let status = match ticked {
            Ok(status) => status,
            Err(panic) => {
                let message = panic_message(panic.as_ref());
                tracing::error!(execution = %execution.id(), %message, "a node panicked");
                execution.record_tick(tree.tick_count(), now_s, tree.drain_trace());
                break Ending::aborted(format!("a node panicked: {message}"), Fault::NodePanic);
            }
        };
        execution.record_tick(tree.tick_count(), now_s, tree.drain_trace());
        if sampler.due(now_s) {
            // Watched like a tick: a read that hangs trips the watchdog too.
            heartbeat.begin(tree.tick_count());
            let sample = catch_unwind(AssertUnwindSafe(|| {
                crate::inspect::sample::read(rig, now_s)
            }));
            heartbeat.end();
            if heartbeat.tripped() {
                return;
            }
            match sample {
                Ok(Some(sample)) => execution.record_sample(now_s, sample),
                Ok(None) => {}
                Err(_) => sampler.switch_off(),
            }
        }
        // The last device error of the primitive running now: one that
        // finishes with success clears it.
        let done = execution.snapshot().progress.primitives_done;
        if done != primitives_done {
            primitives_done = done;
            primitive_error = None;
        }
        if let Some(e) = gate.take_last_error() {
            primitive_error = Some(e);
        }
        if status != NodeStatus::Success
            && let Some(stop) = gate.protective_stop()
        {
            // Never retried: the tree does not get another tick.
            break Ending::aborted(
                format!("protective stop: {stop} (not retried; clear it on the arm)"),
                Fault::ProtectiveStop,
            );
        }
        match status {
            NodeStatus::Running => {}
            NodeStatus::Success => {
                break Ending {
                    state: ExecutionState::Succeeded,
                    reason: None,
                    fault: None,
                    halt: false,
                };
            }
            NodeStatus::Failure => {
                let reason = tree
                    .failure_reason()
                    .unwrap_or_else(|| "the tree failed".to_owned());
                let fault = primitive_error
                    .as_ref()
                    .map_or(Fault::TreeFailed, |e| Fault::of_device_error(e.kind()));
                // A failed tree may still have running nodes (a parallel's
                // other branch): halt them too.
                break Ending::aborted(reason, fault);
            }
            NodeStatus::Idle => {
                break Ending::aborted(
                    "the tree went idle without finishing".to_owned(),
                    Fault::Internal,
                );
            }
        }
    };
    if ending.halt {
        // A node that panicked may panic again when halted; the hardware is
        // made safe either way. A halt that hangs trips the watchdog too.
        heartbeat.begin(tree.tick_count());
        if let Err(panic) = catch_unwind(AssertUnwindSafe(|| tree.halt(now_s))) {
            tracing::error!(
                execution = %execution.id(),
                message = %panic_message(panic.as_ref()),
                "halting the tree panicked"
            );
        }
        heartbeat.end();
        if heartbeat.tripped() {
            return;
        }
        execution.record_tick(tree.tick_count(), now_s, tree.drain_trace());
    }
    make_safe(rig, execution);
    execution.finish_with(ending.state, ending.reason, ending.fault, now_s);
}
