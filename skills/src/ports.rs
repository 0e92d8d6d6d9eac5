//! Typed ports: what a node declares, how values are written in XML, and the
//! values the blackboard holds.
//!
//! Literal formats follow BehaviorTree.CPP's habit of `;`-separated fields:
//!
//! | type | XML name | literal | example |
//! |---|---|---|---|
//! | [`PortType::Float`] | `double` | a number, SI units | `0.05` |
//! | [`PortType::Int`] | `int` | an integer | `-1` |
//! | [`PortType::Bool`] | `bool` | `true` / `false` | `true` |
//! | [`PortType::Text`] | `std::string` | any text | `ccw` |
//! | [`PortType::Pose2D`] | `Pose2D` | `x;y;yaw` in B, m and rad | `0.30;0.20;1.57` |
//! | [`PortType::Pose3`] | `Pose3` | `x;y;z;roll;pitch;yaw`, m and rad | `0.3;0.2;0.05;3.14159;0;0` |
//! | [`PortType::Vector3`] | `Vector3` | `x;y;z` | `0;0;-1` |
//!
//! A value in braces, `{key}`, names a blackboard entry instead.

use cablebt_core::Pose2D;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

/// Which way data flows through a port.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PortDirection {
    /// The node reads it.
    Input,
    /// The node writes it.
    Output,
    /// The node reads and writes it.
    InOut,
}

impl PortDirection {
    /// `input`, `output` or `inout`.
    pub fn name(self) -> &'static str {
        match self {
            PortDirection::Input => "input",
            PortDirection::Output => "output",
            PortDirection::InOut => "inout",
        }
    }

    /// The `<TreeNodesModel>` element for a port of this direction.
    pub fn model_element(self) -> &'static str {
        match self {
            PortDirection::Input => "input_port",
            PortDirection::Output => "output_port",
            PortDirection::InOut => "inout_port",
        }
    }

    /// The direction a `<TreeNodesModel>` port element declares.
    pub fn from_model_element(name: &str) -> Option<Self> {
        Some(match name {
            "input_port" => PortDirection::Input,
            "output_port" => PortDirection::Output,
            "inout_port" => PortDirection::InOut,
            _ => return None,
        })
    }

    /// Whether the node reads the port.
    pub fn reads(self) -> bool {
        !matches!(self, PortDirection::Output)
    }
}

/// The type of a port's value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PortType {
    /// A real number in SI units.
    Float,
    /// An integer (counts, seeds).
    Int,
    /// A flag.
    Bool,
    /// Text (an enumeration such as a wrap direction).
    Text,
    /// A pose on the board: x, y in B and yaw about B's z.
    Pose2D,
    /// A full pose (a TCP pose in B).
    Pose3,
    /// A vector or point in B.
    Vector3,
}

impl PortType {
    /// The name in a `<TreeNodesModel>` `type` attribute.
    pub fn name(self) -> &'static str {
        match self {
            PortType::Float => "double",
            PortType::Int => "int",
            PortType::Bool => "bool",
            PortType::Text => "std::string",
            PortType::Pose2D => "Pose2D",
            PortType::Pose3 => "Pose3",
            PortType::Vector3 => "Vector3",
        }
    }

    /// The type a `<TreeNodesModel>` `type` attribute names.
    pub fn from_name(name: &str) -> Option<Self> {
        Some(match name {
            "double" | "float" => PortType::Float,
            "int" | "unsigned int" | "int64_t" => PortType::Int,
            "bool" => PortType::Bool,
            "std::string" | "string" => PortType::Text,
            "Pose2D" => PortType::Pose2D,
            "Pose3" => PortType::Pose3,
            "Vector3" => PortType::Vector3,
            _ => return None,
        })
    }
}

/// A value on a port or in the blackboard.
#[derive(Debug, Clone, PartialEq)]
pub enum PortValue {
    /// See [`PortType::Float`].
    Float(f64),
    /// See [`PortType::Int`].
    Int(i64),
    /// See [`PortType::Bool`].
    Bool(bool),
    /// See [`PortType::Text`]. Also how an untyped literal (a SubTree port set to
    /// a constant) waits in the blackboard until a typed port reads it.
    Text(String),
    /// See [`PortType::Pose2D`].
    Pose2D(Pose2D),
    /// See [`PortType::Pose3`].
    Pose3(Isometry3<f64>),
    /// See [`PortType::Vector3`].
    Vector3(Vector3<f64>),
}

