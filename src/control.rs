//! The control loop: one std thread per execution, ticking the tree at a fixed
//! rate of rig time.
//!
//! Each cycle advances the rig's clock by one period (`Clock::advance_to`, which
//! a real rig sleeps through, the simulator steps physics through and the mock
//! just moves on), ticks the tree at the new time, and records the tick's status
//! transitions in the execution's log without waiting on any watcher. With
//! `realtime` set the loop also paces itself to the wall clock, the one place in
//! cablebt that reads it.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use cablebt_hw::Clock;
use cablebt_skills::{NodeStatus, Tree};

use crate::config::ControlConfig;
use crate::events::ExecutionState;
use crate::execution::Execution;

/// Starts the loop for `execution` on a new thread.
pub(crate) fn spawn(
    execution: Arc<Execution>,
    tree: Tree,
    clock: Arc<dyn Clock>,
    config: ControlConfig,
    shutdown: Arc<AtomicBool>,
) -> std::io::Result<JoinHandle<()>> {
    std::thread::Builder::new()
        .name(format!("control-{}", execution.id()))
        .spawn(move || {
            let outcome = catch_unwind(AssertUnwindSafe(|| {
                run(&execution, tree, clock.as_ref(), &config, &shutdown)
            }));
            if let Err(panic) = outcome {
                let message = panic
                    .downcast_ref::<&str>()
                    .map(|s| (*s).to_owned())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "unknown panic".to_owned());
                tracing::error!(execution = %execution.id(), %message, "control loop panicked");
                execution.finish(
                    ExecutionState::Aborted,
                    Some(format!("control loop panicked: {message}")),
                    clock.now_s(),
                );
            }
        })
}

/// How a run ended, before it is recorded.
struct Ending {
    state: ExecutionState,
    reason: Option<String>,
    halt: bool,
}

impl Ending {
    fn aborted(reason: String, halt: bool) -> Ending {
        Ending {
            state: ExecutionState::Aborted,
            reason: Some(reason),
            halt,
        }
    }
}

fn run(
    execution: &Execution,
    mut tree: Tree,
    clock: &dyn Clock,
    config: &ControlConfig,
    shutdown: &AtomicBool,
) {
    let period_s = config.period_s();
    let t0 = clock.now_s();
    let wall_start = Instant::now();
    let mut now_s = t0;
    let started = execution.begin(t0);
    let ending = loop {
        if !started || execution.cancel_requested() {
            break Ending {
                state: ExecutionState::Canceled,
                reason: Some("cancel requested".to_owned()),
                halt: true,
            };
        }
        if shutdown.load(Ordering::SeqCst) {
            break Ending::aborted("the server shut down".to_owned(), true);
        }
        if now_s - t0 >= config.max_duration_s {
            break Ending::aborted(
                format!(
                    "still running after {:.1} s of rig time",
                    config.max_duration_s
                ),
                true,
            );
        }
        // Targets are multiples of the period from the start, so rounding never
        // accumulates.
        let target_s = t0 + (tree.tick_count() + 1) as f64 * period_s;
        if let Err(e) = clock.advance_to(target_s) {
            break Ending::aborted(format!("rig clock: {e}"), true);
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
        let status = tree.tick(now_s, dt_s);
        execution.record_tick(tree.tick_count(), now_s, tree.drain_trace());
        match status {
            NodeStatus::Running => {}
            NodeStatus::Success => {
                break Ending {
                    state: ExecutionState::Succeeded,
                    reason: None,
                    halt: false,
                };
            }
            NodeStatus::Failure => {
                let reason = tree
                    .failure_reason()
                    .unwrap_or_else(|| "the tree failed".to_owned());
                break Ending::aborted(reason, false);
            }
            NodeStatus::Idle => {
                break Ending::aborted("the tree went idle without finishing".to_owned(), false);
            }
        }
    };
    if ending.halt {
        tree.halt(now_s);
        execution.record_tick(tree.tick_count(), now_s, tree.drain_trace());
    }
    execution.finish(ending.state, ending.reason, now_s);
}
