//! Checks a task must pass before anything moves.
//!
//! Each failure names the field path (`route[3].pose.x`) and says what is wrong,
//! so the gRPC edge can answer INVALID_ARGUMENT with a message a person can act on.

use crate::task::Task;

/// One reason a task was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {problem}")]
pub struct ValidationError {
    /// Path of the offending field in the task, proto3 JSON style: `route[3].pose.x`.
    pub field: String,
    /// What is wrong with it.
    pub problem: String,
}

impl ValidationError {
    /// A new error for `field`.
    pub fn new(field: impl Into<String>, problem: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            problem: problem.into(),
        }
    }
}

/// Runs every check on `task`, returning all failures found (empty means valid).
pub fn validate_task(task: &Task) -> Result<(), Vec<ValidationError>> {
    let mut errors = Vec::new();
    if task.route.is_empty() {
        errors.push(ValidationError::new(
            "route",
            "is empty; a route needs at least START and CONNECTOR",
        ));
    }
    if errors.is_empty() {
        Ok(())
    } else {
        Err(errors)
    }
}
