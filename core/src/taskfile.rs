//! Task files: the proto3 JSON form of `cablebt.v1.Task`, read into [`Task`].
//!
//! A board file in `boards/` is what the gRPC API would carry, written as
//! proto3 JSON:
//!
//! ```json
//! {"boardId": "b1", "route": [
//!   {"id": "start", "type": "START", "pose": {"x": 0.05, "y": 0.20, "yaw": 0}},
//!   {"id": "p1", "type": "PIVOT", "pose": {"x": 0.2, "y": 0.3}, "wrap": "CCW"}
//! ]}
//! ```
//!
//! The reader follows proto3 JSON's rules, so any proto3 JSON writer's output
//! parses: field names in lowerCamelCase or as in the `.proto` (`boardId` or
//! `board_id`); a missing field or `null` is its default (0, "", unspecified);
//! enums by name (`START`, `CCW`) or number; doubles as numbers or as strings
//! (`"0.25"`, `"NaN"`, `"Infinity"`). Unknown fields are refused. An
//! unspecified fixture type or wrap direction reads as `None`, which
//! [`crate::validate_task`] refuses. Every error names the field path
//! (`route[2].pose.yaw`).
//!
//! This is a reader of the file format only; it does not check the task (see
//! [`crate::validate`]).

use std::path::{Path, PathBuf};

use serde_json::{Map, Value};

use crate::task::{Fixture, FixtureType, Pose2D, Task, WrapDirection};

/// Why a task file could not be read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TaskFileError {
    /// The file could not be read.
    #[error("cannot read task file {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the OS said.
        source: std::io::Error,
    },
    /// The text is not JSON.
    #[error("task file is not JSON (line {line}, column {column}): {message}")]
    Syntax {
        /// Line of the error, from 1.
        line: usize,
        /// Column of the error, from 1.
        column: usize,
        /// What the JSON parser said.
        message: String,
    },
    /// The JSON does not have the shape of a `cablebt.v1.Task`.
    #[error("{field}: {problem}")]
    Field {
        /// Path of the offending field, proto3 JSON style (`route[2].pose.yaw`).
        field: String,
        /// What is wrong with it.
        problem: String,
    },
}

/// Coarse classes of [`TaskFileError`], for callers that act on the class.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TaskFileErrorKind {
    /// The file could not be read.
    Io,
    /// The file is not a well-formed task.
    Invalid,
}

impl TaskFileError {
    /// The class of this error.
    pub fn kind(&self) -> TaskFileErrorKind {
        match self {
            Self::Io { .. } => TaskFileErrorKind::Io,
            Self::Syntax { .. } | Self::Field { .. } => TaskFileErrorKind::Invalid,
        }
    }

    fn field(field: &str, problem: impl Into<String>) -> Self {
        Self::Field {
            field: field.to_owned(),
            problem: problem.into(),
        }
    }
}

/// Reads a task file from disk.
pub fn read_task_file(path: &Path) -> Result<Task, TaskFileError> {
    let text = std::fs::read_to_string(path).map_err(|source| TaskFileError::Io {
        path: path.to_owned(),
        source,
    })?;
    parse_task_json(&text)
}

/// Parses the proto3 JSON of a `cablebt.v1.Task`.
pub fn parse_task_json(text: &str) -> Result<Task, TaskFileError> {
    let value: Value = serde_json::from_str(text).map_err(|e| TaskFileError::Syntax {
        line: e.line(),
        column: e.column(),
        message: e.to_string(),
    })?;
    task_from_value(&value)
}