fn fields<const N: usize>(text: &str) -> Result<[f64; N], String> {
    let parts: Vec<&str> = text.split(';').map(str::trim).collect();
    if parts.len() != N {
        return Err(format!(
            "expected {N} numbers separated by ';', found {}",
            parts.len()
        ));
    }
    let mut out = [0.0; N];
    for (slot, part) in out.iter_mut().zip(parts) {
        *slot = parse_f64(part)?;
    }
    Ok(out)
}

fn parse_f64(text: &str) -> Result<f64, String> {
    let v: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("{text:?} is not a number"))?;
    if v.is_nan() {
        return Err(format!("{text:?} is not a number"));
    }
    Ok(v)
}

/// Builds a pose from a translation and roll, pitch, yaw (rad, about fixed x, y, z).
pub fn pose3_from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

impl PortValue {
    /// Parses a literal written for a port of type `ty`.
    pub fn parse(ty: PortType, text: &str) -> Result<PortValue, String> {
        Ok(match ty {
            PortType::Float => PortValue::Float(parse_f64(text)?),
            PortType::Int => PortValue::Int(
                text.trim()
                    .parse()
                    .map_err(|_| format!("{text:?} is not an integer"))?,
            ),
            PortType::Bool => PortValue::Bool(match text.trim() {
                "true" | "1" => true,
                "false" | "0" => false,
                _ => return Err(format!("{text:?} is not true or false")),
            }),
            PortType::Text => PortValue::Text(text.to_string()),
            PortType::Pose2D => {
                let [x, y, yaw] = fields::<3>(text)?;
                PortValue::Pose2D(Pose2D { x, y, yaw })
            }
            PortType::Pose3 => {
                let [x, y, z, roll, pitch, yaw] = fields::<6>(text)?;
                PortValue::Pose3(pose3_from_xyz_rpy([x, y, z], [roll, pitch, yaw]))
            }
            PortType::Vector3 => {
                let [x, y, z] = fields::<3>(text)?;
                PortValue::Vector3(Vector3::new(x, y, z))
            }
        })
    }

    /// The value's type.
    pub fn port_type(&self) -> PortType {
        match self {
            PortValue::Float(_) => PortType::Float,
            PortValue::Int(_) => PortType::Int,
            PortValue::Bool(_) => PortType::Bool,
            PortValue::Text(_) => PortType::Text,
            PortValue::Pose2D(_) => PortType::Pose2D,
            PortValue::Pose3(_) => PortType::Pose3,
            PortValue::Vector3(_) => PortType::Vector3,
        }
    }

    /// The value as a literal that [`PortValue::parse`] reads back.
    pub fn to_text(&self) -> String {
        match self {
            PortValue::Float(v) => format!("{v}"),
            PortValue::Int(v) => format!("{v}"),
            PortValue::Bool(v) => format!("{v}"),
            PortValue::Text(v) => v.clone(),
            PortValue::Pose2D(p) => format!("{};{};{}", p.x, p.y, p.yaw),
            PortValue::Pose3(p) => {
                let t = p.translation.vector;
                let (r, pi, y) = p.rotation.euler_angles();
                format!("{};{};{};{};{};{}", t.x, t.y, t.z, r, pi, y)
            }
            PortValue::Vector3(v) => format!("{};{};{}", v.x, v.y, v.z),
        }
    }

    /// The value as type `ty`: itself if it has that type, parsed if it is text.
    pub fn coerce(&self, ty: PortType) -> Result<PortValue, String> {
        if self.port_type() == ty {
            return Ok(self.clone());
        }
        match self {
            PortValue::Text(text) => PortValue::parse(ty, text),
            PortValue::Int(v) if ty == PortType::Float => Ok(PortValue::Float(*v as f64)),
            other => Err(format!(
                "holds a {} where a {} is wanted",
                other.port_type().name(),
                ty.name()
            )),
        }
    }
}

/// How a port's value is written: a blackboard key or a literal.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PortRef {
    /// `{key}`: the blackboard entry `key`.
    Key(String),
    /// Anything else: the literal text.
    Literal(String),
}

