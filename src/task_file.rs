//! Task files: the proto3 JSON mapping of `cablebt.v1.Task`, the same text
//! grpcurl, buf curl and any proto3 JSON library read and write.

use std::path::{Path, PathBuf};

use cablebt_core::{Task, ValidationError};
use cablebt_proto::v1;

use crate::convert::task_from_proto;

/// Why a task file could not be read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TaskFileError {
    /// The file could not be read.
    #[error("{}: {error}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause (shown in the message, so not chained as a source).
        error: std::io::Error,
    },
    /// The text is not the proto3 JSON of a `Task`; `field` is where parsing
    /// failed (e.g. `route[2].type` for an unknown fixture type).
    #[error("{}not a cablebt.v1.Task in proto3 JSON: at {field}: {error}", origin(.path))]
    Json {
        /// The file, if read from one.
        path: Option<PathBuf>,
        /// The JSON path where parsing failed (`.` for the top level).
        field: String,
        /// The parser's message, with line and column (shown in the message,
        /// so not chained as a source).
        error: serde_json::Error,
    },
    /// The task parsed but a fixture lacks its pose (reported with the task's
    /// other validation failures).
    #[error("{}task is invalid: {}", origin(.path), join(.errors))]
    Invalid {
        /// The file, if read from one.
        path: Option<PathBuf>,
        /// Every failure found.
        errors: Vec<ValidationError>,
    },
}

fn origin(path: &Option<PathBuf>) -> String {
    path.as_ref()
        .map(|p| format!("{}: ", p.display()))
        .unwrap_or_default()
}

fn join(errors: &[ValidationError]) -> String {
    errors
        .iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join("; ")
}

/// Parses a task from its proto3 JSON text (not yet validated beyond the
/// poses being present).
pub fn parse_task_json(text: &str) -> Result<Task, TaskFileError> {
    let wire = parse_wire(text).map_err(|(field, error)| TaskFileError::Json {
        path: None,
        field,
        error,
    })?;
    task_from_proto(&wire).map_err(|errors| TaskFileError::Invalid { path: None, errors })
}

/// Reads and parses a task file.
pub fn read_task_file(path: &Path) -> Result<Task, TaskFileError> {
    let text = std::fs::read_to_string(path).map_err(|error| TaskFileError::Io {
        path: path.to_owned(),
        error,
    })?;
    parse_task_json(&text).map_err(|e| match e {
        TaskFileError::Json { field, error, .. } => TaskFileError::Json {
            path: Some(path.to_owned()),
            field,
            error,
        },
        TaskFileError::Invalid { errors, .. } => TaskFileError::Invalid {
            path: Some(path.to_owned()),
            errors,
        },
        other => other,
    })
}

/// The wire task of a proto3 JSON text, or the JSON path and error where it fails.
fn parse_wire(text: &str) -> Result<v1::Task, (String, serde_json::Error)> {
    let mut deserializer = serde_json::Deserializer::from_str(text);
    let task: v1::Task = serde_path_to_error::deserialize(&mut deserializer)
        .map_err(|e| (e.path().to_string(), e.into_inner()))?;
    deserializer.end().map_err(|e| (".".to_owned(), e))?;
    Ok(task)
}

/// The proto3 JSON text of a task, as a task file holds it.
pub fn task_to_json(task: &Task) -> String {
    let wire = crate::convert::task_to_proto(task);
    // Serialising generated messages to a String cannot fail: no maps with
    // non-string keys, no I/O.
    serde_json::to_string_pretty(&wire).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;
    use cablebt_core::FixtureType;

    #[test]
    fn example_task_parses_and_validates() {
        let task = parse_task_json(include_str!("../examples/task.json")).unwrap();
        assert_eq!(task.route.len(), 6);
        assert_eq!(task.route[0].kind, Some(FixtureType::Start));
        assert_eq!(task.route[5].kind, Some(FixtureType::Connector));
        cablebt_core::validate_task(&task).unwrap();
    }

    #[test]
    fn unknown_type_name_is_refused_at_its_path() {
        let text = r#"{"boardId":"b","route":[{"id":"s","type":"START","pose":{"x":0.1,"y":0.1}},
            {"id":"p","type":"PEG","pose":{"x":0.2,"y":0.1}}]}"#;
        match parse_task_json(text) {
            Err(TaskFileError::Json { field, .. }) => assert_eq!(field, "route[1].type"),
            other => panic!("expected a JSON error at route[1].type, got {other:?}"),
        }
    }

    #[test]
    fn nan_and_infinity_strings_reach_validation() {
        let text = r#"{"route":[{"id":"s","type":"START","pose":{"x":"NaN","y":"Infinity"}}]}"#;
        let task = parse_task_json(text).unwrap();
        let errors = cablebt_core::validate_task(&task).unwrap_err();
        assert!(
            errors.iter().any(|e| e.field == "route[0].pose.x"),
            "{errors:?}"
        );
        assert!(
            errors.iter().any(|e| e.field == "route[0].pose.y"),
            "{errors:?}"
        );
    }

    #[test]
    fn missing_pose_is_refused_by_name() {
        let text = r#"{"route":[{"id":"s","type":"START"}]}"#;
        match parse_task_json(text) {
            Err(TaskFileError::Invalid { errors, .. }) => {
                assert!(
                    errors.iter().any(|e| e.field == "route[0].pose"),
                    "{errors:?}"
                );
            }
            other => panic!("expected the missing pose to be refused, got {other:?}"),
        }
    }

    #[test]
    fn task_json_round_trips() {
        let task = parse_task_json(include_str!("../examples/task.json")).unwrap();
        let again = parse_task_json(&task_to_json(&task)).unwrap();
        assert_eq!(again, task);
    }
}