/// Writes `task` as proto3 JSON (lowerCamelCase names, enums by name, every
/// field present), pretty-printed, ending in a newline.
pub fn task_to_json(task: &Task) -> String {
    let route: Vec<Value> = task
        .route
        .iter()
        .map(|f| {
            let mut m = Map::new();
            m.insert("id".into(), Value::from(f.id.clone()));
            m.insert(
                "type".into(),
                Value::from(f.kind.map_or("FIXTURE_TYPE_UNSPECIFIED", FixtureType::name)),
            );
            m.insert(
                "pose".into(),
                serde_json::json!({"x": f.pose.x, "y": f.pose.y, "yaw": f.pose.yaw}),
            );
            if let Some(wrap) = f.wrap {
                let name = match wrap {
                    WrapDirection::Ccw => "CCW",
                    WrapDirection::Cw => "CW",
                };
                m.insert("wrap".into(), Value::from(name));
            }
            Value::Object(m)
        })
        .collect();
    let doc = serde_json::json!({"boardId": task.board_id, "route": route});
    // A Value built from strings and finite numbers always serialises.
    let mut text = serde_json::to_string_pretty(&doc).unwrap_or_default();
    text.push('\n');
    text
}

/// The fields of one message: each known field by its proto3 JSON name and its
/// name in the `.proto`.
struct Fields<'a> {
    path: &'a str,
    map: &'a Map<String, Value>,
}

impl<'a> Fields<'a> {
    fn new(path: &'a str, value: &'a Value, known: &[(&str, &str)]) -> Result<Self, TaskFileError> {
        let Value::Object(map) = value else {
            return Err(TaskFileError::field(
                display_path(path),
                format!("expected an object, found {}", type_name(value)),
            ));
        };
        for key in map.keys() {
            if !known
                .iter()
                .any(|(json, proto)| key == json || key == proto)
            {
                let names: Vec<&str> = known.iter().map(|(json, _)| *json).collect();
                return Err(TaskFileError::field(
                    &join(path, key),
                    format!("unknown field (expected one of {})", names.join(", ")),
                ));
            }
        }
        Ok(Self { path, map })
    }

    /// The field's value and its path, or `None` when absent or null.
    fn get(&self, json: &str, proto: &str) -> Result<Option<(&'a Value, String)>, TaskFileError> {
        let a = self.map.get(json).filter(|v| !v.is_null());
        let b = self
            .map
            .get(proto)
            .filter(|v| !v.is_null())
            .filter(|_| json != proto);
        match (a, b) {
            (Some(_), Some(_)) => Err(TaskFileError::field(
                &join(self.path, json),
                format!("given twice, as `{json}` and as `{proto}`"),
            )),
            (Some(v), None) => Ok(Some((v, join(self.path, json)))),
            (None, Some(v)) => Ok(Some((v, join(self.path, proto)))),
            (None, None) => Ok(None),
        }
    }
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_owned()
    } else {
        format!("{path}.{key}")
    }
}

fn display_path(path: &str) -> &str {
    if path.is_empty() { "(task)" } else { path }
}

