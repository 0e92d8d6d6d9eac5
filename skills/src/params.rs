//! The trees' parameter file (`trees/params.toml`): thresholds, speeds,
//! distances and retry counts, one section a primitive subtree, each key a port
//! the subtree declares in its `<TreeNodesModel><SubTree>` entry.
//!
//! Sections `[follow]`, `[pivot]`, `[slot]`, `[insert]` set the tactile trees;
//! `[baseline.follow]` ... set the open-loop baseline trees (`trees/baseline/`).
//! [`crate::TreeLibrary::with_params`] checks a set against the loaded subtrees
//! (every key a declared input port the assembly does not set itself, every value
//! of the port's type) and the assembly passes each value as the SubTree
//! instance's attribute, so the XML defaults apply only to keys the file leaves
//! out.

use std::collections::BTreeMap;
use std::path::Path;

/// The shipped parameter file, embedded so a binary works from any directory.
pub const BUILTIN_PARAMS: (&str, &str) =
    ("trees/params.toml", include_str!("../../trees/params.toml"));

/// The ports the assembly sets from the task itself; a parameter file may not.
pub const ASSEMBLY_PORTS: [&str; 8] = [
    "fixture",
    "prev_fixture",
    "next_fixture",
    "wrap",
    "start_pose",
    "end_pose",
    "seed",
    "route_arc_m",
];

/// Which trees a set of sections is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ParamSet {
    /// The tactile primitives (`trees/*.xml`): top-level sections.
    Tactile,
    /// The open-loop baseline (`trees/baseline/*.xml`): `[baseline.<id>]`.
    Baseline,
}

impl ParamSet {
    /// The key prefix of its sections in the file (`""` or `"baseline."`).
    pub fn prefix(self) -> &'static str {
        match self {
            ParamSet::Tactile => "",
            ParamSet::Baseline => "baseline.",
        }
    }
}

/// A parameter file refused, naming the file and the key.
///
/// Displays as `trees/params.toml: params.follow.grip_force_n: expected a number
/// (double), found a string`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{file}: {key}: {problem}")]
pub struct ParamsError {
    /// The file, as it was named to the loader.
    pub file: String,
    /// The key at fault, `params.<section>.<key>` (or `params` for the whole file).
    pub key: String,
    /// What is wrong.
    pub problem: String,
}

/// A parsed parameter file: sections of values by subtree ID, per set.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TreeParams {
    file: String,
    sections: BTreeMap<(SetKey, String), toml::Table>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum SetKey {
    Tactile,
    Baseline,
}

impl From<ParamSet> for SetKey {
    fn from(s: ParamSet) -> Self {
        match s {
            ParamSet::Tactile => SetKey::Tactile,
            ParamSet::Baseline => SetKey::Baseline,
        }
    }
}

impl TreeParams {
    /// The shipped file (`trees/params.toml`, embedded at build time).
    pub fn builtin() -> Result<TreeParams, ParamsError> {
        TreeParams::parse(BUILTIN_PARAMS.0, BUILTIN_PARAMS.1)
    }

    /// No parameters: every port takes its XML default.
    pub fn empty() -> TreeParams {
        TreeParams::default()
    }

    /// Reads and parses a file.
    pub fn load(path: &Path) -> Result<TreeParams, ParamsError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ParamsError {
            file: file.clone(),
            key: "params".into(),
            problem: format!("cannot read it: {e}"),
        })?;
        TreeParams::parse(&file, &text)
    }

    /// Parses TOML text; `file` names it in errors. Only the shape is checked
    /// here (sections of plain values); the keys and types are checked against
    /// the trees by [`crate::TreeLibrary::with_params`].
    pub fn parse(file: &str, text: &str) -> Result<TreeParams, ParamsError> {
        let err = |key: String, problem: String| ParamsError {
            file: file.to_string(),
            key,
            problem,
        };
        let table: toml::Table =
            toml::from_str(text).map_err(|e| err("params".into(), e.to_string()))?;
        let mut sections = BTreeMap::new();
        for (name, value) in table {
            let toml::Value::Table(section) = value else {
                return Err(err(
                    format!("params.{name}"),
                    "is not a section; write [".to_string() + &name + "] with keys under it",
                ));
            };
            if name == "baseline" {
                for (id, value) in section {
                    let toml::Value::Table(inner) = value else {
                        return Err(err(
                            format!("params.baseline.{id}"),
                            format!("is not a section; write [baseline.{id}] with keys under it"),
                        ));
                    };
                    check_plain(file, &format!("params.baseline.{id}"), &inner)?;
                    sections.insert((SetKey::Baseline, id), inner);
                }
            } else {
                check_plain(file, &format!("params.{name}"), &section)?;
                sections.insert((SetKey::Tactile, name), section);
            }
        }
        Ok(TreeParams {
            file: file.to_string(),
            sections,
        })
    }

    /// The file's name as given.
    pub fn file(&self) -> &str {
        &self.file
    }

    /// The subtree IDs with a section in `set`.
    pub fn section_ids(&self, set: ParamSet) -> Vec<&str> {
        let key = SetKey::from(set);
        self.sections
            .keys()
            .filter(|(s, _)| *s == key)
            .map(|(_, id)| id.as_str())
            .collect()
    }

    /// The section of subtree `id` in `set`.
    pub fn section(&self, set: ParamSet, id: &str) -> Option<&toml::Table> {
        self.sections.get(&(SetKey::from(set), id.to_string()))
    }

    /// The error for `params.<prefix><section>.<key>` of this file.
    pub(crate) fn error(&self, key: String, problem: String) -> ParamsError {
        ParamsError {
            file: self.file.clone(),
            key,
            problem,
        }
    }
}

fn check_plain(file: &str, section: &str, table: &toml::Table) -> Result<(), ParamsError> {
    for (key, value) in table {
        if matches!(value, toml::Value::Table(_) | toml::Value::Array(_)) {
            return Err(ParamsError {
                file: file.to_string(),
                key: format!("{section}.{key}"),
                problem: format!("is {}; a port takes one value", article(value.type_str())),
            });
        }
    }
    Ok(())
}

/// The port text for a TOML value of a port of type `ty`, or why not.
pub(crate) fn value_text(ty: crate::PortType, value: &toml::Value) -> Result<String, String> {
    use crate::PortType as T;
    use toml::Value as V;
    let text = match (ty, value) {
        (T::Float, V::Float(f)) => format!("{f:?}"),
        (T::Float, V::Integer(i)) => format!("{}", *i as f64),
        (T::Int, V::Integer(i)) => i.to_string(),
        (T::Bool, V::Boolean(b)) => b.to_string(),
        (T::Text | T::Pose2D | T::Pose3 | T::Vector3, V::String(s)) => s.clone(),
        (ty, value) => {
            let wanted = match ty {
                T::Float => "a number",
                T::Int => "an integer",
                T::Bool => "true or false",
                _ => "a string",
            };
            return Err(format!(
                "expected {wanted} ({}), found {} {value:?}",
                ty.name(),
                article(value.type_str())
            ));
        }
    };
    crate::PortValue::parse(ty, &text).map_err(|m| format!("{} value: {m}", ty.name()))?;
    Ok(text)
}

fn article(word: &str) -> String {
    if word.starts_with(['a', 'e', 'i', 'o', 'u']) {
        format!("an {word}")
    } else {
        format!("a {word}")
    }
}