/// Reads a port's XML value: `{key}` or a literal. Refuses `{}`, an unclosed
/// brace and keys with spaces or braces in them.
pub fn parse_port_ref(text: &str) -> Result<PortRef, String> {
    let t = text.trim();
    if let Some(rest) = t.strip_prefix('{') {
        let Some(key) = rest.strip_suffix('}') else {
            return Err(format!(
                "{text:?} opens a blackboard key with '{{' but never closes it"
            ));
        };
        if key.is_empty() {
            return Err("empty blackboard key \"{}\"".to_string());
        }
        if key.contains(|c: char| c.is_whitespace() || c == '{' || c == '}') {
            return Err(format!(
                "blackboard key {key:?} may not contain spaces or braces"
            ));
        }
        return Ok(PortRef::Key(key.to_string()));
    }
    if t.ends_with('}') && t.contains('{') {
        return Err(format!("{text:?} is neither a literal nor a {{key}}"));
    }
    Ok(PortRef::Literal(text.to_string()))
}

/// A port a node type declares.
#[derive(Debug, Clone, PartialEq)]
pub struct PortSpec {
    /// The attribute name in XML.
    pub name: String,
    /// Which way data flows.
    pub direction: PortDirection,
    /// The value's type.
    pub port_type: PortType,
    /// The value used when the XML leaves the port out; `None` makes it required.
    pub default: Option<String>,
    /// What it means, with units.
    pub description: String,
}

impl PortSpec {
    /// An input port with a default.
    pub fn input(name: &str, ty: PortType, default: Option<&str>, description: &str) -> Self {
        Self {
            name: name.to_string(),
            direction: PortDirection::Input,
            port_type: ty,
            default: default.map(str::to_string),
            description: description.to_string(),
        }
    }

    /// A floating-point input port with a default (the leaves' numbers).
    pub fn float(name: &str, default: &str, description: &str) -> Self {
        Self::input(name, PortType::Float, Some(default), description)
    }

    /// An output port (required: it must name a blackboard key).
    pub fn output(name: &str, ty: PortType, description: &str) -> Self {
        Self {
            name: name.to_string(),
            direction: PortDirection::Output,
            port_type: ty,
            default: None,
            description: description.to_string(),
        }
    }
}

/// A Rust type a port can carry.
pub trait PortData: Sized {
    /// The port type it corresponds to.
    const TYPE: PortType;
    /// Takes the value out of a [`PortValue`] of type [`PortData::TYPE`].
    fn from_value(value: PortValue) -> Option<Self>;
    /// Wraps the value.
    fn into_value(self) -> PortValue;
}

macro_rules! port_data {
    ($t:ty, $variant:ident) => {
        impl PortData for $t {
            const TYPE: PortType = PortType::$variant;
            fn from_value(value: PortValue) -> Option<Self> {
                match value {
                    PortValue::$variant(v) => Some(v),
                    _ => None,
                }
            }
            fn into_value(self) -> PortValue {
                PortValue::$variant(self)
            }
        }
    };
}

port_data!(f64, Float);
port_data!(i64, Int);
port_data!(bool, Bool);
port_data!(String, Text);
port_data!(Pose2D, Pose2D);
port_data!(Isometry3<f64>, Pose3);
port_data!(Vector3<f64>, Vector3);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn literals_round_trip() {
        for (ty, text) in [
            (PortType::Float, "0.25"),
            (PortType::Int, "-3"),
            (PortType::Bool, "true"),
            (PortType::Pose2D, "0.1;0.2;0.3"),
            (PortType::Vector3, "0;0;-1"),
            (PortType::Pose3, "0.1;0.2;0.3;0.5;-0.25;1"),
        ] {
            let v = PortValue::parse(ty, text).unwrap();
            let back = PortValue::parse(ty, &v.to_text()).unwrap();
            match (&v, &back) {
                (PortValue::Pose3(a), PortValue::Pose3(b)) => {
                    assert!((a.to_homogeneous() - b.to_homogeneous()).norm() < 1e-12)
                }
                _ => assert_eq!(v, back, "{text}"),
            }
        }
    }

    #[test]
    fn refs_and_bad_refs() {
        assert_eq!(parse_port_ref("{a}"), Ok(PortRef::Key("a".into())));
        assert_eq!(parse_port_ref("3"), Ok(PortRef::Literal("3".into())));
        assert!(parse_port_ref("{a").is_err());
        assert!(parse_port_ref("{}").is_err());
        assert!(parse_port_ref("{a b}").is_err());
        assert!(PortValue::parse(PortType::Float, "abc").is_err());
        assert!(PortValue::parse(PortType::Pose2D, "1;2").is_err());
    }
}