fn type_name(value: &Value) -> &'static str {
    match value {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

fn task_from_value(value: &Value) -> Result<Task, TaskFileError> {
    let fields = Fields::new("", value, &[("boardId", "board_id"), ("route", "route")])?;
    let board_id = match fields.get("boardId", "board_id")? {
        Some((v, path)) => string(v, &path)?,
        None => String::new(),
    };
    let route = match fields.get("route", "route")? {
        Some((Value::Array(items), path)) => items
            .iter()
            .enumerate()
            .map(|(i, item)| fixture_from_value(item, &format!("{path}[{i}]")))
            .collect::<Result<Vec<_>, _>>()?,
        Some((v, path)) => {
            return Err(TaskFileError::field(
                &path,
                format!("expected an array of fixtures, found {}", type_name(v)),
            ));
        }
        None => Vec::new(),
    };
    Ok(Task { board_id, route })
}

fn fixture_from_value(value: &Value, path: &str) -> Result<Fixture, TaskFileError> {
    let fields = Fields::new(
        path,
        value,
        &[
            ("id", "id"),
            ("type", "type"),
            ("pose", "pose"),
            ("wrap", "wrap"),
        ],
    )?;
    let id = match fields.get("id", "id")? {
        Some((v, p)) => string(v, &p)?,
        None => String::new(),
    };
    let kind = match fields.get("type", "type")? {
        Some((v, p)) => enum_value(
            v,
            &p,
            "FIXTURE_TYPE_UNSPECIFIED",
            &[
                ("START", 1, FixtureType::Start),
                ("PIVOT", 2, FixtureType::Pivot),
                ("SLOT", 3, FixtureType::Slot),
                ("CONNECTOR", 4, FixtureType::Connector),
            ],
        )?,
        None => None,
    };
    // A message field: proto3 has no default pose to fall back on, and a
    // fixture silently placed at the board's corner is worse than an error.
    let pose = match fields.get("pose", "pose")? {
        Some((v, p)) => pose_from_value(v, &p)?,
        None => {
            return Err(TaskFileError::field(
                &format!("{path}.pose"),
                "missing: every fixture needs a pose",
            ));
        }
    };
    let wrap = match fields.get("wrap", "wrap")? {
        Some((v, p)) => enum_value(
            v,
            &p,
            "WRAP_DIRECTION_UNSPECIFIED",
            &[("CCW", 1, WrapDirection::Ccw), ("CW", 2, WrapDirection::Cw)],
        )?,
        None => None,
    };
    Ok(Fixture {
        id,
        kind,
        pose,
        wrap,
    })
}

fn pose_from_value(value: &Value, path: &str) -> Result<Pose2D, TaskFileError> {
    let fields = Fields::new(path, value, &[("x", "x"), ("y", "y"), ("yaw", "yaw")])?;
    let mut pose = Pose2D::default();
    for (name, slot) in [
        ("x", &mut pose.x),
        ("y", &mut pose.y),
        ("yaw", &mut pose.yaw),
    ] {
        if let Some((v, p)) = fields.get(name, name)? {
            *slot = double(v, &p)?;
        }
    }
    Ok(pose)
}

fn string(value: &Value, path: &str) -> Result<String, TaskFileError> {
    match value {
        Value::String(s) => Ok(s.clone()),
        other => Err(TaskFileError::field(
            path,
            format!("expected a string, found {}", type_name(other)),
        )),
    }
}

fn double(value: &Value, path: &str) -> Result<f64, TaskFileError> {
    let bad = |what: String| TaskFileError::field(path, what);
    match value {
        Value::Number(n) => n
            .as_f64()
            .ok_or_else(|| bad(format!("number {n} does not fit a double"))),
        Value::String(s) => match s.as_str() {
            "NaN" => Ok(f64::NAN),
            "Infinity" => Ok(f64::INFINITY),
            "-Infinity" => Ok(f64::NEG_INFINITY),
            text => text
                .trim()
                .parse::<f64>()
                .ok()
                .filter(|_| text.trim() == text)
                .ok_or_else(|| bad(format!("expected a number, found the string {s:?}"))),
        },
        other => Err(bad(format!(
            "expected a number, found {}",
            type_name(other)
        ))),
    }
}

fn enum_value<T: Copy>(
    value: &Value,
    path: &str,
    unspecified: &str,
    values: &[(&str, i64, T)],
) -> Result<Option<T>, TaskFileError> {
    let names = || {
        let mut all: Vec<&str> = values.iter().map(|(n, _, _)| *n).collect();
        all.push(unspecified);
        all.join(", ")
    };
    match value {
        Value::String(s) if s == unspecified => Ok(None),
        Value::String(s) => values
            .iter()
            .find(|(name, _, _)| name == s)
            .map(|(_, _, v)| Some(*v))
            .ok_or_else(|| {
                TaskFileError::field(
                    path,
                    format!("unknown value {s:?} (expected one of {})", names()),
                )
            }),
        Value::Number(n) => match n.as_i64() {
            Some(0) => Ok(None),
            Some(k) => values
                .iter()
                .find(|(_, number, _)| *number == k)
                .map(|(_, _, v)| Some(*v))
                .ok_or_else(|| TaskFileError::field(path, format!("unknown enum number {k}"))),
            None => Err(TaskFileError::field(
                path,
                format!("enum number {n} is not an integer"),
            )),
        },
        other => Err(TaskFileError::field(
            path,
            format!(
                "expected an enum name ({}), found {}",
                names(),
                type_name(other)
            ),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SAMPLE: &str = r#"{"boardId":"b1","route":[
        {"id":"start","type":"START","pose":{"x":0.05,"y":0.20,"yaw":0}},
        {"id":"p1","type":"PIVOT","pose":{"x":0.2,"y":0.3,"yaw":0},"wrap":"CCW"},
        {"id":"s1","type":"SLOT","pose":{"x":"0.3","y":0.3,"yaw":1.5}},
        {"id":"c","type":4,"pose":{"x":0.5,"y":0.3}}]}"#;

    #[test]
    fn reads_the_sample_shape() {
        let task = parse_task_json(SAMPLE).unwrap();
        assert_eq!(task.board_id, "b1");
        assert_eq!(task.route.len(), 4);
        assert_eq!(task.route[1].wrap, Some(WrapDirection::Ccw));
        assert_eq!(task.route[2].pose.x, 0.3);
        assert_eq!(task.route[2].pose.yaw, 1.5);
        assert_eq!(task.route[3].kind, Some(FixtureType::Connector));
        assert_eq!(task.route[3].pose.yaw, 0.0, "a missing yaw is 0");
        assert_eq!(task.route[0].wrap, None);
    }

    #[test]
    fn round_trips_through_the_writer() {
        let task = parse_task_json(SAMPLE).unwrap();
        assert_eq!(parse_task_json(&task_to_json(&task)).unwrap(), task);
    }

    #[test]
    fn accepts_proto_field_names_and_unspecified_values() {
        let task = parse_task_json(
            r#"{"board_id":"x","route":[{"id":"a","type":"FIXTURE_TYPE_UNSPECIFIED","wrap":0,"pose":{}}]}"#,
        )
        .unwrap();
        assert_eq!(task.board_id, "x");
        assert_eq!(task.route[0].kind, None);
        assert_eq!(task.route[0].wrap, None);
    }

    fn field_of(text: &str) -> (String, String) {
        match parse_task_json(text) {
            Err(TaskFileError::Field { field, problem }) => (field, problem),
            other => panic!("expected a field error, got {other:?}"),
        }
    }

    #[test]
    fn errors_name_the_field() {
        let (f, p) =
            field_of(r#"{"route":[{"id":"a","pose":{}},{"id":"b","pose":{"x":0,"yaw":"left"}}]}"#);
        assert_eq!(f, "route[1].pose.yaw");
        assert!(p.contains("\"left\""), "{p}");
        let (f, _) = field_of(r#"{"route":[{"id":"a","type":"PEG"}]}"#);
        assert_eq!(f, "route[0].type");
        let (f, p) = field_of(r#"{"boardId":"a","rout":[]}"#);
        assert_eq!(f, "rout");
        assert!(p.contains("unknown field"), "{p}");
        let (f, _) = field_of(r#"{"route":{"id":"a"}}"#);
        assert_eq!(f, "route");
        let (f, _) = field_of(r#"{"route":[{"id":3}]}"#);
        assert_eq!(f, "route[0].id");
        let (f, _) = field_of(r#"{"route":[{"wrap":"CCW","pose":[1,2]}]}"#);
        assert_eq!(f, "route[0].pose");
        let (f, _) = field_of(r#"[1]"#);
        assert_eq!(f, "(task)");
    }

    #[test]
    fn a_fixture_without_a_pose_is_refused_by_name() {
        let (f, p) = field_of(
            r#"{"route":[{"id":"s","type":"START","pose":{}},{"id":"p","type":"PIVOT"}]}"#,
        );
        assert_eq!(f, "route[1].pose");
        assert!(p.contains("missing"), "{p}");
        let (f, _) = field_of(r#"{"route":[{"id":"s","type":"START","pose":null}]}"#);
        assert_eq!(f, "route[0].pose");
    }

    #[test]
    fn syntax_errors_give_the_position() {
        match parse_task_json("{\"boardId\": \n ]") {
            Err(TaskFileError::Syntax { line, .. }) => assert_eq!(line, 2),
            other => panic!("expected a syntax error, got {other:?}"),
        }
    }

    #[test]
    fn missing_file_is_an_io_error() {
        let err = read_task_file(Path::new("/nonexistent/board.json")).unwrap_err();
        assert_eq!(err.kind(), TaskFileErrorKind::Io);
    }
}
