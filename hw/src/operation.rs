//! Handles for long device operations (a gripper closing, say).
//!
//! A call that takes time returns an [`Operation`] at once; the caller polls it and
//! may cancel it. The backend keeps the matching [`OpCompleter`], reads whether a
//! cancel was asked for, and finishes the operation exactly once. A behaviour-tree
//! leaf maps [`OpState::Running`] to Running and its halt to [`Operation::cancel`].

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use parking_lot::Mutex;

use crate::HwError;

/// Where an operation stands.
#[derive(Debug, Clone, PartialEq)]
pub enum OpState {
    /// Still under way.
    Running,
    /// Finished as asked.
    Succeeded,
    /// Finished with an error.
    Failed(HwError),
    /// Stopped early because it was cancelled (or preempted by a newer call).
    Cancelled,
}

impl OpState {
    /// Whether the operation has finished, one way or another.
    pub fn is_done(&self) -> bool {
        !matches!(self, OpState::Running)
    }
}

#[derive(Debug)]
struct Shared {
    state: Mutex<OpState>,
    cancel_requested: AtomicBool,
}

/// The caller's side of a long operation.
#[derive(Debug, Clone)]
#[must_use = "an operation runs until it finishes or is cancelled; poll it"]
pub struct Operation {
    shared: Arc<Shared>,
}

/// The backend's side of a long operation.
#[derive(Debug, Clone)]
pub struct OpCompleter {
    shared: Arc<Shared>,
}

impl Operation {
    /// A new running operation and the completer its backend keeps.
    pub fn new() -> (Operation, OpCompleter) {
        let shared = Arc::new(Shared {
            state: Mutex::new(OpState::Running),
            cancel_requested: AtomicBool::new(false),
        });
        (
            Operation {
                shared: shared.clone(),
            },
            OpCompleter { shared },
        )
    }

    /// An operation that has already finished with `state` (a call with nothing to do).
    pub fn finished(state: OpState) -> Operation {
        let (op, completer) = Operation::new();
        completer.finish(state);
        op
    }

    /// The operation's state now. Never blocks.
    pub fn poll(&self) -> OpState {
        self.shared.state.lock().clone()
    }

    /// Asks the backend to stop the operation. Never blocks; the state turns
    /// [`OpState::Cancelled`] once the backend has stopped the motion.
    pub fn cancel(&self) {
        self.shared.cancel_requested.store(true, Ordering::SeqCst);
    }
}

impl OpCompleter {
    /// Whether the caller asked to cancel.
    pub fn cancel_requested(&self) -> bool {
        self.shared.cancel_requested.load(Ordering::SeqCst)
    }

    /// Whether the operation is still running.
    pub fn is_running(&self) -> bool {
        matches!(*self.shared.state.lock(), OpState::Running)
    }

    /// Finishes the operation. Only the first call counts.
    pub fn finish(&self, state: OpState) {
        let mut current = self.shared.state.lock();
        if matches!(*current, OpState::Running) {
            *current = state;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_finish_wins_and_cancel_is_seen() {
        let (op, done) = Operation::new();
        assert_eq!(op.poll(), OpState::Running);
        op.cancel();
        assert!(done.cancel_requested());
        done.finish(OpState::Cancelled);
        done.finish(OpState::Succeeded);
        assert_eq!(op.poll(), OpState::Cancelled);
    }
}
